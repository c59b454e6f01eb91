//! `reference-trajectory`: the Rust side of the Python trajectory test. Reads one JSON
//! request on stdin — `{"scenario", "state_set", "noise" (a level k of
//! `NoiseConfig::scaled`), "max_steps", "depth" ([width, height]), "reward" (the weights),
//! "skill" (optional), "episodes": [{"seed", "actions": [[12 values], …]}]}` — builds
//! `pirate_sim::env::Env` from the defaults with those settings, runs each episode on it
//! directly (flat actions in the Table I modes, or through `Skill::command`), stopping where
//! the episode ends, and prints every observation and reward as f32 bit patterns with the
//! flags and infos, so the Python test (`python/tests/test_trajectory.py`) compares them
//! bit for bit.

use std::io::Read;

use pirate_policies::skill::Skill;
use pirate_sim::env::{Action, Actuation, Env, EnvConfig, Info, RewardWeights, StateSet};
use pirate_sim::scenario;
use pirate_sim::sensors::NoiseConfig;
use serde::{Deserialize, Serialize};

/// One episode to run.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Episode {
    seed: u64,
    actions: Vec<Action>,
}

/// The request.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Request {
    scenario: String,
    state_set: StateSet,
    noise: f32,
    max_steps: Option<u32>,
    depth: [usize; 2],
    reward: RewardWeights,
    #[serde(default)]
    skill: Option<Skill>,
    episodes: Vec<Episode>,
}

impl Request {
    /// The environment's configuration: the defaults with the request's settings.
    fn config(&self) -> EnvConfig {
        let mut config = EnvConfig {
            state_set: self.state_set,
            max_steps: self.max_steps,
            reward: self.reward,
            noise: NoiseConfig::scaled(self.noise),
            ..EnvConfig::default()
        };
        [config.camera.width, config.camera.height] = self.depth;
        config
    }
}

/// One observation with what came with it.
#[derive(Serialize)]
struct Point {
    obs_bits: Vec<u32>,
    reward_bits: u32,
    terminated: bool,
    truncated: bool,
    info: Info,
}

fn bits(values: &[f32]) -> Vec<u32> {
    values.iter().map(|v| v.to_bits()).collect()
}

/// The reset and every step of one episode.
fn run(env: &mut Env, skill: Option<Skill>, episode: &Episode) -> Vec<Point> {
    let (obs, info) = env.reset(episode.seed);
    let mut out = vec![Point {
        obs_bits: bits(&obs),
        reward_bits: 0f32.to_bits(),
        terminated: false,
        truncated: false,
        info,
    }];
    for a in &episode.actions {
        let actuation = skill.map_or_else(|| Actuation::flat(*a), |s| s.command(a));
        let step = env.step(&actuation).expect("the episode was reset");
        let ended = step.terminated || step.truncated;
        out.push(Point {
            obs_bits: bits(&step.obs),
            reward_bits: step.reward.to_bits(),
            terminated: step.terminated,
            truncated: step.truncated,
            info: step.info,
        });
        if ended {
            break;
        }
    }
    out
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut text = String::new();
    std::io::stdin().read_to_string(&mut text)?;
    let request: Request = serde_json::from_str(&text)?;
    let mut env = Env::new(scenario::find(&request.scenario)?, request.config())?;
    let episodes: Vec<Vec<Point>> = request
        .episodes
        .iter()
        .map(|e| run(&mut env, request.skill, e))
        .collect();
    println!("{}", serde_json::to_string(&episodes)?);
    Ok(())
}
