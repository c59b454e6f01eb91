//! Where the robot starts in a pipe network: its posture and the pose of its robot frame.
//!
//! In straight pipe the robot starts straight or clamped with M3/M4 along one wall. When its
//! span overlaps a bend it starts as a chain threaded along the centerline, in the bend's
//! plane, so no body starts inside a wall.

use super::build::{part_poses, Posture};
use super::params::RobotParams;
use crate::pipe::{PipeNetwork, SegmentShape};
use rapier3d::prelude::*;

/// A start: the joint angles and the world pose of the robot frame (J3 on the M3/M4 axis).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    /// Joint angles J1..J6.
    pub posture: Posture,
    /// Pose of the robot frame in the world.
    pub base: Pose,
}

/// Places the robot with the front of w1 at arclength `s_front`.
///
/// `roll` (rad, about the pipe axis; 0 puts the apex wheels up) and `clamped` apply in
/// straight pipe. In a bend the bend fixes the roll (the bending plane is the bend's plane,
/// apex wheels on the inside) and the robot starts unclamped, following the centerline.
pub fn place(
    network: &PipeNetwork,
    params: &RobotParams,
    s_front: Real,
    roll: Real,
    clamped: bool,
) -> Placement {
    let s_rear = s_front - params.length();
    match bend_overlapping(network, s_rear, s_front) {
        Some(inward) => along_centerline(network, params, s_front, inward),
        None => straight(network, params, s_front, roll, clamped),
    }
}

/// The inward normal (towards the centre of curvature) of the first bend overlapping the
/// arclength span `[s0, s1]`, if any.
fn bend_overlapping(network: &PipeNetwork, s0: Real, s1: Real) -> Option<Vector> {
    network
        .segments()
        .iter()
        .filter(|seg| matches!(seg.shape, SegmentShape::Bend { .. }))
        .find(|seg| seg.s_start < s1 && seg.s_end() > s0)
        .map(|seg| seg.pose.rotation * Vector::Z)
}

fn straight(
    network: &PipeNetwork,
    params: &RobotParams,
    s_front: Real,
    roll: Real,
    clamped: bool,
) -> Placement {
    let posture = if clamped {
        Posture::clamped(params, network.diameter)
    } else {
        Posture::straight()
    };
    let parts = part_poses(params, &posture);
    let frame = network.frame_at(s_front - parts.front_x);
    let rot = frame.rotation * Rotation::from_axis_angle(Vector::X, roll);
    let drop = network.radius() - params.wheel_reach();
    let base = Pose::from_parts(frame.origin - (rot * Vector::Z) * drop, rot);
    Placement { posture, base }
}

/// Threads the chain nose → J1 → J2 → J4 → J5 → tail along the centerline (M3 and M4 are
/// one rigid piece: J3 only twists), then reads the bending angles off the chords.
fn along_centerline(
    network: &PipeNetwork,
    params: &RobotParams,
    s_front: Real,
    inward: Vector,
) -> Placement {
    let links = [
        params.nose_length,
        params.apex_length,
        2.0 * params.middle_length,
        params.apex_length,
        params.nose_length,
    ];
    let mut s = s_front - params.wheel_radius;
    let mut points = [network.frame_at(s).origin; 6];
    for (k, len) in links.iter().enumerate() {
        s = chord_back(network, s, *len);
        points[k + 1] = network.frame_at(s).origin;
    }
    let [nose, j1, j2, j4, j5, tail] = points;
    let x = (j2 - j4).normalize();
    let z = (inward - x * inward.dot(x)).normalize_or(Vector::Z);
    let y = z.cross(x);
    // Elevation of a link (rear → front) in the robot's x-z plane.
    let elevation = |rear: Vector, front: Vector| {
        let d = front - rear;
        d.dot(z).atan2(d.dot(x))
    };
    let q2 = elevation(j2, j1);
    let e1 = elevation(j1, nose);
    let q4 = -elevation(j5, j4);
    let e6 = elevation(tail, j5);
    let posture = Posture {
        joints: [q2 - e1, q2, 0.0, q4, e6 + q4, 0.0],
    };
    let rot = Rotation::from_mat3(&rapier3d::math::Matrix::from_cols(x, y, z));
    let base = Pose::from_parts((j2 + j4) * 0.5, rot);
    Placement { posture, base }
}

/// The arclength behind `s` whose centerline point is `len` away in a straight line.
fn chord_back(network: &PipeNetwork, s: Real, len: Real) -> Real {
    let p = network.frame_at(s).origin;
    let (mut near, mut far) = (s - len, s - 3.0 * len);
    for _ in 0..40 {
        let mid = 0.5 * (near + far);
        if (network.frame_at(mid).origin - p).length() < len {
            near = mid;
        } else {
            far = mid;
        }
    }
    0.5 * (near + far)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pipe::SegmentSpec;

    fn bend_net() -> PipeNetwork {
        PipeNetwork::new(
            0.1,
            vec![
                SegmentSpec::Straight { length: 1.0 },
                SegmentSpec::Bend {
                    radius_d: 1.0,
                    direction_deg: 90.0,
                },
                SegmentSpec::Straight { length: 1.0 },
            ],
        )
    }

    #[test]
    fn a_chain_in_a_bend_keeps_every_part_inside_the_pipe() {
        let net = bend_net();
        let p = RobotParams::default();
        let bend = &net.segments()[1];
        let s_front = bend.s_start + 0.5 * bend.length();
        let placed = place(&net, &p, s_front, 0.0, true);
        let parts = part_poses(&p, &placed.posture);
        for pose in parts.modules.iter().chain(parts.wheels.iter()) {
            let world = placed.base * *pose;
            let lateral = net.project(world.translation).lateral;
            assert!(lateral + p.body_radius < net.radius(), "lateral {lateral}");
        }
        let nose = placed.base.transform_point(parts.wheels[0].translation);
        let s_nose = net.project(nose).s;
        assert!(
            (s_nose - s_front).abs() < 0.03,
            "nose at {s_nose}, front {s_front}"
        );
        assert!(placed.posture.joints.iter().all(|q| q.abs() < 1.2));
    }

    #[test]
    fn scenarios_leave_room_for_the_whole_robot() {
        assert!(RobotParams::default().length() <= crate::scenario::ROBOT_LENGTH_M);
    }

    #[test]
    fn a_chain_in_straight_pipe_would_be_straight() {
        let net = PipeNetwork::new(0.1, vec![SegmentSpec::Straight { length: 2.0 }]);
        let placed = along_centerline(&net, &RobotParams::default(), 1.5, Vector::Z);
        assert!(placed.posture.joints.iter().all(|q| q.abs() < 1e-4));
    }
}
