//! [`Scene`]: the one-off description of a session's pipe network and robot, sent to a
//! viewer when it connects (and again if a new episode runs on another network).

use pirate_sim::env::{Env, StateSet};
use pirate_sim::pipe::{PipeNetwork, SegmentShape};
use pirate_sim::robot::actuators::limits;
use pirate_sim::robot::{RobotParams, ACTUATOR_NAMES, NUM_ACTUATORS};
use pirate_sim::sensors::readings::CONTACT_THRESHOLD_N;
use serde::{Deserialize, Serialize};

/// Spacing of the centerline points in a [`Scene`] (m).
pub const CENTERLINE_STEP_M: f32 = 0.01;

/// What a pipe segment is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SegmentKind {
    /// A straight pipe.
    Straight,
    /// A 90° bend.
    Bend,
}

/// One segment of the network, in travel order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SegmentInfo {
    /// `straight` or `bend`.
    pub kind: SegmentKind,
    /// Arclength of the segment's entry along the network (m).
    pub start_s: f32,
    /// Centerline length of the segment (m).
    pub length_m: f32,
    /// Centerline radius of a bend (m); `null` for a straight.
    pub bend_radius_m: Option<f32>,
    /// Direction a bend turns to, as a roll about the pipe axis from the parallel-transported
    /// "up" (degrees in [0, 360): 0 up, 90 left, 180 down, 270 right); `null` for a straight.
    pub direction_deg: Option<f32>,
}

/// The robot's dimensions, for drawing it (the poses in frames are the bodies' centres).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotGeometry {
    /// Length of each module M1..M6 between its two joints (m): the nose modules M1 and M6
    /// run from their V's outer joint to the centre of their wheel, the apex modules M2 and
    /// M5 between the two bending joints of a V, the middle modules M3 and M4 from a V's
    /// inner joint to the rotation joint J3.
    pub module_lengths_m: [f32; 6],
    /// Radius of the module bodies (capsules) (m).
    pub body_radius_m: f32,
    /// Rolling radius of a wheel (m).
    pub wheel_radius_m: f32,
    /// Offset of each wheel's centre from its module's axis towards the wall it clamps
    /// against (m): the apex wheels w2, w5 to one side, the others to the opposite side.
    pub wheel_offset_m: f32,
    /// Distance of the camera joint J6 ahead of the nose wheel's centre (m).
    pub camera_offset_m: f32,
}

/// Size and optics of the depth images the session's frames can carry.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DepthSize {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Horizontal field of view (degrees); the vertical one follows from the aspect ratio.
    pub fov_deg: f32,
    /// The camera's range (m).
    pub max_range_m: f32,
}

/// What an actuator drives.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ActuatorType {
    /// A wheel motor: its action is always a speed.
    Wheel,
    /// A joint J1..J6: its action is a speed or a position, as its control mode says.
    Joint,
}

/// One actuator as the simulation defines it, for clients that map inputs to actions.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ActuatorInfo {
    /// `w1`..`w6` or `J1`..`J6`.
    pub name: String,
    /// `wheel` or `joint`.
    pub kind: ActuatorType,
    /// The joint's range `[min, max]` (rad): in position mode an action of −1..1 asks for
    /// `min + (a + 1) / 2 · (max − min)`; `null` for a wheel.
    pub range_rad: Option<[f32; 2]>,
    /// The top speed (rad/s): in velocity mode an action of ±1 asks for it.
    pub max_speed_rad_s: f32,
}

/// The actuators of a robot with parameters `p`, in action order.
pub fn actuator_infos(p: &RobotParams) -> Vec<ActuatorInfo> {
    (0..NUM_ACTUATORS)
        .map(|i| {
            let range_rad = p.position_range(i);
            ActuatorInfo {
                name: ACTUATOR_NAMES[i].to_string(),
                kind: match range_rad {
                    Some(_) => ActuatorType::Joint,
                    None => ActuatorType::Wheel,
                },
                range_rad,
                max_speed_rad_s: limits(p, i).max_speed,
            }
        })
        .collect()
}

/// Everything static about a session's episode: the network, the robot, the actuators.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scene {
    /// The session's id.
    pub session: String,
    /// The scenario's name.
    pub scenario: String,
    /// The episode's seed (it picks the network of a dynamic scenario).
    pub seed: u64,
    /// Total centerline length from the entry to the end point (m).
    pub network_length_m: f32,
    /// Inner radius of the pipe (m).
    pub radius_m: f32,
    /// Centerline points in world coordinates (m), every 1 cm from the entry, the last one
    /// at the end point.
    pub centerline: Vec<[f32; 3]>,
    /// The segments, in travel order.
    pub segments: Vec<SegmentInfo>,
    /// The end point the robot must reach (world coordinates, m).
    pub end_point: [f32; 3],
    /// The robot's dimensions.
    pub robot: RobotGeometry,
    /// The actuators in action order (`w1..w6, J1..J6`), with their ranges and top speeds.
    pub actuators: Vec<ActuatorInfo>,
    /// A wheel counts as on the wall, and towards a V's `clamped` in frames, when its normal
    /// force is above this (N).
    pub contact_threshold_n: f32,
    /// Size of the depth images, if the session's environment renders them (visual state
    /// set); `null` otherwise.
    pub depth: Option<DepthSize>,
    /// Simulated time of one control step (s).
    pub control_dt_s: f32,
    /// The episode's step limit: it ends (`step_limit`) after this many control steps.
    pub max_steps: u32,
}

/// Centerline points every [`CENTERLINE_STEP_M`] from 0 to the network's length, which is
/// always the last point.
pub fn centerline_points(net: &PipeNetwork) -> Vec<[f32; 3]> {
    let length = net.length();
    let n = (length / CENTERLINE_STEP_M).floor() as usize;
    let mut points: Vec<[f32; 3]> = (0..=n)
        .map(|i| i as f32 * CENTERLINE_STEP_M)
        .filter(|s| *s < length - 1e-4)
        .map(|s| net.frame_at(s).origin.to_array())
        .collect();
    points.push(net.frame_at(length).origin.to_array());
    points
}

impl Scene {
    /// The scene of `env`'s current episode in session `session`, started with `seed`.
    ///
    /// The network is the one simulated (`env.world()`); before the first reset it is the
    /// one `reset(seed)` would build.
    pub fn from_env(session: &str, seed: u64, env: &Env) -> Scene {
        let built;
        let net = match env.world() {
            Some(w) => &w.network,
            None => {
                built = env.scenario().network(seed);
                &built
            }
        };
        let config = env.config();
        let p = &config.robot;
        let segments = net
            .segments()
            .iter()
            .map(|seg| {
                let (kind, bend_radius_m) = match seg.shape {
                    SegmentShape::Straight { .. } => (SegmentKind::Straight, None),
                    SegmentShape::Bend { radius } => (SegmentKind::Bend, Some(radius)),
                };
                SegmentInfo {
                    kind,
                    start_s: seg.s_start,
                    length_m: seg.length(),
                    bend_radius_m,
                    direction_deg: seg.direction_deg,
                }
            })
            .collect();
        let depth = (config.state_set == StateSet::Visual).then_some(DepthSize {
            width: config.camera.width as u32,
            height: config.camera.height as u32,
            fov_deg: config.camera.fov_deg,
            max_range_m: config.camera.range_m,
        });
        Scene {
            session: session.to_string(),
            scenario: env.scenario().name.clone(),
            seed,
            network_length_m: net.length(),
            radius_m: net.radius(),
            centerline: centerline_points(net),
            segments,
            end_point: net.end_point().to_array(),
            robot: RobotGeometry {
                module_lengths_m: [
                    p.nose_length,
                    p.apex_length,
                    p.middle_length,
                    p.middle_length,
                    p.apex_length,
                    p.nose_length,
                ],
                body_radius_m: p.body_radius,
                wheel_radius_m: p.wheel_radius,
                wheel_offset_m: p.wheel_offset,
                camera_offset_m: p.camera_offset,
            },
            actuators: actuator_infos(p),
            contact_threshold_n: CONTACT_THRESHOLD_N,
            depth,
            control_dt_s: config.control_dt,
            max_steps: config.max_steps.unwrap_or(env.scenario().episode.max_steps),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pirate_sim::env::EnvConfig;
    use pirate_sim::robot::ActuatorLimits;
    use pirate_sim::scenario;

    fn env(config: EnvConfig) -> Env {
        let sc = scenario::find("bend-1d").unwrap();
        let mut env = Env::new(sc, config).unwrap();
        env.reset(0);
        env
    }

    #[test]
    fn scene_of_bend_1d_describes_its_network_and_round_trips() {
        let env = env(EnvConfig::default());
        let scene = Scene::from_env("s1", 0, &env);
        let net = &env.world().unwrap().network;
        assert_eq!(scene.session, "s1");
        assert_eq!(scene.scenario, "bend-1d");
        assert_eq!(scene.network_length_m, net.length());
        assert_eq!(scene.radius_m, net.radius());
        let kinds: Vec<SegmentKind> = scene.segments.iter().map(|s| s.kind).collect();
        assert_eq!(
            kinds,
            [
                SegmentKind::Straight,
                SegmentKind::Bend,
                SegmentKind::Straight
            ]
        );
        let bend = &scene.segments[1];
        assert_eq!(bend.bend_radius_m, Some(net.diameter));
        assert_eq!(bend.direction_deg, Some(90.0));
        assert_eq!(scene.segments[0].bend_radius_m, None);
        assert!((bend.start_s - 1.0).abs() < 1e-6);
        // Every centimetre, ending at the end point.
        let n = scene.centerline.len();
        assert_eq!(n, (net.length() / CENTERLINE_STEP_M).ceil() as usize + 1);
        assert_eq!(scene.centerline[0], [0.0, 0.0, 0.0]);
        assert_eq!(scene.centerline[n - 1], scene.end_point);
        for w in scene.centerline.windows(2) {
            let d: f32 = (0..3)
                .map(|k| (w[1][k] - w[0][k]).powi(2))
                .sum::<f32>()
                .sqrt();
            assert!(d <= CENTERLINE_STEP_M + 1e-5 && d > 0.0, "{d}");
        }
        assert_eq!(
            scene.robot.module_lengths_m,
            [0.11, 0.10, 0.06, 0.06, 0.10, 0.11]
        );
        let names: Vec<&str> = scene.actuators.iter().map(|a| a.name.as_str()).collect();
        assert_eq!(names, ACTUATOR_NAMES);
        assert_eq!(scene.contact_threshold_n, CONTACT_THRESHOLD_N);
        assert_eq!(scene.depth, None, "kinematic environments render no depth");
        let text = serde_json::to_string(&scene).unwrap();
        assert_eq!(serde_json::from_str::<Scene>(&text).unwrap(), scene);
    }

    #[test]
    fn actuators_carry_the_sims_ranges_and_speeds() {
        let p = RobotParams {
            camera: ActuatorLimits {
                min_pos: -0.5,
                max_pos: 1.25,
                max_speed: 3.5,
                ..RobotParams::default().camera
            },
            ..RobotParams::default()
        };
        let actuators = actuator_infos(&p);
        let w1 = &actuators[0];
        assert_eq!((w1.kind, w1.range_rad), (ActuatorType::Wheel, None));
        assert_eq!(w1.max_speed_rad_s, p.wheel.max_speed);
        let j6 = &actuators[11];
        assert_eq!(j6.name, "J6");
        assert_eq!(j6.kind, ActuatorType::Joint);
        assert_eq!(
            (j6.range_rad, j6.max_speed_rad_s),
            (Some([-0.5, 1.25]), 3.5)
        );
        let j1 = &actuators[6];
        assert_eq!(j1.range_rad, Some([p.bending.min_pos, p.bending.max_pos]));
        // JSON has no infinity: a wheel's range is null, never a non-number.
        let wheel = serde_json::to_value(w1).unwrap();
        assert_eq!(wheel["range_rad"], serde_json::Value::Null);
    }

    #[test]
    fn visual_environments_announce_their_depth_size_and_unreset_ones_still_work() {
        let config = EnvConfig {
            state_set: StateSet::Visual,
            ..EnvConfig::default()
        };
        let depth = Scene::from_env("v", 0, &env(config.clone())).depth.unwrap();
        assert_eq!((depth.width, depth.height), (32, 32));
        assert_eq!(depth.max_range_m, 1.0);
        let fresh = Env::new(scenario::find("bend-1d").unwrap(), config).unwrap();
        let before = Scene::from_env("v", 0, &fresh);
        assert_eq!(before.segments.len(), 3);
        assert_eq!(
            before.end_point,
            Scene::from_env("v", 0, &env(EnvConfig::default())).end_point
        );
    }
}
