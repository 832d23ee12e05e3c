//! unique_identifier_msgs: UUID (an action goal's id).

use crate::ros_message;
use serde::{Deserialize, Serialize};

/// unique_identifier_msgs/msg/UUID: 16 bytes (RFC 4122), as the goal id of an action.
#[derive(
    Debug, Clone, Copy, Default, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize,
)]
pub struct UUID {
    pub uuid: [u8; 16],
}
ros_message!(UUID, "unique_identifier_msgs/msg/UUID");

impl UUID {
    /// The all-zero id, which a cancel request uses for "every goal".
    pub const ZERO: UUID = UUID { uuid: [0; 16] };

    /// The 32 lower-case hex digits, without dashes.
    pub fn hex(&self) -> String {
        self.uuid.iter().map(|b| format!("{b:02x}")).collect()
    }
}
