//! `NativeVectorEnv`: `n` environments stepped on Rust threads for the Python
//! `gymnasium.vector.VectorEnv`, with the GIL released ([`Shared`]); `VecCore` has the
//! autoreset semantics.

use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::convert::{batch, floats};
use crate::describe::Description;
use crate::shared::Shared;
use crate::spec::EnvSpec;
use crate::vector::VecCore;

/// `n` PIRATE environments of one spec, stepped together.
#[pyclass(module = "pirate_hrl._native", name = "NativeVectorEnv")]
pub struct NativeVectorEnv {
    envs: Shared<VecCore>,
    names_skill: bool,
}

#[pymethods]
impl NativeVectorEnv {
    /// `num_envs` environments of `spec` (JSON) on `threads` threads.
    #[new]
    fn new(py: Python<'_>, spec: &str, num_envs: usize, threads: usize) -> PyResult<Self> {
        let spec = EnvSpec::from_json(spec)?;
        let envs = py.detach(|| VecCore::new(&spec, num_envs, threads))?;
        Ok(Self {
            names_skill: envs.cores()[0].action().names_skill(),
            envs: Shared::new(envs),
        })
    }

    /// Resets env `i` with `seeds[i]` (`None`: its stream's next seed); the batch tuple.
    fn reset<'py>(
        &self,
        py: Python<'py>,
        seeds: Vec<Option<u64>>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let out = self.envs.run(py, |v| v.reset(&seeds))?;
        batch(py, &out, self.names_skill)
    }

    /// Steps every env with its row of `actions` (float32 bytes, `n × width`); the batch
    /// tuple.
    fn step<'py>(&self, py: Python<'py>, actions: &[u8]) -> PyResult<Bound<'py, PyTuple>> {
        let values = floats(actions)?;
        let out = self.envs.run(py, |v| v.step(&values))?;
        batch(py, &out, self.names_skill)
    }

    /// What each environment observes and takes.
    fn describe(&self, py: Python<'_>) -> PyResult<Description> {
        self.envs.run(py, |v| Ok(Description::of(&v.cores()[0])))
    }
}
