//! The project's topics in one table: name (relative, so it resolves in the node's
//! namespace), message type and QoS. Nodes open their endpoints through these
//! ([`crate::Node::publish_on`], [`crate::Node::subscribe_to`]), so a topic's name, type and
//! QoS cannot drift apart between the nodes that share it.

use std::marker::PhantomData;

use msgs::wia_msgs::{
    HumanMotion, MotionPrompt, ReferenceReady, RefineResult, SkillReady, TrainProgress,
    TrainRequest,
};
use msgs::{diagnostic_msgs, nav_msgs, sensor_msgs, std_msgs, tf2_msgs, trajectory_msgs};
use ros2_client::QosProfile;

use crate::qos;

/// A topic carrying `M`: its relative name and its QoS preset.
pub struct Topic<M> {
    /// Relative topic name (`joint_states`).
    pub name: &'static str,
    qos: fn() -> QosProfile,
    _message: PhantomData<fn() -> M>,
}

impl<M> Topic<M> {
    const fn new(name: &'static str, qos: fn() -> QosProfile) -> Self {
        Topic {
            name,
            qos,
            _message: PhantomData,
        }
    }

    /// The QoS both ends use.
    pub fn qos(&self) -> QosProfile {
        (self.qos)()
    }

    /// The absolute name in the root namespace (`/joint_states`), as bags record it.
    pub fn absolute(&self) -> String {
        crate::names::absolute(self.name)
    }
}

impl<M: msgs::Message> Topic<M> {
    /// The ROS 2 type name of the messages (`sensor_msgs/msg/JointState`).
    pub fn type_name(&self) -> &'static str {
        M::TYPE_NAME
    }
}

// The language → skill pipeline, in order.

/// Language commands in (`ros2 topic pub /command std_msgs/msg/String …`).
pub const COMMAND: Topic<std_msgs::String> = Topic::new("command", qos::reliable);
/// refine_chat's answer and the state of each request.
pub const REFINE_STATUS: Topic<RefineResult> = Topic::new("refine_status", qos::reliable);
/// Motion descriptions for text_to_motion, with their request id.
pub const MOTION_PROMPT: Topic<MotionPrompt> = Topic::new("motion_prompt", qos::reliable);
/// Human motion clips for the retarget node.
pub const HUMAN_MOTION: Topic<HumanMotion> = Topic::new("human_motion", qos::reliable);
/// The latest reference joint trajectory (latched).
pub const REFERENCE_TRAJECTORY: Topic<trajectory_msgs::JointTrajectory> =
    Topic::new("reference_trajectory", qos::latched);
/// The latest reference base trajectory (latched).
pub const REFERENCE_BASE_TRAJECTORY: Topic<trajectory_msgs::MultiDOFJointTrajectory> =
    Topic::new("reference_base_trajectory", qos::latched);
/// A request's reference file is written (or could not be).
pub const REFERENCE_READY: Topic<ReferenceReady> = Topic::new("reference_ready", qos::reliable);
/// Training requests.
pub const TRAIN_REQUEST: Topic<TrainRequest> = Topic::new("train_request", qos::reliable);
/// Cancel a training request (its id, or `""`/`"*"` for the running one).
pub const TRAIN_CANCEL: Topic<std_msgs::String> = Topic::new("train_cancel", qos::reliable);
/// Training progress: one per state change and per PPO iteration.
pub const TRAIN_PROGRESS: Topic<TrainProgress> = Topic::new("train_progress", qos::reliable);
/// A trained skill joined the library (latched: a late runner still hears the last one).
pub const SKILL_READY: Topic<SkillReady> = Topic::new("skill_ready", qos::latched);

// The robot.

/// Joint states (reliable, as ros2_control's joint_state_broadcaster publishes them; best
/// effort readers match too).
pub const JOINT_STATES: Topic<sensor_msgs::JointState> = Topic::new("joint_states", qos::reliable);
/// Base odometry.
pub const ODOM: Topic<nav_msgs::Odometry> = Topic::new("odom", qos::reliable);
/// IMU (high rate, best effort).
pub const IMU: Topic<sensor_msgs::Imu> = Topic::new("imu", qos::sensor_data);
/// Simulated time, published by digit_sim; nodes with `use_sim_time` stamp with it.
pub const CLOCK: Topic<msgs::rosgraph_msgs::Clock> = Topic::new("/clock", qos::clock);
/// Transforms of every link.
pub const TF: Topic<tf2_msgs::TFMessage> = Topic::new("tf", qos::reliable);
/// The URDF (latched, as robot_state_publisher does).
pub const ROBOT_DESCRIPTION: Topic<std_msgs::String> =
    Topic::new("robot_description", qos::latched);
/// Motor position targets.
pub const JOINT_TARGETS: Topic<trajectory_msgs::JointTrajectory> =
    Topic::new("joint_targets", qos::reliable);
/// Runner mode and health.
pub const DIAGNOSTICS: Topic<diagnostic_msgs::DiagnosticArray> =
    Topic::new("diagnostics", qos::reliable);
// ROS itself.

/// Every node's log lines (absolute: one topic for the whole graph, as rcl has it).
pub const ROSOUT: Topic<msgs::rcl_interfaces::Log> = Topic::new("/rosout", qos::rosout);

/// Runner commands: `start SKILL`, `switch SKILL`, `stop`.
pub const POLICY_COMMAND: Topic<std_msgs::String> = Topic::new("policy_command", qos::reliable);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn absolute_names_are_rooted_and_types_are_ros_names() {
        assert_eq!(JOINT_STATES.absolute(), "/joint_states");
        assert_eq!(CLOCK.absolute(), "/clock");
        assert_eq!(JOINT_STATES.type_name(), "sensor_msgs/msg/JointState");
        assert_eq!(MOTION_PROMPT.type_name(), "wia_msgs/msg/MotionPrompt");
    }

    #[test]
    fn joint_states_are_reliable_and_skill_ready_is_latched() {
        use ros2_client::qos::{Durability, Reliability};
        assert!(matches!(
            JOINT_STATES.qos().reliability,
            Reliability::Reliable { .. }
        ));
        assert!(matches!(
            SKILL_READY.qos().durability,
            Durability::TransientLocal
        ));
    }
}
