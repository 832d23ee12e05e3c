//! THE observation: the one function that turns a [`KinematicState`] into the policy's and
//! the discriminator's state vector, used alike on simulated states and reference frames.
//!
//! Layout (Digit: 69 numbers, as in the paper), in this order:
//!
//! | slots | content | frame |
//! |---|---|---|
//! | 1 | root height z | world |
//! | 3 | root x axis ("tangent"), first column of `R_h⁻¹ R` | heading |
//! | 3 | root z axis ("normal"), third column of `R_h⁻¹ R` | heading |
//! | 3 | root linear velocity | heading |
//! | 3 | root angular velocity | heading |
//! | n | observed joint positions ([`RobotModel::observed_joints`]) | — |
//! | n | observed joint velocities | — |
//! | 3·e | end-effector positions minus root position ([`RobotModel::end_effectors`]) | heading |
//!
//! The *heading frame* is the world frame turned about z by the root's yaw (the direction
//! its x axis points, projected on the ground), placed at the root. Expressing everything
//! in it makes the observation independent of where the robot stands and which way it
//! faces, while keeping roll and pitch (which gravity makes matter) visible.
//!
//! "World" here is the gravity-level frame, z against gravity, as an IMU's attitude
//! estimate is: where a simulation tilts gravity (domain randomisation) the robot senses
//! its tilt against that gravity, not against the ground ([`gravity_level`]). The root
//! height stays the height above the ground.
//!
//! Digit observes its 20 motors plus the two tarsus joints: the achilles rods tie the
//! tarsus to the knee only through the stiff shin and heel springs, so the tarsus angle
//! carries the spring deflection, while the toe pitch and roll follow from the toe motors
//! through rigid rods. With the loops, these 22 determine the pose up to the springs.

use std::ops::Range;

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};

use crate::kinematics::KinematicState;
use crate::model::RobotModel;

/// Observation length for the shipped Digit model: 1 + 6 + 3 + 3 + 22 + 22 + 12.
pub const DIGIT_OBSERVATION_DIM: usize = 69;

/// Observation length for a model: `13 + 2·observed joints + 3·end effectors`.
pub fn observation_dim(model: &RobotModel) -> usize {
    13 + 2 * model.observed_joints().len() + 3 * model.end_effectors().len()
}

/// Where each part of the observation sits, and a name for every slot.
#[derive(Debug, Clone, PartialEq)]
pub struct ObservationLayout {
    /// One name per slot, e.g. `root_height`, `root_tangent_x`, `q_left_knee`,
    /// `qd_left_knee`, `ee_left_hand_x`.
    pub names: Vec<String>,
    /// Root height.
    pub root_height: Range<usize>,
    /// Tangent (x axis) then normal (z axis) of the root, heading frame.
    pub root_orientation: Range<usize>,
    /// Root linear velocity, heading frame.
    pub root_linear_velocity: Range<usize>,
    /// Root angular velocity, heading frame.
    pub root_angular_velocity: Range<usize>,
    /// Observed joint positions.
    pub joint_positions: Range<usize>,
    /// Observed joint velocities.
    pub joint_velocities: Range<usize>,
    /// End-effector positions relative to the root, heading frame, xyz per frame.
    pub end_effector_positions: Range<usize>,
}

impl ObservationLayout {
    /// The layout of [`observe`] for `model`.
    pub fn new(model: &RobotModel) -> Self {
        let mut names = vec!["root_height".to_owned()];
        for axis in ["tangent", "normal"] {
            for c in ["x", "y", "z"] {
                names.push(format!("root_{axis}_{c}"));
            }
        }
        for v in ["root_linear_velocity", "root_angular_velocity"] {
            for c in ["x", "y", "z"] {
                names.push(format!("{v}_{c}"));
            }
        }
        let joints = model.joint_names(model.observed_joints());
        names.extend(joints.iter().map(|j| format!("q_{j}")));
        names.extend(joints.iter().map(|j| format!("qd_{j}")));
        for ee in model.link_names(model.end_effectors()) {
            for c in ["x", "y", "z"] {
                names.push(format!("ee_{ee}_{c}"));
            }
        }
        let n = joints.len();
        let e = model.end_effectors().len();
        ObservationLayout {
            names,
            root_height: 0..1,
            root_orientation: 1..7,
            root_linear_velocity: 7..10,
            root_angular_velocity: 10..13,
            joint_positions: 13..13 + n,
            joint_velocities: 13 + n..13 + 2 * n,
            end_effector_positions: 13 + 2 * n..13 + 2 * n + 3 * e,
        }
    }

    /// Total length.
    pub fn dim(&self) -> usize {
        self.names.len()
    }
}

/// The heading rotation of a root orientation: yaw only, about world z.
pub fn heading_rotation(root: &UnitQuaternion<f64>) -> UnitQuaternion<f64> {
    let x = root * Vector3::x();
    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), x.y.atan2(x.x))
}

/// The rotation that takes world vectors into the gravity-level frame: the shortest turn of
/// the gravity direction `gravity` onto −z. Exactly the identity for gravity along −z.
pub fn gravity_level(gravity: &Vector3<f64>) -> UnitQuaternion<f64> {
    if gravity.x == 0.0 && gravity.y == 0.0 {
        return UnitQuaternion::identity();
    }
    UnitQuaternion::rotation_between(gravity, &-Vector3::z())
        .unwrap_or_else(UnitQuaternion::identity)
}

/// The observation vector of `state` (see the module docs for the layout).
pub fn observe(model: &RobotModel, state: &KinematicState) -> Vec<f64> {
    let mut out = vec![0.0; observation_dim(model)];
    observe_into(model, state, &mut out);
    out
}

/// Writes the observation into `out`, which must have [`observation_dim`] entries.
///
/// # Panics
/// If `out` has the wrong length or the state the wrong number of joints.
pub fn observe_into(model: &RobotModel, state: &KinematicState, out: &mut [f64]) {
    let poses = model.forward_kinematics(state);
    observe_from_poses(model, state, &poses, &UnitQuaternion::identity(), out);
}

/// As [`observe_into`], reusing link poses already computed for `state`, with world vectors
/// turned by `level` ([`gravity_level`] of the gravity the robot feels) before the heading.
pub fn observe_from_poses(
    model: &RobotModel,
    state: &KinematicState,
    poses: &[Isometry3<f64>],
    level: &UnitQuaternion<f64>,
    out: &mut [f64],
) {
    assert_eq!(
        out.len(),
        observation_dim(model),
        "observation buffer has the wrong length"
    );
    let root = &state.root_pose;
    let sensed = level * root.rotation;
    let heading_inv = heading_rotation(&sensed).inverse() * level;
    let local = heading_inv * root.rotation;
    let tangent = local * Vector3::x();
    let normal = local * Vector3::z();
    let v = heading_inv * state.root_linear_velocity;
    let w = heading_inv * state.root_angular_velocity;
    out[0] = root.translation.z;
    out[1..4].copy_from_slice(tangent.as_slice());
    out[4..7].copy_from_slice(normal.as_slice());
    out[7..10].copy_from_slice(v.as_slice());
    out[10..13].copy_from_slice(w.as_slice());
    let obs = model.observed_joints();
    let n = obs.len();
    for (k, &j) in obs.iter().enumerate() {
        out[13 + k] = state.q[j];
        out[13 + n + k] = state.qd[j];
    }
    let base = 13 + 2 * n;
    let root_p = Point3::from(root.translation.vector);
    for (k, &l) in model.end_effectors().iter().enumerate() {
        let p = Point3::from(poses[l].translation.vector);
        let rel = heading_inv * (p - root_p);
        out[base + 3 * k..base + 3 * k + 3].copy_from_slice(rel.as_slice());
    }
}
