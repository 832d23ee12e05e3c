//! The digit_sim node over DDS, inside a private network namespace (the runtime's harness):
//! a peer sees `/joint_states` and `/robot_description`, and its `/joint_targets` move the robot.

use std::time::{Duration, Instant};

use msgs::sensor_msgs::JointState;
use msgs::trajectory_msgs::{JointTrajectory, JointTrajectoryPoint};
use wia_runtime::shutdown::Shutdown;
use wia_runtime::{Node, RosArgs, qos, topics};

#[test]
fn node_publishes_states_and_follows_targets() {
    wia_runtime::netns::run_isolated("node_publishes_states_and_follows_targets", || {
        let shutdown = Shutdown::manual();
        let sim_shutdown = shutdown.clone();
        let sim = std::thread::spawn(move || {
            let (_, args) = RosArgs::split([
                "digit_sim".to_string(),
                "--ros-args".into(),
                "-p".into(),
                "max_sim_seconds:=30.0".into(),
            ])
            .unwrap();
            digit_sim::node::run(&args, &sim_shutdown)
        });
        let mut peer = Node::new("peer", &RosArgs::default()).unwrap();
        let states = peer
            .subscription::<JointState>(topics::JOINT_STATES.name, qos::sensor_data())
            .unwrap();
        let description = peer.subscribe_to(&topics::ROBOT_DESCRIPTION).unwrap();
        let targets = peer.publish_on(&topics::JOINT_TARGETS).unwrap();
        let deadline = Instant::now() + Duration::from_secs(20);
        let mut last: Option<JointState> = None;
        let mut urdf = None;
        let mut sent_at: Option<Instant> = None;
        let mut reached = false;
        while Instant::now() < deadline && !reached {
            while let Ok(Some((m, _))) = states.take() {
                last = Some(m);
            }
            if let Ok(Some((m, _))) = description.take() {
                urdf = Some(m.data);
            }
            if let Some(js) = &last {
                let k = js
                    .name
                    .iter()
                    .position(|n| n == "left_shoulder_pitch")
                    .expect("all joints published");
                if sent_at.is_none_or(|t| t.elapsed() > Duration::from_millis(200)) {
                    // Re-sent until matched: volatile QoS drops what precedes matching.
                    let msg = JointTrajectory {
                        joint_names: vec!["left_shoulder_pitch".into()],
                        points: vec![JointTrajectoryPoint {
                            positions: vec![0.5],
                            ..Default::default()
                        }],
                        ..Default::default()
                    };
                    targets.publish(msg).unwrap();
                    sent_at = Some(Instant::now());
                }
                reached = (js.position[k] - 0.5).abs() < 0.1 && urdf.is_some();
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        shutdown.request();
        sim.join().unwrap().unwrap();
        assert!(last.is_some(), "no joint_states received");
        assert!(
            urdf.as_deref().is_some_and(|u| u.contains("<robot")),
            "no robot_description"
        );
        assert!(
            reached,
            "left_shoulder_pitch did not reach the target: {:?}",
            last.map(|j| j.position)
        );
    });
}
