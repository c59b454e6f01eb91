//! Physical tests of the robot in pipes: clamping, driving, climbing, J3, determinism, soak.

use pirate_sim::env::{Actuation, Env, EnvConfig};
use pirate_sim::pipe::{PipeNetwork, SegmentSpec};
use pirate_sim::robot::actuators::position_action;
use pirate_sim::robot::{ControlMode, RobotParams};
use pirate_sim::scenario;
use pirate_sim::sensors::readings;
use pirate_sim::world::{PhysicsConfig, StartPose, World};
use pirate_tests::{l_pipe, l_pipe_rise_start, progress, run};
use rand::{Rng, SeedableRng};

const CLAMP: [f32; 12] = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.3, 0.3, 0.0, 0.3, 0.3, 0.0];

fn straight(d: f32, clamped: bool) -> World {
    straight_rolled(d, clamped, 0.0)
}

fn straight_rolled(d: f32, clamped: bool, roll: f32) -> World {
    let net = PipeNetwork::new(d, vec![SegmentSpec::Straight { length: 3.0 }]);
    let start = StartPose {
        s_front: 0.7,
        roll,
        clamped,
    };
    World::new(net, RobotParams::default(), PhysicsConfig::default(), start)
}

fn vertical(clamped: bool) -> World {
    let d = 0.1;
    let net = l_pipe(d, 2.0);
    let s_front = l_pipe_rise_start(d) + 0.8;
    let start = StartPose {
        s_front,
        roll: 0.0,
        clamped,
    };
    World::new(net, RobotParams::default(), PhysicsConfig::default(), start)
}

fn with_wheels(base: [f32; 12], v: f32) -> [f32; 12] {
    let mut a = base;
    a[..6].fill(v);
    a
}

#[test]
fn clamping_presses_all_six_wheels_in_80_100_125_mm() {
    for d in [0.080, 0.100, 0.125] {
        let mut w = straight(d, true);
        run(&mut w, &CLAMP, 0.5);
        let f = readings::wheel_normal_forces(&w);
        assert!(
            f.iter().all(|f| *f > readings::CONTACT_THRESHOLD_N),
            "D = {d}: wheel forces {f:?}"
        );
    }
}

#[test]
fn clamped_robot_drives_half_a_metre_in_ten_seconds() {
    let mut w = straight(0.1, true);
    run(&mut w, &CLAMP, 0.5);
    let s0 = progress(&w);
    run(&mut w, &with_wheels([0.0; 12], 1.0), 10.0);
    let ds = progress(&w) - s0;
    assert!(ds >= 0.5, "clamped: {ds} m");
}

/// The wheel encoders count what the wheels turn: nothing while braked, about the distance
/// driven (over the tyre radius) while driving.
#[test]
fn wheel_encoders_follow_the_wheels() {
    let mut w = straight(0.1, true);
    run(&mut w, &CLAMP, 0.5);
    run(&mut w, &[0.0; 12], 1.0);
    let braked = readings::wheel_speeds(&w);
    assert!(braked.iter().all(|v| v.abs() < 0.05), "braked: {braked:?}");
    let a0 = w.robot.wheel_angles;
    let s0 = progress(&w);
    run(&mut w, &with_wheels([0.0; 12], 1.0), 5.0);
    let ds = progress(&w) - s0;
    let r = w.robot.params.wheel_radius;
    for (i, (a, b)) in w.robot.wheel_angles.iter().zip(a0).enumerate() {
        let rolled = (a - b) * r;
        assert!(
            (rolled - ds).abs() < 0.15 * ds,
            "w{}: rolled {rolled} m, drove {ds} m",
            i + 1
        );
    }
}

/// A straight robot dropped into the pipe at any roll tips onto its shell: its wheels stick
/// out only on their clamping sides, so it rests on its shell and at most two wheels. With
/// the shell dragging (friction 0.3) and those wheels carrying part of the weight it creeps
/// (lying on its two apex wheels, at about a third of the clamped speed), but it covers
/// less than half of what the clamped robot drives in the same time.
#[test]
fn unclamped_robot_does_not_drive() {
    let mut w = straight(0.1, true);
    run(&mut w, &CLAMP, 0.5);
    let s0 = progress(&w);
    run(&mut w, &with_wheels([0.0; 12], 1.0), 10.0);
    let clamped = progress(&w) - s0;
    for roll in [1.0f32, 2.0, 3.0, -1.5, 0.5, 0.2] {
        let mut w = straight_rolled(0.1, false, roll);
        run(&mut w, &[0.0; 12], 2.0);
        let s0 = progress(&w);
        run(&mut w, &with_wheels([0.0; 12], 1.0), 10.0);
        let ds = (progress(&w) - s0).abs();
        assert!(
            ds < 0.5 * clamped,
            "unclamped at roll {roll}: {ds} m (clamped: {clamped} m)"
        );
    }
}

#[test]
fn vertical_pipe_clamped_robot_holds_with_wheels_braked() {
    let mut hold = CLAMP;
    hold[6..].fill(0.0);
    let mut w = vertical(true);
    run(&mut w, &CLAMP, 0.2);
    run(&mut w, &hold, 1.0);
    let s0 = progress(&w);
    run(&mut w, &hold, 5.0);
    let slide = s0 - progress(&w);
    assert!(slide.abs() < 0.01, "braked robot slid {slide} m in 5 s");
}

#[test]
fn vertical_pipe_clamped_robot_climbs_unclamped_falls() {
    let mut hold = CLAMP;
    hold[6..].fill(0.0);
    let mut w = vertical(true);
    run(&mut w, &CLAMP, 0.2);
    let s0 = progress(&w);
    run(&mut w, &with_wheels(hold, 1.0), 10.0);
    let climb = progress(&w) - s0;
    assert!(climb >= 0.3, "climbed {climb} m in 10 s");

    let mut w = vertical(false);
    let s0 = progress(&w);
    w.set_action(&[0.0; 12]);
    for _ in 0..200 {
        if w.step().is_err() {
            break;
        }
    }
    let fall = s0 - progress(&w);
    assert!(fall > 0.2, "unclamped robot fell only {fall} m in 1 s");
}

/// The Enter Turn configuration of the paper's Table II: the rear V holds the robot in
/// position mode a little past its clamp angles, the front V is straight, J3 turns the front
/// half.
#[test]
fn j3_position_mode_reaches_the_commanded_angle() {
    let mut w = straight(0.1, true);
    let p = w.robot.params.clone();
    let (outer, inner) = p.clamp_angles(0.1).unwrap();
    let mut a = [0.0; 12];
    a[9] = position_action(&p.bending, inner + 0.05);
    a[10] = position_action(&p.bending, outer + 0.05);
    for i in [6, 7, 9, 10] {
        w.robot.set_mode(i, ControlMode::Position);
    }
    run(&mut w, &a, 1.5);
    for deg in [45.0f32, -90.0, 10.0] {
        let target = deg.to_radians();
        a[8] = position_action(&p.rotation, target);
        run(&mut w, &a, 3.0);
        let q3 = w.robot.joint_angle(&w.physics.bodies, 2);
        assert!(
            (q3 - target).abs() < 2f32.to_radians(),
            "J3 at {}° for {deg}°",
            q3.to_degrees()
        );
    }
}

#[test]
fn same_seed_and_actions_give_identical_trajectories() {
    let sc = scenario::find("dynamic-3-junction").unwrap();
    let trace = || {
        let mut env = Env::new(sc.clone(), EnvConfig::default()).unwrap();
        env.reset(7);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut out = Vec::new();
        for _ in 0..60 {
            let a: [f32; 12] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
            let s = env.step(&Actuation::flat(a)).unwrap();
            out.extend(s.obs);
            out.push(s.reward);
        }
        out
    };
    let a = trace();
    let b = trace();
    assert_eq!(a.len(), b.len());
    assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
}

#[test]
fn random_action_soak_never_panics_and_stays_finite() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    for name in ["dynamic-5-junction", "eval-5-junction", "skill-clamp-drive"] {
        let sc = scenario::find(name).unwrap();
        let config = EnvConfig {
            max_steps: Some(120),
            state_set: pirate_sim::env::StateSet::Visual,
            ..EnvConfig::default()
        };
        let mut env = Env::new(sc, config).unwrap();
        for episode in 0..4 {
            let (obs, _) = env.reset(episode);
            assert!(obs.iter().all(|v| v.is_finite()));
            loop {
                let mut a: [f32; 12] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
                if rng.random_bool(0.05) {
                    a[rng.random_range(0..12)] = f32::NAN;
                }
                let s = env.step(&Actuation::flat(a)).unwrap();
                assert!(s.obs.iter().all(|v| v.is_finite()), "{name} #{episode}");
                assert!(s.reward.is_finite());
                if s.terminated || s.truncated {
                    assert!(s.info.end.is_some());
                    break;
                }
            }
        }
    }
}

/// Starts half-way through a bend (`skill-exit-turn`, every direction and both radii over the
/// seeds) place the robot along the bend: it settles there without leaving the pipe.
#[test]
fn a_start_inside_a_bend_settles_without_diverging() {
    let sc = scenario::find("skill-exit-turn").unwrap();
    let mut env = Env::new(sc, EnvConfig::default()).unwrap();
    for seed in 0..12 {
        let (_, info) = env.reset(seed);
        assert!(info.end.is_none(), "seed {seed}: {:?}", info.end);
        for _ in 0..40 {
            let s = env.step(&Actuation::flat([0.0; 12])).unwrap();
            assert!(s.info.end.is_none(), "seed {seed}: {:?}", s.info.end);
        }
        let w = env.world().unwrap();
        let limit = w.network.radius();
        for h in w.robot.bodies() {
            let lateral = w.network.project(w.pose(h).translation).lateral;
            assert!(
                lateral < limit,
                "seed {seed}: a body at {lateral} m off the axis"
            );
        }
    }
}
