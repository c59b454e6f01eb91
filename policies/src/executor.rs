//! The hierarchical executor: a master picks a skill, the skill runs for up to
//! [`OPTION_STEPS`] control steps or until its own end condition, then the master picks again.
//!
//! The master sees the observation only at those decision points. The skill's action mask and
//! control modes (the paper's Table II) are enforced here through [`Skill::command`], whatever
//! the skill outputs. Master
//! and skills are independent boxes, so any master (scripted, learned, a human relayed by the
//! server) runs over any set of skills.

use crate::policy::{Command, Context, Policy, PolicyError};
use crate::skill::Skill;

/// Control steps a skill runs before the master decides again (the paper's 30).
pub const OPTION_STEPS: u32 = 30;

/// The high-level policy: chooses which skill runs next.
pub trait Master: Send {
    /// Prepares for a new episode.
    fn reset(&mut self, _seed: u64) {}

    /// The skill to run from this decision point.
    fn choose(&mut self, ctx: &Context) -> Result<Skill, PolicyError>;
}

/// The three skill policies, in [`Skill::ALL`] order.
pub type SkillSet = [Box<dyn Policy>; 3];

/// A master over three skills, itself a [`Policy`].
pub struct Hierarchical {
    master: Box<dyn Master>,
    skills: SkillSet,
    option_steps: u32,
    active: Option<(Skill, u32)>,
    decisions: u32,
}

impl Hierarchical {
    /// A master over `skills` (ordered as [`Skill::ALL`]) with the paper's 30-step options.
    pub fn new(master: Box<dyn Master>, skills: SkillSet) -> Self {
        Self::with_option_steps(master, skills, OPTION_STEPS)
    }

    /// As [`Hierarchical::new`] with options of at most `option_steps` control steps.
    pub fn with_option_steps(master: Box<dyn Master>, skills: SkillSet, option_steps: u32) -> Self {
        Self {
            master,
            skills,
            option_steps: option_steps.max(1),
            active: None,
            decisions: 0,
        }
    }

    /// The running skill and how many steps it has run.
    pub fn active(&self) -> Option<(Skill, u32)> {
        self.active
    }

    /// How many times the master has chosen since the episode began.
    pub fn decisions(&self) -> u32 {
        self.decisions
    }

    fn needs_decision(&self, ctx: &Context) -> bool {
        match self.active {
            None => true,
            Some((skill, steps)) => {
                steps >= self.option_steps || self.skills[skill.index()].done(ctx)
            }
        }
    }
}

impl Policy for Hierarchical {
    fn reset(&mut self, seed: u64) {
        self.master.reset(seed);
        for (k, s) in self.skills.iter_mut().enumerate() {
            s.reset(seed.wrapping_add(k as u64 + 1));
        }
        self.active = None;
        self.decisions = 0;
    }

    fn act(&mut self, ctx: &Context) -> Result<Command, PolicyError> {
        if self.needs_decision(ctx) {
            let skill = self.master.choose(ctx)?;
            self.skills[skill.index()].activate(ctx);
            self.active = Some((skill, 0));
            self.decisions += 1;
        }
        let (skill, steps) = self.active.expect("a skill is active after a decision");
        let out = self.skills[skill.index()].act(ctx)?;
        self.active = Some((skill, steps + 1));
        Ok(Command::of_skill(skill, out.action()))
    }

    fn activity(&self) -> Option<String> {
        let (skill, _) = self.active?;
        Some(match self.skills[skill.index()].activity() {
            Some(phase) => format!("{}: {phase}", skill.name()),
            None => skill.name().to_string(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pirate_sim::env::{Env, EnvConfig};
    use pirate_sim::scenario;
    use std::sync::{Arc, Mutex};

    /// Records every observation it is shown; picks skills from a script.
    struct ScriptedMaster {
        picks: Vec<Skill>,
        seen: Arc<Mutex<Vec<usize>>>,
    }

    impl Master for ScriptedMaster {
        fn choose(&mut self, ctx: &Context) -> Result<Skill, PolicyError> {
            let mut seen = self.seen.lock().unwrap();
            let k = seen.len();
            seen.push(ctx.env.info().steps as usize);
            Ok(self.picks[k % self.picks.len()])
        }
    }

    /// Outputs all ones; says it is done after `stop_after` steps since activation.
    struct Ones {
        stop_after: Option<u32>,
        since: u32,
    }

    impl Policy for Ones {
        fn activate(&mut self, _ctx: &Context) {
            self.since = 0;
        }
        fn act(&mut self, _ctx: &Context) -> Result<Command, PolicyError> {
            self.since += 1;
            Ok(Command::flat([1.0; 12]))
        }
        fn done(&self, _ctx: &Context) -> bool {
            self.stop_after.is_some_and(|n| self.since >= n)
        }
    }

    fn skills(exit_stop: Option<u32>) -> SkillSet {
        [
            Box::new(Ones {
                stop_after: None,
                since: 0,
            }),
            Box::new(Ones {
                stop_after: None,
                since: 0,
            }),
            Box::new(Ones {
                stop_after: exit_stop,
                since: 0,
            }),
        ]
    }

    fn run(h: &mut Hierarchical, steps: usize) -> Vec<Command> {
        let mut env =
            Env::new(scenario::find("straight-2m").unwrap(), EnvConfig::default()).unwrap();
        let (mut obs, _) = env.reset(0);
        h.reset(0);
        let mut out = Vec::new();
        for _ in 0..steps {
            let cmd = h
                .act(&Context {
                    obs: &obs,
                    env: &env,
                })
                .unwrap();
            obs = env.step(&cmd.actuation).unwrap().obs;
            out.push(cmd);
        }
        out
    }

    #[test]
    fn options_last_thirty_steps_and_the_master_sees_only_decision_points() {
        let seen = Arc::new(Mutex::new(Vec::new()));
        let master = ScriptedMaster {
            picks: vec![Skill::ClampDrive, Skill::EnterTurn],
            seen: seen.clone(),
        };
        let mut h = Hierarchical::new(Box::new(master), skills(None));
        let cmds = run(&mut h, 75);
        assert_eq!(*seen.lock().unwrap(), vec![0, 30, 60]);
        assert!(cmds[..30]
            .iter()
            .all(|c| c.skill == Some(Skill::ClampDrive)));
        assert!(cmds[30..60]
            .iter()
            .all(|c| c.skill == Some(Skill::EnterTurn)));
        assert_eq!(h.decisions(), 3);
    }

    #[test]
    fn a_skill_that_is_done_hands_back_early() {
        let seen = Arc::new(Mutex::new(Vec::new()));
        let master = ScriptedMaster {
            picks: vec![Skill::ExitTurn],
            seen: seen.clone(),
        };
        let mut h = Hierarchical::new(Box::new(master), skills(Some(7)));
        run(&mut h, 20);
        assert_eq!(*seen.lock().unwrap(), vec![0, 7, 14]);
    }

    #[test]
    fn masks_and_modes_are_enforced() {
        let seen = Arc::new(Mutex::new(Vec::new()));
        let master = ScriptedMaster {
            picks: vec![Skill::EnterTurn, Skill::ExitTurn],
            seen,
        };
        let mut h = Hierarchical::with_option_steps(Box::new(master), skills(None), 2);
        let cmds = run(&mut h, 4);
        assert_eq!(
            cmds[0].actuation.action,
            Skill::EnterTurn.apply_mask(&[1.0; 12])
        );
        assert_eq!(&cmds[0].actuation.action[3..6], &[0.0; 3]);
        assert_eq!(cmds[0].actuation.modes, Skill::EnterTurn.modes());
        assert_eq!(&cmds[2].actuation.action[0..3], &[0.0; 3]);
        assert_eq!(cmds[2].actuation.modes, Skill::ExitTurn.modes());
    }
}
