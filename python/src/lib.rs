//! `pirate_hrl._native`: the PIRATE environment for Python. The Rust environments of
//! `pirate-learn` (flat and skill `PipeEnv`, `MasterEnv`) behind one [`core::Core`], a
//! vector of them stepped on Rust threads ([`vector::VecCore`]), and the checks of
//! `policies/ONNX.md` for exported models. The Gymnasium classes are the Python package
//! around this module (`python/pirate_hrl/`).

pub mod action;
pub mod convert;
pub mod core;
pub mod defaults;
pub mod describe;
pub mod error;
pub mod layout;
pub mod model;
pub mod py_env;
pub mod py_vector;
pub mod render;
pub mod seeds;
pub mod shared;
pub mod skills;
pub mod spec;
pub mod vector;

/// The PIRATE environment in Rust (rapier3d), for the `pirate_hrl` package.
#[pyo3::pymodule]
mod _native {
    use pyo3::prelude::*;

    use pirate_policies::registry;
    use pirate_policies::skill::Skill;
    use pirate_sim::env::{Frame, StateSet};
    use pirate_sim::robot::ACTUATOR_NAMES;
    use pirate_sim::scenario::bundled_names;

    #[pymodule_export]
    use crate::describe::Description;
    #[pymodule_export]
    use crate::error::ResetNeeded;
    #[pymodule_export]
    use crate::py_env::NativeEnv;
    #[pymodule_export]
    use crate::py_vector::NativeVectorEnv;

    /// The fingerprint of the sources this module was built from.
    #[pymodule_export]
    const SOURCE_FINGERPRINT: &str = env!("PIRATE_SOURCE_FINGERPRINT");

    /// The blocks of an observation: `(name, length, low, high)` in order; `frame` is the
    /// kinematic poses' frame, `"world"` (the default) or `"robot"`.
    #[pyfunction]
    #[pyo3(signature = (state_set, pixels, frame = "world"))]
    fn observation_blocks(
        state_set: &str,
        pixels: usize,
        frame: &str,
    ) -> PyResult<Vec<(&'static str, usize, f32, f32)>> {
        let frame = match frame {
            "world" => Frame::World,
            "robot" => Frame::Robot,
            other => {
                return Err(pyo3::exceptions::PyValueError::new_err(format!(
                    "frame must be \"world\" or \"robot\", got {other:?}"
                )))
            }
        };
        let set = match state_set {
            "kinematic" => StateSet::Kinematic,
            "visual" => StateSet::Visual,
            other => {
                return Err(pyo3::exceptions::PyValueError::new_err(format!(
                    "state_set must be \"kinematic\" or \"visual\", got {other:?}"
                )))
            }
        };
        Ok(crate::layout::blocks(set, frame, pixels))
    }

    /// The actuators in action order (`w1`..`w6`, `J1`..`J6`).
    #[pyfunction]
    fn actuator_names() -> Vec<&'static str> {
        ACTUATOR_NAMES.to_vec()
    }

    /// The skills in the master's action order.
    #[pyfunction]
    fn skill_names() -> Vec<&'static str> {
        Skill::ALL.iter().map(|s| s.name()).collect()
    }

    /// The bundled scenarios' names.
    #[pyfunction]
    fn scenario_names() -> Vec<&'static str> {
        bundled_names()
    }

    /// The models directory agents are read from (`$PIRATE_MODELS_DIR` or the repository's
    /// `policies/models/`).
    #[pyfunction]
    fn models_dir() -> String {
        registry::models_dir().display().to_string()
    }

    /// Loads the model a card describes exactly as `pirate eval` will (the checks of
    /// `policies/ONNX.md`, then a plan); returns its role, or raises `ValueError` naming what
    /// does not fit.
    #[pyfunction]
    fn check_model(py: Python<'_>, card_path: std::path::PathBuf) -> PyResult<&'static str> {
        Ok(py.detach(|| crate::model::check(&card_path))?)
    }
}
