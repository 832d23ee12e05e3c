//! `robot_model`: the robot description (URDF plus closed loops) and its kinematics.
//!
//! - [`RobotModel`]: a kinematic tree loaded from any URDF ([`RobotModel::from_urdf_str`],
//!   [`RobotModel::from_urdf_file`]) or the shipped Digit v3 ([`RobotModel::digit`]), with
//!   optional closed loops and joint roles from a companion file ([`loops::LoopFile`]).
//! - [`KinematicState`]: floating root pose and velocity plus joint positions and velocities.
//! - Forward kinematics of every link, frame Jacobians (world-aligned, floating base first),
//!   total mass and centre of mass, loop residuals and their Jacobian, loop closure.
//! - [`observation`]: the one observation function shared by simulation, training and
//!   reference motions.
//!
//! Conventions: SI units, radians, z up, x forward (REP 103). Links are numbered parents
//! first (the root is 0); joints are numbered movable first, so a movable joint's index is
//! its slot in [`KinematicState::q`].

mod closure;
pub mod error;
pub mod kinematics;
pub mod loops;
pub mod mirror;
pub mod model;
pub mod observation;
pub mod reference;

pub use error::ModelError;
pub use kinematics::{KinematicState, StickFigure};
pub use loops::{LoopConstraint, LoopFile, LoopSpec, SpringSpec};
pub use model::{
    CollisionShape, DIGIT_LOOPS_JSON, DIGIT_URDF, Geometry, JOINT_RANGE_TOLERANCE, Joint,
    JointKind, Link, RobotModel,
};
pub use observation::{
    DIGIT_OBSERVATION_DIM, ObservationLayout, observation_dim, observe, observe_into,
};
