//! Closed kinematic loops, which URDF cannot hold, and the companion file that describes them.
//!
//! Each loop is a rigid rod with a ball joint at each end: one end at `point_a` fixed in
//! link `body_a`, the other at `point_b` fixed in link `body_b`. The constraint is
//! `residual = |p_a − p_b| − length = 0`. The rod's mass is counted in the totals and, for
//! the centre of mass, sits at the midpoint of its two ends.
//!
//! # Loop file schema (`schema_version` 1, JSON)
//! ```json
//! {
//!   "schema_version": 1,
//!   "robot": "digit",
//!   "description": "free text",
//!   "loops": [{"name": "left_achilles_rod", "body_a": "left_hip_pitch", "point_a": [x, y, z],
//!              "body_b": "left_heel_spring", "point_b": [x, y, z], "length": 0.5, "mass": 0.18,
//!              "description": "optional"}],
//!   "motors": ["left_hip_roll", "…"],          // optional: motor joints, in motor order
//!   "observed_joints": ["…"],                  // optional: joints in the observation
//!   "end_effectors": ["left_hand", "…"],       // optional: end-effector frames, in order
//!   "solved_joints": ["left_tarsus", "…"],     // optional: passive joints the loops set
//!   "springs": {"left_shin": {"stiffness": 6000.0, "rest": 0.0}},   // optional
//!   "armature": {"left_hip_roll": 0.17},       // optional: reflected rotor inertia, kg·m²
//!   "standing_pose": {"left_hip_roll": 0.31}   // optional: joint positions, rad
//! }
//! ```
//! Unknown fields are rejected so typos surface as errors. Points are in metres in the named
//! link's frame. Without `motors`, motors are the movable joints with an effort limit > 0.
//! Without `solved_joints`, the passive joints without a spring are solved.

use std::collections::BTreeMap;

use nalgebra::{DMatrix, DVector, Point3, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::ModelError;
use crate::kinematics::KinematicState;
use crate::model::RobotModel;

/// The loop file's schema version this crate reads.
pub const LOOP_FILE_SCHEMA_VERSION: u32 = 1;

/// One rod as written in the loop file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoopSpec {
    /// Loop name, e.g. `left_achilles_rod`.
    pub name: String,
    /// Link carrying the first ball joint.
    pub body_a: String,
    /// First attachment point in `body_a`'s frame, metres.
    pub point_a: [f64; 3],
    /// Link carrying the second ball joint.
    pub body_b: String,
    /// Second attachment point in `body_b`'s frame, metres.
    pub point_b: [f64; 3],
    /// Rod length between the two ball centres, metres.
    pub length: f64,
    /// Rod mass, kg.
    pub mass: f64,
    /// Free text.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
}

/// A passive spring on a joint.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpringSpec {
    /// Stiffness, N·m/rad.
    pub stiffness: f64,
    /// Rest position, rad.
    #[serde(default)]
    pub rest: f64,
}

/// The closed-loop companion file (see the module documentation for the schema).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoopFile {
    /// Must be [`LOOP_FILE_SCHEMA_VERSION`].
    pub schema_version: u32,
    /// Robot name (informative).
    #[serde(default)]
    pub robot: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// The rods.
    #[serde(default)]
    pub loops: Vec<LoopSpec>,
    /// Motor joints in motor order.
    #[serde(default)]
    pub motors: Option<Vec<String>>,
    /// Joints in the observation, in order.
    #[serde(default)]
    pub observed_joints: Option<Vec<String>>,
    /// End-effector frames, in order.
    #[serde(default)]
    pub end_effectors: Option<Vec<String>>,
    /// Passive joints that closing the loops sets.
    #[serde(default)]
    pub solved_joints: Option<Vec<String>>,
    /// Passive springs by joint name.
    #[serde(default)]
    pub springs: BTreeMap<String, SpringSpec>,
    /// Reflected rotor inertia by joint name, kg·m².
    #[serde(default)]
    pub armature: BTreeMap<String, f64>,
    /// A standing pose by joint name (joints not named stay 0).
    #[serde(default)]
    pub standing_pose: BTreeMap<String, f64>,
}

/// A loop constraint resolved against the model's link indices.
#[derive(Debug, Clone, PartialEq)]
pub struct LoopConstraint {
    /// Loop name.
    pub name: String,
    /// Link index of the first body.
    pub body_a: usize,
    /// Attachment point in `body_a`'s frame.
    pub point_a: Vector3<f64>,
    /// Link index of the second body.
    pub body_b: usize,
    /// Attachment point in `body_b`'s frame.
    pub point_b: Vector3<f64>,
    /// Rod length, metres.
    pub length: f64,
    /// Rod mass, kg.
    pub mass: f64,
}

impl RobotModel {
    /// Applies a parsed loop file: loops, joint roles, springs, armature and standing pose.
    pub fn with_loop_file(mut self, file: LoopFile) -> Result<Self, ModelError> {
        let bad = |m: String| ModelError::BadLoopFile(m);
        if file.schema_version != LOOP_FILE_SCHEMA_VERSION {
            return Err(bad(format!(
                "schema_version {} is not supported (expected {LOOP_FILE_SCHEMA_VERSION})",
                file.schema_version
            )));
        }
        let link = |m: &Self, n: &str, what: &str| {
            m.link_index(n)
                .map_err(|_| bad(format!("{what} names unknown link `{n}`")))
        };
        let joint = |m: &Self, n: &str, what: &str| {
            m.joint_index(n)
                .map_err(|_| bad(format!("{what} names unknown joint `{n}`")))
        };
        let movable = |m: &Self, n: &str, what: &str| {
            let j = joint(m, n, what)?;
            if m.joints[j].is_movable() {
                Ok(j)
            } else {
                Err(bad(format!("{what} names fixed joint `{n}`")))
            }
        };

        let mut loops = Vec::with_capacity(file.loops.len());
        for l in &file.loops {
            let what = format!("loop `{}`", l.name);
            if !(l.length.is_finite() && l.length > 0.0) {
                return Err(bad(format!("{what} has length {} (must be > 0)", l.length)));
            }
            if !(l.mass.is_finite() && l.mass >= 0.0) {
                return Err(bad(format!("{what} has mass {} (must be ≥ 0)", l.mass)));
            }
            loops.push(LoopConstraint {
                name: l.name.clone(),
                body_a: link(&self, &l.body_a, &what)?,
                point_a: Vector3::from(l.point_a),
                body_b: link(&self, &l.body_b, &what)?,
                point_b: Vector3::from(l.point_b),
                length: l.length,
                mass: l.mass,
            });
        }

        if let Some(motors) = &file.motors {
            let motors: Vec<usize> = motors
                .iter()
                .map(|n| movable(&self, n, "motors"))
                .collect::<Result<_, _>>()?;
            for j in &mut self.joints {
                j.is_motor = motors.contains(&j.index);
            }
            self.motors = motors;
        }
        self.passive = self
            .joints
            .iter()
            .filter(|j| j.is_movable() && !j.is_motor)
            .map(|j| j.index)
            .collect();
        for (name, s) in &file.springs {
            let j = movable(&self, name, "springs")?;
            self.joints[j].spring_stiffness = s.stiffness;
            self.joints[j].spring_rest = s.rest;
        }
        for (name, a) in &file.armature {
            let j = movable(&self, name, "armature")?;
            self.joints[j].armature = *a;
        }
        self.observed = match &file.observed_joints {
            Some(names) => names
                .iter()
                .map(|n| movable(&self, n, "observed_joints"))
                .collect::<Result<_, _>>()?,
            None => self.motors.clone(),
        };
        if let Some(names) = &file.end_effectors {
            self.end_effectors = names
                .iter()
                .map(|n| link(&self, n, "end_effectors"))
                .collect::<Result<_, _>>()?;
        }
        self.solved_joints = match &file.solved_joints {
            Some(names) => names
                .iter()
                .map(|n| movable(&self, n, "solved_joints"))
                .collect::<Result<_, _>>()?,
            None => self
                .passive
                .iter()
                .copied()
                .filter(|&j| self.joints[j].spring_stiffness == 0.0)
                .collect(),
        };
        self.standing_pose = file
            .standing_pose
            .iter()
            .map(|(n, &q)| Ok((movable(&self, n, "standing_pose")?, q)))
            .collect::<Result<_, ModelError>>()?;
        self.loops = loops;
        self.loop_file = Some(file);
        Ok(self)
    }

    /// World positions of both ends of every loop, from precomputed link poses.
    fn loop_points(
        &self,
        poses: &[nalgebra::Isometry3<f64>],
        l: &LoopConstraint,
    ) -> (Point3<f64>, Point3<f64>) {
        (
            poses[l.body_a] * Point3::from(l.point_a),
            poses[l.body_b] * Point3::from(l.point_b),
        )
    }

    /// Loop residuals `|p_a − p_b| − length`, metres, one per loop.
    pub fn loop_residuals(&self, state: &KinematicState) -> Vec<f64> {
        let poses = self.forward_kinematics(state);
        self.loops
            .iter()
            .map(|l| {
                let (a, b) = self.loop_points(&poses, l);
                (a - b).norm() - l.length
            })
            .collect()
    }

    /// Largest |loop residual| of a state, metres (0 for a model without loops).
    pub fn max_loop_error(&self, state: &KinematicState) -> f64 {
        self.loop_residuals(state)
            .iter()
            .fold(0.0, |m, r| m.max(r.abs()))
    }

    /// Jacobian of the loop residuals with respect to the joint positions, `n_loops × dof()`.
    /// (The residuals do not depend on the floating base, so its columns would be zero.)
    pub fn loop_jacobian(&self, state: &KinematicState) -> DMatrix<f64> {
        let poses = self.forward_kinematics(state);
        let mut jac = DMatrix::zeros(self.loops.len(), self.dof);
        for (row, l) in self.loops.iter().enumerate() {
            let (a, b) = self.loop_points(&poses, l);
            let d = a - b;
            let n = d.norm();
            if n < 1e-12 {
                continue;
            }
            let u = d / n;
            let ja = self.point_jacobian_from_poses(&poses, l.body_a, &a);
            let jb = self.point_jacobian_from_poses(&poses, l.body_b, &b);
            for c in 0..self.dof {
                let col = 6 + c;
                let dv = Vector3::new(
                    ja[(0, col)] - jb[(0, col)],
                    ja[(1, col)] - jb[(1, col)],
                    ja[(2, col)] - jb[(2, col)],
                );
                jac[(row, c)] = u.dot(&dv);
            }
        }
        jac
    }

    /// Sets the [`RobotModel::solved_joints`] so that every loop closes, keeping all other
    /// joints where they are (damped Gauss–Newton). Returns the largest residual left.
    /// Fails with [`ModelError::LoopsDidNotConverge`] above 1e-6 m after 100 iterations.
    pub fn close_loops(&self, state: &mut KinematicState) -> Result<f64, ModelError> {
        let solved = &self.solved_joints;
        if self.loops.is_empty() {
            return Ok(0.0);
        }
        let mut err = f64::INFINITY;
        for _ in 0..100 {
            let r = DVector::from_vec(self.loop_residuals(state));
            err = r.amax();
            if err < 1e-10 || solved.is_empty() {
                break;
            }
            let full = self.loop_jacobian(state);
            let j = DMatrix::from_fn(self.loops.len(), solved.len(), |i, k| full[(i, solved[k])]);
            // Levenberg–Marquardt step; the tiny damping only matters near singular poses.
            let jt = j.transpose();
            let mut h = &jt * &j;
            for k in 0..solved.len() {
                h[(k, k)] += 1e-9;
            }
            let Some(step) = h.cholesky().map(|c| c.solve(&(jt * &r))) else {
                break;
            };
            for (k, &jn) in solved.iter().enumerate() {
                state.q[jn] -= step[k].clamp(-0.2, 0.2);
            }
        }
        if err > 1e-6 {
            return Err(ModelError::LoopsDidNotConverge { residual_m: err });
        }
        Ok(err)
    }
}
