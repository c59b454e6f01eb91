//! What the scripted experts read: privileged state of the world, in pipe coordinates.
//!
//! They read the robot's body poses and joint angles, the wheel contact forces, and the pipe
//! network's geometry (where the next bend starts and ends and which way it turns). A learned
//! policy sees none of this directly; it gets the observation vector only.

use pirate_sim::pipe::{PipeNetwork, PlacedSegment, SegmentShape};
use pirate_sim::sensors::readings;
use pirate_sim::world::World;
use rapier3d::math::{Real, Vector};

/// A bend counts as climbing when the z component of its entry tangent is above this (the pipe
/// into it rises at more than 53°): a 45° incline is turned like level pipe, which takes it
/// more often than Clamp Drive does.
pub const CLIMBING_ABOVE: Real = 0.8;

/// Whether `seg` is entered climbing: the pipe into it rises at more than [`CLIMBING_ABOVE`].
pub fn enters_climbing(seg: &PlacedSegment) -> bool {
    (seg.pose.rotation * Vector::X).z > CLIMBING_ABOVE
}

/// A bend of the network, as the experts plan around it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bend {
    /// Index among the network's bends (0 = first).
    pub index: usize,
    /// Arclength where it starts (m).
    pub s_start: Real,
    /// Arclength where it ends (m).
    pub s_end: Real,
    /// Unit vector from the centerline at the bend's entry towards its centre of curvature.
    pub inward: Vector,
    /// Whether the robot enters the bend climbing (out of a vertical section). Such a bend is
    /// taken apex inward by Clamp Drive: the clamped rear pushes the front V round the
    /// corner, which a front V hauling the whole robot up by itself cannot do.
    pub climbing: bool,
}

impl Bend {
    /// A bend that is not climbing, number `index`, from `s_start` to `s_end` (m), turning
    /// towards `inward`.
    pub fn level(index: usize, s_start: Real, s_end: Real, inward: Vector) -> Self {
        Self {
            index,
            s_start,
            s_end,
            inward,
            climbing: false,
        }
    }

    /// Centreline radius (m): every bend is a quarter turn, so its arclength over π/2.
    pub fn radius(&self) -> Real {
        (self.s_end - self.s_start) / std::f32::consts::FRAC_PI_2
    }

    /// A climbing bend (out of a vertical section), otherwise as [`Bend::level`].
    pub fn climb(index: usize, s_start: Real, s_end: Real, inward: Vector) -> Self {
        Self {
            climbing: true,
            ..Self::level(index, s_start, s_end, inward)
        }
    }
}

/// The first of `bends` that does not end behind arclength `s` (m): for M3's `s`, the bend
/// the front is heading into.
fn bend_ahead_of(bends: &[Bend], s: Real) -> Option<&Bend> {
    bends.iter().find(|b| b.s_end > s)
}

/// The bend segments of `network` in travel order.
fn bend_segments(network: &PipeNetwork) -> impl Iterator<Item = &PlacedSegment> {
    network
        .segments()
        .iter()
        .filter(|seg| matches!(seg.shape, SegmentShape::Bend { .. }))
}

/// The bends of `network` in travel order.
pub fn bends(network: &PipeNetwork) -> Vec<Bend> {
    bend_segments(network)
        .enumerate()
        .map(|(index, seg)| Bend {
            index,
            s_start: seg.s_start,
            s_end: seg.s_end(),
            inward: seg.pose.rotation * Vector::Z,
            climbing: enters_climbing(seg),
        })
        .collect()
}

/// The robot's state in pipe coordinates.
#[derive(Clone, Debug, PartialEq)]
pub struct Sensed {
    /// Centerline arclength of each module M1..M6 (m).
    pub module_s: [Real; 6],
    /// Arclength of the nose wheel w1 (m).
    pub nose_s: Real,
    /// Arclength of the tail wheel w6 (m).
    pub tail_s: Real,
    /// Joint angles J1..J6 (rad).
    pub joints: [Real; 6],
    /// Joint speeds J1..J6 (rad/s).
    pub speeds: [Real; 6],
    /// Whether the front and the rear V press all their wheels on the wall.
    pub clamped: [bool; 2],
    /// Whether each wheel w1..w6 presses on the wall.
    pub pressed: [bool; 6],
    /// The straight-pipe clamp angles (outer, inner) of the network's diameter (rad).
    pub clamp_angles: (Real, Real),
    /// The bends of the network.
    pub bends: Vec<Bend>,
    /// Roll of the front half's bending plane away from `bend`'s plane with the apex on the
    /// side the turn needs (rad, signed about the pipe axis), for the bend the front is
    /// heading into.
    pub front_roll_error: Option<Real>,
}

/// Reads the world.
pub fn sense(world: &World) -> Sensed {
    let net = &world.network;
    let handles = &world.robot.handles;
    let s_of = |h| net.project(world.pose(h).translation).s;
    let module_s = std::array::from_fn(|i| s_of(handles.modules[i]));
    let nose_s = s_of(handles.wheels[0]);
    let tail_s = s_of(handles.wheels[5]);
    let joints = readings::joint_positions(world);
    let speeds = readings::joint_speeds(world);
    let forces = readings::wheel_normal_forces(world);
    let clamped = readings::clamp_state(&forces);
    let pressed = forces.map(|f| f > readings::CONTACT_THRESHOLD_N);
    let bends = bends(net);
    let clamp_angles = clamp_angles(world);
    let front_roll_error = bend_ahead_of(&bends, module_s[2]).map(|b| roll_error(world, b));
    Sensed {
        module_s,
        nose_s,
        tail_s,
        joints,
        speeds,
        clamped,
        pressed,
        clamp_angles,
        bends,
        front_roll_error,
    }
}

/// Clamp angles assumed where the robot's geometry cannot clamp the pipe at all (rad).
pub const FALLBACK_CLAMP: (Real, Real) = (0.9, 0.5);

/// The straight-pipe clamp angles (outer, inner) of `world`'s pipe diameter (rad).
pub fn clamp_angles(world: &World) -> (Real, Real) {
    world
        .robot
        .params
        .clamp_angles(world.network.diameter)
        .unwrap_or(FALLBACK_CLAMP)
}

/// Signed angle (about M3's long axis) that turns the front half's apex direction (M3's z)
/// onto the side of `bend` the turn needs it on: outward, or inward for a climbing bend.
/// M3 is before the bend here, so the side is the entry's inward direction across M3's axis.
pub fn roll_error(world: &World, bend: &Bend) -> Real {
    let (t, z) = long_axis_and_apex(world, 2);
    let apex = apex_side(bend, -bend.inward);
    signed_angle(t, z, (apex - t * apex.dot(t)).normalize_or(z))
}

/// Signed angle (about M4's long axis) that turns the rear half's apex direction (M4's z)
/// into the plane of `bend` and onto the side the front half's is turned to for it: Exit
/// Turn's rear V then bends in the plane of the bend it leaves. M4 lies across the bend, up
/// to its end, where the entry's inward direction runs along M4's axis; so the side is the
/// one across M4's axis in the bend's plane.
pub fn rear_roll_error(world: &World, bend: &Bend) -> Real {
    let (t, z) = long_axis_and_apex(world, 3);
    let Some(seg) = bend_segments(&world.network).nth(bend.index) else {
        return 0.0;
    };
    // A bend's local y is its plane's normal; y × t points to the outside across t.
    let outward = (seg.pose.rotation * Vector::Y).cross(t);
    signed_angle(t, z, apex_side(bend, outward).normalize_or(z))
}

/// Module `module`'s long axis (its x, forward) and apex direction (its z), in the world.
fn long_axis_and_apex(world: &World, module: usize) -> (Vector, Vector) {
    let rotation = world.pose(world.robot.handles.modules[module]).rotation;
    (rotation * Vector::X, rotation * Vector::Z)
}

/// Where the turn wants a half's apex for `bend`, given the bend's `outward` direction: on
/// the outside, or on the inside for a climbing bend (taken apex inward by Clamp Drive).
fn apex_side(bend: &Bend, outward: Vector) -> Vector {
    if bend.climbing {
        -outward
    } else {
        outward
    }
}

/// The angle about unit `axis` from `from` to `to` (both across the axis), in (−π, π].
fn signed_angle(axis: Vector, from: Vector, to: Vector) -> Real {
    from.cross(to).dot(axis).atan2(from.dot(to))
}

/// A joint turning slower than this (rad/s) has stopped: stalled on the wall or at its target.
pub const STOPPED_BELOW: Real = 0.05;
/// How far short of its clamp angle (rad) a V's outer joint may stop and the V still grip.
pub const GRIP_TOLERANCE: Real = 0.15;
/// How far (rad) the rear V's joints may be from their straight-pipe clamp angles for a V
/// whose middle wheel hangs free to count as set: a V folded much further presses its outer
/// and apex wheels on the wall at an angle and does not hold the robot in vertical pipe.
pub const SHAPE_TOLERANCE: Real = 0.3;

impl Sensed {
    /// Whether the front (`v` = 0) or rear (1) V grips the wall: all three wheels press, or its
    /// outer and apex wheels press and its outer joint (J1 or J5) has stopped closing or is
    /// within [`GRIP_TOLERANCE`] of `outer_clamp`, the outer clamp angle of the pipe (the middle
    /// wheel of a gripping V hangs free in vertical pipe, or when J3 has turned the two Vs'
    /// planes apart).
    pub fn grips(&self, v: usize, outer_clamp: Real) -> bool {
        let (outer_wheel, apex_wheel, joint) = if v == 0 { (0, 1, 0) } else { (5, 4, 4) };
        let closed = self.joints[joint].abs() > outer_clamp - GRIP_TOLERANCE
            || self.speeds[joint].abs() < STOPPED_BELOW;
        self.clamped[v] || (self.pressed[outer_wheel] && self.pressed[apex_wheel] && closed)
    }

    /// Whether the rear V holds the robot for the next skill: all three of its wheels press,
    /// or (its middle wheel hanging free, as in vertical pipe) its outer and apex wheels (w6,
    /// w5) press with J4, J5 bent to the same side within [`SHAPE_TOLERANCE`] of the pipe's
    /// clamp angles.
    pub fn rear_set(&self) -> bool {
        let (outer, inner) = self.clamp_angles;
        let (q4, q5) = (self.joints[3], self.joints[4]);
        let near = |q: Real, want: Real| (q.abs() - want).abs() < SHAPE_TOLERANCE;
        let shaped = q4 * q5 > 0.0 && near(q5, outer) && near(q4, inner);
        self.clamped[1] || (self.pressed[4] && self.pressed[5] && shaped)
    }

    /// Whether the robot holds on to the wall: either V grips ([`Sensed::grips`] at the pipe's
    /// clamp angles) or the rear V is set ([`Sensed::rear_set`]). A V in a bend or in vertical
    /// pipe often grips with its middle wheel free, so `clamped` (all three wheels) is too
    /// strict a test of whether a skill passes on a robot that holds.
    pub fn holds(&self) -> bool {
        let outer = self.clamp_angles.0;
        self.grips(0, outer) || self.grips(1, outer) || self.rear_set()
    }

    /// The robot lying straight along the centerline of a network with `bends`, its nose at
    /// arclength `nose` (m), both Vs clamped at [`FALLBACK_CLAMP`] and every wheel pressing:
    /// a reference state for checking rules and judges without a simulation.
    pub fn straight_at(nose: Real, bends: Vec<Bend>) -> Self {
        let (outer, inner) = FALLBACK_CLAMP;
        Self {
            module_s: std::array::from_fn(|i| nose - 0.04 - 0.094 * i as Real),
            nose_s: nose,
            tail_s: nose - 0.55,
            joints: [outer, inner, 0.0, inner, outer, 0.0],
            speeds: [0.0; 6],
            clamped: [true; 2],
            pressed: [true; 6],
            clamp_angles: FALLBACK_CLAMP,
            bends,
            front_roll_error: Some(0.0),
        }
    }

    /// [`Sensed::straight_at`] with the front's roll error for the bend ahead at `roll` (rad).
    pub fn straight_rolled_at(nose: Real, roll: Real, bends: Vec<Bend>) -> Self {
        Self {
            front_roll_error: Some(roll),
            ..Self::straight_at(nose, bends)
        }
    }

    /// The bend the front is heading into, the one [`Sensed::front_roll_error`] is for.
    pub fn bend_ahead_of_front(&self) -> Option<&Bend> {
        bend_ahead_of(&self.bends, self.module_s[2])
    }

    /// The first bend the tail has not yet cleared by `margin` metres.
    pub fn bend_ahead_of_tail(&self, margin: Real) -> Option<Bend> {
        self.bends
            .iter()
            .find(|b| b.s_end + margin > self.tail_s)
            .copied()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pirate_sim::env::{Env, EnvConfig};
    use pirate_sim::scenario::Scenario;

    /// A 2D left bend in 100 mm pipe with the robot laid along the centreline, rolled by
    /// `roll_deg`, its front module `offset_m` past the bend's start (m).
    fn laid(offset_m: Real, roll_deg: Real) -> Env {
        let text = format!(
            "name = \"laid\"\ndescription = \"a bend\"\ndiameter_mm = 100\n\
             [[segments]]\ntype = \"straight\"\nlength = 1.0\n\
             [[segments]]\ntype = \"bend\"\nradius_d = 2\ndirection = \"left\"\n\
             [[segments]]\ntype = \"straight\"\nlength = 1.0\n\
             [start]\nbend = 0\noffset_m = {offset_m}\nroll_deg = {roll_deg}\n"
        );
        let scenario = Scenario::from_toml_str("laid", &text).unwrap();
        let mut env = Env::new(scenario, EnvConfig::default()).unwrap();
        env.reset(0);
        env
    }

    #[test]
    fn the_rear_roll_error_finds_the_bends_plane_wherever_m4_lies_along_it() {
        let deg = Real::to_degrees;
        let turned = |a: Real, b: Real| (a - b + 540.0).rem_euclid(360.0) - 180.0;
        for roll_deg in [0.0, 90.0, -60.0] {
            let before = laid(0.0, roll_deg);
            let w = before.world().unwrap();
            let bend = bends(&w.network)[0];
            let (front, rear) = (deg(roll_error(w, &bend)), deg(rear_roll_error(w, &bend)));
            assert!(
                turned(front, rear).abs() < 2.0,
                "straight before the bend the halves agree: {front} {rear} (roll {roll_deg})"
            );
            // Laid along the bend with M4 at its end, the robot bends in the bend's plane.
            let end = laid(bend.s_end - bend.s_start + 0.27, roll_deg);
            let at_end = rear_roll_error(end.world().unwrap(), &bend);
            assert!(
                at_end.sin().abs() < 0.1,
                "M4 at the bend's end is in its plane, not {} degrees off (roll {roll_deg})",
                deg(at_end)
            );
            // All of the robot in the straight after the bend, at the roll it was placed at:
            // a planar bend carries the roll over, and M4's axis now runs along the entry's
            // inward direction (across which the front's measure has nothing to project).
            let after = laid(bend.s_end - bend.s_start + 0.6, roll_deg);
            let past = deg(rear_roll_error(after.world().unwrap(), &bend));
            assert!(
                turned(past, rear).abs() < 3.0,
                "placed at roll {roll_deg}: {rear} before the bend, {past} after it"
            );
        }
    }
}
