//! [`RewardTerms`]: a step's (or an episode's) reward split by where it comes from, so that
//! training curves can show what an agent is paid for. The terms sum to the reward.

use rapier3d::math::Real;
use serde::{Deserialize, Serialize};
use std::ops::Add;

/// A reward split by term. The environment fills the first three; a training wrapper adds the
/// others (a skill stretch's shaping, goal bonus and failure penalty).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RewardTerms {
    /// Progress along the centreline, weighted.
    pub progress: Real,
    /// The clamping term (share of clamped Vs), weighted.
    pub clamping: Real,
    /// The camera-alignment term, weighted.
    pub camera: Real,
    /// Potential-based shaping, γΦ(s′) − Φ(s).
    pub shaping: Real,
    /// A bonus for reaching a goal.
    pub bonus: Real,
    /// A penalty for failing (or a master's cost per decision), as the (negative) reward it adds.
    pub penalty: Real,
}

impl RewardTerms {
    /// Names of the terms, in field order (the curve's column suffixes).
    pub const NAMES: [&'static str; 6] = [
        "progress", "clamping", "camera", "shaping", "bonus", "penalty",
    ];

    /// The terms in [`RewardTerms::NAMES`] order.
    pub fn values(&self) -> [Real; 6] {
        [
            self.progress,
            self.clamping,
            self.camera,
            self.shaping,
            self.bonus,
            self.penalty,
        ]
    }

    /// The reward: the sum of the terms.
    pub fn total(&self) -> Real {
        self.values().iter().sum()
    }

    /// Adds `other` term by term.
    pub fn add(&mut self, other: &RewardTerms) {
        self.progress += other.progress;
        self.clamping += other.clamping;
        self.camera += other.camera;
        self.shaping += other.shaping;
        self.bonus += other.bonus;
        self.penalty += other.penalty;
    }
}

/// Two rewards' terms together.
impl Add for RewardTerms {
    type Output = RewardTerms;

    fn add(mut self, other: RewardTerms) -> RewardTerms {
        RewardTerms::add(&mut self, &other);
        self
    }
}
