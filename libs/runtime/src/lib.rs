//! The node runtime of Words into Action, a thin layer over ros2-client / RustDDS:
//!
//! - [`ros_args`]: the ROS 2 command-line conventions (`--ros-args -p name:=value
//!   --params-file FILE -r __ns:=/ns -r __node:=name -r from:=to`);
//! - [`params`]: typed node parameters with defaults, files, overrides and validation;
//! - [`node`]: a node (name, namespace, `ROS_DOMAIN_ID`, topics, remapping, spinner);
//! - [`action`]: ROS 2 action servers the node's loop polls;
//! - [`clock`]: wall or simulated time (`use_sim_time`, `/clock`) for message stamps;
//! - [`logging`]: tracing to stderr at the `--log-level` asked for, and to `/rosout`;
//! - [`qos`]: the QoS presets the project uses;
//! - [`shutdown`]: clean shutdown on SIGINT/SIGTERM;
//! - [`raw`]: type-agnostic readers and writers of serialized messages (for tools);
//! - [`topic`]: `wia topic list/echo/pub/hz`;
//! - [`topics`]: the project's topics (name, type, QoS) in one table;
//! - [`bag`]: MCAP bags exactly as rosbag2 writes them;
//! - [`netns`]: the hermetic network-namespace harness for everything that opens DDS;
//! - [`worker`]: a node's background worker with a bounded job queue.

pub mod action;
pub mod bag;
pub mod clock;
pub mod logging;
pub mod names;
pub mod netns;
pub mod network;
pub mod node;
pub mod node_main;
pub mod params;
pub mod qos;
pub mod raw;
pub mod ros_args;
pub mod shutdown;
pub mod topic;
pub mod topics;
pub mod worker;

pub use node::{Node, RuntimeError};
pub use node_main::node_main;
pub use ros_args::RosArgs;

/// Re-exported so nodes can wait on several subscriptions without another dependency.
pub use rustdds::mio1 as mio;
