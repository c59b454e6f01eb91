//! A pipe network: a chain of placed segments from an entry to an end point.

use super::index::{SegmentIndex, QUERY_REACH_M};
use super::segment::{
    place, CenterlineFrame, LocalProjection, PlacedSegment, SegmentShape, SegmentSpec,
};
use rapier3d::math::{Real, Rotation, Vector};

/// Smallest and largest supported inner diameter (m).
pub const DIAMETER_RANGE: (Real, Real) = (0.080, 0.125);

/// A pipe network built from segment specs: the centerline and the wall geometry.
///
/// The entry is at the world origin heading along +x with +z up; the end point (the
/// "defect" the robot must reach) is at the exit of the last segment.
#[derive(Clone, Debug, PartialEq)]
pub struct PipeNetwork {
    /// Inner diameter D (m).
    pub diameter: Real,
    /// The segments as specified.
    pub specs: Vec<SegmentSpec>,
    /// The segments placed in the world, in travel order (read with [`Self::segments`]).
    segments: Vec<PlacedSegment>,
    /// The segments' bounding-volume tree, for projections whose cost does not grow with the
    /// network.
    index: SegmentIndex,
}

/// A world point projected onto the network's centerline.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Projection {
    /// Index of the closest segment.
    pub segment: usize,
    /// Arclength along the whole network (m); negative before the entry, past `length()`
    /// beyond the end point.
    pub s: Real,
    /// Distance from the centerline (m).
    pub lateral: Real,
    /// Unit tangent of the centerline at the projection.
    pub tangent: Vector,
    /// The closest centerline point.
    pub point: Vector,
}

impl PipeNetwork {
    /// Builds a network of inner diameter `diameter` from its segments.
    pub fn new(diameter: Real, specs: Vec<SegmentSpec>) -> Self {
        let mut frame = CenterlineFrame {
            origin: Vector::ZERO,
            rotation: Rotation::IDENTITY,
        };
        let mut s = 0.0;
        let mut segments = Vec::with_capacity(specs.len());
        for spec in &specs {
            let seg = place(spec, frame, s, diameter);
            frame = seg.exit();
            s = seg.s_end();
            segments.push(seg);
        }
        let index = SegmentIndex::new(&segments);
        Self {
            diameter,
            specs,
            segments,
            index,
        }
    }

    /// The segments placed in the world, in travel order.
    pub fn segments(&self) -> &[PlacedSegment] {
        &self.segments
    }

    /// Inner radius of the pipe (m).
    pub fn radius(&self) -> Real {
        self.diameter * 0.5
    }

    /// Total centerline length from the entry to the end point (m).
    pub fn length(&self) -> Real {
        self.segments.last().map_or(0.0, |s| s.s_end())
    }

    /// The end point (centerline position of the defect).
    pub fn end_point(&self) -> Vector {
        self.segments
            .last()
            .map_or(Vector::ZERO, |s| s.exit().origin)
    }

    /// The bends, in order: (index, arclength at entry, radius in m, direction in degrees).
    pub fn bends(&self) -> impl Iterator<Item = (usize, &PlacedSegment)> {
        self.segments
            .iter()
            .enumerate()
            .filter(|(_, s)| matches!(s.shape, SegmentShape::Bend { .. }))
    }

    /// Index of the segment that owns arclength `s` (the first or last one outside the range).
    pub fn segment_at(&self, s: Real) -> usize {
        self.segments
            .iter()
            .position(|seg| s < seg.s_end())
            .unwrap_or(self.segments.len().saturating_sub(1))
    }

    /// The parallel-transported centerline frame at arclength `s` (clamped to the network).
    pub fn frame_at(&self, s: Real) -> CenterlineFrame {
        let seg = &self.segments[self.segment_at(s)];
        seg.frame_at(s - seg.s_start)
    }

    /// Projects a world point onto the closest part of the centerline.
    ///
    /// Points before the entry or past the end point get an arclength outside
    /// `[0, length()]`, extrapolated along the first and last straight.
    pub fn project(&self, p: Vector) -> Projection {
        // The segments near `p` hold every segment within reach; if the closest of them is
        // within reach, no other segment can be closer, and the lowest index wins a tie as in
        // a scan of all of them (which points out of reach get).
        let near = self.closest_of(self.index.near(p), p);
        let best = match near {
            Some((_, _, d)) if d <= QUERY_REACH_M * QUERY_REACH_M => near,
            _ => self.closest_of(0..self.segments.len(), p),
        };
        let Some((i, lp, _)) = best else {
            return Projection {
                segment: 0,
                s: p.x,
                lateral: p.with_x(0.0).length(),
                tangent: Vector::X,
                point: Vector::new(p.x, 0.0, 0.0),
            };
        };
        let seg = &self.segments[i];
        let mut s = seg.s_start + lp.s_local;
        let mut lateral_vec = lp.offset;
        let last = i + 1 == self.segments.len();
        if let SegmentShape::Straight { length } = seg.shape {
            // Extrapolate beyond the open ends of the network.
            if (i == 0 && lp.raw < 0.0) || (last && lp.raw > length) {
                let along = lp.offset.dot(lp.tangent);
                s += along;
                lateral_vec -= lp.tangent * along;
            }
        }
        Projection {
            segment: i,
            s,
            lateral: lateral_vec.length(),
            tangent: lp.tangent,
            point: lp.point,
        }
    }

    /// The segment among `candidates` whose centerline is closest to `p` (the lowest index
    /// among equals), with its projection and squared distance.
    fn closest_of(
        &self,
        candidates: impl Iterator<Item = usize>,
        p: Vector,
    ) -> Option<(usize, LocalProjection, Real)> {
        let mut best: Option<(usize, LocalProjection, Real)> = None;
        for i in candidates {
            let lp = self.segments[i].project(p);
            let d = lp.offset.length_squared();
            if best
                .as_ref()
                .is_none_or(|(bi, _, bd)| d < *bd || (d == *bd && i < *bi))
            {
                best = Some((i, lp, d));
            }
        }
        best
    }

    /// Checks the network can be built and simulated; returns what is wrong otherwise.
    pub fn validate(&self) -> Result<(), NetworkError> {
        let (lo, hi) = DIAMETER_RANGE;
        if !(self.diameter >= lo - 1e-6 && self.diameter <= hi + 1e-6) {
            return Err(NetworkError::Diameter {
                diameter: self.diameter,
            });
        }
        if self.specs.is_empty() {
            return Err(NetworkError::NoSegments);
        }
        for (segment, spec) in self.specs.iter().enumerate() {
            match *spec {
                SegmentSpec::Straight { length } => {
                    if !(length.is_finite() && length > 0.0) {
                        return Err(NetworkError::StraightLength { segment, length });
                    }
                }
                SegmentSpec::Bend {
                    radius_d,
                    direction_deg,
                } => {
                    if !(radius_d.is_finite() && (1.0..=4.0).contains(&radius_d)) {
                        return Err(NetworkError::BendRadius { segment, radius_d });
                    }
                    if !direction_deg.is_finite() {
                        return Err(NetworkError::BendDirection { segment });
                    }
                }
            }
        }
        let first_straight = matches!(self.specs.first(), Some(SegmentSpec::Straight { .. }));
        let last_straight = matches!(self.specs.last(), Some(SegmentSpec::Straight { .. }));
        if !first_straight || !last_straight {
            return Err(NetworkError::Ends);
        }
        Ok(())
    }
}

/// Why a network cannot be built or simulated.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum NetworkError {
    /// The inner diameter lies outside [`DIAMETER_RANGE`].
    #[error(
        "diameter {diameter} m is outside the supported {}..{} m",
        DIAMETER_RANGE.0,
        DIAMETER_RANGE.1
    )]
    Diameter {
        /// The diameter given (m).
        diameter: Real,
    },
    /// The network has no segments.
    #[error("the network has no segments")]
    NoSegments,
    /// A straight's length is not positive.
    #[error("segment {segment}: straight length {length} must be > 0")]
    StraightLength {
        /// Index of the segment.
        segment: usize,
        /// The length given (m).
        length: Real,
    },
    /// A bend's radius is outside 1..4 diameters.
    #[error("segment {segment}: bend radius_d {radius_d} must be between 1 and 4 (times D)")]
    BendRadius {
        /// Index of the segment.
        segment: usize,
        /// The radius given (multiples of D).
        radius_d: Real,
    },
    /// A bend's direction is not a finite angle.
    #[error("segment {segment}: bend direction_deg must be finite")]
    BendDirection {
        /// Index of the segment.
        segment: usize,
    },
    /// The first or the last segment is a bend.
    #[error("a network must start and end with a straight segment")]
    Ends,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn l_pipe() -> PipeNetwork {
        PipeNetwork::new(
            0.1,
            vec![
                SegmentSpec::Straight { length: 1.0 },
                SegmentSpec::Bend {
                    radius_d: 2.0,
                    direction_deg: 0.0,
                },
                SegmentSpec::Straight { length: 1.0 },
            ],
        )
    }

    #[test]
    fn length_and_end_point() {
        let net = l_pipe();
        let bend = 0.2 * std::f32::consts::FRAC_PI_2;
        assert!((net.length() - (2.0 + bend)).abs() < 1e-5);
        let end = net.end_point();
        assert!(
            (end - Vector::new(1.2, 0.0, 1.2)).length() < 1e-5,
            "{end:?}"
        );
        assert!(net.validate().is_ok());
    }

    #[test]
    fn projection_roundtrip_and_extrapolation() {
        let net = l_pipe();
        for i in 0..=40 {
            let s = net.length() * i as f32 / 40.0;
            let f = net.frame_at(s);
            let p = f.origin + (f.rotation * Vector::Y) * 0.02;
            let pr = net.project(p);
            assert!((pr.s - s).abs() < 1e-4, "s {s} got {}", pr.s);
            assert!((pr.lateral - 0.02).abs() < 1e-4);
        }
        let before = net.project(Vector::new(-0.3, 0.01, 0.0));
        assert!((before.s + 0.3).abs() < 1e-5);
        let beyond = net.project(net.end_point() + Vector::Z * 0.5);
        assert!((beyond.s - net.length() - 0.5).abs() < 1e-4);
    }

    /// The indexed projection gives exactly what a scan of every segment gives, near the
    /// centerline, inside and outside the pipe, and far away, in a 100-bend network.
    #[test]
    fn indexed_projection_equals_a_scan_of_every_segment() {
        let mut specs = vec![SegmentSpec::Straight { length: 1.0 }];
        for k in 0..100 {
            specs.push(SegmentSpec::Bend {
                radius_d: 1.0 + (k % 3) as Real,
                direction_deg: [90.0, 0.0, 270.0, 180.0][k % 4],
            });
            specs.push(SegmentSpec::Straight { length: 0.3 });
        }
        let net = PipeNetwork::new(0.1, specs);
        let mut state = 12345u64;
        let mut unit = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 40) as Real / (1u64 << 24) as Real * 2.0 - 1.0
        };
        for i in 0..4000 {
            let s = net.length() * (i as Real / 4000.0);
            let f = net.frame_at(s);
            let spread = [0.03, 0.06, 0.3, 2.0][i % 4];
            let p = f.origin + Vector::new(unit(), unit(), unit()) * spread;
            let scan = net.closest_of(0..net.segments.len(), p).unwrap();
            let indexed = net.project(p);
            assert_eq!(indexed.segment, scan.0, "at {p:?}");
            assert_eq!(indexed.point, scan.1.point, "at {p:?}");
        }
    }

    #[test]
    fn validation_names_the_problem() {
        let bad = PipeNetwork::new(0.2, vec![SegmentSpec::Straight { length: 1.0 }]);
        assert!(bad.validate().unwrap_err().to_string().contains("diameter"));
        let bad = PipeNetwork::new(
            0.1,
            vec![SegmentSpec::Bend {
                radius_d: 1.0,
                direction_deg: 0.0,
            }],
        );
        assert!(bad.validate().unwrap_err().to_string().contains("straight"));
    }
}
