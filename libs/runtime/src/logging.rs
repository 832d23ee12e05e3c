//! Logging with tracing: to standard error, at the level the ROS command line asks for
//! (`--ros-args --log-level LEVEL`, `--log-level NAME:=LEVEL`), and to `/rosout`
//! ([`rosout`]) once a node runs.

pub mod rosout;

use std::str::FromStr;
use std::sync::OnceLock;

use tracing_subscriber::{EnvFilter, reload};

/// What the libraries under the nodes may say by default: the DDS stack's chatter
/// (discovery, `ROS_DISTRO` checks) stays at `error` unless asked for by name.
const QUIET_LIBRARIES: &str = "rustdds=error,ros2_client=error,mio=error";

/// A ROS 2 log severity, as `--log-level` spells it (case does not matter).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Level {
    Debug,
    Info,
    Warn,
    Error,
    Fatal,
    /// `unset`: no level of its own (a named logger inherits; the node gets the default).
    Unset,
}

/// A `--log-level` value that is not a ROS 2 severity.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("--log-level: '{0}' is not a log level (debug, info, warn, error, fatal or unset)")]
pub struct BadLevel(pub String);

impl FromStr for Level {
    type Err = BadLevel;

    fn from_str(s: &str) -> Result<Level, BadLevel> {
        match s.to_ascii_lowercase().as_str() {
            "debug" => Ok(Level::Debug),
            "info" => Ok(Level::Info),
            "warn" | "warning" => Ok(Level::Warn),
            "error" => Ok(Level::Error),
            "fatal" => Ok(Level::Fatal),
            "unset" => Ok(Level::Unset),
            _ => Err(BadLevel(s.to_string())),
        }
    }
}

impl Level {
    /// The tracing level name, or None for `unset`. tracing has no `fatal`: it is `error`.
    fn tracing(self) -> Option<&'static str> {
        match self {
            Level::Debug => Some("debug"),
            Level::Info => Some("info"),
            Level::Warn => Some("warn"),
            Level::Error | Level::Fatal => Some("error"),
            Level::Unset => None,
        }
    }
}

/// One `--log-level` argument: `LEVEL` (the node's level) or `NAME:=LEVEL` (one logger's).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LogLevel {
    /// The logger the level is for; None for the node itself.
    pub logger: Option<String>,
    /// The severity.
    pub level: Level,
}

impl FromStr for LogLevel {
    type Err = BadLevel;

    fn from_str(s: &str) -> Result<LogLevel, BadLevel> {
        match s.split_once(":=") {
            Some((logger, level)) if !logger.is_empty() => Ok(LogLevel {
                logger: Some(logger.to_string()),
                level: level.parse()?,
            }),
            Some(_) => Err(BadLevel(s.to_string())),
            None => Ok(LogLevel {
                logger: None,
                level: s.parse()?,
            }),
        }
    }
}

/// The ROS logger name of a node: its fully qualified name with `/` as `.` and no leading
/// dot (`/robot1/digit_sim` → `robot1.digit_sim`), as rcl names node loggers.
pub fn logger_name(fq_node_name: &str) -> String {
    fq_node_name.trim_start_matches('/').replace('/', ".")
}

/// The tracing filter directives for a node: `base` (`RUST_LOG`'s, or the default) with the
/// command line's levels on top. A level for the node itself — bare, or named by any of
/// `own_names` (its logger name, its base name) — replaces the default level; a level for
/// another logger becomes a directive for the tracing target of that name (`.` as `::`, so
/// `rustdds:=debug` or `wia_runtime.bag:=debug` work).
pub fn filter_directives(base: &str, levels: &[LogLevel], own_names: &[&str]) -> String {
    let mut default = None;
    let mut targeted = Vec::new();
    for l in levels {
        let own = l
            .logger
            .as_deref()
            .is_none_or(|name| own_names.contains(&name));
        match (own, l.level.tracing()) {
            (true, level) => default = Some(level.unwrap_or("info")),
            (false, Some(level)) => {
                let target = l.logger.as_deref().unwrap_or_default().replace('.', "::");
                targeted.push(format!("{target}={level}"));
            }
            (false, None) => {}
        }
    }
    let mut directives: Vec<String> = base
        .split(',')
        .map(str::trim)
        .filter(|d| !d.is_empty())
        // A bare level (`info`) is the default level, which the command line replaces.
        .filter(|d| default.is_none() || d.contains('='))
        .map(String::from)
        .collect();
    if let Some(level) = default {
        directives.insert(0, level.to_string());
    }
    directives.extend(targeted);
    directives.join(",")
}

/// The filter before the command line: `RUST_LOG`, or `info` with the DDS libraries quiet.
fn base_directives() -> String {
    std::env::var("RUST_LOG")
        .ok()
        .filter(|s| !s.trim().is_empty())
        .unwrap_or_else(|| format!("info,{QUIET_LIBRARIES}"))
}

/// The installed logger's filter, which [`set_levels`] replaces.
static FILTER: OnceLock<FilterHandle> = OnceLock::new();

type FilterHandle = reload::Handle<EnvFilter, tracing_subscriber::Registry>;

fn filter(directives: &str) -> Result<EnvFilter, LoggingError> {
    EnvFilter::try_new(directives).map_err(|e| LoggingError::Filter {
        directives: directives.to_string(),
        why: e.to_string(),
    })
}

/// Installs the logger once (standard error and `/rosout`) with the filter `directives`.
fn install(directives: &str) -> Result<(), LoggingError> {
    use tracing_subscriber::layer::SubscriberExt;
    use tracing_subscriber::util::SubscriberInitExt;
    let (filter, handle) = reload::Layer::new(filter(directives)?);
    let stderr = tracing_subscriber::fmt::layer()
        .with_writer(std::io::stderr)
        .with_target(false);
    // A second install (tests, a library calling init again) keeps the first logger.
    if tracing_subscriber::registry()
        .with(filter)
        .with(stderr)
        .with(rosout::RosoutLayer)
        .try_init()
        .is_ok()
    {
        let _ = FILTER.set(handle);
    }
    Ok(())
}

/// Replaces the installed logger's filter with `RUST_LOG` (or the default) and `levels` on
/// top, for a process that runs several nodes (`wia launch`): a bare level is every node's,
/// `NAME:=LEVEL` the tracing target `NAME` (each node crate is named like its node).
pub fn set_levels(levels: &[LogLevel]) -> Result<(), LoggingError> {
    let directives = filter_directives(&base_directives(), levels, &[]);
    let new = filter(&directives)?;
    if let Some(handle) = FILTER.get() {
        handle.reload(new).map_err(|e| LoggingError::Filter {
            directives,
            why: e.to_string(),
        })?;
    }
    Ok(())
}

/// Why the logger could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum LoggingError {
    /// `RUST_LOG` or a `--log-level NAME:=LEVEL` gave a filter tracing does not accept.
    #[error("log filter '{directives}': {why}")]
    Filter { directives: String, why: String },
}

/// Installs the logger of a command-line tool: level from `RUST_LOG` (default `info`), with
/// the DDS libraries' chatter kept at `error` unless asked for.
pub fn init() {
    if install(&base_directives()).is_err() {
        // A RUST_LOG tracing cannot read: say so and log at the default level.
        eprintln!("RUST_LOG is not a tracing filter; logging at info");
        let _ = install(&format!("info,{QUIET_LIBRARIES}"));
    }
}

/// Installs the logger of the node `fq_node_name` (`/ns/name`) with the command line's
/// `--log-level` arguments on top of `RUST_LOG` (or the default).
pub fn init_node(fq_node_name: &str, levels: &[LogLevel]) -> Result<(), LoggingError> {
    let logger = logger_name(fq_node_name);
    let base_name = logger.rsplit('.').next().unwrap_or(&logger).to_string();
    install(&filter_directives(
        &base_directives(),
        levels,
        &[&logger, &base_name],
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn levels(args: &[&str]) -> Vec<LogLevel> {
        args.iter().map(|a| a.parse().unwrap()).collect()
    }

    #[test]
    fn log_levels_parse_as_ros_spells_them_and_a_bad_one_is_named() {
        assert_eq!(
            "DEBUG".parse::<LogLevel>().unwrap(),
            LogLevel {
                logger: None,
                level: Level::Debug
            }
        );
        assert_eq!(
            "robot1.sim:=warn".parse::<LogLevel>().unwrap(),
            LogLevel {
                logger: Some("robot1.sim".into()),
                level: Level::Warn
            }
        );
        let e = "loud".parse::<LogLevel>().unwrap_err().to_string();
        assert!(e.contains("'loud'") && e.contains("debug, info"), "{e}");
        let e = "sim:=verbose".parse::<LogLevel>().unwrap_err().to_string();
        assert!(e.contains("'verbose'"), "{e}");
        assert!(":=info".parse::<LogLevel>().is_err());
    }

    #[test]
    fn the_command_line_level_replaces_the_default_and_names_reach_their_targets() {
        let base = format!("info,{QUIET_LIBRARIES}");
        // Nothing asked: the base as it is.
        assert_eq!(filter_directives(&base, &[], &["sim"]), base);
        // The node's level, bare or by its logger name; the libraries stay quiet.
        let debug = format!("debug,{QUIET_LIBRARIES}");
        assert_eq!(
            filter_directives(&base, &levels(&["debug"]), &["sim"]),
            debug
        );
        assert_eq!(
            filter_directives(
                &base,
                &levels(&["robot1.sim:=debug"]),
                &["robot1.sim", "sim"]
            ),
            debug
        );
        // The last one wins, as in rcl; fatal is tracing's error; unset is the default.
        assert_eq!(
            filter_directives(&base, &levels(&["debug", "fatal"]), &["sim"]),
            format!("error,{QUIET_LIBRARIES}")
        );
        assert_eq!(
            filter_directives(&base, &levels(&["unset"]), &["sim"]),
            base
        );
        // Another logger is a tracing target; an unset one adds nothing.
        assert_eq!(
            filter_directives(
                &base,
                &levels(&["rustdds:=debug", "wia_runtime.bag:=warn", "x:=unset"]),
                &["sim"]
            ),
            format!("{base},rustdds=debug,wia_runtime::bag=warn")
        );
        // RUST_LOG's targeted directives survive a command-line level.
        assert_eq!(
            filter_directives("warn,trainer=debug", &levels(&["info"]), &["sim"]),
            "info,trainer=debug"
        );
        assert_eq!(logger_name("/robot1/digit_sim"), "robot1.digit_sim");
        assert_eq!(logger_name("/digit_sim"), "digit_sim");
    }

    #[test]
    fn the_filter_tracing_builds_from_the_directives_passes_what_was_asked() {
        // The directives are a filter tracing accepts, with the asked levels in it.
        let d = filter_directives(
            &format!("info,{QUIET_LIBRARIES}"),
            &levels(&["warn", "rustdds:=debug"]),
            &["sim"],
        );
        let f = EnvFilter::try_new(&d).unwrap();
        let shown = f.to_string();
        assert!(
            shown.contains("rustdds=debug") && shown.contains("warn"),
            "{shown}"
        );
        assert_eq!(f.max_level_hint(), Some(tracing::Level::DEBUG.into()));
        let only_warn = EnvFilter::try_new(filter_directives("info", &levels(&["warn"]), &[]))
            .unwrap()
            .max_level_hint();
        assert_eq!(only_warn, Some(tracing::Level::WARN.into()));
    }
}
