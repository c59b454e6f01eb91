//! Where an episode ended and which bends it took: what a failing seed reports, and what the
//! per-bend-kind summary of an evaluation counts.

use crate::scripted::sensing::enters_climbing;
use pirate_sim::pipe::{direction_name, PipeNetwork, SegmentShape};
use pirate_sim::scenario::ROBOT_LENGTH_M;
use rapier3d::math::Real;
use serde::Serialize;

/// A kind of bend: its direction (relative to the pipe before it), radius, and whether it is
/// entered climbing.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BendKind {
    /// Direction name (`up`, `down`, `left`, `right`) or degrees (`45°`).
    pub direction: String,
    /// Bend radius as a multiple of the pipe's inner diameter.
    pub radius_d: Real,
    /// Whether the bend is entered climbing, out of steeply rising pipe
    /// ([`enters_climbing`]): the rules take it by Clamp Drive, over the top.
    pub climbing: bool,
}

impl BendKind {
    /// The label of the kind, e.g. `left 2D` or `right 1D climbing`.
    pub fn label(&self) -> String {
        format!(
            "{} {}D{}",
            self.direction,
            (self.radius_d * 100.0).round() / 100.0,
            if self.climbing { " climbing" } else { "" }
        )
    }
}

/// A place in the network: a segment, and what kind of bend it is if it is one.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Place {
    /// Index of the segment, entry first.
    pub segment: usize,
    /// `straight` or `bend`.
    pub kind: &'static str,
    /// The bend's kind, for a bend.
    pub bend: Option<BendKind>,
}

/// How the robot fared at one bend it reached.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BendOutcome {
    /// Index of the bend's segment.
    pub segment: usize,
    /// Its kind.
    pub kind: BendKind,
    /// Whether the whole robot got through: its front a robot's length past the bend's exit,
    /// or the end point reached.
    pub passed: bool,
}

fn bend_kind(net: &PipeNetwork, segment: usize) -> Option<BendKind> {
    let seg = net.segments().get(segment)?;
    match seg.shape {
        SegmentShape::Bend { radius } => Some(BendKind {
            direction: direction_name(seg.direction_deg.unwrap_or(0.0)),
            radius_d: radius / net.diameter,
            climbing: enters_climbing(seg),
        }),
        SegmentShape::Straight { .. } => None,
    }
}

/// The segment the front module's arclength `progress` lies in.
pub fn place(net: &PipeNetwork, progress: Real) -> Place {
    let segment = net.segment_at(progress);
    let bend = bend_kind(net, segment);
    Place {
        segment,
        kind: if bend.is_some() { "bend" } else { "straight" },
        bend,
    }
}

/// Every bend the front module reached in an episode whose furthest progress was
/// `furthest`, and whether the robot got through it.
pub fn bends_reached(net: &PipeNetwork, furthest: Real, success: bool) -> Vec<BendOutcome> {
    net.bends()
        .filter(|(_, seg)| furthest >= seg.s_start)
        .filter_map(|(segment, seg)| {
            Some(BendOutcome {
                segment,
                kind: bend_kind(net, segment)?,
                passed: success || furthest >= seg.s_end() + ROBOT_LENGTH_M,
            })
        })
        .collect()
}

/// Attempts and passes of one bend kind over an evaluation.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BendTally {
    /// The kind's label ([`BendKind::label`]).
    pub kind: String,
    /// Bends of this kind the robot reached.
    pub attempts: u32,
    /// Of those, the ones it got through.
    pub passed: u32,
}

/// Attempts and passes per bend kind over `outcomes`, ordered by label.
pub fn tally<'a>(outcomes: impl IntoIterator<Item = &'a BendOutcome>) -> Vec<BendTally> {
    let mut by_kind = std::collections::BTreeMap::<String, (u32, u32)>::new();
    for b in outcomes {
        let entry = by_kind.entry(b.kind.label()).or_default();
        entry.0 += 1;
        entry.1 += u32::from(b.passed);
    }
    by_kind
        .into_iter()
        .map(|(kind, (attempts, passed))| BendTally {
            kind,
            attempts,
            passed,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use pirate_sim::pipe::SegmentSpec;

    fn net() -> PipeNetwork {
        PipeNetwork::new(
            0.1,
            vec![
                SegmentSpec::Straight { length: 1.0 },
                SegmentSpec::Bend {
                    radius_d: 2.0,
                    direction_deg: 90.0,
                },
                SegmentSpec::Straight { length: 1.0 },
                SegmentSpec::Bend {
                    radius_d: 1.0,
                    direction_deg: 45.0,
                },
                SegmentSpec::Straight { length: 1.0 },
            ],
        )
    }

    #[test]
    fn places_name_the_segment_and_its_bend() {
        let n = net();
        assert_eq!(place(&n, 0.5).kind, "straight");
        let p = place(&n, 1.1);
        assert_eq!((p.segment, p.kind), (1, "bend"));
        assert_eq!(p.bend.unwrap().label(), "left 2D");
    }

    #[test]
    fn a_bend_is_passed_when_the_whole_robot_is_through() {
        let n = net();
        let first_exit = n.segments()[1].s_end();
        assert!(bends_reached(&n, 0.9, false).is_empty());
        let stuck = bends_reached(&n, first_exit + 0.1, false);
        assert_eq!(stuck.len(), 1);
        assert!(!stuck[0].passed);
        let through = bends_reached(&n, first_exit + ROBOT_LENGTH_M + 0.01, false);
        assert!(through[0].passed);
        let done = bends_reached(&n, n.length(), true);
        assert_eq!(done.len(), 2);
        assert!(done.iter().all(|b| b.passed));
        assert_eq!(done[1].kind.label(), "45° 1D");
    }

    #[test]
    fn tallies_count_attempts_and_passes_per_kind() {
        let n = net();
        let first_exit = n.segments()[1].s_end();
        let mut all = bends_reached(&n, n.length(), true);
        all.extend(bends_reached(&n, first_exit + 0.1, false));
        let t = tally(&all);
        assert_eq!(t.len(), 2);
        assert_eq!(
            (t[0].kind.as_str(), t[0].attempts, t[0].passed),
            ("45° 1D", 1, 1)
        );
        assert_eq!(
            (t[1].kind.as_str(), t[1].attempts, t[1].passed),
            ("left 2D", 2, 1)
        );
    }

    #[test]
    fn a_bend_out_of_a_vertical_climb_is_its_own_kind() {
        let bend = |direction_deg| SegmentSpec::Bend {
            radius_d: 1.0,
            direction_deg,
        };
        let st = || SegmentSpec::Straight { length: 1.0 };
        // Up (into a vertical climb), then right over the top, then right again, level.
        let n = PipeNetwork::new(
            0.1,
            vec![st(), bend(0.0), st(), bend(270.0), st(), bend(270.0), st()],
        );
        let labels: Vec<String> = bends_reached(&n, n.length(), true)
            .iter()
            .map(|b| b.kind.label())
            .collect();
        assert_eq!(labels, ["up 1D", "right 1D climbing", "right 1D"]);
    }
}
