//! rcl_interfaces: Log, what `/rosout` carries (rqt_console, `ros2 topic echo /rosout`).

use crate::builtin_interfaces::Time;
use crate::ros_message;
use serde::{Deserialize, Serialize};

/// rcl_interfaces/msg/Log: one log line of a node.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Log {
    /// When the line was logged (wall time, as rcl stamps log lines).
    pub stamp: Time,
    /// Severity: one of the constants below.
    pub level: u8,
    /// The logger's name (a node's is its namespace and name with `.`: `robot1.digit_sim`).
    pub name: String,
    /// The text.
    pub msg: String,
    /// The source file.
    pub file: String,
    /// The function (here the module path: tracing knows no function names).
    pub function: String,
    /// The source line.
    pub line: u32,
}
ros_message!(Log, "rcl_interfaces/msg/Log");

impl Log {
    /// Debug severity.
    pub const DEBUG: u8 = 10;
    /// Info severity.
    pub const INFO: u8 = 20;
    /// Warning severity.
    pub const WARN: u8 = 30;
    /// Error severity.
    pub const ERROR: u8 = 40;
    /// Fatal severity.
    pub const FATAL: u8 = 50;
}
