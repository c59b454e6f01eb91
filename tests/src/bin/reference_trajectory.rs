//! `reference-trajectory`: the Rust side of the Python trajectory test. Reads one JSON
//! request on stdin — `{"scenario", "state_set", "noise" (a level k of
//! `NoiseConfig::scaled`), "max_steps", "depth" ([width, height]), "reward" (the weights),
//! "skill" (optional), "hosted" (optional: a skill training config's path), "episodes":
//! [{"seed", "part" (optional), "actions": [[12 values], …]}]}` — and runs each episode,
//! stopping where it ends: without `hosted`, on `pirate_sim::env::Env` built from the
//! defaults with those settings, directly (flat actions in the Table I modes, or through
//! `Skill::command`); with it, on the `HostedSkillEnv` the trainer builds from that config
//! (`pirate_learn::run::hosted_skill_env`) with the request's state set, step limit, depth
//! and noise, episode `part` of task `seed`. It prints every observation and reward as f32
//! bit patterns with the flags and infos, so the Python test
//! (`python/tests/test_trajectory.py`) compares them bit for bit.

use std::io::Read;
use std::path::{Path, PathBuf};

use pirate_learn::env::TrainEnv;
use pirate_learn::run::{env_config, hosted_skill_env};
use pirate_learn::TrainConfig;
use pirate_policies::onnx::DepthSize;

use pirate_policies::skill::Skill;
use pirate_sim::env::{Action, Actuation, Env, EnvConfig, Info, RewardWeights, StateSet, Step};
use pirate_sim::scenario;
use pirate_sim::sensors::NoiseConfig;
use serde::{Deserialize, Serialize};

/// One episode to run.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Episode {
    seed: u64,
    /// The part of task `seed` (hosted stretches only).
    #[serde(default)]
    part: u64,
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
    #[serde(default)]
    hosted: Option<PathBuf>,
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

    /// The hosted skill env of training config `path`, with the request's settings as the
    /// Python skill env applies them.
    fn hosted(&self, path: &Path) -> Result<Box<dyn TrainEnv>, Box<dyn std::error::Error>> {
        let mut train = TrainConfig::load(path)?;
        train.env.state_set = self.state_set;
        train.env.max_steps = self.max_steps;
        let [width, height] = self.depth;
        train.env.depth = Some(DepthSize { width, height });
        let config = EnvConfig {
            noise: NoiseConfig::scaled(self.noise),
            ..env_config(&train)
        };
        let env = hosted_skill_env(&train, std::slice::from_ref(&self.scenario), &config)?
            .ok_or("the hosted config has no `env.within`")?;
        Ok(Box::new(env))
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

/// The point an observation and its reward make.
fn point(obs: &[f32], reward: f32, terminated: bool, truncated: bool, info: Info) -> Point {
    Point {
        obs_bits: bits(obs),
        reward_bits: reward.to_bits(),
        terminated,
        truncated,
        info,
    }
}

/// The point of a step; whether the episode ended there.
fn stepped(step: Step) -> (Point, bool) {
    let ended = step.terminated || step.truncated;
    let p = point(
        &step.obs,
        step.reward,
        step.terminated,
        step.truncated,
        step.info,
    );
    (p, ended)
}

/// The reset and every step of one episode, with `step` taking each action.
fn episode(
    reset: (Vec<f32>, Info),
    actions: &[Action],
    mut step: impl FnMut(&Action) -> Step,
) -> Vec<Point> {
    let mut out = vec![point(&reset.0, 0.0, false, false, reset.1)];
    for a in actions {
        let (p, ended) = stepped(step(a));
        out.push(p);
        if ended {
            break;
        }
    }
    out
}

/// The reset and every step of one episode on the robot env.
fn run(env: &mut Env, skill: Option<Skill>, e: &Episode) -> Vec<Point> {
    let reset = env.reset(e.seed);
    episode(reset, &e.actions, |a| {
        let actuation = skill.map_or_else(|| Actuation::flat(*a), |s| s.command(a));
        env.step(&actuation).expect("the episode was reset")
    })
}

/// The reset and every step of one episode on a hosted skill env.
fn run_hosted(env: &mut dyn TrainEnv, e: &Episode) -> Vec<Point> {
    let reset = env.reset_part(e.seed, e.part);
    episode(reset, &e.actions, |a| {
        env.step(a).expect("the episode was reset")
    })
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut text = String::new();
    std::io::stdin().read_to_string(&mut text)?;
    let request: Request = serde_json::from_str(&text)?;
    let episodes: Vec<Vec<Point>> = match &request.hosted {
        Some(path) => {
            let mut env = request.hosted(path)?;
            request
                .episodes
                .iter()
                .map(|e| run_hosted(env.as_mut(), e))
                .collect()
        }
        None => {
            let mut env = Env::new(scenario::find(&request.scenario)?, request.config())?;
            request
                .episodes
                .iter()
                .map(|e| run(&mut env, request.skill, e))
                .collect()
        }
    };
    println!("{}", serde_json::to_string(&episodes)?);
    Ok(())
}
