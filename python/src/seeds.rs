//! [`SeedStream`]: the task and part of every episode of one environment. `reset(seed=s)`
//! runs the Rust environment's `reset(s)` (so seed `s` is the network `pirate eval --seed s`
//! sees); a reset without a seed, and every automatic reset of a vector env, takes the next
//! episode of the stream the last given seed started, as the Rust trainer numbers its
//! episodes (`pirate_learn::vec_env`): the next part of the current task while its parts last
//! (a skill env on stretches has several per task), then the next task, its seed derived as
//! `pirate_learn::vec_env::episode_seed` derives it (at least 1000, away from the evaluation
//! seeds). A stream never given a seed starts from OS entropy.

use std::hash::{BuildHasher, Hasher};

use pirate_learn::vec_env::episode_seed;

/// The episodes of one environment: their tasks' seeds and parts.
#[derive(Clone, Debug, Default)]
pub struct SeedStream {
    base: Option<u64>,
    /// The seed given to the last `next(Some(_))`: the task of the stream's first parts.
    first: Option<u64>,
    episode: u64,
}

impl SeedStream {
    /// The task seed and part of the next episode, for an env with `per_task` parts per task
    /// (1 for one episode per task): `(seed, 0)` for a given `seed` (which also restarts the
    /// stream), or the stream's next episode.
    pub fn next(&mut self, seed: Option<u64>, per_task: u64) -> (u64, u64) {
        if let Some(s) = seed {
            (self.base, self.first, self.episode) = (Some(s), Some(s), 0);
            return (s, 0);
        }
        let base = *self.base.get_or_insert_with(entropy);
        self.episode += 1;
        let per_task = per_task.max(1);
        let (task, part) = (self.episode / per_task, self.episode % per_task);
        let seed = match (task, self.first) {
            (0, Some(first)) => first,
            _ => episode_seed(base, 0, 0, task),
        };
        (seed, part)
    }
}

/// 64 bits from the randomly keyed hasher the standard library seeds from the OS.
fn entropy() -> u64 {
    std::collections::hash_map::RandomState::new()
        .build_hasher()
        .finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_part_per_task_gives_each_reset_a_new_task() {
        let mut stream = SeedStream::default();
        assert_eq!(stream.next(Some(7), 1), (7, 0));
        let (a, b) = (stream.next(None, 1), stream.next(None, 1));
        assert_eq!(a, (episode_seed(7, 0, 0, 1), 0));
        assert_eq!(b, (episode_seed(7, 0, 0, 2), 0));
    }

    #[test]
    fn parts_of_a_task_come_in_order_before_the_next_task() {
        let mut stream = SeedStream::default();
        let seen: Vec<_> = std::iter::once(stream.next(Some(7), 3))
            .chain((0..5).map(|_| stream.next(None, 3)))
            .collect();
        let next = episode_seed(7, 0, 0, 1);
        assert_eq!(
            seen,
            [(7, 0), (7, 1), (7, 2), (next, 0), (next, 1), (next, 2)]
        );
        assert_eq!(
            stream.next(Some(7), 3),
            (7, 0),
            "a given seed restarts the stream"
        );
    }
}
