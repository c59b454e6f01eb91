//! Where each skill's stretch begins and ends: the one definition of the hand-offs between
//! Clamp Drive, Enter Turn and Exit Turn, read by the rule-based master, by the scripted
//! skills' end conditions and by the learning environments' skill episodes.
//!
//! For the bend the rules work on (their *focus*): Clamp Drive's goal is the nose wheel
//! [`ENTER_BEFORE_M`] from the bend, where Enter Turn takes over; Enter Turn's goal is M3
//! [`FRONT_CLEAR_M`] past the bend's end (the front V through) with the robot's two halves
//! in line, where Exit Turn takes over; Exit Turn's goal is the tail wheel [`TAIL_CLEAR_M`]
//! past it with the rear V set ([`Sensed::rear_set`]; if it does not get there,
//! [`EXIT_SETTLE_M`] further on), where the focus moves to the next bend and Clamp Drive
//! takes over. A climbing bend (out of a vertical section) is taken by Clamp Drive, after an
//! Enter Turn that lines the robot up apex inward if it is far off; that Enter Turn's goal
//! is being lined up. All of it reads privileged state ([`Sensed`]).
use crate::scripted::sensing::{Bend, Sensed};
use crate::skill::Skill;
use rapier3d::math::Real;

/// Enter Turn starts when the nose wheel is this close to the bend (m).
pub const ENTER_BEFORE_M: Real = 0.05;
/// Exit Turn starts when M3 is this far past the bend's end (m).
pub const FRONT_CLEAR_M: Real = 0.05;
/// The turn is over when the tail wheel is this far past the bend's end (m).
pub const TAIL_CLEAR_M: Real = 0.08;
/// How much further (m) an Exit Turn goes on past [`TAIL_CLEAR_M`] while its rear V is not
/// yet set ([`Sensed::rear_set`]): the skill after it opens the front V and relies on the
/// rear one to hold the robot.
pub const EXIT_SETTLE_M: Real = 0.15;

/// Slack (m) by which the robot may slip back across a rule's threshold before the running
/// skill gives way: without it a few millimetres of slip while a V re-clamps flip the
/// master between neighbouring skills.
const RULE_SLACK: Real = 0.05;

/// How far (m) the robot may slip down while an Enter Turn lines it up for a climbing bend
/// before the rules give up on the alignment: a V re-clamping in vertical pipe slides a few
/// centimetres.
const CLIMB_SLACK: Real = 0.15;

/// Roll error above which the front is turned apex inward before a climbing bend (rad,
/// ~20°); Clamp Drive takes the bend with less.
const ALIGN_CLIMB_ABOVE: Real = 0.35;

/// J3 below which the robot's two halves count as in line (rad, ~20°).
const IN_LINE_BELOW: Real = 0.35;

/// Whether the robot's two halves are in line (J3 near zero): Enter Turn brings the rear V
/// round to the front's plane before it drives into the bend, and the skills after it
/// cannot do that inside the bend.
fn halves_in_line(s: &Sensed) -> bool {
    s.joints[2].abs() < IN_LINE_BELOW
}

/// Whether an Enter Turn lining up for a climbing bend is done: both halves in line, both
/// Vs pressing their outer and apex wheels on the wall again (in vertical pipe the middle
/// wheels often hang free), the apex within [`ALIGN_CLIMB_ABOVE`] of inward.
fn climb_aligned(s: &Sensed) -> bool {
    let p = &s.pressed;
    p[0] && p[1]
        && p[4]
        && p[5]
        && halves_in_line(s)
        && s.front_roll_error
            .is_some_and(|e| e.abs() < ALIGN_CLIMB_ABOVE)
}

/// Whether the front's apex is more than [`ALIGN_CLIMB_ABOVE`] off inward for the bend ahead:
/// too far for Clamp Drive to take a climbing bend.
fn apex_off(s: &Sensed) -> bool {
    s.front_roll_error
        .is_some_and(|e| e.abs() > ALIGN_CLIMB_ABOVE)
}

/// Roll error (rad) above which the front V's apex is on the inside of a level bend's turn,
/// more than a quarter turn from the outside where the rules turn it.
const APEX_INSIDE_ABOVE: Real = std::f32::consts::FRAC_PI_2;

/// Whether level bend `b` turns up into a climb: the bend after it is climbing, so the pipe
/// between them rises.
pub fn turns_up_into_climb(s: &Sensed, b: &Bend) -> bool {
    s.bends.get(b.index + 1).is_some_and(|n| n.climbing)
}

/// Whether the nose has gone more than [`RULE_SLACK`] into a bend with the front lined up
/// the wrong way for it: past where the rules line the robot up. For a climbing bend, the
/// apex more than [`ALIGN_CLIMB_ABOVE`] off inward, so Clamp Drive drives it on into a bend
/// it cannot climb (on development networks every learned skill that handed over such a
/// robot left it wedged there). For a level bend that turns up into a climb (the next bend
/// is climbing), the apex on its inside ([`APEX_INSIDE_ABOVE`]): such a turn goes through,
/// but it leaves the robot half a turn off for the climbing bend (on development networks,
/// the learned Enter Turn that took an up bend so then stalled lining up for the climb out
/// of it). Other level bends are taken either way: the roll the next one needs does not
/// depend on it, and failing them all failed 145 of the learned Enter Turn's 240 training
/// stretches on development tasks 0-19. A skill episode of the learning work fails here.
pub fn entered_misaligned(s: &Sensed) -> bool {
    let Some(error) = s.front_roll_error.map(Real::abs) else {
        return false;
    };
    s.bends.iter().any(|b| {
        let off = if b.climbing {
            ALIGN_CLIMB_ABOVE
        } else if turns_up_into_climb(s, b) {
            APEX_INSIDE_ABOVE
        } else {
            return false;
        };
        error > off && s.nose_s > b.s_start + RULE_SLACK && s.nose_s < b.s_end
    })
}

/// The climbing bend the front is heading into, if its apex is lined up for it (within
/// [`ALIGN_CLIMB_ABOVE`] of inward): a Clamp Drive that starts here has nothing to turn.
pub fn lined_up_for_climb(s: &Sensed) -> Option<usize> {
    s.bend_ahead_of_front()
        .filter(|b| b.climbing && !apex_off(s))
        .map(|b| b.index)
}

/// Whether the rules call an Enter Turn to line the robot up again for climbing bend
/// `bend` (its index): a Clamp Drive that began lined up for it ([`lined_up_for_climb`]) and
/// hands over here has turned the apex off itself, its part undone.
pub fn realigning(s: &Sensed, bend: usize) -> bool {
    apex_off(s)
        && focus(s).is_some_and(|f| f.index == bend && f.climbing)
        && rule(s) == Skill::EnterTurn
}

/// Whether an Exit Turn of `bend` has passed on a robot in rising pipe without setting its
/// rear V: `bend` turns up into a climb (the next bend is climbing) and the tail is through it
/// only by the [`EXIT_SETTLE_M`] escape, with [`Sensed::rear_set`] false. The rules take the
/// robot on, but the alignment for the climb then opens the front V, and a rear V that is not
/// set does not hold the robot in vertical pipe: on development network 18 the robot so
/// handed over by the learned Exit Turn slid 0.2 m back down and stayed there. A skill episode
/// of the learning work fails here.
pub fn unset_in_climb(s: &Sensed, bend: &Bend) -> bool {
    turns_up_into_climb(s, bend) && !s.rear_set() && THRESHOLDS.tail_through(s, bend)
}

/// Arclength thresholds of the rules (m), and whether an Enter Turn aligning for a climbing
/// bend is held until it is done.
#[derive(Clone, Copy, Debug)]
struct Thresholds {
    enter_before: Real,
    front_clear: Real,
    tail_clear: Real,
    /// How close the nose must be to the next bend for the focus to move on to it.
    focus_before: Real,
    aligning: bool,
    /// Whether an Exit Turn whose tail is through goes on until its rear V is set.
    settling: bool,
}

const THRESHOLDS: Thresholds = Thresholds {
    enter_before: ENTER_BEFORE_M,
    front_clear: FRONT_CLEAR_M,
    tail_clear: TAIL_CLEAR_M,
    focus_before: ENTER_BEFORE_M,
    aligning: false,
    settling: false,
};

impl Thresholds {
    /// The thresholds loosened by [`RULE_SLACK`] in favour of `skill`, so that it keeps
    /// running until the robot is clearly out of its stretch.
    fn favouring(skill: Skill) -> Self {
        let mut t = THRESHOLDS;
        match skill {
            Skill::ClampDrive => {
                t.tail_clear -= RULE_SLACK;
                t.focus_before += RULE_SLACK;
            }
            Skill::EnterTurn => {
                t.enter_before += RULE_SLACK;
                t.focus_before += RULE_SLACK;
                t.aligning = true;
            }
            Skill::ExitTurn => {
                t.front_clear -= RULE_SLACK;
                t.settling = true;
            }
        }
        t
    }

    /// The bend the rules work on: the first one the tail has not cleared, or the next one
    /// when bends follow closer than the robot is long and the front, through the first,
    /// is already at the next (the turn into it then pulls the rear through both).
    fn focus(&self, s: &Sensed) -> Option<Bend> {
        let b = s.bend_ahead_of_tail(self.tail_clear)?;
        let next = s.bends.get(b.index + 1).copied();
        Some(match next {
            Some(n) if self.front_through(s, &b) && s.nose_s >= n.s_start - self.focus_before => n,
            _ => b,
        })
    }

    /// Clamp Drive's goal: the nose at the bend.
    fn at_bend(&self, s: &Sensed, b: &Bend) -> bool {
        s.nose_s >= b.s_start - self.enter_before
    }

    /// Enter Turn's goal: the front V through the bend.
    fn front_through(&self, s: &Sensed, b: &Bend) -> bool {
        s.module_s[2] > b.s_end + self.front_clear
    }

    /// The tail through the bend.
    fn tail_through(&self, s: &Sensed, b: &Bend) -> bool {
        s.tail_s > b.s_end + self.tail_clear
    }

    /// Exit Turn's goal: the tail through the bend with the rear V set, or the tail
    /// [`EXIT_SETTLE_M`] further on.
    fn exited(&self, s: &Sensed, b: &Bend) -> bool {
        self.tail_through(s, b)
            && (s.rear_set() || s.tail_s > b.s_end + self.tail_clear + EXIT_SETTLE_M)
    }

    /// Whether a running Exit Turn still has to set its rear V: the tail is through a bend
    /// but that bend is not yet [`Thresholds::exited`].
    fn settling(&self, s: &Sensed) -> bool {
        self.settling
            && s.bends
                .iter()
                .any(|b| self.tail_through(s, b) && !self.exited(s, b))
    }

    /// Whether the robot, at a climbing bend `b`, needs an Enter Turn to line it up. An
    /// alignment under way goes on while the nose creeps up to [`RULE_SLACK`] into the
    /// bend: without that the master flips between Enter Turn and Clamp Drive on every
    /// millimetre the nose jitters across the bend's start, and neither V holds.
    fn needs_climb_alignment(&self, s: &Sensed, b: &Bend) -> bool {
        let (behind, into) = if self.aligning {
            (CLIMB_SLACK, RULE_SLACK)
        } else {
            (0.0, 0.0)
        };
        let near =
            s.nose_s >= b.s_start - self.enter_before - behind && s.nose_s < b.s_start + into;
        let misaligned = if self.aligning {
            !climb_aligned(s)
        } else {
            apex_off(s)
        };
        near && misaligned
    }

    /// The skill these thresholds call for.
    fn rule(&self, s: &Sensed) -> Skill {
        if self.settling(s) {
            return Skill::ExitTurn;
        }
        let Some(b) = self.focus(s) else {
            return Skill::ClampDrive;
        };
        if b.climbing {
            return if self.needs_climb_alignment(s, &b) {
                Skill::EnterTurn
            } else {
                Skill::ClampDrive
            };
        }
        if self.front_through(s, &b) {
            Skill::ExitTurn
        } else if self.at_bend(s, &b) {
            Skill::EnterTurn
        } else {
            Skill::ClampDrive
        }
    }
}

/// The skill the rules call for: Clamp Drive on straight pipe, Enter Turn from just before
/// a bend until the front V is through, Exit Turn until the tail is through. A climbing
/// bend is taken by Clamp Drive, after an Enter Turn that only lines the front V up apex
/// inward if it is far off.
pub fn rule(s: &Sensed) -> Skill {
    THRESHOLDS.rule(s)
}

/// The rules with hysteresis: `running` goes on while the loosened rules still call for it
/// (and a running Exit Turn until its rear V is set, see [`EXIT_SETTLE_M`]).
pub fn rule_after(s: &Sensed, running: Option<Skill>) -> Skill {
    match running {
        Some(skill) if Thresholds::favouring(skill).rule(s) == skill => skill,
        _ => rule(s),
    }
}

/// The bend the rules work on (their focus), if any is left.
pub fn focus(s: &Sensed) -> Option<Bend> {
    THRESHOLDS.focus(s)
}

/// Whether `skill`, started with the rules' focus on `bend`, has done its part: Clamp Drive
/// has brought the nose to the bend (or, at a climbing bend, the tail through it), Enter
/// Turn the front V through it with the two halves in line (or, at a climbing bend, the
/// robot lined up), Exit Turn the
/// tail through it with the rear V set. A skill episode of the learning work ends here with success.
pub fn goal_reached(skill: Skill, s: &Sensed, bend: &Bend) -> bool {
    let t = THRESHOLDS;
    match skill {
        Skill::ClampDrive if bend.climbing => t.tail_through(s, bend),
        Skill::ClampDrive => t.at_bend(s, bend),
        Skill::EnterTurn if bend.climbing => climb_aligned(s),
        Skill::EnterTurn => t.front_through(s, bend) && halves_in_line(s),
        Skill::ExitTurn => t.exited(s, bend),
    }
}

/// Whether `skill` has handed over: its goal reached ([`goal_reached`]) with the robot holding
/// on to the wall ([`Sensed::holds`]). A robot sliding through the goal with both Vs open
/// (falling down a vertical section) has not done the skill's part, since the next skill
/// takes over a robot that holds.
/// The learned skills' episode ends and the executor's early stop of a learned skill use this.
pub fn handed_over(skill: Skill, s: &Sensed, bend: &Bend) -> bool {
    s.holds() && goal_reached(skill, s, bend)
}

/// Whether the rules, with `skill` running since their focus was `bend`, take control from
/// it, and if so whether the skill has passed on a robot that holds ([`Sensed::holds`]):
/// `None` while they still call for `skill` ([`rule_after`]); `Some(true)` when its goal
/// holds ([`goal_reached`]), the focus has moved to a later bend (Exit Turn → Enter Turn
/// where bends follow closely), or Clamp Drive hands over to Enter Turn (also to line up for
/// a climbing bend); `Some(false)` when they take it away with the skill's part undone (an
/// alignment for a climbing bend that drove on into it, an Enter Turn whose front V is
/// through with the rear not yet brought round, a robot slipped back into an earlier
/// stretch).
pub fn moved_on(skill: Skill, s: &Sensed, bend: Option<&Bend>) -> Option<bool> {
    let next = rule_after(s, Some(skill));
    if next == skill {
        return None;
    }
    let Some(b) = bend else {
        return Some(true);
    };
    let later_bend = focus(s).is_none_or(|f| f.index > b.index);
    let to_enter_turn = skill == Skill::ClampDrive && next == Skill::EnterTurn;
    Some(s.holds() && (goal_reached(skill, s, b) || to_enter_turn || later_bend))
}

/// Whether `skill`, running since the rules' focus was `bend`, gives control back: it has
/// handed over ([`handed_over`]) or the rules take control from it ([`moved_on`]). A skill
/// episode of the learning work never runs past this point (it ends here, or has failed
/// earlier), so the executor stops a learned skill's option here too: a learned Clamp Drive
/// that ran on through its 30-step option past where the rules line the robot up for a
/// climbing bend drove into the bend with its apex off and wedged there.
pub fn hands_back(skill: Skill, s: &Sensed, bend: Option<&Bend>) -> bool {
    bend.is_some_and(|b| handed_over(skill, s, b)) || moved_on(skill, s, bend).is_some()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rapier3d::math::Vector;

    /// The robot, 0.55 m long, with its nose at `nose` (m), straight along a network with
    /// one left bend from 1.0 to 1.3 m.
    fn robot_at(nose: Real) -> Sensed {
        Sensed::straight_at(nose, vec![Bend::level(0, 1.0, 1.3, Vector::Y)])
    }

    #[test]
    fn each_skill_hands_over_where_its_goal_is_reached() {
        let bend = robot_at(0.0).bends[0];
        let stretches = [
            (0.90, Skill::ClampDrive),
            (0.97, Skill::EnterTurn),
            (1.60, Skill::ExitTurn),
            (1.94, Skill::ClampDrive),
        ];
        for (nose, want) in stretches {
            assert_eq!(rule(&robot_at(nose)), want, "nose at {nose} m");
        }
        let goal = |skill, nose| goal_reached(skill, &robot_at(nose), &bend);
        assert!(!goal(Skill::ClampDrive, 0.90));
        assert!(goal(Skill::ClampDrive, 0.97));
        assert!(!goal(Skill::EnterTurn, 0.97));
        assert!(goal(Skill::EnterTurn, 1.60));
        assert!(!goal(Skill::ExitTurn, 1.60));
        assert!(goal(Skill::ExitTurn, 1.94));
        assert_eq!(focus(&robot_at(1.94)), None, "the bend is behind the tail");
    }

    #[test]
    fn an_alignment_for_a_climbing_bend_holds_while_the_nose_jitters_across_its_start() {
        let climbing = Bend::climb(0, 1.0, 1.3, Vector::Y);
        let at = |nose: Real| Sensed::straight_rolled_at(nose, 2.4, vec![climbing]);
        assert_eq!(
            rule(&at(0.97)),
            Skill::EnterTurn,
            "misaligned, near the bend"
        );
        assert_eq!(
            rule(&at(1.001)),
            Skill::ClampDrive,
            "a fresh look: past its start"
        );
        for nose in [0.999, 1.001, 1.02] {
            assert_eq!(
                rule_after(&at(nose), Some(Skill::EnterTurn)),
                Skill::EnterTurn,
                "nose at {nose} m"
            );
        }
        assert_eq!(
            rule_after(&at(1.06), Some(Skill::EnterTurn)),
            Skill::ClampDrive,
            "well into the bend"
        );
    }

    #[test]
    fn an_exit_turn_goes_on_until_its_rear_v_is_set() {
        let bend = robot_at(0.0).bends[0];
        let folded = |nose: Real| {
            let mut s = Sensed {
                joints: [0.9, 0.5, -0.5, -1.15, -1.65, 0.0],
                clamped: [true, false],
                ..robot_at(nose)
            };
            s.pressed[3] = false;
            s
        };
        let exit = Some(Skill::ExitTurn);
        assert!(folded(1.94).clamped.iter().any(|c| *c), "a V presses");
        assert!(!folded(1.94).rear_set());
        assert!(robot_at(1.94).rear_set());
        assert!(!goal_reached(Skill::ExitTurn, &folded(1.94), &bend));
        assert_eq!(rule_after(&folded(1.94), exit), Skill::ExitTurn);
        assert_eq!(
            rule(&folded(1.94)),
            Skill::ClampDrive,
            "a fresh look moves on"
        );
        assert_eq!(rule_after(&robot_at(1.94), exit), Skill::ClampDrive);
        assert!(
            goal_reached(Skill::ExitTurn, &folded(2.1), &bend),
            "settled or not"
        );
        assert_eq!(rule_after(&folded(2.1), exit), Skill::ClampDrive);
        let mirrored = Sensed {
            joints: [0.9, 0.5, 0.0, -0.5, -0.9, 0.0],
            ..folded(1.94)
        };
        assert!(
            mirrored.rear_set(),
            "a V in its clamp shape, bent to the other side"
        );
        let all_wheels = Sensed {
            pressed: [true; 6],
            clamped: [true; 2],
            ..folded(1.94)
        };
        assert!(
            all_wheels.rear_set(),
            "all three wheels on the wall, however folded"
        );
    }

    #[test]
    fn the_rules_take_control_from_a_skill_that_did_its_part_or_from_one_that_lost_it() {
        let bend = robot_at(0.0).bends[0];
        let on = |skill, nose| moved_on(skill, &robot_at(nose), Some(&bend));
        assert_eq!(
            on(Skill::ClampDrive, 0.90),
            None,
            "still driving to the bend"
        );
        assert_eq!(on(Skill::ClampDrive, 0.97), Some(true));
        assert_eq!(on(Skill::EnterTurn, 1.60), Some(true));
        assert_eq!(on(Skill::EnterTurn, 0.80), Some(false), "slipped back");
        let twisted = Sensed {
            joints: [0.9, 0.5, 2.3, 0.5, 0.9, 0.0],
            ..robot_at(1.60)
        };
        assert!(!goal_reached(Skill::EnterTurn, &twisted, &bend));
        assert_eq!(
            moved_on(Skill::EnterTurn, &twisted, Some(&bend)),
            Some(false),
            "front V through, rear V not brought round"
        );
        assert_eq!(on(Skill::ExitTurn, 1.94), Some(true));
        let middles_free = Sensed {
            clamped: [false; 2],
            pressed: [true, true, false, false, true, true],
            ..robot_at(2.2)
        };
        assert!(middles_free.holds());
        assert_eq!(
            moved_on(Skill::ExitTurn, &middles_free, Some(&bend)),
            Some(true),
            "Vs grip with their middle wheels free, as in a bend"
        );
        let open = Sensed {
            pressed: [false; 6],
            ..middles_free
        };
        assert!(!open.holds());
        assert_eq!(
            moved_on(Skill::ExitTurn, &open, Some(&bend)),
            Some(false),
            "both Vs open pass nothing on"
        );
        let climbing = Bend {
            climbing: true,
            ..bend
        };
        let misaligned = |nose: Real| Sensed::straight_rolled_at(nose, 2.4, vec![climbing]);
        let align = |nose| moved_on(Skill::EnterTurn, &misaligned(nose), Some(&climbing));
        assert_eq!(align(0.98), None, "lining up");
        assert_eq!(align(1.08), Some(false), "drove on into the bend unaligned");
        assert_eq!(
            moved_on(Skill::ClampDrive, &misaligned(0.97), Some(&climbing)),
            Some(true),
            "Clamp Drive hands a misaligned robot to the alignment"
        );
    }

    #[test]
    fn a_robot_gone_into_a_bend_lined_up_the_wrong_way_has_missed_the_alignment() {
        let climbing = Bend::climb(0, 1.0, 1.3, Vector::Y);
        let at = |nose: Real, roll: Real| Sensed::straight_rolled_at(nose, roll, vec![climbing]);
        assert!(entered_misaligned(&at(1.1, 1.0)), "into the climb, 57° off");
        assert!(entered_misaligned(&at(1.1, -1.0)), "either way");
        assert!(!entered_misaligned(&at(1.1, 0.2)), "lined up");
        assert!(
            !entered_misaligned(&at(0.97, 1.0)),
            "still before the bend: lined up there"
        );
        assert!(
            !entered_misaligned(&at(1.03, 1.0)),
            "an alignment may creep a little in"
        );
        assert!(!entered_misaligned(&at(1.4, 1.0)), "the nose through");
        let up = vec![
            Bend::level(0, 1.0, 1.3, Vector::Y),
            Bend::climb(1, 2.0, 2.3, Vector::X),
        ];
        let level = |nose: Real, roll: Real| Sensed::straight_rolled_at(nose, roll, up.clone());
        assert!(
            !entered_misaligned(&level(1.1, 1.0)),
            "a bend up into a climb is turned with the apex 57° off its outside"
        );
        assert!(
            entered_misaligned(&level(1.1, 2.4)),
            "but not with the apex on its inside"
        );
        assert!(
            !entered_misaligned(&level(0.97, 2.4)),
            "before a level bend, the apex may still be inside"
        );
        let inside = Sensed {
            front_roll_error: Some(2.4),
            ..robot_at(1.1)
        };
        assert!(
            !entered_misaligned(&inside),
            "a level bend with no climb after it is taken apex inside too"
        );
    }

    #[test]
    fn a_clamp_drive_that_turns_the_apex_off_a_climbing_bend_is_told_from_one_that_arrives_so() {
        let climbing = Bend::climb(0, 1.0, 1.3, Vector::Y);
        let at = |nose: Real, roll: Real| Sensed::straight_rolled_at(nose, roll, vec![climbing]);
        assert_eq!(lined_up_for_climb(&at(0.9, 0.1)), Some(0));
        assert_eq!(lined_up_for_climb(&at(0.9, 1.0)), None, "apex off");
        let level = Sensed {
            front_roll_error: Some(0.1),
            ..robot_at(0.9)
        };
        assert_eq!(lined_up_for_climb(&level), None, "a level bend is turned");
        assert!(realigning(&at(0.97, 1.0), 0), "turned off at the bend");
        assert!(!realigning(&at(0.97, 0.1), 0), "still lined up");
        assert!(!realigning(&at(0.8, 1.0), 0), "not yet at the bend");
        assert!(!realigning(&at(0.97, 1.0), 1), "another bend");
    }

    #[test]
    fn a_clamp_drive_hands_back_where_the_rules_line_the_robot_up_for_a_climb() {
        let climbing = Bend::climb(0, 1.0, 1.3, Vector::Y);
        let at = |nose: Real, roll: Real| Sensed::straight_rolled_at(nose, roll, vec![climbing]);
        let back = |nose, roll| hands_back(Skill::ClampDrive, &at(nose, roll), Some(&climbing));
        assert!(!back(0.9, 1.0), "not yet at the bend");
        assert!(
            !goal_reached(Skill::ClampDrive, &at(0.97, 1.0), &climbing),
            "its goal at a climbing bend is the tail through it"
        );
        assert!(
            back(0.97, 1.0),
            "apex off at the bend: the rules line it up"
        );
        assert!(!back(0.97, 0.1), "lined up: Clamp Drive takes the bend");
        assert!(back(1.94, 0.1), "the tail through the bend: handed over");
    }

    #[test]
    fn an_exit_turn_into_a_climb_is_done_only_with_its_rear_v_set() {
        let up = vec![
            Bend::level(0, 1.0, 1.3, Vector::Z),
            Bend::climb(1, 2.5, 2.8, Vector::Y),
        ];
        let unset = |nose: Real, bends: Vec<Bend>| {
            let mut s = Sensed::straight_at(nose, bends);
            s.clamped[1] = false;
            s.pressed[4] = false;
            s
        };
        let escaped = unset(2.1, up.clone());
        assert!(
            goal_reached(Skill::ExitTurn, &escaped, &up[0]),
            "the settle escape"
        );
        assert!(unset_in_climb(&escaped, &up[0]), "but in rising pipe");
        assert!(
            !unset_in_climb(&Sensed::straight_at(2.1, up.clone()), &up[0]),
            "the rear V set"
        );
        assert!(
            !unset_in_climb(&unset(1.9, up.clone()), &up[0]),
            "the tail not yet through"
        );
        let level = vec![Bend::level(0, 1.0, 1.3, Vector::Z)];
        assert!(
            !unset_in_climb(&unset(2.1, level.clone()), &level[0]),
            "no climb after the bend"
        );
    }

    #[test]
    fn a_running_skill_keeps_going_across_a_small_slip() {
        let s = robot_at(0.96);
        assert_eq!(rule(&robot_at(0.94)), Skill::ClampDrive);
        assert_eq!(rule(&s), Skill::EnterTurn);
        assert_eq!(
            rule_after(&robot_at(0.94), Some(Skill::EnterTurn)),
            Skill::EnterTurn
        );
    }
}
