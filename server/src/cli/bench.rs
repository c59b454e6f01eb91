//! `pirate bench`: single-thread throughput of the physics, the environment and the camera.

use pirate_sim::env::{Actuation, Env, EnvConfig, StateSet};
use pirate_sim::scenario;
use pirate_sim::sensors::{DepthCamera, DepthCameraConfig, DepthScene};
use std::time::Instant;

/// Arguments of `pirate bench`.
#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Control steps per measurement.
    #[arg(long, default_value_t = 400)]
    pub steps: u32,
}

/// A clamped robot driving forward: the action every figure is measured with.
const DRIVE: [f32; 12] = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.3, 0.3, 0.0, 0.3, 0.3, 0.0];

fn env_rate(set: StateSet, steps: u32) -> anyhow::Result<(f64, f64)> {
    let sc = scenario::find("eval-5-junction")?;
    let config = EnvConfig {
        state_set: set,
        max_steps: Some(u32::MAX),
        ..EnvConfig::default()
    };
    let substeps = config.substeps() as f64;
    let mut env = Env::new(sc, config).map_err(anyhow::Error::msg)?;
    env.reset(0);
    let t = Instant::now();
    for _ in 0..steps {
        env.step(&Actuation::flat(DRIVE))?;
    }
    let rate = steps as f64 / t.elapsed().as_secs_f64();
    Ok((rate, rate * substeps))
}

fn depth_us() -> anyhow::Result<f64> {
    let sc = scenario::find("eval-5-junction")?;
    let net = sc.network(0);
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

/// Runs the benchmarks and prints the figures.
pub fn run(args: BenchArgs) -> anyhow::Result<()> {
    let (kin, physics) = env_rate(StateSet::Kinematic, args.steps)?;
    let (vis, _) = env_rate(StateSet::Visual, args.steps)?;
    let depth = depth_us()?;
    let report = serde_json::json!({
        "scenario": "eval-5-junction",
        "threads": 1,
        "physics_steps_per_s": physics.round(),
        "env_steps_per_s_kinematic": kin.round(),
        "env_steps_per_s_visual": vis.round(),
        "depth_image_us": (depth * 10.0).round() / 10.0,
    });
    if args.json {
        println!("{report}");
    } else {
        println!("physics steps/s          {physics:>10.0}");
        println!("env steps/s (kinematic)  {kin:>10.0}");
        println!("env steps/s (visual)     {vis:>10.0}");
        println!("depth image (32x32)      {depth:>10.1} µs");
    }
    Ok(())
}
