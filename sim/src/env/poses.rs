//! The pose blocks of the kinematic observation (links and wheels), in world coordinates or
//! in the robot's own frame ([`Frame`]); see [`super::layout`] for what each slot holds.

use rand_chacha::ChaCha8Rng;
use rapier3d::math::{Real, Rotation, Vector};

use super::layout::Frame;
use crate::sensors::{noise, NoiseConfig};
use crate::world::World;

/// Appends `values` to `obs` with Gaussian noise of deviation `std`.
pub(super) fn noisy(obs: &mut Vec<Real>, values: &mut [Real], std: Real, rng: &mut ChaCha8Rng) {
    noise::add(values, std, rng);
    obs.extend_from_slice(values);
}

/// Appends the pose blocks of `frame` for the robot in `w`.
pub(super) fn append(
    frame: Frame,
    w: &World,
    obs: &mut Vec<Real>,
    n: &NoiseConfig,
    rng: &mut ChaCha8Rng,
) {
    match frame {
        Frame::World => world_frame(w, obs, n, rng),
        Frame::Robot => robot_frame(w, obs, n, rng),
    }
}

/// M1..M6 orientations and positions, then w1..w6 positions, in world coordinates.
fn world_frame(w: &World, obs: &mut Vec<Real>, n: &NoiseConfig, rng: &mut ChaCha8Rng) {
    let handles = &w.robot.handles;
    let mut quats = Vec::with_capacity(4 * handles.modules.len());
    let mut positions = Vec::with_capacity(3 * handles.modules.len());
    for h in handles.modules {
        let p = w.pose(h);
        quats.extend_from_slice(&p.rotation.to_array());
        positions.extend_from_slice(&p.translation.to_array());
    }
    noisy(obs, &mut quats, n.orientation, rng);
    noisy(obs, &mut positions, n.position, rng);
    let mut wheels: Vec<Real> = handles
        .wheels
        .iter()
        .flat_map(|h| w.pose(*h).translation.to_array())
        .collect();
    noisy(obs, &mut wheels, n.position, rng);
}

/// Gravity and M1's velocity in M1's frame, M2..M6 orientations and positions relative to
/// M1, then w1..w6 positions in M1's frame.
fn robot_frame(w: &World, obs: &mut Vec<Real>, n: &NoiseConfig, rng: &mut ChaCha8Rng) {
    let handles = &w.robot.handles;
    let front = w.pose(handles.modules[0]);
    let to_front = front.rotation.inverse();
    let local = |p: Vector| to_front * (p - front.translation);
    let mut gravity = (to_front * Vector::NEG_Z).to_array();
    noisy(obs, &mut gravity, n.orientation, rng);
    let velocity = w.physics.bodies[handles.modules[0]].linvel();
    noisy(obs, &mut (to_front * velocity).to_array(), n.position, rng);
    let rest = &handles.modules[1..];
    let mut quats = Vec::with_capacity(4 * rest.len());
    let mut positions = Vec::with_capacity(3 * rest.len());
    for h in rest {
        let p = w.pose(*h);
        quats.extend_from_slice(&canonical(to_front * p.rotation).to_array());
        positions.extend_from_slice(&local(p.translation).to_array());
    }
    noisy(obs, &mut quats, n.orientation, rng);
    noisy(obs, &mut positions, n.position, rng);
    let mut wheels: Vec<Real> = handles
        .wheels
        .iter()
        .flat_map(|h| local(w.pose(*h).translation).to_array())
        .collect();
    noisy(obs, &mut wheels, n.position, rng);
}

/// The quaternion of `q`'s rotation with a non-negative w (q and −q are the same rotation;
/// one sign keeps nearby orientations near in the observation).
fn canonical(q: Rotation) -> Rotation {
    if q.w < 0.0 {
        -q
    } else {
        q
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::RobotParams;
    use crate::scenario;
    use crate::world::{PhysicsConfig, StartPose};
    use rand::SeedableRng;
    use rapier3d::math::Pose;

    fn blocks(frame: Frame, w: &World) -> Vec<Real> {
        let mut obs = Vec::new();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        append(frame, w, &mut obs, &NoiseConfig::default(), &mut rng);
        obs
    }

    /// The robot, rolled and moving, in a straight pipe.
    fn world() -> World {
        let network = scenario::find("straight-2m").unwrap().network(0);
        let start = StartPose {
            s_front: 0.8,
            roll: 0.7,
            clamped: true,
        };
        let mut w = World::new(
            network,
            RobotParams::default(),
            PhysicsConfig::default(),
            start,
        );
        let handles: Vec<_> = w.robot.bodies().collect();
        for h in handles {
            w.physics.bodies[h].set_linvel(Vector::new(0.1, 0.02, -0.03), false);
        }
        w
    }

    #[test]
    fn the_robot_frame_does_not_change_when_the_whole_robot_turns_about_gravity() {
        let mut w = world();
        let before = (blocks(Frame::Robot, &w), blocks(Frame::World, &w));
        let yaw = Rotation::from_rotation_z(1.2);
        let shift = Vector::new(0.3, -1.0, 0.0);
        let handles: Vec<_> = w.robot.bodies().collect();
        for h in handles {
            let body = &mut w.physics.bodies[h];
            let p = *body.position();
            let turned = Pose::from_parts(yaw * p.translation + shift, yaw * p.rotation);
            let v = yaw * body.linvel();
            body.set_position(turned, false);
            body.set_linvel(v, false);
        }
        let after = (blocks(Frame::Robot, &w), blocks(Frame::World, &w));
        let pose_blocks = &super::super::layout::KINEMATIC_ROBOT[2..7];
        assert_eq!(
            before.0.len(),
            pose_blocks.iter().map(|b| b.len).sum::<usize>()
        );
        for (k, (a, b)) in before.0.iter().zip(&after.0).enumerate() {
            assert!(
                (a - b).abs() < 1e-4,
                "robot-frame value {k}: {a} became {b}"
            );
        }
        let moved = before
            .1
            .iter()
            .zip(&after.1)
            .filter(|(a, b)| (*a - *b).abs() > 0.01);
        assert!(moved.count() > 20, "world coordinates do change");
        let gravity = &before.0[..3];
        assert!((gravity.iter().map(|g| g * g).sum::<Real>() - 1.0).abs() < 1e-4);
    }
}
