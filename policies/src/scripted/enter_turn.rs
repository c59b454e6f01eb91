//! Scripted Enter Turn: align the front V with the bend, clamp it, open the rear, pull.
//!
//! Phases, for the bend the front is heading into:
//! 1. *open front* — the rear V holds (position mode past its clamp angles), J1 opens in
//!    velocity mode, J2 goes straight;
//! 2. *rotate* — J3 turns the front half until its apex points to the bend's outside;
//! 3. *clamp front* — J1 closes, J2 at the clamp angle;
//! 4. *open rear* — J4 and J5 go straight;
//! 5. *align rear* — J3 back to zero turns the rear half into the bend's plane too (the
//!    middle modules cannot enter a bend whose plane the rear V cannot bend in); if it turns
//!    the front half off the bend's plane instead, the front is opened and turned again;
//! 6. *drive* — w1..w3 forward, the clamped front V pulls the robot into the bend; once
//!    the pull stalls, J2 and J4 give way.
//!
//! A front V that does not grip within a time limit is opened and clamped again; a pull that
//! stops making progress re-clamps the front V and pulls again. An aligned robot skips
//! phases 1 and 2. Before a climbing bend phase 6 is *clamp rear*
//! instead (J4, J5 back to their hold angles), the whole robot now apex inward: Clamp Drive
//! takes such a bend. Re-activated for the same bend, it goes on where
//! it stopped; after another skill ran in between, it starts over.

use super::sensing::{sense, Bend, Sensed};
use super::{
    open_speed, world, Joints, TurnState, ALIGNED_BELOW, ALIGN_ABOVE, CLAMP_SPEED, CLAMP_TIMEOUT,
    PHASE_TIMEOUT, STRAIGHT, TIGHT_RADIUS_M,
};
use crate::handoff;
use crate::policy::{Command, Context, Policy, PolicyError};
use crate::skill::Skill;
use pirate_sim::robot::actuators::wrap_angle;
use rapier3d::math::Real;
use std::f32::consts::PI;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    OpenFront,
    Rotate,
    ClampFront,
    OpenRear,
    AlignRear,
    Drive,
    ClampRear,
}

/// The scripted Enter Turn skill.
#[derive(Clone, Debug, Default)]
pub struct EnterTurn {
    /// The share of episodes (drawn from the reset seed) in which it takes a level bend that
    /// turns up into a climb without turning the front first (see
    /// [`EnterTurn::skipping_climb_turns`]); 0 for the expert.
    skip_share: f32,
    /// Whether this episode takes such bends without turning.
    skips_climb_turns: bool,
    state: Option<State>,
    /// J3 that puts the front V's apex to the bend's outside (set when rotating begins).
    target_j3: Real,
    /// J4 and J5 while the rear V holds the robot alone, before the front V has clamped
    /// (set when the skill starts, see [`rear_hold`]).
    rear_hold: (Real, Real),
    /// Whether J2 and J4 give way in this pull (see [`GIVE_WAY_AFTER`]).
    giving_way: bool,
    /// The front half's roll error when *align rear* began (see [`front_turned`]).
    align_roll: Option<Real>,
}

type State = TurnState<Phase>;

/// Whether the bend being turned into is a climbing one, for which Enter Turn only lines the
/// front V up and clamps it (Clamp Drive takes the bend).
fn climbing(st: &State, s: &Sensed) -> bool {
    s.bends.get(st.bend).is_some_and(|b| b.climbing)
}

/// Whether the front V has had the time to close, so that the rear V may open: always before
/// a level bend; before a climbing one, in vertical pipe, once it has clamped for
/// `settle_steps`, the time J1 takes to close from straight to its hold angle. A front V
/// that still closed when the rear let go slid down the pipe, and Clamp Drive then pushed it
/// into the bend with the two halves' planes apart.
fn settled(st: &State, s: &Sensed, settle_steps: u32) -> bool {
    !climbing(st, s) || st.steps >= settle_steps
}

/// Whether the robot is lined up for the climbing bend being turned into (Enter Turn's goal
/// there).
fn lined_up(st: &State, s: &Sensed) -> bool {
    s.bends
        .get(st.bend)
        .is_some_and(|b| handoff::goal_reached(Skill::EnterTurn, s, b))
}

/// Whether J2 and J4 give way while the front V pulls: in a tight bend (radius below
/// [`TIGHT_RADIUS_M`]), once the nose is out of it. Held at their set-points there they
/// keep the middle modules from wrapping round the inner corner and the pull stalls with
/// the nose just past the bend (development seeds of `dynamic-diameters` and
/// `dynamic-mixed` at 80–85 mm, in rising bends and, out of tilted pipe, in level ones);
/// set to where they are each step, they go where the pipe bends them.
fn follows(b: &Bend, s: &Sensed) -> bool {
    b.radius() < TIGHT_RADIUS_M && s.nose_s > b.s_end
}

/// How close to the end of its range J1 counts as folded (rad, ~4°).
const FOLD_MARGIN: Real = 0.07;
/// Steps a pull may stall before J2 and J4 give way for the rest of it (1 s). Held at their
/// set-points they stand against the pull: in a sharp bend, and in wide pipe where the
/// clamped front V is already folded near J1's limit (J1 at 92° in 120 mm pipe), the front
/// module turns with the bend until J1 reaches the end of its range, and from there only M2
/// turning after it (J2 opening) lets the nose on; in a 1D bend in 90 mm pipe the robot
/// rocked on the spot, J2 pulled off its set-point and pushed back. The robot stalled with
/// the nose in or just past the bend, re-clamping in a loop until the step limit
/// (development seeds of `dynamic-mixed` and `dynamic-tight`, mostly at bends whose plane is
/// at 45° to the vertical).
const GIVE_WAY_AFTER: u32 = 20;
/// How far ahead of where it is J2's set-point opens per step while J1 stays folded (rad).
const GIVE_WAY_STEP: Real = 0.15;

/// J2's set-point while it gives way, from the joint angles `q`: opening by
/// [`GIVE_WAY_STEP`] ahead of where it is while J1 stays folded (J1's range ending at
/// `j1_max`), held where it is once J1 has come off its end.
fn give_way_j2(q: &[Real; 6], j1_max: Real) -> Real {
    if q[0] > j1_max - FOLD_MARGIN {
        q[1] - GIVE_WAY_STEP
    } else {
        q[1]
    }
}

/// How far (rad, ~57°) the front half's roll error may move while J3 brings the rear half
/// into line before the turn counts it as turned instead of the rear (see [`front_turned`]).
const ROLLED_AWAY: Real = 1.0;

/// Whether bringing J3 back to zero has turned the front half instead of the rear: its roll
/// error has moved by more than [`ROLLED_AWAY`] from `start`, its value when *align rear*
/// began. The front V, gripping less than the open rear half rubs, then rolled off the bend's
/// plane, and the pull dragged it into the bend with its apex inward, where no re-clamp
/// turns it back (development seed 27 of `dynamic-mixed`: 125° off, in 80 mm pipe). The
/// change, not the value, is what tells: past a bend the front's measure is taken for the
/// next bend across a module that may still lie in the last one, and reads far off while the
/// front is where it should be.
fn front_turned(start: Option<Real>, s: &Sensed) -> bool {
    match (start, s.front_roll_error) {
        (Some(start), Some(now)) => wrap_angle(now - start).abs() > ROLLED_AWAY,
        _ => false,
    }
}

/// J4 and J5 (rad) at which the rear V holds the robot while the front V opens, rotates and
/// clamps: its hold angles `hold` (inner, outer), or, if the skill starts with the front V
/// not gripping and the rear V gripping folded further (Exit Turn's bend pose, when the rules
/// hand the robot on to the next bend before the tail is through), where it is. Opened back
/// to the hold angles there, the rear V let go of the wall with nothing else holding, and in
/// vertical pipe the robot slid back into the bend it had left (development seed 24 of
/// `dynamic-diameters`).
fn rear_hold(s: &Sensed, outer_clamp: Real, hold: (Real, Real)) -> (Real, Real) {
    let (inner, outer) = hold;
    if s.grips(1, outer_clamp) && !s.grips(0, outer_clamp) {
        (s.joints[3].max(inner), s.joints[4].max(outer))
    } else {
        hold
    }
}

/// The J3 that turns the front V's apex on by `roll_error` from `j3`, inside J3's range (±π):
/// where the short way round would pass the end of the range, the long way. A set-point
/// beyond it would stop at the end, where the measured angle flips sign, so that the next
/// hold sends J3 back round the other way.
fn rotation_target(j3: Real, roll_error: Real) -> Real {
    let target = j3 - roll_error;
    if target.abs() > PI {
        wrap_angle(target)
    } else {
        target
    }
}

/// The phase after this step's, if it changes; `outer_clamp` is J1's clamp angle in this pipe
/// and `settle_steps` the time J1 takes to close to its hold angle.
fn next_phase(
    st: &State,
    target_j3: Real,
    outer_clamp: Real,
    settle_steps: u32,
    s: &Sensed,
) -> Option<Phase> {
    let q = &s.joints;
    let timed_out = st.steps >= PHASE_TIMEOUT;
    match st.phase {
        Phase::OpenFront if (q[0].abs() < STRAIGHT && q[1].abs() < STRAIGHT) || timed_out => {
            Some(Phase::Rotate)
        }
        Phase::Rotate if (q[2] - target_j3).abs() < ALIGNED_BELOW || timed_out => {
            Some(Phase::ClampFront)
        }
        Phase::ClampFront
            if settled(st, s, settle_steps)
                && ((s.grips(0, outer_clamp) && st.steps >= 6)
                    || (timed_out && s.pressed[0] && s.pressed[1])) =>
        {
            Some(Phase::OpenRear)
        }
        // The front V did not grip: open it and clamp again.
        Phase::ClampFront if st.steps >= CLAMP_TIMEOUT => Some(Phase::OpenFront),
        Phase::OpenRear if (q[3].abs() < STRAIGHT && q[4].abs() < STRAIGHT) || timed_out => {
            Some(Phase::AlignRear)
        }
        Phase::AlignRear if climbing(st, s) && (q[2].abs() < ALIGNED_BELOW || timed_out) => {
            Some(Phase::ClampRear)
        }
        Phase::AlignRear if q[2].abs() < ALIGNED_BELOW || timed_out => Some(Phase::Drive),
        // Lined up for a climbing bend and clamped, but not apex inward yet: turn again.
        Phase::ClampRear if st.steps >= CLAMP_TIMEOUT && !lined_up(st, s) => Some(Phase::OpenFront),
        _ => None,
    }
}

impl EnterTurn {
    /// An Enter Turn that, in a share `share` of its episodes (drawn from the reset seed),
    /// takes a level bend turning up into a climb as the robot comes, apex inside, instead of
    /// first turning the apex to the outside. The robot then meets the climb out of the
    /// vertical section a quarter or half a turn off, as it does after a learned Enter Turn
    /// that has taken such a bend so; as the host of a learned Enter Turn's training, it
    /// shows it the alignment from there (and, guided, its own).
    pub fn skipping_climb_turns(share: f32) -> Self {
        Self {
            skip_share: share,
            ..Self::default()
        }
    }
}

/// Salt of the draw of whether an episode skips the turns before climbs.
const SKIP_SALT: u64 = 0x5c1b_7a11_0c11_3b00;

/// Whether the bend the rules work on is level and turns up into a climb.
fn focus_turns_up_into_climb(s: &Sensed) -> bool {
    handoff::focus(s).is_some_and(|b| !b.climbing && handoff::turns_up_into_climb(s, &b))
}

impl Policy for EnterTurn {
    fn reset(&mut self, seed: u64) {
        let share = self.skip_share;
        let draw = (seed ^ SKIP_SALT).wrapping_mul(0x9e37_79b9_7f4a_7c15) >> 40;
        *self = Self {
            skip_share: share,
            skips_climb_turns: (draw as f32) < share * (1u64 << 24) as f32,
            ..Self::default()
        };
    }

    fn activity(&self) -> Option<String> {
        self.state.as_ref().map(|st| super::phase_name(&st.phase))
    }

    fn act(&mut self, ctx: &Context) -> Result<Command, PolicyError> {
        let w = world(ctx)?;
        let j = Joints::new(w);
        let s = sense(w);
        let misaligned = s.front_roll_error.is_some_and(|e| e.abs() > ALIGN_ABOVE)
            && !(self.skips_climb_turns && focus_turns_up_into_climb(&s));
        let (mut st, fresh) = State::resume(self.state, ctx, &s, || {
            if misaligned {
                Phase::OpenFront
            } else {
                Phase::ClampFront
            }
        });
        let (outer_hold, inner_hold) = j.hold();
        if fresh {
            self.target_j3 = s.joints[2];
            self.rear_hold = rear_hold(&s, j.clamp().0, (inner_hold, outer_hold));
        }
        let stuck = st.stuck(&s, st.phase == Phase::Drive);
        // A stuck pull re-clamps the front V (pulled out of shape by its wheels) and pulls again;
        // a front half J3 turned out of line is turned back first.
        let next = if stuck {
            Some(Phase::ClampFront)
        } else if st.phase == Phase::AlignRear && front_turned(self.align_roll, &s) {
            Some(Phase::OpenFront)
        } else {
            let settle_steps = j.closing_steps(outer_hold, ctx.env.config().control_dt);
            next_phase(&st, self.target_j3, j.clamp().0, settle_steps, &s)
        };
        if st.advance(ctx, &s, next) {
            match st.phase {
                Phase::Rotate => {
                    self.target_j3 =
                        rotation_target(s.joints[2], s.front_roll_error.unwrap_or(0.0));
                }
                Phase::AlignRear => self.align_roll = s.front_roll_error,
                _ => {}
            }
        }
        let q = &s.joints;
        let mut a = [0.0; 12];
        let front_open = matches!(st.phase, Phase::OpenFront | Phase::Rotate);
        if front_open {
            a[6] = open_speed(q[0]);
            a[7] = j.bend(0.0);
        } else {
            a[6] = CLAMP_SPEED;
            a[7] = j.bend(inner_hold);
        }
        a[8] = match st.phase {
            Phase::Rotate => j.rotation(self.target_j3),
            Phase::AlignRear | Phase::Drive | Phase::ClampRear => j.rotation(0.0),
            _ => j.rotation(st.hold_j3),
        };
        let (rear_inner, rear_outer) = match st.phase {
            Phase::OpenRear | Phase::AlignRear | Phase::Drive => (0.0, 0.0),
            Phase::ClampRear => (inner_hold, outer_hold),
            Phase::OpenFront | Phase::Rotate | Phase::ClampFront => self.rear_hold,
        };
        a[9] = j.bend(rear_inner);
        a[10] = j.bend(rear_outer);
        a[11] = j.camera(0.0);
        if st.phase == Phase::Drive {
            a[..3].fill(1.0);
            // J2 and J4 go where the pipe bends them: at once out of a tight bend, and for the
            // rest of a pull that has stalled, J2 then also opening while J1 is folded.
            self.giving_way |= st.since_best >= GIVE_WAY_AFTER;
            if self.giving_way || s.bends.get(st.bend).is_some_and(|b| follows(b, &s)) {
                a[7] = j.bend(if self.giving_way {
                    give_way_j2(q, j.bending_max())
                } else {
                    q[1]
                });
                a[9] = j.bend(q[3]);
            }
        } else {
            self.giving_way = false;
        }
        self.state = Some(st);
        Ok(Command::of_skill(Skill::EnterTurn, &a))
    }

    fn done(&self, ctx: &Context) -> bool {
        super::rule_moves_on(ctx, Skill::EnterTurn)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rapier3d::math::Vector;
    use std::f32::consts::FRAC_PI_2;

    #[test]
    fn the_share_of_episodes_that_skip_the_turns_before_climbs_follows_the_seed() {
        let skips = |share: f32| {
            (0..1000u64)
                .filter(|&seed| {
                    let mut et = EnterTurn::skipping_climb_turns(share);
                    et.reset(seed);
                    et.skips_climb_turns
                })
                .count()
        };
        assert_eq!(skips(0.0), 0);
        assert_eq!(skips(1.0), 1000);
        let half = skips(0.5);
        assert!((430..570).contains(&half), "{half} of 1000");
        // The expert never skips; a reset keeps the share and draws again from the seed.
        let mut expert = EnterTurn::default();
        expert.reset(7);
        assert!(!expert.skips_climb_turns);
        let mut et = EnterTurn::skipping_climb_turns(0.5);
        et.reset(3);
        let first = et.skips_climb_turns;
        et.reset(3);
        assert_eq!(et.skips_climb_turns, first);
        assert_eq!(et.skip_share, 0.5);
    }

    #[test]
    fn before_a_climbing_bend_the_rear_opens_only_after_the_front_vs_closing_time() {
        let climb = Bend::climb(0, 1.0, 1.2, Vector::Y);
        let level = Bend::level(0, 1.0, 1.2, Vector::Y);
        let st = |steps| State {
            bend: 0,
            last_step: 0,
            phase: Phase::ClampFront,
            steps,
            hold_j3: 0.0,
            best_s: 0.9,
            since_best: 0,
        };
        let at = |bend| Sensed::straight_at(0.9, vec![bend]);
        assert!(
            settled(&st(0), &at(level), 45),
            "a level bend does not wait"
        );
        assert!(!settled(&st(44), &at(climb), 45));
        assert!(settled(&st(45), &at(climb), 45));
    }

    #[test]
    fn a_rear_v_holding_alone_folded_is_held_where_it_is() {
        let hold = (0.5, 1.0);
        let outer_clamp = 0.9;
        let mut s = Sensed::straight_at(1.0, Vec::new());
        s.joints = [0.0, 0.0, 0.0, 0.7, 1.1, 0.0];
        s.clamped = [false, true];
        s.pressed = [false, false, false, true, true, true];
        assert_eq!(
            rear_hold(&s, outer_clamp, hold),
            (0.7, 1.1),
            "front open, rear folded past its hold angles"
        );
        s.joints[3] = 0.3;
        assert_eq!(
            rear_hold(&s, outer_clamp, hold),
            (0.5, 1.1),
            "never held less closed than its hold angle"
        );
        let mut both = s.clone();
        both.clamped = [true, true];
        both.pressed = [true; 6];
        assert_eq!(
            rear_hold(&both, outer_clamp, hold),
            hold,
            "the front V grips too"
        );
        let mut neither = s;
        neither.clamped = [false, false];
        neither.pressed = [false; 6];
        assert_eq!(rear_hold(&neither, outer_clamp, hold), hold);
    }

    #[test]
    fn j2_and_j4_give_way_only_once_the_nose_is_out_of_a_tight_bend() {
        let bend = |radius: Real, inward| Bend::level(0, 1.0, 1.0 + FRAC_PI_2 * radius, inward);
        let up_80mm = bend(0.08, Vector::Z);
        assert!((up_80mm.radius() - 0.08).abs() < 1e-6);
        let beyond = up_80mm.s_end + 0.05;
        assert!(follows(
            &up_80mm,
            &Sensed::straight_at(beyond, vec![up_80mm])
        ));
        assert!(
            !follows(
                &up_80mm,
                &Sensed::straight_at(up_80mm.s_end - 0.02, vec![up_80mm])
            ),
            "the nose still in the bend"
        );
        let up_90mm = bend(0.09, Vector::Z);
        assert!(
            !follows(&up_90mm, &Sensed::straight_at(beyond, vec![up_90mm])),
            "1D in 90 mm pipe is not tight"
        );
        let left_80mm = bend(0.08, Vector::Y);
        assert!(
            follows(&left_80mm, &Sensed::straight_at(beyond, vec![left_80mm])),
            "a level bend as tight as that too"
        );
    }

    #[test]
    fn a_giving_j2_opens_while_j1_is_at_the_end_of_its_range_and_holds_after() {
        let max = 110f32.to_radians();
        let mut q = [108f32.to_radians(), 0.9, 0.0, -0.1, 0.0, 0.0];
        assert!((give_way_j2(&q, max) - (0.9 - GIVE_WAY_STEP)).abs() < 1e-6);
        q[0] = 100f32.to_radians();
        assert_eq!(
            give_way_j2(&q, max),
            0.9,
            "held where it is once J1 comes off its end"
        );
    }

    #[test]
    fn the_front_counts_as_turned_by_how_far_its_roll_moved_not_where_it_reads() {
        let deg = Real::to_radians;
        let at = |roll: Real| Sensed::straight_rolled_at(1.0, deg(roll), Vec::new());
        assert!(front_turned(Some(deg(-7.0)), &at(107.0)), "seed 27's slip");
        assert!(
            !front_turned(Some(deg(-112.0)), &at(-116.0)),
            "far off from the start, as read past a bend, but not moving"
        );
        assert!(
            !front_turned(Some(deg(175.0)), &at(-175.0)),
            "10 degrees across the wrap"
        );
        assert!(!front_turned(None, &at(107.0)), "no reading at the start");
        let mut unread = at(0.0);
        unread.front_roll_error = None;
        assert!(!front_turned(Some(0.0), &unread));
    }

    #[test]
    fn a_rotation_past_the_end_of_j3s_range_goes_the_other_way_round() {
        let deg = Real::to_radians;
        let past = rotation_target(deg(58.0), deg(-125.0));
        assert!((past - deg(-177.0)).abs() < 1e-4, "{}", past.to_degrees());
        let back = rotation_target(deg(-58.0), deg(125.0));
        assert!((back - deg(177.0)).abs() < 1e-4, "{}", back.to_degrees());
        assert_eq!(
            rotation_target(0.3, 0.2),
            0.3 - 0.2,
            "within range: the short way"
        );
        assert_eq!(rotation_target(0.0, PI), -PI, "the end itself is in range");
    }
}
