//! Actions (policy units) → motor position targets: one map for training ([`crate::env`])
//! and the deployed [`crate::policy::Policy`], so a policy drives the robot exactly as it was
//! trained to.

use digit_sim::SimShared;

use crate::config::{ActionMode, ImitationConfig};

/// Actions (policy units) → 20 motor position targets, as configured for training.
#[derive(Clone, Debug)]
pub struct ActionMap {
    mode: ActionMode,
    leg_scale: f64,
    arm_scale: f64,
    clip: f64,
    leg: Vec<bool>,
    centre: Vec<f64>,
    half: Vec<f64>,
}

impl ActionMap {
    /// The map for the robot in `shared` with the settings of `cfg`.
    pub fn new(shared: &SimShared, cfg: &ImitationConfig) -> Self {
        let names = &shared.mechanism.motor_names;
        let leg = names
            .iter()
            .map(|m| !(m.contains("shoulder") || m.contains("elbow")))
            .collect();
        let stand = shared.motor_positions(&shared.standing);
        let n = shared.motors.limits.len();
        let (mut centre, mut half) = (vec![0.0; n], vec![0.0; n]);
        for (m, &(lo, hi)) in shared.motors.limits.iter().enumerate() {
            if lo.is_finite() && hi.is_finite() {
                centre[m] = 0.5 * (lo + hi);
                half[m] = 0.5 * (hi - lo);
            } else {
                centre[m] = stand[m];
                half[m] = 1.0;
            }
        }
        Self {
            mode: cfg.action_mode,
            leg_scale: cfg.leg_scale,
            arm_scale: cfg.arm_scale,
            clip: cfg.action_clip,
            leg,
            centre,
            half,
        }
    }

    /// Motors.
    pub fn len(&self) -> usize {
        self.leg.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.leg.is_empty()
    }

    /// How actions become targets.
    pub fn mode(&self) -> ActionMode {
        self.mode
    }

    /// Each motor's residual scale (rad per policy unit): the leg or the arm scale.
    pub fn scales(&self) -> Vec<f64> {
        self.leg
            .iter()
            .map(|&l| if l { self.leg_scale } else { self.arm_scale })
            .collect()
    }

    /// Residual actions are clipped to ±this before scaling.
    pub fn clip(&self) -> f64 {
        self.clip
    }

    /// Absolute mode: each motor's range centre and half range (rad).
    pub fn range(&self) -> (&[f64], &[f64]) {
        (&self.centre, &self.half)
    }

    /// Appends the targets of one robot's `actions` to `out`; `next_reference` is the
    /// reference motor pose of the next frame (the residual mode's base).
    pub fn targets(&self, actions: &[f32], next_reference: &[f64], out: &mut Vec<f64>) {
        for (m, &a) in actions.iter().enumerate().take(self.len()) {
            let a = a as f64;
            out.push(match self.mode {
                ActionMode::Residual => {
                    let s = if self.leg[m] {
                        self.leg_scale
                    } else {
                        self.arm_scale
                    };
                    next_reference[m] + s * a.clamp(-self.clip, self.clip)
                }
                ActionMode::Absolute => self.centre[m] + self.half[m] * a.clamp(-1.0, 1.0),
            });
        }
    }
}
