//! A bounding-volume tree over a network's segments, so that projecting a point onto the
//! centerline costs the same in a network of 5 bends as in one of 100.

use super::segment::{PlacedSegment, SegmentShape};
use rapier3d::math::{Real, Vector};
use rapier3d::parry::bounding_volume::Aabb;
use rapier3d::parry::partitioning::{Bvh, BvhBuildStrategy};

/// How far from a segment's centerline a point may lie and still be looked up through the
/// tree (m). Farther points (well outside the pipe) fall back to a scan of every segment.
pub const QUERY_REACH_M: Real = 0.25;

/// The segments' centerline boxes, grown by [`QUERY_REACH_M`], in a BVH.
///
/// It is derived from the segments alone, so two networks with equal segments have equal
/// indices: [`PartialEq`] holds always.
#[derive(Clone)]
pub struct SegmentIndex {
    bvh: Bvh,
}

impl SegmentIndex {
    /// Indexes `segments` (in order: leaf `i` is segment `i`).
    pub fn new(segments: &[PlacedSegment]) -> Self {
        let boxes: Vec<Aabb> = segments.iter().map(centerline_box).collect();
        Self {
            bvh: Bvh::from_leaves(BvhBuildStrategy::Binned, &boxes),
        }
    }

    /// Indices of the segments whose centerline might lie within [`QUERY_REACH_M`] of `p`
    /// (every segment that does is among them), in no particular order.
    pub fn near(&self, p: Vector) -> impl Iterator<Item = usize> + '_ {
        let query = Aabb::new(p, p);
        self.bvh
            .leaves(move |node| {
                let b = node.aabb();
                query.mins.cmpge(b.mins).all() && query.maxs.cmple(b.maxs).all()
            })
            .map(|i| i as usize)
    }
}

impl PartialEq for SegmentIndex {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl std::fmt::Debug for SegmentIndex {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "SegmentIndex({} segments)", self.bvh.leaf_count())
    }
}

/// The box around a segment's centerline piece in the world, grown by [`QUERY_REACH_M`].
fn centerline_box(seg: &PlacedSegment) -> Aabb {
    let local_max = match seg.shape {
        SegmentShape::Straight { length } => Vector::new(length, 0.0, 0.0),
        // The quarter arc from the entry (0, 0, 0) to (r, 0, r) stays inside this box.
        SegmentShape::Bend { radius } => Vector::new(radius, 0.0, radius),
    };
    let local = Aabb::new(Vector::ZERO, local_max);
    let world = local.transform_by(&seg.pose);
    Aabb::new(
        world.mins - Vector::splat(QUERY_REACH_M),
        world.maxs + Vector::splat(QUERY_REACH_M),
    )
}
