//! Scripted Exit Turn: line the rear V up with the front, clamp it, open the front, push.
//!
//! Phases, for the bend the front V has just cleared:
//! 1. *open rear* — the front V holds (position mode past its clamp angles), J5 opens in
//!    velocity mode, J4 goes straight;
//! 2. *align rear* — J3 goes back to zero, so the rear V's plane is the front's (the bend's);
//! 3. *clamp rear* — J5 closes, J4 at [`super::EXIT_J4`];
//! 4. *open front* — J1 and J2 go straight;
//! 5. *drive* — w4..w6 forward, the clamped rear V pushes itself through the bend; once the
//!    tail wheel has left the bend the rear V takes its straight-pipe clamp shape.
//!
//! A rear V that does not grip within a time limit is opened and clamped again; a push that
//! stops making progress re-clamps the rear V and pushes again. A rear V already in line
//! skips phases 1 and 2. Re-activated for the same bend, it goes on
//! where it stopped; after another skill ran in between, it starts over.

use super::sensing::{sense, Sensed};
use super::{
    clamp_speed, open_speed, world, Joints, TurnState, ALIGNED_BELOW, ALIGN_ABOVE, CLAMP_SPEED,
    CLAMP_TIMEOUT, PHASE_TIMEOUT, STRAIGHT,
};
use crate::policy::{Command, Context, Policy, PolicyError};
use crate::skill::Skill;
use rapier3d::math::Real;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    OpenRear,
    AlignRear,
    ClampRear,
    OpenFront,
    Drive,
}

/// The scripted Exit Turn skill.
#[derive(Clone, Debug, Default)]
pub struct ExitTurn {
    state: Option<State>,
}

type State = TurnState<Phase>;

/// The phase after this step's, if it changes; `outer_clamp` is J5's clamp angle in this pipe.
fn next_phase(st: &State, outer_clamp: Real, s: &Sensed) -> Option<Phase> {
    let q = &s.joints;
    let timed_out = st.steps >= PHASE_TIMEOUT;
    match st.phase {
        Phase::OpenRear if (q[3].abs() < STRAIGHT && q[4].abs() < STRAIGHT) || timed_out => {
            Some(Phase::AlignRear)
        }
        Phase::AlignRear if q[2].abs() < ALIGNED_BELOW || timed_out => Some(Phase::ClampRear),
        Phase::ClampRear
            if (s.grips(1, outer_clamp) && st.steps >= 6)
                || (timed_out && s.pressed[5] && s.pressed[4]) =>
        {
            Some(Phase::OpenFront)
        }
        // The rear V did not grip: open it and clamp again.
        Phase::ClampRear if st.steps >= CLAMP_TIMEOUT => Some(Phase::OpenRear),
        Phase::OpenFront if (q[0].abs() < STRAIGHT && q[1].abs() < STRAIGHT) || timed_out => {
            Some(Phase::Drive)
        }
        _ => None,
    }
}

/// Whether the tail wheel has left bend `index`: the rear V is in straight pipe again and
/// takes its straight clamp shape, which lines the middle modules up with the pipe for the
/// Clamp Drive that follows.
fn rear_clear_of(s: &Sensed, index: usize) -> bool {
    s.bends.get(index).is_some_and(|b| s.tail_s > b.s_end)
}

impl Policy for ExitTurn {
    fn reset(&mut self, _seed: u64) {
        self.state = None;
    }

    fn activity(&self) -> Option<String> {
        self.state.as_ref().map(|st| super::phase_name(&st.phase))
    }

    fn act(&mut self, ctx: &Context) -> Result<Command, PolicyError> {
        let w = world(ctx)?;
        let j = Joints::new(w);
        let s = sense(w);
        let (mut st, _) = State::resume(self.state, ctx, &s, || {
            if s.joints[2].abs() > ALIGN_ABOVE {
                Phase::OpenRear
            } else {
                Phase::ClampRear
            }
        });
        // Only the first phase holds J3, so the hold taken at each phase change is the start's.
        let stuck = st.stuck(&s, st.phase == Phase::Drive);
        // A stuck push re-clamps the rear V and pushes again.
        let next = if stuck {
            Some(Phase::ClampRear)
        } else {
            next_phase(&st, j.clamp().0, &s)
        };
        st.advance(ctx, &s, next);
        let (outer_hold, inner_hold) = j.hold();
        let q = &s.joints;
        let mut a = [0.0; 12];
        if matches!(st.phase, Phase::OpenFront | Phase::Drive) {
            a[6] = j.bend(0.0);
            a[7] = j.bend(0.0);
        } else {
            a[6] = j.bend(outer_hold);
            a[7] = j.bend(inner_hold);
        }
        a[8] = match st.phase {
            Phase::OpenRear => j.rotation(st.hold_j3),
            _ => j.rotation(0.0),
        };
        if matches!(st.phase, Phase::OpenRear | Phase::AlignRear) {
            a[9] = j.bend(0.0);
            a[10] = open_speed(q[4]);
        } else if rear_clear_of(&s, st.bend) {
            a[9] = j.bend(inner_hold);
            a[10] = clamp_speed(q[4], outer_hold);
        } else {
            a[9] = j.bend(j.exit_j4());
            a[10] = CLAMP_SPEED;
        }
        a[11] = j.camera(0.0);
        if st.phase == Phase::Drive {
            a[3..6].fill(1.0);
        }
        self.state = Some(st);
        Ok(Command::of_skill(Skill::ExitTurn, &a))
    }

    fn done(&self, ctx: &Context) -> bool {
        super::rule_moves_on(ctx, Skill::ExitTurn)
    }
}
