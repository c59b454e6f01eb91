//! `NativeEnv`: one environment for the Python `gymnasium.Env` classes; every call runs with
//! the GIL released ([`Shared`]).

use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyTuple};

use crate::convert::{batch, f32_bytes, floats};
use crate::core::Core;
use crate::describe::Description;
use crate::render::depth_rgb;
use crate::shared::Shared;
use crate::spec::EnvSpec;

/// One PIRATE environment (flat, skill or master), built from a JSON spec.
#[pyclass(module = "pirate_hrl._native", name = "NativeEnv")]
pub struct NativeEnv {
    core: Shared<Core>,
    names_skill: bool,
}

#[pymethods]
impl NativeEnv {
    /// Builds the environment `spec` (JSON) describes; `ValueError` names a bad option.
    #[new]
    fn new(py: Python<'_>, spec: &str) -> PyResult<Self> {
        let spec = EnvSpec::from_json(spec)?;
        let core = py.detach(|| Core::new(&spec))?;
        Ok(Self {
            names_skill: core.action().names_skill(),
            core: Shared::new(core),
        })
    }

    /// Starts an episode with `seed` (or the next seed of the env's stream); the batch tuple
    /// of one transition.
    #[pyo3(signature = (seed=None))]
    fn reset<'py>(&self, py: Python<'py>, seed: Option<u64>) -> PyResult<Bound<'py, PyTuple>> {
        let t = self.core.run(py, |c| c.reset(seed))?;
        batch(py, &[t], self.names_skill)
    }

    /// One step with `action`, the bytes of float32 values; the batch tuple of one
    /// transition.
    fn step<'py>(&self, py: Python<'py>, action: &[u8]) -> PyResult<Bound<'py, PyTuple>> {
        let values = floats(action)?;
        let t = self.core.run(py, |c| c.step(&values))?;
        batch(py, &[t], self.names_skill)
    }

    /// The current depth image (float32 bytes, row-major, row 0 on top, in [0, 1]).
    fn depth_image<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        let depth = self.core.run(py, |c| c.depth_image())?;
        Ok(PyBytes::new(py, &f32_bytes(depth)))
    }

    /// The current depth image as RGB bytes, `height × width × 3`.
    fn render_rgb<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        let depth = self.core.run(py, |c| c.depth_image())?;
        Ok(PyBytes::new(py, &depth_rgb(&depth)))
    }

    /// What this environment observes and takes.
    fn describe(&self, py: Python<'_>) -> PyResult<Description> {
        self.core.run(py, |c| Ok(Description::of(c)))
    }
}
