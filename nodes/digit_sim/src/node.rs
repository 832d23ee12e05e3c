//! The `digit_sim` ROS 2 node: the [`SimDriver`] behind topics (feature `node`).
//!
//! Subscribes `joint_targets` (trajectory_msgs/JointTrajectory); publishes `joint_states`,
//! `odom`, `imu`, `tf` at the rates of its parameters and the URDF on `robot_description`
//! (transient local). Topic names are relative, so `-r __ns:=/robot1` works.

use std::time::{Duration, Instant};

use msgs::nav_msgs::Odometry;
use msgs::rosgraph_msgs::Clock;
use msgs::sensor_msgs::{Imu, JointState};
use msgs::std_msgs;
use msgs::tf2_msgs::TFMessage;
use msgs::trajectory_msgs::JointTrajectory;
use robot_model::RobotModel;
use serde::{Deserialize, Serialize};
use wia_runtime::node::{Publisher, Subscription, drain};
use wia_runtime::shutdown::Shutdown;
use wia_runtime::{
    Node, RosArgs, RuntimeError,
    params::{InvalidParameter, Parameters, require_non_negative, require_positive},
    topics,
};

use crate::config::SimConfig;
use crate::driver::{DriverConfig, SimDriver};
use crate::env::SimShared;

/// Parameters of the `digit_sim` node (`--ros-args -p name:=value`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DigitSimParams {
    /// `joint_states` rate (Hz of simulated time).
    pub joint_state_rate_hz: f64,
    /// `odom` and `tf` rate (Hz).
    pub odom_rate_hz: f64,
    /// `imu` rate (Hz).
    pub imu_rate_hz: f64,
    /// Pace the simulation to the wall clock (false: as fast as possible).
    pub real_time: bool,
    /// Hold the current pose after this long without targets (s).
    pub hold_timeout_s: f64,
    /// Stop after this much simulated time (s); 0 runs until shut down.
    pub max_sim_seconds: f64,
    /// Odometry frame.
    pub odom_frame: String,
}

impl Default for DigitSimParams {
    fn default() -> Self {
        Self {
            joint_state_rate_hz: 50.0,
            odom_rate_hz: 50.0,
            imu_rate_hz: 50.0,
            real_time: true,
            hold_timeout_s: 0.5,
            max_sim_seconds: 0.0,
            odom_frame: "odom".into(),
        }
    }
}

impl Parameters for DigitSimParams {
    fn validate(&self) -> Result<(), InvalidParameter> {
        for (name, v) in [
            ("joint_state_rate_hz", self.joint_state_rate_hz),
            ("odom_rate_hz", self.odom_rate_hz),
            ("imu_rate_hz", self.imu_rate_hz),
        ] {
            require_positive(name, v)?;
        }
        require_non_negative("hold_timeout_s", self.hold_timeout_s)
    }
}

/// Errors of the node.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    /// The node runtime failed.
    #[error(transparent)]
    Runtime(#[from] RuntimeError),
    /// The simulation failed.
    #[error(transparent)]
    Sim(#[from] crate::error::SimError),
    /// Publishing failed.
    #[error("publishing {0}: {1}")]
    Publish(&'static str, String),
}

/// A periodic publication in simulated time.
struct Every {
    period: f64,
    next: f64,
}

impl Every {
    fn new(rate_hz: f64) -> Self {
        Self {
            period: 1.0 / rate_hz,
            next: 0.0,
        }
    }
    fn due(&mut self, t: f64) -> bool {
        if t + 1e-9 >= self.next {
            self.next +=
                self.period * ((t - self.next) / self.period).floor().max(0.0) + self.period;
            true
        } else {
            false
        }
    }
}

/// Rate of `/clock` in simulated time (a control period's resolution at 50 Hz is plenty).
const CLOCK_RATE_HZ: f64 = 250.0;

/// Runs the node until `shutdown` (or `max_sim_seconds`).
pub fn run(args: &RosArgs, shutdown: &Shutdown) -> Result<(), NodeError> {
    let (mut node, p): (Node, DigitSimParams) = Node::with_parameters("digit_sim", args)?;
    let model = RobotModel::digit();
    let urdf = model.urdf().to_string();
    let shared = SimShared::new(model, SimConfig::default())?;
    let mut driver = SimDriver::new(
        shared,
        DriverConfig {
            hold_timeout_s: p.hold_timeout_s,
            odom_frame: p.odom_frame.clone(),
        },
    )?;
    let targets = node.subscribe_to(&topics::JOINT_TARGETS)?;
    let mut outputs = Outputs::new(&mut node, &p, urdf)?;
    tracing::info!(node = node.fully_qualified_name(), "digit_sim running");
    let start = Instant::now();
    while !shutdown.is_requested() {
        apply_pending_targets(&targets, &mut driver);
        driver.step()?;
        let t = driver.time_s();
        outputs.publish_due(&driver, t)?;
        if p.max_sim_seconds > 0.0 && t >= p.max_sim_seconds {
            break;
        }
        if p.real_time {
            let ahead = Duration::from_secs_f64(t).saturating_sub(start.elapsed());
            if !ahead.is_zero() && !shutdown.sleep(ahead) {
                break;
            }
        }
    }
    Ok(())
}

/// Applies every pending target message, in order; a bad one is logged and skipped (an
/// unreadable sample is logged and skipped by [`drain`]).
fn apply_pending_targets(targets: &Subscription<JointTrajectory>, driver: &mut SimDriver) {
    for msg in drain(targets, topics::JOINT_TARGETS.name) {
        if let Err(e) = driver.apply_targets(&msg) {
            tracing::error!("rejected joint targets: {e}");
        }
    }
}

/// The node's publishers and when each is next due (simulated time).
struct Outputs {
    joint_states: Publisher<JointState>,
    odom: Publisher<Odometry>,
    imu: Publisher<Imu>,
    tf: Publisher<TFMessage>,
    clock: Publisher<Clock>,
    /// Kept alive: `robot_description` is transient local, so late subscribers get the URDF
    /// from this writer.
    _description: Publisher<std_msgs::String>,
    /// Stamp messages with simulated time (the node runs with use_sim_time).
    sim_stamps: bool,
    clock_every: Every,
    js_every: Every,
    odom_every: Every,
    imu_every: Every,
}

impl Outputs {
    /// Creates the publishers and publishes the URDF on `robot_description`.
    fn new(node: &mut Node, p: &DigitSimParams, urdf: String) -> Result<Self, NodeError> {
        // Reliable, as ros2_control's joint_state_broadcaster publishes: default-QoS (reliable)
        // subscribers such as rclpy's `create_subscription(JointState, 'joint_states', cb, 10)`
        // receive it, and best-effort readers match it too.
        let joint_states = node.publish_on(&topics::JOINT_STATES)?;
        let odom = node.publish_on(&topics::ODOM)?;
        let imu = node.publish_on(&topics::IMU)?;
        let tf = node.publish_on(&topics::TF)?;
        let description = node.publish_on(&topics::ROBOT_DESCRIPTION)?;
        // The simulator owns time: `/clock` carries the simulated time (as Gazebo publishes
        // it) for nodes run with use_sim_time; digit_sim's own stamps are simulated time with
        // use_sim_time and wall time without.
        let clock = node.publish_on(&topics::CLOCK)?;
        let sim_stamps = node.clock().is_simulated();
        description
            .publish(std_msgs::String { data: urdf })
            .map_err(|e| NodeError::Publish(topics::ROBOT_DESCRIPTION.name, format!("{e:?}")))?;
        Ok(Self {
            joint_states,
            odom,
            imu,
            tf,
            clock,
            _description: description,
            sim_stamps,
            clock_every: Every::new(CLOCK_RATE_HZ),
            js_every: Every::new(p.joint_state_rate_hz),
            odom_every: Every::new(p.odom_rate_hz),
            imu_every: Every::new(p.imu_rate_hz),
        })
    }

    /// Publishes what is due at simulated time `t`.
    fn publish_due(&mut self, driver: &SimDriver, t: f64) -> Result<(), NodeError> {
        let stamp = if self.sim_stamps {
            driver.stamp()
        } else {
            msgs::builtin_interfaces::Time::now()
        };
        let fail = |what: &'static str| move |e: String| NodeError::Publish(what, e);
        if self.clock_every.due(t) {
            self.clock
                .publish(Clock {
                    clock: driver.stamp(),
                })
                .map_err(|e| fail(topics::CLOCK.name)(format!("{e:?}")))?;
        }
        if self.js_every.due(t) {
            self.joint_states
                .publish(driver.joint_state(stamp))
                .map_err(|e| fail(topics::JOINT_STATES.name)(format!("{e:?}")))?;
        }
        if self.odom_every.due(t) {
            self.odom
                .publish(driver.odometry(stamp))
                .map_err(|e| fail(topics::ODOM.name)(format!("{e:?}")))?;
            self.tf
                .publish(driver.tf(stamp))
                .map_err(|e| fail(topics::TF.name)(format!("{e:?}")))?;
        }
        if self.imu_every.due(t) {
            self.imu
                .publish(driver.imu(stamp))
                .map_err(|e| fail(topics::IMU.name)(format!("{e:?}")))?;
        }
        Ok(())
    }
}
