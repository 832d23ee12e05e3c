//! Logging with tracing, to standard error.

/// Installs the logger once: level from `RUST_LOG` (default `info`), with the DDS
/// libraries' chatter (discovery, `ROS_DISTRO` checks) kept at `error` unless asked for.
pub fn init() {
    use tracing_subscriber::EnvFilter;
    let filter = EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| EnvFilter::new("info,rustdds=error,ros2_client=error,mio=error"));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_target(false)
        .try_init();
}
