//! Which episode seeds are for what. A seed draws a dynamic scenario's network (and the
//! noise), so a figure measured on the seeds an agent was tuned or trained on says nothing
//! about networks it has not seen.

use std::ops::Range;

/// Seeds for developing and debugging agents by hand (the scripted expert's tuning, `pirate
/// eval` without `--seed`). No expectation and no published figure uses them.
pub const DEVELOPMENT: Range<u64> = 0..100;

/// Seeds for judging agents: every `[[expect]]` entry and every README figure. Nobody tunes
/// on them.
pub const EVALUATION: Range<u64> = 100..1000;

/// Training draws its episode seeds from here up (never below, so evaluation networks stay
/// unseen).
pub const TRAINING_FROM: u64 = 1000;

/// Which range `seed` belongs to, for messages.
pub fn purpose(seed: u64) -> &'static str {
    if DEVELOPMENT.contains(&seed) {
        "development"
    } else if EVALUATION.contains(&seed) {
        "evaluation"
    } else {
        "training"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ranges_follow_each_other_without_overlap() {
        assert_eq!(DEVELOPMENT.end, EVALUATION.start);
        assert_eq!(EVALUATION.end, TRAINING_FROM);
        assert_eq!(purpose(0), "development");
        assert_eq!(purpose(99), "development");
        assert_eq!(purpose(100), "evaluation");
        assert_eq!(purpose(999), "evaluation");
        assert_eq!(purpose(1000), "training");
    }
}
