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

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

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
