//! tf2_msgs: TFMessage, what `/tf` and `/tf_static` carry.

use crate::geometry_msgs::TransformStamped;
use crate::ros_message;
use serde::{Deserialize, Serialize};

/// tf2_msgs/msg/TFMessage.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TFMessage {
    pub transforms: Vec<TransformStamped>,
}
ros_message!(TFMessage, "tf2_msgs/msg/TFMessage");
