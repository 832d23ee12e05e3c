//! Errors of the importers and of the representation conversions.

use std::path::PathBuf;

/// Every error names the file (where there is one) and what is wrong with it.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The file is not a .npy file this reader understands.
    #[error("{path}: not a supported .npy file: {reason}")]
    Npy {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// The file ends before the data its header announces.
    #[error("{path}: truncated: expected {expected} bytes of data, found {found}")]
    Truncated {
        /// The file.
        path: PathBuf,
        /// Bytes the header announces.
        expected: usize,
        /// Bytes present.
        found: usize,
    },
    /// The array has the wrong shape for what it should hold.
    #[error("{path}: wrong shape {found:?}, expected {expected}")]
    Shape {
        /// The file.
        path: PathBuf,
        /// The shape wanted, in words, e.g. "(T, 22, 3)".
        expected: String,
        /// The shape found.
        found: Vec<usize>,
    },
    /// The data holds NaN or infinity.
    #[error("{path}: non-finite value {value} at flat index {index}")]
    NonFinite {
        /// The file.
        path: PathBuf,
        /// Index into the flattened array.
        index: usize,
        /// The offending value.
        value: f32,
    },
    /// A HumanML3D text file line is not `caption#tokens#start#end`.
    #[error("{path}:{line}: {reason}")]
    Text {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// A BVH file could not be parsed.
    #[error("{path}:{line}: BVH: {reason}")]
    Bvh {
        /// The file.
        path: PathBuf,
        /// 1-based line number (0 when not tied to a line).
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// The BVH skeleton lacks joints needed for the 22-joint skeleton.
    #[error(
        "{path}: this BVH skeleton cannot be mapped onto the human skeleton: no {} (joints {missing:?} not found among the file's joints {found:?})",
        limbs.join(", no ")
    )]
    UnknownBvhJoints {
        /// The file.
        path: PathBuf,
        /// The limbs those joints belong to ("left arm", "head").
        limbs: Vec<String>,
        /// The 22-joint names that could not be mapped.
        missing: Vec<String>,
        /// The joint names the file has.
        found: Vec<String>,
    },
    /// A motion file of a kind the importers do not read, or one they cannot make sense of.
    #[error("{path}: {reason}")]
    UnsupportedMotion {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// A dataset directory is missing a part or is otherwise unusable.
    #[error("{path}: {reason}")]
    Dataset {
        /// The file or directory.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// A motion or feature sequence is too short or otherwise invalid for the operation.
    #[error("invalid motion: {0}")]
    InvalidMotion(String),
}

/// Result with this crate's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }
}
