//! Evaluation: run an agent on a scenario for a number of seeded episodes, in parallel, and
//! report the distance travelled and the success rate.
//!
//! Episodes are independent (one environment and one fresh agent each) and deterministic, so
//! the report for a seed range is the same whatever the number of threads.

use pirate_sim::env::{EndReason, Env, EnvConfig};
use pirate_sim::scenario::Scenario;
use pirate_sim::sensors::NoiseConfig;
use serde::Serialize;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use crate::outcome::{self, BendOutcome, Place};
use crate::policy::{Context, Policy};
use crate::registry::{self, RegistryError};

/// The outcome of one episode.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EpisodeResult {
    /// The episode's seed (network for dynamic scenarios, noise, stochastic agents).
    pub seed: u64,
    /// How far along the network the robot got: the centerline arclength of its front
    /// module from the network's entry (m), so a success reports the full path length.
    pub distance_m: f32,
    /// Whether the front module reached the end point.
    pub success: bool,
    /// Control steps taken.
    pub steps: u32,
    /// Simulated time (s).
    pub sim_s: f32,
    /// Why the episode ended.
    pub reason: EndReason,
    /// What went wrong, when the simulation diverged or the policy failed.
    pub detail: Option<String>,
    /// Where the front module was at the end.
    pub ended_at: Place,
    /// What the agent was doing at the end: its skill and phase, if it has them.
    pub activity: Option<String>,
    /// Every bend the front module reached, and whether the robot got through it.
    pub bends: Vec<BendOutcome>,
}

impl EpisodeResult {
    /// The reason with its detail, for people: `step_limit`, `diverged (body outside…)`.
    pub fn reason_text(&self) -> String {
        self.reason.with_detail(self.detail.as_deref())
    }
}

/// The outcome of an evaluation: every episode, ordered by seed, and the aggregates.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EvalReport {
    /// The agent's registry name.
    pub agent: String,
    /// The scenario's name.
    pub scenario: String,
    /// One result per episode, ordered by seed.
    pub episodes: Vec<EpisodeResult>,
    /// Mean distance travelled over the episodes (m).
    pub mean_distance_m: f32,
    /// Fraction of episodes that succeeded (0..=1).
    pub success_rate: f32,
}

impl EvalReport {
    /// A report over `episodes`, computing the aggregates.
    pub fn new(agent: &str, scenario: &str, episodes: Vec<EpisodeResult>) -> Self {
        let n = episodes.len().max(1) as f32;
        let mean_distance_m = episodes.iter().map(|e| e.distance_m).sum::<f32>() / n;
        let success_rate = episodes.iter().filter(|e| e.success).count() as f32 / n;
        Self {
            agent: agent.to_string(),
            scenario: scenario.to_string(),
            episodes,
            mean_distance_m,
            success_rate,
        }
    }

    /// Total simulated time over all episodes (s).
    pub fn total_sim_s(&self) -> f64 {
        self.episodes.iter().map(|e| f64::from(e.sim_s)).sum()
    }

    /// Attempts and passes per bend kind over all episodes.
    pub fn bend_tally(&self) -> Vec<outcome::BendTally> {
        outcome::tally(self.episodes.iter().flat_map(|e| &e.bends))
    }
}

/// Why an evaluation could not run.
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    /// The agent name is unknown or the agent could not be built.
    #[error(transparent)]
    Agent(#[from] RegistryError),
    /// The environment rejected its configuration.
    #[error("environment for scenario `{scenario}`: {message}")]
    Env {
        /// The scenario's name.
        scenario: String,
        /// What the environment said.
        message: String,
    },
    /// Zero episodes were asked for.
    #[error("no episodes to run: ask for at least one")]
    NoEpisodes,
}

/// Runs one episode of `scenario` with `policy` from `seed`, under `config`.
///
/// Loop: `act` → `step` with the command's actuation until the episode terminates or is truncated;
/// a policy error ends the episode with reason `policy error: …`.
pub fn run_episode(
    scenario: &Scenario,
    config: &EnvConfig,
    policy: &mut dyn Policy,
    seed: u64,
) -> Result<EpisodeResult, EvalError> {
    let mut env = Env::new(scenario.clone(), config.clone()).map_err(|e| EvalError::Env {
        scenario: scenario.name.clone(),
        message: e.to_string(),
    })?;
    let (mut obs, mut info) = env.reset(seed);
    policy.reset(seed);
    let mut policy_error = None;
    let mut furthest = info.progress_m;
    while info.end.is_none() {
        let ctx = Context {
            obs: &obs,
            env: &env,
        };
        let cmd = match policy.act(&ctx) {
            Ok(cmd) => cmd,
            Err(e) => {
                policy_error = Some(e.to_string());
                break;
            }
        };
        let step = env
            .step(&cmd.actuation)
            .expect("the environment was reset above");
        obs = step.obs;
        info = step.info;
        furthest = furthest.max(info.progress_m);
    }
    let (reason, detail) = match policy_error {
        Some(why) => (EndReason::PolicyError, Some(why)),
        None => (info.end.unwrap_or(EndReason::StepLimit), info.end_detail),
    };
    let success = reason == EndReason::Success;
    let net = &env
        .world()
        .expect("the environment was reset above")
        .network;
    Ok(EpisodeResult {
        seed,
        distance_m: info.progress_m,
        success,
        steps: info.steps,
        sim_s: info.sim_time_s,
        reason,
        detail,
        ended_at: outcome::place(net, info.progress_m),
        activity: policy.activity(),
        bends: outcome::bends_reached(net, furthest, success),
    })
}

/// Runs `episodes` episodes of `scenario` with the registry agent `agent_name`, seeds
/// `first_seed, first_seed + 1, …`, over `threads` worker threads (at least one).
///
/// Each episode gets a fresh agent and environment (the agent's state set, no noise);
/// `on_episode_done` is called from the worker as each episode finishes (in any order).
pub fn evaluate<F>(
    scenario: &Scenario,
    agent_name: &str,
    episodes: u32,
    first_seed: u64,
    threads: usize,
    on_episode_done: F,
) -> Result<EvalReport, EvalError>
where
    F: Fn(&EpisodeResult) + Sync,
{
    evaluate_with_noise(
        scenario,
        agent_name,
        episodes,
        first_seed,
        threads,
        NoiseConfig::default(),
        on_episode_done,
    )
}

/// [`evaluate`] with Gaussian sensor `noise` on the agent's observations.
pub fn evaluate_with_noise<F>(
    scenario: &Scenario,
    agent_name: &str,
    episodes: u32,
    first_seed: u64,
    threads: usize,
    noise: NoiseConfig,
    on_episode_done: F,
) -> Result<EvalReport, EvalError>
where
    F: Fn(&EpisodeResult) + Sync,
{
    if episodes == 0 {
        return Err(EvalError::NoEpisodes);
    }
    let registry = registry::Registry::bundled();
    let info = registry.info(agent_name)?;
    registry.agent(agent_name)?;
    let config = info.env_config(EnvConfig {
        noise,
        ..EnvConfig::default()
    });
    let results = par_map(episodes as usize, threads, |i| -> Result<_, EvalError> {
        let seed = first_seed.wrapping_add(i as u64);
        let mut policy = registry.agent(agent_name)?;
        let result = run_episode(scenario, &config, policy.as_mut(), seed)?;
        on_episode_done(&result);
        Ok(result)
    });
    let episodes = results.into_iter().collect::<Result<Vec<_>, EvalError>>()?;
    Ok(EvalReport::new(agent_name, &scenario.name, episodes))
}

/// `f(0), f(1), …, f(n − 1)` computed on up to `threads` worker threads (at least one), each
/// taking the next index as it becomes free; results in index order.
pub(crate) fn par_map<T, F>(n: usize, threads: usize, f: F) -> Vec<T>
where
    T: Send,
    F: Fn(usize) -> T + Sync,
{
    let next = AtomicUsize::new(0);
    let slots: Mutex<Vec<Option<T>>> = Mutex::new((0..n).map(|_| None).collect());
    let worker = || loop {
        let i = next.fetch_add(1, Ordering::Relaxed);
        if i >= n {
            break;
        }
        let value = f(i);
        slots.lock().expect("a worker panicked")[i] = Some(value);
    };
    std::thread::scope(|s| {
        for _ in 0..threads.clamp(1, n.max(1)) {
            s.spawn(worker);
        }
    });
    slots
        .into_inner()
        .expect("a worker panicked")
        .into_iter()
        .map(|v| v.expect("every index was computed"))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::policy::{Command, PolicyError};
    use std::sync::atomic::AtomicU32;

    /// A 2 m straight with a 40-step limit: short episodes for tests.
    fn short_straight() -> Scenario {
        let text = r#"
name = "short"
description = "test"
diameter_mm = 100
[[segments]]
type = "straight"
length = 2.0
[episode]
max_steps = 40
"#;
        Scenario::from_toml_str("short.toml", text).unwrap()
    }

    #[test]
    fn same_seeds_give_the_same_report_whatever_the_thread_count() {
        let sc = short_straight();
        let done = AtomicU32::new(0);
        let one = evaluate(&sc, "random", 4, 10, 1, |_| {
            done.fetch_add(1, Ordering::Relaxed);
        })
        .unwrap();
        let two = evaluate(&sc, "random", 4, 10, 2, |_| {}).unwrap();
        let three = evaluate(&sc, "random", 4, 10, 3, |_| {}).unwrap();
        assert_eq!(done.load(Ordering::Relaxed), 4);
        assert_eq!(one, two);
        assert_eq!(one, three);
        let seeds: Vec<u64> = one.episodes.iter().map(|e| e.seed).collect();
        assert_eq!(seeds, vec![10, 11, 12, 13]);
        assert!(one
            .episodes
            .iter()
            .all(|e| e.reason == EndReason::StepLimit && e.steps == 40 && !e.success));
        assert!((one.episodes[0].sim_s - 2.0).abs() < 1e-3);
        assert_ne!(one.episodes[0].distance_m, one.episodes[1].distance_m);
        assert_eq!(one.success_rate, 0.0);
        assert_eq!(one.agent, "random");
        assert_eq!(one.scenario, "short");
    }

    #[test]
    fn par_map_keeps_index_order() {
        for threads in [1, 2, 5] {
            assert_eq!(par_map(7, threads, |i| i * i), vec![0, 1, 4, 9, 16, 25, 36]);
        }
        assert!(par_map(0, 3, |i| i).is_empty());
    }

    #[test]
    fn naive_drive_moves_forward() {
        let report = evaluate(&short_straight(), "naive-drive", 1, 0, 1, |_| {}).unwrap();
        let e = &report.episodes[0];
        assert!(e.distance_m > 0.05, "{e:?}");
        assert_eq!(report.mean_distance_m, e.distance_m);
    }

    struct Failing;
    impl Policy for Failing {
        fn act(&mut self, ctx: &Context) -> Result<Command, PolicyError> {
            if ctx.env.info().steps < 3 {
                Ok(Command::flat([0.0; 12]))
            } else {
                Err(PolicyError::Other("out of ideas".into()))
            }
        }
    }

    #[test]
    fn a_policy_error_ends_the_episode_with_its_message() {
        let r = run_episode(&short_straight(), &EnvConfig::default(), &mut Failing, 0).unwrap();
        assert_eq!(r.reason, EndReason::PolicyError);
        assert_eq!(r.detail.as_deref(), Some("out of ideas"));
        assert_eq!(r.reason_text(), "policy_error (out of ideas)");
        assert_eq!(r.steps, 3);
        assert!(!r.success);
    }

    #[test]
    fn bad_requests_are_errors() {
        let sc = short_straight();
        let err = evaluate(&sc, "nobody", 1, 0, 1, |_| {}).unwrap_err();
        assert!(err.to_string().contains("unknown agent `nobody`"), "{err}");
        let err = evaluate(&sc, "random", 0, 0, 1, |_| {}).unwrap_err();
        assert!(matches!(err, EvalError::NoEpisodes), "{err}");
    }
}
