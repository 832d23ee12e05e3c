//! wia_msgs: the project's own messages. Their ROS 2 definitions are `msgs/msg/*.msg`
//! (an interface package that colcon builds for rclpy users); these are the Rust twins.

use crate::geometry_msgs::Point;
use crate::ros_message;
use crate::std_msgs::Header;
use serde::{Deserialize, Serialize};

/// wia_msgs/msg/HumanMotion: a human motion clip on the 22-joint skeleton, frame-major.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct HumanMotion {
    pub header: Header,
    pub prompt: String,
    pub fps: f32,
    pub frame_count: u32,
    pub joint_names: Vec<String>,
    pub positions: Vec<Point>,
}
ros_message!(HumanMotion, "wia_msgs/msg/HumanMotion");
