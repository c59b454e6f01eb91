//! Throughput of the physics, the environment and the depth camera, on one thread or two,
//! and its cost against the size of the network.

use pirate_sim::env::{Actuation, Env, EnvConfig, StateSet};
use pirate_sim::pipe::SegmentSpec;
use pirate_sim::scenario::{self, Scenario, ScenarioKind};
use pirate_sim::sensors::{DepthCamera, DepthCameraConfig, DepthScene};
use std::time::Instant;

/// The scenario every single-network figure is measured on.
pub const SCENARIO: &str = "eval-5-junction";

/// A clamped robot driving forward: the action every figure is measured with.
const DRIVE: [f32; 12] = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.3, 0.3, 0.0, 0.3, 0.3, 0.0];

/// Control steps per second of `env` driving forward for `steps` control steps after a reset.
fn drive(env: &mut Env, steps: u32) -> anyhow::Result<f64> {
    env.reset(0);
    let t = Instant::now();
    for _ in 0..steps {
        env.step(&Actuation::flat(DRIVE))?;
    }
    Ok(steps as f64 / t.elapsed().as_secs_f64())
}

fn env(sc: Scenario, set: StateSet) -> anyhow::Result<Env> {
    let config = EnvConfig {
        state_set: set,
        max_steps: Some(u32::MAX),
        ..EnvConfig::default()
    };
    Env::new(sc, config).map_err(anyhow::Error::msg)
}

/// Physics steps per control step.
pub fn substeps() -> f64 {
    EnvConfig::default().substeps() as f64
}

/// Control steps per second on [`SCENARIO`] in state set `set`, one thread.
pub fn env_rate(set: StateSet, steps: u32) -> anyhow::Result<f64> {
    drive(&mut env(scenario::find(SCENARIO)?, set)?, steps)
}

/// Total kinematic control steps per second of `threads` environments stepping at once,
/// each on its own thread.
pub fn parallel_rate(threads: usize, steps: u32) -> anyhow::Result<f64> {
    let mut envs = (0..threads)
        .map(|_| env(scenario::find(SCENARIO)?, StateSet::Kinematic))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let rates = std::thread::scope(|s| {
        let handles: Vec<_> = envs
            .iter_mut()
            .map(|e| s.spawn(move || drive(e, steps)))
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("bench thread"))
            .collect::<anyhow::Result<Vec<f64>>>()
    })?;
    Ok(rates.iter().sum())
}

/// [`SCENARIO`] with its network replaced by one of `bends` bends: a 1.2 m entry straight,
/// then bends alternately left and right, each followed by 0.5 m of straight pipe.
pub fn network_of(bends: usize) -> anyhow::Result<Scenario> {
    let mut sc = scenario::find(SCENARIO)?;
    let mut segments = vec![SegmentSpec::Straight { length: 1.2 }];
    for k in 0..bends {
        segments.push(SegmentSpec::Bend {
            radius_d: 2.0,
            direction_deg: if k % 2 == 0 { 90.0 } else { 270.0 },
        });
        segments.push(SegmentSpec::Straight { length: 0.5 });
    }
    sc.name = format!("{bends}-bend network");
    sc.kind = ScenarioKind::Static { segments };
    Ok(sc)
}

/// Microseconds per control step, kinematic and visual, on a network of `bends` bends. The
/// networks of every size begin alike, so the robot drives the same path in each and only the
/// network's size differs.
pub fn step_us_on(bends: usize, steps: u32) -> anyhow::Result<(f64, f64)> {
    let kin = drive(&mut env(network_of(bends)?, StateSet::Kinematic)?, steps)?;
    let vis = drive(&mut env(network_of(bends)?, StateSet::Visual)?, steps)?;
    Ok((1e6 / kin, 1e6 / vis))
}

/// Microseconds per 32×32 depth image, rendered along the whole of [`SCENARIO`].
pub fn depth_us() -> anyhow::Result<f64> {
    let net = scenario::find(SCENARIO)?.network(0);
    let scene = DepthScene::new(&net);
    let cam = DepthCamera::new(DepthCameraConfig::default()).map_err(anyhow::Error::msg)?;
    let mut out = vec![0.0; cam.config().width * cam.config().height];
    let n = 2000;
    let t = Instant::now();
    for i in 0..n {
        let s = net.length() * (i as f32 / n as f32);
        cam.render(&scene, &net.frame_at(s).pose(), &mut out);
    }
    Ok(t.elapsed().as_secs_f64() * 1e6 / n as f64)
}
