//! Optional Gaussian sensor noise, one standard deviation per channel.

use rand::Rng;
use rand_distr::{Distribution, Normal};
use rapier3d::math::Real;
use serde::{Deserialize, Serialize};

/// Standard deviations of additive Gaussian noise per observation channel (0 = exact).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NoiseConfig {
    /// Joint encoders (rad).
    pub joint_position: Real,
    /// Joint speeds (rad/s).
    pub joint_velocity: Real,
    /// IMU orientation quaternion components.
    pub orientation: Real,
    /// Link and wheel positions (m).
    pub position: Real,
    /// Wheel speeds (rad/s).
    pub wheel_velocity: Real,
    /// Normalised depth pixels (result clamped to [0, 1]).
    pub depth: Real,
}

/// Why a noise configuration is refused.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum NoiseError {
    /// A channel's standard deviation is negative or not a number.
    #[error("noise.{channel} must be a non-negative number, got {value}")]
    Deviation {
        /// The channel's field name.
        channel: &'static str,
        /// The deviation given.
        value: Real,
    },
}

impl NoiseConfig {
    /// The same relative level on every channel: `level` × a typical sensor error.
    pub fn scaled(level: Real) -> Self {
        Self {
            joint_position: 0.01 * level,
            joint_velocity: 0.05 * level,
            orientation: 0.01 * level,
            position: 0.005 * level,
            wheel_velocity: 0.1 * level,
            depth: 0.02 * level,
        }
    }

    /// Checks every deviation is finite and non-negative.
    pub fn validate(&self) -> Result<(), NoiseError> {
        let all = [
            ("joint_position", self.joint_position),
            ("joint_velocity", self.joint_velocity),
            ("orientation", self.orientation),
            ("position", self.position),
            ("wheel_velocity", self.wheel_velocity),
            ("depth", self.depth),
        ];
        for (channel, value) in all {
            if !(value.is_finite() && value >= 0.0) {
                return Err(NoiseError::Deviation { channel, value });
            }
        }
        Ok(())
    }
}

/// Adds N(0, std²) to every value (nothing when `std` is 0).
pub fn add(values: &mut [Real], std: Real, rng: &mut impl Rng) {
    if std <= 0.0 {
        return;
    }
    let Ok(normal) = Normal::new(0.0, std) else {
        return;
    };
    for v in values {
        *v += normal.sample(rng);
    }
}
