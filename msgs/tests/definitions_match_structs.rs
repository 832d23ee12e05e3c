//! Keeps the Rust message structs, the `.msg` definitions and the dynamic codec in sync:
//! for every type, a sample message with distinct values in every field must encode to
//! the same bytes through the struct (serde CDR) and through the definition (dynamic).

use msgs::schema::{ElementType, Multiplicity, Primitive, SchemaSet};
use msgs::{Message, TypeName, cdr, definitions, dynamic};
use serde_yaml::{Mapping, Number, Value};

/// A value for every field, each different, so that a swapped or missing field shows.
fn sample(set: &SchemaSet, t: &TypeName, counter: &mut u32) -> Value {
    let schema = set.get(t).unwrap();
    let mut map = Mapping::new();
    for f in &schema.fields {
        let one = |counter: &mut u32| -> Value {
            *counter += 1;
            let n = *counter;
            match &f.element {
                ElementType::Primitive(Primitive::Bool) => Value::Bool(n % 2 == 1),
                ElementType::Primitive(Primitive::Float32 | Primitive::Float64) => {
                    Value::Number(Number::from(n as f64 + 0.5))
                }
                ElementType::Primitive(_) => Value::Number((n % 100).into()),
                ElementType::String(_) => Value::String(format!("s{n}")),
                ElementType::Message(nested) => sample(set, nested, counter),
            }
        };
        let v = match f.multiplicity {
            Multiplicity::Single => one(counter),
            Multiplicity::Fixed(k) => Value::Sequence((0..k).map(|_| one(counter)).collect()),
            _ => Value::Sequence((0..2).map(|_| one(counter)).collect()),
        };
        map.insert(Value::String(f.name.clone()), v);
    }
    Value::Mapping(map)
}

fn check<M: Message>() {
    let set = SchemaSet::builtin(M::TYPE_NAME).unwrap();
    let t = TypeName::parse(M::TYPE_NAME).unwrap();
    let value = sample(&set, &t, &mut 0);
    let typed: M = serde_yaml::from_value(value.clone()).unwrap_or_else(|e| {
        panic!(
            "{}: struct does not accept the definition's fields: {e}",
            M::TYPE_NAME
        )
    });
    let typed_bytes = cdr::to_bytes(&typed).unwrap();
    let dynamic_bytes = dynamic::encode(&set, &t, &value).unwrap();
    assert_eq!(
        typed_bytes,
        dynamic_bytes,
        "{}: struct and definition encode differently",
        M::TYPE_NAME
    );
    let decoded = dynamic::decode(&set, &t, &typed_bytes).unwrap();
    assert_eq!(
        decoded,
        value,
        "{}: dynamic decode does not round-trip",
        M::TYPE_NAME
    );
    assert_eq!(
        cdr::from_bytes::<M>(&dynamic_bytes).unwrap(),
        typed,
        "{}",
        M::TYPE_NAME
    );
    // The default message also agrees (declared defaults such as Quaternion.w = 1).
    let default_bytes = dynamic::encode(&set, &t, &Value::Null).unwrap();
    assert_eq!(
        cdr::to_bytes(&M::default()).unwrap(),
        default_bytes,
        "{}: defaults differ",
        M::TYPE_NAME
    );
}

macro_rules! check_all {
    ($($ty:ty),* $(,)?) => {{
        let names: Vec<&str> = vec![$(<$ty as Message>::TYPE_NAME),*];
        $(check::<$ty>();)*
        names
    }};
}

#[test]
fn every_struct_matches_its_definition() {
    use msgs::*;
    let checked = check_all!(
        builtin_interfaces::Time,
        builtin_interfaces::Duration,
        std_msgs::Header,
        std_msgs::String,
        std_msgs::Bool,
        std_msgs::Float64MultiArray,
        std_msgs::MultiArrayLayout,
        std_msgs::MultiArrayDimension,
        geometry_msgs::Vector3,
        geometry_msgs::Point,
        geometry_msgs::Quaternion,
        geometry_msgs::Pose,
        geometry_msgs::PoseWithCovariance,
        geometry_msgs::Transform,
        geometry_msgs::TransformStamped,
        geometry_msgs::Twist,
        geometry_msgs::TwistWithCovariance,
        trajectory_msgs::JointTrajectory,
        trajectory_msgs::JointTrajectoryPoint,
        trajectory_msgs::MultiDOFJointTrajectory,
        trajectory_msgs::MultiDOFJointTrajectoryPoint,
        sensor_msgs::JointState,
        sensor_msgs::Imu,
        nav_msgs::Odometry,
        tf2_msgs::TFMessage,
        rosgraph_msgs::Clock,
        rcl_interfaces::Log,
        diagnostic_msgs::KeyValue,
        diagnostic_msgs::DiagnosticStatus,
        diagnostic_msgs::DiagnosticArray,
        unique_identifier_msgs::UUID,
        action_msgs::GoalInfo,
        action_msgs::GoalStatus,
        action_msgs::GoalStatusArray,
        wia_msgs::HumanMotion,
        wia_msgs::TrainRequest,
        wia_msgs::TrainProgress,
        wia_msgs::SkillReady,
        wia_msgs::RefineResult,
        wia_msgs::MotionPrompt,
        wia_msgs::ReferenceReady,
        wia_msgs::TrainSkillGoal,
        wia_msgs::TrainSkillResult,
        wia_msgs::TrainSkillFeedback,
        wia_msgs::TrainSkillFeedbackMessage,
    );
    // Every message definition has a struct, and every struct a definition; of an action's
    // generated parts, those its topics carry (the services' wrappers come from ros2-client).
    let services = [
        "_SendGoal_Request",
        "_SendGoal_Response",
        "_GetResult_Request",
        "_GetResult_Response",
    ];
    let mut defined: Vec<String> = definitions::all_type_names()
        .into_iter()
        .filter(|n| !services.iter().any(|s| n.ends_with(s)))
        .collect();
    let mut checked: Vec<String> = checked.into_iter().map(String::from).collect();
    defined.sort();
    checked.sort();
    assert_eq!(defined, checked);
}

#[test]
fn an_actions_generated_messages_are_its_sections_and_rosidls_wrappers() {
    let goal = definitions::lookup("wia_msgs/action/TrainSkill_Goal").unwrap();
    assert!(goal.contains("string request_id") && goal.contains("uint64 budget_steps"));
    assert!(
        !goal.contains("---") && !goal.contains("string state"),
        "{goal}"
    );
    let feedback = definitions::lookup("wia_msgs/action/TrainSkill_Feedback").unwrap();
    assert!(
        feedback.contains("uint32 iteration") && !feedback.contains("string skill_name"),
        "{feedback}"
    );
    // Each wrapper resolves to a closed schema (UUID, Time, the part).
    for part in definitions::ACTION_PARTS {
        let name = format!("wia_msgs/action/TrainSkill{part}");
        SchemaSet::builtin(&name).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
    let text = definitions::lookup("wia_msgs/action/TrainSkill_SendGoal_Request").unwrap();
    assert_eq!(
        text,
        "unique_identifier_msgs/UUID goal_id\nwia_msgs/action/TrainSkill_Goal goal\n"
    );
    assert!(definitions::lookup("wia_msgs/action/TrainSkill_Nope").is_none());
    assert!(definitions::lookup("wia_msgs/action/Other_Goal").is_none());
    // The bag form keeps the action parts' full names, so it parses back closed.
    let bag = msgs::schema::concatenated_definition("wia_msgs/action/TrainSkill_FeedbackMessage")
        .unwrap();
    assert!(
        bag.contains("MSG: wia_msgs/action/TrainSkill_Feedback\n"),
        "{bag}"
    );
    assert!(bag.contains("MSG: unique_identifier_msgs/UUID\n"), "{bag}");
    SchemaSet::from_concatenated("wia_msgs/action/TrainSkill_FeedbackMessage", &bag).unwrap();
}

#[test]
fn interface_package_lists_exactly_the_registered_own_messages() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/msg");
    let mut on_disk: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter_map(|f| f.strip_suffix(".msg").map(|s| format!("wia_msgs/msg/{s}")))
        .collect();
    let mut registered: Vec<String> = msgs::definitions::ALL
        .iter()
        .filter(|(n, _)| n.starts_with("wia_msgs/"))
        .map(|(n, _)| n.to_string())
        .collect();
    on_disk.sort();
    registered.sort();
    assert_eq!(
        on_disk, registered,
        "msgs/msg/*.msg and definitions::ALL disagree"
    );
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/action");
    let mut on_disk: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter_map(|f| {
            f.strip_suffix(".action")
                .map(|s| format!("wia_msgs/action/{s}"))
        })
        .collect();
    let mut registered: Vec<String> = definitions::ACTIONS
        .iter()
        .map(|(n, _)| n.to_string())
        .collect();
    on_disk.sort();
    registered.sort();
    assert_eq!(
        on_disk, registered,
        "msgs/action/*.action and definitions::ACTIONS disagree"
    );
}

#[test]
fn yaml_from_the_command_line_fills_defaults_and_rejects_unknown_fields() {
    let set = SchemaSet::builtin("geometry_msgs/msg/Pose").unwrap();
    let t = TypeName::parse("geometry_msgs/Pose").unwrap();
    let v: Value = serde_yaml::from_str("{position: {x: 1}}").unwrap();
    let bytes = dynamic::encode(&set, &t, &v).unwrap();
    let pose: msgs::geometry_msgs::Pose = cdr::from_bytes(&bytes).unwrap();
    assert_eq!(pose.position.x, 1.0);
    assert_eq!(pose.orientation.w, 1.0, "declared default w = 1");
    let bad: Value = serde_yaml::from_str("{position: {q: 1}}").unwrap();
    let err = dynamic::encode(&set, &t, &bad).unwrap_err().to_string();
    assert!(
        err.contains("position.q") && err.contains("no such field"),
        "{err}"
    );
    let wrong: Value = serde_yaml::from_str("{position: {x: 'far'}}").unwrap();
    assert!(dynamic::encode(&set, &t, &wrong).is_err());
}

#[test]
fn truncated_and_corrupt_bytes_are_errors_not_panics() {
    let set = SchemaSet::builtin("trajectory_msgs/msg/JointTrajectory").unwrap();
    let t = TypeName::parse("trajectory_msgs/msg/JointTrajectory").unwrap();
    let msg = msgs::trajectory_msgs::JointTrajectory {
        joint_names: vec!["left_knee".into(); 22],
        points: vec![msgs::trajectory_msgs::JointTrajectoryPoint {
            positions: vec![0.1; 22],
            ..Default::default()
        }],
        ..Default::default()
    };
    let bytes = cdr::to_bytes(&msg).unwrap();
    for cut in 0..bytes.len() {
        assert!(
            dynamic::decode(&set, &t, &bytes[..cut]).is_err(),
            "cut at {cut} decoded"
        );
    }
    let mut corrupt = bytes.clone();
    corrupt[12..16].copy_from_slice(&u32::MAX.to_le_bytes()); // absurd frame_id length (after the stamp)
    assert!(dynamic::decode(&set, &t, &corrupt).is_err());
    assert!(dynamic::decode(&set, &t, &[0x00, 0x07, 0, 0, 1, 2]).is_err());
}

#[test]
fn concatenated_definition_parses_back_as_rosbag2_writes_it() {
    let text = msgs::schema::concatenated_definition("nav_msgs/msg/Odometry").unwrap();
    assert!(text.contains("\nMSG: geometry_msgs/PoseWithCovariance\n"));
    assert_eq!(
        text.matches("MSG: std_msgs/Header").count(),
        1,
        "each dependency once"
    );
    let set = SchemaSet::from_concatenated("nav_msgs/msg/Odometry", &text).unwrap();
    let t = TypeName::parse("nav_msgs/msg/Odometry").unwrap();
    let bytes = cdr::to_bytes(&msgs::nav_msgs::Odometry::default()).unwrap();
    dynamic::decode(&set, &t, &bytes).unwrap();
    // A schema that leaves out a dependency is refused up front.
    let cut = text.split("\n=====").next().unwrap();
    assert!(SchemaSet::from_concatenated("nav_msgs/msg/Odometry", cut).is_err());
}

#[test]
fn dds_type_names() {
    let t = TypeName::parse("std_msgs/msg/String").unwrap();
    assert_eq!(t.dds(), "std_msgs::msg::dds_::String_");
    assert_eq!(TypeName::from_dds("std_msgs::msg::dds_::String_"), Some(t));
    assert!(TypeName::parse("String").is_err());
}
