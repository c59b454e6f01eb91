//! Pipe segments: the building blocks of a network and their centerline geometry.

use rapier3d::math::{Pose, Real, Rotation, Vector};
use serde::{Deserialize, Serialize};
use std::f32::consts::FRAC_PI_2;

/// One piece of a pipe network, as written in scenario files.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum SegmentSpec {
    /// A straight pipe of `length` metres.
    Straight {
        /// Centerline length in metres.
        length: Real,
    },
    /// A 90° bend with centerline radius `radius_d`·D, turning towards `direction_deg`.
    Bend {
        /// Centerline bend radius as a multiple of the inner diameter (1 = sharp, 2 = smooth).
        radius_d: Real,
        /// Roll angle of the turn about the current axis: 0 up, 90 left, 180 down, 270 right.
        direction_deg: Real,
    },
}

/// A frame on the centerline: origin on the axis, `x` along the tangent.
///
/// The frame is parallel-transported along the pipe, so `z` is "up" at the entry and stays
/// as untwisted as the bends allow; bend directions are measured from it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CenterlineFrame {
    /// Position of the frame origin, on the centerline, in world coordinates (m).
    pub origin: Vector,
    /// Orientation: local x = tangent, local z = the reference "up" for bend directions.
    pub rotation: Rotation,
}

impl CenterlineFrame {
    /// The tangent (travel direction) of the frame.
    pub fn tangent(&self) -> Vector {
        self.rotation * Vector::X
    }
    /// The frame as a rigid pose.
    pub fn pose(&self) -> Pose {
        Pose::from_parts(self.origin, self.rotation)
    }
}

/// The geometry of one placed segment, in its own local frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SegmentShape {
    /// Straight pipe along local +x from 0 to `length`.
    Straight {
        /// Centerline length (m).
        length: Real,
    },
    /// Quarter torus in the local x–z plane: from the origin along +x turning towards +z,
    /// centre of curvature at (0, 0, `radius`), exit at (`radius`, 0, `radius`) along +z.
    Bend {
        /// Centerline radius (m).
        radius: Real,
    },
}

/// A segment placed in the world: its shape, local frame and arclength interval.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlacedSegment {
    /// Geometry in the segment's local frame.
    pub shape: SegmentShape,
    /// Local frame of the shape (for bends, local z points to the centre of curvature).
    pub pose: Pose,
    /// Frame at the entry of the segment, parallel-transported (x = tangent, z = "up").
    pub entry: CenterlineFrame,
    /// Arclength of the segment's entry along the whole network (m).
    pub s_start: Real,
    /// Bend direction in degrees (0 up, 90 left, 180 down, 270 right); `None` for straights.
    pub direction_deg: Option<Real>,
}

/// A point of the network projected onto one segment's centerline.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LocalProjection {
    /// Arclength within the segment, clamped to [0, length] (m).
    pub s_local: Real,
    /// The closest centerline point in world coordinates.
    pub point: Vector,
    /// Unit tangent there.
    pub tangent: Vector,
    /// Offset from the centerline point to the queried point (perpendicular to the tangent
    /// unless the point lies beyond an end of the segment).
    pub offset: Vector,
    /// Unclamped local parameter: axial coordinate (m) for straights, turn angle (rad) for bends.
    pub raw: Real,
}

impl SegmentShape {
    /// Centerline length of the shape (m).
    pub fn length(&self) -> Real {
        match *self {
            SegmentShape::Straight { length } => length,
            SegmentShape::Bend { radius } => radius * FRAC_PI_2,
        }
    }

    /// Point and tangent at local arclength `s` (clamped to the segment), in the local frame.
    pub fn local_point_tangent(&self, s: Real) -> (Vector, Vector) {
        let s = s.clamp(0.0, self.length());
        match *self {
            SegmentShape::Straight { .. } => (Vector::new(s, 0.0, 0.0), Vector::X),
            SegmentShape::Bend { radius } => {
                let a = s / radius;
                let (sin, cos) = a.sin_cos();
                (
                    Vector::new(radius * sin, 0.0, radius * (1.0 - cos)),
                    Vector::new(cos, 0.0, sin),
                )
            }
        }
    }

    /// Projects a local point onto the centerline: (local arclength clamped, raw parameter,
    /// closest local centerline point, local tangent).
    pub fn local_project(&self, p: Vector) -> (Real, Real, Vector, Vector) {
        match *self {
            SegmentShape::Straight { length } => {
                let s = p.x.clamp(0.0, length);
                (s, p.x, Vector::new(s, 0.0, 0.0), Vector::X)
            }
            SegmentShape::Bend { radius } => {
                // Angle about the centre of curvature (0, 0, radius), measured from the entry.
                let u = radius - p.z;
                let w = p.x;
                let raw = w.atan2(u);
                let a = raw.clamp(0.0, FRAC_PI_2);
                let (c, t) = self.local_point_tangent(a * radius);
                (a * radius, raw, c, t)
            }
        }
    }
}

impl PlacedSegment {
    /// Centerline length (m).
    pub fn length(&self) -> Real {
        self.shape.length()
    }

    /// Arclength of the segment's exit along the network (m).
    pub fn s_end(&self) -> Real {
        self.s_start + self.length()
    }

    /// Projects a world point onto this segment's centerline.
    pub fn project(&self, p: Vector) -> LocalProjection {
        let local = self.pose.inverse_transform_point(p);
        let (s_local, raw, c, t) = self.shape.local_project(local);
        let point = self.pose.transform_point(c);
        LocalProjection {
            s_local,
            point,
            tangent: self.pose.rotation * t,
            offset: p - point,
            raw,
        }
    }

    /// The parallel-transported frame at local arclength `s` (clamped to the segment).
    pub fn frame_at(&self, s: Real) -> CenterlineFrame {
        let s = s.clamp(0.0, self.length());
        match self.shape {
            SegmentShape::Straight { .. } => CenterlineFrame {
                origin: self.entry.origin + self.entry.tangent() * s,
                rotation: self.entry.rotation,
            },
            SegmentShape::Bend { .. } => {
                let (c, t) = self.shape.local_point_tangent(s);
                let t0 = self.entry.tangent();
                let t1 = self.pose.rotation * t;
                let turn = Rotation::from_rotation_arc(t0, t1);
                CenterlineFrame {
                    origin: self.pose.transform_point(c),
                    rotation: (turn * self.entry.rotation).normalize(),
                }
            }
        }
    }

    /// The frame at the segment's exit.
    pub fn exit(&self) -> CenterlineFrame {
        self.frame_at(self.length())
    }
}

/// Places a segment whose entry is `entry`, starting at network arclength `s_start`.
pub fn place(
    spec: &SegmentSpec,
    entry: CenterlineFrame,
    s_start: Real,
    diameter: Real,
) -> PlacedSegment {
    match *spec {
        SegmentSpec::Straight { length } => PlacedSegment {
            shape: SegmentShape::Straight { length },
            pose: entry.pose(),
            entry,
            s_start,
            direction_deg: None,
        },
        SegmentSpec::Bend {
            radius_d,
            direction_deg,
        } => {
            // Roll the entry frame so that local z points to the turn direction.
            // 0 = up (+z), 90 = left (+y): a roll of -direction about x maps z onto that.
            let roll = Rotation::from_axis_angle(Vector::X, -direction_deg.to_radians());
            PlacedSegment {
                shape: SegmentShape::Bend {
                    radius: radius_d * diameter,
                },
                pose: Pose::from_parts(entry.origin, (entry.rotation * roll).normalize()),
                entry,
                s_start,
                direction_deg: Some(direction_deg.rem_euclid(360.0)),
            }
        }
    }
}

/// A readable name for a bend direction in degrees.
pub fn direction_name(direction_deg: Real) -> String {
    let d = direction_deg.rem_euclid(360.0);
    let named = [
        (0.0, "up"),
        (90.0, "left"),
        (180.0, "down"),
        (270.0, "right"),
        (360.0, "up"),
    ];
    for (angle, name) in named {
        if (d - angle).abs() < 1e-3 {
            return name.to_string();
        }
    }
    format!("{d:.0}°")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn start() -> CenterlineFrame {
        CenterlineFrame {
            origin: Vector::ZERO,
            rotation: Rotation::IDENTITY,
        }
    }

    #[test]
    fn bend_directions_turn_where_named() {
        let cases = [
            (0.0, Vector::Z),
            (90.0, Vector::Y),
            (180.0, -Vector::Z),
            (270.0, -Vector::Y),
        ];
        for (dir, want) in cases {
            let seg = place(
                &SegmentSpec::Bend {
                    radius_d: 1.0,
                    direction_deg: dir,
                },
                start(),
                0.0,
                0.1,
            );
            let exit = seg.exit();
            assert!(
                (exit.tangent() - want).length() < 1e-5,
                "{dir}: {:?}",
                exit.tangent()
            );
            let want_pos = Vector::X * 0.1 + want * 0.1;
            assert!(
                (exit.origin - want_pos).length() < 1e-5,
                "{dir}: {:?}",
                exit.origin
            );
            assert!((seg.length() - 0.1 * FRAC_PI_2).abs() < 1e-6);
        }
    }

    #[test]
    fn left_turn_keeps_up_vector() {
        let seg = place(
            &SegmentSpec::Bend {
                radius_d: 2.0,
                direction_deg: 90.0,
            },
            start(),
            0.0,
            0.1,
        );
        let up = seg.exit().rotation * Vector::Z;
        assert!((up - Vector::Z).length() < 1e-5, "{up:?}");
    }

    #[test]
    fn projection_on_bend_recovers_arclength_and_offset() {
        let seg = place(
            &SegmentSpec::Bend {
                radius_d: 1.0,
                direction_deg: 90.0,
            },
            start(),
            0.0,
            0.1,
        );
        for i in 0..=10 {
            let s = seg.length() * i as f32 / 10.0;
            let f = seg.frame_at(s);
            let up = f.rotation * Vector::Z;
            let p = f.origin + up * 0.03;
            let proj = seg.project(p);
            assert!((proj.s_local - s).abs() < 1e-5, "{s} vs {}", proj.s_local);
            assert!((proj.offset - up * 0.03).length() < 1e-5);
        }
    }
}
