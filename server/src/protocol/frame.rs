//! [`Frame`]: the state of the robot and the session, streamed to every viewer.

use super::controller::Controller;
use pirate_policies::skill::Skill;
use pirate_sim::env::{EndReason, Env};
use pirate_sim::robot::{ControlMode, NUM_ACTUATORS};
use pirate_sim::sensors::readings;
use serde::{Deserialize, Serialize};

/// A rigid pose in world coordinates.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Position (m): x, y, z.
    pub p: [f32; 3],
    /// Orientation quaternion: x, y, z, w.
    pub q: [f32; 4],
}

impl Pose {
    /// A pose from a position and an `[x, y, z, w]` quaternion, with non-finite position
    /// components replaced by 0 and a non-finite quaternion by the identity.
    pub fn new(p: [f32; 3], q: [f32; 4]) -> Pose {
        Pose {
            p: p.map(finite),
            q: if q.iter().all(|v| v.is_finite()) {
                q
            } else {
                [0.0, 0.0, 0.0, 1.0]
            },
        }
    }
}

/// Where a session is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SessionStatus {
    /// The simulation advances.
    Running,
    /// The simulation is paused (`step` advances it one control step).
    Paused,
    /// The episode is over (see `end_reason`); `reset` starts the next one.
    Ended,
}

/// A depth image from the camera at the robot's nose.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DepthImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// The camera's range (m): a pixel reading this far means nothing within range.
    pub max_range_m: f32,
    /// Distance along each pixel's ray to the pipe wall in millimetres, row-major, row 0 on
    /// top, column 0 on the left: `width * height` values.
    pub mm: Vec<u16>,
}

/// One snapshot of the session: robot poses, sensor readings and episode progress.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Frame {
    /// Frame number in the session, counting up from 0 (skipped frames leave gaps).
    pub seq: u64,
    /// Simulated time since the episode's reset (s).
    pub sim_time_s: f32,
    /// Control steps since the episode's reset.
    pub steps: u32,
    /// Module links M1..M6, front to back: the centre of each module's body, local x along
    /// the module from its rear joint to its front joint.
    pub links: Vec<Pose>,
    /// Wheels w1..w6: the wheel's centre; the orientation turns with the wheel's spin about
    /// its axle (local y).
    pub wheels: Vec<Pose>,
    /// The camera head on J6, looking along its local +x.
    pub camera: Pose,
    /// Joint angles J1..J6 (rad); positive J1, J2, J4, J5 close a V.
    pub joints: [f32; 6],
    /// Joint speeds J1..J6 (rad/s).
    pub joint_speeds: [f32; 6],
    /// Wheel spin speeds w1..w6 (rad/s), positive drives forward.
    pub wheel_speeds: [f32; 6],
    /// Control mode of each actuator in action order: `velocity` or `position`.
    pub modes: [ControlMode; NUM_ACTUATORS],
    /// The last action applied, in action order (`w1..w6, J1..J6`), each in [-1, 1].
    pub action: [f32; NUM_ACTUATORS],
    /// The depth image, when the session streams it.
    pub depth: Option<DepthImage>,
    /// Arclength of the front module along the centerline (m).
    pub progress_m: f32,
    /// Distance travelled along the centerline since the episode's reset (m).
    pub distance_m: f32,
    /// Total centerline length of the network (m): the end point is there.
    pub network_length_m: f32,
    /// Reward of the last control step.
    pub reward: f32,
    /// Whether the front V (w1..w3) and the rear V (w4..w6) have all wheels on the wall.
    pub clamped: [bool; 2],
    /// Normal force of each wheel on the wall (N), w1..w6.
    pub wheel_forces_n: [f32; 6],
    /// The skill running, for a hierarchical controller.
    pub skill: Option<Skill>,
    /// Where the session is.
    pub status: SessionStatus,
    /// Why the episode ended, once it has.
    pub end_reason: Option<EndReason>,
    /// What went wrong, for an episode that diverged or whose controller failed.
    pub end_detail: Option<String>,
    /// Who drives (the session's `controller`).
    pub controller: Controller,
    /// Messages from the driving viewer applied in this episode (actions, skills, controls).
    pub inputs: u32,
}

/// `x`, or 0 if it is not finite (JSON has no NaN or infinity).
fn finite(x: f32) -> f32 {
    if x.is_finite() {
        x
    } else {
        0.0
    }
}

impl Frame {
    /// Captures the current state of `env` (which must have been reset).
    ///
    /// `reward` is the last step's reward, `skill` the running skill, `controller` and
    /// `inputs` are reported as given. With `with_depth`, the frame carries
    /// `env.depth_image()` converted to millimetres; the environment renders that image on
    /// every observation of the visual state set only (with the kinematic set it reads
    /// the full range everywhere). Non-finite values (a diverged simulation) are sent as 0.
    ///
    /// # Panics
    /// If the environment has not been reset.
    #[allow(clippy::too_many_arguments)] // one argument per field the session supplies
    pub fn capture(
        env: &Env,
        seq: u64,
        reward: f32,
        skill: Option<Skill>,
        status: SessionStatus,
        controller: &Controller,
        inputs: u32,
        with_depth: bool,
    ) -> Frame {
        let world = env
            .world()
            .expect("Frame::capture needs an environment that has been reset");
        let info = env.info();
        let handles = &world.robot.handles;
        let pose = |h| {
            let p = world.pose(h);
            Pose::new(p.translation.to_array(), p.rotation.to_array())
        };
        let depth = with_depth.then(|| {
            let cam = env.config().camera;
            let range = cam.range_m;
            DepthImage {
                width: cam.width as u32,
                height: cam.height as u32,
                max_range_m: range,
                mm: env
                    .depth_image()
                    .iter()
                    .map(|v| {
                        let v = if v.is_finite() {
                            v.clamp(0.0, 1.0)
                        } else {
                            1.0
                        };
                        (v * range * 1000.0).round().min(f32::from(u16::MAX)) as u16
                    })
                    .collect(),
            }
        });
        Frame {
            seq,
            sim_time_s: finite(info.sim_time_s),
            steps: info.steps,
            links: handles.modules.iter().map(|h| pose(*h)).collect(),
            wheels: handles.wheels.iter().map(|h| pose(*h)).collect(),
            camera: pose(handles.camera),
            joints: readings::joint_positions(world).map(finite),
            joint_speeds: readings::joint_speeds(world).map(finite),
            wheel_speeds: readings::wheel_speeds(world).map(finite),
            modes: env.control_modes(),
            action: world.robot.action.map(finite),
            depth,
            progress_m: finite(info.progress_m),
            distance_m: finite(info.distance_m),
            network_length_m: finite(info.network_length_m),
            reward: finite(reward),
            clamped: info.clamped,
            wheel_forces_n: info.wheel_forces_n.map(finite),
            skill,
            status,
            end_reason: info.end,
            end_detail: info.end_detail,
            controller: controller.clone(),
            inputs,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::protocol::ServerMessage;
    use pirate_sim::env::{Actuation, EnvConfig, StateSet};
    use pirate_sim::robot::DEFAULT_MODES;
    use pirate_sim::scenario;

    fn stepped(config: EnvConfig) -> Env {
        let sc = scenario::find("bend-1d").unwrap();
        let mut env = Env::new(sc, config).unwrap();
        env.reset(0);
        for _ in 0..3 {
            env.step(&Actuation::flat([0.0; 12])).unwrap();
        }
        env
    }

    #[test]
    fn frame_of_a_stepped_env_has_every_part_and_round_trips() {
        let env = stepped(EnvConfig::default());
        let f = Frame::capture(
            &env,
            5,
            0.25,
            Some(Skill::EnterTurn),
            SessionStatus::Running,
            &Controller::Human,
            7,
            true,
        );
        assert_eq!((f.seq, f.steps, f.inputs), (5, 3, 7));
        assert_eq!(f.links.len(), 6);
        assert_eq!(f.wheels.len(), 6);
        assert_eq!(f.modes, DEFAULT_MODES);
        assert_eq!(f.skill, Some(Skill::EnterTurn));
        assert_eq!(f.controller, Controller::Human);
        assert_eq!(f.status, SessionStatus::Running);
        assert_eq!(f.end_reason, None);
        assert!((f.sim_time_s - 0.15).abs() < 1e-4, "{}", f.sim_time_s);
        let info = env.info();
        assert_eq!(f.progress_m, info.progress_m);
        assert_eq!(f.clamped, info.clamped);
        for p in f.links.iter().chain(&f.wheels) {
            let norm: f32 = p.q.iter().map(|v| v * v).sum();
            assert!((norm - 1.0).abs() < 1e-3);
            assert!(p.p[0] > -0.7 && p.p[0] < 1.0, "{p:?}");
        }
        let depth = f.depth.as_ref().unwrap();
        assert_eq!(depth.mm.len(), (depth.width * depth.height) as usize);
        assert_eq!(depth.mm.len(), 32 * 32);
        let text = serde_json::to_string(&f).unwrap();
        assert_eq!(serde_json::from_str::<Frame>(&text).unwrap(), f);
        let msg = ServerMessage::Frame(f.clone());
        assert_eq!(
            serde_json::from_str::<ServerMessage>(&msg.to_json()).unwrap(),
            msg
        );
        let without = Frame::capture(
            &env,
            6,
            0.0,
            None,
            SessionStatus::Paused,
            &Controller::Human,
            0,
            false,
        );
        assert_eq!(without.depth, None);
        assert_eq!(without.skill, None);
    }

    #[test]
    fn visual_depth_is_in_millimetres_within_range() {
        let env = stepped(EnvConfig {
            state_set: StateSet::Visual,
            ..EnvConfig::default()
        });
        let f = Frame::capture(
            &env,
            0,
            0.0,
            None,
            SessionStatus::Running,
            &Controller::Human,
            0,
            true,
        );
        let d = f.depth.unwrap();
        assert_eq!(d.mm.len(), 32 * 32);
        assert!(d.mm.iter().all(|v| *v <= 1000));
        // Looking down a 100 mm pipe, the wall is near at the edges and far at the centre.
        let (min, max) = (d.mm.iter().min().unwrap(), d.mm.iter().max().unwrap());
        assert!(*min < 200 && *max > 500, "{min} {max}");
        for (mm, v) in d.mm.iter().zip(env.depth_image()) {
            assert!((f32::from(*mm) - v * 1000.0).abs() <= 0.5);
        }
    }

    #[test]
    fn non_finite_poses_become_finite() {
        let p = Pose::new([f32::NAN, 1.0, f32::INFINITY], [0.0, f32::NAN, 0.0, 1.0]);
        assert_eq!(p.p, [0.0, 1.0, 0.0]);
        assert_eq!(p.q, [0.0, 0.0, 0.0, 1.0]);
    }
}
