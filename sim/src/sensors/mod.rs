//! Sensors of the robot: the depth camera (encoders and IMU read the physics state directly).

pub mod depth;

pub use depth::{DepthCamera, DepthCameraConfig, DepthScene};
