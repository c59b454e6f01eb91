//! Proprioceptive readings taken from the physics state: encoders, IMU, wheel contact forces.

use crate::robot::layout::{NUM_JOINTS, NUM_WHEELS};
use crate::world::World;
use rapier3d::math::Real;

/// A wheel counts as pressed on the wall above this normal force (N).
pub const CONTACT_THRESHOLD_N: Real = 1.0;

/// Normal contact force between each wheel and the pipe wall (N), from the last physics step.
pub fn wheel_normal_forces(world: &World) -> [Real; NUM_WHEELS] {
    let dt = world.config.dt;
    std::array::from_fn(|i| {
        let c = world.robot.handles.wheel_colliders[i];
        let impulse: Real = world
            .physics
            .narrow_phase
            .contact_pairs_with(c)
            .flat_map(|pair| pair.manifolds().iter())
            .flat_map(|m| m.points.iter())
            .map(|p| p.data.impulse)
            .sum();
        impulse / dt
    })
}

/// Whether the front V (w1..w3) and the rear V (w4..w6) have all three wheels on the wall.
pub fn clamp_state(forces: &[Real; NUM_WHEELS]) -> [bool; 2] {
    let pressed = |r: std::ops::Range<usize>| forces[r].iter().all(|f| *f > CONTACT_THRESHOLD_N);
    [pressed(0..3), pressed(3..6)]
}

/// Joint positions J1..J6 (rad).
pub fn joint_positions(world: &World) -> [Real; NUM_JOINTS] {
    std::array::from_fn(|j| world.robot.joint_angle(&world.physics.bodies, j))
}

/// Joint speeds J1..J6 (rad/s).
pub fn joint_speeds(world: &World) -> [Real; NUM_JOINTS] {
    std::array::from_fn(|j| world.robot.joint_speed(&world.physics.bodies, j))
}

/// Wheel spin speeds w1..w6 (rad/s), positive drives forward.
pub fn wheel_speeds(world: &World) -> [Real; NUM_WHEELS] {
    std::array::from_fn(|w| world.robot.wheel_speed(w))
}
