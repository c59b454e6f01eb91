//! How the skill stretches of a training config end, for the scripted expert or an exported
//! skill model: to see whether a slow run fails on its own or on the judge.
//!
//! `cargo run --release -p pirate-learn --example stretch_verdicts CONFIG TASKS SEED [CARD]`
//! runs every stretch of tasks SEED..SEED+TASKS of the config's environment (one env),
//! acting by the expert (one stretch per task, as the host's expert cannot start from a
//! snapshot) or, given CARD (a skill's `.json` card), by the model's mean. It
//! prints one line per stretch and a count per verdict, climb alignments counted apart. Run
//! it on development seeds (0–99).

use std::collections::BTreeMap;
use std::path::Path;

use pirate_learn::run::build_envs;
use pirate_learn::TrainConfig;
use pirate_policies::onnx::{OnnxModel, Role};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [config, tasks, seed, rest @ ..] = args.as_slice() else {
        eprintln!("usage: stretch_verdicts CONFIG TASKS SEED [CARD]");
        std::process::exit(2);
    };
    let mut config = TrainConfig::load(Path::new(config)).expect("the config loads");
    config.num_envs = 1;
    let tasks: u64 = tasks.parse().expect("TASKS is an integer");
    let seed: u64 = seed.parse().expect("SEED is an integer");
    let mut model = rest.first().map(|card| {
        OnnxModel::load_card(card, "a skill", |r| r == Role::Skill)
            .expect("the skill model loads")
            .1
    });
    if model.is_none() {
        // The host's expert keeps state that a snapshot does not restore: one stretch per task.
        if let Some(stretch) = config.env.stretch.as_mut() {
            stretch.episodes_per_task = 1;
        }
    }
    let mut env = build_envs(&config)
        .expect("the config's env builds")
        .pop()
        .expect("one env");
    let mut counts: BTreeMap<String, (u32, u64)> = BTreeMap::new();
    for task in seed..seed + tasks {
        for part in 0..env.episodes_per_task() {
            let (mut obs, _) = env.reset_part(task, part);
            let mut steps = 0u64;
            let how = loop {
                let action = match model.as_mut() {
                    Some(m) => m.run(&obs).expect("the model runs").swap_remove(0),
                    None => env.expert_action().expect("the env has an expert"),
                };
                let action: Vec<f32> = action.iter().map(|a| a.clamp(-1.0, 1.0)).collect();
                let step = env.step(&action).expect("the episode runs");
                steps += 1;
                obs = step.obs;
                if step.terminated || step.truncated {
                    break match (step.info.end, step.info.end_detail) {
                        (Some(e), _) => e.to_string(),
                        (None, Some(d)) => d,
                        (None, None) if step.truncated => "cut".into(),
                        (None, None) => "?".into(),
                    };
                }
            };
            let how = if env.lines_up_for_climb() {
                format!("{how} (climb alignment)")
            } else {
                how
            };
            println!("task {task} part {part}: {how} after {steps} steps");
            let c = counts.entry(how).or_default();
            c.0 += 1;
            c.1 += steps;
        }
    }
    for (how, (n, steps)) in counts {
        println!(
            "{how:>12}: {n:4} stretches, {:.0} steps on average",
            steps as f64 / n as f64
        );
    }
}
