//! The simulated driver without transport: target validation, motion, hold on silence.

use digit_sim::driver::{DriverConfig, SimDriver, TargetError};
use digit_sim::{SimConfig, SimShared};
use msgs::trajectory_msgs::{JointTrajectory, JointTrajectoryPoint};
use robot_model::RobotModel;

fn driver() -> SimDriver {
    let shared = SimShared::new(RobotModel::digit(), SimConfig::default()).unwrap();
    SimDriver::new(
        shared,
        DriverConfig {
            hold_timeout_s: 0.3,
            ..Default::default()
        },
    )
    .unwrap()
}

fn traj(names: &[&str], positions: &[f64]) -> JointTrajectory {
    JointTrajectory {
        joint_names: names.iter().map(|s| s.to_string()).collect(),
        points: vec![JointTrajectoryPoint {
            positions: positions.to_vec(),
            ..Default::default()
        }],
        ..Default::default()
    }
}

#[test]
fn bad_targets_are_rejected_by_name_and_the_robot_keeps_going() {
    let mut d = driver();
    let before = d.targets().to_vec();
    let e = d
        .apply_targets(&traj(&["left_elbow", "left_wing"], &[0.1, 0.2]))
        .unwrap_err();
    assert_eq!(e, TargetError::UnknownJoints(vec!["left_wing".into()]));
    let e = d
        .apply_targets(&traj(&["left_tarsus"], &[0.1]))
        .unwrap_err();
    assert_eq!(
        e,
        TargetError::UnknownJoints(vec!["left_tarsus".into()]),
        "passive joints are not targets"
    );
    let e = d
        .apply_targets(&traj(&["left_elbow", "right_elbow"], &[f64::NAN, 0.0]))
        .unwrap_err();
    assert_eq!(e, TargetError::NonFinite(vec!["left_elbow".into()]));
    assert!(matches!(
        d.apply_targets(&JointTrajectory::default()),
        Err(TargetError::Malformed(_))
    ));
    assert_eq!(d.targets(), &before[..]);
    for _ in 0..10 {
        d.step().unwrap();
    }
    assert!(d.env().state().q.iter().all(|v| v.is_finite()));
}

#[test]
fn targets_move_the_joint_and_silence_holds_the_pose() {
    let mut d = driver();
    let j = d
        .env()
        .shared()
        .model
        .joint_index("left_shoulder_pitch")
        .unwrap();
    let start = d.env().state().q[j];
    d.apply_targets(&traj(&["left_shoulder_pitch"], &[start - 0.6]))
        .unwrap();
    for _ in 0..10 {
        d.step().unwrap();
        assert!(!d.is_holding());
    }
    let moved = d.env().state().q[j];
    assert!(
        (moved - (start - 0.6)).abs() < 0.1,
        "shoulder at {moved}, target {}",
        start - 0.6
    );
    let js = d.joint_state(d.stamp());
    assert_eq!(js.name.len(), d.env().shared().model.dof());
    assert_eq!(js.position[j], moved);
    for _ in 0..10 {
        d.step().unwrap();
    }
    assert!(d.is_holding(), "no targets for 0.4 s > hold timeout 0.3 s");
    for _ in 0..100 {
        d.step().unwrap();
    }
    let odom = d.odometry(d.stamp());
    assert!((odom.pose.pose.position.z - d.env().pelvis_height()).abs() < 1e-12);
    let imu = d.imu(d.stamp());
    // Standing still: the IMU feels about +g along the base z axis.
    assert!(
        (imu.linear_acceleration.z - 9.81).abs() < 2.0,
        "{:?}",
        imu.linear_acceleration
    );
    assert_eq!(d.tf(d.stamp()).transforms.len(), 1);
}
