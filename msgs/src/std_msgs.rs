//! std_msgs: Header, String, Bool, Float64MultiArray.

use crate::builtin_interfaces::Time;
use crate::ros_message;
use serde::{Deserialize, Serialize};

/// std_msgs/msg/Header: a time stamp and the coordinate frame of the data.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Header {
    pub stamp: Time,
    pub frame_id: std::string::String,
}
ros_message!(Header, "std_msgs/msg/Header");

/// std_msgs/msg/String.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct String {
    pub data: std::string::String,
}
ros_message!(String, "std_msgs/msg/String");

/// std_msgs/msg/Bool.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Bool {
    pub data: bool,
}
ros_message!(Bool, "std_msgs/msg/Bool");

/// std_msgs/msg/MultiArrayDimension.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct MultiArrayDimension {
    pub label: std::string::String,
    pub size: u32,
    pub stride: u32,
}
ros_message!(MultiArrayDimension, "std_msgs/msg/MultiArrayDimension");

/// std_msgs/msg/MultiArrayLayout.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct MultiArrayLayout {
    pub dim: Vec<MultiArrayDimension>,
    pub data_offset: u32,
}
ros_message!(MultiArrayLayout, "std_msgs/msg/MultiArrayLayout");

/// std_msgs/msg/Float64MultiArray: what a ros2_control forward command controller consumes.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Float64MultiArray {
    pub layout: MultiArrayLayout,
    pub data: Vec<f64>,
}
ros_message!(Float64MultiArray, "std_msgs/msg/Float64MultiArray");
