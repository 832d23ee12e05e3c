//! Errors of retargeting: bad input motions, solver failures, files.

use robot_model::reference::ReferenceError;

/// What went wrong while retargeting; every message names the problem.
#[derive(Debug, thiserror::Error)]
pub enum RetargetError {
    /// The human motion cannot be retargeted as given (too short, NaN, wrong skeleton…).
    #[error("bad human motion: {0}")]
    BadInput(String),
    /// The robot model lacks something retargeting needs (an end-effector, a joint…).
    #[error("robot model: {0}")]
    Model(String),
    /// The QP solver could not be set up (a bug or a degenerate problem).
    #[error("QP solver: {0}")]
    Solver(String),
    /// Reading or writing a reference motion failed.
    #[error(transparent)]
    Reference(#[from] ReferenceError),
    /// Reading a human motion file failed.
    #[error(transparent)]
    HumanMotion(#[from] human_motion::Error),
    /// Drawing the frames image failed.
    #[error("drawing {path}: {why}")]
    Draw {
        /// The image file.
        path: String,
        /// What failed.
        why: String,
    },
}
