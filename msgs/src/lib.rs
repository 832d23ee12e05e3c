//! ROS 2 message types for Words into Action.
//!
//! Two views of every message type live here:
//! - **typed**: Rust structs (serde) with the exact fields of the ROS 2 definition, used by
//!   the nodes; [`Message::TYPE_NAME`] gives the ROS 2 type name;
//! - **dynamic**: the `.msg` definition text ([`definitions`]), parsed into a [`schema`]
//!   that encodes and decodes CDR without a Rust type ([`dynamic`]); the command-line
//!   tools (`wia topic`, `wia bag`) and bag schemas use this view.
//!
//! A test encodes every typed message and its dynamic twin and requires identical bytes,
//! which keeps the Rust structs and the `.msg` files in sync.

pub mod cdr;
pub mod definitions;
pub mod dynamic;
pub mod schema;

mod fixed_array;

pub mod action_msgs;
pub mod builtin_interfaces;
pub mod diagnostic_msgs;
pub mod geometry_msgs;
pub mod nav_msgs;
pub mod rcl_interfaces;
pub mod rosgraph_msgs;
pub mod sensor_msgs;
pub mod std_msgs;
pub mod tf2_msgs;
pub mod trajectory_msgs;
pub mod unique_identifier_msgs;
pub mod wia_msgs;

use serde::{Serialize, de::DeserializeOwned};

/// A ROS 2 message type with a Rust twin.
pub trait Message:
    Serialize + DeserializeOwned + Default + Clone + std::fmt::Debug + PartialEq + Send + Sync + 'static
{
    /// The ROS 2 type name, `package/msg/Type` (`package/action/Type` for an action's parts).
    const TYPE_NAME: &'static str;
}

/// Declares the ROS 2 type name of a Rust message struct.
macro_rules! ros_message {
    ($ty:ty, $name:literal) => {
        impl $crate::Message for $ty {
            const TYPE_NAME: &'static str = $name;
        }
    };
}
pub(crate) use ros_message;

/// Which kind of interface file a type comes from: `pkg/msg/Type` or, for the messages ROS
/// generates from an action (`TrainSkill_Goal`, `TrainSkill_FeedbackMessage`, …),
/// `pkg/action/Type`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Interface {
    /// A `.msg` file.
    #[default]
    Msg,
    /// A part of an `.action` file, or a message wrapping one.
    Action,
}

impl Interface {
    fn parse(s: &str) -> Option<Interface> {
        match s {
            "msg" => Some(Interface::Msg),
            "action" => Some(Interface::Action),
            _ => None,
        }
    }

    /// The name's middle part: `msg` or `action`.
    pub fn as_str(self) -> &'static str {
        match self {
            Interface::Msg => "msg",
            Interface::Action => "action",
        }
    }
}

/// A ROS 2 type name split into its parts: `package/msg/Type` (or `package/action/Type`).
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct TypeName {
    /// The interface package, e.g. `std_msgs`.
    pub package: String,
    /// `msg`, or `action` for the types generated from an action.
    pub interface: Interface,
    /// The type inside the package, e.g. `String`.
    pub name: String,
}

impl TypeName {
    /// A message type `package/msg/name`.
    pub fn msg(package: &str, name: &str) -> TypeName {
        TypeName {
            package: package.to_string(),
            interface: Interface::Msg,
            name: name.to_string(),
        }
    }

    /// Parses `pkg/msg/Type`, `pkg/action/Type` or `pkg/Type` (the short form of `.msg` files
    /// and bag schemas, a message).
    pub fn parse(s: &str) -> Result<TypeName, schema::SchemaError> {
        let bad = || schema::SchemaError::BadTypeName(s.to_string());
        let parts: Vec<&str> = s.split('/').collect();
        let (package, interface, name) = match parts.as_slice() {
            [p, i, n] => (*p, Interface::parse(i).ok_or_else(bad)?, *n),
            [p, n] => (*p, Interface::Msg, *n),
            _ => return Err(bad()),
        };
        if package.is_empty() || name.is_empty() {
            return Err(bad());
        }
        Ok(TypeName {
            package: package.to_string(),
            interface,
            name: name.to_string(),
        })
    }

    /// Parses the DDS type name that ROS 2 uses on the wire: `pkg::msg::dds_::Type_` (or
    /// `pkg::action::dds_::Type_`).
    pub fn from_dds(dds: &str) -> Option<TypeName> {
        let parts: Vec<&str> = dds.split("::").collect();
        match parts.as_slice() {
            [p, i, "dds_", n] => Some(TypeName {
                package: p.to_string(),
                interface: Interface::parse(i)?,
                name: n.strip_suffix('_').unwrap_or(n).to_string(),
            }),
            _ => None,
        }
    }

    /// The DDS type name of this ROS 2 type.
    pub fn dds(&self) -> String {
        format!(
            "{}::{}::dds_::{}_",
            self.package,
            self.interface.as_str(),
            self.name
        )
    }
}

impl std::fmt::Display for TypeName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}/{}/{}",
            self.package,
            self.interface.as_str(),
            self.name
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn type_names_of_messages_and_of_action_parts() {
        let m = TypeName::parse("std_msgs/String").unwrap();
        assert_eq!(m, TypeName::msg("std_msgs", "String"));
        assert_eq!(m.to_string(), "std_msgs/msg/String");
        let a = TypeName::parse("wia_msgs/action/TrainSkill_FeedbackMessage").unwrap();
        assert_eq!(a.interface, Interface::Action);
        assert_eq!(
            a.dds(),
            "wia_msgs::action::dds_::TrainSkill_FeedbackMessage_"
        );
        assert_eq!(TypeName::from_dds(&a.dds()), Some(a.clone()));
        assert_eq!(a.to_string(), "wia_msgs/action/TrainSkill_FeedbackMessage");
        assert!(TypeName::parse("wia_msgs/srv/X").is_err());
        assert_eq!(
            TypeName::from_dds("action_msgs::msg::dds_::GoalStatusArray_").unwrap(),
            TypeName::msg("action_msgs", "GoalStatusArray")
        );
        assert_eq!(
            TypeName::from_dds("rcl_interfaces::srv::dds_::GetParameters_Request_"),
            None
        );
    }
}
