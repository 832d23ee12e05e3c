//! Topic names (relative: they resolve in the node's namespace) and their QoS.

use ros2_client::QosProfile;
use wia_runtime::qos;

/// Joint states in (sensor_msgs/JointState).
pub const JOINT_STATES: &str = "joint_states";
/// Base odometry in (nav_msgs/Odometry).
pub const ODOM: &str = "odom";
/// IMU (sensor_msgs/Imu): recorded; the policy's base state comes from odometry.
pub const IMU: &str = "imu";
/// Motor position targets out (trajectory_msgs/JointTrajectory).
pub const JOINT_TARGETS: &str = "joint_targets";
/// Mode and health out (diagnostic_msgs/DiagnosticArray), as `/diagnostics`.
pub const DIAGNOSTICS: &str = "diagnostics";
/// Commands in (std_msgs/String): `start SKILL`, `switch SKILL`, `stop`.
pub const POLICY_COMMAND: &str = "policy_command";

/// What `wia run --bag` records: (topic, type, QoS offered).
pub fn recorded() -> Vec<(&'static str, &'static str, QosProfile)> {
    vec![
        (
            JOINT_STATES,
            "sensor_msgs/msg/JointState",
            qos::sensor_data(),
        ),
        (ODOM, "nav_msgs/msg/Odometry", qos::reliable()),
        (IMU, "sensor_msgs/msg/Imu", qos::sensor_data()),
        (
            JOINT_TARGETS,
            "trajectory_msgs/msg/JointTrajectory",
            qos::reliable(),
        ),
        (
            DIAGNOSTICS,
            "diagnostic_msgs/msg/DiagnosticArray",
            qos::reliable(),
        ),
    ]
}
