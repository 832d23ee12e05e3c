//! The balance curriculum: an assistive wrench on the pelvis that pulls it toward the
//! reference root (a PD force and torque, as in Yu, Turk & Liu 2018), scaled by a factor
//! that fades to zero as the policy stops falling. The remaining scale is logged: it says
//! how much help the reference still needs, a feasibility meter for the motion.

use nalgebra::Vector3;
use robot_model::KinematicState;
use serde::{Deserialize, Serialize};

use crate::tracking::rotation_error;

/// Settings of the assistive wrench and its schedule.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct AssistConfig {
    /// Whether training starts with an assist.
    pub enabled: bool,
    /// Scale at the start of training (1: the full PD below).
    pub initial_scale: f64,
    /// Position gain (N/m).
    pub kp: f64,
    /// Velocity gain (N·s/m).
    pub kd: f64,
    /// Orientation gain (N·m/rad).
    pub kp_rot: f64,
    /// Angular-velocity gain (N·m·s/rad).
    pub kd_rot: f64,
    /// Largest force (N): a bit under Digit's weight (470 N), so the assist helps balance
    /// but cannot carry the robot.
    pub max_force: f64,
    /// Largest torque (N·m).
    pub max_torque: f64,
    /// The scale drops by `step` after an iteration whose fall fraction is at most this …
    pub fade_below_fall_frac: f64,
    /// … and rises by `step` / 2 after one whose fall fraction exceeds `raise_above_fall_frac`.
    pub raise_above_fall_frac: f64,
    /// Change of the scale per iteration.
    pub step: f64,
}

impl Default for AssistConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            initial_scale: 1.0,
            kp: 2000.0,
            kd: 200.0,
            kp_rot: 600.0,
            kd_rot: 60.0,
            max_force: 400.0,
            max_torque: 200.0,
            fade_below_fall_frac: 0.1,
            raise_above_fall_frac: 0.5,
            step: 0.02,
        }
    }
}

impl AssistConfig {
    /// No assist (runs whose settings predate the curriculum).
    pub fn off() -> Self {
        Self {
            enabled: false,
            ..Self::default()
        }
    }

    /// The scale a run starts with.
    pub fn start_scale(&self) -> f64 {
        if self.enabled {
            self.initial_scale.clamp(0.0, 1.0)
        } else {
            0.0
        }
    }

    /// The scale after an iteration in which `fall_frac` of the finished episodes fell
    /// (`None`: no episode finished, keep it). Once zero it stays zero: the curriculum ends.
    pub fn next_scale(&self, scale: f64, fall_frac: Option<f64>) -> f64 {
        let Some(f) = fall_frac else { return scale };
        if scale <= 0.0 {
            return 0.0;
        }
        if f <= self.fade_below_fall_frac {
            (scale - self.step).max(0.0)
        } else if f > self.raise_above_fall_frac {
            (scale + 0.5 * self.step).min(self.initial_scale.max(scale))
        } else {
            scale
        }
    }

    /// Force and torque (world) pulling `state`'s pelvis toward the reference state `target`,
    /// times `scale`, clamped to the limits.
    pub fn wrench(
        &self,
        scale: f64,
        state: &KinematicState,
        target: &KinematicState,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let dp = target.root_pose.translation.vector - state.root_pose.translation.vector;
        let dv = target.root_linear_velocity - state.root_linear_velocity;
        let dr = rotation_error(&state.root_pose.rotation, &target.root_pose.rotation);
        let dw = target.root_angular_velocity - state.root_angular_velocity;
        let f = clamp_norm((self.kp * dp + self.kd * dv) * scale, self.max_force);
        let t = clamp_norm(
            (self.kp_rot * dr + self.kd_rot * dw) * scale,
            self.max_torque,
        );
        (f, t)
    }
}

fn clamp_norm(v: Vector3<f64>, max: f64) -> Vector3<f64> {
    let n = v.norm();
    if n > max { v * (max / n) } else { v }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Isometry3, Translation3, UnitQuaternion};

    #[test]
    fn the_scale_fades_when_the_policy_stays_up_and_ends_at_zero() {
        let c = AssistConfig::default();
        let mut s = c.start_scale();
        for _ in 0..100 {
            s = c.next_scale(s, Some(0.0));
        }
        assert_eq!(s, 0.0);
        // Zero is final, however badly the policy then does.
        assert_eq!(c.next_scale(0.0, Some(1.0)), 0.0);
        // Falling raises it again, but not above the start.
        assert!(c.next_scale(0.5, Some(0.9)) > 0.5);
        assert!(c.next_scale(1.0, Some(0.9)) <= 1.0);
        assert_eq!(c.next_scale(0.5, None), 0.5);
        assert_eq!(AssistConfig::off().start_scale(), 0.0);
    }

    #[test]
    fn the_wrench_pulls_toward_the_reference_within_its_limits() {
        let c = AssistConfig::default();
        let mut a = KinematicState::zero(0);
        let mut b = KinematicState::zero(0);
        a.root_pose =
            Isometry3::from_parts(Translation3::new(0.0, 0.0, 0.9), UnitQuaternion::identity());
        b.root_pose = Isometry3::from_parts(
            Translation3::new(0.1, 0.0, 0.9),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.2),
        );
        let (f, t) = c.wrench(1.0, &a, &b);
        assert!((f.x - 200.0).abs() < 1e-9 && f.y.abs() < 1e-12);
        assert!((t.z - 120.0).abs() < 1e-9);
        let (f, _) = c.wrench(
            1.0,
            &a,
            &KinematicState {
                root_pose: Isometry3::translation(5.0, 0.0, 0.9),
                ..b.clone()
            },
        );
        assert!((f.norm() - c.max_force).abs() < 1e-9);
        let (f, t) = c.wrench(0.0, &a, &b);
        assert_eq!((f.norm(), t.norm()), (0.0, 0.0));
    }
}
