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
use crate::policy::{Context, Policy, PolicyError};
use crate::skill::Skill;
use pirate_sim::robot::actuators::position_action;
use pirate_sim::robot::RobotParams;
use pirate_sim::world::World;
use rapier3d::math::Real;
use sensing::{Bend, Sensed};

/// Speed (action units) at which a V closes to clamp; stalled on the wall it pushes.
pub const CLAMP_SPEED: Real = 0.3;
/// How far past its clamp angles a V is held in position mode, so it presses (rad).
pub const HOLD_MARGIN: Real = 0.08;
/// Enter Turn starts when the nose wheel is this close to the bend (m).
pub const ENTER_BEFORE_M: Real = 0.05;
/// Exit Turn starts when M3 is this far past the bend's end (m).
pub const FRONT_CLEAR_M: Real = 0.05;
/// The turn is over when the tail wheel is this far past the bend's end (m).
pub const TAIL_CLEAR_M: Real = 0.08;
/// J4 while the rear V clamps and drives through a bend (rad): wider than the straight-pipe
/// clamp angle so the tail wheel reaches the inner wall of a sharp bend.
pub const EXIT_J4: Real = 0.785;

/// Roll or J3 error above which a half is turned into line first (rad, ~4°).
const ALIGN_ABOVE: Real = 0.07;
/// Roll or J3 error at which a half counts as in line (rad, ~2°).
const ALIGNED_BELOW: Real = 0.035;
/// Joint angle below which a joint counts as straight (rad).
const STRAIGHT: Real = 0.08;
/// Steps after which a turn phase moves on even if its condition has not been seen.
const PHASE_TIMEOUT: u32 = 40;

/// Slack (m) by which the robot may slip back across a rule's threshold before the running
/// skill gives way: without it a few millimetres of slip while a V re-clamps flip the
/// master between neighbouring skills.
const RULE_SLACK: Real = 0.05;

/// Roll error above which the front is turned apex inward before a climbing bend (rad,
/// ~20°); Clamp Drive takes the bend with less.
const ALIGN_CLIMB_ABOVE: Real = 0.35;

/// Whether an Enter Turn lining up for a climbing bend is done: both halves in line (J3
/// near zero), both Vs pressing their outer and apex wheels on the wall again (in vertical
/// pipe the middle wheels often hang free), the apex within [`ALIGN_CLIMB_ABOVE`] of inward.
fn climb_aligned(s: &Sensed) -> bool {
    let p = &s.pressed;
    p[0] && p[1]
        && p[4]
        && p[5]
        && s.joints[2].abs() < ALIGN_CLIMB_ABOVE
        && s.front_roll_error
            .is_some_and(|e| e.abs() < ALIGN_CLIMB_ABOVE)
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
}

const THRESHOLDS: Thresholds = Thresholds {
    enter_before: ENTER_BEFORE_M,
    front_clear: FRONT_CLEAR_M,
    tail_clear: TAIL_CLEAR_M,
    focus_before: ENTER_BEFORE_M,
    aligning: false,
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
            Skill::ExitTurn => t.front_clear -= RULE_SLACK,
        }
        t
    }

    /// The skill these thresholds call for.
    /// The bend the rules work on: the first one the tail has not cleared, or the next one
    /// when bends follow closer than the robot is long and the front, through the first,
    /// is already at the next (the turn into it then pulls the rear through both).
    fn focus(&self, s: &Sensed) -> Option<Bend> {
        let b = s.bend_ahead_of_tail(self.tail_clear)?;
        let next = s.bends.get(b.index + 1).copied();
        Some(match next {
            Some(n)
                if s.module_s[2] > b.s_end + self.front_clear
                    && s.nose_s >= n.s_start - self.focus_before =>
            {
                n
            }
            _ => b,
        })
    }

    fn rule(&self, s: &Sensed) -> Skill {
        let Some(b) = self.focus(s) else {
            return Skill::ClampDrive;
        };
        if b.climbing {
            let near = s.nose_s >= b.s_start - self.enter_before && s.nose_s < b.s_start;
            let align = if self.aligning {
                !climb_aligned(s)
            } else {
                s.front_roll_error
                    .is_some_and(|e| e.abs() > ALIGN_CLIMB_ABOVE)
            };
            return if near && align {
                Skill::EnterTurn
            } else {
                Skill::ClampDrive
            };
        }
        if s.module_s[2] > b.s_end + self.front_clear {
            Skill::ExitTurn
        } else if s.nose_s >= b.s_start - self.enter_before {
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

/// The rules with hysteresis: `running` goes on while the loosened rules still call for it.
pub fn rule_after(s: &Sensed, running: Option<Skill>) -> Skill {
    match running {
        Some(skill) if Thresholds::favouring(skill).rule(s) == skill => skill,
        _ => rule(s),
    }
}

/// Index of the bend a turn is working on (the rules' focus), so a re-activated turn skill
/// can tell whether it is still on the same bend.
fn turn_bend(s: &Sensed) -> usize {
    THRESHOLDS.focus(s).map_or(usize::MAX, |b| b.index)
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
}

impl<P: Copy> TurnState<P> {
    /// The state this step goes on from: `kept`, if it is for the same bend and the skill
    /// acted on the step before; otherwise a fresh one in phase `first` (then `true`).
    fn resume(
        kept: Option<Self>,
        ctx: &Context,
        s: &Sensed,
        first: impl FnOnce() -> P,
    ) -> (Self, bool) {
        let bend = turn_bend(s);
        match kept {
            Some(st) if st.bend == bend && continues(ctx, st.last_step) => (st, false),
            _ => (
                Self {
                    bend,
                    last_step: 0,
                    phase: first(),
                    steps: 0,
                    hold_j3: s.joints[2],
                },
                true,
            ),
        }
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
        }
        self.steps += 1;
        changed
    }
}

/// A scripted skill's end condition: the rules (with hysteresis) call for another skill.
fn rule_moves_on(ctx: &Context, skill: Skill) -> bool {
    ctx.env
        .world()
        .is_some_and(|w| rule_after(&sensing::sense(w), Some(skill)) != skill)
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
}

impl<'a> Joints<'a> {
    fn new(world: &'a World) -> Self {
        Self {
            p: &world.robot.params,
            diameter: world.network.diameter,
        }
    }

    /// Action for a bending joint at `q` rad.
    fn bend(&self, q: Real) -> Real {
        position_action(&self.p.bending, q)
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
        let (outer, inner) = self.p.clamp_angles(self.diameter).unwrap_or((0.9, 0.5));
        (outer + HOLD_MARGIN, inner + HOLD_MARGIN)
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
