//! The simulated world: a pipe network with its walls, the robot, and the physics stepper.

use crate::physics::{PipeDispatcher, PipeWall};
use crate::pipe::PipeNetwork;
use crate::robot::build::{PIPE_GROUP, ROBOT_GROUP};
use crate::robot::{Robot, RobotParams, NUM_ACTUATORS};
use rapier3d::prelude::*;

/// Physics settings of the world.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PhysicsConfig {
    /// Physics time step (s).
    pub dt: Real,
    /// Solver iterations (rapier's TGS substeps) per step.
    pub solver_iterations: usize,
    /// Projected Gauss–Seidel iterations inside each solver iteration. The robot is a chain
    /// of 13 bodies squeezed between opposite walls: with one PGS pass per substep the wall
    /// forces of a clamped V converge to about a third of their value (the converged figure
    /// is what a 0.5 ms step gives), so Vs fold, slip in vertical pipe and drift. Four substeps
    /// of twelve passes converge for about the cost of the old eight substeps of one.
    pub pgs_iterations: usize,
    /// Gravity magnitude (m/s²), pointing along world −z.
    pub gravity: Real,
    /// Natural frequency of the wall contacts (Hz): rapier's contact springs scale with the
    /// effective mass, so light wheels need a high one not to sink into the wall.
    pub contact_frequency: Real,
}

impl Default for PhysicsConfig {
    fn default() -> Self {
        Self {
            dt: 1.0 / 200.0,
            solver_iterations: 4,
            pgs_iterations: 12,
            gravity: 9.81,
            contact_frequency: 300.0,
        }
    }
}

/// Where and how the robot starts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StartPose {
    /// Arclength of the robot's front along the centerline (m).
    pub s_front: Real,
    /// Roll of the robot about the pipe axis (rad); 0 puts the apex wheels "up". Starts that
    /// overlap a bend take the bend's plane instead (see [`crate::robot::placement`]).
    pub roll: Real,
    /// Whether to start with both Vs clamped (straight pipe only).
    pub clamped: bool,
}

/// Why a simulation was stopped as diverged.
#[derive(Clone, Debug, PartialEq)]
pub enum Divergence {
    /// A body's state became NaN or infinite.
    NonFinite(String),
    /// A body left the pipe.
    OutOfPipe(String),
}

impl std::fmt::Display for Divergence {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Divergence::NonFinite(b) => write!(f, "non-finite state of {b}"),
            Divergence::OutOfPipe(b) => write!(f, "{b} left the pipe"),
        }
    }
}

/// The pipe, the robot and rapier's state, stepped together.
pub struct World {
    /// Rapier's bodies, colliders, joints and pipelines.
    pub physics: PhysicsWorld,
    /// The pipe network.
    pub network: PipeNetwork,
    /// The robot.
    pub robot: Robot,
    /// Physics settings.
    pub config: PhysicsConfig,
    /// Simulated time since reset (s).
    pub time: Real,
}

impl World {
    /// Builds the walls of `network` and spawns the robot at `start`.
    pub fn new(
        network: PipeNetwork,
        params: RobotParams,
        config: PhysicsConfig,
        start: StartPose,
    ) -> Self {
        let mut physics = PhysicsWorld::new();
        physics.narrow_phase = NarrowPhase::with_query_dispatcher(PipeDispatcher);
        physics.gravity = Vector::new(0.0, 0.0, -config.gravity);
        physics.integration_parameters.dt = config.dt;
        physics.integration_parameters.num_solver_iterations = config.solver_iterations;
        physics.integration_parameters.num_internal_pgs_iterations = config.pgs_iterations;
        physics.integration_parameters.length_unit = 0.1;
        physics.integration_parameters.contact_clustering = false;
        physics.integration_parameters.warmstart_joints = true;
        physics.integration_parameters.friction_model = FrictionModel::Coulomb;
        physics
            .integration_parameters
            .static_contact_softness
            .natural_frequency = config.contact_frequency;

        let pipe_groups = InteractionGroups::new(PIPE_GROUP, ROBOT_GROUP, InteractionTestMode::And);
        let n = network.segments().len();
        for (i, seg) in network.segments().iter().enumerate() {
            let wall = PipeWall::new(seg.shape, network.radius(), i == 0, i + 1 == n);
            let collider = ColliderBuilder::new(SharedShape::new(wall))
                .position(seg.pose)
                .collision_groups(pipe_groups)
                // The wall takes the robot's coefficient: `Min` wins over the default rule.
                .friction(Real::MAX)
                .friction_combine_rule(CoefficientCombineRule::Min);
            physics.colliders.insert(collider);
        }

        let placed = crate::robot::placement::place(
            &network,
            &params,
            start.s_front,
            start.roll,
            start.clamped,
        );
        let robot = Robot::spawn(&mut physics, params, &placed.posture, &placed.base);
        Self {
            physics,
            network,
            robot,
            config,
            time: 0.0,
        }
    }

    /// Sets the actuators' action (see [`Robot::set_action`]).
    pub fn set_action(&mut self, action: &[Real; NUM_ACTUATORS]) {
        self.robot.set_action(action);
    }

    /// Advances the physics by one step, then checks every body's state is finite.
    ///
    /// The costlier out-of-pipe test is [`World::check`], run once per control step.
    pub fn step(&mut self) -> Result<(), Divergence> {
        self.robot.apply(&mut self.physics, self.config.dt);
        self.physics.step();
        self.robot
            .integrate_encoders(&self.physics.bodies, self.config.dt);
        self.time += self.config.dt;
        self.check_finite()
    }

    /// Checks every robot body's position and velocities are finite.
    pub fn check_finite(&self) -> Result<(), Divergence> {
        for (k, h) in self.robot.bodies().enumerate() {
            let b = &self.physics.bodies[h];
            if !(b.translation().is_finite() && b.linvel().is_finite() && b.angvel().is_finite()) {
                return Err(Divergence::NonFinite(body_name(k)));
            }
        }
        Ok(())
    }

    /// Checks every robot body is finite and inside the pipe.
    pub fn check(&self) -> Result<(), Divergence> {
        self.check_finite()?;
        let limit = self.network.radius() + 0.02;
        for (k, h) in self.robot.bodies().enumerate() {
            if self
                .network
                .project(self.physics.bodies[h].translation())
                .lateral
                > limit
            {
                return Err(Divergence::OutOfPipe(body_name(k)));
            }
        }
        Ok(())
    }

    /// Pose of a body in the world.
    pub fn pose(&self, h: RigidBodyHandle) -> Pose {
        *self.physics.bodies[h].position()
    }
}

/// A copy of the whole simulated state: bodies, colliders, joints, contacts (with their
/// warm-start impulses), islands and time. Rapier's pipelines hold scratch buffers only and
/// start empty in the copy, so a copy steps exactly as the original would (tested).
impl Clone for World {
    fn clone(&self) -> Self {
        let p = &self.physics;
        let physics = PhysicsWorld {
            gravity: p.gravity,
            integration_parameters: p.integration_parameters,
            physics_pipeline: PhysicsPipeline::new(),
            collision_pipeline: CollisionPipeline::new(),
            islands: p.islands.clone(),
            broad_phase: p.broad_phase.clone(),
            narrow_phase: p.narrow_phase.clone(),
            bodies: p.bodies.clone(),
            colliders: p.colliders.clone(),
            impulse_joints: p.impulse_joints.clone(),
            multibody_joints: p.multibody_joints.clone(),
            soft_bodies: p.soft_bodies.clone(),
            ccd_solver: p.ccd_solver.clone(),
        };
        Self {
            physics,
            network: self.network.clone(),
            robot: self.robot.clone(),
            config: self.config,
            time: self.time,
        }
    }
}

/// Human name of the k-th robot body in [`Robot::bodies`] order.
pub fn body_name(k: usize) -> String {
    match k {
        0..=5 => format!("module M{}", k + 1),
        6..=11 => format!("wheel w{}", k - 5),
        _ => "camera".to_string(),
    }
}
