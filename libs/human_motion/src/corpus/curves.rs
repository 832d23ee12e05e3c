//! Smooth curves for procedural motion: easing, Hermite segments, monotone keyframe
//! tracks, Gaussian smoothing and a smooth minimum.

use std::f64::consts::PI;

/// Minimum-jerk easing from 0 to 1 (zero velocity and acceleration at both ends).
pub(crate) fn minjerk(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
}

/// `sin²(πs)`: a bump from 0 up to 1 and back, with zero slope at both ends.
pub(crate) fn bump(s: f64) -> f64 {
    if !(0.0..=1.0).contains(&s) {
        return 0.0;
    }
    (PI * s).sin().powi(2)
}

/// Cubic Hermite value at `t` between `(t0, p0, v0)` and `(t1, p1, v1)`.
pub(crate) fn hermite(t0: f64, t1: f64, p0: f64, p1: f64, v0: f64, v1: f64, t: f64) -> f64 {
    let h = t1 - t0;
    let s = ((t - t0) / h).clamp(0.0, 1.0);
    let (s2, s3) = (s * s, s * s * s);
    (2.0 * s3 - 3.0 * s2 + 1.0) * p0
        + (s3 - 2.0 * s2 + s) * h * v0
        + (-2.0 * s3 + 3.0 * s2) * p1
        + (s3 - s2) * h * v1
}

/// A keyframed scalar, interpolated by a monotone cubic (Fritsch–Carlson): smooth,
/// with no overshoot between keys; constant before the first and after the last key.
#[derive(Debug, Clone, Default)]
pub(crate) struct Track {
    keys: Vec<(f64, f64)>,
}

impl Track {
    pub(crate) fn new() -> Self {
        Self { keys: Vec::new() }
    }

    /// Adds a key at time `t` (times must increase).
    pub(crate) fn key(mut self, t: f64, v: f64) -> Self {
        self.push(t, v);
        self
    }

    pub(crate) fn push(&mut self, t: f64, v: f64) {
        if let Some(&(lt, _)) = self.keys.last() {
            debug_assert!(t > lt, "track keys must increase in time");
            if t <= lt {
                return;
            }
        }
        self.keys.push((t, v));
    }

    /// Time of the last key.
    pub(crate) fn end(&self) -> f64 {
        self.keys.last().map_or(0.0, |k| k.0)
    }

    pub(crate) fn eval(&self, t: f64) -> f64 {
        let k = &self.keys;
        match k.len() {
            0 => return 0.0,
            1 => return k[0].1,
            _ => {}
        }
        if t <= k[0].0 {
            return k[0].1;
        }
        if t >= k[k.len() - 1].0 {
            return k[k.len() - 1].1;
        }
        let i = k.partition_point(|&(kt, _)| kt <= t) - 1;
        let slope = |a: usize| (k[a + 1].1 - k[a].1) / (k[a + 1].0 - k[a].0);
        let tangent = |j: usize| -> f64 {
            if j == 0 || j == k.len() - 1 {
                return 0.0; // rest at the ends
            }
            let (d0, d1) = (slope(j - 1), slope(j));
            if d0 * d1 <= 0.0 {
                0.0
            } else {
                // Weighted harmonic mean keeps the curve monotone between keys.
                let (h0, h1) = (k[j].0 - k[j - 1].0, k[j + 1].0 - k[j].0);
                let (w1, w2) = (2.0 * h1 + h0, h1 + 2.0 * h0);
                (w1 + w2) / (w1 / d0 + w2 / d1)
            }
        };
        hermite(
            k[i].0,
            k[i + 1].0,
            k[i].1,
            k[i + 1].1,
            tangent(i),
            tangent(i + 1),
            t,
        )
    }
}

/// Gaussian smoothing of a sampled scalar (σ in samples, kernel cut at 3σ), edges held
/// ("nearest").
pub(crate) fn smooth(x: &[f64], sigma: f64) -> Vec<f64> {
    if sigma <= 0.0 || x.is_empty() {
        return x.to_vec();
    }
    crate::features::gaussian_filter(x, sigma, (3.0 * sigma).ceil() as isize)
}

/// A smooth minimum never above the true minimum (log-sum-exp with scale `k`).
pub(crate) fn softmin(values: &[f64], k: f64) -> f64 {
    let m = values.iter().copied().fold(f64::INFINITY, f64::min);
    let s: f64 = values.iter().map(|v| (-(v - m) / k).exp()).sum();
    m - k * s.ln()
}

/// Shortest signed angle from `a` to `b`.
pub(crate) fn angle_diff(a: f64, b: f64) -> f64 {
    let mut d = (b - a) % (2.0 * PI);
    if d > PI {
        d -= 2.0 * PI;
    } else if d < -PI {
        d += 2.0 * PI;
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn curves_behave() {
        assert_eq!(minjerk(0.0), 0.0);
        assert!((minjerk(1.0) - 1.0).abs() < 1e-12);
        assert!((minjerk(0.5) - 0.5).abs() < 1e-12);
        let tr = Track::new()
            .key(0.0, 0.0)
            .key(1.0, 2.0)
            .key(2.0, 2.0)
            .key(3.0, -1.0);
        for i in 0..=300 {
            let t = i as f64 / 100.0;
            let v = tr.eval(t);
            assert!((-1.0..=2.0).contains(&v), "overshoot {v} at {t}");
        }
        assert!((tr.eval(1.0) - 2.0).abs() < 1e-12);
        assert!(softmin(&[1.0, 5.0], 0.01) <= 1.0);
        assert!((softmin(&[1.0, 5.0], 0.01) - 1.0).abs() < 1e-9);
        assert!((angle_diff(3.0, -3.0) - (2.0 * PI - 6.0)).abs() < 1e-12);
        let s = smooth(&[0.0, 0.0, 1.0, 0.0, 0.0], 1.0);
        assert!(s[2] < 1.0 && s[1] > 0.0);
    }
}
