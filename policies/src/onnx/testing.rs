//! Test helpers: temporary directories, cards, and small ONNX graphs built with tract's
//! protobuf types and encoded with prost.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use prost::Message;
use tract_onnx::pb::{GraphProto, ModelProto, NodeProto, TensorProto};

pub use super::graph::{batch_of, floats, model, node, value, Dim};

use super::card::{ModelCard, Role, Training};
use crate::skill::Skill;
use pirate_sim::env::layout::{Frame, StateSet};

/// A fresh directory under the system temp dir, removed on drop.
pub struct TempDir(PathBuf);

impl TempDir {
    /// A new empty directory whose name contains `tag`.
    pub fn new(tag: &str) -> Self {
        static COUNTER: AtomicUsize = AtomicUsize::new(0);
        let k = COUNTER.fetch_add(1, Ordering::Relaxed);
        let path =
            std::env::temp_dir().join(format!("pirate-onnx-test-{}-{tag}-{k}", std::process::id()));
        let _ = std::fs::remove_dir_all(&path);
        std::fs::create_dir_all(&path).expect("create temp dir");
        Self(path)
    }

    /// The directory.
    pub fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A valid kinematic card (obs_len 90).
pub fn kinematic_card(name: &str, role: Role, skill: Option<Skill>) -> ModelCard {
    ModelCard {
        name: name.into(),
        role,
        skill,
        state_set: StateSet::Kinematic,
        frame: Frame::World,
        obs_len: 90,
        depth: None,
        training: Training {
            command: "built in a unit test".into(),
            seed: 7,
            steps: 0,
            config: "none".into(),
        },
        skills: None,
        notes: None,
    }
}

/// Writes `card` as `NAME.json` in `dir`; returns its path.
pub fn write_card(dir: &Path, card: &ModelCard) -> PathBuf {
    let path = dir.join(format!("{}.json", card.name));
    std::fs::write(&path, serde_json::to_string_pretty(card).unwrap()).unwrap();
    path
}

/// Writes `model` as `NAME.onnx` in `dir`; returns its path.
pub fn write_model(dir: &Path, name: &str, model: &ModelProto) -> PathBuf {
    let path = dir.join(format!("{name}.onnx"));
    std::fs::write(&path, model.encode_to_vec()).unwrap();
    path
}

/// Writes a card and its model; returns the card's path.
pub fn write_pair(dir: &Path, card: &ModelCard, model: &ModelProto) -> PathBuf {
    write_model(dir, &card.name, model);
    write_card(dir, card)
}

/// Weights of `y = x·W + b` with `W` of shape `[inputs, outputs]`, row-major.
#[derive(Clone, Debug)]
pub struct Linear {
    /// Input width.
    pub inputs: usize,
    /// Output width.
    pub outputs: usize,
    /// `W`, row-major `[inputs, outputs]`.
    pub w: Vec<f32>,
    /// `b`, `[outputs]`.
    pub b: Vec<f32>,
}

impl Linear {
    /// Small deterministic weights, different for each `salt`.
    pub fn new(inputs: usize, outputs: usize, salt: usize) -> Self {
        let w = (0..inputs * outputs)
            .map(|k| (((k * 7 + salt * 13) % 11) as f32 - 5.0) * 0.01)
            .collect();
        let b = (0..outputs)
            .map(|j| 0.1 * ((j + salt) % 5) as f32 - 0.2)
            .collect();
        Self {
            inputs,
            outputs,
            w,
            b,
        }
    }

    /// `x·W + b`, computed here to compare with the model.
    pub fn apply(&self, x: &[f32]) -> Vec<f32> {
        (0..self.outputs)
            .map(|j| {
                self.b[j]
                    + (0..self.inputs)
                        .map(|i| x[i] * self.w[i * self.outputs + j])
                        .sum::<f32>()
            })
            .collect()
    }

    /// Nodes and initializers computing `out = obs·W + b` (names prefixed by `out`).
    fn graph_part(&self, out: &str) -> (Vec<NodeProto>, Vec<TensorProto>) {
        let (w, b, xw) = (format!("{out}_w"), format!("{out}_b"), format!("{out}_xw"));
        (
            vec![
                node("MatMul", &["obs", &w], &[&xw]),
                node("Add", &[&xw, &b], &[out]),
            ],
            vec![
                floats(&w, &[self.inputs, self.outputs], &self.w),
                floats(&b, &[self.outputs], &self.b),
            ],
        )
    }
}

/// A graph with input `obs` declared as `input_dims` and one linear head per `(name, weights)`;
/// the outputs are declared without shape.
pub fn linear_graph(input_dims: &[Dim], heads: &[(&str, &Linear)]) -> GraphProto {
    let mut graph = GraphProto {
        name: "test".into(),
        input: vec![value("obs", Some(input_dims))],
        ..Default::default()
    };
    for (name, lin) in heads {
        let (nodes, inits) = lin.graph_part(name);
        graph.node.extend(nodes);
        graph.initializer.extend(inits);
        graph.output.push(value(name, None));
    }
    graph
}

/// A continuous-policy model: `mean = obs·Wm + bm`, `log_std = obs·Ws + bs`.
pub fn policy_model(obs_len: usize, mean: &Linear, log_std: &Linear) -> ModelProto {
    model(linear_graph(
        &batch_of(obs_len),
        &[("mean", mean), ("log_std", log_std)],
    ))
}

/// A master model: `logits = obs·W + b`.
pub fn master_model(obs_len: usize, logits: &Linear) -> ModelProto {
    model(linear_graph(&batch_of(obs_len), &[("logits", logits)]))
}

/// A deterministic observation of length `n` with values in about [−1, 1].
pub fn observation(n: usize) -> Vec<f32> {
    (0..n).map(|i| ((i * 37 % 19) as f32 - 9.0) / 9.0).collect()
}
