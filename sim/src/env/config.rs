//! Environment settings: state set, control period, reward weights, noise, camera, physics.

use super::layout::{Frame, StateSet};
use crate::robot::params::RobotParamsError;
use crate::robot::RobotParams;
use crate::sensors::{DepthCameraConfig, DepthCameraError, NoiseConfig, NoiseError};
use crate::world::PhysicsConfig;
use rapier3d::math::Real;
use serde::{Deserialize, Serialize};

/// Weights of the reward terms; progress is the paper's Eq. 2, the others its auxiliary terms.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RewardWeights {
    /// Weight of the progress term d_t − d_{t−1} (m).
    pub progress: Real,
    /// Weight of the clamping term: the fraction of Vs with all three wheels on the wall.
    pub clamping: Real,
    /// Weight of the camera-alignment term: cosine between camera axis and pipe ahead.
    pub camera_alignment: Real,
}

impl Default for RewardWeights {
    fn default() -> Self {
        Self {
            progress: 1.0,
            clamping: 0.0,
            camera_alignment: 0.0,
        }
    }
}

/// Everything that configures an [`super::Env`] apart from the scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EnvConfig {
    /// Kinematic or visual observations.
    pub state_set: StateSet,
    /// The frame of the kinematic poses: world coordinates or the robot's own.
    pub frame: Frame,
    /// Control period (s): one `step` advances this much simulated time.
    pub control_dt: Real,
    /// Step limit; `None` takes the scenario's `episode.max_steps`.
    pub max_steps: Option<u32>,
    /// Reward weights.
    pub reward: RewardWeights,
    /// Sensor noise.
    pub noise: NoiseConfig,
    /// Depth camera.
    pub camera: DepthCameraConfig,
    /// Robot parameters.
    pub robot: RobotParams,
    /// Physics settings.
    pub physics: PhysicsConfig,
}

impl Default for EnvConfig {
    fn default() -> Self {
        Self {
            state_set: StateSet::Kinematic,
            frame: Frame::World,
            control_dt: 0.05,
            max_steps: None,
            reward: RewardWeights::default(),
            noise: NoiseConfig::default(),
            camera: DepthCameraConfig::default(),
            robot: RobotParams::default(),
            physics: PhysicsConfig::default(),
        }
    }
}

impl EnvConfig {
    /// Physics substeps per control step.
    pub fn substeps(&self) -> usize {
        (self.control_dt / self.physics.dt).round().max(1.0) as usize
    }

    /// Checks the configuration; names the first bad field.
    pub fn validate(&self) -> Result<(), EnvError> {
        if !(self.control_dt.is_finite() && self.control_dt > 0.0) {
            return Err(EnvError::ControlDt(self.control_dt));
        }
        if !(self.physics.dt.is_finite()
            && self.physics.dt > 0.0
            && self.physics.dt <= self.control_dt)
        {
            return Err(EnvError::PhysicsDt);
        }
        self.noise.validate()?;
        self.camera.validate()?;
        self.robot.validate()?;
        Ok(())
    }
}

/// Why an environment configuration is refused; each message names the field.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum EnvError {
    /// The control period is not positive.
    #[error("control_dt must be positive, got {0}")]
    ControlDt(Real),
    /// The physics step is not positive or longer than the control period.
    #[error("physics.dt must be positive and at most control_dt")]
    PhysicsDt,
    /// A noise deviation is wrong.
    #[error(transparent)]
    Noise(#[from] NoiseError),
    /// The depth camera is misconfigured.
    #[error("camera: {0}")]
    Camera(#[from] DepthCameraError),
    /// A robot parameter is wrong.
    #[error(transparent)]
    Robot(#[from] RobotParamsError),
}
