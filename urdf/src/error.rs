//! Errors of the robot model: loading a URDF or a loop file, and looking names up.

use std::path::PathBuf;

/// Everything that can go wrong when building or querying a [`crate::RobotModel`].
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// A file could not be read.
    #[error("cannot read {}", path.display())]
    Io {
        /// The file that was asked for.
        path: PathBuf,
        /// The operating system's reason.
        #[source]
        source: std::io::Error,
    },
    /// The URDF text did not parse, or its tree is not a single tree of supported joints.
    #[error("malformed URDF: {0}")]
    MalformedUrdf(String),
    /// The closed-loop companion file did not parse or names things the URDF lacks.
    #[error("bad loop file: {0}")]
    BadLoopFile(String),
    /// A joint name the model does not have.
    #[error("unknown joint `{0}`")]
    UnknownJoint(String),
    /// A link (frame) name the model does not have.
    #[error("unknown link `{0}`")]
    UnknownLink(String),
    /// Closing the kinematic loops numerically did not reach the tolerance.
    #[error("closing the kinematic loops did not converge: largest residual {residual_m:.3e} m")]
    LoopsDidNotConverge {
        /// Largest |distance − rod length| left, metres.
        residual_m: f64,
    },
}
