//! Adam with global-norm gradient clipping and state that a checkpoint can save: candle-nn's
//! `AdamW` keeps its moments private, so a resumed run could not continue it exactly.

use std::collections::{BTreeMap, HashMap};

use candle_core::backprop::GradStore;
use candle_core::{Result, Tensor, Var};

/// Adam (β₁ 0.9, β₂ 0.999, ε 1e-8) over named variables.
pub struct Adam {
    vars: Vec<(String, Var)>,
    m: Vec<Tensor>,
    v: Vec<Tensor>,
    /// Updates taken so far.
    pub step: u64,
    /// Learning rate.
    pub lr: f64,
}

const BETA1: f64 = 0.9;
const BETA2: f64 = 0.999;
const EPS: f64 = 1e-8;

impl Adam {
    /// An optimiser over `vars` with zero moments.
    pub fn new(vars: &BTreeMap<String, Var>, lr: f64) -> Result<Self> {
        let vars: Vec<(String, Var)> = vars.iter().map(|(k, v)| (k.clone(), v.clone())).collect();
        let zeros = vars
            .iter()
            .map(|(_, v)| v.as_tensor().zeros_like())
            .collect::<Result<Vec<_>>>()?;
        Ok(Self {
            m: zeros.clone(),
            v: zeros,
            vars,
            step: 0,
            lr,
        })
    }

    /// Global L2 norm of the gradients of the optimised variables.
    pub fn grad_norm(&self, grads: &GradStore) -> Result<f32> {
        let mut sq = 0f32;
        for (_, var) in &self.vars {
            if let Some(g) = grads.get(var.as_tensor()) {
                sq += g.sqr()?.sum_all()?.to_scalar::<f32>()?;
            }
        }
        Ok(sq.sqrt())
    }

    /// One Adam step on the gradients scaled so that their global norm is at most `max_norm`;
    /// returns the norm before clipping.
    pub fn step(&mut self, grads: &GradStore, max_norm: f32) -> Result<f32> {
        let norm = self.grad_norm(grads)?;
        let scale = if norm > max_norm && norm > 0.0 {
            (max_norm / norm) as f64
        } else {
            1.0
        };
        self.step += 1;
        let t = self.step as i32;
        let (c1, c2) = (1.0 - BETA1.powi(t), 1.0 - BETA2.powi(t));
        for (k, (_, var)) in self.vars.iter().enumerate() {
            let Some(g) = grads.get(var.as_tensor()) else {
                continue;
            };
            // Detached: a gradient carries the graph of its backward pass, and the moments
            // would otherwise chain every step's graph to the next (memory grows per step).
            let g = (g.detach() * scale)?;
            let m = ((&self.m[k] * BETA1)? + (&g * (1.0 - BETA1))?)?;
            let v = ((&self.v[k] * BETA2)? + (g.sqr()? * (1.0 - BETA2))?)?;
            let update = ((&m / c1)? / ((&v / c2)?.sqrt()? + EPS)?)?;
            var.set(&(var.as_tensor() - (update * self.lr)?)?)?;
            self.m[k] = m.detach();
            self.v[k] = v.detach();
        }
        Ok(norm)
    }

    /// The moments by name (`NAME.m`, `NAME.v`), for a checkpoint.
    pub fn state(&self) -> HashMap<String, Tensor> {
        let mut out = HashMap::new();
        for (k, (name, _)) in self.vars.iter().enumerate() {
            out.insert(format!("{name}.m"), self.m[k].clone());
            out.insert(format!("{name}.v"), self.v[k].clone());
        }
        out
    }

    /// Restores the moments saved by [`Adam::state`] and the step count.
    pub fn load(&mut self, state: &HashMap<String, Tensor>, step: u64) -> Result<()> {
        for (k, (name, _)) in self.vars.iter().enumerate() {
            let get = |suffix: &str| {
                state
                    .get(&format!("{name}.{suffix}"))
                    .cloned()
                    .ok_or_else(|| {
                        candle_core::Error::Msg(format!(
                            "checkpoint lacks the Adam moment `{name}.{suffix}`"
                        ))
                    })
            };
            self.m[k] = get("m")?;
            self.v[k] = get("v")?;
        }
        self.step = step;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use candle_core::Device;

    #[test]
    fn steps_keep_no_graph_and_descend() {
        let var = Var::from_vec(vec![1.0f32, -2.0], 2, &Device::Cpu).unwrap();
        let vars = BTreeMap::from([("w".to_string(), var.clone())]);
        let mut adam = Adam::new(&vars, 0.1).unwrap();
        for _ in 0..20 {
            // The gradient of w² is 2w, which depends on the variable: it carries a graph.
            let loss = var.as_tensor().sqr().unwrap().sum_all().unwrap();
            let grads = loss.backward().unwrap();
            adam.step(&grads, 100.0).unwrap();
        }
        assert!(
            adam.m.iter().chain(&adam.v).all(|t| !t.track_op()),
            "a moment keeps the backward graph alive"
        );
        let w: Vec<f32> = var.as_tensor().to_vec1().unwrap();
        assert!(w.iter().all(|x| x.abs() < 1.0), "{w:?}");
    }
}
