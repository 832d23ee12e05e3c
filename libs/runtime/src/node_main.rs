//! The `main` of every node binary: the command line (`--help` and `--version` answered
//! without opening DDS, anything before `--ros-args` that is not one of them refused), logging,
//! the signal handlers, then the node.

use crate::ros_args::{RosArgs, RosArgsError};
use crate::shutdown::Shutdown;

/// Why a node binary stopped.
#[derive(Debug, thiserror::Error)]
pub enum NodeMainError {
    /// The command line.
    #[error(transparent)]
    Args(#[from] RosArgsError),
    /// An argument the node does not take.
    #[error(
        "unknown argument '{0}' (node settings go after --ros-args: -p name:=value; see --help)"
    )]
    Unknown(String),
    /// The logger could not be set up.
    #[error(transparent)]
    Logging(#[from] crate::logging::LoggingError),
    /// The signal handlers could not be installed.
    #[error("installing the SIGINT/SIGTERM handlers: {0}")]
    Signals(#[from] std::io::Error),
    /// The node itself.
    #[error(transparent)]
    Node(Box<dyn std::error::Error + Send + Sync>),
}

/// What the node's own (non-ROS) arguments ask for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OwnArgs {
    /// Start the node.
    Run,
    /// Print the usage.
    Help,
    /// Print the version.
    Version,
}

/// Reads the arguments before `--ros-args` (the program name first, as `RosArgs::split`
/// returns them).
pub fn own_args(own: &[String]) -> Result<OwnArgs, NodeMainError> {
    match own.get(1).map(String::as_str) {
        None => Ok(OwnArgs::Run),
        Some("-h" | "--help") => Ok(OwnArgs::Help),
        Some("-V" | "--version") => Ok(OwnArgs::Version),
        Some(other) => Err(NodeMainError::Unknown(other.to_string())),
    }
}

/// Runs a node binary: `name` and `version` for `--version`, `usage` for `--help`, `run` the
/// node (until shutdown).
pub fn node_main<E>(
    name: &str,
    version: &str,
    usage: &str,
    run: impl FnOnce(&RosArgs, &Shutdown) -> Result<(), E>,
) -> Result<(), NodeMainError>
where
    E: std::error::Error + Send + Sync + 'static,
{
    let (own, ros) = RosArgs::split(std::env::args())?;
    match own_args(&own)? {
        OwnArgs::Help => {
            println!("{usage}");
            return Ok(());
        }
        OwnArgs::Version => {
            println!("{name} {version}");
            return Ok(());
        }
        OwnArgs::Run => {}
    }
    crate::logging::init_node(&ros.fully_qualified_name(name), &ros.log_levels)?;
    let shutdown = Shutdown::install()?;
    run(&ros, &shutdown).map_err(|e| NodeMainError::Node(Box::new(e)))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn help_and_version_are_answered_and_stray_arguments_refused() {
        assert_eq!(own_args(&args(&["trainer"])).unwrap(), OwnArgs::Run);
        assert_eq!(
            own_args(&args(&["trainer", "--help"])).unwrap(),
            OwnArgs::Help
        );
        assert_eq!(own_args(&args(&["trainer", "-h"])).unwrap(), OwnArgs::Help);
        assert_eq!(
            own_args(&args(&["trainer", "--version"])).unwrap(),
            OwnArgs::Version
        );
        let e = own_args(&args(&["trainer", "envs:=2"])).unwrap_err();
        assert!(e.to_string().contains("'envs:=2'") && e.to_string().contains("--ros-args"));
        // ROS arguments are not own arguments.
        let (own, ros) = RosArgs::split(args(&["trainer", "--ros-args", "-p", "envs:=2"])).unwrap();
        assert_eq!(own_args(&own).unwrap(), OwnArgs::Run);
        assert_eq!(ros.params.len(), 1);
    }
}
