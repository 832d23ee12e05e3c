//! diagnostic_msgs: DiagnosticStatus, KeyValue and DiagnosticArray — what the nodes report
//! their mode and health with (`/diagnostics` style, readable by `ros2 topic echo` and
//! rqt_robot_monitor).

use crate::ros_message;
use crate::std_msgs::Header;
use serde::{Deserialize, Serialize};

/// diagnostic_msgs/msg/KeyValue.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct KeyValue {
    pub key: String,
    pub value: String,
}
ros_message!(KeyValue, "diagnostic_msgs/msg/KeyValue");

/// diagnostic_msgs/msg/DiagnosticStatus. `level` is one of the `DiagnosticStatus::OK` …
/// `STALE` constants.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct DiagnosticStatus {
    pub level: u8,
    pub name: String,
    pub message: String,
    pub hardware_id: String,
    pub values: Vec<KeyValue>,
}
ros_message!(DiagnosticStatus, "diagnostic_msgs/msg/DiagnosticStatus");

impl DiagnosticStatus {
    /// Everything is fine.
    pub const OK: u8 = 0;
    /// Working, with a warning.
    pub const WARN: u8 = 1;
    /// Not working.
    pub const ERROR: u8 = 2;
    /// No recent data.
    pub const STALE: u8 = 3;
}

/// diagnostic_msgs/msg/DiagnosticArray.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct DiagnosticArray {
    pub header: Header,
    pub status: Vec<DiagnosticStatus>,
}
ros_message!(DiagnosticArray, "diagnostic_msgs/msg/DiagnosticArray");
