//! `retarget`: human motion → Digit reference motion.
//!
//! - [`targets`]: end-effector targets relative to the pelvis, scaled by limb-length ratios
//!   measured on the human motion and on the robot; root path and heading; foot contacts.
//! - [`balance`]: the centre of mass over the stance foot in held single support.
//! - [`solver`]: per-frame sequential QP (clarabel) with joint limits, closed loops, ground
//!   and no-slide contact constraints, warm-started from the previous frame.
//! - [`pipeline`]: the whole run, resampled to the control rate, saved as
//!   [`robot_model::reference::ReferenceMotion`], with a quality report.
//! - [`ros`]: the reference as `trajectory_msgs/JointTrajectory` (joints) and
//!   `trajectory_msgs/MultiDOFJointTrajectory` (the `base`).
//! - [`input`]: checks of incoming motions and `/human_motion` messages.
//! - [`draw`]: human and robot stick figures side by side (PNG).
//! - [`node`]: the `retarget` ROS 2 node (feature `node`).

pub mod balance;
pub mod draw;
pub mod error;
pub mod input;
#[cfg(feature = "node")]
pub mod node;
pub mod pipeline;
pub mod ros;
pub mod skills;
pub mod solver;
pub mod targets;

pub use error::RetargetError;
/// The human motion type retargeting reads (re-exported for callers such as `wia`).
pub use human_motion::Motion;
pub use pipeline::{
    Rebalanced, RetargetConfig, RetargetReport, Retargeted, Retargeter, sha256_hex,
};
pub use skills::{PAPER_SKILLS, corpus_skills, skill_motion};
pub use solver::{FrameSolver, SolverConfig};
