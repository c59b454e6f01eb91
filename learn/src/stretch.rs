//! A skill episode built around the skill's own goal (a *stretch*): it starts where the host
//! hands control to the skill inside a whole task, ends with success and a bonus where the
//! skill's hand-off condition ([`handoff::handed_over`]) holds for the bend it started on
//! or where the rules pass control on as the master would ([`handoff::moved_on`]), and ends
//! with failure when the robot has clearly lost it: slid back, not holding on to the wall
//! for too long, no progress for too long, or control taken by the rules with the skill's
//! part undone. Optional shaping rewards the front V's roll towards the bend's plane and
//! the Vs' clamping as potential differences γΦ(s′) − Φ(s), which do not change which
//! policy is optimal.
use serde::{Deserialize, Serialize};

use pirate_policies::handoff;
use pirate_policies::scripted::sensing::{Bend, Sensed};
use pirate_policies::skill::Skill;

/// How a stretch is judged; every field has a default, so `[env.stretch]` alone turns it on.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StretchConfig {
    /// Probability that the host runs one of the skill's stretches itself before the episode
    /// starts, so that episodes start at every bend of a network, not only the first (with
    /// `episodes_per_task` 1 only).
    pub skip: f32,
    /// Episodes served from one task: above 1, the host runs the whole task once, keeping a
    /// snapshot wherever it hands control to the skill, and the episodes start from those
    /// snapshots in turn (each stretch of the network, several times), so that the host's
    /// run-up is paid once per task instead of once per episode.
    pub episodes_per_task: u32,
    /// Share of episodes (with `episodes_per_task` above 1) that start part-way along the
    /// host's own run of the stretch instead of at its hand-over, at a state drawn from the
    /// ones kept every few steps of that run: a reverse curriculum along the scripted skill's
    /// trajectory, so that the late phases of a long manoeuvre (a half-turn's re-clamp, the
    /// rear brought round) are met and paid before the policy finds the early ones by chance.
    pub guided: f32,
    /// Reward added at the step that reaches the goal.
    pub bonus: f32,
    /// Reward added (subtracted when positive) at the step that loses the stretch.
    pub failure_penalty: f32,
    /// Steps after which an unfinished stretch is cut (truncated, not failed).
    pub max_steps: u32,
    /// Failure when the nose is this far behind the furthest it reached (m).
    pub slide_back_m: f32,
    /// Failure when the robot has not held on to the wall ([`Sensed::holds`]) for this many
    /// steps in a row.
    pub unclamped_steps: u32,
    /// Failure when for this many steps neither the nose has gained
    /// [`StretchConfig::stall_m`] nor the alignment ([`alignment`]) has gained
    /// [`StretchConfig::stall_alignment`] on its best.
    pub stall_steps: u32,
    /// The nose's gain that counts as progress for `stall_steps` (m).
    pub stall_m: f32,
    /// The alignment's gain on its best that counts as progress for `stall_steps`: a
    /// half-turn lining up (J3 round, re-clamp, the rear round) keeps the nose still for
    /// longer than `stall_steps` without having stalled.
    pub stall_alignment: f32,
    /// Weight of the roll potential: `1 − |roll error| / π` of the front V's bending plane
    /// against the plane the bend ahead needs (Enter Turn's J3 rotation gets a gradient).
    pub roll_weight: f32,
    /// Weight of the clamp potential: the number of Vs with all three wheels on the wall
    /// (a re-clamp gets a gradient).
    pub clamp_weight: f32,
    /// Weight of the in-line potential: the roll potential's `1 − |roll error| / π` times
    /// `1 − |J3| / π`, so that with the front V turned to the bend's plane, bringing the rear
    /// round to it (J3 back to 0, Enter Turn's goal) gets a gradient, while turning the front
    /// by J3 in the first place costs nothing.
    pub in_line_weight: f32,
    /// Share of tasks in which the scripted host's Enter Turn takes a level bend turning up
    /// into a climb apex inside, without turning first (`EnterTurn::skipping_climb_turns`;
    /// a scripted host only). Its own Enter Turn turns first, so without this the stretches
    /// lining the robot up for the climb out of the vertical section start nearly lined up;
    /// a learned Enter Turn, which takes such bends as they come, meets them a quarter or half
    /// a turn off.
    pub host_skips_climb_turns: f32,
    /// Share of the forward progress term paid in an Enter Turn stretch lining the robot up
    /// for a climbing bend ([`Stretch::lines_up_for_climb`]), whose goal is being lined up,
    /// not moving on: 1 pays it as in every other stretch, 0 not at all. Sliding back is
    /// charged in full either way.
    pub climb_alignment_progress: f32,
    /// Share of episodes (with `episodes_per_task` above 1) that start at one of the task's
    /// Enter Turn stretches lining the robot up for a climbing bend
    /// ([`Stretch::lines_up_for_climb`]), when it has any, instead of at its stretches in
    /// turn: the manoeuvre that is met once or twice a network gets a larger share of the
    /// samples. 0 keeps every stretch at its own share.
    pub climb_share: f32,
}

impl Default for StretchConfig {
    fn default() -> Self {
        Self {
            skip: 0.5,
            episodes_per_task: 1,
            guided: 0.0,
            bonus: 5.0,
            failure_penalty: 0.0,
            max_steps: 400,
            slide_back_m: 0.15,
            unclamped_steps: 60,
            stall_steps: 200,
            stall_m: 0.01,
            stall_alignment: 0.05,
            roll_weight: 0.0,
            clamp_weight: 0.0,
            in_line_weight: 0.0,
            host_skips_climb_turns: 0.0,
            climb_alignment_progress: 1.0,
            climb_share: 0.0,
        }
    }
}

impl StretchConfig {
    /// Names the first field out of range.
    pub fn check(&self) -> Result<(), &'static str> {
        let checks = [
            (
                (0.0..1.0).contains(&self.skip),
                "`env.stretch.skip` must be in [0, 1)",
            ),
            (
                (0.0..1.0).contains(&self.guided),
                "`env.stretch.guided` must be in [0, 1)",
            ),
            (
                (0.0..=1.0).contains(&self.host_skips_climb_turns),
                "`env.stretch.host_skips_climb_turns` must be in [0, 1]",
            ),
            (
                (0.0..=1.0).contains(&self.climb_alignment_progress),
                "`env.stretch.climb_alignment_progress` must be in [0, 1]",
            ),
            (
                (0.0..=1.0).contains(&self.climb_share),
                "`env.stretch.climb_share` must be in [0, 1]",
            ),
            (self.bonus.is_finite(), "`env.stretch.bonus` must be finite"),
            (
                self.roll_weight.is_finite()
                    && self.clamp_weight.is_finite()
                    && self.in_line_weight.is_finite(),
                "`env.stretch.roll_weight`, `clamp_weight` and `in_line_weight` must be finite",
            ),
            (
                self.stall_alignment.is_finite() && self.stall_alignment > 0.0,
                "`env.stretch.stall_alignment` must be positive",
            ),
            (
                self.failure_penalty.is_finite(),
                "`env.stretch.failure_penalty` must be finite",
            ),
            (
                self.episodes_per_task > 0,
                "`env.stretch.episodes_per_task` must be positive",
            ),
            (
                self.max_steps > 0,
                "`env.stretch.max_steps` must be positive",
            ),
            (
                self.slide_back_m > 0.0 && self.stall_m > 0.0,
                "`env.stretch.slide_back_m` and `stall_m` must be positive",
            ),
            (
                self.unclamped_steps > 0 && self.stall_steps > 0,
                "`env.stretch.unclamped_steps` and `stall_steps` must be positive",
            ),
        ];
        checks
            .iter()
            .find(|(ok, _)| !ok)
            .map_or(Ok(()), |(_, why)| Err(*why))
    }
}

/// How a stretch ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// The skill's goal was reached (or, with no bend left, the end of the network).
    Reached,
    /// The nose fell back [`StretchConfig::slide_back_m`] behind its best.
    SlidBack,
    /// The robot did not hold on to the wall for [`StretchConfig::unclamped_steps`].
    Unclamped,
    /// No progress for [`StretchConfig::stall_steps`].
    Stalled,
    /// The rules took control from the skill with its part undone
    /// ([`handoff::moved_on`]), as the master would, from a Clamp Drive that turned the
    /// apex off a climbing bend it began lined up for ([`handoff::realigning`]), or from an
    /// Exit Turn that left its rear V unset in rising pipe ([`handoff::unset_in_climb`]).
    Displaced,
    /// The nose went into a bend lined up the wrong way for it
    /// ([`handoff::entered_misaligned`]): past where the robot can be lined up for it.
    Misaligned,
    /// [`StretchConfig::max_steps`] passed without an end: cut, not failed.
    TooLong,
}

impl Verdict {
    /// Whether the stretch ended for good (everything but [`Verdict::TooLong`]).
    pub fn is_terminal(self) -> bool {
        self != Verdict::TooLong
    }

    /// Whether it is a failure (lost, not cut).
    pub fn is_failure(self) -> bool {
        matches!(
            self,
            Verdict::SlidBack
                | Verdict::Unclamped
                | Verdict::Stalled
                | Verdict::Displaced
                | Verdict::Misaligned
        )
    }
}

/// One running stretch: the skill, the bend it works on, and the counters of its failures.
#[derive(Clone, Debug)]
pub struct Stretch {
    skill: Skill,
    bend: Option<Bend>,
    best_nose: f32,
    steps: u32,
    unclamped: u32,
    since_gain: u32,
    gain_from: f32,
    best_alignment: f32,
    potential: f32,
    /// The climbing bend a Clamp Drive stretch began lined up for
    /// ([`handoff::lined_up_for_climb`]).
    lined_up_for: Option<usize>,
}

/// The roll and in-line terms of state `s`: `1 − |roll error| / π` of the front V's bending
/// plane against the plane the bend ahead needs (0 without one), and that times
/// `1 − |J3| / π`.
fn roll_terms(s: &Sensed) -> (f32, f32) {
    use std::f32::consts::PI;
    let roll = s.front_roll_error.map_or(0.0, |e| 1.0 - e.abs() / PI);
    (roll, roll * (1.0 - s.joints[2].abs().min(PI) / PI))
}

/// How far the robot is lined up for the bend ahead, in [0, 2]: the roll and in-line terms
/// summed. Turning the front round raises the first, bringing the rear round after it the
/// second, so every phase of a lining up that moves a joint raises it.
pub fn alignment(s: &Sensed) -> f32 {
    let (roll, in_line) = roll_terms(s);
    roll + in_line
}

/// The shaping potential Φ of state `s` under `c`.
pub fn potential(s: &Sensed, c: &StretchConfig) -> f32 {
    let (roll, in_line) = roll_terms(s);
    let clamped = s.clamped.iter().filter(|v| **v).count() as f32;
    c.roll_weight * roll + c.clamp_weight * clamped + c.in_line_weight * in_line
}

impl Stretch {
    /// A stretch of `skill` starting at state `s`, working on the rules' focus there.
    pub fn begin(skill: Skill, s: &Sensed, c: &StretchConfig) -> Self {
        Self {
            skill,
            bend: handoff::focus(s),
            best_nose: s.nose_s,
            steps: 0,
            unclamped: 0,
            since_gain: 0,
            gain_from: s.nose_s,
            best_alignment: alignment(s),
            potential: potential(s, c),
            lined_up_for: (skill == Skill::ClampDrive)
                .then(|| handoff::lined_up_for_climb(s))
                .flatten(),
        }
    }

    /// A stretch of `skill` starting at state `s`, part-way along another agent's run of the
    /// stretch handed over at state `handover`: it works on the bend the hand-over's does (by
    /// `s` the rules' focus may have moved to the next bend) and counts progress from `s`.
    pub fn begin_along(skill: Skill, handover: &Sensed, s: &Sensed, c: &StretchConfig) -> Self {
        let from = Self::begin(skill, handover, c);
        Self {
            bend: from.bend,
            lined_up_for: from.lined_up_for,
            ..Self::begin(skill, s, c)
        }
    }

    /// The shaping reward of the step into `s`: γΦ(s′) − Φ(s), with Φ = 0 once the stretch
    /// has ended (`over`), so shaping sums to a constant over any finished stretch.
    pub fn shaping(&mut self, s: &Sensed, over: bool, gamma: f32, c: &StretchConfig) -> f32 {
        let next = if over { 0.0 } else { potential(s, c) };
        let r = gamma * next - self.potential;
        self.potential = next;
        r
    }

    /// The bend the stretch works on (none: Clamp Drive to the end of the network).
    pub fn bend(&self) -> Option<&Bend> {
        self.bend.as_ref()
    }

    /// Whether the stretch is an Enter Turn lining the robot up for a climbing bend: its goal
    /// is being lined up ([`handoff::handed_over`]), which Clamp Drive then takes.
    pub fn lines_up_for_climb(&self) -> bool {
        self.skill == Skill::EnterTurn && self.bend.is_some_and(|b| b.climbing)
    }

    /// The progress term `progress` of a step as the stretch pays it: forward progress scaled
    /// by [`StretchConfig::climb_alignment_progress`] while lining up for a climb.
    pub fn paid_progress(&self, progress: f32, c: &StretchConfig) -> f32 {
        if self.lines_up_for_climb() && progress > 0.0 {
            progress * c.climb_alignment_progress
        } else {
            progress
        }
    }

    /// Whether a Clamp Drive that began lined up for a climbing bend hands it back to an
    /// alignment in `s`: it turned the apex off itself, which would loop between the two
    /// skills in a task.
    fn turned_apex_off(&self, s: &Sensed) -> bool {
        self.lined_up_for
            .is_some_and(|bend| handoff::realigning(s, bend))
    }

    /// Whether an Exit Turn hands over in rising pipe with its rear V not set
    /// ([`handoff::unset_in_climb`]): the next skill would drop the robot.
    fn dropped_in_climb(&self, s: &Sensed) -> bool {
        self.skill == Skill::ExitTurn
            && self
                .bend
                .as_ref()
                .is_some_and(|b| handoff::unset_in_climb(s, b))
    }

    /// Counts one step that led to state `s` (`at_end`: the env reached its end point) and
    /// says whether the stretch is over.
    pub fn judge(&mut self, s: &Sensed, at_end: bool, c: &StretchConfig) -> Option<Verdict> {
        self.steps += 1;
        if handoff::entered_misaligned(s) {
            return Some(Verdict::Misaligned);
        }
        let reached = match &self.bend {
            Some(b) => handoff::handed_over(self.skill, s, b),
            None => false,
        };
        if reached && self.dropped_in_climb(s) {
            return Some(Verdict::Displaced);
        }
        if reached || at_end {
            return Some(Verdict::Reached);
        }
        match handoff::moved_on(self.skill, s, self.bend.as_ref()) {
            Some(true) if self.turned_apex_off(s) || self.dropped_in_climb(s) => {
                return Some(Verdict::Displaced)
            }
            Some(true) => return Some(Verdict::Reached),
            Some(false) => return Some(Verdict::Displaced),
            None => {}
        }
        self.best_nose = self.best_nose.max(s.nose_s);
        if s.nose_s < self.best_nose - c.slide_back_m {
            return Some(Verdict::SlidBack);
        }
        self.unclamped = if s.holds() { 0 } else { self.unclamped + 1 };
        if self.unclamped >= c.unclamped_steps {
            return Some(Verdict::Unclamped);
        }
        let aligned = alignment(s);
        if s.nose_s >= self.gain_from + c.stall_m {
            self.gain_from = s.nose_s;
            self.since_gain = 0;
        } else if aligned >= self.best_alignment + c.stall_alignment {
            self.best_alignment = aligned;
            self.since_gain = 0;
        } else {
            self.since_gain += 1;
        }
        if self.since_gain >= c.stall_steps {
            return Some(Verdict::Stalled);
        }
        (self.steps >= c.max_steps).then_some(Verdict::TooLong)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rapier3d::math::Vector;

    /// The robot straight with its nose at `nose` (m) before one left bend from 1.0 to 1.3 m.
    fn at(nose: f32) -> Sensed {
        Sensed::straight_at(nose, vec![Bend::level(0, 1.0, 1.3, Vector::Y)])
    }

    #[test]
    fn a_stretch_ends_at_its_goal() {
        let c = StretchConfig::default();
        let mut st = Stretch::begin(Skill::ClampDrive, &at(0.5), &c);
        assert_eq!(st.bend().map(|b| b.index), Some(0));
        assert_eq!(st.judge(&at(0.7), false, &c), None);
        assert_eq!(st.judge(&at(0.96), false, &c), Some(Verdict::Reached));
        let mut exit = Stretch::begin(Skill::ExitTurn, &at(1.6), &c);
        assert_eq!(exit.judge(&at(1.7), false, &c), None);
        let mut falling = at(2.1);
        falling.clamped = [false; 2];
        falling.pressed = [false; 6];
        assert_eq!(
            Stretch::begin(Skill::ExitTurn, &at(1.6), &c).judge(&falling, false, &c),
            Some(Verdict::Displaced),
            "open Vs pass nothing on"
        );
        assert_eq!(exit.judge(&at(1.95), false, &c), Some(Verdict::Reached));
    }

    #[test]
    fn a_stretch_begun_along_another_run_works_on_its_hand_overs_bend() {
        let c = StretchConfig::default();
        let two = vec![
            Bend::level(0, 1.0, 1.3, Vector::Z),
            Bend::level(1, 1.6, 1.9, Vector::Y),
        ];
        let handover = Sensed::straight_at(0.97, two.clone());
        let through = Sensed::straight_at(1.6, two.clone());
        assert_eq!(
            Stretch::begin(Skill::EnterTurn, &through, &c)
                .bend()
                .map(|b| b.index),
            Some(1),
            "the front through, the rules look at the next bend"
        );
        let along = Stretch::begin_along(Skill::EnterTurn, &handover, &through, &c);
        assert_eq!(along.bend().map(|b| b.index), Some(0));
        assert_eq!(along.best_nose, 1.6, "progress counts from where it starts");
    }

    #[test]
    fn an_exit_turn_that_leaves_its_rear_v_unset_below_a_climb_fails() {
        let c = StretchConfig::default();
        let up = vec![
            Bend::level(0, 1.0, 1.3, Vector::Z),
            Bend::climb(1, 2.5, 2.8, Vector::Y),
        ];
        let mut escaped = Sensed::straight_at(2.1, up.clone());
        escaped.clamped[1] = false;
        escaped.pressed[4] = false;
        let begin = || Stretch::begin(Skill::ExitTurn, &Sensed::straight_at(1.6, up.clone()), &c);
        assert_eq!(begin().judge(&escaped, false, &c), Some(Verdict::Displaced));
        assert_eq!(
            begin().judge(&Sensed::straight_at(2.1, up.clone()), false, &c),
            Some(Verdict::Reached),
            "the rear V set"
        );
        let mut level = escaped.clone();
        level.bends.truncate(1);
        assert_eq!(
            Stretch::begin(Skill::ExitTurn, &at(1.6), &c).judge(&level, false, &c),
            Some(Verdict::Reached),
            "no climb after the bend: the settle escape passes"
        );
    }

    #[test]
    fn a_stretch_fails_when_the_robot_loses_it() {
        let c = StretchConfig::default();
        let mut slide = Stretch::begin(Skill::ClampDrive, &at(0.5), &c);
        assert_eq!(slide.judge(&at(0.6), false, &c), None);
        assert_eq!(slide.judge(&at(0.5), false, &c), None, "within the slack");
        assert_eq!(slide.judge(&at(0.44), false, &c), Some(Verdict::SlidBack));

        let mut loose = Stretch::begin(Skill::ClampDrive, &at(0.5), &c);
        let mut open = at(0.5);
        open.clamped = [false; 2];
        open.pressed = [false; 6];
        let ends: Vec<_> = (0..c.unclamped_steps)
            .map(|_| loose.judge(&open, false, &c))
            .collect();
        assert!(ends[..ends.len() - 1].iter().all(Option::is_none));
        assert_eq!(ends.last(), Some(&Some(Verdict::Unclamped)));

        let mut stuck = Stretch::begin(Skill::ClampDrive, &at(0.5), &c);
        let mut last = None;
        for k in 0..c.stall_steps {
            // Creeping by less than `stall_m` over the whole window is no progress.
            let creep = 0.5 + 0.009 * k as f32 / c.stall_steps as f32;
            last = stuck.judge(&at(creep), false, &c);
            if last.is_some() {
                break;
            }
        }
        assert_eq!(last, Some(Verdict::Stalled));
        assert!(Verdict::Stalled.is_failure() && !Verdict::TooLong.is_failure());
    }

    #[test]
    fn lining_up_for_a_climb_pays_forward_progress_only_its_share() {
        let c = StretchConfig {
            climb_alignment_progress: 0.0,
            ..StretchConfig::default()
        };
        let climb = vec![Bend::climb(0, 1.0, 1.3, Vector::Y)];
        let below = Sensed::straight_at(0.97, climb);
        let lining_up = Stretch::begin(Skill::EnterTurn, &below, &c);
        assert!(lining_up.lines_up_for_climb());
        assert_eq!(
            lining_up.paid_progress(0.3, &c),
            0.0,
            "moving on is not its goal"
        );
        assert_eq!(
            lining_up.paid_progress(-0.2, &c),
            -0.2,
            "sliding back still costs"
        );
        let half = StretchConfig {
            climb_alignment_progress: 0.5,
            ..c
        };
        assert_eq!(lining_up.paid_progress(0.3, &half), 0.15);
        let turn = Stretch::begin(Skill::EnterTurn, &at(0.97), &c);
        assert!(
            !turn.lines_up_for_climb(),
            "a level bend is turned, not lined up for"
        );
        assert_eq!(turn.paid_progress(0.3, &c), 0.3);
        let drive = Stretch::begin(Skill::ClampDrive, &below, &c);
        assert!(
            !drive.lines_up_for_climb(),
            "Clamp Drive takes the climb itself"
        );
        assert_eq!(drive.paid_progress(0.3, &c), 0.3);
        assert!(StretchConfig {
            climb_alignment_progress: 1.5,
            ..c
        }
        .check()
        .is_err());
    }

    #[test]
    fn a_half_turn_lining_up_is_progress_and_holding_half_turned_is_not() {
        use std::f32::consts::PI;
        let c = StretchConfig::default();
        let bends = vec![Bend::level(0, 1.0, 1.3, Vector::Y)];
        let posed = |roll: f32, j3: f32| {
            let mut s = Sensed::straight_rolled_at(0.97, roll, bends.clone());
            s.joints[2] = j3;
            s
        };
        // The scripted half-turn: the front round (J3 to 3.0), a re-clamp that moves
        // nothing, the rear round (J3 back to 0): longer than `stall_steps` with the nose still.
        let n = c.stall_steps / 2;
        let path: Vec<Sensed> = (0..=n)
            .map(|k| {
                let f = k as f32 / n as f32;
                posed(PI - 0.1 - 3.0 * f, 3.0 * f)
            })
            .chain((0..n).map(|_| posed(0.04, 3.0)))
            .chain((0..=n).map(|k| posed(0.04, 3.0 * (1.0 - k as f32 / n as f32))))
            .collect();
        let mut turn = Stretch::begin(Skill::EnterTurn, &path[0], &c);
        for (k, s) in path.iter().enumerate().skip(1) {
            assert_eq!(turn.judge(s, false, &c), None, "step {k} of the lining up");
        }
        let mut held = Stretch::begin(Skill::EnterTurn, &posed(2.3, 0.8), &c);
        let last = (0..c.stall_steps)
            .map(|_| held.judge(&posed(2.3, 0.8), false, &c))
            .last()
            .flatten();
        assert_eq!(
            last,
            Some(Verdict::Stalled),
            "clamped half-turned, going nowhere"
        );
    }

    #[test]
    fn a_turn_up_into_a_climb_with_the_apex_inside_fails() {
        let c = StretchConfig::default();
        let up = vec![at(0.0).bends[0], Bend::climb(1, 2.0, 2.3, Vector::Y)];
        let at = |nose: f32, roll: f32| Sensed::straight_rolled_at(nose, roll, up.clone());
        let mut inside = Stretch::begin(Skill::EnterTurn, &at(0.97, 3.0), &c);
        assert_eq!(
            inside.judge(&at(1.1, 3.0), false, &c),
            Some(Verdict::Misaligned)
        );
        let mut outside = Stretch::begin(Skill::EnterTurn, &at(0.97, 0.5), &c);
        assert_eq!(
            outside.judge(&at(1.1, 0.5), false, &c),
            None,
            "29° off its outside"
        );
    }

    #[test]
    fn a_stretch_that_drives_into_a_climbing_bend_unaligned_fails_even_at_its_goal() {
        let c = StretchConfig::default();
        let climbing = Bend::climb(1, 2.0, 2.3, Vector::Y);
        let at = |nose: f32, roll: f32| {
            Sensed::straight_rolled_at(
                nose,
                roll,
                vec![Bend::level(0, 1.0, 1.3, Vector::Y), climbing],
            )
        };
        // An Exit Turn of bend 0 whose tail is through (its goal) with the nose already
        // 10 cm into the climbing bend 1 and the apex 57° off.
        let mut exit = Stretch::begin(Skill::ExitTurn, &at(1.6, 1.0), &c);
        assert_eq!(
            exit.judge(&at(2.1, 1.0), false, &c),
            Some(Verdict::Misaligned)
        );
        assert!(Verdict::Misaligned.is_failure());
        let mut lined_up = Stretch::begin(Skill::ExitTurn, &at(1.6, 0.1), &c);
        assert_eq!(
            lined_up.judge(&at(2.1, 0.1), false, &c),
            Some(Verdict::Reached)
        );
    }

    #[test]
    fn a_clamp_drive_that_turns_the_apex_off_a_climbing_bend_it_began_lined_up_for_fails() {
        let c = StretchConfig::default();
        let climbing = Bend::climb(0, 1.0, 1.3, Vector::Y);
        let at = |nose: f32, roll: f32| Sensed::straight_rolled_at(nose, roll, vec![climbing]);
        let mut turned_off = Stretch::begin(Skill::ClampDrive, &at(0.9, 0.1), &c);
        assert_eq!(
            turned_off.judge(&at(0.97, 1.0), false, &c),
            Some(Verdict::Displaced),
            "the rules would line it up again, and it would turn off again"
        );
        let mut arrived_off = Stretch::begin(Skill::ClampDrive, &at(0.9, 1.0), &c);
        assert_eq!(
            arrived_off.judge(&at(0.97, 1.0), false, &c),
            Some(Verdict::Reached),
            "it brought a robot that was off to the alignment"
        );
    }

    #[test]
    fn a_long_stretch_is_cut_and_the_network_end_is_a_goal() {
        let c = StretchConfig {
            max_steps: 3,
            ..StretchConfig::default()
        };
        let mut st = Stretch::begin(Skill::ClampDrive, &at(0.1), &c);
        let v: Vec<_> = [0.2, 0.3, 0.4]
            .iter()
            .map(|n| st.judge(&at(*n), false, &c))
            .collect();
        assert_eq!(v, vec![None, None, Some(Verdict::TooLong)]);
        assert!(!Verdict::TooLong.is_terminal());
        let mut last = Stretch::begin(Skill::ClampDrive, &at(2.0), &c);
        assert!(last.bend().is_none(), "no bend is left ahead of the tail");
        assert_eq!(last.judge(&at(2.1), true, &c), Some(Verdict::Reached));
        assert!(StretchConfig { skip: 1.0, ..c }.check().is_err());
        assert!(StretchConfig { guided: 1.0, ..c }.check().is_err());
        assert!(StretchConfig { guided: 0.3, ..c }.check().is_ok());
        let skips = |share| StretchConfig {
            host_skips_climb_turns: share,
            ..c
        };
        assert!(skips(1.0).check().is_ok());
        assert!(skips(1.5).check().is_err());
        assert!(skips(f32::NAN).check().is_err());
    }

    #[test]
    fn a_climb_share_outside_zero_to_one_is_refused_by_name() {
        let share = |climb_share| StretchConfig {
            climb_share,
            ..StretchConfig::default()
        };
        assert!(share(0.0).check().is_ok());
        assert!(share(1.0).check().is_ok());
        for bad in [-0.1, 1.5, f32::NAN] {
            let why = share(bad).check().unwrap_err();
            assert!(why.contains("climb_share"), "{bad}: {why}");
        }
    }

    #[test]
    fn shaping_is_a_potential_difference() {
        let c = StretchConfig {
            roll_weight: 1.0,
            clamp_weight: 0.5,
            ..StretchConfig::default()
        };
        let (gamma, start) = (0.99, at(0.5));
        let mut st = Stretch::begin(Skill::EnterTurn, &start, &c);
        let mut rolled = at(0.6);
        rolled.front_roll_error = Some(std::f32::consts::FRAC_PI_2);
        let mut open = at(0.7);
        open.clamped = [true, false];
        let path = [(rolled, false), (open, false), (at(0.8), true)];
        let mut total = 0.0;
        let mut discount = 1.0;
        for (s, over) in &path {
            total += discount * st.shaping(s, *over, gamma, &c);
            discount *= gamma;
        }
        // Discounted shaping over a finished stretch is −Φ(start), whatever the path.
        assert!((total + potential(&start, &c)).abs() < 1e-5, "{total}");
        assert!((potential(&start, &c) - 2.0).abs() < 1e-6);
    }

    #[test]
    fn the_in_line_potential_pays_for_bringing_the_rear_round_not_for_turning_the_front() {
        use std::f32::consts::FRAC_PI_2;
        let c = StretchConfig {
            in_line_weight: 1.0,
            ..StretchConfig::default()
        };
        let mut front_off = at(0.5);
        front_off.front_roll_error = Some(FRAC_PI_2);
        let mut front_turned = front_off.clone();
        (front_turned.front_roll_error, front_turned.joints[2]) = (Some(0.0), FRAC_PI_2);
        let mut rear_round = front_turned.clone();
        rear_round.joints[2] = 0.0;
        let phi = |s: &Sensed| potential(s, &c);
        assert!((phi(&front_off) - phi(&front_turned)).abs() < 1e-6);
        assert!((phi(&rear_round) - 1.0).abs() < 1e-6);
        assert!(phi(&rear_round) > phi(&front_turned) + 0.4);
        let mut wrapped = rear_round.clone();
        wrapped.joints[2] = 4.0;
        assert_eq!(
            phi(&wrapped),
            0.0,
            "J3 beyond ±π counts as the furthest from in line"
        );
        assert!(StretchConfig {
            in_line_weight: f32::NAN,
            ..c
        }
        .check()
        .is_err());
    }
}
