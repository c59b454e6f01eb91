//! [`ActionKind`]: what one step of an environment takes — 12 set-points, a skill's index, or
//! both (HRL SIMUL) — and the check every action passes before it reaches the simulation. The Rust environments treat a non-finite component as 0;
//! from Python a NaN or infinite value is refused instead, since it is almost always a bug in
//! the caller (a diverged policy), and silently driving on with 0 would hide it. Finite
//! values outside [−1, 1] are clamped, as in Rust.

use pirate_policies::skill::Skill;
use pirate_sim::robot::{ACTUATOR_NAMES, NUM_ACTUATORS};

use crate::error::{Error, Fallible};

/// The action of a flat or skill env (12 set-points), of a master env (a skill's index) or of
/// an HRL SIMUL env (the index, then the 12 set-points the skill applies).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ActionKind {
    /// 12 values, `w1..w6, J1..J6` (`docs/observation.md`).
    Continuous,
    /// One of the skills of [`Skill::ALL`], by index.
    Skill,
    /// A skill's index followed by 12 set-points.
    SkillAndAction,
}

impl ActionKind {
    /// Values one action has: 12, or 1 for a skill's index.
    pub fn width(self) -> usize {
        match self {
            Self::Continuous => NUM_ACTUATORS,
            Self::Skill => 1,
            Self::SkillAndAction => 1 + NUM_ACTUATORS,
        }
    }

    /// The name Python knows the kind by: `continuous`, `skill` or `skill_and_action`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Continuous => "continuous",
            Self::Skill => "skill",
            Self::SkillAndAction => "skill_and_action",
        }
    }

    /// Whether an action names a skill.
    pub fn names_skill(self) -> bool {
        self != Self::Continuous
    }

    /// Checks one action; the error names the offending component or value.
    pub fn check(self, values: &[f32]) -> Fallible<()> {
        if values.len() != self.width() {
            return Err(Error::invalid(format!(
                "an action has {} values, this environment takes {}",
                values.len(),
                self.width()
            )));
        }
        match self {
            Self::Continuous => finite(values),
            Self::Skill => self.skill(values).map(|_| ()),
            Self::SkillAndAction => {
                self.skill(values)?;
                finite(&values[1..])
            }
        }
    }

    /// The skill an action names (its first value); an error unless it is 0, 1 or 2.
    pub fn skill(self, values: &[f32]) -> Fallible<Skill> {
        let v = values.first().copied().unwrap_or(f32::NAN);
        let index = (v.is_finite() && v.fract() == 0.0 && v >= 0.0).then_some(v as usize);
        index.and_then(Skill::from_index).ok_or_else(|| {
            Error::invalid(format!(
                "the skill is an index 0 (clamp-drive), 1 (enter-turn) or 2 (exit-turn), got {v}"
            ))
        })
    }
}

/// Checks 12 set-points are finite; the error names the first that is not.
fn finite(values: &[f32]) -> Fallible<()> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(Error::invalid(format!(
            "action[{i}] ({}) is {}: actions must be finite (values outside [-1, 1] are \
             clamped)",
            ACTUATOR_NAMES[i], values[i]
        ))),
        None => Ok(()),
    }
}
