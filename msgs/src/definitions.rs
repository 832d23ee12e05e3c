//! The `.msg` definition texts of every type this project knows, by ROS 2 type name.
//!
//! Standard types are copies of the ROS 2 interface definitions (comments dropped) in
//! `msgs/definitions/`; the project's own are the interface package's `msgs/msg/*.msg`.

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
    ours!("HumanMotion"),
    ours!("TrainRequest"),
    ours!("TrainProgress"),
    ours!("SkillReady"),
    ours!("RefineResult"),
    ours!("MotionPrompt"),
    ours!("ReferenceReady"),
];

/// The definition text of a type given as `pkg/msg/Type` or `pkg/Type`.
pub fn lookup(type_name: &str) -> Option<&'static str> {
    let wanted = crate::TypeName::parse(type_name).ok()?;
    ALL.iter()
        .find(|(name, _)| crate::TypeName::parse(name).ok().as_ref() == Some(&wanted))
        .map(|(_, text)| *text)
}
