//! Physical figures of the robot under several solver settings, against a fine reference.
//!
//! `cargo run --release -p pirate-tests --example solver_quality [SUBSTEPSxPASSES …]`
//! prints, per setting: the six wheel forces of a V clamped in 100 mm pipe, the slide of a
//! braked robot in vertical pipe in 5 s, the distance driven clamped in 10 s and climbed in
//! 10 s, and the physics steps per second of that setting on this scene.

use pirate_sim::pipe::{PipeNetwork, SegmentSpec};
use pirate_sim::robot::RobotParams;
use pirate_sim::sensors::readings;
use pirate_sim::world::{PhysicsConfig, StartPose, World};
use pirate_tests::{l_pipe, l_pipe_rise_start, progress, run};
use std::time::Instant;

const CLAMP: [f32; 12] = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.3, 0.3, 0.0, 0.3, 0.3, 0.0];

fn world(config: PhysicsConfig, vertical: bool) -> World {
    let d = 0.1;
    let (net, s_front) = if vertical {
        (l_pipe(d, 2.0), l_pipe_rise_start(d) + 0.8)
    } else {
        (
            PipeNetwork::new(d, vec![SegmentSpec::Straight { length: 3.0 }]),
            0.7,
        )
    };
    let start = StartPose {
        s_front,
        roll: 0.0,
        clamped: true,
    };
    World::new(net, RobotParams::default(), config, start)
}

fn drive(mut a: [f32; 12]) -> [f32; 12] {
    a[..6].fill(1.0);
    a
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let settings: Vec<(usize, usize)> = if args.is_empty() {
        vec![(20, 24), (4, 12), (2, 12), (1, 12), (1, 16), (1, 24)]
    } else {
        args.iter()
            .map(|a| {
                let (s, p) = a.split_once('x').expect("SUBSTEPSxPASSES");
                (s.parse().expect("substeps"), p.parse().expect("passes"))
            })
            .collect()
    };
    println!(
        "setting  forces(N) w1..w6                          slide(mm) drive(m) climb(m) steps/s"
    );
    for (substeps, passes) in settings {
        let config = PhysicsConfig {
            solver_iterations: substeps,
            pgs_iterations: passes,
            ..PhysicsConfig::default()
        };
        let mut w = world(config, false);
        let t = Instant::now();
        let mut n = run(&mut w, &CLAMP, 0.5);
        let forces = readings::wheel_normal_forces(&w);
        let s0 = progress(&w);
        n += run(&mut w, &drive([0.0; 12]), 10.0);
        let driven = progress(&w) - s0;
        let rate = n as f64 / t.elapsed().as_secs_f64();

        let mut hold = CLAMP;
        hold[6..].fill(0.0);
        let mut v = world(config, true);
        run(&mut v, &CLAMP, 0.2);
        run(&mut v, &hold, 1.0);
        let s0 = progress(&v);
        run(&mut v, &hold, 5.0);
        let slide = (s0 - progress(&v)) * 1000.0;
        let mut c = world(config, true);
        run(&mut c, &CLAMP, 0.2);
        let s0 = progress(&c);
        run(&mut c, &drive(hold), 10.0);
        let climb = progress(&c) - s0;
        let f: Vec<String> = forces.iter().map(|f| format!("{f:6.1}")).collect();
        println!(
            "{substeps:>2}x{passes:<3}  {}  {slide:8.2} {driven:8.3} {climb:8.3} {rate:7.0}",
            f.join(" ")
        );
    }
}
