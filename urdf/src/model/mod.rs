//! The kinematic tree: links, joints and their numbering, built from a URDF and an optional
//! closed-loop companion file ([`crate::loops::LoopFile`]).

mod from_urdf;
mod loop_file;

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Isometry3, Matrix3, Translation3, Unit, UnitQuaternion, Vector3};

use crate::error::ModelError;
use crate::loops::{LoopConstraint, LoopFile};

/// The shipped Digit description, embedded so binaries run from any directory.
pub const DIGIT_URDF: &str = include_str!("../../digit.urdf");
/// The shipped Digit closed-loop companion file (rods, motors, springs, standing pose).
pub const DIGIT_LOOPS_JSON: &str = include_str!("../../digit_loops.json");

/// How far a joint reading may lie beyond its URDF limits (rad or m) before the state is
/// implausible (encoders and the leg springs overshoot slightly): `policy_runner` refuses to
/// act on a state beyond it, and `wia eval` counts the episodes that reach it.
pub const JOINT_RANGE_TOLERANCE: f64 = 0.2;

/// Names of the end-effector frames looked for when no loop file lists them, in the order
/// the observation uses.
pub const DEFAULT_END_EFFECTORS: [&str; 4] = ["left_hand", "right_hand", "left_foot", "right_foot"];

/// Primitive (or mesh) geometry of a collision shape, in its own frame. Cylinders and
/// capsules run along their local z axis, centred on the origin (URDF convention).
#[derive(Debug, Clone, PartialEq)]
pub enum Geometry {
    /// A box with full side lengths `size` (x, y, z).
    Box {
        /// Full side lengths, metres.
        size: Vector3<f64>,
    },
    /// A cylinder along z.
    Cylinder {
        /// Radius, metres.
        radius: f64,
        /// Full length along z, metres.
        length: f64,
    },
    /// A capsule along z (`length` is the cylindrical part, as urdf-rs reads it).
    Capsule {
        /// Radius, metres.
        radius: f64,
        /// Length of the cylindrical part, metres.
        length: f64,
    },
    /// A sphere.
    Sphere {
        /// Radius, metres.
        radius: f64,
    },
    /// A mesh file (kept for other URDFs; Digit uses primitives only).
    Mesh {
        /// The file name as written in the URDF.
        filename: String,
        /// Scale per axis.
        scale: Vector3<f64>,
    },
}

/// A collision shape attached to a link.
#[derive(Debug, Clone, PartialEq)]
pub struct CollisionShape {
    /// Pose of the shape's frame in the link frame.
    pub origin: Isometry3<f64>,
    /// The shape.
    pub geometry: Geometry,
}

/// A rigid body of the tree.
#[derive(Debug, Clone)]
pub struct Link {
    /// URDF name.
    pub name: String,
    /// Index in [`RobotModel::links`]; parents come before children, the root is 0.
    pub index: usize,
    /// Mass, kg (0 for pure frames such as the hands).
    pub mass: f64,
    /// Centre of mass in the link frame, metres.
    pub com: Vector3<f64>,
    /// Inertia tensor about the centre of mass, in the link frame's axes, kg·m².
    pub inertia: Matrix3<f64>,
    /// Collision shapes in the link frame.
    pub collisions: Vec<CollisionShape>,
    /// The joint whose child this link is (`None` for the root).
    pub parent_joint: Option<usize>,
    /// Joints whose parent this link is.
    pub child_joints: Vec<usize>,
}

/// Kind of a joint. Continuous URDF joints are revolute with infinite limits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum JointKind {
    /// Rotation about `axis`.
    Revolute,
    /// Translation along `axis`.
    Prismatic,
    /// No motion; the child is rigidly attached.
    Fixed,
}

/// A joint between two links.
///
/// The child link's frame is `parent_frame * origin * motion(axis, q)`: the joint frame at
/// q = 0 is the child link frame, and `axis` is expressed in it.
#[derive(Debug, Clone)]
pub struct Joint {
    /// URDF name.
    pub name: String,
    /// Index in [`RobotModel::joints`]. Movable joints come first, so for a movable joint
    /// this is also its slot in [`crate::KinematicState::q`].
    pub index: usize,
    /// Revolute, prismatic or fixed.
    pub kind: JointKind,
    /// Unit axis in the joint (child) frame.
    pub axis: Unit<Vector3<f64>>,
    /// Pose of the joint frame in the parent link frame at q = 0.
    pub origin: Isometry3<f64>,
    /// Lower position limit (rad or m); −∞ when unlimited.
    pub lower: f64,
    /// Upper position limit (rad or m); +∞ when unlimited.
    pub upper: f64,
    /// Effort (torque or force) limit; 0 for passive joints.
    pub effort: f64,
    /// Velocity limit (rad/s or m/s).
    pub velocity: f64,
    /// Viscous damping, N·m·s/rad (URDF `<dynamics damping>`).
    pub damping: f64,
    /// Coulomb friction (URDF `<dynamics friction>`).
    pub friction: f64,
    /// Reflected rotor inertia, kg·m² (from the loop file; URDF has no field for it).
    pub armature: f64,
    /// Passive spring stiffness, N·m/rad (from the loop file; 0 when none).
    pub spring_stiffness: f64,
    /// Spring rest position, rad.
    pub spring_rest: f64,
    /// Whether a motor drives this joint (see [`RobotModel::motors`] for the rule).
    pub is_motor: bool,
    /// Index of the parent link.
    pub parent_link: usize,
    /// Index of the child link.
    pub child_link: usize,
}

impl Joint {
    /// True for revolute and prismatic joints.
    pub fn is_movable(&self) -> bool {
        self.kind != JointKind::Fixed
    }

    /// Slot of this joint in the state vectors, `None` for fixed joints.
    pub fn dof_index(&self) -> Option<usize> {
        self.is_movable().then_some(self.index)
    }

    /// How far `q` lies beyond this joint's limits (rad or m; 0 within them).
    pub fn overshoot(&self, q: f64) -> f64 {
        (self.lower - q).max(q - self.upper).max(0.0)
    }

    /// The joint's motion at position `q`, as a transform of the child frame.
    pub fn motion(&self, q: f64) -> Isometry3<f64> {
        match self.kind {
            JointKind::Revolute => Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(&self.axis, q),
            ),
            JointKind::Prismatic => Isometry3::from_parts(
                Translation3::from(self.axis.into_inner() * q),
                UnitQuaternion::identity(),
            ),
            JointKind::Fixed => Isometry3::identity(),
        }
    }
}

/// A robot: its kinematic tree, its closed loops and which joints play which role.
#[derive(Debug, Clone)]
pub struct RobotModel {
    pub(crate) name: String,
    pub(crate) urdf: String,
    pub(crate) links: Vec<Link>,
    pub(crate) joints: Vec<Joint>,
    pub(crate) dof: usize,
    pub(crate) link_by_name: HashMap<String, usize>,
    pub(crate) joint_by_name: HashMap<String, usize>,
    pub(crate) motors: Vec<usize>,
    pub(crate) passive: Vec<usize>,
    pub(crate) observed: Vec<usize>,
    pub(crate) end_effectors: Vec<usize>,
    pub(crate) loops: Vec<LoopConstraint>,
    pub(crate) solved_joints: Vec<usize>,
    pub(crate) standing_pose: Vec<(usize, f64)>,
    pub(crate) loop_file: Option<LoopFile>,
}

impl RobotModel {
    /// The shipped Digit v3 model with its closed loops (embedded; no files are read).
    pub fn digit() -> Self {
        Self::from_urdf_str(DIGIT_URDF)
            .and_then(|m| m.with_loops_str(DIGIT_LOOPS_JSON))
            .expect("the embedded Digit model is valid (checked by the crate's tests)")
    }

    /// Parses a URDF document. Loops, motor lists and springs can be added afterwards with
    /// [`RobotModel::with_loops_str`] or [`RobotModel::with_loops_file`].
    pub fn from_urdf_str(urdf: &str) -> Result<Self, ModelError> {
        let robot = urdf_rs::read_from_string(urdf)
            .map_err(|e| ModelError::MalformedUrdf(e.to_string()))?;
        Self::from_urdf_robot(&robot, urdf.to_owned())
    }

    /// Reads and parses a URDF file.
    pub fn from_urdf_file(path: impl AsRef<Path>) -> Result<Self, ModelError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| ModelError::Io {
            path: path.to_owned(),
            source,
        })?;
        Self::from_urdf_str(&text)
    }

    /// Adds closed loops and joint roles from a loop file's JSON text (see
    /// [`crate::loops::LoopFile`] for the schema).
    pub fn with_loops_str(self, json: &str) -> Result<Self, ModelError> {
        let file: LoopFile =
            serde_json::from_str(json).map_err(|e| ModelError::BadLoopFile(e.to_string()))?;
        self.with_loop_file(file)
    }

    /// Reads a loop file and adds its loops and joint roles.
    pub fn with_loops_file(self, path: impl AsRef<Path>) -> Result<Self, ModelError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| ModelError::Io {
            path: path.to_owned(),
            source,
        })?;
        self.with_loops_str(&text)
    }

    /// Replaces the end-effector frames (for URDFs whose frames are named otherwise).
    pub fn with_end_effectors(mut self, names: &[&str]) -> Result<Self, ModelError> {
        self.end_effectors = names
            .iter()
            .map(|n| self.link_index(n))
            .collect::<Result<_, _>>()?;
        Ok(self)
    }

    /// Robot name from the URDF.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The URDF text this model was built from (published on `/robot_description`).
    pub fn urdf(&self) -> &str {
        &self.urdf
    }

    /// All links, parents before children; index 0 is the floating root.
    pub fn links(&self) -> &[Link] {
        &self.links
    }

    /// All joints: the movable ones first (indices `0..dof()`), then the fixed ones.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// Number of movable joints (length of [`crate::KinematicState::q`]).
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// The movable joint of `q` (a [`crate::KinematicState::q`]) farthest beyond its
    /// limits and by how much (rad or m; 0 when every joint is within them).
    pub fn largest_overshoot(&self, q: &[f64]) -> (usize, f64) {
        self.joints[..self.dof]
            .iter()
            .zip(q)
            .map(|(j, &q)| (j.index, j.overshoot(q)))
            .fold((0, 0.0), |best, c| if c.1 > best.1 { c } else { best })
    }

    /// The root link (the floating base).
    pub fn root(&self) -> &Link {
        &self.links[0]
    }

    /// Link by index.
    pub fn link(&self, index: usize) -> &Link {
        &self.links[index]
    }

    /// Joint by index.
    pub fn joint(&self, index: usize) -> &Joint {
        &self.joints[index]
    }

    /// Index of the link named `name`.
    pub fn link_index(&self, name: &str) -> Result<usize, ModelError> {
        self.link_by_name
            .get(name)
            .copied()
            .ok_or_else(|| ModelError::UnknownLink(name.to_owned()))
    }

    /// Index of the joint named `name`.
    pub fn joint_index(&self, name: &str) -> Result<usize, ModelError> {
        self.joint_by_name
            .get(name)
            .copied()
            .ok_or_else(|| ModelError::UnknownJoint(name.to_owned()))
    }

    /// The joint named `name`.
    pub fn joint_by_name(&self, name: &str) -> Result<&Joint, ModelError> {
        Ok(&self.joints[self.joint_index(name)?])
    }

    /// The link named `name`.
    pub fn link_by_name(&self, name: &str) -> Result<&Link, ModelError> {
        Ok(&self.links[self.link_index(name)?])
    }

    /// Motor joint indices, in the loop file's order (Digit: left leg hip roll, yaw, pitch,
    /// knee, toe A, toe B; right leg; left arm shoulder roll, pitch, yaw, elbow; right arm).
    /// Without a loop file: every movable joint with a positive effort limit, in joint order.
    pub fn motors(&self) -> &[usize] {
        &self.motors
    }

    /// Movable joints that no motor drives (springs and loop-driven joints).
    pub fn passive_joints(&self) -> &[usize] {
        &self.passive
    }

    /// Joints whose position and velocity enter the observation (Digit: the 20 motors, then
    /// the two tarsus joints; otherwise the motors).
    pub fn observed_joints(&self) -> &[usize] {
        &self.observed
    }

    /// End-effector link indices, in the order left hand, right hand, left foot, right foot
    /// (or as the loop file or [`RobotModel::with_end_effectors`] set them).
    pub fn end_effectors(&self) -> &[usize] {
        &self.end_effectors
    }

    /// Closed-loop constraints (empty for a plain URDF).
    pub fn loops(&self) -> &[LoopConstraint] {
        &self.loops
    }

    /// Passive joints that [`RobotModel::close_loops`] adjusts to satisfy the loops.
    pub fn solved_joints(&self) -> &[usize] {
        &self.solved_joints
    }

    /// The loop file this model was given, if any.
    pub fn loop_file(&self) -> Option<&LoopFile> {
        self.loop_file.as_ref()
    }

    /// Names of a list of joint indices (convenience for printing and messages).
    pub fn joint_names(&self, indices: &[usize]) -> Vec<String> {
        indices
            .iter()
            .map(|&i| self.joints[i].name.clone())
            .collect()
    }

    /// Names of a list of link indices.
    pub fn link_names(&self, indices: &[usize]) -> Vec<String> {
        indices
            .iter()
            .map(|&i| self.links[i].name.clone())
            .collect()
    }

    /// Sum of link masses plus the rod masses of the closed loops, kg.
    pub fn total_mass(&self) -> f64 {
        self.links.iter().map(|l| l.mass).sum::<f64>()
            + self.loops.iter().map(|l| l.mass).sum::<f64>()
    }
}
