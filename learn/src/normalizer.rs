//! Running mean and variance of observations (parallel Welford), used to normalise the
//! network's input; the exported ONNX graph bakes the same statistics in.

use serde::{Deserialize, Serialize};

/// Per-component running statistics of the observations seen so far.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Normalizer {
    /// Mean of each component.
    pub mean: Vec<f64>,
    /// Variance of each component.
    pub var: Vec<f64>,
    /// Number of observations folded in (starts at a tiny pseudo-count).
    pub count: f64,
    /// Normalised values are clipped to ±this.
    pub clip: f32,
}

/// The smallest standard deviation an input is divided by: a component that barely varies
/// in training (a masked action's previous value, a depth pixel that always sees the far
/// wall) would otherwise be scaled by up to 10⁴ and read at the clip the first time it moves.
pub const STD_FLOOR: f64 = 0.05;

impl Normalizer {
    /// Statistics for observations of length `n`: mean 0, variance 1.
    pub fn new(n: usize, clip: f32) -> Self {
        Self {
            mean: vec![0.0; n],
            var: vec![1.0; n],
            count: 1e-4,
            clip,
        }
    }

    /// Folds a batch of observations (rows) into the statistics.
    pub fn update(&mut self, rows: &[Vec<f32>]) {
        if rows.is_empty() {
            return;
        }
        let n = rows.len() as f64;
        for j in 0..self.mean.len() {
            let m = rows.iter().map(|r| r[j] as f64).sum::<f64>() / n;
            let v = rows.iter().map(|r| (r[j] as f64 - m).powi(2)).sum::<f64>() / n;
            let total = self.count + n;
            let delta = m - self.mean[j];
            self.mean[j] += delta * n / total;
            let m2 = self.var[j] * self.count + v * n + delta * delta * self.count * n / total;
            self.var[j] = m2 / total;
        }
        self.count += n;
    }

    /// `1 / max(sqrt(var), STD_FLOOR)` per component, as f32.
    pub fn inv_std(&self) -> Vec<f32> {
        self.var
            .iter()
            .map(|v| (1.0 / v.max(0.0).sqrt().max(STD_FLOOR)) as f32)
            .collect()
    }

    /// The mean per component, as f32.
    pub fn mean_f32(&self) -> Vec<f32> {
        self.mean.iter().map(|m| *m as f32).collect()
    }

    /// `clip((x − mean) / std)`, component by component, into `out`.
    pub fn apply(&self, x: &[f32], out: &mut Vec<f32>) {
        self.scale(x, &self.mean_f32(), &self.inv_std(), out);
    }

    /// [`Normalizer::apply`] of each row, concatenated (the statistics converted once).
    pub fn apply_rows(&self, rows: &[Vec<f32>]) -> Vec<f32> {
        let (mean, inv) = (self.mean_f32(), self.inv_std());
        let mut out = Vec::with_capacity(rows.len() * mean.len());
        for x in rows {
            self.scale(x, &mean, &inv, &mut out);
        }
        out
    }

    fn scale(&self, x: &[f32], mean: &[f32], inv: &[f32], out: &mut Vec<f32>) {
        out.extend(
            x.iter()
                .zip(mean.iter().zip(inv))
                .map(|(x, (m, s))| ((x - m) * s).clamp(-self.clip, self.clip)),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn batches_give_the_moments_of_all_rows() {
        let rows: Vec<Vec<f32>> = (0..100).map(|i| vec![i as f32, 5.0]).collect();
        let mut n = Normalizer::new(2, 10.0);
        n.update(&rows[..30]);
        n.update(&rows[30..]);
        assert!((n.mean[0] - 49.5).abs() < 1e-3, "{}", n.mean[0]);
        assert!((n.var[0] - 833.25).abs() < 0.1, "{}", n.var[0]);
        assert!((n.mean[1] - 5.0).abs() < 1e-3 && n.var[1] < 1e-3);
        let mut out = Vec::new();
        n.apply(&[49.5, 1000.0], &mut out);
        assert!(out[0].abs() < 1e-3);
        assert_eq!(out[1], 10.0, "clipped");
        assert_eq!(
            n.apply_rows(&[vec![49.5, 1000.0], vec![49.5, 1000.0]]),
            [out.clone(), out.clone()].concat()
        );
        out.clear();
        n.apply(&[49.5, 5.1], &mut out);
        assert!(
            (out[1] - 2.0).abs() < 1e-3,
            "a constant input is scaled by 1 / STD_FLOOR, not 10⁴: {}",
            out[1]
        );
    }
}
