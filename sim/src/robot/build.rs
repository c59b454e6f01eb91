//! Puts the robot's bodies, colliders and joints into a rapier world.

use super::layout::{NUM_JOINTS, NUM_MODULES, NUM_WHEELS};
use super::params::RobotParams;
use rapier3d::prelude::*;

/// Collision group of the robot's colliders.
pub const ROBOT_GROUP: Group = Group::GROUP_1;
/// Collision group of the pipe walls.
pub const PIPE_GROUP: Group = Group::GROUP_2;

/// The joint angles that shape the robot (rad, positive closes a V).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Posture {
    /// J1..J6 angles.
    pub joints: [Real; NUM_JOINTS],
}

impl Posture {
    /// All joints straight.
    pub fn straight() -> Self {
        Self {
            joints: [0.0; NUM_JOINTS],
        }
    }

    /// Both Vs clamped for a straight pipe of inner diameter `diameter` (straight if impossible).
    pub fn clamped(params: &RobotParams, diameter: Real) -> Self {
        let Some((outer, inner)) = params.clamp_angles(diameter) else {
            return Self::straight();
        };
        Self {
            joints: [outer, inner, 0.0, inner, outer, 0.0],
        }
    }
}

/// A revolute joint between two bodies with its axis in body 1's frame.
#[derive(Clone, Copy, Debug)]
pub struct JointInfo {
    /// The rapier joint.
    pub handle: ImpulseJointHandle,
    /// The body in front.
    pub body1: RigidBodyHandle,
    /// The body behind (or the wheel / camera carried).
    pub body2: RigidBodyHandle,
    /// Unit axis in body 1's local frame; positive rotation about it is the positive angle.
    pub axis: Vector,
}

/// Handles of everything that makes up the robot in the world.
#[derive(Clone, Debug)]
pub struct RobotHandles {
    /// Module links M1..M6, front to back.
    pub modules: [RigidBodyHandle; NUM_MODULES],
    /// Wheels w1..w6.
    pub wheels: [RigidBodyHandle; NUM_WHEELS],
    /// Colliders of the wheels, for contact-force readings.
    pub wheel_colliders: [ColliderHandle; NUM_WHEELS],
    /// The camera head on J6.
    pub camera: RigidBodyHandle,
    /// Joints J1..J6.
    pub joints: [JointInfo; NUM_JOINTS],
    /// Wheel axles w1..w6.
    pub axles: [JointInfo; NUM_WHEELS],
}

/// Local pose of every part in the robot frame (origin at J3 on the M3/M4 axis, x forward,
/// z towards the apex wheels), for a given posture; also the front-most x of the robot.
pub struct PartPoses {
    /// Module body poses (origin at the module's middle, x along it).
    pub modules: [Pose; NUM_MODULES],
    /// Module lengths (m).
    pub lengths: [Real; NUM_MODULES],
    /// Wheel centre poses (same orientation as their module).
    pub wheels: [Pose; NUM_WHEELS],
    /// Module index carrying each wheel.
    pub wheel_module: [usize; NUM_WHEELS],
    /// Camera pose.
    pub camera: Pose,
    /// Joint points J1..J6 (J6 is the camera pivot).
    pub joint_points: [Vector; NUM_JOINTS],
    /// x of the robot's front (front of w1).
    pub front_x: Real,
}

fn dir(elevation: Real) -> Vector {
    Vector::new(elevation.cos(), 0.0, elevation.sin())
}

fn module_pose(rear: Vector, front: Vector) -> (Pose, Real) {
    let d = front - rear;
    let len = d.length();
    let elevation = d.z.atan2(d.x);
    let rot = Rotation::from_axis_angle(Vector::Y, -elevation);
    (Pose::from_parts((rear + front) * 0.5, rot), len)
}

/// Computes where every part sits for `posture`.
pub fn part_poses(p: &RobotParams, posture: &Posture) -> PartPoses {
    let [q1, q2, _q3, q4, q5, q6] = posture.joints;
    let j3 = Vector::ZERO;
    let j2 = Vector::new(p.middle_length, 0.0, 0.0);
    let j4 = Vector::new(-p.middle_length, 0.0, 0.0);
    let j1 = j2 + dir(q2) * p.apex_length;
    let e1 = q2 - q1;
    let nose = j1 + dir(e1) * p.nose_length;
    let j5 = j4 - dir(-q4) * p.apex_length;
    let e6 = q5 - q4;
    let tail = j5 - dir(e6) * p.nose_length;
    let ends = [
        (j1, nose),
        (j2, j1),
        (j3, j2),
        (j4, j3),
        (j5, j4),
        (tail, j5),
    ];
    let mut modules = [Pose::IDENTITY; NUM_MODULES];
    let mut lengths = [0.0; NUM_MODULES];
    for (i, (rear, front)) in ends.iter().enumerate() {
        let (pose, len) = module_pose(*rear, *front);
        modules[i] = pose;
        lengths[i] = len;
    }
    let wheel_points = [nose, j1, (j3 + j2) * 0.5, (j4 + j3) * 0.5, j5, tail];
    let wheel_module = [0, 1, 2, 3, 4, 5];
    // Apex wheels clamp on the +z wall, the others on the −z wall.
    let wheel_side: [Real; NUM_WHEELS] = [-1.0, 1.0, -1.0, -1.0, 1.0, -1.0];
    let mut wheels = [Pose::IDENTITY; NUM_WHEELS];
    for i in 0..NUM_WHEELS {
        let rot = modules[wheel_module[i]].rotation;
        let centre = wheel_points[i] + rot * Vector::Z * (wheel_side[i] * p.wheel_offset);
        wheels[i] = Pose::from_parts(centre, rot);
    }
    let cam_rot = modules[0].rotation * Rotation::from_axis_angle(Vector::Y, -q6);
    let j6 = nose + modules[0].rotation * Vector::X * p.camera_offset;
    let camera = Pose::from_parts(j6, cam_rot);
    let front_x = wheels[0].translation.x + p.wheel_radius;
    PartPoses {
        modules,
        lengths,
        wheels,
        wheel_module,
        camera,
        joint_points: [j1, j2, j3, j4, j5, j6],
        front_x,
    }
}

/// Spawns the robot at `base` (the pose of the robot frame in the world) in `posture`.
pub fn spawn(
    world: &mut PhysicsWorld,
    p: &RobotParams,
    posture: &Posture,
    base: &Pose,
) -> RobotHandles {
    let parts = part_poses(p, posture);
    let robot_groups = InteractionGroups::new(ROBOT_GROUP, PIPE_GROUP, InteractionTestMode::And);
    let body = |pose: &Pose| {
        RigidBodyBuilder::dynamic()
            .pose(*base * *pose)
            .can_sleep(false)
    };
    let modules: [RigidBodyHandle; NUM_MODULES] = std::array::from_fn(|i| {
        let half = (parts.lengths[i] * 0.5 - p.body_radius).max(0.001);
        world
            .insert(
                body(&parts.modules[i]),
                ColliderBuilder::capsule_x(half, p.body_radius)
                    .mass(p.module_mass[i])
                    .friction(p.body_friction)
                    .collision_groups(robot_groups),
            )
            .0
    });
    let mut wheels = [RigidBodyHandle::invalid(); NUM_WHEELS];
    let mut wheel_colliders = [ColliderHandle::invalid(); NUM_WHEELS];
    for i in 0..NUM_WHEELS {
        let (h, c) = world.insert(
            body(&parts.wheels[i]),
            ColliderBuilder::ball(p.wheel_radius)
                .mass_properties(MassProperties::new(
                    Vector::ZERO,
                    p.wheel_mass,
                    Vector::splat(p.wheel_inertia),
                ))
                .friction(p.wheel_friction)
                .collision_groups(robot_groups),
        );
        wheels[i] = h;
        wheel_colliders[i] = c;
    }
    let (camera, _) = world.insert(
        body(&parts.camera),
        ColliderBuilder::ball(0.01)
            .mass(p.camera_mass)
            .collision_groups(InteractionGroups::none()),
    );

    let mut revolute = |b1: RigidBodyHandle, b2: RigidBodyHandle, point: Vector, axis: Vector| {
        let pose1 = *world.bodies[b1].position();
        let pose2 = *world.bodies[b2].position();
        let world_point = base.transform_point(point);
        let a1 = pose1.inverse_transform_point(world_point);
        let a2 = pose2.inverse_transform_point(world_point);
        let joint = RevoluteJointBuilder::new(axis)
            .local_anchor1(a1)
            .local_anchor2(a2)
            .motor_model(MotorModel::ForceBased)
            .contacts_enabled(false);
        let handle = world.insert_impulse_joint(b1, b2, joint);
        JointInfo {
            handle,
            body1: b1,
            body2: b2,
            axis,
        }
    };
    let j = parts.joint_points;
    let joints = [
        revolute(modules[0], modules[1], j[0], -Vector::Y),
        revolute(modules[1], modules[2], j[1], Vector::Y),
        revolute(modules[2], modules[3], j[2], Vector::X),
        revolute(modules[3], modules[4], j[3], Vector::Y),
        revolute(modules[4], modules[5], j[4], -Vector::Y),
        revolute(modules[0], camera, j[5], -Vector::Y),
    ];
    let axle_axis = [
        Vector::Y,
        -Vector::Y,
        Vector::Y,
        Vector::Y,
        -Vector::Y,
        Vector::Y,
    ];
    let axles = std::array::from_fn(|i| {
        revolute(
            modules[parts.wheel_module[i]],
            wheels[i],
            parts.wheels[i].translation,
            axle_axis[i],
        )
    });
    RobotHandles {
        modules,
        wheels,
        wheel_colliders,
        camera,
        joints,
        axles,
    }
}
