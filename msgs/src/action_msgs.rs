//! action_msgs: the goal states every ROS 2 action reports on `<action>/_action/status`.

use crate::builtin_interfaces::Time;
use crate::ros_message;
use crate::unique_identifier_msgs::UUID;
use serde::{Deserialize, Serialize};

/// action_msgs/msg/GoalInfo: a goal's id and when it was accepted.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct GoalInfo {
    pub goal_id: UUID,
    pub stamp: Time,
}
ros_message!(GoalInfo, "action_msgs/msg/GoalInfo");

/// action_msgs/msg/GoalStatus: one goal's state (the `STATUS_*` constants).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct GoalStatus {
    pub goal_info: GoalInfo,
    pub status: i8,
}
ros_message!(GoalStatus, "action_msgs/msg/GoalStatus");

impl GoalStatus {
    pub const STATUS_UNKNOWN: i8 = 0;
    pub const STATUS_ACCEPTED: i8 = 1;
    pub const STATUS_EXECUTING: i8 = 2;
    pub const STATUS_CANCELING: i8 = 3;
    pub const STATUS_SUCCEEDED: i8 = 4;
    pub const STATUS_CANCELED: i8 = 5;
    pub const STATUS_ABORTED: i8 = 6;
}

/// action_msgs/msg/GoalStatusArray: the states of an action server's goals.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct GoalStatusArray {
    pub status_list: Vec<GoalStatus>,
}
ros_message!(GoalStatusArray, "action_msgs/msg/GoalStatusArray");
