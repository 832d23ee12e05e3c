//! `policy_runner`: a trained skill in closed loop on the topics a Digit driver consumes.
//!
//! - [`state`]: JointState + Odometry → the robot state (then THE observation);
//! - [`controller`]: skills, blending, hold on stale state, refusal on bad state;
//! - [`safety`]: joint limits and a per-period bound on every published target;
//! - [`local`]: policy and simulation in one process (`wia run`) and bag replay;
//! - [`export`]: the policy as safetensors + JSON with a recorded rollout, for other stacks;
//! - [`tf`]: `/tf` of every link and `/robot_description`, as robot_state_publisher has them;
//! - [`node`]: the ROS 2 node (feature `node`), on the topics of `wia_runtime::topics`.

pub mod controller;
pub mod error;
pub mod export;
pub mod local;
#[cfg(feature = "node")]
pub mod node;
pub mod safety;
pub mod state;
pub mod tf;

pub use controller::{Controller, ControllerConfig, Mode};
pub use error::{Result, RunnerError};
