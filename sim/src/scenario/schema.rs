//! The TOML schema of scenario files, as read by serde.
//!
//! These types mirror the file one to one; [`super::validate`] checks their ranges and turns
//! them into a [`super::Scenario`]. Every table denies unknown keys.

use rapier3d::math::Real;
use serde::de::{self, Deserializer, SeqAccess, Visitor};
use serde::Deserialize;
use std::fmt;
use std::marker::PhantomData;

/// The whole scenario file.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Short identifier, e.g. `bend-1d`.
    pub name: String,
    /// One line describing the scenario.
    pub description: String,
    /// Inner pipe diameter in millimetres (80..=125).
    pub diameter_mm: Real,
    /// Fixed segments (static scenario). Exactly one of `segments` and `generator` is given.
    pub segments: Option<Vec<SegmentEntry>>,
    /// Random network generator (dynamic scenario).
    pub generator: Option<GeneratorSpec>,
    /// Episode limits.
    #[serde(default)]
    pub episode: EpisodeSpec,
    /// Where the robot starts.
    #[serde(default)]
    pub start: StartSpec,
    /// Expected results of agents, for regression tests.
    #[serde(default)]
    pub expect: Vec<Expectation>,
}

/// The kind of a segment entry (`type = "straight"` or `type = "bend"`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SegmentKind {
    /// A straight pipe; needs `length`.
    Straight,
    /// A 90° bend; needs `radius_d` and one of `direction` / `direction_deg`.
    Bend,
}

/// One `[[segments]]` entry as written in the file.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SegmentEntry {
    /// Segment type.
    #[serde(rename = "type")]
    pub kind: SegmentKind,
    /// Centerline length of a straight (m).
    pub length: Option<Real>,
    /// Bend radius as a multiple of D (1..=4).
    pub radius_d: Option<Real>,
    /// Bend direction in degrees (0 up, 90 left, 180 down, 270 right).
    pub direction_deg: Option<Real>,
    /// Bend direction by name (`"up"`, `"down"`, `"left"`, `"right"`) or degrees.
    pub direction: Option<Direction>,
}

/// A bend direction: a roll angle about the pipe axis in degrees (0 up, 90 left, 180 down,
/// 270 right). In files it is either one of those names or a number of degrees.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Direction(pub Real);

impl Direction {
    /// The named directions and their angles.
    pub const NAMED: [(&'static str, Real); 4] = [
        ("up", 0.0),
        ("left", 90.0),
        ("down", 180.0),
        ("right", 270.0),
    ];

    /// The angle in degrees.
    pub fn deg(self) -> Real {
        self.0
    }

    /// Parses a direction name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::NAMED
            .iter()
            .find(|(n, _)| n.eq_ignore_ascii_case(name))
            .map(|&(_, d)| Direction(d))
    }
}

impl<'de> Deserialize<'de> for Direction {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = Direction;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a direction: \"up\", \"down\", \"left\", \"right\" or degrees")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Direction, E> {
                Direction::from_name(v).ok_or_else(|| {
                    E::custom(format!(
                        "unknown direction `{v}`, expected up, down, left, right or a number of degrees"
                    ))
                })
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Direction, E> {
                Ok(Direction(v as Real))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Direction, E> {
                Ok(Direction(v as Real))
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Direction, E> {
                Ok(Direction(v as Real))
            }
        }
        d.deserialize_any(V)
    }
}

/// A closed range `[min, max]`; in files either a single number (min = max) or a pair.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RangeSpec<T> {
    /// Lower bound (inclusive).
    pub min: T,
    /// Upper bound (inclusive).
    pub max: T,
}

impl<T: Copy> RangeSpec<T> {
    /// A range holding a single value.
    pub fn fixed(v: T) -> Self {
        Self { min: v, max: v }
    }
}

impl<T: Copy + Default> Default for RangeSpec<T> {
    fn default() -> Self {
        Self::fixed(T::default())
    }
}

impl<T: fmt::Display + PartialEq> fmt::Display for RangeSpec<T> {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        if self.min == self.max {
            write!(f, "{}", self.min)
        } else {
            write!(f, "{}–{}", self.min, self.max)
        }
    }
}

impl<'de, T: Deserialize<'de> + Copy> Deserialize<'de> for RangeSpec<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<T>(PhantomData<T>);
        impl<'de, T: Deserialize<'de> + Copy> Visitor<'de> for V<T> {
            type Value = RangeSpec<T>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number or a [min, max] pair")
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Self::Value, E> {
                T::deserialize(de::value::I64Deserializer::<E>::new(v)).map(RangeSpec::fixed)
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Self::Value, E> {
                T::deserialize(de::value::U64Deserializer::<E>::new(v)).map(RangeSpec::fixed)
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Self::Value, E> {
                T::deserialize(de::value::F64Deserializer::<E>::new(v)).map(RangeSpec::fixed)
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
                let pair_err = || de::Error::custom("expected a number or a [min, max] pair");
                let min: T = seq.next_element()?.ok_or_else(pair_err)?;
                let max: T = seq.next_element()?.ok_or_else(pair_err)?;
                if seq.next_element::<de::IgnoredAny>()?.is_some() {
                    return Err(pair_err());
                }
                Ok(RangeSpec { min, max })
            }
        }
        d.deserialize_any(V(PhantomData))
    }
}

/// `[generator]`: how a dynamic scenario draws a network from a seed.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GeneratorSpec {
    /// Number of bends (inclusive range).
    pub bends: RangeSpec<u32>,
    /// Length of the straight between two bends (m).
    #[serde(default = "default_spacing")]
    pub spacing_m: RangeSpec<Real>,
    /// Length of the first straight (m).
    #[serde(default = "default_lead")]
    pub lead_in_m: RangeSpec<Real>,
    /// Length of the last straight (m).
    #[serde(default = "default_lead")]
    pub lead_out_m: RangeSpec<Real>,
    /// Bend radii to choose from, as multiples of D.
    #[serde(default = "default_radii")]
    pub radii_d: Vec<Real>,
    /// Bend directions to choose from.
    #[serde(default = "default_directions")]
    pub directions: Vec<Direction>,
    /// Directions to choose the first bend's from, when it should differ from the others'
    /// (e.g. `["up"]`, so that the second bend is always met climbing); `directions` if absent.
    pub first_directions: Option<Vec<Direction>>,
    /// Inner diameters to choose from (mm); the scenario's `diameter_mm` when absent.
    pub diameters_mm: Option<Vec<Real>>,
}

fn default_spacing() -> RangeSpec<Real> {
    RangeSpec { min: 0.5, max: 1.0 }
}
fn default_lead() -> RangeSpec<Real> {
    RangeSpec::fixed(1.0)
}
fn default_radii() -> Vec<Real> {
    vec![1.0, 2.0]
}
fn default_directions() -> Vec<Direction> {
    Direction::NAMED
        .iter()
        .map(|&(_, d)| Direction(d))
        .collect()
}

/// Default episode step limit (50 ms control steps: 200 s of simulated time).
pub const DEFAULT_MAX_STEPS: u32 = 4000;

/// `[episode]`: episode limits.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EpisodeSpec {
    /// Truncate the episode after this many control steps.
    #[serde(default = "default_max_steps")]
    pub max_steps: u32,
}

fn default_max_steps() -> u32 {
    DEFAULT_MAX_STEPS
}

impl Default for EpisodeSpec {
    fn default() -> Self {
        Self {
            max_steps: DEFAULT_MAX_STEPS,
        }
    }
}

/// Start arclength used when `[start]` names no bend and gives no `offset_m` (m): the whole
/// 0.55 m robot is inside the pipe, with 5 cm to spare.
pub const DEFAULT_START_S: Real = 0.6;

/// `[start]`: where the robot's front module starts.
///
/// Without `bend`, the start arclength is `offset_m` (default [`DEFAULT_START_S`]) from the
/// entry. With `bend = k`, it is the entry of the k-th bend plus `bend_fraction` of that
/// bend's arclength plus `offset_m` (default 0, may be negative). `bend_fraction` and
/// `offset_m` are a number or a `[min, max]` range, drawn per episode seed ([`Self::draw`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartSpec {
    /// Index into the network's bends (0 = first bend).
    pub bend: Option<usize>,
    /// Fraction (0..=1) of the bend's arclength.
    #[serde(default)]
    pub bend_fraction: RangeSpec<Real>,
    /// Added arclength (m), may be negative.
    pub offset_m: Option<RangeSpec<Real>>,
    /// Robot roll about the pipe axis (degrees).
    #[serde(default)]
    pub roll_deg: Real,
}

/// A start's bend fraction and offset, as drawn for one episode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StartDraw {
    /// Fraction of the named bend's arclength.
    pub bend_fraction: Real,
    /// Added arclength (m), if the scenario gives one.
    pub offset_m: Option<Real>,
}

impl StartSpec {
    /// The bend fraction and offset of episode `seed`: uniform in their ranges, from a
    /// random stream of that seed's own (not the network's, so a dynamic scenario draws the
    /// same network with or without a drawn start).
    pub fn draw(&self, seed: u64) -> StartDraw {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x5354_4152_5421);
        let mut pick = |r: RangeSpec<Real>| {
            if r.min >= r.max {
                r.min
            } else {
                rng.random_range(r.min..=r.max)
            }
        };
        StartDraw {
            bend_fraction: pick(self.bend_fraction),
            offset_m: self.offset_m.map(pick),
        }
    }

    /// The draws at the ends of the ranges: a start that fits for all of them fits for
    /// every seed, since the start arclength grows with both.
    pub fn extremes(&self) -> [StartDraw; 2] {
        [
            StartDraw {
                bend_fraction: self.bend_fraction.min,
                offset_m: self.offset_m.map(|o| o.min),
            },
            StartDraw {
                bend_fraction: self.bend_fraction.max,
                offset_m: self.offset_m.map(|o| o.max),
            },
        ]
    }
}

/// One `[[expect]]` entry: what an agent should reach on this scenario.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Expectation {
    /// Agent (policy) name.
    pub agent: String,
    /// Whether the agent reaches the end point.
    pub success: Option<bool>,
    /// Lower bound on the distance travelled along the centerline (m).
    pub min_distance_m: Option<Real>,
    /// Upper bound on the distance travelled along the centerline (m).
    pub max_distance_m: Option<Real>,
    /// Lower bound on the fraction of successful episodes (0..=1).
    pub min_success_rate: Option<Real>,
    /// Number of episodes (seeds) to run, for dynamic scenarios.
    pub episodes: Option<u32>,
    /// Seed of the first episode (the others follow it); default the first evaluation seed.
    /// The seeds must all be evaluation seeds ([`super::seeds::EVALUATION`]).
    pub first_seed: Option<u64>,
}

impl Expectation {
    /// The seeds the entry runs: `first_seed` (default the first evaluation seed) and the
    /// `episodes − 1` after it.
    pub fn seeds(&self) -> std::ops::Range<u64> {
        let first = self.first_seed.unwrap_or(super::seeds::EVALUATION.start);
        first..first + u64::from(self.episodes.unwrap_or(1))
    }
}
