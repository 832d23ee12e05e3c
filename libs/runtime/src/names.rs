//! ROS topic names: the root-namespace form the CLI and bags use, and parsing. A leaf module,
//! so that the topic table, the raw readers and writers and the node all name topics one way.

use ros2_client::Name;

use crate::RuntimeError;

/// Resolves a relative topic name against the root namespace, as the ros2 CLI does.
pub fn absolute(topic: &str) -> String {
    if topic.starts_with('/') {
        topic.to_string()
    } else {
        format!("/{topic}")
    }
}

/// Parses a ROS topic name, absolute (`/joint_states`) or relative (`joint_states`).
pub fn parse_topic_name(topic: &str) -> Result<Name, RuntimeError> {
    Name::parse(topic).map_err(|e| RuntimeError::Topic(topic.to_string(), format!("{e:?}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_names_are_rooted_and_bad_names_refused() {
        assert_eq!(absolute("command"), "/command");
        assert_eq!(absolute("/a/b"), "/a/b");
        assert!(parse_topic_name("joint_states").is_ok());
        assert!(parse_topic_name("bad name!").is_err());
    }
}
