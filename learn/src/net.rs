//! The paper's actor-critic networks in candle: a shared tanh layer, then policy and value
//! branches of tanh layers; for visual observations two stride-2 5×5 convolutions and a dense
//! layer on the depth image first, their features concatenated with the kinematic values.
//!
//! Weights are drawn from a seeded ChaCha8 RNG (candle's CPU RNG cannot be seeded), so the
//! same run seed gives the same network.

use std::collections::BTreeMap;

use candle_core::{DType, Device, Result, Tensor, Var, D};
use candle_nn::{Conv2d, Conv2dConfig, Linear, Module};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use super::config::NetConfig;
use super::env::ActionSpace;

/// The named trainable variables of a network, in a stable order.
#[derive(Default)]
pub struct Params {
    vars: BTreeMap<String, Var>,
}

impl Params {
    /// Creates a variable from values.
    fn add(&mut self, name: &str, shape: &[usize], values: Vec<f32>) -> Result<Tensor> {
        let var = Var::from_tensor(&Tensor::from_vec(values, shape, &Device::Cpu)?)?;
        let t = var.as_tensor().clone();
        self.vars.insert(name.to_string(), var);
        Ok(t)
    }

    /// All variables by name.
    pub fn vars(&self) -> &BTreeMap<String, Var> {
        &self.vars
    }

    /// Their current values, by name (for checkpoints).
    pub fn tensors(&self) -> std::collections::HashMap<String, Tensor> {
        self.vars
            .iter()
            .map(|(k, v)| (k.clone(), v.as_tensor().copy().expect("copy a CPU tensor")))
            .collect()
    }

    /// Overwrites every variable from `values`; names and shapes must match.
    pub fn load(&self, values: &std::collections::HashMap<String, Tensor>) -> Result<()> {
        for (name, var) in &self.vars {
            let t = values
                .get(name)
                .ok_or_else(|| candle_core::Error::Msg(format!("checkpoint lacks `{name}`")))?;
            var.set(t)?;
        }
        Ok(())
    }
}

/// A dense layer with normal weights of std `gain / sqrt(inputs)` and zero bias.
fn dense(
    p: &mut Params,
    rng: &mut ChaCha8Rng,
    name: &str,
    i: usize,
    o: usize,
    gain: f32,
) -> Result<Linear> {
    let normal = Normal::new(0.0, gain / (i as f32).sqrt()).expect("valid std");
    let w: Vec<f32> = (0..i * o).map(|_| normal.sample(rng)).collect();
    let w = p.add(&format!("{name}.weight"), &[o, i], w)?;
    let b = p.add(&format!("{name}.bias"), &[o], vec![0.0; o])?;
    Ok(Linear::new(w, Some(b)))
}

fn conv(p: &mut Params, rng: &mut ChaCha8Rng, name: &str, i: usize, o: usize) -> Result<Conv2d> {
    let fan_in = i * KERNEL * KERNEL;
    let normal = Normal::new(0.0, (2.0 / fan_in as f32).sqrt()).expect("valid std");
    let w: Vec<f32> = (0..o * fan_in).map(|_| normal.sample(rng)).collect();
    let w = p.add(&format!("{name}.weight"), &[o, i, KERNEL, KERNEL], w)?;
    let b = p.add(&format!("{name}.bias"), &[o], vec![0.0; o])?;
    let cfg = Conv2dConfig {
        stride: STRIDE,
        ..Default::default()
    };
    Ok(Conv2d::new(w, Some(b), cfg))
}

/// Kernel size of both convolutions (the paper's 5×5).
pub const KERNEL: usize = 5;
/// Stride of both convolutions (the paper's 2).
pub const STRIDE: usize = 2;

/// Output side of a valid stride-2 5×5 convolution.
pub fn conv_out(side: usize) -> usize {
    (side - KERNEL) / STRIDE + 1
}

/// The depth-image encoder of the visual network.
pub struct Encoder {
    /// Depth image width and height.
    pub size: (usize, usize),
    /// First convolution (1 → filters[0]), ReLU.
    pub conv1: Conv2d,
    /// Second convolution (filters[0] → filters[1]), ReLU.
    pub conv2: Conv2d,
    /// Dense layer on the flattened features, ReLU.
    pub dense: Linear,
}

/// Rows that gather the patches of a valid [`KERNEL`]×[`KERNEL`], stride-[`STRIDE`]
/// convolution from a `c`-channel `(w, h)` map stored as rows `ch·w·h + y·w + x` (one column
/// per sample): for each input of a convolution weight's `[in, ky, kx]` axes, the rows of all
/// output positions (row-major).
fn patch_rows(w: usize, h: usize, c: usize) -> Vec<u32> {
    let (ow, oh) = (conv_out(w), conv_out(h));
    let mut rows = Vec::with_capacity(c * KERNEL * KERNEL * ow * oh);
    for ch in 0..c {
        for ky in 0..KERNEL {
            for kx in 0..KERNEL {
                for oy in 0..oh {
                    for ox in 0..ow {
                        let (y, x) = (oy * STRIDE + ky, ox * STRIDE + kx);
                        rows.push((ch * w * h + y * w + x) as u32);
                    }
                }
            }
        }
    }
    rows
}

/// A convolution of [`Encoder`] (ReLU) as a row gather and one matrix product (im2col) on
/// maps stored batch-last: `x` is `[c·w·h, B]` (rows as in [`patch_rows`]), the result
/// `[o·positions, B]` in the same layout. Candle's conv2d gives the same values, but its
/// backward pass runs a slow transposed convolution, also for the image, which needs no
/// gradient; the gather's backward here adds whole rows.
fn conv_im2col(conv: &Conv2d, x: &Tensor, (w, h): (usize, usize), c: usize) -> Result<Tensor> {
    let b = x.dim(1)?;
    let weight = conv.weight();
    let o = weight.dim(0)?;
    let k = c * KERNEL * KERNEL;
    let positions = conv_out(w) * conv_out(h);
    let rows = Tensor::from_vec(patch_rows(w, h, c), k * positions, x.device())?;
    let patches = x.index_select(&rows, 0)?.reshape((k, positions * b))?;
    let mut y = weight.reshape((o, k))?.matmul(&patches)?;
    if let Some(bias) = conv.bias() {
        y = y.broadcast_add(&bias.reshape((o, 1))?)?;
    }
    y.relu()?.reshape((o * positions, b))
}

impl Encoder {
    /// The flattened features of both convolutions (ReLU) for a batch of depth images `[B,
    /// w·h]` (row-major, from column `offset` of `x` on), `[B, channels·positions]` in the
    /// `[channel, y, x]` order of a conv2d output: the dense layer's input.
    pub fn features(&self, x: &Tensor, offset: usize) -> Result<Tensor> {
        let (w, h) = self.size;
        let img = x.narrow(1, offset, w * h)?.t()?.contiguous()?;
        let c1 = self.conv1.weight().dim(0)?;
        let f = conv_im2col(&self.conv1, &img, (w, h), 1)?;
        let f = conv_im2col(&self.conv2, &f, (conv_out(w), conv_out(h)), c1)?;
        f.t()?.contiguous()
    }
}

/// A policy head (Gaussian mean and log std, or categorical logits) and a value head.
pub struct ActorCritic {
    /// Observation length.
    pub obs_len: usize,
    /// The action space.
    pub space: ActionSpace,
    /// The depth encoder (visual observations).
    pub encoder: Option<Encoder>,
    /// The shared tanh layer.
    pub trunk: Linear,
    /// The policy branch's tanh layers.
    pub pi: Vec<Linear>,
    /// The value branch's tanh layers.
    pub vf: Vec<Linear>,
    /// Gaussian mean or logits.
    pub pi_out: Linear,
    /// State value.
    pub vf_out: Linear,
    /// State-independent Gaussian log std (continuous spaces).
    pub log_std: Option<Tensor>,
    /// All trainable variables.
    pub params: Params,
}

impl ActorCritic {
    /// A fresh network for observations of `obs_len` (kinematic, or kinematic followed by a
    /// `depth` image), seeded by `seed`.
    pub fn new(
        obs_len: usize,
        depth: Option<(usize, usize)>,
        space: ActionSpace,
        net: &NetConfig,
        init_log_std: f32,
        seed: u64,
    ) -> Result<Self> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x6e65_7477);
        let mut p = Params::default();
        let (encoder, trunk_in) = match depth {
            Some((w, h)) => {
                // Both convolutions must leave at least one pixel: a side of 13 or more.
                let fits = |side: usize| side >= KERNEL && conv_out(side) >= KERNEL;
                if !fits(w) || !fits(h) || obs_len <= w * h {
                    return Err(candle_core::Error::Msg(format!(
                        "visual network: a {w}×{h} image and {obs_len} observation values do not fit"
                    )));
                }
                let [f1, f2] = net.conv_filters;
                let conv1 = conv(&mut p, &mut rng, "conv1", 1, f1)?;
                let conv2 = conv(&mut p, &mut rng, "conv2", f1, f2)?;
                let flat = f2 * conv_out(conv_out(w)) * conv_out(conv_out(h));
                let dense = dense(
                    &mut p,
                    &mut rng,
                    "conv_dense",
                    flat,
                    net.conv_dense,
                    2f32.sqrt(),
                )?;
                let encoder = Encoder {
                    size: (w, h),
                    conv1,
                    conv2,
                    dense,
                };
                (Some(encoder), obs_len - w * h + net.conv_dense)
            }
            None => (None, obs_len),
        };
        let trunk = dense(&mut p, &mut rng, "trunk", trunk_in, net.trunk, 1.0)?;
        let branch = |p: &mut Params, rng: &mut ChaCha8Rng, tag: &str| -> Result<Vec<Linear>> {
            let mut width = net.trunk;
            let mut layers = Vec::new();
            for (k, w) in net.branch.iter().enumerate() {
                layers.push(dense(p, rng, &format!("{tag}{k}"), width, *w, 1.0)?);
                width = *w;
            }
            Ok(layers)
        };
        let pi = branch(&mut p, &mut rng, "pi")?;
        let vf = branch(&mut p, &mut rng, "vf")?;
        let last = net.branch.last().copied().unwrap_or(net.trunk);
        let pi_out = dense(&mut p, &mut rng, "pi_out", last, space.width(), 0.01)?;
        let vf_out = dense(&mut p, &mut rng, "vf_out", last, 1, 1.0)?;
        let log_std = match space {
            ActionSpace::Continuous { ref mask } => {
                Some(p.add("log_std", &[mask.len()], vec![init_log_std; mask.len()])?)
            }
            ActionSpace::Discrete(_) => None,
        };
        Ok(Self {
            obs_len,
            space,
            encoder,
            trunk,
            pi,
            vf,
            pi_out,
            vf_out,
            log_std,
            params: p,
        })
    }

    /// The trunk's input: the observation itself, or the kinematic part followed by the
    /// depth features.
    fn features(&self, x: &Tensor) -> Result<Tensor> {
        let Some(e) = &self.encoder else {
            return Ok(x.clone());
        };
        let kin_len = x.dim(1)? - e.size.0 * e.size.1;
        let kin = x.narrow(1, 0, kin_len)?;
        let f = e.features(x, kin_len)?;
        let f = e.dense.forward(&f)?.relu()?;
        Tensor::cat(&[kin, f], 1)
    }

    /// Policy head (`[B, A]`: Gaussian mean or logits) and value (`[B]`) of a batch of
    /// normalised observations `[B, obs_len]`.
    pub fn forward(&self, x: &Tensor) -> Result<(Tensor, Tensor)> {
        let t = self.trunk.forward(&self.features(x)?)?.tanh()?;
        let (mut a, mut v) = (t.clone(), t);
        for l in &self.pi {
            a = l.forward(&a)?.tanh()?;
        }
        for l in &self.vf {
            v = l.forward(&v)?.tanh()?;
        }
        Ok((
            self.pi_out.forward(&a)?,
            self.vf_out.forward(&v)?.squeeze(1)?,
        ))
    }

    /// Log-probabilities (`[B]`) of `actions` (`[B, A]` values, or `[B, 1]` choice indices as
    /// f32) under the head, and the entropy per sample (`[B]`); masked components are left out.
    pub fn log_prob_entropy(&self, head: &Tensor, actions: &Tensor) -> Result<(Tensor, Tensor)> {
        match &self.space {
            ActionSpace::Continuous { mask } => {
                let log_std = self
                    .log_std
                    .as_ref()
                    .expect("continuous nets have a log std");
                let m: Vec<f32> = mask.iter().map(|on| f32::from(u8::from(*on))).collect();
                let m = Tensor::from_vec(m, (1, mask.len()), &Device::Cpu)?;
                let ls = log_std.unsqueeze(0)?;
                let z = actions.broadcast_sub(head)?.broadcast_div(&ls.exp()?)?;
                let half_ln_2pi = 0.5 * (2.0 * std::f64::consts::PI).ln();
                let per = (z.sqr()? * -0.5)?
                    .broadcast_sub(&ls)?
                    .affine(1.0, -half_ln_2pi)?;
                let logp = per.broadcast_mul(&m)?.sum(1)?;
                let ent = ls
                    .affine(1.0, 0.5 + half_ln_2pi)?
                    .broadcast_mul(&m)?
                    .sum(1)?;
                let ent = ent.broadcast_as(logp.shape())?.contiguous()?;
                Ok((logp, ent))
            }
            ActionSpace::Discrete(_) => {
                let logp_all = candle_nn::ops::log_softmax(head, D::Minus1)?;
                let idx = actions.to_dtype(DType::U32)?;
                let logp = logp_all.gather(&idx, 1)?.squeeze(1)?;
                let ent = (logp_all.exp()? * &logp_all)?.sum(1)?.neg()?;
                Ok((logp, ent))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pirate_sim::env::KINEMATIC_LEN;

    #[test]
    fn the_im2col_encoder_matches_candles_convolutions() {
        let (w, h) = (20, 16);
        let net = NetConfig {
            trunk: 8,
            branch: vec![8],
            ..NetConfig::default()
        };
        let space = ActionSpace::Discrete(2);
        let ac =
            ActorCritic::new(KINEMATIC_LEN + w * h, Some((w, h)), space, &net, 0.0, 7).unwrap();
        let e = ac.encoder.as_ref().unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let normal = Normal::new(0.0f32, 1.0).unwrap();
        let b = 3;
        let values: Vec<f32> = (0..b * (KINEMATIC_LEN + w * h))
            .map(|_| normal.sample(&mut rng))
            .collect();
        let x = Tensor::from_vec(values, (b, KINEMATIC_LEN + w * h), &Device::Cpu).unwrap();
        let img = x
            .narrow(1, KINEMATIC_LEN, w * h)
            .unwrap()
            .reshape((b, 1, h, w))
            .unwrap();
        let reference = e.conv1.forward(&img).unwrap().relu().unwrap();
        let reference = e.conv2.forward(&reference).unwrap().relu().unwrap();
        let reference: Vec<f32> = reference.flatten_all().unwrap().to_vec1().unwrap();
        let ours: Vec<f32> = e
            .features(&x, KINEMATIC_LEN)
            .unwrap()
            .flatten_all()
            .unwrap()
            .to_vec1()
            .unwrap();
        assert_eq!(ours.len(), reference.len());
        for (a, r) in ours.iter().zip(&reference) {
            assert!((a - r).abs() < 1e-4, "{a} vs {r}");
        }
    }
}
