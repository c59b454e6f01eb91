//! `pirate bench`: what a step costs — physics, environment, camera, the network's size,
//! two threads, the training loop and ONNX inference.

mod learning;
mod physics;

use pirate_sim::env::StateSet;
use serde_json::{json, Value};

/// Arguments of `pirate bench`.
#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Control steps per measurement.
    #[arg(long, default_value_t = 400)]
    pub steps: u32,
    /// PPO updates (of 1000 steps each) per training-loop measurement; 0 skips them.
    #[arg(long, default_value_t = 2)]
    pub updates: u32,
}

/// Network sizes of the sweep (bends).
const SWEEP: [usize; 3] = [5, 20, 100];

/// Rounds of the network-size sweep.
const SWEEP_ROUNDS: usize = 3;

/// The bundled models whose inference is timed.
const KINEMATIC_MODEL: &str = "srl-kinematic";
const VISUAL_MODEL: &str = "srl-visual";

fn round(v: f64, digits: i32) -> f64 {
    let k = 10f64.powi(digits);
    (v * k).round() / k
}

/// Runs the benchmarks and prints the figures.
pub fn run(args: BenchArgs) -> anyhow::Result<()> {
    let kin = physics::env_rate(StateSet::Kinematic, args.steps)?;
    let vis = physics::env_rate(StateSet::Visual, args.steps)?;
    let depth = physics::depth_us()?;
    let two = physics::parallel_rate(2, args.steps)?;
    let one = physics::parallel_rate(1, args.steps)?;
    // Sizes interleaved, three rounds, the fastest of each kept: a busy core slows one
    // round, not one size.
    let mut best = [(f64::INFINITY, f64::INFINITY); SWEEP.len()];
    for _ in 0..SWEEP_ROUNDS {
        for (b, bends) in best.iter_mut().zip(SWEEP) {
            let (k, v) = physics::step_us_on(bends, args.steps)?;
            *b = (b.0.min(k), b.1.min(v));
        }
    }
    let sweep: Vec<Value> = SWEEP
        .iter()
        .zip(best)
        .map(|(bends, (k, v))| {
            json!({"bends": bends, "kinematic_step_us": round(k, 1), "visual_step_us": round(v, 1)})
        })
        .collect();
    let cost_ratio = |key: &str| {
        let at = |i: usize| sweep[i][key].as_f64().unwrap_or(f64::NAN);
        round(at(SWEEP.len() - 1) / at(0), 3)
    };
    let onnx_kin = learning::onnx_us(KINEMATIC_MODEL, 2000)?;
    let onnx_vis = learning::onnx_us(VISUAL_MODEL, 500)?;
    let mut report = json!({
        "machine": super::machine::describe(),
        "scenario": physics::SCENARIO,
        "threads": 1,
        "physics_steps_per_s": (kin * physics::substeps()).round(),
        "env_steps_per_s_kinematic": kin.round(),
        "env_steps_per_s_visual": vis.round(),
        "depth_image_us": round(depth, 1),
        "two_thread_env_steps_per_s": two.round(),
        "two_thread_scaling": round(two / one, 3),
        "network_sweep": sweep,
        "cost_100_vs_5_bends_kinematic": cost_ratio("kinematic_step_us"),
        "cost_100_vs_5_bends_visual": cost_ratio("visual_step_us"),
        "onnx_us_kinematic": round(onnx_kin, 1),
        "onnx_us_visual": round(onnx_vis, 1),
    });
    training(&args, &mut report)?;
    if args.json {
        println!("{report}");
    } else {
        print_table(&report);
    }
    Ok(())
}

/// Adds the training loop's steps per second (kinematic and visual) to `report`.
#[cfg(feature = "train")]
fn training(args: &BenchArgs, report: &mut Value) -> anyhow::Result<()> {
    if args.updates > 0 {
        report["train_steps_per_s_kinematic"] =
            learning::training_rate(false, args.updates)?.round().into();
        report["train_steps_per_s_visual"] =
            learning::training_rate(true, args.updates)?.round().into();
    }
    Ok(())
}

/// Without the trainer built in, the training loop is not measured.
#[cfg(not(feature = "train"))]
fn training(_: &BenchArgs, _: &mut Value) -> anyhow::Result<()> {
    Ok(())
}

fn print_table(report: &Value) {
    let Value::Object(map) = report else { return };
    for (key, value) in map {
        match value {
            Value::Array(rows) => {
                for row in rows {
                    println!("{key:<34} {row}");
                }
            }
            other => println!("{key:<34} {other}"),
        }
    }
}
