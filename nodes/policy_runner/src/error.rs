//! Errors of the policy runner.

use thiserror::Error;

/// What can go wrong.
#[derive(Debug, Error)]
pub enum RunnerError {
    /// Loading the policy failed.
    #[error(transparent)]
    Policy(#[from] trainer::TrainError),
    /// The simulation failed.
    #[error(transparent)]
    Sim(#[from] digit_sim::SimError),
    /// The driver refused the targets.
    #[error("driver rejected targets: {0}")]
    Driver(String),
    /// Writing or reading a bag failed.
    #[error(transparent)]
    BagIo(#[from] wia_runtime::bag::BagError),
    /// A bag's content is not what the replay needs.
    #[error("bag: {0}")]
    Bag(String),
    /// Encoding a message failed.
    #[error("encoding: {0}")]
    Encode(String),
    /// The node runtime failed.
    #[error(transparent)]
    Runtime(#[from] wia_runtime::RuntimeError),
    /// A parameter value the robot does not allow (e.g. an unknown joint name).
    #[error("parameters: {0}")]
    Parameter(#[from] wia_runtime::params::InvalidParameter),
    /// An export's output directory cannot be made.
    #[error("{path}: {source}")]
    Output {
        /// The directory.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// A skill name or path that is not in the library.
    #[error("unknown skill or checkpoint '{0}' (see `wia skills`)")]
    UnknownSkill(String),
    /// A skill named in a message that is not in the library or lies outside its roots.
    #[error(transparent)]
    Confined(#[from] skill_catalogue::ConfinedSkillError),
    /// The skill loader's thread has stopped.
    #[error("the skill loader: {0}")]
    Loader(#[from] wia_runtime::worker::SubmitError),
}

/// Result with [`RunnerError`].
pub type Result<T> = std::result::Result<T, RunnerError>;
