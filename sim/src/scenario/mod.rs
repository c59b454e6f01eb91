//! Scenarios: a pipe network (fixed or randomised), episode limits, the robot's start pose
//! and what agents are expected to reach, read from `scenarios/*.toml`.
//!
//! ```toml
//! name = "bend-1d"
//! description = "1 m straight, a sharp 90° bend left, 1 m straight"
//! diameter_mm = 100
//!
//! [[segments]]
//! type = "straight"
//! length = 1.0
//!
//! [[segments]]
//! type = "bend"
//! radius_d = 1
//! direction = "left"      # or direction_deg = 90
//!
//! [[segments]]
//! type = "straight"
//! length = 1.0
//! ```
//!
//! A dynamic scenario replaces `[[segments]]` with a `[generator]` table
//! ([`GeneratorSpec`]); [`Scenario::network`] then draws a network per seed.

mod bundled;
pub mod error;
pub mod generator;
pub mod schema;
pub mod seeds;
mod validate;

pub use bundled::{bundled, bundled_names, find};
pub use error::{ScenarioError, StartError};
pub use generator::{find_self_overlap, overlap_clearance, DraftProblem, GeneratorError};
pub use schema::{
    Direction, EpisodeSpec, Expectation, GeneratorSpec, RangeSpec, StartDraw, StartSpec,
    DEFAULT_MAX_STEPS, DEFAULT_START_S,
};

use crate::pipe::{PipeNetwork, SegmentShape, SegmentSpec};
use rapier3d::math::Real;
use std::path::Path;

/// Length of the robot (m): the start must leave this much pipe behind the front module.
pub const ROBOT_LENGTH_M: Real = 0.58;

/// A validated scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    /// Where it was read from (a file path, or `scenarios/NAME.toml` for bundled ones).
    pub source: String,
    /// Short identifier.
    pub name: String,
    /// One-line description.
    pub description: String,
    /// Nominal inner diameter (mm).
    pub diameter_mm: Real,
    /// Fixed or generated network.
    pub kind: ScenarioKind,
    /// Episode limits.
    pub episode: EpisodeSpec,
    /// Start pose of the robot's front module.
    pub start: StartSpec,
    /// Expected agent results (checked by the regression suite).
    pub expect: Vec<Expectation>,
}

/// Whether a scenario's network is fixed or drawn per seed.
#[derive(Clone, Debug, PartialEq)]
pub enum ScenarioKind {
    /// Fixed segments.
    Static {
        /// The segments, entry first.
        segments: Vec<SegmentSpec>,
    },
    /// Drawn from a generator for every seed.
    Dynamic(GeneratorSpec),
}

impl Scenario {
    /// Parses and validates a scenario from TOML text; `source_name` names it in errors.
    pub fn from_toml_str(source_name: &str, text: &str) -> Result<Self, ScenarioError> {
        validate::parse(source_name, text)
    }

    /// Reads, parses and validates a scenario file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, ScenarioError> {
        let path = path.as_ref();
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
            file: file.clone(),
            source,
        })?;
        Self::from_toml_str(&file, &text)
    }

    /// `"static"` or `"dynamic"`.
    pub fn kind_name(&self) -> &'static str {
        match self.kind {
            ScenarioKind::Static { .. } => "static",
            ScenarioKind::Dynamic(_) => "dynamic",
        }
    }

    /// Whether the network changes with the seed.
    pub fn is_dynamic(&self) -> bool {
        matches!(self.kind, ScenarioKind::Dynamic(_))
    }

    /// The network for episode seed `seed`: static scenarios ignore the seed; dynamic ones
    /// draw it reproducibly (same seed, same network) and never overlap themselves.
    ///
    /// # Panics
    /// If a dynamic generator cannot produce a non-overlapping network for this seed within
    /// [`generator::MAX_ATTEMPTS`] draws (loading checks this for the first seeds).
    pub fn network(&self, seed: u64) -> PipeNetwork {
        match &self.kind {
            ScenarioKind::Static { segments } => {
                PipeNetwork::new(self.diameter_mm / 1000.0, segments.clone())
            }
            ScenarioKind::Dynamic(g) => generator::generate(g, self.diameter_mm, seed)
                .unwrap_or_else(|e| panic!("scenario {}: {e}", self.name)),
        }
    }

    /// Where the robot's front module starts on `net` in episode `seed`, as an arclength
    /// from the entry (m).
    ///
    /// # Panics
    /// If the start does not fit `net` (see [`Scenario::check_start`]); never for networks
    /// returned by [`Scenario::network`] of a validated scenario.
    pub fn start_arclength(&self, net: &PipeNetwork, seed: u64) -> Real {
        self.start_at(net, self.start.draw(seed))
            .unwrap_or_else(|e| panic!("scenario {}: start: {e}", self.name))
    }

    /// Whether the start fits `net` for every seed: the named bend exists and the start lies
    /// in `[ROBOT_LENGTH_M, net.length()]` at both ends of its ranges.
    pub fn check_start(&self, net: &PipeNetwork) -> Result<(), StartError> {
        for draw in self.start.extremes() {
            self.start_at(net, draw)?;
        }
        Ok(())
    }

    /// The start arclength on `net` for one draw of the start's ranges, or why it does not fit.
    fn start_at(&self, net: &PipeNetwork, draw: StartDraw) -> Result<Real, StartError> {
        let s = match self.start.bend {
            None => draw.offset_m.unwrap_or(DEFAULT_START_S),
            Some(k) => {
                let Some((_, seg)) = net.bends().nth(k) else {
                    return Err(StartError::NoSuchBend {
                        bend: k,
                        bends: net.bends().count(),
                    });
                };
                seg.s_start + draw.bend_fraction * seg.length() + draw.offset_m.unwrap_or(0.0)
            }
        };
        if s < ROBOT_LENGTH_M - 1e-5 {
            return Err(StartError::TooNearEntry { s });
        }
        if s > net.length() + 1e-5 {
            return Err(StartError::BeyondEnd {
                s,
                length: net.length(),
            });
        }
        Ok(s)
    }

    /// One-line summary of the network: length and bends for static scenarios, the
    /// generator's ranges for dynamic ones.
    pub fn summary(&self) -> String {
        match &self.kind {
            ScenarioKind::Static { segments } => {
                let net = PipeNetwork::new(self.diameter_mm / 1000.0, segments.clone());
                let bends = net
                    .segments()
                    .iter()
                    .filter(|s| matches!(s.shape, SegmentShape::Bend { .. }))
                    .count();
                format!("{:.2} m, {}", net.length(), plural(bends, "bend"))
            }
            ScenarioKind::Dynamic(g) => {
                let diam = match &g.diameters_mm {
                    Some(d) => {
                        let lo = d.iter().copied().fold(Real::INFINITY, Real::min);
                        let hi = d.iter().copied().fold(Real::NEG_INFINITY, Real::max);
                        format!("D {lo}–{hi} mm")
                    }
                    None => format!("D {} mm", self.diameter_mm),
                };
                if g.bends.max == 0 {
                    let lo = g.lead_in_m.min + g.lead_out_m.min;
                    let hi = g.lead_in_m.max + g.lead_out_m.max;
                    format!("straight {} m, {diam}", RangeSpec { min: lo, max: hi })
                } else if g.bends.max == 1 {
                    format!("{} bend, {diam}", g.bends)
                } else {
                    format!("{} bends, spacing {} m, {diam}", g.bends, g.spacing_m)
                }
            }
        }
    }
}

/// `1 bend`, `3 bends`.
fn plural(n: usize, what: &str) -> String {
    if n == 1 {
        format!("{n} {what}")
    } else {
        format!("{n} {what}s")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const L_PIPE: &str = r#"
name = "l"
description = "test"
diameter_mm = 100
[[segments]]
type = "straight"
length = 1.0
[[segments]]
type = "bend"
radius_d = 2
direction = "up"
[[segments]]
type = "straight"
length = 1.0
"#;

    #[test]
    fn static_network_and_default_start() {
        let sc = Scenario::from_toml_str("l.toml", L_PIPE).unwrap();
        assert_eq!(sc.kind_name(), "static");
        let net = sc.network(7);
        assert_eq!(net, sc.network(8));
        assert!(net.validate().is_ok());
        assert!((sc.start_arclength(&net, 0) - DEFAULT_START_S).abs() < 1e-6);
        assert_eq!(sc.episode.max_steps, DEFAULT_MAX_STEPS);
        assert_eq!(sc.summary(), "2.31 m, 1 bend");
    }

    #[test]
    fn start_relative_to_a_bend() {
        let text = format!("{L_PIPE}\n[start]\nbend = 0\nbend_fraction = 0.5\noffset_m = -0.1\n");
        let sc = Scenario::from_toml_str("l.toml", &text).unwrap();
        let net = sc.network(0);
        let bend_len = 0.2 * std::f32::consts::FRAC_PI_2;
        let want = 1.0 + 0.5 * bend_len - 0.1;
        assert!((sc.start_arclength(&net, 0) - want).abs() < 1e-5);
    }

    #[test]
    fn a_start_range_is_drawn_per_seed_within_its_bounds() {
        let text =
            format!("{L_PIPE}\n[start]\nbend = 0\nbend_fraction = [0, 1]\noffset_m = [-0.3, 0]\n");
        let sc = Scenario::from_toml_str("l.toml", &text).unwrap();
        let net = sc.network(0);
        let bend_len = 0.2 * std::f32::consts::FRAC_PI_2;
        let starts: Vec<Real> = (0..50).map(|seed| sc.start_arclength(&net, seed)).collect();
        for (seed, s) in starts.iter().enumerate() {
            assert!(*s >= 1.0 - 0.3 - 1e-5 && *s <= 1.0 + bend_len + 1e-5, "{s}");
            assert_eq!(*s, sc.start_arclength(&net, seed as u64), "reproducible");
        }
        let (lo, hi) = starts
            .iter()
            .fold((Real::MAX, Real::MIN), |(a, b), s| (a.min(*s), b.max(*s)));
        assert!(hi - lo > 0.2, "starts spread over {lo}..{hi}");
        let too_early = format!("{L_PIPE}\n[start]\nbend = 0\noffset_m = [-0.5, 0]\n");
        let err = Scenario::from_toml_str("l.toml", &too_early).unwrap_err();
        assert_eq!(err.field_path(), Some("start.offset_m"), "{err}");
    }

    #[test]
    fn start_too_close_to_the_entry_is_an_error() {
        let text = format!("{L_PIPE}\n[start]\noffset_m = 0.3\n");
        let err = Scenario::from_toml_str("l.toml", &text).unwrap_err();
        assert_eq!(err.field_path(), Some("start.offset_m"), "{err}");
        assert!(err.to_string().starts_with("l.toml: start"), "{err}");
    }
}
