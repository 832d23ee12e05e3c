//! The last stage before targets leave the runner: joint limits and a bound on how far a
//! target may move in one control period. Every published target passes through here.

/// Limits the motor targets: within `[lower, upper]` of each motor and at most
/// `max_step` (rad) from the previously published target.
#[derive(Clone, Debug)]
pub struct SafetyFilter {
    lower: Vec<f64>,
    upper: Vec<f64>,
    /// Largest change of a target per control period (rad).
    pub max_step: f64,
    last: Option<Vec<f64>>,
    clamped: u64,
}

/// What the filter did to one set of targets.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FilterReport {
    /// Targets moved back inside the joint limits.
    pub limited: usize,
    /// Targets slowed by the per-period bound.
    pub rate_limited: usize,
}

impl SafetyFilter {
    /// For motors with `limits` (lower, upper); infinite bounds are left open.
    pub fn new(limits: &[(f64, f64)], max_step: f64) -> Self {
        Self {
            lower: limits.iter().map(|l| l.0).collect(),
            upper: limits.iter().map(|l| l.1).collect(),
            max_step,
            last: None,
            clamped: 0,
        }
    }

    /// Starts the rate bound from `targets` (e.g. the measured motor positions when a
    /// skill starts), so the first published targets are near where the robot is.
    pub fn reset(&mut self, targets: &[f64]) {
        self.last = Some(self.clamp_to_limits(targets.to_vec()));
    }

    /// The previously published targets.
    pub fn last(&self) -> Option<&[f64]> {
        self.last.as_deref()
    }

    /// Targets changed by the filter since start.
    pub fn clamped_total(&self) -> u64 {
        self.clamped
    }

    fn clamp_to_limits(&self, mut t: Vec<f64>) -> Vec<f64> {
        for (m, v) in t.iter_mut().enumerate() {
            *v = v.max(self.lower[m]).min(self.upper[m]);
        }
        t
    }

    /// Filters `targets` in place. A non-finite target is replaced by the previous one
    /// (or refused when there is none: returns `None`).
    pub fn apply(&mut self, targets: &mut [f64]) -> Option<FilterReport> {
        let mut rep = FilterReport::default();
        for (m, v) in targets.iter_mut().enumerate() {
            if !v.is_finite() {
                *v = self.last.as_ref()?[m];
            }
            let c = v.max(self.lower[m]).min(self.upper[m]);
            if c != *v {
                rep.limited += 1;
                *v = c;
            }
            if let Some(last) = &self.last {
                let lo = last[m] - self.max_step;
                let hi = last[m] + self.max_step;
                let c = v.max(lo).min(hi);
                if c != *v {
                    rep.rate_limited += 1;
                    *v = c;
                }
            }
        }
        self.clamped += (rep.limited + rep.rate_limited) as u64;
        self.last = Some(targets.to_vec());
        Some(rep)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits_and_rate_bound() {
        let mut f = SafetyFilter::new(&[(-1.0, 1.0), (f64::NEG_INFINITY, f64::INFINITY)], 0.1);
        f.reset(&[0.0, 0.0]);
        let mut t = [5.0, -0.05];
        let r = f.apply(&mut t).unwrap();
        assert_eq!(t, [0.1, -0.05]);
        assert_eq!(r.rate_limited, 1);
        assert_eq!(r.limited, 1);
        let mut t = [f64::NAN, 0.0];
        f.apply(&mut t).unwrap();
        assert_eq!(t, [0.1, 0.0]);
    }

    #[test]
    fn nan_without_history_is_refused() {
        let mut f = SafetyFilter::new(&[(-1.0, 1.0)], 0.1);
        assert!(f.apply(&mut [f64::NAN]).is_none());
    }
}
