//! Errors of the simulation library.

use thiserror::Error;

/// What can go wrong when building or driving a simulation.
#[derive(Debug, Error)]
pub enum SimError {
    /// The robot description cannot be simulated as given.
    #[error("robot model: {0}")]
    Model(String),
    /// A vector had the wrong length.
    #[error("{what}: expected {expected} values, got {got}")]
    Dimension {
        /// Which input.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// A configuration value is out of range.
    #[error("configuration: {0}")]
    Config(String),
}
