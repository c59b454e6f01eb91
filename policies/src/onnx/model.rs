//! Loading an ONNX file into a runnable tract plan for a batch of one, and running it.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

use tract_onnx::prelude::{
    tvec, DatumExt, Framework, InferenceModelExt, IntoRunnable, IntoTValue, OutletId, TVec, Tensor,
    TractResult, TypedSimpleState,
};

use super::card::{ModelCard, Role};
use super::contract::{self, ContractError};
use super::error::{OnnxError, TractFailure};
use crate::policy::PolicyError;
use pirate_sim::env::StateSet;

/// A model checked against the contract and optimised for one observation at a time.
pub struct OnnxModel {
    path: PathBuf,
    name: String,
    role: Role,
    obs_len: usize,
    kinematic: bool,
    state: TypedSimpleState,
}

impl std::fmt::Debug for OnnxModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("OnnxModel")
            .field("path", &self.path)
            .field("name", &self.name)
            .field("role", &self.role)
            .field("obs_len", &self.obs_len)
            .finish_non_exhaustive()
    }
}

/// Runs a tract step, turning both its errors and its panics into a [`TractFailure`]: a
/// malformed file must be refused, never take the process down.
fn guarded<T>(f: impl FnOnce() -> TractResult<T>) -> Result<T, TractFailure> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(e)) => Err(TractFailure::Error(format!("{e:#}"))),
        Err(panic) => {
            let what = panic
                .downcast_ref::<String>()
                .map(String::as_str)
                .or_else(|| panic.downcast_ref::<&str>().copied())
                .unwrap_or("no message");
            Err(TractFailure::Panic(what.to_string()))
        }
    }
}

impl OnnxModel {
    /// Reads the model at `path`, checks it against the contract for `card` (input length,
    /// outputs by name and shape), then optimises it into a plan for a batch of one.
    pub fn load(path: impl AsRef<Path>, card: &ModelCard) -> Result<Self, OnnxError> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|source| OnnxError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        if bytes.is_empty() {
            return Err(OnnxError::Empty {
                path: path.to_path_buf(),
            });
        }
        let contract_error = |problem: ContractError| OnnxError::Contract {
            path: path.to_path_buf(),
            problem,
        };
        let tract_error = |stage: &'static str| {
            move |failure: TractFailure| OnnxError::Tract {
                path: path.to_path_buf(),
                stage,
                failure,
            }
        };
        let onnx = tract_onnx::onnx();
        let proto =
            guarded(|| onnx.proto_model_for_read(&mut bytes.as_slice())).map_err(|problem| {
                OnnxError::Parse {
                    path: path.to_path_buf(),
                    problem,
                }
            })?;
        let graph = proto.graph.as_ref().ok_or_else(|| OnnxError::NoGraph {
            path: path.to_path_buf(),
        })?;
        contract::check_graph(graph, card.role, card.obs_len).map_err(contract_error)?;

        let dir = path.parent().and_then(Path::to_str);
        let parsed = guarded(|| onnx.parse(&proto, dir)).map_err(tract_error("build the graph"))?;
        if !parsed.unresolved_inputs.is_empty() {
            return Err(contract_error(ContractError::Unresolved {
                names: parsed.unresolved_inputs.clone(),
            }));
        }
        let outputs: Vec<OutletId> = contract::outputs_for(card.role)
            .iter()
            .map(|(name, _)| {
                parsed
                    .outlets_by_name
                    .get(*name)
                    .copied()
                    .ok_or_else(|| contract_error(ContractError::NoOutlet { name }))
            })
            .collect::<Result<_, _>>()?;
        let mut model = parsed.model;
        let obs_len = card.obs_len;
        let typed = guarded(|| {
            model.select_output_outlets(&outputs)?;
            model
                .with_input_fact(0, f32::fact([1, obs_len]).into())?
                .into_typed()
        })
        .map_err(tract_error("infer shapes"))?;
        contract::check_typed(&typed, card.role).map_err(contract_error)?;
        let state = guarded(|| typed.into_optimized()?.into_runnable()?.spawn())
            .map_err(tract_error("optimise"))?;
        Ok(Self {
            path: path.to_path_buf(),
            name: card.name.clone(),
            role: card.role,
            obs_len,
            kinematic: card.state_set == StateSet::Kinematic,
            state,
        })
    }

    /// Loads the card at `card_path` and the `.onnx` beside it, refusing a card whose role
    /// `accepts` rejects (`want` says what the caller asked for, for the error).
    pub fn load_card(
        card_path: impl AsRef<Path>,
        want: &'static str,
        accepts: impl Fn(Role) -> bool,
    ) -> Result<(ModelCard, Self), OnnxError> {
        let card_path = card_path.as_ref();
        let card = ModelCard::load(card_path)?;
        if !accepts(card.role) {
            return Err(OnnxError::Role {
                path: card_path.to_path_buf(),
                want,
                got: card.role.name(),
            });
        }
        let model = Self::load(ModelCard::model_path(card_path), &card)?;
        Ok((card, model))
    }

    /// The model file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The agent name from the card.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The role the model was checked for.
    pub fn role(&self) -> Role {
        self.role
    }

    /// The observation length the model reads.
    pub fn obs_len(&self) -> usize {
        self.obs_len
    }

    fn model_error(&self, message: String) -> PolicyError {
        PolicyError::Model {
            model: format!("{} ({})", self.name, self.path.display()),
            message,
        }
    }

    /// Runs the model on one observation; returns the role's outputs in
    /// [`contract::outputs_for`] order, each checked to be finite.
    ///
    /// A kinematic model also accepts a visual observation and reads its kinematic prefix
    /// (the visual layout starts with the kinematic values), so it can run in a visual env.
    pub fn run(&mut self, obs: &[f32]) -> Result<Vec<Vec<f32>>, PolicyError> {
        let obs = match obs.get(..self.obs_len) {
            Some(prefix) if self.kinematic => prefix,
            _ => obs,
        };
        if obs.len() != self.obs_len {
            return Err(PolicyError::ObservationLength {
                want: self.obs_len,
                got: obs.len(),
            });
        }
        let input = Tensor::from_shape(&[1, self.obs_len], obs)
            .map_err(|e| self.model_error(format!("{e:#}")))?;
        let state = &mut self.state;
        let values: TVec<_> = guarded(|| state.run(tvec![input.into_tvalue()]))
            .map_err(|e| self.model_error(e.to_string()))?;
        let wanted = contract::outputs_for(self.role);
        if values.len() != wanted.len() {
            return Err(self.model_error(format!(
                "yielded {} outputs, the contract wants {}",
                values.len(),
                wanted.len()
            )));
        }
        let mut out = Vec::with_capacity(values.len());
        for ((name, width), value) in wanted.iter().zip(values.iter()) {
            let data: Vec<f32> = value
                .try_as_plain_ram()
                .and_then(|v| v.as_slice::<f32>().map(<[f32]>::to_vec))
                .map_err(|e| self.model_error(format!("output `{name}`: {e:#}")))?;
            if data.len() != *width {
                return Err(self.model_error(format!(
                    "output `{name}` has {} values, the contract wants {width}",
                    data.len()
                )));
            }
            if let Some(i) = data.iter().position(|v| !v.is_finite()) {
                return Err(self.model_error(format!(
                    "output `{name}` is not finite at index {i} ({})",
                    data[i]
                )));
            }
            out.push(data);
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::onnx::testing::*;
    use tract_onnx::pb::ModelProto;

    fn flat_card() -> ModelCard {
        kinematic_card("m", Role::Flat, None)
    }

    fn heads() -> (Linear, Linear) {
        (Linear::new(90, 12, 1), Linear::new(90, 12, 2))
    }

    /// Writes `bytes` as `m.onnx` and returns the load error's message.
    fn refused_bytes(tag: &str, card: &ModelCard, bytes: &[u8]) -> String {
        let dir = TempDir::new(tag);
        let path = dir.path().join("m.onnx");
        std::fs::write(&path, bytes).unwrap();
        let m = OnnxModel::load(&path, card)
            .expect_err("the model should be refused")
            .to_string();
        assert!(m.contains("m.onnx"), "the message names the file: {m}");
        m
    }

    fn refused(tag: &str, card: &ModelCard, model: &ModelProto) -> String {
        use prost::Message;
        refused_bytes(tag, card, &model.encode_to_vec())
    }

    fn assert_has(m: &str, want: &str) {
        assert!(m.contains(want), "expected `{want}` in: {m}");
    }

    #[test]
    fn a_good_model_computes_its_graph() {
        let dir = TempDir::new("model-good");
        let (mean, log_std) = heads();
        let path = write_model(dir.path(), "m", &policy_model(90, &mean, &log_std));
        let mut model = OnnxModel::load(&path, &flat_card()).unwrap();
        assert_eq!((model.obs_len(), model.role()), (90, Role::Flat));
        let obs = observation(90);
        let out = model.run(&obs).unwrap();
        for (got, want) in out.iter().zip([mean.apply(&obs), log_std.apply(&obs)]) {
            assert_eq!(got.len(), 12);
            for (g, w) in got.iter().zip(&want) {
                assert!((g - w).abs() < 1e-5, "{got:?} vs {want:?}");
            }
        }
        let err = model.run(&obs[..89]).unwrap_err();
        assert_eq!(err, PolicyError::ObservationLength { want: 90, got: 89 });
    }

    #[test]
    fn a_master_model_loads_from_its_card() {
        let dir = TempDir::new("model-master");
        let logits = Linear::new(90, 3, 5);
        let card = kinematic_card("boss", Role::Master, None);
        let card_path = write_pair(dir.path(), &card, &master_model(90, &logits));
        let (loaded, mut model) =
            OnnxModel::load_card(&card_path, "a master", |r| r == Role::Master).unwrap();
        assert_eq!(loaded, card);
        assert_eq!(model.path(), dir.path().join("boss.onnx"));
        assert_eq!(model.name(), "boss");
        let obs = observation(90);
        let out = model.run(&obs).unwrap();
        assert_eq!(out.len(), 1);
        for (g, w) in out[0].iter().zip(logits.apply(&obs)) {
            assert!((g - w).abs() < 1e-5, "{:?}", out[0]);
        }
        let m = OnnxModel::load_card(&card_path, "a policy", Role::is_continuous)
            .unwrap_err()
            .to_string();
        assert_has(&m, "boss.json: role `master` cannot be loaded as a policy");
    }

    #[test]
    fn a_wrong_input_length_is_refused() {
        let lin = Linear::new(80, 12, 1);
        let m = refused(
            "model-input-len",
            &flat_card(),
            &policy_model(80, &lin, &lin),
        );
        assert_has(
            &m,
            "input `obs` has shape [batch, 80], the contract wants [batch, 90]",
        );
    }

    #[test]
    fn a_wrong_input_name_batch_or_type_is_refused() {
        let (mean, log_std) = heads();
        let mut model = policy_model(90, &mean, &log_std);
        let graph = model.graph.as_mut().unwrap();
        graph.input[0] = value("obs", Some(&[Dim::Fixed(4), Dim::Fixed(90)]));
        assert_has(
            &refused("model-batch", &flat_card(), &model),
            "input `obs` has shape [4, 90], the contract wants [batch, 90]",
        );
        let graph = model.graph.as_mut().unwrap();
        graph.input[0] = value("obs", None);
        assert_has(
            &refused("model-no-shape", &flat_card(), &model),
            "input `obs` declares no shape",
        );
        let graph = model.graph.as_mut().unwrap();
        graph.input[0] = value("x", Some(&batch_of(90)));
        assert_has(
            &refused("model-name", &flat_card(), &model),
            "input is named `x`, the contract wants one input `obs`",
        );
        let graph = model.graph.as_mut().unwrap();
        graph.input[0] = value("obs", Some(&batch_of(90)));
        if let Some(tract_onnx::pb::type_proto::Value::TensorType(t)) = graph.input[0]
            .r#type
            .as_mut()
            .and_then(|t| t.value.as_mut())
        {
            t.elem_type = tract_onnx::pb::tensor_proto::DataType::Int64 as i32;
        }
        assert_has(
            &refused("model-type", &flat_card(), &model),
            "input `obs` has element type int64",
        );
    }

    #[test]
    fn a_missing_output_is_refused() {
        let (mean, _) = heads();
        let model = model(linear_graph(&batch_of(90), &[("mean", &mean)]));
        let m = refused("model-missing", &flat_card(), &model);
        assert_has(
            &m,
            "output `log_std` is missing (the model has outputs `mean`)",
        );
        let master = kinematic_card("m", Role::Master, None);
        let m = refused("model-master-missing", &master, &model);
        assert_has(&m, "output `logits` is missing");
    }

    #[test]
    fn an_output_of_the_wrong_width_is_refused() {
        let (narrow, log_std) = (Linear::new(90, 10, 1), Linear::new(90, 12, 2));
        let model = policy_model(90, &narrow, &log_std);
        let m = refused("model-width", &flat_card(), &model);
        assert_has(
            &m,
            "output `mean` has shape [1, 10], the contract wants [batch, 12]",
        );

        let (mean, log_std) = heads();
        let mut model = policy_model(90, &mean, &log_std);
        model.graph.as_mut().unwrap().output[1] = value("log_std", Some(&batch_of(3)));
        let m = refused("model-declared-width", &flat_card(), &model);
        assert_has(
            &m,
            "output `log_std` has shape [batch, 3], the contract wants [batch, 12]",
        );
    }

    #[test]
    fn an_output_nothing_produces_is_refused() {
        let (mean, log_std) = heads();
        let mut model = policy_model(90, &mean, &log_std);
        model
            .graph
            .as_mut()
            .unwrap()
            .output
            .push(value("ghost", None));
        let m = refused("model-ghost", &flat_card(), &model);
        assert_has(&m, "output `ghost` is listed but no node produces it");
    }

    #[test]
    fn an_unknown_operator_is_refused() {
        let (mean, log_std) = heads();
        let mut model = policy_model(90, &mean, &log_std);
        model.graph.as_mut().unwrap().node[0].op_type = "Frobnicate".into();
        let m = refused("model-op", &flat_card(), &model);
        assert_has(&m, "tract cannot");
    }

    #[test]
    fn empty_and_random_files_are_refused() {
        assert_has(
            &refused_bytes("model-empty", &flat_card(), &[]),
            "the file is empty",
        );
        let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
        let noise: Vec<u8> = (0..4096)
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                (x >> 56) as u8
            })
            .collect();
        assert_has(
            &refused_bytes("model-noise", &flat_card(), &noise),
            "not an ONNX model",
        );
        let dir = TempDir::new("model-absent");
        let m = OnnxModel::load(dir.path().join("none.onnx"), &flat_card())
            .unwrap_err()
            .to_string();
        assert_has(&m, "none.onnx: cannot read");
    }
}
