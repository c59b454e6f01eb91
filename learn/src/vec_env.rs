//! Environments stepped in parallel, one worker thread each, with automatic reset, episode
//! statistics, seeded episodes and exact restore: a worker logs the actions of its running
//! episode, and a resumed run replays them (the simulation is deterministic).

use pirate_sim::scenario::seeds;
use std::sync::mpsc::{channel, Receiver, Sender};
use std::thread::JoinHandle;

use serde::{Deserialize, Serialize};

use pirate_sim::env::{ResetNeeded, RewardTerms, Step};

use super::env::TrainEnv;
use super::error::{Fallible, LearnError};

/// Statistics of a finished episode.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeStats {
    /// Sum of rewards.
    pub reward: f32,
    /// Steps of the trained policy.
    pub steps: u32,
    /// Distance along the pipe from its entry at the end (m).
    pub distance_m: f32,
    /// Whether the goal was reached.
    pub success: bool,
    /// The reward summed by term.
    #[serde(default)]
    pub terms: RewardTerms,
    /// Whether it was a stretch lining the robot up for a climbing bend
    /// ([`TrainEnv::lines_up_for_climb`]).
    #[serde(default)]
    pub climb_alignment: bool,
}

/// One env's step as the trainer sees it.
#[derive(Clone, Debug)]
pub struct Stepped {
    /// The next observation (the first of a new episode if this one ended).
    pub obs: Vec<f32>,
    /// Reward of the step.
    pub reward: f32,
    /// The episode ended for good.
    pub terminated: bool,
    /// The episode was cut by its step limit: the last observation, to bootstrap from.
    pub truncated_obs: Option<Vec<f32>>,
    /// The finished episode, if one ended.
    pub episode: Option<EpisodeStats>,
}

/// A worker's running episode, enough to rebuild it exactly.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SlotState {
    /// Episodes this env has started.
    pub episode: u64,
    /// Actions of the running episode so far.
    pub actions: Vec<Vec<f32>>,
}

/// The seed of episode `episode` of env `index` in a run seeded `run_seed`: distinct per env
/// and episode, and never below [`seeds::TRAINING_FROM`] (development and evaluation networks
/// stay unseen).
pub fn episode_seed(run_seed: u64, offset: u64, index: usize, episode: u64) -> u64 {
    let mut z = run_seed
        .wrapping_mul(0x9E37_79B9_7F4A_7C15)
        .wrapping_add((index as u64) << 40)
        .wrapping_add(episode)
        .wrapping_add(offset);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    seeds::TRAINING_FROM + (z ^ (z >> 31)) % 1_000_000_000
}

struct Slot {
    env: Box<dyn TrainEnv>,
    index: usize,
    run_seed: u64,
    offset: u64,
    state: SlotState,
    reward: f32,
    terms: RewardTerms,
    obs: Vec<f32>,
}

impl Slot {
    fn begin(&mut self) -> Vec<f32> {
        self.state.episode += 1;
        self.state.actions.clear();
        self.reward = 0.0;
        self.terms = RewardTerms::default();
        self.obs = self.reset(self.state.episode);
        self.obs.clone()
    }

    /// Resets the env to the start of episode `episode` (1-based): part `(episode − 1) % k`
    /// of task `(episode − 1) / k + 1`, `k` being the env's episodes per task (with `k = 1`
    /// the task number is the episode number).
    fn reset(&mut self, episode: u64) -> Vec<f32> {
        let k = self.env.episodes_per_task().max(1);
        let n = episode.saturating_sub(1);
        let (task, part) = (n / k + 1, n % k);
        let seed = episode_seed(self.run_seed, self.offset, self.index, task);
        self.env.reset_part(seed, part).0
    }

    fn step(&mut self, action: Vec<f32>) -> Stepped {
        let Step {
            obs,
            reward,
            terminated,
            truncated,
            info,
        } = self.env.step(&action).unwrap_or_else(never_unreset);
        self.state.actions.push(action);
        self.reward += reward;
        self.terms.add(&info.reward_terms);
        if !(terminated || truncated) {
            self.obs = obs.clone();
            return Stepped {
                obs,
                reward,
                terminated,
                truncated_obs: None,
                episode: None,
            };
        }
        let episode = EpisodeStats {
            reward: self.reward,
            steps: self.state.actions.len() as u32,
            distance_m: info.progress_m,
            success: info.succeeded(),
            terms: self.terms,
            climb_alignment: self.env.lines_up_for_climb(),
        };
        Stepped {
            obs: self.begin(),
            reward,
            terminated,
            truncated_obs: (truncated && !terminated).then_some(obs),
            episode: Some(episode),
        }
    }

    fn restore(&mut self, state: SlotState) -> Vec<f32> {
        self.obs = self.reset(state.episode);
        self.reward = 0.0;
        self.terms = RewardTerms::default();
        for a in &state.actions {
            let s = self.env.step(a).unwrap_or_else(never_unreset);
            self.reward += s.reward;
            self.terms.add(&s.info.reward_terms);
            self.obs = s.obs;
        }
        self.state = state;
        self.obs.clone()
    }
}

/// A slot's env is reset by `begin` before its first step, so it is never stepped unreset.
fn never_unreset(e: ResetNeeded) -> Step {
    unreachable!("a slot begins its episode before stepping: {e}")
}

enum Request {
    Step(Vec<f32>),
    Restore(SlotState),
    State,
}

enum Reply {
    Stepped(Box<Stepped>),
    Obs(Vec<f32>),
    State(SlotState),
}

struct Worker {
    tx: Sender<Request>,
    rx: Receiver<Reply>,
    handle: Option<JoinHandle<()>>,
}

/// `n` environments on `n` threads.
pub struct VecEnv {
    workers: Vec<Worker>,
    obs: Vec<Vec<f32>>,
    obs_len: usize,
}

impl VecEnv {
    /// Starts one worker per env and begins each env's first episode.
    pub fn new(envs: Vec<Box<dyn TrainEnv>>, run_seed: u64, offset: u64) -> Self {
        let obs_len = envs.first().map_or(0, |e| e.observation_len());
        let mut workers = Vec::new();
        let mut obs = Vec::new();
        for (index, env) in envs.into_iter().enumerate() {
            let (tx, req_rx) = channel::<Request>();
            let (rep_tx, rx) = channel::<Reply>();
            let mut slot = Slot {
                env,
                index,
                run_seed,
                offset,
                state: SlotState {
                    episode: 0,
                    actions: Vec::new(),
                },
                reward: 0.0,
                terms: RewardTerms::default(),
                obs: Vec::new(),
            };
            let handle = std::thread::Builder::new()
                .name(format!("train-env-{index}"))
                .spawn(move || {
                    let first = slot.begin();
                    if rep_tx.send(Reply::Obs(first)).is_err() {
                        return;
                    }
                    while let Ok(req) = req_rx.recv() {
                        let reply = match req {
                            Request::Step(a) => Reply::Stepped(Box::new(slot.step(a))),
                            Request::Restore(s) => Reply::Obs(slot.restore(s)),
                            Request::State => Reply::State(slot.state.clone()),
                        };
                        if rep_tx.send(reply).is_err() {
                            return;
                        }
                    }
                })
                .expect("spawn an env worker");
            let worker = Worker {
                tx,
                rx,
                handle: Some(handle),
            };
            match worker.rx.recv() {
                Ok(Reply::Obs(o)) => obs.push(o),
                _ => panic!("env worker {index} died while starting"),
            }
            workers.push(worker);
        }
        Self {
            workers,
            obs,
            obs_len,
        }
    }

    /// Number of environments.
    pub fn len(&self) -> usize {
        self.workers.len()
    }

    /// Whether there are no environments.
    pub fn is_empty(&self) -> bool {
        self.workers.is_empty()
    }

    /// Observation length.
    pub fn obs_len(&self) -> usize {
        self.obs_len
    }

    /// The current observation of every env.
    pub fn obs(&self) -> &[Vec<f32>] {
        &self.obs
    }

    fn ask(&self, k: usize) -> Reply {
        self.workers[k]
            .rx
            .recv()
            .unwrap_or_else(|_| panic!("env worker {k} died"))
    }

    /// Steps every env with its action (all in parallel).
    pub fn step(&mut self, actions: Vec<Vec<f32>>) -> Vec<Stepped> {
        self.send(0, actions);
        self.receive(0..self.workers.len())
    }

    /// Starts stepping envs `first..first + actions.len()` with their actions and returns at
    /// once; [`VecEnv::receive`] collects their steps. The caller may act for other envs in
    /// the meantime (inference overlapping the env steps).
    pub fn send(&mut self, first: usize, actions: Vec<Vec<f32>>) {
        for (w, a) in self.workers[first..].iter().zip(actions) {
            w.tx.send(Request::Step(a)).expect("env worker alive");
        }
    }

    /// Waits for the steps of envs `range` started by [`VecEnv::send`], in env order.
    pub fn receive(&mut self, range: std::ops::Range<usize>) -> Vec<Stepped> {
        let out: Vec<Stepped> = range
            .clone()
            .map(|k| match self.ask(k) {
                Reply::Stepped(s) => *s,
                _ => unreachable!("a step request gets a step reply"),
            })
            .collect();
        for (o, s) in self.obs[range].iter_mut().zip(&out) {
            o.clone_from(&s.obs);
        }
        out
    }

    /// Every env's running episode.
    pub fn state(&self) -> Vec<SlotState> {
        for w in &self.workers {
            w.tx.send(Request::State).expect("env worker alive");
        }
        (0..self.workers.len())
            .map(|k| match self.ask(k) {
                Reply::State(s) => s,
                _ => unreachable!("a state request gets a state reply"),
            })
            .collect()
    }

    /// Rebuilds every env's running episode from [`VecEnv::state`]'s output.
    pub fn restore(&mut self, states: Vec<SlotState>) -> Fallible<()> {
        if states.len() != self.workers.len() {
            return Err(LearnError::CheckpointEnvs {
                saved: states.len(),
                running: self.workers.len(),
            });
        }
        for (w, s) in self.workers.iter().zip(states) {
            w.tx.send(Request::Restore(s)).expect("env worker alive");
        }
        for k in 0..self.workers.len() {
            match self.ask(k) {
                Reply::Obs(o) => self.obs[k] = o,
                _ => unreachable!("a restore request gets an observation"),
            }
        }
        Ok(())
    }
}

impl Drop for VecEnv {
    fn drop(&mut self) {
        for w in &mut self.workers {
            let (tx, _) = channel();
            drop(std::mem::replace(&mut w.tx, tx));
            if let Some(h) = w.handle.take() {
                let _ = h.join();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pirate_sim::env::{ActionSpace, Environment, Info};

    /// Two-step episodes in tasks of three: the observation names the task's seed, the part
    /// and the sum of the actions so far.
    struct Parts {
        seed: u64,
        part: u64,
        sum: f32,
        steps: u32,
    }

    impl Environment for Parts {
        type Action = [f32];
        fn observation_len(&self) -> usize {
            3
        }
        fn action_space(&self) -> ActionSpace {
            ActionSpace::Continuous { mask: vec![true] }
        }
        fn reset(&mut self, seed: u64) -> (Vec<f32>, Info) {
            self.reset_part(seed, 0)
        }
        fn step(&mut self, a: &[f32]) -> Result<Step, ResetNeeded> {
            self.sum += a[0];
            self.steps += 1;
            let mut info = Info::default();
            info.reward_terms.progress = a[0];
            Ok(Step {
                obs: self.obs(),
                reward: a[0],
                terminated: self.steps == 2,
                truncated: false,
                info,
            })
        }
    }

    impl Parts {
        fn obs(&self) -> Vec<f32> {
            vec![(self.seed % 1000) as f32, self.part as f32, self.sum]
        }
    }

    impl TrainEnv for Parts {
        fn episodes_per_task(&self) -> u64 {
            3
        }
        fn reset_part(&mut self, seed: u64, part: u64) -> (Vec<f32>, Info) {
            (self.seed, self.part, self.sum, self.steps) = (seed, part, 0.0, 0);
            (self.obs(), Info::default())
        }
    }

    fn parts() -> Box<dyn TrainEnv> {
        Box::new(Parts {
            seed: 0,
            part: 0,
            sum: 0.0,
            steps: 0,
        })
    }

    #[test]
    fn episodes_of_one_task_share_its_seed_and_a_restore_rebuilds_the_running_one() {
        let mut envs = VecEnv::new(vec![parts()], 7, 0);
        let mut starts = vec![envs.obs()[0].clone()];
        for _ in 0..6 {
            envs.step(vec![vec![0.5]]);
            if let Some(s) = envs.step(vec![vec![0.25]]).pop() {
                let episode = s.episode.unwrap();
                assert_eq!((episode.reward, episode.terms.progress), (0.75, 0.75));
                starts.push(s.obs);
            }
        }
        let part_of: Vec<f32> = starts.iter().map(|o| o[1]).collect();
        assert_eq!(part_of, [0.0, 1.0, 2.0, 0.0, 1.0, 2.0, 0.0]);
        let seeds: Vec<f32> = starts.iter().map(|o| o[0]).collect();
        assert!(seeds[0] == seeds[2] && seeds[3] == seeds[5] && seeds[0] != seeds[3]);
        envs.step(vec![vec![0.5]]);
        let state = envs.state();
        let mut again = VecEnv::new(vec![parts()], 7, 0);
        again.restore(state).unwrap();
        assert_eq!(again.obs(), envs.obs());
        // Episode 7, part 0 of task 3, one action replayed.
        assert_eq!(again.obs()[0][1..], [0.0, 0.5]);
    }
}
