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
pub mod wia_msgs;

use serde::{Serialize, de::DeserializeOwned};

/// A ROS 2 message type with a Rust twin.
pub trait Message:
    Serialize + DeserializeOwned + Default + Clone + std::fmt::Debug + PartialEq + Send + Sync + 'static
{
    /// The ROS 2 type name, `package/msg/Type`.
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

/// A ROS 2 type name split into its parts: `package/msg/Type`.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct TypeName {
    /// The interface package, e.g. `std_msgs`.
    pub package: String,
    /// The type inside the package, e.g. `String`.
    pub name: String,
}

impl TypeName {
    /// Parses `pkg/msg/Type` or `pkg/Type` (the short form of `.msg` files and bag schemas).
    pub fn parse(s: &str) -> Result<TypeName, schema::SchemaError> {
        let parts: Vec<&str> = s.split('/').collect();
        let (package, name) = match parts.as_slice() {
            [p, "msg", n] => (*p, *n),
            [p, n] => (*p, *n),
            _ => return Err(schema::SchemaError::BadTypeName(s.to_string())),
        };
        if package.is_empty() || name.is_empty() {
            return Err(schema::SchemaError::BadTypeName(s.to_string()));
        }
        Ok(TypeName {
            package: package.to_string(),
            name: name.to_string(),
        })
    }

    /// Parses the DDS type name that ROS 2 uses on the wire: `pkg::msg::dds_::Type_`.
    pub fn from_dds(dds: &str) -> Option<TypeName> {
        let parts: Vec<&str> = dds.split("::").collect();
        match parts.as_slice() {
            [p, "msg", "dds_", n] => Some(TypeName {
                package: p.to_string(),
                name: n.strip_suffix('_').unwrap_or(n).to_string(),
            }),
            _ => None,
        }
    }

    /// The DDS type name of this ROS 2 type.
    pub fn dds(&self) -> String {
        format!("{}::msg::dds_::{}_", self.package, self.name)
    }
}

impl std::fmt::Display for TypeName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/msg/{}", self.package, self.name)
    }
}
