//! Errors of the trainer library.

/// What can go wrong while training, evaluating or loading a checkpoint.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    /// The simulation refused a step or a reset.
    #[error("simulation: {0}")]
    Sim(#[from] digit_sim::SimError),
    /// The reference motion could not be read or does not fit the robot.
    #[error("reference motion: {0}")]
    Reference(#[from] robot_model::reference::ReferenceError),
    /// A file could not be read or written.
    #[error("{path}: {why}")]
    Io {
        /// The file or directory.
        path: String,
        /// What the operating system said.
        why: String,
    },
    /// A checkpoint is missing a part, truncated or does not fit this configuration.
    #[error("checkpoint {path} is unusable: {why}")]
    Checkpoint {
        /// The checkpoint directory.
        path: String,
        /// What is wrong with it.
        why: String,
    },
    /// An invalid training setting.
    #[error("invalid configuration: {0}")]
    Config(String),
    /// Training produced non-finite numbers.
    #[error("training diverged: {0}")]
    Diverged(String),
}

/// Result with [`TrainError`].
pub type Result<T> = std::result::Result<T, TrainError>;

/// Wraps an I/O error with its path.
pub(crate) fn io_err(path: &std::path::Path) -> impl Fn(std::io::Error) -> TrainError + '_ {
    move |e| TrainError::Io {
        path: path.display().to_string(),
        why: e.to_string(),
    }
}
