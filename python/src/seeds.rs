//! [`SeedStream`]: the seed of every episode of one environment. `reset(seed=s)` runs the
//! Rust environment's `reset(s)` (so seed `s` is the network `pirate eval --seed s` sees);
//! a reset without a seed, and every automatic reset of a vector env, takes the next seed
//! of the stream the last given seed started, derived as the Rust trainer derives its
//! episode seeds (`pirate_learn::vec_env::episode_seed`: at least 1000, away from the
//! evaluation seeds). A stream never given a seed starts from OS entropy.

use std::hash::{BuildHasher, Hasher};

use pirate_learn::vec_env::episode_seed;

/// The seeds of one environment's episodes.
#[derive(Clone, Debug, Default)]
pub struct SeedStream {
    base: Option<u64>,
    episode: u64,
}

impl SeedStream {
    /// The seed of the next episode: `seed` itself (which also restarts the stream), or the
    /// stream's next seed.
    pub fn next(&mut self, seed: Option<u64>) -> u64 {
        match seed {
            Some(s) => {
                self.base = Some(s);
                self.episode = 0;
                s
            }
            None => {
                let base = *self.base.get_or_insert_with(entropy);
                self.episode += 1;
                episode_seed(base, 0, 0, self.episode)
            }
        }
    }
}

/// 64 bits from the randomly keyed hasher the standard library seeds from the OS.
fn entropy() -> u64 {
    std::collections::hash_map::RandomState::new()
        .build_hasher()
        .finish()
}
