//! The task reward of motion imitation and the deviation that ends an episode early.
//!
//! [`TaskReward::Tracking`] is DeepMimic's objective in MimicKit's form: joint pose, joint
//! velocity, root pose tracked globally, root velocity and key bodies (hands and feet), each
//! `exp(−scale · error²)`, weighted. It expresses locomotion and balance: a policy that
//! stands still loses the root terms of a walk. [`TaskReward::HandAndJoints`] is the first
//! reward of this project (motor pose and the right hand), kept for runs trained with it.

use nalgebra::{UnitQuaternion, Vector3};
use robot_model::KinematicState;
use serde::{Deserialize, Serialize};

use crate::reference::PreparedReference;

/// Weights and scales of the tracking reward (MimicKit's DeepMimic defaults for the weights;
/// the pose scale is DeepMimic's original 2 for a sum over Digit's 20 motors).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct TrackingWeights {
    /// Weight of `exp(−pose_scale Σ Δq²)` over the motors.
    pub pose: f64,
    /// Weight of `exp(−velocity_scale Σ Δq̇²)` over the motors.
    pub velocity: f64,
    /// Weight of `exp(−root_pose_scale (‖Δp_root‖² + 0.1 Δθ_root²))`, world frame.
    pub root_pose: f64,
    /// Weight of `exp(−root_velocity_scale (‖Δv_root‖² + 0.1 ‖Δω_root‖²))`.
    pub root_velocity: f64,
    /// Weight of `exp(−key_body_scale Σ ‖Δp_key‖²)` over hands and feet (relative to the root).
    pub key_bodies: f64,
    /// Scale of the pose term (1/rad²).
    pub pose_scale: f64,
    /// Scale of the joint-velocity term (s²/rad²).
    pub velocity_scale: f64,
    /// Scale of the root-pose term (1/m²).
    pub root_pose_scale: f64,
    /// Scale of the root-velocity term (s²/m²).
    pub root_velocity_scale: f64,
    /// Scale of the key-body term (1/m²).
    pub key_body_scale: f64,
}

impl Default for TrackingWeights {
    fn default() -> Self {
        Self {
            pose: 0.5,
            velocity: 0.1,
            root_pose: 0.15,
            root_velocity: 0.1,
            key_bodies: 0.15,
            pose_scale: 2.0,
            velocity_scale: 0.1,
            root_pose_scale: 5.0,
            root_velocity_scale: 1.0,
            key_body_scale: 10.0,
        }
    }
}

/// The task (tracking) reward's form.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TaskReward {
    /// `0.5 exp(−Σ Δq² / joint_sigma2) + 0.5 exp(−‖Δp_hand‖² / hand_sigma2)`: motor pose and
    /// the right hand relative to the pelvis (no root, velocity or feet terms).
    HandAndJoints {
        /// rad².
        joint_sigma2: f64,
        /// m².
        hand_sigma2: f64,
    },
    /// DeepMimic tracking ([`TrackingWeights`]).
    Tracking(TrackingWeights),
}

impl Default for TaskReward {
    fn default() -> Self {
        TaskReward::Tracking(TrackingWeights::default())
    }
}

/// The errors the tracking terms are made of, for one state against one reference frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TrackingErrors {
    /// Σ Δq² over the motors (rad²).
    pub pose2: f64,
    /// Σ Δq̇² over the motors (rad²/s²).
    pub velocity2: f64,
    /// ‖Δp_root‖ (m), world frame.
    pub root_position: f64,
    /// Angle of the root rotation error (rad).
    pub root_angle: f64,
    /// ‖Δv_root‖² + 0.1 ‖Δω_root‖².
    pub root_velocity2: f64,
    /// Σ ‖Δp_key‖² over the key bodies, relative to the root (m²).
    pub key2: f64,
    /// Largest key-body error (m), relative to the root.
    pub key_max: f64,
    /// Mean key-body error (m), relative to the root.
    pub key_mean: f64,
}

/// Errors of `state` against reference frame `frame`; `motor_slots` are the motors' state
/// slots and `key` the state's key-body positions ([`crate::reference::key_positions`]).
pub fn errors(
    reference: &PreparedReference,
    frame: usize,
    state: &KinematicState,
    motor_slots: &[usize],
    key: &[Vector3<f64>],
) -> TrackingErrors {
    let r = &reference.states[frame];
    let sq = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>();
    let q: Vec<f64> = motor_slots.iter().map(|&j| state.q[j]).collect();
    let qd: Vec<f64> = motor_slots.iter().map(|&j| state.qd[j]).collect();
    let dq = (r.root_pose.rotation.inverse() * state.root_pose.rotation).angle();
    let dv = (state.root_linear_velocity - r.root_linear_velocity).norm_squared()
        + 0.1 * (state.root_angular_velocity - r.root_angular_velocity).norm_squared();
    let (mut key2, mut key_max, mut key_sum) = (0.0, 0.0f64, 0.0);
    for (a, b) in key.iter().zip(&reference.key_positions[frame]) {
        let d = (a - b).norm();
        key2 += d * d;
        key_max = key_max.max(d);
        key_sum += d;
    }
    TrackingErrors {
        pose2: sq(&q, &reference.motor_q[frame]),
        velocity2: sq(&qd, &reference.motor_qd[frame]),
        root_position: (state.root_pose.translation.vector - r.root_pose.translation.vector).norm(),
        root_angle: dq,
        root_velocity2: dv,
        key2,
        key_max,
        key_mean: key_sum / key.len().max(1) as f64,
    }
}

/// The tracking reward in [0, 1] for errors `e`.
pub fn tracking_reward(w: &TrackingWeights, e: &TrackingErrors) -> f64 {
    let root_pose2 = e.root_position.powi(2) + 0.1 * e.root_angle.powi(2);
    w.pose * (-w.pose_scale * e.pose2).exp()
        + w.velocity * (-w.velocity_scale * e.velocity2).exp()
        + w.root_pose * (-w.root_pose_scale * root_pose2).exp()
        + w.root_velocity * (-w.root_velocity_scale * e.root_velocity2).exp()
        + w.key_bodies * (-w.key_body_scale * e.key2).exp()
}

/// Rotation vector (axis × angle) taking `from` to `to`, world axes.
pub fn rotation_error(from: &UnitQuaternion<f64>, to: &UnitQuaternion<f64>) -> Vector3<f64> {
    (to * from.inverse()).scaled_axis()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn perfect_tracking_earns_the_sum_of_the_weights() {
        let w = TrackingWeights::default();
        let r = tracking_reward(&w, &TrackingErrors::default());
        let sum = w.pose + w.velocity + w.root_pose + w.root_velocity + w.key_bodies;
        assert!((r - sum).abs() < 1e-12);
    }

    #[test]
    fn a_root_left_behind_loses_the_root_term() {
        let w = TrackingWeights::default();
        let still = TrackingErrors {
            root_position: 0.5,
            root_velocity2: 0.25,
            ..Default::default()
        };
        let r = tracking_reward(&w, &still);
        let full = tracking_reward(&w, &TrackingErrors::default());
        // 0.5 m behind and 0.5 m/s too slow: root pose ×e^−1.25, root velocity ×e^−0.25.
        let lost =
            w.root_pose * (1.0 - (-1.25f64).exp()) + w.root_velocity * (1.0 - (-0.25f64).exp());
        assert!((full - r - lost).abs() < 1e-12);
    }
}
