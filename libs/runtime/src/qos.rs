//! The QoS presets the project uses, named by what they are for.

use ros2_client::QosProfile;
use ros2_client::qos::{Durability, History, Reliability, WhenFull};

/// Commands and trajectories: reliable, keep the last 10, volatile (ROS 2's default).
pub fn reliable() -> QosProfile {
    QosProfile::publisher_default()
        .reliability(Reliability::Reliable {
            when_full: WhenFull::DEFAULT,
        })
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 10 })
}

/// Latched topics such as `/robot_description`: reliable + transient local, depth 1, so a
/// subscriber that joins late still gets the last message (as robot_state_publisher does).
pub fn latched() -> QosProfile {
    reliable()
        .durability(Durability::TransientLocal)
        .history(History::KeepLast { depth: 1 })
}

/// `/clock`, as rosgraph publishes it: best effort, keep the last 1 (only the newest time
/// matters); readers of any reliability match.
pub fn clock() -> QosProfile {
    QosProfile::publisher_default()
        .reliability(Reliability::BestEffort)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 1 })
}

/// `/rosout`, as rcl publishes it (`rcl_qos_profile_rosout_default`): reliable, transient
/// local, keep the last 1000, each line living 10 s, so rqt_console started late still
/// gets the recent lines.
pub fn rosout() -> QosProfile {
    reliable()
        .durability(Durability::TransientLocal)
        .history(History::KeepLast { depth: 1000 })
        .lifespan(Some(std::time::Duration::from_secs(10)))
}

/// High-rate state (`/joint_states`, `/imu`): best effort, keep the last 5; a late sample is
/// worth less than the next one.
pub fn sensor_data() -> QosProfile {
    QosProfile::subscription_default()
        .reliability(Reliability::BestEffort)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 5 })
}
