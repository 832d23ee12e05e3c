//! The policy observation: the robot observation (THE observation, `robot_model::observe`,
//! the discriminator's state), the phase, the reference a few frames ahead and the previous
//! action. Training ([`crate::env`]) and the deployed [`crate::policy::Policy`] both build
//! it here, so a policy sees on the robot what it saw in training.

use nalgebra::Isometry3;
use robot_model::KinematicState;
use robot_model::observation::heading_rotation;
use serde::{Deserialize, Serialize};

use crate::reference::PreparedReference;

/// What the policy sees beyond the robot observation and the phase.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ObservationConfig {
    /// Reference frames ahead of the current one to show (MimicKit: 1, 2, 3): for each, the
    /// reference root position and rotation relative to the robot's root in its heading
    /// frame, and the reference motor positions.
    pub ahead: Vec<usize>,
    /// Show the previous action (policy units).
    pub previous_action: bool,
}

impl Default for ObservationConfig {
    fn default() -> Self {
        Self {
            ahead: vec![1, 2, 3],
            previous_action: true,
        }
    }
}

impl ObservationConfig {
    /// The robot observation and the phase only (runs whose settings predate the choice).
    pub fn legacy() -> Self {
        Self {
            ahead: Vec::new(),
            previous_action: false,
        }
    }

    /// Length of the policy observation for a robot observation of `state_dim` and
    /// `motors` motors.
    pub fn dim(&self, state_dim: usize, motors: usize) -> usize {
        state_dim
            + 1
            + self.ahead.len() * (9 + motors)
            + if self.previous_action { motors } else { 0 }
    }
}

/// One name per slot of the policy observation, after the robot observation's `robot`
/// names: `phase`, then for each frame ahead `k` `ref{k}_root_dx…dz`, `ref{k}_tangent_x…z`,
/// `ref{k}_normal_x…z` and `ref{k}_q_{motor}`, then `previous_action_{motor}`.
pub fn slot_names(cfg: &ObservationConfig, robot: &[String], motors: &[String]) -> Vec<String> {
    let mut names = robot.to_vec();
    names.push("phase".into());
    for &k in &cfg.ahead {
        for part in ["root_d", "tangent_", "normal_"] {
            names.extend(["x", "y", "z"].map(|c| format!("ref{k}_{part}{c}")));
        }
        names.extend(motors.iter().map(|m| format!("ref{k}_q_{m}")));
    }
    if cfg.previous_action {
        names.extend(motors.iter().map(|m| format!("previous_action_{m}")));
    }
    names
}

/// Where the robot is and what it did: the inputs of one policy observation besides the
/// reference.
pub struct ObservationInput<'a> {
    /// The robot observation (`robot_model::observe` of `state`).
    pub robot: &'a [f64],
    /// The robot's kinematic state (its root pose places the reference frames ahead).
    pub state: &'a KinematicState,
    /// The current reference frame.
    pub frame: usize,
    /// The previous action (policy units; zeros at an episode's start).
    pub previous_action: &'a [f32],
    /// Pose of the reference's world frame in the robot's world frame (identity in
    /// training, where episodes start on the reference; set when a skill starts on a robot).
    pub anchor: &'a Isometry3<f64>,
}

/// Appends the policy observation of `input` to `out`.
pub fn push(
    cfg: &ObservationConfig,
    reference: &PreparedReference,
    input: &ObservationInput<'_>,
    out: &mut Vec<f64>,
) {
    out.extend_from_slice(input.robot);
    let last = (reference.len().max(2) - 1) as f64;
    let f = reference.clamp(input.frame);
    out.push(f as f64 / last);
    let root = &input.state.root_pose;
    let heading_inv = heading_rotation(&root.rotation).inverse();
    for &k in &cfg.ahead {
        let g = reference.clamp(f + k);
        let ref_root = input.anchor * reference.states[g].root_pose;
        let dp = heading_inv * (ref_root.translation.vector - root.translation.vector);
        let rot = heading_inv * ref_root.rotation;
        out.extend_from_slice(dp.as_slice());
        out.extend_from_slice((rot * nalgebra::Vector3::x()).as_slice());
        out.extend_from_slice((rot * nalgebra::Vector3::z()).as_slice());
        out.extend_from_slice(&reference.motor_q[g]);
    }
    if cfg.previous_action {
        out.extend(input.previous_action.iter().map(|&a| a as f64));
    }
}

/// The anchor that puts reference frame `frame` on the robot at `state`: the same heading and
/// ground position (heights are not moved: both stand on the ground).
pub fn anchor_at(
    reference: &PreparedReference,
    frame: usize,
    state: &KinematicState,
) -> Isometry3<f64> {
    let r = &reference.states[reference.clamp(frame)].root_pose;
    let planar = |p: &Isometry3<f64>| {
        Isometry3::from_parts(
            nalgebra::Translation3::new(p.translation.x, p.translation.y, 0.0),
            heading_rotation(&p.rotation),
        )
    };
    planar(&state.root_pose) * planar(r).inverse()
}
