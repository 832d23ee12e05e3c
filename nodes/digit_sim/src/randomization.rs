//! Domain randomisation as in the paper: Gaussian noise on observations, gravity and actions,
//! plus ranges for friction and link masses.

use rand::Rng;
use serde::{Deserialize, Serialize};

/// Randomisation settings; everything is off by default.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct DomainRandomization {
    /// Standard deviation of the Gaussian noise added to every observation entry.
    pub observation_noise: f64,
    /// Standard deviation of the Gaussian noise added to every action entry (rad).
    pub action_noise: f64,
    /// Standard deviation (m/s²) of the per-episode perturbation of each gravity component.
    pub gravity_noise: f64,
    /// Ground friction coefficient drawn uniformly per episode (overrides the base value).
    pub friction_range: Option<(f64, f64)>,
    /// Per-link mass scale drawn uniformly per episode.
    pub mass_scale_range: Option<(f64, f64)>,
}

impl Default for DomainRandomization {
    fn default() -> Self {
        Self::off()
    }
}

impl DomainRandomization {
    /// No randomisation.
    pub fn off() -> Self {
        Self {
            observation_noise: 0.0,
            action_noise: 0.0,
            gravity_noise: 0.0,
            friction_range: None,
            mass_scale_range: None,
        }
    }

    /// The paper's settings (σ 0.02 observations, σ 0.4 gravity, σ 0.02 actions), with
    /// friction 0.7–1.3 and masses ±10 %.
    pub fn paper() -> Self {
        Self {
            observation_noise: 0.02,
            action_noise: 0.02,
            gravity_noise: 0.4,
            friction_range: Some((0.7, 1.3)),
            mass_scale_range: Some((0.9, 1.1)),
        }
    }

    /// These settings at `strength` (0: off, 1: as set): the noise σ scale with it and the
    /// ranges shrink toward their midpoints, so a curriculum can ramp randomisation in (the
    /// paper ramps it in linearly).
    pub fn scaled(&self, strength: f64) -> Self {
        let s = strength.clamp(0.0, 1.0);
        let shrink = |r: Option<(f64, f64)>| {
            r.map(|(lo, hi)| {
                let mid = 0.5 * (lo + hi);
                (mid + s * (lo - mid), mid + s * (hi - mid))
            })
        };
        Self {
            observation_noise: s * self.observation_noise,
            action_noise: s * self.action_noise,
            gravity_noise: s * self.gravity_noise,
            friction_range: shrink(self.friction_range),
            mass_scale_range: shrink(self.mass_scale_range),
        }
    }

    /// Whether any per-episode physics parameter is randomised.
    pub fn randomizes_physics(&self) -> bool {
        self.gravity_noise > 0.0 || self.friction_range.is_some() || self.mass_scale_range.is_some()
    }
}

/// Physics parameters drawn for one episode.
#[derive(Clone, Debug, PartialEq)]
pub struct EpisodePhysics {
    /// Gravity vector (m/s²).
    pub gravity: [f64; 3],
    /// Ground friction coefficient.
    pub friction: f64,
    /// Mass scale per rigid body (in the world's body order).
    pub mass_scales: Vec<f64>,
}

impl EpisodePhysics {
    /// Draws one episode's physics around the nominal gravity and friction.
    pub fn sample<R: Rng>(
        dr: &DomainRandomization,
        gravity: f64,
        friction: f64,
        num_bodies: usize,
        rng: &mut R,
    ) -> Self {
        let mut g = [0.0, 0.0, -gravity];
        if dr.gravity_noise > 0.0 {
            for c in &mut g {
                *c += dr.gravity_noise * normal(rng);
            }
        }
        let friction = match dr.friction_range {
            Some((lo, hi)) if hi > lo => rng.random_range(lo..hi),
            Some((lo, _)) => lo,
            None => friction,
        };
        let mass_scales = match dr.mass_scale_range {
            Some((lo, hi)) if hi > lo => {
                (0..num_bodies).map(|_| rng.random_range(lo..hi)).collect()
            }
            Some((lo, _)) => vec![lo; num_bodies],
            None => vec![1.0; num_bodies],
        };
        Self {
            gravity: g,
            friction,
            mass_scales,
        }
    }
}

/// Adds `N(0, sigma²)` noise to every entry (nothing when `sigma` is zero).
pub fn add_noise<R: Rng>(values: &mut [f64], sigma: f64, rng: &mut R) {
    if sigma > 0.0 {
        for v in values {
            *v += sigma * normal(rng);
        }
    }
}

/// One draw from the standard normal distribution (Box–Muller; the project's one sampler, so
/// as not to pull in `rand_distr` for one function).
pub fn normal<R: Rng>(rng: &mut R) -> f64 {
    // 1 − u keeps the logarithm's argument in (0, 1].
    let u1: f64 = 1.0 - rng.random::<f64>();
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}
