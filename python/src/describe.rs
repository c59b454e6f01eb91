//! `Description`: what a built environment is, for the Python spaces and attributes — the
//! same for a single env and for each env of a vector.

use pyo3::prelude::*;

use pirate_sim::env::StateSet;

use crate::core::Core;

/// What an environment observes and takes.
#[pyclass(module = "pirate_hrl._native", name = "Description", frozen, get_all)]
#[derive(Clone, Debug)]
pub struct Description {
    /// Length of an observation.
    pub obs_len: usize,
    /// What an action is: `continuous` (12 set-points), `skill` (a master's skill index) or
    /// `skill_and_action` (HRL SIMUL: the index, then 12 set-points).
    pub action_kind: &'static str,
    /// `"kinematic"` or `"visual"`.
    pub state_set: &'static str,
    /// The frame of the kinematic poses: `"world"` or `"robot"`.
    pub frame: &'static str,
    /// The depth camera's `(width, height)`.
    pub depth_size: (usize, usize),
    /// The scenario's name or path.
    pub scenario: String,
    /// The Rust environment's configuration (`pirate_sim::env::EnvConfig`) as JSON.
    pub config_json: String,
}

impl Description {
    /// The description of `core`.
    pub fn of(core: &Core) -> Self {
        let config = core.config();
        Self {
            obs_len: core.observation_len(),
            action_kind: core.action().name(),
            state_set: match config.state_set {
                StateSet::Kinematic => "kinematic",
                StateSet::Visual => "visual",
            },
            frame: config.frame.name(),
            depth_size: (config.camera.width, config.camera.height),
            scenario: core.scenario().to_string(),
            config_json: serde_json::to_string(config).expect("an EnvConfig serialises"),
        }
    }
}
