//! The pipe's inner wall as an exact, analytic collision shape: one per segment.
//!
//! A segment's wall is the surface at distance `R` from its centerline (a tube for straights,
//! a quarter torus for bends). Contacts with the robot's balls and capsules are computed in
//! closed form — one exact point per sphere — instead of against a triangle mesh, which keeps
//! contact generation cheap and the contact normal exactly radial.

use crate::pipe::SegmentShape;
use rapier3d::math::{Real, Vector};
use rapier3d::parry::bounding_volume::{Aabb, BoundingSphere};
use rapier3d::parry::mass_properties::MassProperties;
use rapier3d::parry::query::{PointProjection, PointQuery, Ray, RayCast, RayIntersection};
use rapier3d::parry::shape::{FeatureId, Shape, ShapeType, TypedShape};
use std::f32::consts::FRAC_PI_2;

/// How far the open ends of the network extend beyond the first and the last straight (m).
pub const OPEN_END_EXTENT: Real = 5.0;

/// The wall of one pipe segment, in the segment's local frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PipeWall {
    /// Centerline geometry of the segment.
    pub shape: SegmentShape,
    /// Inner radius of the pipe (m).
    pub radius: Real,
    /// Axial range owned by this wall for straights (m); bends own angles in [0, π/2).
    /// Each point of space is owned by exactly one segment, so no contact is made twice.
    pub owned: (Real, Real),
}

/// The closest point of a wall to a point inside the pipe.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallPoint {
    /// Distance from the centerline to the query point (m).
    pub centre_dist: Real,
    /// Unit direction from the centerline towards the query point (towards the wall).
    pub outward: Vector,
    /// The wall point closest to the query point (local frame).
    pub wall_point: Vector,
}

impl PipeWall {
    /// The wall of a segment; `first` and `last` open the network's ends.
    pub fn new(shape: SegmentShape, radius: Real, first: bool, last: bool) -> Self {
        let len = shape.length();
        let owned = match shape {
            SegmentShape::Straight { .. } => (
                if first { -OPEN_END_EXTENT } else { 0.0 },
                if last { len + OPEN_END_EXTENT } else { len },
            ),
            SegmentShape::Bend { .. } => (0.0, FRAC_PI_2),
        };
        Self {
            shape,
            radius,
            owned,
        }
    }

    /// The owned wall point nearest to local point `p`, if this segment owns `p`.
    pub fn closest(&self, p: Vector) -> Option<WallPoint> {
        let centre = match self.shape {
            SegmentShape::Straight { .. } => {
                if p.x < self.owned.0 || p.x >= self.owned.1 {
                    return None;
                }
                Vector::new(p.x, 0.0, 0.0)
            }
            SegmentShape::Bend { radius } => {
                let u = radius - p.z;
                let w = p.x;
                let a = w.atan2(u);
                if !(0.0..FRAC_PI_2).contains(&a) {
                    return None;
                }
                // Nearest centerline point: the centre of curvature plus `radius` towards p
                // within the bend plane.
                let inplane = Vector::new(w, 0.0, -u);
                let n = inplane.length();
                if n < 1e-9 {
                    return None;
                }
                Vector::new(0.0, 0.0, radius) + inplane * (radius / n)
            }
        };
        let d = p - centre;
        let centre_dist = d.length();
        let outward = if centre_dist > 1e-9 {
            d / centre_dist
        } else {
            Vector::Z
        };
        Some(WallPoint {
            centre_dist,
            outward,
            wall_point: centre + outward * self.radius,
        })
    }

    /// Signed distance from local point `p` to the wall, positive inside the pipe.
    fn clearance(&self, p: Vector) -> Option<Real> {
        self.closest(p).map(|w| self.radius - w.centre_dist)
    }

    fn local_aabb(&self) -> Aabb {
        let r = self.radius;
        match self.shape {
            SegmentShape::Straight { .. } => Aabb::new(
                Vector::new(self.owned.0 - r, -r, -r),
                Vector::new(self.owned.1 + r, r, r),
            ),
            SegmentShape::Bend { radius } => Aabb::new(
                Vector::new(-r, -r, -r),
                Vector::new(radius + r, r, radius + r),
            ),
        }
    }
}

impl RayCast for PipeWall {
    fn cast_local_ray_and_get_normal(
        &self,
        ray: &Ray,
        max_time_of_impact: Real,
        _solid: bool,
    ) -> Option<RayIntersection> {
        // Sphere tracing inside the tube: the clearance is an exact lower bound of the
        // distance to the wall, so stepping by it never skips the first hit.
        let dir_len = ray.dir.length();
        if dir_len < 1e-12 {
            return None;
        }
        let mut t = 0.0;
        for _ in 0..256 {
            let p = ray.origin + ray.dir * t;
            let c = self.clearance(p)?;
            if c < 1e-5 {
                let w = self.closest(p)?;
                return Some(RayIntersection::new(t, -w.outward, FeatureId::Face(0)));
            }
            t += c / dir_len;
            if t > max_time_of_impact {
                return None;
            }
        }
        None
    }
}

impl PointQuery for PipeWall {
    fn project_local_point(&self, pt: Vector, _solid: bool) -> PointProjection {
        match self.closest(pt) {
            Some(w) => PointProjection::new(w.centre_dist > self.radius, w.wall_point),
            None => PointProjection::new(false, pt),
        }
    }

    fn project_local_point_and_get_feature(&self, pt: Vector) -> (PointProjection, FeatureId) {
        (self.project_local_point(pt, false), FeatureId::Face(0))
    }
}

impl Shape for PipeWall {
    fn compute_local_aabb(&self) -> Aabb {
        self.local_aabb()
    }

    fn compute_local_bounding_sphere(&self) -> BoundingSphere {
        let aabb = self.local_aabb();
        BoundingSphere::new(aabb.center(), aabb.half_extents().length())
    }

    fn clone_dyn(&self) -> Box<dyn Shape> {
        Box::new(*self)
    }

    fn scale_dyn(&self, _scale: Vector, _num_subdivisions: u32) -> Option<Box<dyn Shape>> {
        None
    }

    fn mass_properties(&self, _density: Real) -> MassProperties {
        MassProperties::default()
    }

    fn shape_type(&self) -> ShapeType {
        ShapeType::Custom
    }

    fn as_typed_shape(&self) -> TypedShape<'_> {
        TypedShape::Custom(self)
    }

    fn ccd_thickness(&self) -> Real {
        self.radius
    }

    fn ccd_angular_thickness(&self) -> Real {
        FRAC_PI_2
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_wall_is_radial() {
        let w = PipeWall::new(SegmentShape::Straight { length: 1.0 }, 0.05, false, false);
        let c = w.closest(Vector::new(0.5, 0.03, 0.0)).unwrap();
        assert!((c.wall_point - Vector::new(0.5, 0.05, 0.0)).length() < 1e-6);
        assert!(
            w.closest(Vector::new(1.0, 0.0, 0.0)).is_none(),
            "end is owned by the next"
        );
        assert!(w.closest(Vector::new(-0.01, 0.0, 0.0)).is_none());
        let open = PipeWall::new(SegmentShape::Straight { length: 1.0 }, 0.05, true, true);
        assert!(open.closest(Vector::new(-0.5, 0.0, 0.0)).is_some());
    }

    #[test]
    fn bend_wall_points_lie_at_radius_from_centerline() {
        let w = PipeWall::new(SegmentShape::Bend { radius: 0.1 }, 0.05, false, false);
        let shape = SegmentShape::Bend { radius: 0.1 };
        for i in 0..20 {
            let s = shape.length() * (i as f32 + 0.5) / 20.0;
            let (c, _) = shape.local_point_tangent(s);
            let p = c + Vector::Y * 0.02;
            let wp = w.closest(p).unwrap();
            let (_, _, cc, _) = shape.local_project(wp.wall_point);
            assert!(((wp.wall_point - cc).length() - 0.05).abs() < 1e-5);
        }
    }

    #[test]
    fn ray_hits_wall_at_radius() {
        let w = PipeWall::new(SegmentShape::Straight { length: 1.0 }, 0.05, false, false);
        let ray = Ray::new(Vector::new(0.5, 0.0, 0.0), Vector::Y);
        let hit = w.cast_local_ray_and_get_normal(&ray, 1.0, true).unwrap();
        assert!((hit.time_of_impact - 0.05).abs() < 1e-4);
    }
}
