//! The reference motion as ROS messages: `/reference_trajectory`
//! (trajectory_msgs/JointTrajectory: every joint's position and velocity per frame) and the
//! base motion as trajectory_msgs/MultiDOFJointTrajectory with one joint, `base` (pose in
//! the world frame, twist in world axes).

use msgs::builtin_interfaces::{Duration, Time};
use msgs::geometry_msgs::{Quaternion, Transform, Twist, Vector3};
use msgs::std_msgs::Header;
use msgs::trajectory_msgs::{
    JointTrajectory, JointTrajectoryPoint, MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint,
};
use robot_model::reference::{ReferenceFrame, ReferenceMotion};

/// The joint name of the base in [`base_trajectory`].
pub const BASE_JOINT: &str = "base";

fn time_of(reference: &ReferenceMotion, i: usize) -> Duration {
    Duration::from_secs_f64(i as f64 / reference.fps)
}

fn vec3(v: [f64; 3]) -> Vector3 {
    Vector3 {
        x: v[0],
        y: v[1],
        z: v[2],
    }
}

/// The joints of a reference motion as a JointTrajectory (names in the file's order,
/// `time_from_start` = frame / fps).
pub fn joint_trajectory(reference: &ReferenceMotion, stamp: Time) -> JointTrajectory {
    JointTrajectory {
        header: Header {
            stamp,
            frame_id: String::new(),
        },
        joint_names: reference.joint_names.clone(),
        points: reference
            .frames
            .iter()
            .enumerate()
            .map(|(i, f)| JointTrajectoryPoint {
                positions: f.q.clone(),
                velocities: f.qd.clone(),
                accelerations: Vec::new(),
                effort: Vec::new(),
                time_from_start: time_of(reference, i),
            })
            .collect(),
    }
}

/// The base motion as a MultiDOFJointTrajectory with the single joint `base`, poses in
/// `frame_id` (the world).
pub fn base_trajectory(
    reference: &ReferenceMotion,
    stamp: Time,
    frame_id: &str,
) -> MultiDOFJointTrajectory {
    let point = |i: usize, f: &ReferenceFrame| {
        let [x, y, z, w] = f.root_orientation;
        MultiDOFJointTrajectoryPoint {
            transforms: vec![Transform {
                translation: vec3(f.root_position),
                rotation: Quaternion { x, y, z, w },
            }],
            velocities: vec![Twist {
                linear: vec3(f.root_linear_velocity),
                angular: vec3(f.root_angular_velocity),
            }],
            accelerations: Vec::new(),
            time_from_start: time_of(reference, i),
        }
    };
    MultiDOFJointTrajectory {
        header: Header {
            stamp,
            frame_id: frame_id.to_string(),
        },
        joint_names: vec![BASE_JOINT.to_string()],
        points: reference
            .frames
            .iter()
            .enumerate()
            .map(|(i, f)| point(i, f))
            .collect(),
    }
}
