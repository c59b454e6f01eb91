//! Scripted experts: a deterministic controller for each skill and a rule-based master,
//! together the agent `scripted`.
//!
//! They read privileged state (see [`sensing`]): body poses, joint angles, wheel contact
//! forces and the network's bends. The turn is the one the paper describes: Enter Turn
//! aligns the front V's bending plane with the bend (apex wheels on the outside), clamps the
//! front V and pulls the opened rear half into the bend with w1..w3; Exit Turn lines the rear
//! V up with the front (J3 back to zero), clamps it and pushes it through with w4..w6, the
//! front V opened; Clamp Drive clamps both Vs and drives.

pub mod clamp_drive;
pub mod enter_turn;
pub mod exit_turn;
pub mod master;
pub mod sensing;

pub use clamp_drive::ClampDrive;
pub use enter_turn::EnterTurn;
pub use exit_turn::ExitTurn;
pub use master::ScriptedMaster;

use crate::executor::Hierarchical;
use crate::handoff;
use crate::policy::{Context, Policy, PolicyError};
use crate::skill::Skill;
use pirate_sim::robot::actuators::position_action;
use pirate_sim::robot::RobotParams;
use pirate_sim::world::World;
use rapier3d::math::Real;
use sensing::Sensed;

/// Speed (action units) at which a V closes to clamp; stalled on the wall it pushes.
pub const CLAMP_SPEED: Real = 0.3;
/// How far past its clamp angles a V is held in position mode, so it presses (rad).
pub const HOLD_MARGIN: Real = 0.08;
/// How much further than its straight-pipe clamp angle J4 closes while the rear V clamps and
/// drives through a bend (rad), so the tail wheel reaches the inner wall of a sharp bend (in
/// 100 mm pipe: 0.785 rad).
pub const EXIT_J4_EXTRA: Real = 0.24;
/// Pipe diameter (m) above which J4 closes further still while the rear V drives through a
/// bend: in wider pipe the rear V pushes up a sharp bend only if its tail wheel reaches
/// the wall, which takes a more folded V (measured on development seeds of
/// `dynamic-diameters`: at 115 mm an extra 0.24 rad leaves it stuck, 0.6 takes it through).
pub const EXIT_J4_FROM_D: Real = 0.1;
/// How much further J4 closes per metre of diameter above [`EXIT_J4_FROM_D`] (rad/m).
pub const EXIT_J4_PER_M: Real = 24.0;
/// The most J4 closes past its clamp angle in a bend (rad).
pub const EXIT_J4_MAX_EXTRA: Real = 0.6;

/// Centreline radius (m) below which a bend is tight: the front V pulls the middle modules
/// round it only with J2 and J4 giving way (see `enter_turn`). A 1D bend in pipe of 80–85 mm
/// needs it, one of 90 mm or more does not (static 1D up bends, measured).
pub const TIGHT_RADIUS_M: Real = 0.0875;

/// Roll or J3 error above which a half is turned into line first (rad, ~4°).
const ALIGN_ABOVE: Real = 0.07;
/// Roll or J3 error at which a half counts as in line (rad, ~2°).
const ALIGNED_BELOW: Real = 0.035;
/// Joint angle below which a joint counts as straight (rad).
const STRAIGHT: Real = 0.08;
/// Steps after which a turn phase that only moves joints moves on even if its condition has
/// not been seen.
const PHASE_TIMEOUT: u32 = 40;
/// Steps a clamping phase waits for its V to grip before it opens it and tries again: a V
/// closes from straight to its clamp angles in under 3 s at [`CLAMP_SPEED`].
const CLAMP_TIMEOUT: u32 = 80;
/// A driving phase that has not moved the robot on by [`STUCK_PROGRESS_M`] in this many steps
/// is stuck: the turn re-clamps and tries again.
const STUCK_STEPS: u32 = 60;
/// Progress (m) that counts as moving on, for [`STUCK_STEPS`].
const STUCK_PROGRESS_M: Real = 0.01;

/// Index of the bend a turn is working on (the rules' focus), so a re-activated turn skill
/// can tell whether it is still on the same bend.
fn turn_bend(s: &Sensed) -> usize {
    handoff::focus(s).map_or(usize::MAX, |b| b.index)
}

/// Whether a turn skill last acted on the step just before this one: it then goes on with
/// its phases, otherwise (another skill ran in between) it starts over.
fn continues(ctx: &Context, last_step: u32) -> bool {
    ctx.env.info().steps == last_step.wrapping_add(1)
}

/// A turn skill's progress through its phases `P` for one bend, kept between its steps.
#[derive(Clone, Copy, Debug)]
struct TurnState<P> {
    /// Index of the bend being turned.
    bend: usize,
    /// The env step the skill last acted on.
    last_step: u32,
    /// The current phase.
    phase: P,
    /// Steps spent in the current phase.
    steps: u32,
    /// J3 when the current phase began, held while a half opens.
    hold_j3: Real,
    /// The furthest nose arclength of the current driving phase (m).
    best_s: Real,
    /// Steps since the nose last gained on `best_s`.
    since_best: u32,
}

impl<P: Copy> TurnState<P> {
    /// The state this step goes on from: `kept`, if the skill acted on the step before and
    /// the rules' focus has not moved on to a later bend (a focus that falls back to the
    /// bend before, as the robot slips a few millimetres across the threshold between two
    /// close bends, does not restart the turn); otherwise a fresh one in phase `first` (then
    /// `true`).
    fn resume(
        kept: Option<Self>,
        ctx: &Context,
        s: &Sensed,
        first: impl FnOnce() -> P,
    ) -> (Self, bool) {
        let bend = turn_bend(s);
        match kept {
            Some(st) if bend <= st.bend && continues(ctx, st.last_step) => (st, false),
            _ => (
                Self {
                    bend,
                    last_step: 0,
                    phase: first(),
                    steps: 0,
                    hold_j3: s.joints[2],
                    best_s: s.nose_s,
                    since_best: 0,
                },
                true,
            ),
        }
    }

    /// Whether a driving phase is stuck: the nose has not gained [`STUCK_PROGRESS_M`] on its
    /// furthest point for [`STUCK_STEPS`] steps. Counts only while `driving`.
    fn stuck(&mut self, s: &Sensed, driving: bool) -> bool {
        if !driving || s.nose_s > self.best_s + STUCK_PROGRESS_M {
            self.best_s = s.nose_s;
            self.since_best = 0;
            return false;
        }
        self.since_best += 1;
        self.since_best >= STUCK_STEPS
    }

    /// Records this step and moves to phase `next`, if any (its step count restarts and J3 is
    /// held where it is); returns whether the phase changed.
    fn advance(&mut self, ctx: &Context, s: &Sensed, next: Option<P>) -> bool {
        self.last_step = ctx.env.info().steps;
        let changed = next.is_some();
        if let Some(p) = next {
            self.phase = p;
            self.steps = 0;
            self.hold_j3 = s.joints[2];
            self.best_s = s.nose_s;
            self.since_best = 0;
        }
        self.steps += 1;
        changed
    }
}

/// A scripted skill's end condition: the rules of [`handoff`] (with hysteresis) call for
/// another skill.
fn rule_moves_on(ctx: &Context, skill: Skill) -> bool {
    ctx.env
        .world()
        .is_some_and(|w| handoff::rule_after(&sensing::sense(w), Some(skill)) != skill)
}

/// The agent `scripted`: the rule-based master over the three scripted skills.
pub fn agent() -> Hierarchical {
    Hierarchical::new(Box::new(ScriptedMaster::default()), Skill::ALL.map(skill))
}

/// A fresh scripted expert for `skill`.
pub fn skill(skill: Skill) -> Box<dyn Policy> {
    match skill {
        Skill::ClampDrive => Box::new(ClampDrive::default()),
        Skill::EnterTurn => Box::new(EnterTurn::default()),
        Skill::ExitTurn => Box::new(ExitTurn::default()),
    }
}

/// The world behind a context, or an error if the episode has not started.
fn world<'a>(ctx: &Context<'a>) -> Result<&'a World, PolicyError> {
    ctx.env
        .world()
        .ok_or_else(|| PolicyError::Other("scripted expert: no episode running".into()))
}

/// Position-mode action values for the robot's joints.
struct Joints<'a> {
    p: &'a RobotParams,
    diameter: Real,
    clamp: (Real, Real),
}

impl<'a> Joints<'a> {
    fn new(world: &'a World) -> Self {
        Self {
            p: &world.robot.params,
            diameter: world.network.diameter,
            clamp: sensing::clamp_angles(world),
        }
    }

    /// Action for a bending joint at `q` rad.
    fn bend(&self, q: Real) -> Real {
        position_action(&self.p.bending, q)
    }

    /// The end of a bending joint's range (rad; the range is symmetric).
    fn bending_max(&self) -> Real {
        self.p.bending.max_pos
    }

    /// Action for J3 at `q` rad.
    fn rotation(&self, q: Real) -> Real {
        position_action(&self.p.rotation, q)
    }

    /// Action for the camera joint at `q` rad.
    fn camera(&self, q: Real) -> Real {
        position_action(&self.p.camera, q)
    }

    /// Straight-pipe clamp angles (outer, inner) plus the hold margin.
    fn hold(&self) -> (Real, Real) {
        let (outer, inner) = self.clamp();
        (outer + HOLD_MARGIN, inner + HOLD_MARGIN)
    }

    /// Straight-pipe clamp angles (outer, inner) of this pipe's diameter.
    fn clamp(&self) -> (Real, Real) {
        self.clamp
    }

    /// Control steps of `control_dt` (s) a V takes to close from straight to `angle` (rad)
    /// at [`CLAMP_SPEED`] (a velocity-mode action is a share of the joint's top speed).
    fn closing_steps(&self, angle: Real, control_dt: Real) -> u32 {
        (angle / (CLAMP_SPEED * self.p.bending.max_speed * control_dt)).ceil() as u32
    }

    /// J4 while the rear V clamps and drives through a bend: [`EXIT_J4_EXTRA`] past its
    /// straight clamp angle, more in pipe wider than [`EXIT_J4_FROM_D`].
    fn exit_j4(&self) -> Real {
        let wider = (self.diameter - EXIT_J4_FROM_D).max(0.0);
        self.clamp().1 + (EXIT_J4_EXTRA + EXIT_J4_PER_M * wider).min(EXIT_J4_MAX_EXTRA)
    }
}

/// Velocity-mode action (per radian of error) with which a joint seeks a target angle.
const SEEK_GAIN: Real = 3.0;

/// Velocity-mode action that drives a joint at `q` back to zero.
fn open_speed(q: Real) -> Real {
    seek_speed(q, 0.0, 1.0)
}

/// Velocity-mode action that closes a joint at `q` towards `target` (a clamp angle plus the
/// hold margin) at up to [`CLAMP_SPEED`], and opens it if it is past the target: a joint
/// stalled on the wall short of its target keeps pressing, an over-closed V (the chain
/// folded around a tilted middle) straightens out.
fn clamp_speed(q: Real, target: Real) -> Real {
    seek_speed(q, target, CLAMP_SPEED)
}

/// Velocity-mode action proportional to the error towards `target`, at most `max`.
fn seek_speed(q: Real, target: Real, max: Real) -> Real {
    (SEEK_GAIN * (target - q)).clamp(-max, max)
}

/// A phase's name in snake case (`ClampFront` → `clamp_front`), for failure reports.
fn phase_name<P: std::fmt::Debug>(phase: &P) -> String {
    let mut out = String::new();
    for (i, c) in format!("{phase:?}").chars().enumerate() {
        if c.is_uppercase() && i > 0 {
            out.push('_');
        }
        out.extend(c.to_lowercase());
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A robot at rest with its nose at `nose` (m), every wheel pressing, Vs at `joints`.
    fn sensed(nose: Real, joints: [Real; 6], speeds: [Real; 6]) -> Sensed {
        Sensed {
            module_s: [nose; 6],
            nose_s: nose,
            tail_s: nose - 0.55,
            joints,
            speeds,
            clamped: [false; 2],
            pressed: [true, true, false, false, true, true],
            clamp_angles: sensing::FALLBACK_CLAMP,
            bends: Vec::new(),
            front_roll_error: None,
        }
    }

    fn state(nose: Real) -> TurnState<u8> {
        TurnState {
            bend: 0,
            last_step: 0,
            phase: 0,
            steps: 0,
            hold_j3: 0.0,
            best_s: nose,
            since_best: 0,
        }
    }

    #[test]
    fn a_drive_that_stops_gaining_is_stuck_and_one_that_moves_is_not() {
        let mut st = state(1.0);
        let still = sensed(1.0, [0.0; 6], [0.0; 6]);
        assert!((0..STUCK_STEPS - 1).all(|_| !st.stuck(&still, true)));
        assert!(
            st.stuck(&still, true),
            "no progress for {STUCK_STEPS} steps"
        );
        let mut st = state(1.0);
        for k in 0..3 * STUCK_STEPS {
            let moving = sensed(1.0 + 0.002 * k as Real, [0.0; 6], [0.0; 6]);
            assert!(
                !st.stuck(&moving, true),
                "2 mm per step is progress (step {k})"
            );
        }
        let mut st = state(1.0);
        assert!(
            (0..3 * STUCK_STEPS).all(|_| !st.stuck(&still, false)),
            "only driving counts"
        );
    }

    #[test]
    fn a_v_grips_with_outer_and_apex_wheels_once_its_outer_joint_stops_or_closes() {
        let outer_clamp = 1.0;
        let closing = sensed(1.0, [0.5, 0.5, 0.0, 0.5, 0.5, 0.0], [0.4; 6]);
        assert!(!closing.grips(0, outer_clamp) && !closing.grips(1, outer_clamp));
        let stopped = sensed(1.0, [0.5, 0.5, 0.0, 0.5, 0.5, 0.0], [0.0; 6]);
        assert!(stopped.grips(0, outer_clamp) && stopped.grips(1, outer_clamp));
        let closed = sensed(1.0, [0.9, 0.5, 0.0, 0.5, 0.9, 0.0], [0.4; 6]);
        assert!(closed.grips(0, outer_clamp) && closed.grips(1, outer_clamp));
        let mut lifted = stopped.clone();
        lifted.pressed[0] = false;
        lifted.pressed[4] = false;
        assert!(!lifted.grips(0, outer_clamp) && !lifted.grips(1, outer_clamp));
    }
}
