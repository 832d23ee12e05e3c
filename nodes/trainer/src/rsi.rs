//! Reference-state initialisation that favours the start frames whose episodes fail
//! (adaptive RSI). Uniform RSI starts each frame of a 250-frame clip in 0.3 % of the
//! episodes; a frame from which the policy cannot yet recover (a push-off, a landing) stays
//! rare in the data while it causes most falls under evaluation from random phases.

use rand::Rng;

/// Decay of a frame's failure counts per episode started there: about the last ten count.
const DECAY: f64 = 0.9;

/// Start frames drawn partly in proportion to each frame's recent failure rate.
#[derive(Clone, Debug)]
pub struct StartSampler {
    /// Share of the draws made by failure rate (0: uniform RSI).
    share: f64,
    /// Decayed failures per start frame.
    failures: Vec<f64>,
    /// Decayed episodes per start frame.
    episodes: Vec<f64>,
}

impl StartSampler {
    /// A sampler over start frames `0..frames`, `share` of its draws by failure rate.
    pub fn new(frames: usize, share: f64) -> Self {
        Self {
            share: share.clamp(0.0, 1.0),
            failures: vec![0.0; frames.max(1)],
            episodes: vec![0.0; frames.max(1)],
        }
    }

    /// The failure rate of episodes started at `frame`: the posterior mean under a uniform
    /// prior, so a frame with no episodes yet reads 0.5.
    pub fn failure_rate(&self, frame: usize) -> f64 {
        (self.failures[frame] + 1.0) / (self.episodes[frame] + 2.0)
    }

    /// [`StartSampler::failure_rate`] of every start frame.
    pub fn failure_rates(&self) -> Vec<f64> {
        (0..self.episodes.len())
            .map(|f| self.failure_rate(f))
            .collect()
    }

    /// Counts an episode that started at `frame` (ignored past the last start frame).
    pub fn record(&mut self, frame: usize, failed: bool) {
        if frame < self.episodes.len() {
            self.failures[frame] = DECAY * self.failures[frame] + f64::from(u8::from(failed));
            self.episodes[frame] = DECAY * self.episodes[frame] + 1.0;
        }
    }

    /// A start frame: by failure rate with the sampler's share, uniform otherwise. The
    /// rates are summed per draw: a few hundred frames, a few draws per rollout.
    pub fn sample(&self, rng: &mut impl Rng) -> usize {
        let n = self.episodes.len();
        if self.share > 0.0 && rng.random::<f64>() < self.share {
            let rates = self.failure_rates();
            let mut x = rng.random::<f64>() * rates.iter().sum::<f64>();
            rates
                .iter()
                .position(|&r| {
                    x -= r;
                    x < 0.0
                })
                .unwrap_or(n - 1)
        } else {
            rng.random_range(0..n)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn draws_of(s: &StartSampler, frame: usize) -> usize {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        (0..20_000).filter(|_| s.sample(&mut rng) == frame).count()
    }

    #[test]
    fn a_frame_that_fails_is_drawn_more_often() {
        let mut s = StartSampler::new(100, 0.5);
        for f in 0..100 {
            for _ in 0..20 {
                s.record(f, f == 42);
            }
        }
        assert!(s.failure_rate(42) > 0.9 && s.failure_rate(41) < 0.15);
        // Uniform share: 0.5 · 20,000 / 100 = 100 draws; by failure rate about 0.5 · 20,000
        // · 0.92 / (0.92 + 99 · 0.08) ≈ 1,040 more.
        let at_42 = draws_of(&s, 42);
        assert!(at_42 > 800, "{at_42}");
        assert!(draws_of(&s, 41) < 250);
    }

    #[test]
    fn no_share_is_uniform_rsi_and_old_failures_fade() {
        let mut s = StartSampler::new(100, 0.0);
        for _ in 0..20 {
            s.record(3, true);
        }
        let at_3 = draws_of(&s, 3);
        assert!((140..260).contains(&at_3), "{at_3}");
        for _ in 0..40 {
            s.record(3, false);
        }
        assert!(s.failure_rate(3) < 0.1);
        s.record(100, true); // past the last start frame: ignored
    }
}
