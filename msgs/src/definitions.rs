//! The `.msg` definition texts of every type this project knows, by ROS 2 type name.
//!
//! Standard types are copies of the ROS 2 interface definitions (comments dropped) in
//! `msgs/definitions/`; the project's own are the interface package's `msgs/msg/*.msg`, and
//! the messages ROS generates from its `msgs/action/*.action` ([`ACTIONS`], [`action_part`]).

use std::borrow::Cow;

macro_rules! standard {
    ($pkg:literal, $ty:literal) => {
        (
            concat!($pkg, "/msg/", $ty),
            include_str!(concat!("../definitions/", $pkg, "/msg/", $ty, ".msg")),
        )
    };
}

macro_rules! ours {
    ($ty:literal) => {
        (
            concat!("wia_msgs/msg/", $ty),
            include_str!(concat!("../msg/", $ty, ".msg")),
        )
    };
}

/// Every known definition: (type name `pkg/msg/Type`, `.msg` text).
pub const ALL: &[(&str, &str)] = &[
    standard!("builtin_interfaces", "Time"),
    standard!("builtin_interfaces", "Duration"),
    standard!("std_msgs", "Header"),
    standard!("std_msgs", "String"),
    standard!("std_msgs", "Bool"),
    standard!("std_msgs", "Float64MultiArray"),
    standard!("std_msgs", "MultiArrayLayout"),
    standard!("std_msgs", "MultiArrayDimension"),
    standard!("geometry_msgs", "Vector3"),
    standard!("geometry_msgs", "Point"),
    standard!("geometry_msgs", "Quaternion"),
    standard!("geometry_msgs", "Pose"),
    standard!("geometry_msgs", "PoseWithCovariance"),
    standard!("geometry_msgs", "Transform"),
    standard!("geometry_msgs", "TransformStamped"),
    standard!("geometry_msgs", "Twist"),
    standard!("geometry_msgs", "TwistWithCovariance"),
    standard!("trajectory_msgs", "JointTrajectory"),
    standard!("trajectory_msgs", "JointTrajectoryPoint"),
    standard!("trajectory_msgs", "MultiDOFJointTrajectory"),
    standard!("trajectory_msgs", "MultiDOFJointTrajectoryPoint"),
    standard!("sensor_msgs", "JointState"),
    standard!("sensor_msgs", "Imu"),
    standard!("nav_msgs", "Odometry"),
    standard!("tf2_msgs", "TFMessage"),
    standard!("rosgraph_msgs", "Clock"),
    standard!("rcl_interfaces", "Log"),
    standard!("diagnostic_msgs", "KeyValue"),
    standard!("diagnostic_msgs", "DiagnosticStatus"),
    standard!("diagnostic_msgs", "DiagnosticArray"),
    standard!("unique_identifier_msgs", "UUID"),
    standard!("action_msgs", "GoalInfo"),
    standard!("action_msgs", "GoalStatus"),
    standard!("action_msgs", "GoalStatusArray"),
    ours!("HumanMotion"),
    ours!("TrainRequest"),
    ours!("TrainProgress"),
    ours!("SkillReady"),
    ours!("RefineResult"),
    ours!("MotionPrompt"),
    ours!("ReferenceReady"),
];

/// Every action the project defines: (type name `pkg/action/Type`, `.action` text: goal,
/// `---`, result, `---`, feedback).
pub const ACTIONS: &[(&str, &str)] = &[(
    "wia_msgs/action/TrainSkill",
    include_str!("../action/TrainSkill.action"),
)];

/// The message types ROS generates from an action `T`, as suffixes of `T`: its three parts
/// and the messages its topics and services carry (`T_FeedbackMessage` on
/// `<action>/_action/feedback`, `T_SendGoal_Request` on `…/send_goal`, …).
pub const ACTION_PARTS: &[&str] = &[
    "_Goal",
    "_Result",
    "_Feedback",
    "_FeedbackMessage",
    "_SendGoal_Request",
    "_SendGoal_Response",
    "_GetResult_Request",
    "_GetResult_Response",
];

/// The definition of the part `suffix` (one of [`ACTION_PARTS`]) of the action `pkg/T` whose
/// `.action` text is `text`, as rosidl generates it.
pub fn action_part(
    package: &str,
    action: &str,
    text: &'static str,
    suffix: &str,
) -> Option<Cow<'static, str>> {
    let own = |part: &str| format!("{package}/action/{action}{part}");
    let uuid = "unique_identifier_msgs/UUID goal_id";
    Some(match suffix {
        "_Goal" | "_Result" | "_Feedback" => {
            let k = ["_Goal", "_Result", "_Feedback"]
                .iter()
                .position(|s| *s == suffix)?;
            Cow::Borrowed(action_sections(text).get(k).copied()?)
        }
        "_FeedbackMessage" => format!("{uuid}\n{} feedback\n", own("_Feedback")).into(),
        "_SendGoal_Request" => format!("{uuid}\n{} goal\n", own("_Goal")).into(),
        "_SendGoal_Response" => "bool accepted\nbuiltin_interfaces/Time stamp\n".into(),
        "_GetResult_Request" => format!("{uuid}\n").into(),
        "_GetResult_Response" => format!("int8 status\n{} result\n", own("_Result")).into(),
        _ => return None,
    })
}

/// The goal, result and feedback sections of an `.action` text (split at `---` lines).
fn action_sections(text: &'static str) -> Vec<&'static str> {
    let mut sections = Vec::new();
    let mut start = 0;
    for (at, line) in line_starts(text) {
        if line.trim() == "---" {
            sections.push(&text[start..at]);
            start = at + line.len();
        }
    }
    sections.push(&text[start..]);
    sections
}

/// Each line of `text` with its byte offset, line ends included.
fn line_starts(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.split_inclusive('\n').scan(0, |at, line| {
        let start = *at;
        *at += line.len();
        Some((start, line))
    })
}

/// Every type name this project has a definition for: the messages of [`ALL`] and the parts
/// of each action in [`ACTIONS`].
pub fn all_type_names() -> Vec<String> {
    let mut names: Vec<String> = ALL.iter().map(|(n, _)| n.to_string()).collect();
    for (action, _) in ACTIONS {
        names.extend(ACTION_PARTS.iter().map(|p| format!("{action}{p}")));
    }
    names
}

/// The definition text of a type given as `pkg/msg/Type`, `pkg/Type` or `pkg/action/Type`.
pub fn lookup(type_name: &str) -> Option<Cow<'static, str>> {
    let wanted = crate::TypeName::parse(type_name).ok()?;
    if wanted.interface == crate::Interface::Action {
        return ACTIONS.iter().find_map(|(name, text)| {
            let action = crate::TypeName::parse(name).ok()?;
            let suffix = wanted.name.strip_prefix(&action.name)?;
            (action.package == wanted.package)
                .then(|| action_part(&action.package, &action.name, text, suffix))
                .flatten()
        });
    }
    ALL.iter()
        .find(|(name, _)| crate::TypeName::parse(name).ok().as_ref() == Some(&wanted))
        .map(|(_, text)| Cow::Borrowed(*text))
}
