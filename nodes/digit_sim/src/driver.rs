//! The simulated Digit driver behind the `digit_sim` node, without any transport: joint
//! targets in (`trajectory_msgs/JointTrajectory`), `sensor_msgs/JointState`,
//! `nav_msgs/Odometry`, `sensor_msgs/Imu` and `/tf` out, and the hold-on-silence rule.

use std::sync::Arc;

use msgs::builtin_interfaces::Time;
use msgs::geometry_msgs::{
    Point, Pose, PoseWithCovariance, Quaternion, Transform, TransformStamped, Twist,
    TwistWithCovariance, Vector3 as MsgVector3,
};
use msgs::nav_msgs::Odometry;
use msgs::sensor_msgs::{Imu, JointState};
use msgs::std_msgs::Header;
use msgs::tf2_msgs::TFMessage;
use msgs::trajectory_msgs::JointTrajectory;
use nalgebra::{UnitQuaternion, Vector3};
use thiserror::Error;

use crate::env::{DigitEnv, SimShared};
use crate::error::SimError;

/// Why a joint-target message was rejected (the simulation keeps its previous targets).
#[derive(Debug, Error, PartialEq)]
pub enum TargetError {
    /// Names that are not motors of the robot.
    #[error("unknown or unactuated joint names: {0:?}")]
    UnknownJoints(Vec<String>),
    /// Joints whose target is not a finite number.
    #[error("non-finite targets for joints: {0:?}")]
    NonFinite(Vec<String>),
    /// The message has no point, or its positions do not match its names.
    #[error("malformed trajectory: {0}")]
    Malformed(String),
}

/// Driver settings.
#[derive(Clone, Debug)]
pub struct DriverConfig {
    /// With no targets for this long (s of simulated time), hold the current pose.
    pub hold_timeout_s: f64,
    /// Frame of odometry and of the `/tf` parent.
    pub odom_frame: String,
}

impl Default for DriverConfig {
    fn default() -> Self {
        Self {
            hold_timeout_s: 0.5,
            odom_frame: "odom".into(),
        }
    }
}

/// One simulated robot driven like the real one.
pub struct SimDriver {
    env: DigitEnv,
    config: DriverConfig,
    targets: Vec<f64>,
    since_targets_s: f64,
    holding: bool,
    time_s: f64,
    prev_linear_velocity: Vector3<f64>,
    linear_acceleration: Vector3<f64>,
    resets: u64,
}

impl SimDriver {
    /// Starts the robot in its standing pose, holding it.
    pub fn new(shared: Arc<SimShared>, config: DriverConfig) -> Result<Self, SimError> {
        let env = DigitEnv::new(shared.clone(), 0)?;
        let targets = shared.motor_positions(&shared.standing);
        Ok(Self {
            env,
            config,
            targets,
            since_targets_s: 0.0,
            holding: false,
            time_s: 0.0,
            prev_linear_velocity: Vector3::zeros(),
            linear_acceleration: Vector3::zeros(),
            resets: 0,
        })
    }

    /// Puts the robot in `state` (e.g. a reference motion's first frame) with the motors
    /// targeting where they are.
    pub fn reset_to(&mut self, state: &robot_model::KinematicState) -> Result<(), SimError> {
        self.env.reset_to(state)?;
        self.targets = self.env.shared().motor_positions(self.env.state());
        self.prev_linear_velocity = self.env.state().root_linear_velocity;
        self.since_targets_s = 0.0;
        self.holding = false;
        Ok(())
    }

    /// How often the robot fell (or the simulation blew up) and was reset to standing.
    pub fn resets(&self) -> u64 {
        self.resets
    }

    /// The simulated environment.
    pub fn env(&self) -> &DigitEnv {
        &self.env
    }

    /// Simulated time since start (s).
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// Whether the driver is holding its pose because no targets came in time.
    pub fn is_holding(&self) -> bool {
        self.holding
    }

    /// The motor targets in use (motor order).
    pub fn targets(&self) -> &[f64] {
        &self.targets
    }

    /// Applies a joint-target message: position targets by joint name (first point). Only
    /// the named motors change. Unknown names and NaN targets reject the whole message.
    pub fn apply_targets(&mut self, msg: &JointTrajectory) -> Result<(), TargetError> {
        let point = msg
            .points
            .first()
            .ok_or_else(|| TargetError::Malformed("no trajectory point".into()))?;
        if point.positions.len() != msg.joint_names.len() {
            return Err(TargetError::Malformed(format!(
                "{} joint names but {} positions",
                msg.joint_names.len(),
                point.positions.len()
            )));
        }
        let motors = &self.env.shared().mechanism.motor_names;
        let unknown: Vec<String> = msg
            .joint_names
            .iter()
            .filter(|n| !motors.contains(n))
            .cloned()
            .collect();
        if !unknown.is_empty() {
            return Err(TargetError::UnknownJoints(unknown));
        }
        let bad: Vec<String> = msg
            .joint_names
            .iter()
            .zip(&point.positions)
            .filter(|(_, p)| !p.is_finite())
            .map(|(n, _)| n.clone())
            .collect();
        if !bad.is_empty() {
            return Err(TargetError::NonFinite(bad));
        }
        // Target velocities (the PD feed-forward) when the point carries one per name;
        // otherwise zero (hold with damping).
        let with_velocities = point.velocities.len() == msg.joint_names.len()
            && point.velocities.iter().all(|v| v.is_finite());
        let mut velocities = vec![0.0; motors.len()];
        for (k, (n, &p)) in msg.joint_names.iter().zip(&point.positions).enumerate() {
            if let Some(m) = motors.iter().position(|x| x == n) {
                self.targets[m] = p;
                if with_velocities {
                    velocities[m] = point.velocities[k];
                }
            }
        }
        self.env
            .set_target_velocities(&velocities)
            .map_err(|e| TargetError::Malformed(e.to_string()))?;
        self.since_targets_s = 0.0;
        self.holding = false;
        Ok(())
    }

    /// One control step of the simulation; a fall or blow-up resets to the standing pose.
    pub fn step(&mut self) -> Result<(), SimError> {
        let cfg = &self.env.shared().config;
        let control_dt = cfg.dt * cfg.control_decimation as f64;
        if !self.holding && self.since_targets_s >= self.config.hold_timeout_s {
            // Silence: hold where the motors are now (the PD damping stops the motion).
            self.holding = true;
            self.targets = self.env.shared().motor_positions(self.env.state());
            let zeros = vec![0.0; self.targets.len()];
            self.env.set_target_velocities(&zeros)?;
        }
        let out = self.env.step(&self.targets.clone())?;
        if out.fell || out.blew_up {
            tracing::warn!(
                fell = out.fell,
                blew_up = out.blew_up,
                "simulated robot reset to standing"
            );
            self.env.reset()?;
            self.targets = self.env.targets().to_vec();
            self.resets += 1;
        }
        let v = self.env.state().root_linear_velocity;
        self.linear_acceleration = (v - self.prev_linear_velocity) / control_dt;
        self.prev_linear_velocity = v;
        self.time_s += control_dt;
        self.since_targets_s += control_dt;
        Ok(())
    }

    /// The message stamp of the current simulated time.
    pub fn stamp(&self) -> Time {
        Time::from_nanos((self.time_s * 1e9).round() as u64)
    }

    /// All movable joints: positions, velocities, and efforts (the PD torque estimate for
    /// motors, 0 for passive joints).
    pub fn joint_state(&self, stamp: Time) -> JointState {
        let sh = self.env.shared();
        let s = self.env.state();
        let n = sh.model.dof();
        let mut effort = vec![0.0; n];
        let mut tau = vec![0.0; sh.motors.len()];
        sh.motors.torques(&self.targets, &s.q, &s.qd, &mut tau);
        for (m, &slot) in sh.motors.state_index.iter().enumerate() {
            effort[slot] = tau[m];
        }
        JointState {
            header: Header {
                stamp,
                frame_id: String::new(),
            },
            name: sh.model.joints()[..n]
                .iter()
                .map(|j| j.name.clone())
                .collect(),
            position: s.q.clone(),
            velocity: s.qd.clone(),
            effort,
        }
    }

    fn root_name(&self) -> String {
        self.env.shared().model.root().name.clone()
    }

    /// Odometry of the floating base: pose in the odometry frame, twist in the base frame.
    pub fn odometry(&self, stamp: Time) -> Odometry {
        let s = self.env.state();
        let r = s.root_pose.rotation;
        Odometry {
            header: Header {
                stamp,
                frame_id: self.config.odom_frame.clone(),
            },
            child_frame_id: self.root_name(),
            pose: PoseWithCovariance {
                pose: pose(&s.root_pose),
                covariance: [0.0; 36],
            },
            twist: TwistWithCovariance {
                twist: Twist {
                    linear: vec3(&(r.inverse() * s.root_linear_velocity)),
                    angular: vec3(&(r.inverse() * s.root_angular_velocity)),
                },
                covariance: [0.0; 36],
            },
        }
    }

    /// An IMU at the base: orientation against the gravity the robot feels (an attitude
    /// estimate's level; the ground's when gravity is not randomised), angular velocity and
    /// specific force in the base frame.
    pub fn imu(&self, stamp: Time) -> Imu {
        let s = self.env.state();
        let r = s.root_pose.rotation;
        let level = self.env.gravity_level();
        let g = self.env.episode_physics().gravity;
        let specific_force = self.linear_acceleration - Vector3::new(g[0], g[1], g[2]);
        Imu {
            header: Header {
                stamp,
                frame_id: self.root_name(),
            },
            orientation: quat(&(level * r)),
            orientation_covariance: [0.0; 9],
            angular_velocity: vec3(&(r.inverse() * s.root_angular_velocity)),
            angular_velocity_covariance: [0.0; 9],
            linear_acceleration: vec3(&(r.inverse() * specific_force)),
            linear_acceleration_covariance: [0.0; 9],
        }
    }

    /// `/tf`: the odometry frame to the base (joint frames follow from `/joint_states` and
    /// the URDF, as robot_state_publisher does).
    pub fn tf(&self, stamp: Time) -> TFMessage {
        let p = self.env.state().root_pose;
        TFMessage {
            transforms: vec![TransformStamped {
                header: Header {
                    stamp,
                    frame_id: self.config.odom_frame.clone(),
                },
                child_frame_id: self.root_name(),
                transform: Transform {
                    translation: vec3(&p.translation.vector),
                    rotation: quat(&p.rotation),
                },
            }],
        }
    }
}

fn vec3(v: &Vector3<f64>) -> MsgVector3 {
    MsgVector3 {
        x: v.x,
        y: v.y,
        z: v.z,
    }
}

fn quat(q: &UnitQuaternion<f64>) -> Quaternion {
    Quaternion {
        x: q.i,
        y: q.j,
        z: q.k,
        w: q.w,
    }
}

fn pose(p: &nalgebra::Isometry3<f64>) -> Pose {
    let t = p.translation.vector;
    Pose {
        position: Point {
            x: t.x,
            y: t.y,
            z: t.z,
        },
        orientation: quat(&p.rotation),
    }
}
