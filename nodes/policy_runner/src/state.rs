//! The robot state a policy observes, assembled from what a Digit driver publishes:
//! `sensor_msgs/JointState` (every joint, by name) and `nav_msgs/Odometry` (floating-base
//! pose in the odometry frame, twist in the base frame, as REP 105 and nav_msgs define).
//!
//! The result is a [`KinematicState`], from which THE observation
//! ([`robot_model::observe`]) is computed — the same function training used.

use msgs::nav_msgs::Odometry;
use msgs::sensor_msgs::JointState;
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use robot_model::{Joint, KinematicState, RobotModel};
use thiserror::Error;

/// Why no state can be given to the policy.
#[derive(Debug, Error, PartialEq)]
pub enum StateError {
    /// Nothing received yet on a topic.
    #[error("no {0} received yet")]
    Missing(&'static str),
    /// The newest message on a topic is too old.
    #[error("{topic} is {age_s:.3} s old (limit {limit_s:.3} s)")]
    Stale {
        /// Topic.
        topic: &'static str,
        /// Age (s).
        age_s: f64,
        /// Threshold (s).
        limit_s: f64,
    },
    /// A joint the model needs is not in the JointState message.
    #[error("joint_states lacks joints {0:?}")]
    MissingJoints(Vec<String>),
    /// The message is inconsistent (array lengths).
    #[error("malformed {topic}: {why}")]
    Malformed {
        /// Topic.
        topic: &'static str,
        /// What is wrong.
        why: String,
    },
    /// NaN or infinite values.
    #[error("non-finite values in {0}")]
    NonFinite(String),
    /// Values outside what the robot can physically be in.
    #[error("state out of range: {0}")]
    OutOfRange(String),
}

/// Plausibility limits on the incoming state (beyond them the runner refuses to act).
#[derive(Clone, Debug, PartialEq)]
pub struct StateLimits {
    /// Joints may exceed their URDF limits by this much (rad or m) before the state is
    /// declared out of range (encoders and springs overshoot slightly; default
    /// [`robot_model::JOINT_RANGE_TOLERANCE`]).
    pub joint_margin: f64,
    /// Largest believable joint speed (rad/s).
    pub max_joint_velocity: f64,
    /// Largest believable base speed (m/s) and angular speed (rad/s).
    pub max_base_velocity: f64,
    /// Base height range (m) in the odometry frame.
    pub base_height: (f64, f64),
}

impl Default for StateLimits {
    fn default() -> Self {
        Self {
            joint_margin: robot_model::JOINT_RANGE_TOLERANCE,
            max_joint_velocity: 60.0,
            max_base_velocity: 20.0,
            base_height: (-0.5, 3.0),
        }
    }
}

/// Keeps the newest JointState and Odometry and turns them into a [`KinematicState`].
pub struct StateAssembler {
    /// The model's movable joints, in state order.
    joints_of_model: Vec<Joint>,
    joints: Option<(JointState, f64)>,
    odom: Option<(Odometry, f64)>,
    /// Maximum age of either message (s).
    pub max_age_s: f64,
    /// Plausibility limits.
    pub state_limits: StateLimits,
}

impl StateAssembler {
    /// For `model`'s movable joints; messages older than `max_age_s` are stale.
    pub fn new(model: &RobotModel, max_age_s: f64) -> Self {
        let n = model.dof();
        let joints = &model.joints()[..n];
        Self {
            joints_of_model: joints.to_vec(),
            joints: None,
            odom: None,
            max_age_s,
            state_limits: StateLimits::default(),
        }
    }

    /// A JointState received at `now_s` (the caller's clock).
    pub fn joint_states(&mut self, msg: JointState, now_s: f64) {
        self.joints = Some((msg, now_s));
    }

    /// An Odometry received at `now_s`.
    pub fn odometry(&mut self, msg: Odometry, now_s: f64) {
        self.odom = Some((msg, now_s));
    }

    /// Age of the older of the two newest messages (∞ before both arrived).
    pub fn age_s(&self, now_s: f64) -> f64 {
        match (&self.joints, &self.odom) {
            (Some((_, a)), Some((_, b))) => now_s - a.min(*b),
            _ => f64::INFINITY,
        }
    }

    /// The state at `now_s`, or why there is none.
    pub fn state(&self, now_s: f64) -> Result<KinematicState, StateError> {
        let (js, t_js) = self
            .joints
            .as_ref()
            .ok_or(StateError::Missing("joint_states"))?;
        let (od, t_od) = self.odom.as_ref().ok_or(StateError::Missing("odom"))?;
        for (topic, t) in [("joint_states", *t_js), ("odom", *t_od)] {
            let age_s = now_s - t;
            if age_s > self.max_age_s {
                return Err(StateError::Stale {
                    topic,
                    age_s,
                    limit_s: self.max_age_s,
                });
            }
        }
        self.assemble(js, od)
    }

    fn assemble(&self, js: &JointState, od: &Odometry) -> Result<KinematicState, StateError> {
        if js.position.len() != js.name.len() {
            return Err(StateError::Malformed {
                topic: "joint_states",
                why: format!("{} names, {} positions", js.name.len(), js.position.len()),
            });
        }
        if !js.velocity.is_empty() && js.velocity.len() != js.name.len() {
            return Err(StateError::Malformed {
                topic: "joint_states",
                why: format!("{} names, {} velocities", js.name.len(), js.velocity.len()),
            });
        }
        let n = self.joints_of_model.len();
        let mut s = KinematicState::zero(n);
        let mut missing = Vec::new();
        for (k, name) in self.joints_of_model.iter().map(|j| &j.name).enumerate() {
            match js.name.iter().position(|x| x == name) {
                Some(i) => {
                    s.q[k] = js.position[i];
                    s.qd[k] = js.velocity.get(i).copied().unwrap_or(0.0);
                }
                None => missing.push(name.clone()),
            }
        }
        if !missing.is_empty() {
            return Err(StateError::MissingJoints(missing));
        }
        let bad: Vec<&str> = self
            .joints_of_model
            .iter()
            .enumerate()
            .filter(|(k, _)| !(s.q[*k].is_finite() && s.qd[*k].is_finite()))
            .map(|(_, j)| j.name.as_str())
            .collect();
        if !bad.is_empty() {
            return Err(StateError::NonFinite(format!("joint_states {bad:?}")));
        }
        Self::place_root(&mut s, od)?;
        self.check_ranges(&s)?;
        Ok(s)
    }

    /// The root pose and velocities of `s` from `od`.
    fn place_root(s: &mut KinematicState, od: &Odometry) -> Result<(), StateError> {
        let p = &od.pose.pose;
        let t = &od.twist.twist;
        let nums = [
            p.position.x,
            p.position.y,
            p.position.z,
            p.orientation.x,
            p.orientation.y,
            p.orientation.z,
            p.orientation.w,
            t.linear.x,
            t.linear.y,
            t.linear.z,
            t.angular.x,
            t.angular.y,
            t.angular.z,
        ];
        if nums.iter().any(|v| !v.is_finite()) {
            return Err(StateError::NonFinite("odom pose or twist".into()));
        }
        let q = Quaternion::new(
            p.orientation.w,
            p.orientation.x,
            p.orientation.y,
            p.orientation.z,
        );
        if (q.norm() - 1.0).abs() > 0.05 {
            return Err(StateError::OutOfRange(format!(
                "odom orientation is not a unit quaternion (norm {:.3})",
                q.norm()
            )));
        }
        let rotation = UnitQuaternion::from_quaternion(q);
        s.root_pose = Isometry3::from_parts(
            Translation3::new(p.position.x, p.position.y, p.position.z),
            rotation,
        );
        // nav_msgs/Odometry: the twist is in the child (base) frame.
        s.root_linear_velocity = rotation * Vector3::new(t.linear.x, t.linear.y, t.linear.z);
        s.root_angular_velocity = rotation * Vector3::new(t.angular.x, t.angular.y, t.angular.z);
        Ok(())
    }

    fn check_ranges(&self, s: &KinematicState) -> Result<(), StateError> {
        let l = &self.state_limits;
        let mut problems = Vec::new();
        for (k, j) in self.joints_of_model.iter().enumerate() {
            let (name, q) = (&j.name, s.q[k]);
            if j.overshoot(q) > l.joint_margin {
                let (lo, hi) = (j.lower, j.upper);
                problems.push(format!("{name} at {q:.3} outside [{lo:.3}, {hi:.3}]"));
            }
            if s.qd[k].abs() > l.max_joint_velocity {
                problems.push(format!("{name} moving at {:.1}/s", s.qd[k]));
            }
        }
        let z = s.root_pose.translation.vector.z;
        if z < l.base_height.0 || z > l.base_height.1 {
            problems.push(format!("base height {z:.3} m"));
        }
        if s.root_linear_velocity.norm() > l.max_base_velocity
            || s.root_angular_velocity.norm() > l.max_base_velocity
        {
            problems.push("base velocity".into());
        }
        if problems.is_empty() {
            Ok(())
        } else {
            Err(StateError::OutOfRange(problems.join("; ")))
        }
    }
}
