//! [`VecCore`]: `n` environments stepped together on a rayon pool of Rust threads (the GIL is
//! released by the caller), with Gymnasium 1.x's default autoreset mode, `NEXT_STEP`: a
//! sub-env whose episode ended in step t returns that episode's last observation in step t;
//! in step t+1 it is reset instead of stepped (its action is ignored) and returns the new
//! episode's first observation with reward 0, `terminated` and `truncated` false, and the
//! reset's info.

use rayon::prelude::*;
use rayon::ThreadPool;

use crate::core::{Core, Transition};
use crate::error::{Error, Fallible};
use crate::spec::EnvSpec;

/// Environments stepped in parallel.
pub struct VecCore {
    cores: Vec<Core>,
    autoreset: Vec<bool>,
    started: bool,
    pool: Option<ThreadPool>,
}

impl VecCore {
    /// `n` environments of `spec`, stepped on `threads` threads (1: on the caller's thread).
    pub fn new(spec: &EnvSpec, n: usize, threads: usize) -> Fallible<Self> {
        if n == 0 || threads == 0 {
            return Err(Error::invalid(format!(
                "a vector env needs at least one env and one thread, got {n} envs and {threads} threads"
            )));
        }
        let cores = (0..n)
            .map(|_| Core::new(spec))
            .collect::<Fallible<Vec<_>>>()?;
        let pool = (threads > 1)
            .then(|| {
                rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .thread_name(|i| format!("pirate-env-{i}"))
                    .build()
                    .map_err(|e| Error::invalid(format!("cannot start {threads} threads: {e}")))
            })
            .transpose()?;
        Ok(Self {
            autoreset: vec![false; n],
            cores,
            started: false,
            pool,
        })
    }

    /// The environments.
    pub fn cores(&self) -> &[Core] {
        &self.cores
    }

    /// Resets every env, env `i` with `seeds[i]` (or its stream's next seed).
    pub fn reset(&mut self, seeds: &[Option<u64>]) -> Fallible<Vec<Transition>> {
        if seeds.len() != self.cores.len() {
            return Err(Error::invalid(format!(
                "{} seeds for {} envs",
                seeds.len(),
                self.cores.len()
            )));
        }
        let out = self.each(|i, core| core.reset(seeds[i]))?;
        self.autoreset.fill(false);
        self.started = true;
        Ok(out)
    }

    /// Steps every env with its row of `actions` (`n` rows of the action width, row-major),
    /// resetting those whose episode ended in the last step instead.
    pub fn step(&mut self, actions: &[f32]) -> Fallible<Vec<Transition>> {
        if !self.started {
            return Err(Error::ResetNeeded(
                "step() before reset(): reset the vector env first".into(),
            ));
        }
        let width = self.cores[0].action().width();
        if actions.len() != width * self.cores.len() {
            return Err(Error::invalid(format!(
                "{} action values for {} envs of {width} each",
                actions.len(),
                self.cores.len()
            )));
        }
        for (i, (core, a)) in self.cores.iter().zip(actions.chunks(width)).enumerate() {
            core.action()
                .check(a)
                .map_err(|e| Error::invalid(format!("env {i}: {e}")))?;
        }
        let autoreset = self.autoreset.clone();
        let out = self.each(|i, core| {
            if autoreset[i] {
                core.reset(None)
            } else {
                core.step(&actions[i * width..(i + 1) * width])
            }
        });
        // A failure leaves the envs in unknown states: each must be reset.
        let out = out.inspect_err(|_| self.started = false)?;
        for (flag, t) in self.autoreset.iter_mut().zip(&out) {
            *flag = t.terminated || t.truncated;
        }
        Ok(out)
    }

    /// `f` on every env, in parallel on the pool; the first error if any failed.
    fn each(
        &mut self,
        f: impl Fn(usize, &mut Core) -> Fallible<Transition> + Sync,
    ) -> Fallible<Vec<Transition>> {
        let Self { cores, pool, .. } = self;
        let results: Vec<Fallible<Transition>> = match pool {
            Some(pool) => pool.install(|| {
                cores
                    .par_iter_mut()
                    .enumerate()
                    .map(|(i, c)| f(i, c))
                    .collect()
            }),
            None => cores.iter_mut().enumerate().map(|(i, c)| f(i, c)).collect(),
        };
        results.into_iter().collect()
    }
}
