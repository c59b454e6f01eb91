//! Random pipe networks for dynamic scenarios, and the self-overlap check.
//!
//! A seed fully determines the network: a `ChaCha8Rng` seeded with it draws the diameter,
//! the number of bends, the lead-in, then per bend its radius and direction and the straight
//! before it, and finally the lead-out. Drafts that overlap themselves are rejected and the
//! same generator keeps drawing, so the result is still a function of the seed alone.

use super::schema::{GeneratorSpec, RangeSpec};
use crate::pipe::{NetworkError, PipeNetwork, SegmentShape, SegmentSpec};
use rand::seq::IndexedRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rapier3d::math::{Real, Vector};
use std::f32::consts::FRAC_PI_2;

/// Drafts drawn per seed before giving up on a non-overlapping network.
pub const MAX_ATTEMPTS: usize = 1000;

/// Centerline sampling step of the overlap check (m).
pub const SAMPLE_STEP_M: Real = 0.02;

/// Smallest allowed distance between the centerlines of non-adjacent parts of a network
/// with inner diameter `diameter` (m): 1.5·D.
pub fn overlap_clearance(diameter: Real) -> Real {
    1.5 * diameter
}

fn draw(rng: &mut ChaCha8Rng, r: RangeSpec<Real>) -> Real {
    if r.min >= r.max {
        r.min
    } else {
        rng.random_range(r.min..=r.max)
    }
}

/// Why a generator drew no network.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum GeneratorError {
    /// `diameters_mm` is an empty list.
    #[error("no diameters to choose from")]
    NoDiameters,
    /// `radii_d` is an empty list.
    #[error("no radii to choose from")]
    NoRadii,
    /// `directions` is an empty list.
    #[error("no directions to choose from")]
    NoDirections,
    /// Every draft was invalid or overlapped itself.
    #[error("no valid network for seed {seed} in {MAX_ATTEMPTS} draws (last: {last})")]
    Exhausted {
        /// The seed.
        seed: u64,
        /// What was wrong with the last draft.
        last: DraftProblem,
    },
}

/// What was wrong with a drafted network.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum DraftProblem {
    /// The draft breaks a network rule.
    #[error(transparent)]
    Invalid(#[from] NetworkError),
    /// Two non-adjacent segments come too close (see [`find_self_overlap`]).
    #[error("segments {0} and {1} overlap")]
    Overlap(usize, usize),
}

/// Draws the network of `seed` from generator `g`; `diameter_mm` is used when the generator
/// lists no diameters. Fails only if [`MAX_ATTEMPTS`] drafts all overlap or are invalid.
pub fn generate(
    g: &GeneratorSpec,
    diameter_mm: Real,
    seed: u64,
) -> Result<PipeNetwork, GeneratorError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut outcome = draft(g, diameter_mm, &mut rng)?;
    for _ in 1..MAX_ATTEMPTS {
        if outcome.is_ok() {
            break;
        }
        outcome = draft(g, diameter_mm, &mut rng)?;
    }
    outcome.map_err(|last| GeneratorError::Exhausted { seed, last })
}

/// Draws one network from `rng`: the network, or what is wrong with it (outer error: the
/// generator has nothing to draw from).
fn draft(
    g: &GeneratorSpec,
    diameter_mm: Real,
    rng: &mut ChaCha8Rng,
) -> Result<Result<PipeNetwork, DraftProblem>, GeneratorError> {
    let d_mm = match &g.diameters_mm {
        Some(ds) => *ds.choose(rng).ok_or(GeneratorError::NoDiameters)?,
        None => diameter_mm,
    };
    let n_bends = rng.random_range(g.bends.min..=g.bends.max);
    let mut specs = Vec::with_capacity(2 * n_bends as usize + 1);
    let lead_in = draw(rng, g.lead_in_m);
    specs.push(SegmentSpec::Straight { length: lead_in });
    for i in 0..n_bends {
        if i > 0 {
            let length = draw(rng, g.spacing_m);
            specs.push(SegmentSpec::Straight { length });
        }
        let radius_d = *g.radii_d.choose(rng).ok_or(GeneratorError::NoRadii)?;
        let choices = match &g.first_directions {
            Some(first) if i == 0 => first,
            _ => &g.directions,
        };
        let direction = *choices.choose(rng).ok_or(GeneratorError::NoDirections)?;
        specs.push(SegmentSpec::Bend {
            radius_d,
            direction_deg: direction.deg(),
        });
    }
    let lead_out = draw(rng, g.lead_out_m);
    if n_bends == 0 {
        // A single straight pipe: lead-in and lead-out merge.
        specs[0] = SegmentSpec::Straight {
            length: lead_in + lead_out,
        };
    } else {
        specs.push(SegmentSpec::Straight { length: lead_out });
    }
    let net = PipeNetwork::new(d_mm / 1000.0, specs);
    if let Err(e) = net.validate() {
        return Ok(Err(DraftProblem::Invalid(e)));
    }
    Ok(match find_self_overlap(&net) {
        None => Ok(net),
        Some((a, b)) => Err(DraftProblem::Overlap(a, b)),
    })
}

/// Finds two non-adjacent segments of `net` whose centerlines come closer than
/// [`overlap_clearance`], sampling every [`SAMPLE_STEP_M`] at most.
///
/// Samples are only compared when they lie on segments at least two apart *and* at least
/// `2·D + π/2·R_max` apart along the centerline (R_max the largest bend radius), so that the
/// straights on either side of a single bend, which approach each other to √2·R at the
/// bend's corner, do not count as an overlap.
pub fn find_self_overlap(net: &PipeNetwork) -> Option<(usize, usize)> {
    let clearance = overlap_clearance(net.diameter);
    let r_max = net
        .segments()
        .iter()
        .map(|s| match s.shape {
            SegmentShape::Bend { radius } => radius,
            SegmentShape::Straight { .. } => 0.0,
        })
        .fold(0.0, Real::max);
    let min_gap = 2.0 * net.diameter + FRAC_PI_2 * r_max;
    let mut samples: Vec<(usize, Real, Vector)> = Vec::new();
    for (i, seg) in net.segments().iter().enumerate() {
        let n = (seg.length() / SAMPLE_STEP_M).ceil().max(1.0) as usize;
        for k in 0..=n {
            let s = seg.length() * k as Real / n as Real;
            samples.push((i, seg.s_start + s, seg.frame_at(s).origin));
        }
    }
    let c2 = clearance * clearance;
    for (a, &(ia, sa, pa)) in samples.iter().enumerate() {
        for &(ib, sb, pb) in &samples[a + 1..] {
            if ib < ia + 2 || sb - sa < min_gap {
                continue;
            }
            if (pa - pb).length_squared() < c2 {
                return Some((ia, ib));
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::schema::Direction;

    fn spec() -> GeneratorSpec {
        GeneratorSpec {
            bends: RangeSpec { min: 3, max: 5 },
            spacing_m: RangeSpec { min: 0.5, max: 1.0 },
            lead_in_m: RangeSpec::fixed(1.0),
            lead_out_m: RangeSpec::fixed(1.0),
            radii_d: vec![1.0, 2.0],
            directions: Direction::NAMED
                .iter()
                .map(|&(_, d)| Direction(d))
                .collect(),
            first_directions: None,
            diameters_mm: None,
        }
    }

    #[test]
    fn first_directions_choose_the_first_bend_only() {
        let up = Direction::NAMED
            .iter()
            .find(|&&(name, _)| name == "up")
            .map(|&(_, d)| Direction(d))
            .unwrap();
        let g = GeneratorSpec {
            first_directions: Some(vec![up]),
            ..spec()
        };
        let mut later_not_up = 0;
        for seed in 0..20 {
            let net = generate(&g, 100.0, seed).unwrap();
            let dirs: Vec<Real> = net
                .specs
                .iter()
                .filter_map(|s| match *s {
                    SegmentSpec::Bend { direction_deg, .. } => Some(direction_deg),
                    SegmentSpec::Straight { .. } => None,
                })
                .collect();
            assert_eq!(dirs[0], up.deg(), "seed {seed}");
            later_not_up += dirs[1..].iter().filter(|&&d| d != up.deg()).count();
        }
        assert!(
            later_not_up > 0,
            "the other bends still draw from `directions`"
        );
    }

    #[test]
    fn same_seed_same_network_and_valid() {
        let g = spec();
        for seed in 0..20 {
            let a = generate(&g, 100.0, seed).unwrap();
            assert_eq!(a, generate(&g, 100.0, seed).unwrap());
            assert!(a.validate().is_ok());
            assert!(find_self_overlap(&a).is_none());
            let bends = a.bends().count();
            assert!((3..=5).contains(&bends), "{bends}");
        }
        assert_ne!(
            generate(&g, 100.0, 1).unwrap(),
            generate(&g, 100.0, 2).unwrap()
        );
    }

    #[test]
    fn a_single_bend_is_no_overlap_but_a_loop_is() {
        let bend = |d: Real| SegmentSpec::Bend {
            radius_d: 1.0,
            direction_deg: d,
        };
        let st = |l: Real| SegmentSpec::Straight { length: l };
        let l_pipe = PipeNetwork::new(0.1, vec![st(1.0), bend(0.0), st(1.0)]);
        assert_eq!(find_self_overlap(&l_pipe), None);
        // Four left turns around a 0.4 m square close the loop onto the entry straight.
        let square = PipeNetwork::new(
            0.1,
            vec![
                st(1.0),
                bend(90.0),
                st(0.4),
                bend(90.0),
                st(0.4),
                bend(90.0),
                st(0.4),
                bend(90.0),
                st(1.0),
            ],
        );
        assert!(find_self_overlap(&square).is_some());
    }

    #[test]
    fn zero_bends_is_one_straight_in_range() {
        let g = GeneratorSpec {
            bends: RangeSpec::fixed(0),
            lead_in_m: RangeSpec {
                min: 0.75,
                max: 1.5,
            },
            lead_out_m: RangeSpec {
                min: 0.75,
                max: 1.5,
            },
            diameters_mm: Some(vec![80.0, 125.0]),
            ..spec()
        };
        for seed in 0..20 {
            let net = generate(&g, 100.0, seed).unwrap();
            assert_eq!(net.segments().len(), 1);
            assert!((1.5..=3.0).contains(&net.length()), "{}", net.length());
            assert!(net.diameter == 0.08 || net.diameter == 0.125);
        }
    }
}
