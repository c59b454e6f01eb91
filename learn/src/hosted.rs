//! One skill trained inside whole tasks run by a host agent (the scripted hierarchy): the
//! host's master decides, its other skills act, and whenever the master hands control to the
//! trained skill, the step is the learner's. The states the skill sees are the ones it meets
//! when composed, and the host's own skill labels each of them for behaviour cloning.

use pirate_sim::env::{EnvConfig, Environment, Info, ResetNeeded, Step};

use super::env::{step_as, to_action, ActionSpace, Pipes, TrainEnv};
use super::error::Fallible;
use pirate_policies::policy::{Context, Policy};
use pirate_policies::skill::Skill;

/// Tries with fresh seeds before a reset gives up on reaching the trained skill.
const RESET_TRIES: u64 = 20;

/// Where the host left the episode: at a state of the trained skill, or at its end.
enum Handover {
    /// The trained skill acts next; the rewards the host collected on the way.
    Skill(f32),
    /// The episode ended under the host, with the step that ended it (rewards summed).
    Ended(Step),
}

/// The trained skill within tasks run by `host` (a hierarchical agent).
pub struct HostedSkillEnv {
    pipes: Pipes,
    host: Box<dyn Policy>,
    skill: Skill,
    obs: Vec<f32>,
    label: Vec<f32>,
    over: bool,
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
            over: false,
        })
    }

    /// Lets the host act until it hands control to the trained skill (keeping its action as
    /// the label) or the episode ends.
    fn advance(&mut self) -> Handover {
        let mut reward = 0.0;
        loop {
            let ctx = Context {
                obs: &self.obs,
                env: self.pipes.env(),
            };
            let command = match self.host.act(&ctx) {
                Ok(c) => c,
                Err(e) => {
                    tracing::warn!("host agent failed, the episode ends: {e}");
                    return Handover::Ended(self.end_now(reward));
                }
            };
            if command.skill == Some(self.skill) {
                self.label = command.action().to_vec();
                return Handover::Skill(reward);
            }
            let step = match step_as(self.pipes.env_mut(), command.skill, command.action()) {
                Ok(step) => step,
                Err(e) => {
                    tracing::warn!("host agent could not step, the episode ends: {e}");
                    return Handover::Ended(self.end_now(reward));
                }
            };
            reward += step.reward;
            self.obs.clone_from(&step.obs);
            if step.terminated || step.truncated {
                return Handover::Ended(Step { reward, ..step });
            }
        }
    }

    /// A terminal step at the current state (the host could not go on).
    fn end_now(&mut self, reward: f32) -> Step {
        self.over = true;
        Step {
            obs: self.obs.clone(),
            reward,
            terminated: true,
            truncated: false,
            info: self.pipes.env().info(),
        }
    }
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

    fn reset(&mut self, seed: u64) -> (Vec<f32>, Info) {
        for k in 0..RESET_TRIES {
            let s = seed.wrapping_add(k.wrapping_mul(0x1_0000_0000));
            self.obs = self.pipes.reset(s).0;
            self.host.reset(s);
            self.over = false;
            if let Handover::Skill(_) = self.advance() {
                return (self.obs.clone(), self.pipes.env().info());
            }
        }
        tracing::warn!("no episode from seed {seed} reached {}", self.skill.name());
        self.over = true;
        (self.obs.clone(), self.pipes.env().info())
    }

    fn step(&mut self, values: &[f32]) -> Result<Step, ResetNeeded> {
        if self.over {
            return Ok(self.end_now(0.0));
        }
        let step = step_as(self.pipes.env_mut(), Some(self.skill), &to_action(values))?;
        self.obs.clone_from(&step.obs);
        if step.terminated || step.truncated {
            return Ok(step);
        }
        Ok(match self.advance() {
            Handover::Skill(more) => Step {
                obs: self.obs.clone(),
                reward: step.reward + more,
                info: self.pipes.env().info(),
                ..step
            },
            Handover::Ended(end) => Step {
                reward: step.reward + end.reward,
                ..end
            },
        })
    }
}

impl TrainEnv for HostedSkillEnv {
    fn expert_action(&mut self) -> Fallible<Vec<f32>> {
        Ok(self.label.clone())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pirate_policies::registry;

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
}
