//! One skill trained inside whole tasks run by a host agent (the scripted hierarchy): the
//! host's master decides, its other skills act, and whenever the master hands control to the
//! trained skill, the step is the learner's. The states the skill sees are the ones it meets
//! when composed, and the host's own skill labels each of them for behaviour cloning.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use pirate_sim::env::{
    EndReason, Env, EnvConfig, Environment, Info, ResetNeeded, RewardTerms, Step,
};

use super::env::{step_as, to_action, ActionSpace, Pipes, TrainEnv};
use super::error::{Fallible, LearnError};
use super::stretch::{Stretch, StretchConfig, Verdict};
use pirate_policies::policy::{Command, Context, Policy};
use pirate_policies::scripted::sensing::{self, Sensed};
use pirate_policies::skill::Skill;

/// Tries with fresh seeds before a reset gives up on reaching the trained skill.
const RESET_TRIES: u64 = 20;

/// Salt of the RNG that decides which of a task's stretches an episode starts at.
const SKIP_SALT: u64 = 0x5354_5245_5443_4845;

/// Most stretch starts kept from one task run (a network has a handful of bends).
const MAX_STARTS: usize = 16;

/// Steps of the host's own run of a stretch between two of the part-way starts kept from it
/// ([`StretchConfig::guided`]).
const GUIDE_EVERY: u32 = 20;

/// Most part-way starts kept from one of the host's stretches (a half-turn takes up to about
/// 260 steps).
const MAX_GUIDED: usize = 16;

/// Salt of the RNG that decides whether and where along the host's stretch an episode starts.
const GUIDE_SALT: u64 = 0x4755_4944_4544_5354;

/// One state of a task, kept to start episodes from.
struct Snapshot {
    /// The environment at that state (a snapshot of the whole simulation).
    env: Env,
    /// The observation there.
    obs: Vec<f32>,
}

/// A state where the host handed control to the trained skill, and states part-way along the
/// host's own run of that stretch (kept with [`StretchConfig::guided`] only).
struct Start {
    /// The hand-over (whose privileged state a stretch started along works on).
    handover: Snapshot,
    /// Every [`GUIDE_EVERY`] steps of the host's stretch after it, in order.
    along: Vec<Snapshot>,
    /// Whether the stretch lines the robot up for a climbing bend
    /// ([`Stretch::lines_up_for_climb`]).
    climb: bool,
}

/// The stretch starts of one task run by the host.
struct Task {
    /// The seed the task was asked for.
    seed: u64,
    /// Its starts, in the order the host met them (empty: no run reached the skill).
    starts: Vec<Start>,
}

/// Where the host left the episode: at a switch of control, or at its end.
enum Handover {
    /// The skill to act next changed; the rewards the host collected on the way.
    Switch(RewardTerms),
    /// The episode ended under the host, with the step that ended it (rewards summed).
    Ended(Step),
}

/// The trained skill within tasks run by `host` (a hierarchical agent). Without a stretch
/// configuration an episode is the whole task; with one, an episode is one stretch of the
/// skill (see [`crate::stretch`]).
pub struct HostedSkillEnv {
    pipes: Pipes,
    host: Box<dyn Policy>,
    skill: Skill,
    obs: Vec<f32>,
    label: Vec<f32>,
    /// The host's command for the current state, not yet executed.
    pending: Option<Command>,
    over: bool,
    stretch: Option<StretchConfig>,
    running: Option<Stretch>,
    gamma: f32,
    /// The task whose snapshots episodes start from (with `episodes_per_task` above 1).
    task: Option<Task>,
    /// The hand-over's state of the stretch an episode starts along (a guided start), until
    /// the stretch begins.
    along_from: Option<Sensed>,
}

impl HostedSkillEnv {
    /// Environments over `scenarios` under `config`, with `host` running everything but `skill`.
    pub fn new(
        scenarios: &[String],
        config: &EnvConfig,
        host: Box<dyn Policy>,
        skill: Skill,
    ) -> Fallible<Self> {
        Ok(Self {
            pipes: Pipes::new(scenarios, config)?,
            host,
            skill,
            obs: Vec::new(),
            label: vec![0.0; 12],
            pending: None,
            over: false,
            stretch: None,
            running: None,
            gamma: 1.0,
            task: None,
            along_from: None,
        })
    }

    /// The same env with episodes that are single stretches of the skill, judged by
    /// `stretch`; `gamma` is the learner's discount, which the shaping rewards use.
    pub fn with_stretches(mut self, stretch: StretchConfig, gamma: f32) -> Self {
        self.stretch = Some(stretch);
        self.gamma = gamma;
        self
    }

    /// The robot's environment of the running episode (its world, camera and configuration).
    pub fn env(&self) -> &Env {
        self.pipes.env()
    }

    /// Lets the host act until control switches to the trained skill (`to_skill`), keeping
    /// its action as the label, or away from it (`!to_skill`); or until the episode ends.
    /// With `along`, keeps a snapshot there every [`GUIDE_EVERY`] steps of the host's own
    /// run of the trained skill.
    fn run_host(&mut self, to_skill: bool, mut along: Option<&mut Vec<Snapshot>>) -> Handover {
        let mut terms = RewardTerms::default();
        let mut own = 0u32;
        loop {
            let command = match self.pending.take() {
                Some(c) => c,
                None => {
                    let ctx = Context {
                        obs: &self.obs,
                        env: self.pipes.env(),
                    };
                    match self.host.act(&ctx) {
                        Ok(c) => c,
                        Err(e) => {
                            let detail = format!("the host agent failed: {e}");
                            tracing::warn!("{detail}; the episode ends");
                            return Handover::Ended(self.end_now(terms, detail));
                        }
                    }
                }
            };
            if (command.skill == Some(self.skill)) == to_skill {
                self.label = command.action().to_vec();
                self.pending = Some(command);
                return Handover::Switch(terms);
            }
            if command.skill == Some(self.skill) {
                if let Some(kept) = along.as_deref_mut() {
                    if own > 0 && own.is_multiple_of(GUIDE_EVERY) && kept.len() < MAX_GUIDED {
                        kept.push(self.snapshot());
                    }
                }
                own += 1;
            }
            let step = match step_as(self.pipes.env_mut(), command.skill, command.action()) {
                Ok(step) => step,
                Err(e) => {
                    let detail = format!("the host agent could not step: {e}");
                    tracing::warn!("{detail}; the episode ends");
                    return Handover::Ended(self.end_now(terms, detail));
                }
            };
            terms.add(&step.info.reward_terms);
            self.obs.clone_from(&step.obs);
            if step.terminated || step.truncated {
                return Handover::Ended(paid(step, terms));
            }
        }
    }

    /// The step that ends the episode at the current state because the host could not go on
    /// (`detail` says why), paying `terms`: truncated, since the trained skill did not end
    /// it, with [`EndReason::PolicyError`] and `detail` as its end.
    fn end_now(&mut self, terms: RewardTerms, detail: String) -> Step {
        self.over = true;
        let mut info = self.pipes.env().info();
        info.end = Some(EndReason::PolicyError);
        info.end_detail = Some(detail);
        paid(
            Step {
                obs: self.obs.clone(),
                reward: 0.0,
                terminated: false,
                truncated: true,
                info,
            },
            terms,
        )
    }

    /// The current state, to start episodes from.
    fn snapshot(&self) -> Snapshot {
        Snapshot {
            env: self.pipes.env().clone(),
            obs: self.obs.clone(),
        }
    }

    /// A fresh task `seed`: the network built, the robot at its start, the host reset.
    fn begin_task(&mut self, seed: u64) {
        self.obs = self.pipes.reset(seed).0;
        self.host.reset(seed);
        self.pending = None;
        self.over = false;
    }

    /// Runs the host from a fresh task `seed` to the trained skill's first stretch, and on
    /// past each stretch with probability `skip` (the host's own skill running it). Whether
    /// it reached a stretch that the learner takes.
    fn start(&mut self, seed: u64, skip: f32) -> bool {
        self.begin_task(seed);
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ SKIP_SALT);
        loop {
            if let Handover::Ended(_) = self.run_host(true, None) {
                return false;
            }
            if rng.random::<f32>() >= skip {
                return true;
            }
            if let Handover::Ended(_) = self.run_host(false, None) {
                return false;
            }
        }
    }

    /// Runs the host through the whole task `seed` (its own skill taking every stretch),
    /// keeping a snapshot at each state where it hands control to the trained skill, and
    /// (with [`StretchConfig::guided`]) along the host's run of each stretch.
    fn gather(&mut self, seed: u64) -> Vec<Start> {
        self.begin_task(seed);
        let guided = self.stretch.is_some_and(|c| c.guided > 0.0);
        let mut starts = Vec::new();
        while starts.len() < MAX_STARTS {
            if let Handover::Ended(_) = self.run_host(true, None) {
                break;
            }
            let handover = self.snapshot();
            let climb = self.lines_up_for_climb_here();
            let mut along = Vec::new();
            let ended = matches!(
                self.run_host(false, guided.then_some(&mut along)),
                Handover::Ended(_)
            );
            starts.push(Start {
                handover,
                along,
                climb,
            });
            if ended {
                break;
            }
        }
        starts
    }

    /// Puts the episode at start `part` (in turn) of task `seed`, running the task first
    /// unless it is the one already gathered: at its hand-over, or with probability
    /// [`StretchConfig::guided`] at a state along the host's run of it (the same for the
    /// same seed and part). Whether there was a start to put it at.
    fn start_from_snapshot(&mut self, seed: u64, part: u64) -> bool {
        if self.task.as_ref().is_none_or(|t| t.seed != seed) {
            let mut starts = Vec::new();
            for k in 0..RESET_TRIES {
                starts = self.gather(retry_seed(seed, k));
                if !starts.is_empty() {
                    break;
                }
            }
            self.task = Some(Task { seed, starts });
        }
        let (guided, climb_share) = self
            .stretch
            .map_or((0.0, 0.0), |c| (c.guided, c.climb_share));
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ GUIDE_SALT ^ part.rotate_left(32));
        let (draw, at) = (rng.random::<f32>(), rng.random::<f32>());
        let to_climb = climb_share > 0.0 && rng.random::<f32>() < climb_share;
        let Some(start) = self.task.as_ref().and_then(|t| {
            let only_climbs = to_climb && t.starts.iter().any(|s| s.climb);
            let pool = || t.starts.iter().filter(move |s| !only_climbs || s.climb);
            let n = pool().count() as u64;
            (n > 0).then(|| pool().nth((part % n) as usize)).flatten()
        }) else {
            return false;
        };
        let snapshot = match start.along.len() {
            n if n > 0 && draw < guided => {
                self.along_from = start.handover.env.world().map(sensing::sense);
                &start.along[((at * n as f32) as usize).min(n - 1)]
            }
            _ => &start.handover,
        };
        *self.pipes.env_mut() = snapshot.env.clone();
        self.obs.clone_from(&snapshot.obs);
        self.pending = None;
        self.over = false;
        true
    }

    /// Begins judging a stretch at the current state (with a stretch configuration); a
    /// guided start's works on the bend of its hand-over.
    fn begin_stretch(&mut self) {
        let along_from = self.along_from.take();
        self.running = match (&self.stretch, self.sensed()) {
            (Some(c), Some(sensed)) => Some(match along_from {
                Some(handover) => Stretch::begin_along(self.skill, &handover, &sensed, c),
                None => Stretch::begin(self.skill, &sensed, c),
            }),
            _ => None,
        };
    }

    /// Whether a stretch of the trained skill starting at the current state would line the
    /// robot up for a climbing bend.
    fn lines_up_for_climb_here(&self) -> bool {
        match (&self.stretch, self.sensed()) {
            (Some(c), Some(s)) => Stretch::begin(self.skill, &s, c).lines_up_for_climb(),
            _ => false,
        }
    }

    /// Whether episodes start from snapshots of a task run once.
    fn snapshots(&self) -> bool {
        self.episodes_per_task() > 1
    }

    /// The privileged state of the running episode's world, for judging a stretch.
    fn sensed(&self) -> Option<Sensed> {
        self.pipes.env().world().map(sensing::sense)
    }

    /// Ends or continues the running stretch after the learner's `step`.
    fn judge_stretch(&mut self, mut step: Step, c: &StretchConfig) -> Step {
        let sensed = self.sensed();
        let (Some(running), Some(s)) = (self.running.as_mut(), sensed) else {
            return step;
        };
        let verdict = running.judge(&s, step.info.succeeded(), c);
        let over = verdict.is_some_and(Verdict::is_terminal) || step.terminated;
        step.info.reward_terms.shaping = running.shaping(&s, over, self.gamma, c);
        step.info.reward_terms.progress = running.paid_progress(step.info.reward_terms.progress, c);
        let Some(verdict) = verdict else {
            return settled(step);
        };
        if step.terminated && !step.info.succeeded() {
            return settled(step);
        }
        step.terminated = verdict.is_terminal();
        step.truncated = !verdict.is_terminal();
        match verdict {
            Verdict::Reached => {
                step.info.reward_terms.bonus = c.bonus;
                step.info.end = Some(EndReason::Success);
            }
            Verdict::TooLong => step.info.end = Some(EndReason::StepLimit),
            lost => {
                step.info.reward_terms.penalty = -c.failure_penalty;
                step.info.end = None;
                step.info.end_detail = Some(format!("{lost:?}"));
            }
        }
        settled(step)
    }
}

/// `step` paying `terms`: its info's terms, and their sum as its reward.
fn paid(mut step: Step, terms: RewardTerms) -> Step {
    step.info.reward_terms = terms;
    step.reward = terms.total();
    step
}

/// `step` paying the terms its info holds.
fn settled(step: Step) -> Step {
    let terms = step.info.reward_terms;
    paid(step, terms)
}

/// The seed of try `k` at reaching the skill from task `seed` (try 0 is the task itself).
fn retry_seed(seed: u64, k: u64) -> u64 {
    seed.wrapping_add(k.wrapping_mul(0x1_0000_0000))
}

impl Environment for HostedSkillEnv {
    type Action = [f32];

    fn observation_len(&self) -> usize {
        self.pipes.env().observation_len()
    }

    fn action_space(&self) -> ActionSpace {
        ActionSpace::Continuous {
            mask: self.skill.mask().to_vec(),
        }
    }

    /// The first episode of task `seed` ([`TrainEnv::reset_part`] with part 0).
    fn reset(&mut self, seed: u64) -> (Vec<f32>, Info) {
        self.reset_part(seed, 0)
    }

    fn step(&mut self, values: &[f32]) -> Result<Step, ResetNeeded> {
        if self.over {
            let detail = format!(
                "no {} episode is running (it ended, or the reset reached none): reset",
                self.skill.name()
            );
            return Ok(self.end_now(RewardTerms::default(), detail));
        }
        self.pending = None;
        let step = step_as(self.pipes.env_mut(), Some(self.skill), &to_action(values))?;
        self.obs.clone_from(&step.obs);
        if let Some(c) = self.stretch {
            let step = self.judge_stretch(step, &c);
            self.over = step.terminated || step.truncated;
            return Ok(step);
        }
        if step.terminated || step.truncated {
            return Ok(step);
        }
        let mine = step.info.reward_terms;
        Ok(match self.run_host(true, None) {
            Handover::Switch(more) => paid(
                Step {
                    obs: self.obs.clone(),
                    info: self.pipes.env().info(),
                    ..step
                },
                mine + more,
            ),
            Handover::Ended(end) => {
                let host = end.info.reward_terms;
                paid(end, mine + host)
            }
        })
    }
}

impl TrainEnv for HostedSkillEnv {
    /// Whether the running stretch is an Enter Turn's lining up for a climbing bend.
    fn lines_up_for_climb(&self) -> bool {
        self.running
            .as_ref()
            .is_some_and(Stretch::lines_up_for_climb)
    }

    /// The host's own skill's action for the current state (asked of the host once per state).
    fn expert_action(&mut self) -> Fallible<Vec<f32>> {
        if self.snapshots() {
            return Err(LearnError::NoExpertInSnapshots);
        }
        if self.pending.is_none() && !self.over {
            let ctx = Context {
                obs: &self.obs,
                env: self.pipes.env(),
            };
            let command = self.host.act(&ctx).map_err(LearnError::Expert)?;
            self.label = command.action().to_vec();
            self.pending = Some(command);
        }
        Ok(self.label.clone())
    }

    fn episodes_per_task(&self) -> u64 {
        self.stretch
            .map_or(1, |c| u64::from(c.episodes_per_task.max(1)))
    }

    fn reset_part(&mut self, seed: u64, part: u64) -> (Vec<f32>, Info) {
        let reached = if self.snapshots() {
            self.start_from_snapshot(seed, part)
        } else {
            let skip = self.stretch.as_ref().map_or(0.0, |c| c.skip);
            (0..RESET_TRIES).any(|k| self.start(retry_seed(seed, k), skip))
        };
        if reached {
            self.begin_stretch();
        } else {
            tracing::warn!("no episode from seed {seed} reached {}", self.skill.name());
            self.over = true;
        }
        (self.obs.clone(), self.pipes.env().info())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pirate_policies::registry;
    use pirate_policies::scripted::sensing::Bend;

    #[test]
    fn the_trained_skill_meets_the_states_of_the_whole_task() {
        let scenarios = vec!["static-3-junction".to_string()];
        let host = registry::Registry::bundled().agent("scripted").unwrap();
        let mut env =
            HostedSkillEnv::new(&scenarios, &EnvConfig::default(), host, Skill::EnterTurn).unwrap();
        env.reset(1000);
        let mut steps = 0;
        let mut last = Step {
            obs: Vec::new(),
            reward: 0.0,
            terminated: false,
            truncated: false,
            info: Info::default(),
        };
        while steps < 3000 && !(last.terminated || last.truncated) {
            let label = env.expert_action().unwrap();
            last = env.step(&label).unwrap();
            steps += 1;
        }
        // Enter Turn acts at the bends only, so the host ran the straights in between; with
        // the expert's own labels executed the task is the scripted agent's, which succeeds.
        assert!(
            last.info.succeeded(),
            "ended at {} m after {steps} steps",
            last.info.progress_m
        );
        assert!(last.info.progress_m > 2.0);
        assert!(steps < 2000, "{steps} Enter Turn steps");
    }

    /// The scripted agent, failing whenever it would run Exit Turn.
    struct FailsAtExitTurn(Box<dyn Policy>);

    impl Policy for FailsAtExitTurn {
        fn reset(&mut self, seed: u64) {
            self.0.reset(seed);
        }

        fn act(&mut self, ctx: &Context) -> Result<Command, pirate_policies::policy::PolicyError> {
            let command = self.0.act(ctx)?;
            if command.skill == Some(Skill::ExitTurn) {
                return Err(pirate_policies::policy::PolicyError::Other(
                    "exit turn is broken".into(),
                ));
            }
            Ok(command)
        }
    }

    #[test]
    fn a_host_that_fails_ends_the_episode_truncated_naming_the_failure() {
        let scripted = registry::Registry::bundled().agent("scripted").unwrap();
        let host = Box::new(FailsAtExitTurn(scripted));
        let scenarios = vec!["bend-1d".to_string()];
        let mut env =
            HostedSkillEnv::new(&scenarios, &EnvConfig::default(), host, Skill::EnterTurn).unwrap();
        env.reset(1000);
        let mut last = None;
        for _ in 0..3000 {
            let label = env.expert_action().unwrap();
            let step = env.step(&label).unwrap();
            if step.terminated || step.truncated {
                last = Some(step);
                break;
            }
        }
        let last = last.expect("the episode ended");
        assert!(last.truncated && !last.terminated, "{:?}", last.info.end);
        assert_eq!(last.info.end, Some(EndReason::PolicyError));
        let detail = last.info.end_detail.clone().unwrap();
        assert!(detail.contains("exit turn is broken"), "{detail}");
        let after = env.step(&env.label.clone()).unwrap();
        assert!(after.truncated && after.info.end == Some(EndReason::PolicyError));
        assert!(
            after.info.end_detail.unwrap().contains("reset"),
            "a step after the end says to reset"
        );
    }

    /// Runs `episodes` stretches of `skill` driven by `act` (given the env); returns the
    /// verdict-like outcome (success, failure detail, or cut) and length of each.
    fn stretches(
        skill: Skill,
        scenario: &str,
        episodes: u64,
        mut act: impl FnMut(&mut HostedSkillEnv) -> Vec<f32>,
    ) -> Vec<(String, u32)> {
        let host = registry::Registry::bundled().agent("scripted").unwrap();
        let mut env =
            HostedSkillEnv::new(&[scenario.to_string()], &EnvConfig::default(), host, skill)
                .unwrap()
                .with_stretches(StretchConfig::default(), 0.99);
        (0..episodes)
            .map(|k| {
                env.reset(1000 + k);
                let mut n = 0;
                loop {
                    let a = act(&mut env);
                    let step = env.step(&a).unwrap();
                    n += 1;
                    assert_eq!(step.reward, step.info.reward_terms.total());
                    if step.terminated || step.truncated {
                        let bonus = step.info.reward_terms.bonus;
                        assert_eq!(bonus, if step.info.succeeded() { 5.0 } else { 0.0 });
                        let how = match (step.info.end, step.info.end_detail) {
                            (Some(e), _) => e.to_string(),
                            (None, Some(d)) => d,
                            (None, None) => "?".into(),
                        };
                        return (how, n);
                    }
                }
            })
            .collect()
    }

    #[test]
    fn stretches_end_at_the_skills_goal_or_when_the_robot_loses_it() {
        for skill in Skill::ALL {
            let expert = stretches(skill, "dynamic-3-junction", 8, |e| {
                e.expert_action().unwrap()
            });
            let reached = expert.iter().filter(|(how, _)| how == "success").count();
            // The scripted skills reach their own goal from the states the host hands over.
            assert!(reached >= 6, "{skill}: {expert:?}");
            assert!(expert.iter().all(|(_, n)| *n <= 400), "{skill}: {expert:?}");
        }
        // Doing nothing in a turn loses the robot's hold: the stretch fails well before its
        // cut (400 steps).
        let limp = stretches(Skill::EnterTurn, "dynamic-3-junction", 4, |_| vec![0.0; 12]);
        assert!(
            limp.iter().all(|(how, n)| how != "success" && *n < 250),
            "{limp:?}"
        );
    }

    /// An Enter Turn env over `skill-stretches` whose episodes start from 4 snapshots of a
    /// task, a share `guided` of them part-way along the host's stretch.
    fn snapshot_env(guided: f32) -> HostedSkillEnv {
        let host = registry::Registry::bundled().agent("scripted").unwrap();
        let c = StretchConfig {
            episodes_per_task: 4,
            guided,
            ..StretchConfig::default()
        };
        HostedSkillEnv::new(
            &["skill-stretches".to_string()],
            &EnvConfig::default(),
            host,
            Skill::EnterTurn,
        )
        .unwrap()
        .with_stretches(c, 0.99)
    }

    #[test]
    fn guided_starts_lie_along_the_hosts_own_stretch() {
        let bend = |e: &HostedSkillEnv| e.running.as_ref().and_then(|r| r.bend().copied());
        let mut plain = snapshot_env(0.0);
        let handovers: Vec<(u32, Option<Bend>)> = (0..8)
            .map(|p| (plain.reset_part(1002, p).1.steps, bend(&plain)))
            .collect();
        let mut guided = snapshot_env(0.9);
        let mut starts = Vec::new();
        for p in 0..8 {
            starts.push(guided.reset_part(1002, p));
            // Its stretch works on the bend the hand-over's does, wherever the rules look.
            assert_eq!(bend(&guided), handovers[p as usize].1, "part {p}");
        }
        let later = (0..8)
            .filter(|&p| starts[p].1.steps > handovers[p].0)
            .count();
        // About nine in ten start part-way: after the hand-over, at most the kept span on.
        assert!(later >= 5, "{handovers:?} against {starts:?}");
        for (p, (_, info)) in starts.iter().enumerate() {
            assert!(info.steps >= handovers[p].0);
            assert!(info.steps <= handovers[p].0 + GUIDE_EVERY * MAX_GUIDED as u32);
        }
        assert_eq!(snapshot_env(0.9).reset_part(1002, 5), starts[5]);
    }

    #[test]
    fn snapshot_starts_are_the_same_for_a_seed_and_part_whatever_ran_before() {
        let env = || snapshot_env(0.0);
        let mut a = env();
        assert_eq!(a.episodes_per_task(), 4);
        let firsts: Vec<(Vec<f32>, Info)> = (0..4).map(|p| a.reset_part(1002, p)).collect();
        // The starts are hand-overs at the task's different bends, after the host's run-up.
        assert!(firsts.iter().any(|(_, info)| info.steps > 0));
        assert_ne!(firsts[0].0, firsts[1].0);
        let mut b = env();
        assert_eq!(b.reset_part(1002, 3), firsts[3]);
        assert!(matches!(
            b.expert_action(),
            Err(LearnError::NoExpertInSnapshots)
        ));
        // The stretch runs from the snapshot and is judged: holding still fails it.
        let mut n = 0;
        let end = loop {
            let step = b.step(&[0.0; 12]).unwrap();
            n += 1;
            if step.terminated || step.truncated {
                break step;
            }
        };
        assert!(
            !end.info.succeeded() && n <= 400,
            "{n} steps: {:?}",
            end.info
        );
    }

    /// The largest roll error (rad) at which the host hands the robot over to line it up
    /// for a climbing bend, over parts 0..12 of tasks `seeds` of `skill-stretches-climbing`,
    /// with the host's Enter Turn skipping the turns before climbs in `share` of its tasks.
    fn climb_alignment_roll(share: f32, seeds: std::ops::Range<u64>) -> f32 {
        let mut env = climbing_env(share, 0.0);
        let mut worst: f32 = 0.0;
        for seed in seeds {
            for part in 0..12 {
                env.reset_part(seed, part);
                let s = env.sensed().unwrap();
                let climb = pirate_policies::handoff::focus(&s).is_some_and(|b| b.climbing);
                assert_eq!(env.lines_up_for_climb(), climb, "task {seed} part {part}");
                if climb {
                    worst = worst.max(s.front_roll_error.map_or(0.0, f32::abs));
                }
            }
        }
        worst
    }

    /// An Enter Turn env over `skill-stretches-climbing` serving 12 episodes a task, its host's
    /// Enter Turn skipping the turns before climbs in `skips` of its tasks, a share
    /// `climb_share` of its episodes drawn from the climb alignments.
    fn climbing_env(skips: f32, climb_share: f32) -> HostedSkillEnv {
        let host = crate::run::host_agent(
            pirate_policies::onnx::card::SCRIPTED,
            None,
            Skill::EnterTurn,
            skips,
        )
        .unwrap();
        let c = StretchConfig {
            episodes_per_task: 12,
            climb_share,
            ..StretchConfig::default()
        };
        HostedSkillEnv::new(
            &["skill-stretches-climbing".to_string()],
            &EnvConfig::default(),
            host,
            Skill::EnterTurn,
        )
        .unwrap()
        .with_stretches(c, 0.99)
    }

    #[test]
    fn a_climb_share_draws_that_share_of_episodes_from_the_climb_alignments() {
        let climbs = |climb_share: f32| {
            let mut env = climbing_env(1.0, climb_share);
            let mut n = 0;
            for seed in 1000..1002 {
                for part in 0..12 {
                    env.reset_part(seed, part);
                    n += usize::from(env.lines_up_for_climb());
                }
            }
            n
        };
        let (plain, half, all) = (climbs(0.0), climbs(0.5), climbs(1.0));
        assert!(plain > 0, "the tasks have climb alignments to draw");
        assert_eq!(all, 24, "every episode a climb alignment");
        assert!(plain < half && half < all, "{plain} < {half} < {all}");
    }

    #[test]
    fn a_host_that_skips_the_turn_before_a_climb_hands_over_alignments_far_off() {
        let plain = climb_alignment_roll(0.0, 1000..1004);
        let skipping = climb_alignment_roll(1.0, 1000..1004);
        assert!(
            skipping > plain + 0.5,
            "plain {plain} rad, skipping {skipping} rad"
        );
    }
}
