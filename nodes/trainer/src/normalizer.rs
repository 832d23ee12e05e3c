//! Running mean / standard deviation normaliser (observations of the policy and the
//! discriminator), saved with the policy.

use serde::{Deserialize, Serialize};

/// The smallest variance [`Normalizer::normalize`] divides by: it keeps constant slots (e.g.
/// a joint the reference never moves) from blowing up tiny simulation jitter.
pub const VAR_FLOOR: f64 = 1e-4;

/// Per-dimension running statistics (parallel Welford / Chan update), in f64.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Normalizer {
    /// Running mean.
    pub mean: Vec<f64>,
    /// Running variance (population).
    pub var: Vec<f64>,
    /// Samples seen.
    pub count: f64,
    /// Normalised values are clipped to ±clip.
    pub clip: f64,
    /// Stop updating after this many samples (0: never stop), as MimicKit does.
    pub max_count: f64,
}

impl Normalizer {
    /// A normaliser of `dim` values (identity until updated).
    pub fn new(dim: usize) -> Self {
        Self {
            mean: vec![0.0; dim],
            var: vec![1.0; dim],
            count: 0.0,
            clip: 5.0,
            max_count: 0.0,
        }
    }

    /// Dimension.
    pub fn dim(&self) -> usize {
        self.mean.len()
    }

    /// Adds a batch of rows (`rows.len()` a multiple of `dim`).
    pub fn update(&mut self, rows: &[f64]) {
        let d = self.dim();
        let n = rows.len() / d;
        if n == 0 || (self.max_count > 0.0 && self.count >= self.max_count) {
            return;
        }
        let mut bm = vec![0.0; d];
        for r in rows.chunks_exact(d) {
            for (m, x) in bm.iter_mut().zip(r) {
                *m += x;
            }
        }
        bm.iter_mut().for_each(|m| *m /= n as f64);
        let mut bv = vec![0.0; d];
        for r in rows.chunks_exact(d) {
            for ((v, x), m) in bv.iter_mut().zip(r).zip(&bm) {
                *v += (x - m) * (x - m);
            }
        }
        bv.iter_mut().for_each(|v| *v /= n as f64);
        let (na, nb) = (self.count, n as f64);
        let tot = na + nb;
        for k in 0..d {
            let delta = bm[k] - self.mean[k];
            let m2 = self.var[k] * na + bv[k] * nb + delta * delta * na * nb / tot;
            self.mean[k] += delta * nb / tot;
            self.var[k] = m2 / tot;
        }
        self.count = tot;
    }

    /// Normalises rows into f32 (what the networks eat).
    // mean, var and the row share the index.
    #[allow(clippy::needless_range_loop)]
    pub fn normalize(&self, rows: &[f64], out: &mut Vec<f32>) {
        let d = self.dim();
        out.clear();
        out.reserve(rows.len());
        for r in rows.chunks_exact(d) {
            for k in 0..d {
                let sd = self.var[k].max(VAR_FLOOR).sqrt();
                out.push(((r[k] - self.mean[k]) / sd).clamp(-self.clip, self.clip) as f32);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn batched_updates_match_the_full_statistics() {
        let data: Vec<f64> = (0..200).map(|i| ((i * 37) % 17) as f64 * 0.3).collect();
        let mut a = Normalizer::new(2);
        a.update(&data[..60]);
        a.update(&data[60..]);
        let mut b = Normalizer::new(2);
        b.update(&data);
        for k in 0..2 {
            assert!((a.mean[k] - b.mean[k]).abs() < 1e-12);
            assert!((a.var[k] - b.var[k]).abs() < 1e-9);
        }
    }
}
