//! Sensors of the robot: the depth camera, encoders, IMU and wheel contact forces.

pub mod depth;
pub mod noise;
pub mod readings;

pub use depth::{DepthCamera, DepthCameraConfig, DepthCameraError, DepthScene};
pub use noise::{NoiseConfig, NoiseError};
