//! [`OnnxMaster`]: an ONNX model of role `master` as a [`Master`], acting by argmax.

use std::path::Path;

use super::card::{ModelCard, Role};
use super::error::OnnxError;
use super::model::OnnxModel;
use crate::executor::Master;
use crate::policy::{Context, PolicyError};
use crate::skill::Skill;

/// A master policy from an ONNX model: picks the skill with the largest logit (the first on ties).
#[derive(Debug)]
pub struct OnnxMaster {
    card: ModelCard,
    model: OnnxModel,
}

impl OnnxMaster {
    /// Loads the card at `card_path` and its `.onnx` beside it; the role must be `master`.
    pub fn load(card_path: impl AsRef<Path>) -> Result<Self, OnnxError> {
        let (card, model) =
            OnnxModel::load_card(card_path, "a master (role `master`)", |r| r == Role::Master)?;
        Ok(Self { card, model })
    }

    /// The model's card.
    pub fn card(&self) -> &ModelCard {
        &self.card
    }

    /// The skill logits for one observation, in [`Skill::ALL`] order.
    pub fn logits(&mut self, obs: &[f32]) -> Result<Vec<f32>, PolicyError> {
        let mut out = self.model.run(obs)?;
        Ok(out.swap_remove(0))
    }
}

impl Master for OnnxMaster {
    fn choose(&mut self, ctx: &Context) -> Result<Skill, PolicyError> {
        let logits = self.logits(ctx.obs)?;
        let best = logits
            .iter()
            .enumerate()
            .fold(0, |best, (i, v)| if *v > logits[best] { i } else { best });
        Skill::from_index(best)
            .ok_or_else(|| PolicyError::Other(format!("master logit index {best} names no skill")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::onnx::testing::*;
    use pirate_sim::env::{Env, EnvConfig};
    use pirate_sim::scenario;

    fn choose(master: &mut dyn Master, obs: &[f32], env: &Env) -> Skill {
        master.choose(&Context { obs, env }).unwrap()
    }

    #[test]
    fn picks_the_argmax_of_its_logits() {
        let dir = TempDir::new("master-argmax");
        let env = Env::new(scenario::find("straight-2m").unwrap(), EnvConfig::default()).unwrap();
        let obs = observation(90);
        let mut logits = Linear::new(90, 3, 1);
        logits.w.fill(0.0);
        for (want, skill) in Skill::ALL.into_iter().enumerate() {
            logits.b = vec![0.0; 3];
            logits.b[want] = 1.5;
            let card = kinematic_card(&format!("boss-{skill}"), Role::Master, None);
            let card_path = write_pair(dir.path(), &card, &master_model(90, &logits));
            let mut master = OnnxMaster::load(&card_path).unwrap();
            assert_eq!(master.logits(&obs).unwrap(), logits.b);
            assert_eq!(choose(&mut master, &obs, &env), skill);
        }
        // Input-dependent logits: the third observation value decides between two skills.
        logits.b = vec![0.0, 0.0, -5.0];
        logits.w[2 * 3] = 1.0;
        logits.w[2 * 3 + 1] = -1.0;
        let card = kinematic_card("boss", Role::Master, None);
        let card_path = write_pair(dir.path(), &card, &master_model(90, &logits));
        let mut master = crate::onnx::load_master(&card_path).unwrap();
        let mut obs = vec![0.0; 90];
        obs[2] = 1.0;
        assert_eq!(choose(master.as_mut(), &obs, &env), Skill::ClampDrive);
        obs[2] = -1.0;
        assert_eq!(choose(master.as_mut(), &obs, &env), Skill::EnterTurn);
    }

    #[test]
    fn a_policy_card_is_not_a_master() {
        let dir = TempDir::new("master-role");
        let card = kinematic_card("flat", Role::Flat, None);
        let lin = Linear::new(90, 12, 1);
        let card_path = write_pair(dir.path(), &card, &policy_model(90, &lin, &lin));
        let m = OnnxMaster::load(&card_path).unwrap_err().to_string();
        assert!(
            m.contains("flat.json") && m.contains("role `flat` cannot be loaded as a master"),
            "{m}"
        );
    }
}
