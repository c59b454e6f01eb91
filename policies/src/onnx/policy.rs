//! [`OnnxPolicy`]: a continuous ONNX model (role `flat` or `skill`) as a [`Policy`].

use std::path::Path;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::card::{ModelCard, Role};
use super::error::OnnxError;
use super::model::OnnxModel;
use crate::policy::{Command, Context, Policy, PolicyError};

/// Bounds on `log_std` when sampling, so a wild output cannot make the noise vanish or explode.
pub const LOG_STD_RANGE: (f32, f32) = (-20.0, 2.0);

/// A Gaussian policy from an ONNX model: acts by its `mean` clamped to [−1, 1], or, with
/// sampling on, by `mean + exp(log_std)·z` clamped, with `z` drawn from an RNG seeded by `reset`.
#[derive(Debug)]
pub struct OnnxPolicy {
    card: ModelCard,
    model: OnnxModel,
    sampling: bool,
    rng: ChaCha8Rng,
}

impl OnnxPolicy {
    /// Loads the card at `card_path` and its `.onnx` beside it; the role must be `flat` or `skill`.
    pub fn load(card_path: impl AsRef<Path>) -> Result<Self, OnnxError> {
        let (card, model) = OnnxModel::load_card(
            card_path,
            "a continuous policy (role `flat` or `skill`)",
            Role::is_continuous,
        )?;
        Ok(Self {
            card,
            model,
            sampling: false,
            rng: ChaCha8Rng::seed_from_u64(0),
        })
    }

    /// Turns Gaussian sampling on or off (off, the default, acts by the mean).
    pub fn with_sampling(mut self, sampling: bool) -> Self {
        self.sampling = sampling;
        self
    }

    /// Whether the policy samples rather than acting by the mean.
    pub fn sampling(&self) -> bool {
        self.sampling
    }

    /// The model's card.
    pub fn card(&self) -> &ModelCard {
        &self.card
    }

    /// A standard normal draw (Box–Muller).
    fn standard_normal(&mut self) -> f32 {
        let u1: f32 = 1.0 - self.rng.random::<f32>();
        let u2: f32 = self.rng.random::<f32>();
        (-2.0 * u1.ln()).sqrt() * (std::f32::consts::TAU * u2).cos()
    }
}

impl Policy for OnnxPolicy {
    fn reset(&mut self, seed: u64) {
        self.rng = ChaCha8Rng::seed_from_u64(seed);
    }

    fn act(&mut self, ctx: &Context) -> Result<Command, PolicyError> {
        let out = self.model.run(ctx.obs)?;
        let (mean, log_std) = (&out[0], &out[1]);
        let mut action = [0.0; 12];
        for (i, a) in action.iter_mut().enumerate() {
            let mut v = mean[i];
            if self.sampling {
                let (lo, hi) = LOG_STD_RANGE;
                v += log_std[i].clamp(lo, hi).exp() * self.standard_normal();
            }
            *a = v.clamp(-1.0, 1.0);
        }
        Ok(Command::flat(action))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::onnx::testing::*;
    use crate::skill::Skill;
    use pirate_sim::env::{Env, EnvConfig};
    use pirate_sim::robot::DEFAULT_MODES;
    use pirate_sim::scenario;

    fn env() -> Env {
        Env::new(scenario::find("straight-2m").unwrap(), EnvConfig::default()).unwrap()
    }

    #[test]
    fn acts_by_the_clamped_mean_and_checks_the_observation() {
        let dir = TempDir::new("policy-mean");
        // Large weights so that some components leave [-1, 1] and are clamped.
        let mut mean = Linear::new(90, 12, 3);
        mean.w.iter_mut().for_each(|w| *w *= 20.0);
        let log_std = Linear::new(90, 12, 4);
        let card = kinematic_card("drive", Role::Skill, Some(Skill::ClampDrive));
        let card_path = write_pair(dir.path(), &card, &policy_model(90, &mean, &log_std));
        let mut policy = OnnxPolicy::load(&card_path).unwrap();
        assert_eq!(policy.card(), &card);
        assert!(!policy.sampling());
        let env = env();
        let obs = observation(90);
        let cmd = policy
            .act(&Context {
                obs: &obs,
                env: &env,
            })
            .unwrap();
        let want = mean.apply(&obs);
        assert!(
            want.iter().any(|v| v.abs() > 1.0),
            "the test should exercise clamping"
        );
        for (a, w) in cmd.action().iter().zip(&want) {
            assert!((a - w.clamp(-1.0, 1.0)).abs() < 1e-4, "{a} vs {w}");
        }
        assert_eq!(cmd.actuation.modes, DEFAULT_MODES);
        assert_eq!(cmd.skill, None);
        // A visual observation starts with the kinematic values: the model reads that prefix.
        let mut visual = obs.clone();
        visual.extend(std::iter::repeat_n(0.5, 1024));
        let from_visual = policy
            .act(&Context {
                obs: &visual,
                env: &env,
            })
            .unwrap();
        assert_eq!(from_visual.actuation, cmd.actuation);
        let err = policy
            .act(&Context {
                obs: &[0.0; 50],
                env: &env,
            })
            .unwrap_err();
        assert_eq!(err, PolicyError::ObservationLength { want: 90, got: 50 });
    }

    #[test]
    fn a_nan_output_is_an_error_not_a_panic() {
        let dir = TempDir::new("policy-nan");
        let mut mean = Linear::new(90, 12, 1);
        mean.b[3] = f32::NAN;
        let card = kinematic_card("nan", Role::Flat, None);
        let card_path = write_pair(dir.path(), &card, &policy_model(90, &mean, &mean));
        let mut policy = load_policy_for_test(&card_path);
        let env = env();
        let err = policy
            .act(&Context {
                obs: &observation(90),
                env: &env,
            })
            .unwrap_err();
        match err {
            PolicyError::Model { model, message } => {
                assert!(
                    model.contains("nan") && model.contains("nan.onnx"),
                    "{model}"
                );
                assert!(
                    message.contains("output `mean` is not finite at index 3"),
                    "{message}"
                );
            }
            other => panic!("expected a model error, got {other:?}"),
        }
    }

    fn load_policy_for_test(card_path: &std::path::Path) -> Box<dyn Policy> {
        crate::onnx::load_policy(card_path).unwrap()
    }

    #[test]
    fn sampling_is_seeded_and_spreads_around_the_mean() {
        let dir = TempDir::new("policy-sample");
        let zero = Linear {
            inputs: 90,
            outputs: 12,
            w: vec![0.0; 90 * 12],
            b: vec![0.0; 12],
        };
        let log_std = Linear {
            b: vec![(0.2f32).ln(); 12],
            ..zero.clone()
        };
        let card = kinematic_card("noisy", Role::Flat, None);
        let card_path = write_pair(dir.path(), &card, &policy_model(90, &zero, &log_std));
        let mut a = OnnxPolicy::load(&card_path).unwrap().with_sampling(true);
        let mut b = OnnxPolicy::load(&card_path).unwrap().with_sampling(true);
        let env = env();
        let obs = observation(90);
        let ctx = Context {
            obs: &obs,
            env: &env,
        };
        let run = |p: &mut OnnxPolicy, seed| {
            p.reset(seed);
            (0..50)
                .flat_map(|_| p.act(&ctx).unwrap().actuation.action)
                .collect::<Vec<f32>>()
        };
        let (xa, xb, xc) = (run(&mut a, 5), run(&mut b, 5), run(&mut b, 6));
        assert_eq!(xa, xb, "same seed, same samples");
        assert_ne!(xa, xc, "another seed, other samples");
        let n = xa.len() as f32;
        let m = xa.iter().sum::<f32>() / n;
        let sd = (xa.iter().map(|v| (v - m).powi(2)).sum::<f32>() / n).sqrt();
        assert!(
            m.abs() < 0.05 && (sd - 0.2).abs() < 0.05,
            "mean {m}, sd {sd}"
        );
    }

    #[test]
    fn a_master_card_is_not_a_policy() {
        let dir = TempDir::new("policy-role");
        let card = kinematic_card("boss", Role::Master, None);
        let card_path = write_pair(dir.path(), &card, &master_model(90, &Linear::new(90, 3, 1)));
        let m = OnnxPolicy::load(&card_path).unwrap_err().to_string();
        assert!(
            m.contains("boss.json") && m.contains("role `master` cannot be loaded"),
            "{m}"
        );
    }
}
