//! Exploration noise held over several control steps ([`PpoConfig::noise_hold`]): a
//! continuous policy acts `μ + σz` with one standard normal draw `z` per env kept for a few
//! steps instead of drawn every step, so that a sustained deviation from the mean (a J3 turn
//! held, a V kept opening) is explored; white noise every step is averaged away by the
//! servos. Each step's action keeps the policy's Gaussian density, which PPO's ratio uses.
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

#[cfg(doc)]
use super::config::PpoConfig;

/// One env's held draw: the standard normal `z` of every action component, and how many more
/// steps it is used for (0: draw again at the next step).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct HeldNoise {
    /// The draw, one value per action component.
    pub z: Vec<f32>,
    /// Steps it is still used for.
    pub left: u32,
}

impl HeldNoise {
    /// The draw for this step: the held one while it lasts, else `width` fresh values from
    /// `rng`, then held for `hold` steps in all.
    pub fn next(&mut self, rng: &mut ChaCha8Rng, width: usize, hold: u32) -> Vec<f32> {
        if self.left == 0 || self.z.len() != width {
            self.z = (0..width).map(|_| StandardNormal.sample(rng)).collect();
            self.left = hold.max(1);
        }
        self.left -= 1;
        self.z.clone()
    }

    /// Drops the draw at an episode's end: the next episode starts with a fresh one.
    pub fn end_episode(&mut self) {
        self.left = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn a_draw_is_held_for_its_steps_and_dropped_at_an_episode_end() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut h = HeldNoise::default();
        let first: Vec<Vec<f32>> = (0..3).map(|_| h.next(&mut rng, 4, 3)).collect();
        assert!(first.iter().all(|z| *z == first[0]), "held for 3 steps");
        let second = h.next(&mut rng, 4, 3);
        assert_ne!(second, first[0], "then drawn again");
        h.end_episode();
        let third = h.next(&mut rng, 4, 3);
        assert_ne!(third, second, "an episode end draws again");
        let mut white = HeldNoise::default();
        let a = white.next(&mut rng, 4, 1);
        assert_ne!(a, white.next(&mut rng, 4, 1), "a hold of 1 is white noise");
    }
}
