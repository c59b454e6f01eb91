//! Export of a trained actor-critic as an ONNX model that follows `policies/ONNX.md`: the
//! observation normalisation is baked into the graph, outputs are `mean` and `log_std`
//! (continuous) or `logits` (master), plus the ignored `value`.

use candle_core::Tensor;
use candle_nn::{Conv2d, Linear};
use tract_onnx::pb::{GraphProto, ModelProto, NodeProto, TensorProto};

use super::env::ActionSpace;
use super::error::{Fallible, LearnError};
use super::net::{ActorCritic, KERNEL, STRIDE};
use super::normalizer::Normalizer;
use pirate_policies::onnx::contract::OBS_INPUT;
use pirate_policies::onnx::graph::{
    attr_int, attr_ints, batch_of, floats, ints, model, node, node_with, value,
};

/// A tensor's values, flattened.
fn values(t: &Tensor) -> Fallible<Vec<f32>> {
    Ok(t.flatten_all()?.to_vec1::<f32>()?)
}

/// Graph under construction.
#[derive(Default)]
struct Builder {
    nodes: Vec<NodeProto>,
    inits: Vec<TensorProto>,
}

impl Builder {
    fn init(&mut self, name: &str, dims: &[usize], data: Vec<f32>) -> String {
        self.inits.push(floats(name, dims, &data));
        name.to_string()
    }

    /// `out = x · Wᵀ + b` for a candle [`Linear`] (weight `[out, in]`).
    fn gemm(&mut self, x: &str, l: &Linear, out: &str) -> Fallible<String> {
        let dims = l.weight().dims().to_vec();
        let w = self.init(&format!("{out}.weight"), &dims, values(l.weight())?);
        let bias = l
            .bias()
            .ok_or(LearnError::Export("a dense layer without bias"))?;
        let b = self.init(&format!("{out}.bias"), &[dims[0]], values(bias)?);
        self.nodes.push(node_with(
            "Gemm",
            &[x, &w, &b],
            &[out],
            vec![attr_int("transB", 1)],
        ));
        Ok(out.to_string())
    }

    fn conv(&mut self, x: &str, c: &Conv2d, out: &str) -> Fallible<String> {
        let dims = c.weight().dims().to_vec();
        let w = self.init(&format!("{out}.weight"), &dims, values(c.weight())?);
        let bias = c
            .bias()
            .ok_or(LearnError::Export("a convolution without bias"))?;
        let b = self.init(&format!("{out}.bias"), &[dims[0]], values(bias)?);
        let k = KERNEL as i64;
        let s = STRIDE as i64;
        self.nodes.push(node_with(
            "Conv",
            &[x, &w, &b],
            &[out],
            vec![
                attr_ints("kernel_shape", &[k, k]),
                attr_ints("strides", &[s, s]),
            ],
        ));
        Ok(out.to_string())
    }

    fn unary(&mut self, op: &str, x: &str, out: &str) -> String {
        self.nodes.push(node(op, &[x], &[out]));
        out.to_string()
    }

    fn slice(&mut self, x: &str, from: usize, to: usize, out: &str) -> String {
        self.inits
            .push(ints(&format!("{out}.starts"), &[from as i64]));
        self.inits.push(ints(&format!("{out}.ends"), &[to as i64]));
        self.inits.push(ints(&format!("{out}.axes"), &[1]));
        self.nodes.push(node(
            "Slice",
            &[
                x,
                &format!("{out}.starts"),
                &format!("{out}.ends"),
                &format!("{out}.axes"),
            ],
            &[out],
        ));
        out.to_string()
    }
}

/// The ONNX model of `net` with `norm` baked in; `producer` names the trainer in the file.
pub fn to_onnx(net: &ActorCritic, norm: &Normalizer) -> Fallible<ModelProto> {
    let n = net.obs_len;
    let mut b = Builder::default();
    let mean = b.init("norm.mean", &[n], norm.mean_f32());
    let inv = b.init("norm.inv_std", &[n], norm.inv_std());
    let lo = b.init("norm.lo", &[], vec![-norm.clip]);
    let hi = b.init("norm.hi", &[], vec![norm.clip]);
    b.nodes
        .push(node("Sub", &[OBS_INPUT, &mean], &["norm.centred"]));
    b.nodes
        .push(node("Mul", &["norm.centred", &inv], &["norm.scaled"]));
    b.nodes
        .push(node("Clip", &["norm.scaled", &lo, &hi], &["x"]));
    let features = match &net.encoder {
        None => "x".to_string(),
        Some(e) => {
            let (w, h) = e.size;
            let kin_len = net.obs_len - w * h;
            let kin = b.slice("x", 0, kin_len, "kin");
            let img = b.slice("x", kin_len, net.obs_len, "img");
            b.inits
                .push(ints("img.shape", &[-1, 1, h as i64, w as i64]));
            b.nodes
                .push(node("Reshape", &[&img, "img.shape"], &["img4"]));
            let c1 = b.conv("img4", &e.conv1, "conv1")?;
            let r1 = b.unary("Relu", &c1, "conv1.relu");
            let c2 = b.conv(&r1, &e.conv2, "conv2")?;
            let r2 = b.unary("Relu", &c2, "conv2.relu");
            b.nodes.push(node_with(
                "Flatten",
                &[&r2],
                &["conv.flat"],
                vec![attr_int("axis", 1)],
            ));
            let d = b.gemm("conv.flat", &e.dense, "conv_dense")?;
            let f = b.unary("Relu", &d, "conv_dense.relu");
            b.nodes.push(node_with(
                "Concat",
                &[&kin, &f],
                &["features"],
                vec![attr_int("axis", 1)],
            ));
            "features".to_string()
        }
    };
    let t = b.gemm(&features, &net.trunk, "trunk")?;
    let t = b.unary("Tanh", &t, "trunk.tanh");
    let branch = |b: &mut Builder, layers: &[Linear], tag: &str| -> Fallible<String> {
        let mut x = t.clone();
        for (k, l) in layers.iter().enumerate() {
            let y = b.gemm(&x, l, &format!("{tag}{k}"))?;
            x = b.unary("Tanh", &y, &format!("{tag}{k}.tanh"));
        }
        Ok(x)
    };
    let a = branch(&mut b, &net.pi, "pi")?;
    let v = branch(&mut b, &net.vf, "vf")?;
    let width = net.space.width();
    let mut outputs = vec![];
    match &net.space {
        ActionSpace::Continuous { .. } => {
            b.gemm(&a, &net.pi_out, "mean")?;
            let log_std = net
                .log_std
                .as_ref()
                .ok_or(LearnError::Export("a continuous net without log std"))?;
            let last = net.pi_out.weight().dims()[1];
            let zero = Linear::new(
                Tensor::zeros(
                    (width, last),
                    candle_core::DType::F32,
                    &candle_core::Device::Cpu,
                )?,
                Some(log_std.clone()),
            );
            b.gemm(&a, &zero, "log_std")?;
            outputs.push(value("mean", Some(&batch_of(width))));
            outputs.push(value("log_std", Some(&batch_of(width))));
        }
        ActionSpace::Discrete(_) => {
            b.gemm(&a, &net.pi_out, "logits")?;
            outputs.push(value("logits", Some(&batch_of(width))));
        }
    }
    let vf = b.gemm(&v, &net.vf_out, "value.col")?;
    b.inits.push(ints("value.axes", &[1]));
    b.nodes
        .push(node("Squeeze", &[&vf, "value.axes"], &["value"]));
    outputs.push(value("value", None));
    let graph = GraphProto {
        name: "pirate-ppo".into(),
        node: b.nodes,
        initializer: b.inits,
        input: vec![value(OBS_INPUT, Some(&batch_of(n)))],
        output: outputs,
        ..Default::default()
    };
    Ok(model(graph))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::NetConfig;
    use pirate_policies::onnx::card::{DepthSize, ModelCard, Role};
    use pirate_policies::onnx::master::OnnxMaster;
    use pirate_policies::onnx::policy::OnnxPolicy;
    use pirate_policies::onnx::testing::{kinematic_card, observation, write_pair, TempDir};
    use pirate_policies::policy::{Context, Policy};
    use pirate_sim::env::layout::StateSet;
    use pirate_sim::env::{Env, EnvConfig};
    use pirate_sim::scenario;

    /// A normaliser with uneven statistics, so that baking it in matters.
    fn normalizer(n: usize) -> Normalizer {
        let mut norm = Normalizer::new(n, 5.0);
        let rows: Vec<Vec<f32>> = (0..50)
            .map(|k| {
                (0..n)
                    .map(|j| ((k * 13 + j * 7) % 17) as f32 * 0.1 - 0.3 * (j % 3) as f32)
                    .collect()
            })
            .collect();
        norm.update(&rows);
        norm
    }

    /// The candle network's head on the normalised observation.
    fn candle_head(net: &ActorCritic, norm: &Normalizer, obs: &[f32]) -> Vec<f32> {
        let mut x = Vec::new();
        norm.apply(obs, &mut x);
        let x = Tensor::from_vec(x, (1, obs.len()), &candle_core::Device::Cpu).unwrap();
        net.forward(&x)
            .unwrap()
            .0
            .flatten_all()
            .unwrap()
            .to_vec1()
            .unwrap()
    }

    fn close(a: &[f32], b: &[f32]) {
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() < 1e-4, "{a:?} vs {b:?}");
        }
    }

    fn round_trip_policy(card: ModelCard, depth: Option<(usize, usize)>) {
        let dir = TempDir::new("export");
        let n = card.obs_len;
        let space = ActionSpace::Continuous {
            mask: vec![true; 12],
        };
        let net = ActorCritic::new(n, depth, space, &NetConfig::default(), -0.3, 11).unwrap();
        let norm = normalizer(n);
        let path = write_pair(dir.path(), &card, &to_onnx(&net, &norm).unwrap());
        let mut policy = OnnxPolicy::load(&path).unwrap();
        let env = Env::new(scenario::find("straight-2m").unwrap(), EnvConfig::default()).unwrap();
        for salt in 0..3 {
            let obs: Vec<f32> = observation(n)
                .iter()
                .map(|v| v * (1.0 + salt as f32))
                .collect();
            let want: Vec<f32> = candle_head(&net, &norm, &obs)
                .iter()
                .map(|v| v.clamp(-1.0, 1.0))
                .collect();
            let got = policy
                .act(&Context {
                    obs: &obs,
                    env: &env,
                })
                .unwrap();
            close(got.action(), &want);
        }
    }

    #[test]
    fn a_kinematic_policy_runs_the_same_through_tract() {
        round_trip_policy(kinematic_card("k", Role::Flat, None), None);
    }

    #[test]
    fn a_visual_policy_runs_the_same_through_tract() {
        let mut card = kinematic_card("v", Role::Flat, None);
        card.state_set = StateSet::Visual;
        card.depth = Some(DepthSize {
            width: 16,
            height: 16,
        });
        card.obs_len = 90 + 256;
        round_trip_policy(card, Some((16, 16)));
    }

    #[test]
    fn a_master_gives_the_same_logits_through_tract() {
        let dir = TempDir::new("export-master");
        let net = ActorCritic::new(
            90,
            None,
            ActionSpace::Discrete(3),
            &NetConfig::default(),
            0.0,
            5,
        )
        .unwrap();
        let norm = normalizer(90);
        let card = kinematic_card("m", Role::Master, None);
        let path = write_pair(dir.path(), &card, &to_onnx(&net, &norm).unwrap());
        let mut master = OnnxMaster::load(&path).unwrap();
        let obs = observation(90);
        close(
            &master.logits(&obs).unwrap(),
            &candle_head(&net, &norm, &obs),
        );
    }
}
