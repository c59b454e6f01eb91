//! The reinforcement-learning environment with Gymnasium semantics.
//!
//! `reset(seed)` builds the scenario's network for that seed and puts the robot at its start;
//! `step(action)` applies the 12-D action for one control period and returns the observation,
//! the reward, and whether the episode terminated (end point reached, or the simulation
//! diverged) or was truncated (step limit).

pub mod actuation;
pub mod config;
pub mod end;
pub mod environment;
pub mod layout;
mod poses;
pub mod terms;

pub use actuation::{Action, Actuation};
pub use config::{EnvConfig, EnvError, RewardWeights};
pub use end::EndReason;
pub use environment::{ActionSpace, Environment, ResetNeeded};
pub use layout::{Frame, StateSet, KINEMATIC_LEN};
pub use terms::RewardTerms;

use crate::robot::layout::{NUM_ACTUATORS, NUM_WHEELS};
use crate::robot::ControlMode;
use crate::scenario::Scenario;
use crate::sensors::{noise, readings, DepthCamera, DepthScene};
use crate::world::{StartPose, World};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rapier3d::math::{Real, Vector};
use serde::Serialize;

/// Diagnostics returned with every observation.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Info {
    /// Progress d: arclength of the front module along the centerline (m).
    pub progress_m: Real,
    /// Distance travelled since reset: d_t − d_0 (m).
    pub distance_m: Real,
    /// Total centerline length of the network (m).
    pub network_length_m: Real,
    /// Control steps since reset.
    pub steps: u32,
    /// Simulated time since reset (s).
    pub sim_time_s: Real,
    /// Normal force on each wheel (N).
    pub wheel_forces_n: [Real; NUM_WHEELS],
    /// Whether the front and the rear V are clamped.
    pub clamped: [bool; 2],
    /// Why the episode ended, once it has.
    pub end: Option<EndReason>,
    /// What went wrong, for an episode that diverged (how and where).
    pub end_detail: Option<String>,
    /// The last step's reward split by term (zero after `reset`).
    pub reward_terms: RewardTerms,
}

impl Info {
    /// Whether the episode ended at the end point.
    pub fn succeeded(&self) -> bool {
        self.end == Some(EndReason::Success)
    }
}

/// The result of one `step`.
#[derive(Clone, Debug)]
pub struct Step {
    /// The observation after the step.
    pub obs: Vec<Real>,
    /// The reward for the step.
    pub reward: Real,
    /// The episode ended for good: success or divergence.
    pub terminated: bool,
    /// The episode was cut by the step limit.
    pub truncated: bool,
    /// Diagnostics.
    pub info: Info,
}

/// The PIRATE environment over one scenario. A clone is a snapshot of the running episode:
/// it steps on exactly as the original would.
#[derive(Clone)]
pub struct Env {
    scenario: Scenario,
    config: EnvConfig,
    camera: DepthCamera,
    world: Option<World>,
    scene: Option<DepthScene>,
    rng: ChaCha8Rng,
    depth: Vec<Real>,
    d0: Real,
    d_prev: Real,
    steps: u32,
    max_steps: u32,
    ended: Option<EndReason>,
    end_detail: Option<String>,
    terms: RewardTerms,
}

impl Env {
    /// An environment over `scenario`; fails with a message when the config is invalid.
    pub fn new(scenario: Scenario, config: EnvConfig) -> Result<Self, EnvError> {
        config.validate()?;
        let camera = DepthCamera::new(config.camera)?;
        let max_steps = config.max_steps.unwrap_or(scenario.episode.max_steps);
        let pixels = config.camera.width * config.camera.height;
        Ok(Self {
            scenario,
            config,
            camera,
            world: None,
            scene: None,
            rng: ChaCha8Rng::seed_from_u64(0),
            depth: vec![1.0; pixels],
            d0: 0.0,
            d_prev: 0.0,
            steps: 0,
            max_steps,
            ended: None,
            end_detail: None,
            terms: RewardTerms::default(),
        })
    }

    /// Length of the observation vector.
    pub fn observation_len(&self) -> usize {
        layout::observation_len(self.config.state_set, self.config.frame, self.depth.len())
    }

    /// The configuration.
    pub fn config(&self) -> &EnvConfig {
        &self.config
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The simulated world of the current episode (after `reset`).
    pub fn world(&self) -> Option<&World> {
        self.world.as_ref()
    }

    /// The control mode of every actuator, in action order.
    pub fn control_modes(&self) -> [ControlMode; NUM_ACTUATORS] {
        self.world
            .as_ref()
            .map_or(crate::robot::DEFAULT_MODES, |w| w.robot.modes)
    }

    /// The last depth image (filled on every visual observation).
    pub fn depth_image(&self) -> &[Real] {
        &self.depth
    }

    /// Starts an episode: the network for `seed`, the robot clamped at the scenario's start.
    pub fn reset(&mut self, seed: u64) -> (Vec<Real>, Info) {
        let network = self.scenario.network(seed);
        let s_front = self.scenario.start_arclength(&network, seed);
        let start = StartPose {
            s_front,
            roll: self.scenario.start.roll_deg.to_radians(),
            clamped: true,
        };
        self.scene = Some(DepthScene::new(&network));
        let world = World::new(
            network,
            self.config.robot.clone(),
            self.config.physics,
            start,
        );
        self.world = Some(world);
        self.rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5049_5241_5445);
        self.steps = 0;
        self.ended = None;
        self.end_detail = None;
        self.terms = RewardTerms::default();
        let d = self.progress();
        self.d0 = d;
        self.d_prev = d;
        if let Err(e) = self.world_ref().check() {
            self.ended = Some(EndReason::Diverged);
            self.end_detail = Some(format!("bad start pose: {e}"));
        }
        let obs = self.observe();
        (obs, self.info())
    }

    fn world_ref(&self) -> &World {
        self.world
            .as_ref()
            .expect("reset() before using the environment")
    }

    /// Progress d: the front module's arclength along the centerline (m).
    pub fn progress(&self) -> Real {
        let w = self.world_ref();
        let p = w.pose(w.robot.handles.modules[0]).translation;
        w.network.project(p).s
    }

    /// Drives the robot with `actuation` (its modes, then its set-points) for one control
    /// period; an error before the first `reset`.
    pub fn step(&mut self, actuation: &Actuation) -> Result<Step, ResetNeeded> {
        let world = self.world.as_mut().ok_or(ResetNeeded)?;
        if self.ended.is_none() {
            let substeps = self.config.substeps();
            for (i, m) in actuation.modes.iter().enumerate() {
                world.robot.set_mode(i, *m);
            }
            world.set_action(&actuation.action);
            let outcome = (0..substeps)
                .try_for_each(|_| world.step())
                .and_then(|()| world.check());
            if let Err(e) = outcome {
                self.ended = Some(EndReason::Diverged);
                self.end_detail = Some(e.to_string());
            }
            self.steps += 1;
        }
        let diverged = self.ended == Some(EndReason::Diverged);
        let d = if diverged {
            self.d_prev
        } else {
            self.progress()
        };
        let mut terms = RewardTerms {
            progress: self.config.reward.progress * (d - self.d_prev),
            ..RewardTerms::default()
        };
        self.d_prev = d;
        let forces = readings::wheel_normal_forces(self.world_ref());
        if !diverged {
            let clamped = readings::clamp_state(&forces);
            let frac = clamped.iter().filter(|c| **c).count() as Real / 2.0;
            terms.clamping = self.config.reward.clamping * frac;
            if self.config.reward.camera_alignment != 0.0 {
                terms.camera = self.config.reward.camera_alignment * self.camera_alignment();
            }
            let length = self.world_ref().network.length();
            if d >= length {
                self.ended = Some(EndReason::Success);
            } else if self.steps >= self.max_steps {
                self.ended = Some(EndReason::StepLimit);
            }
        }
        if !terms.total().is_finite() {
            terms = RewardTerms::default();
        }
        self.terms = terms;
        let obs = self.observe();
        let terminated = self.ended.is_some_and(EndReason::is_terminal);
        let truncated = self.ended == Some(EndReason::StepLimit);
        Ok(Step {
            obs,
            reward: terms.total(),
            terminated,
            truncated,
            info: self.info_with(forces),
        })
    }

    /// Cosine between the camera's viewing axis and the pipe's tangent at the camera.
    pub fn camera_alignment(&self) -> Real {
        let w = self.world_ref();
        let cam = w.pose(w.robot.handles.camera);
        let axis = cam.rotation * Vector::X;
        let t = w.network.project(cam.translation).tangent;
        axis.dot(t)
    }

    /// The episode's info as of the last step (after `reset`).
    pub fn info(&self) -> Info {
        self.info_with(readings::wheel_normal_forces(self.world_ref()))
    }

    fn info_with(&self, forces: [Real; NUM_WHEELS]) -> Info {
        let w = self.world_ref();
        Info {
            progress_m: self.d_prev,
            distance_m: self.d_prev - self.d0,
            network_length_m: w.network.length(),
            steps: self.steps,
            sim_time_s: w.time,
            wheel_forces_n: forces,
            clamped: readings::clamp_state(&forces),
            end: self.ended,
            end_detail: self.end_detail.clone(),
            reward_terms: self.terms,
        }
    }

    fn observe(&mut self) -> Vec<Real> {
        let n = self.config.noise;
        let mut obs = Vec::with_capacity(self.observation_len());
        let w = self.world.as_ref().expect("world exists after reset");
        let rng = &mut self.rng;
        poses::noisy(
            &mut obs,
            &mut readings::joint_positions(w),
            n.joint_position,
            rng,
        );
        poses::noisy(
            &mut obs,
            &mut readings::joint_speeds(w),
            n.joint_velocity,
            rng,
        );
        poses::append(self.config.frame, w, &mut obs, &n, rng);
        poses::noisy(
            &mut obs,
            &mut readings::wheel_speeds(w),
            n.wheel_velocity,
            rng,
        );
        obs.extend_from_slice(&w.robot.action);
        if self.config.state_set == StateSet::Visual {
            let cam = w.pose(w.robot.handles.camera);
            if let Some(scene) = &self.scene {
                self.camera.render(scene, &cam, &mut self.depth);
            }
            noise::add(&mut self.depth, n.depth, rng);
            for v in &mut self.depth {
                *v = if v.is_finite() {
                    v.clamp(0.0, 1.0)
                } else {
                    1.0
                };
            }
            obs.extend_from_slice(&self.depth);
        }
        for v in &mut obs {
            if !v.is_finite() {
                *v = 0.0;
            }
        }
        obs
    }
}

/// The robot's own environment: one step is one control period under an [`Actuation`].
impl Environment for Env {
    type Action = Actuation;

    fn observation_len(&self) -> usize {
        Env::observation_len(self)
    }

    fn action_space(&self) -> ActionSpace {
        ActionSpace::Continuous {
            mask: vec![true; NUM_ACTUATORS],
        }
    }

    fn reset(&mut self, seed: u64) -> (Vec<Real>, Info) {
        Env::reset(self, seed)
    }

    fn step(&mut self, action: &Actuation) -> Result<Step, ResetNeeded> {
        Env::step(self, action)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario;

    /// Steps `env` `n` times with a fixed action; returns the last observation and info.
    fn run(env: &mut Env, n: usize) -> (Vec<Real>, Info) {
        let action = Actuation::flat([0.5; NUM_ACTUATORS]);
        let mut last = None;
        for _ in 0..n {
            let s = env.step(&action).unwrap();
            assert_eq!(s.reward, s.info.reward_terms.total());
            last = Some((s.obs, s.info));
        }
        last.unwrap()
    }

    #[test]
    fn a_clone_mid_episode_steps_exactly_as_the_original() {
        let s = scenario::find("dynamic-3-junction").unwrap();
        let config = EnvConfig {
            state_set: StateSet::Visual,
            ..EnvConfig::default()
        };
        let mut env = Env::new(s, config).unwrap();
        env.reset(1000);
        let before = run(&mut env, 20);
        let mut copy = env.clone();
        let original = run(&mut env, 30);
        let copied = run(&mut copy, 30);
        assert_ne!(before.0, original.0, "the robot moved");
        assert_eq!(original, copied);
    }
}
