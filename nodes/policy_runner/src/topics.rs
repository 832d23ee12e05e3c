//! The runner's topic names (relative: they resolve in the node's namespace), from the
//! project's topic table, and what `wia run --bag` records.

use ros2_client::QosProfile;
use wia_runtime::qos;
use wia_runtime::topics as table;

/// Joint states in (sensor_msgs/JointState).
pub const JOINT_STATES: &str = table::JOINT_STATES.name;
/// Base odometry in (nav_msgs/Odometry).
pub const ODOM: &str = table::ODOM.name;
/// IMU (sensor_msgs/Imu): recorded; the policy's base state comes from odometry.
pub const IMU: &str = table::IMU.name;
/// Motor position targets out (trajectory_msgs/JointTrajectory).
pub const JOINT_TARGETS: &str = table::JOINT_TARGETS.name;
/// Mode and health out (diagnostic_msgs/DiagnosticArray), as `/diagnostics`.
pub const DIAGNOSTICS: &str = table::DIAGNOSTICS.name;
/// Every link's transform (tf2_msgs/TFMessage): recorded by `wia run --bag`.
pub const TF: &str = table::TF.name;
/// The URDF (std_msgs/String, latched): recorded once by `wia run --bag`.
pub const ROBOT_DESCRIPTION: &str = table::ROBOT_DESCRIPTION.name;
/// Commands in (std_msgs/String): `start SKILL`, `switch SKILL`, `stop`.
pub const POLICY_COMMAND: &str = table::POLICY_COMMAND.name;

/// What `wia run --bag` records: (topic, type, QoS offered).
pub fn recorded() -> Vec<(&'static str, &'static str, QosProfile)> {
    vec![
        (
            JOINT_STATES,
            "sensor_msgs/msg/JointState",
            table::JOINT_STATES.qos(),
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
        (TF, table::TF.type_name(), table::TF.qos()),
        (
            ROBOT_DESCRIPTION,
            table::ROBOT_DESCRIPTION.type_name(),
            table::ROBOT_DESCRIPTION.qos(),
        ),
    ]
}
