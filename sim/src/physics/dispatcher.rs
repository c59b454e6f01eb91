//! The narrow-phase dispatcher that knows the analytic pipe wall.
//!
//! Robot colliders (balls for wheels, capsules for links) against a [`PipeWall`] get exact
//! contacts here; every other pair is handed to parry's default dispatcher.

use super::wall::PipeWall;
use rapier3d::geometry::{ContactData, ContactManifold, ContactManifoldData};
use rapier3d::math::{Pose, Real, Vector};
use rapier3d::parry::query::details::NormalConstraints;
use rapier3d::parry::query::details::ShapeCastOptions;
use rapier3d::parry::query::{
    ClosestPoints, Contact, ContactManifoldsWorkspace, DefaultQueryDispatcher,
    NonlinearRigidMotion, PersistentQueryDispatcher, QueryDispatcher, ShapeCastHit, ShapeDistance,
    ShapeIntersection, TrackedContact, Unsupported,
};
use rapier3d::parry::shape::{PackedFeatureId, Shape};

/// Query dispatcher: exact sphere/capsule-in-pipe contacts, defaults for everything else.
#[derive(Clone, Copy, Debug, Default)]
pub struct PipeDispatcher;

/// Spheres (centre in the other shape's frame, radius) that stand for a robot collider.
fn probe_spheres(shape: &dyn Shape) -> Option<([Vector; 3], usize, Real)> {
    if let Some(ball) = shape.as_ball() {
        return Some(([Vector::ZERO; 3], 1, ball.radius));
    }
    if let Some(cap) = shape.as_capsule() {
        let a = cap.segment.a;
        let b = cap.segment.b;
        return Some(([a, (a + b) * 0.5, b], 3, cap.radius));
    }
    None
}

/// Fills one manifold per probe sphere with the exact contact against the wall.
///
/// `pos_wo` is the pose of the other shape in the wall's frame; when `wall_first` is false
/// the manifold is written from the other shape's point of view (shape 1 = other).
fn wall_manifolds(
    wall: &PipeWall,
    other: &dyn Shape,
    pos_wo: &Pose,
    wall_first: bool,
    prediction: Real,
    manifolds: &mut Vec<ContactManifold>,
) -> Result<(), Unsupported> {
    let (centres, count, r) = probe_spheres(other).ok_or(Unsupported)?;
    if manifolds.len() != count {
        manifolds.clear();
        for k in 0..count {
            manifolds.push(ContactManifold::with_data(
                k as u32,
                k as u32,
                ContactManifoldData::default(),
            ));
        }
    }
    for (k, manifold) in manifolds.iter_mut().enumerate() {
        let c_other = centres[k];
        let c_wall = pos_wo.transform_point(c_other);
        let hit = wall
            .closest(c_wall)
            .filter(|w| w.centre_dist <= wall.radius);
        let Some(w) = hit else {
            manifold.points.clear();
            continue;
        };
        let dist = wall.radius - w.centre_dist - r;
        if dist >= prediction {
            manifold.points.clear();
            continue;
        }
        // Normal of the wall towards the pipe's inside (towards the sphere).
        let n_wall = -w.outward;
        let n_other = pos_wo.rotation.inverse() * w.outward;
        let p_wall = w.wall_point;
        let p_other = c_other + n_other * r;
        let fid = PackedFeatureId::face(k as u32);
        let contact = if wall_first {
            manifold.local_n1 = n_wall;
            manifold.local_n2 = n_other;
            TrackedContact::<ContactData>::new(p_wall, p_other, fid, fid, dist)
        } else {
            manifold.local_n1 = n_other;
            manifold.local_n2 = n_wall;
            TrackedContact::<ContactData>::new(p_other, p_wall, fid, fid, dist)
        };
        if let Some(first) = manifold.points.first_mut() {
            first.copy_geometry_from(contact);
            manifold.points.truncate(1);
        } else {
            manifold.points.push(contact);
        }
    }
    Ok(())
}

fn as_wall(shape: &dyn Shape) -> Option<&PipeWall> {
    shape.as_shape::<PipeWall>()
}

/// Whether either shape is a pipe wall (which only answers contact-manifold queries).
fn involves_wall(g1: &dyn Shape, g2: &dyn Shape) -> bool {
    as_wall(g1).is_some() || as_wall(g2).is_some()
}

impl PersistentQueryDispatcher<ContactManifoldData, ContactData> for PipeDispatcher {
    fn contact_manifolds(
        &self,
        pos12: &Pose,
        g1: &dyn Shape,
        g2: &dyn Shape,
        prediction: Real,
        manifolds: &mut Vec<ContactManifold>,
        workspace: &mut Option<ContactManifoldsWorkspace>,
    ) -> Result<(), Unsupported> {
        if let Some(wall) = as_wall(g1) {
            return wall_manifolds(wall, g2, pos12, true, prediction, manifolds);
        }
        if let Some(wall) = as_wall(g2) {
            return wall_manifolds(wall, g1, &pos12.inverse(), false, prediction, manifolds);
        }
        DefaultQueryDispatcher.contact_manifolds(pos12, g1, g2, prediction, manifolds, workspace)
    }

    fn contact_manifold_convex_convex(
        &self,
        pos12: &Pose,
        g1: &dyn Shape,
        g2: &dyn Shape,
        normal_constraints1: Option<&dyn NormalConstraints>,
        normal_constraints2: Option<&dyn NormalConstraints>,
        prediction: Real,
        manifold: &mut ContactManifold,
    ) -> Result<(), Unsupported> {
        if involves_wall(g1, g2) {
            return Err(Unsupported);
        }
        DefaultQueryDispatcher.contact_manifold_convex_convex(
            pos12,
            g1,
            g2,
            normal_constraints1,
            normal_constraints2,
            prediction,
            manifold,
        )
    }
}

impl QueryDispatcher for PipeDispatcher {
    fn intersection_test(
        &self,
        pos12: &Pose,
        g1: &dyn Shape,
        g2: &dyn Shape,
    ) -> Result<ShapeIntersection, Unsupported> {
        if involves_wall(g1, g2) {
            return Err(Unsupported);
        }
        DefaultQueryDispatcher.intersection_test(pos12, g1, g2)
    }

    fn distance(
        &self,
        pos12: &Pose,
        g1: &dyn Shape,
        g2: &dyn Shape,
    ) -> Result<ShapeDistance, Unsupported> {
        if involves_wall(g1, g2) {
            return Err(Unsupported);
        }
        DefaultQueryDispatcher.distance(pos12, g1, g2)
    }

    fn contact(
        &self,
        pos12: &Pose,
        g1: &dyn Shape,
        g2: &dyn Shape,
        prediction: Real,
    ) -> Result<Option<Contact>, Unsupported> {
        if involves_wall(g1, g2) {
            return Err(Unsupported);
        }
        DefaultQueryDispatcher.contact(pos12, g1, g2, prediction)
    }

    fn closest_points(
        &self,
        pos12: &Pose,
        g1: &dyn Shape,
        g2: &dyn Shape,
        max_dist: Real,
    ) -> Result<ClosestPoints, Unsupported> {
        if involves_wall(g1, g2) {
            return Err(Unsupported);
        }
        DefaultQueryDispatcher.closest_points(pos12, g1, g2, max_dist)
    }

    fn cast_shapes(
        &self,
        pos12: &Pose,
        local_vel12: Vector,
        g1: &dyn Shape,
        g2: &dyn Shape,
        options: ShapeCastOptions,
    ) -> Result<Option<ShapeCastHit>, Unsupported> {
        if involves_wall(g1, g2) {
            return Err(Unsupported);
        }
        DefaultQueryDispatcher.cast_shapes(pos12, local_vel12, g1, g2, options)
    }

    fn cast_shapes_nonlinear(
        &self,
        motion1: &NonlinearRigidMotion,
        g1: &dyn Shape,
        motion2: &NonlinearRigidMotion,
        g2: &dyn Shape,
        start_time: Real,
        end_time: Real,
        stop_at_penetration: bool,
    ) -> Result<Option<ShapeCastHit>, Unsupported> {
        if involves_wall(g1, g2) {
            return Err(Unsupported);
        }
        DefaultQueryDispatcher.cast_shapes_nonlinear(
            motion1,
            g1,
            motion2,
            g2,
            start_time,
            end_time,
            stop_at_penetration,
        )
    }
}
