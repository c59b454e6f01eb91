//! The paper's three skills with their action masks and control modes (its Table II).
//!
//! | skill | velocity mode | position mode | unused |
//! |---|---|---|---|
//! | Clamp Drive | w1..w6, J1, J2, J4, J5 | J3, J6 | — |
//! | Enter Turn | J1, w1..w3 | J2..J6 | w4..w6 |
//! | Exit Turn | J5, w4..w6 | J1..J4, J6 | w1..w3 |
//!
//! Unused wheels are held still (a zero speed set-point: PIRATE's geared motors do not
//! back-drive). [`Skill::command`] is the one place the mask and modes are applied: the
//! executor, the scripted experts and the training environments all go through it.

use pirate_sim::env::{Action, Actuation};
use pirate_sim::robot::{ControlMode, NUM_ACTUATORS};
use serde::{Deserialize, Serialize};

/// One of the three skills (the master policy's discrete action).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Skill {
    /// Clamp both Vs and drive through straight pipe.
    ClampDrive,
    /// Drive the front V through a bend.
    EnterTurn,
    /// Bring the rear V through the bend and clamp in the new segment.
    ExitTurn,
}

use ControlMode::{Position as P, Velocity as V};

impl Skill {
    /// All skills, in the master's logit order.
    pub const ALL: [Skill; 3] = [Skill::ClampDrive, Skill::EnterTurn, Skill::ExitTurn];

    /// The skill's index in [`Skill::ALL`] (the master's logit index).
    pub fn index(self) -> usize {
        match self {
            Skill::ClampDrive => 0,
            Skill::EnterTurn => 1,
            Skill::ExitTurn => 2,
        }
    }

    /// The skill at `index` in [`Skill::ALL`].
    pub fn from_index(index: usize) -> Option<Skill> {
        Skill::ALL.get(index).copied()
    }

    /// Kebab-case name (`clamp-drive`, `enter-turn`, `exit-turn`).
    pub fn name(self) -> &'static str {
        match self {
            Skill::ClampDrive => "clamp-drive",
            Skill::EnterTurn => "enter-turn",
            Skill::ExitTurn => "exit-turn",
        }
    }

    /// The skill named `name` (kebab-case).
    pub fn from_name(name: &str) -> Option<Skill> {
        Skill::ALL.into_iter().find(|s| s.name() == name)
    }

    /// Control mode of each actuator while the skill runs, in action order.
    pub fn modes(self) -> [ControlMode; NUM_ACTUATORS] {
        match self {
            //               w1 w2 w3 w4 w5 w6 J1 J2 J3 J4 J5 J6
            Skill::ClampDrive => [V, V, V, V, V, V, V, V, P, V, V, P],
            Skill::EnterTurn => [V, V, V, V, V, V, V, P, P, P, P, P],
            Skill::ExitTurn => [V, V, V, V, V, V, P, P, P, P, V, P],
        }
    }

    /// Which actuators the skill drives (`false`: unused, held at zero), in action order.
    pub fn mask(self) -> [bool; NUM_ACTUATORS] {
        let mut m = [true; NUM_ACTUATORS];
        match self {
            Skill::ClampDrive => {}
            Skill::EnterTurn => m[3..6].fill(false),
            Skill::ExitTurn => m[0..3].fill(false),
        }
        m
    }

    /// The actuation for `action` under this skill: its mask applied and its modes set.
    pub fn command(self, action: &Action) -> Actuation {
        Actuation::with_modes(self.apply_mask(action), self.modes())
    }

    /// `action` with the skill's unused components set to zero and the rest clamped to
    /// [−1, 1] (non-finite values become zero).
    pub fn apply_mask(self, action: &Action) -> Action {
        let mask = self.mask();
        std::array::from_fn(|i| {
            let a = action[i];
            if mask[i] && a.is_finite() {
                a.clamp(-1.0, 1.0)
            } else {
                0.0
            }
        })
    }
}

impl std::fmt::Display for Skill {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pirate_sim::robot::DEFAULT_MODES;

    #[test]
    fn table_ii_modes_and_masks() {
        assert_eq!(Skill::ClampDrive.modes(), DEFAULT_MODES);
        assert!(Skill::ClampDrive.mask().iter().all(|m| *m));
        let enter = Skill::EnterTurn;
        assert_eq!(enter.modes()[6], V, "J1 velocity");
        assert!(
            enter.modes()[7..].iter().all(|m| *m == P),
            "J2..J6 position"
        );
        assert_eq!(
            enter.mask(),
            [true, true, true, false, false, false, true, true, true, true, true, true]
        );
        let exit = Skill::ExitTurn;
        assert_eq!(exit.modes()[10], V, "J5 velocity");
        assert!([6, 7, 8, 9, 11].iter().all(|i| exit.modes()[*i] == P));
        assert_eq!(
            exit.mask(),
            [false, false, false, true, true, true, true, true, true, true, true, true]
        );
    }

    #[test]
    fn masked_components_are_zeroed_and_nan_is_safe() {
        let a = [
            1.0,
            2.0,
            f32::NAN,
            0.5,
            -3.0,
            0.1,
            0.2,
            0.3,
            0.4,
            0.5,
            0.6,
            0.7,
        ];
        let m = Skill::EnterTurn.apply_mask(&a);
        assert_eq!(&m[..6], &[1.0, 1.0, 0.0, 0.0, 0.0, 0.0]);
        assert_eq!(&m[6..], &a[6..]);
        for s in Skill::ALL {
            assert_eq!(Skill::from_index(s.index()), Some(s));
            assert_eq!(Skill::from_name(s.name()), Some(s));
        }
    }
}
