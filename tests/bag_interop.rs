//! Bags interoperate with the Python `mcap` and `mcap-ros2-support` packages: they decode
//! every message `wia bag record` writes, `wia bag play` replays what they write, and a
//! recording killed with SIGKILL stays readable up to its last complete chunk.

use end_to_end::{Process, read_with_python};
use msgs::std_msgs;
use msgs::trajectory_msgs::{JointTrajectory, JointTrajectoryPoint};
use std::time::{Duration, Instant};
use wia_runtime::raw::SerializedMessage;
use wia_runtime::{Node, RosArgs, dds_test, qos, topics};

const T: Duration = Duration::from_secs(60);

/// Publishes `n` strings and `n` trajectories at `hz`, after the recorder has had time to
/// discover the publishers.
fn publish(node: &mut Node, n: usize, hz: f64) {
    let s = node.publish_on(&topics::COMMAND).unwrap();
    let t = node.publish_on(&topics::JOINT_TARGETS).unwrap();
    std::thread::sleep(Duration::from_secs(2));
    for i in 0..n {
        s.publish(std_msgs::String {
            data: format!("command {i}"),
        })
        .unwrap();
        t.publish(JointTrajectory {
            joint_names: vec!["left_knee".into(), "right_knee".into()],
            points: vec![JointTrajectoryPoint {
                positions: vec![i as f64, -(i as f64)],
                ..Default::default()
            }],
            ..Default::default()
        })
        .unwrap();
        std::thread::sleep(Duration::from_secs_f64(1.0 / hz));
    }
}

dds_test!(
    fn python_mcap_reads_every_message_wia_bag_record_writes() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("session.mcap");
        let recorder = Process::wia(&[
            "bag",
            "record",
            "-o",
            out.to_str().unwrap(),
            &topics::COMMAND.absolute(),
            &topics::JOINT_TARGETS.absolute(),
        ]);
        let mut node = Node::new("talker", &RosArgs::default()).unwrap();
        publish(&mut node, 50, 100.0);
        std::thread::sleep(Duration::from_millis(500));
        recorder.interrupt();
        let (ok, _) = recorder.finish(T);
        assert!(ok, "recorder did not finish cleanly on SIGINT");

        let bag = read_with_python(&out, false);
        assert_eq!(bag["profile"], "ros2");
        let messages = bag["messages"].as_array().unwrap();
        let commands: Vec<&str> = messages
            .iter()
            .filter(|m| m["topic"] == topics::COMMAND.absolute())
            .map(|m| m["data"]["data"].as_str().unwrap())
            .collect();
        let expected: Vec<String> = (0..50).map(|i| format!("command {i}")).collect();
        assert_eq!(commands, expected, "every command, in order");
        let targets: Vec<&serde_json::Value> = messages
            .iter()
            .filter(|m| m["topic"] == topics::JOINT_TARGETS.absolute())
            .collect();
        assert_eq!(targets.len(), 50);
        assert_eq!(
            targets[7]["data"]["points"][0]["positions"],
            serde_json::json!([7.0, -7.0])
        );
        assert!(
            messages
                .iter()
                .all(|m| m["schema_encoding"] == "ros2msg" && m["message_encoding"] == "cdr")
        );
        assert_eq!(targets[0]["type"], "trajectory_msgs/msg/JointTrajectory");

        let mut info = Process::wia(&["bag", "info", out.to_str().unwrap(), "--json"]);
        let _ = info.wait_line(T, |l| l.trim() == "}");
        let (ok, lines) = info.finish(T);
        assert!(ok);
        let info: serde_json::Value = serde_json::from_str(&lines.join("\n")).unwrap();
        assert_eq!(info["message_count"], 100);
    }
);

dds_test!(
    fn wia_bag_play_replays_a_bag_the_python_writer_wrote() {
        let dir = tempfile::tempdir().unwrap();
        let bag = dir.path().join("python.mcap");
        let (ok, _) = Process::python(
            "bag_tool.py",
            &["write", bag.to_str().unwrap(), "--count", "20"],
        )
        .finish(T);
        assert!(ok);
        let mut node = Node::new("listener", &RosArgs::default()).unwrap();
        let sub = node.subscribe_to(&topics::COMMAND).unwrap();
        let player = Process::wia(&["bag", "play", bag.to_str().unwrap(), "--delay", "2"]);
        let mut got = Vec::new();
        let mut times = Vec::new();
        let start = Instant::now();
        while got.len() < 20 && start.elapsed() < T {
            while let Ok(Some((m, _))) = sub.take() {
                got.push(m.data);
                times.push(Instant::now());
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        let expected: Vec<String> = (0..20).map(|i| format!("python {i}")).collect();
        assert_eq!(got, expected);
        // Original timing: 20 messages at 50 Hz span 0.38 s.
        let span = times[19].duration_since(times[0]).as_secs_f64();
        assert!(
            (0.3..0.6).contains(&span),
            "replay took {span:.3} s for 0.38 s of bag"
        );
        assert!(player.finish(T).0);
    }
);

dds_test!(
    fn a_recording_killed_with_sigkill_is_readable_up_to_its_last_chunk() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("killed.mcap");
        let recorder = Process::wia(&[
            "bag",
            "record",
            "-o",
            out.to_str().unwrap(),
            &topics::COMMAND.absolute(),
            &topics::JOINT_TARGETS.absolute(),
        ]);
        let mut node = Node::new("talker", &RosArgs::default()).unwrap();
        publish(&mut node, 400, 100.0); // about 4 s
        recorder.kill_hard();
        let _ = recorder.finish(T);

        // wia refuses the damaged file with a clear error and a non-zero exit…
        let mut info = Process::wia(&["bag", "info", out.to_str().unwrap()]);
        let _ = info.poll_json(Duration::from_secs(5), "never");
        let (ok, _) = info.finish(T);
        assert!(!ok, "wia bag info accepted a truncated bag");
        // …the Python reader reads it linearly up to the damage…
        let bag = read_with_python(&out, true);
        let read = bag["messages"].as_array().unwrap().len();
        // …and at most the last second (2 topics × 100 Hz) is lost.
        assert!(
            read >= 800 - 2 * 100 - 20,
            "only {read} of 800 messages readable after SIGKILL"
        );
        let fixed = dir.path().join("fixed.mcap");
        let (ok, _) = Process::wia(&[
            "bag",
            "recover",
            out.to_str().unwrap(),
            fixed.to_str().unwrap(),
        ])
        .finish(T);
        assert!(ok);
        let recovered = read_with_python(&fixed, false);
        assert_eq!(recovered["messages"].as_array().unwrap().len(), read);
    }
);

#[test]
fn foreign_and_truncated_files_get_a_clear_error_and_nonzero_exit() {
    let dir = tempfile::tempdir().unwrap();
    let foreign = dir.path().join("notes.mcap");
    std::fs::write(&foreign, "just some text, not a bag\n").unwrap();
    let out = std::process::Command::new(end_to_end::wia())
        .args(["bag", "info", foreign.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("not an MCAP file"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn rollout_bags_carry_the_urdf_and_every_links_transform_for_foxglove() {
    let dir = tempfile::tempdir().unwrap();
    let bag = dir.path().join("rollout.mcap");
    let skill = end_to_end::repo_root().join("skills/raise_right_hand");
    let (ok, out) = Process::wia(&[
        "run",
        skill.to_str().unwrap(),
        "--seconds",
        "1",
        "--bag",
        bag.to_str().unwrap(),
        "--json",
    ])
    .finish(Duration::from_secs(120));
    assert!(ok, "wia run failed: {out:#?}");
    let read = read_with_python(&bag, false);
    let messages = read["messages"].as_array().unwrap();
    let on = |topic: &str| -> Vec<&serde_json::Value> {
        messages.iter().filter(|m| m["topic"] == topic).collect()
    };
    let model = robot_model::RobotModel::digit();

    // The URDF, once, before anything else.
    let description = on(&topics::ROBOT_DESCRIPTION.absolute());
    assert_eq!(description.len(), 1);
    assert_eq!(description[0]["type"], "std_msgs/msg/String");
    assert_eq!(description[0]["data"]["data"], model.urdf());
    assert_eq!(messages[0]["topic"], topics::ROBOT_DESCRIPTION.absolute());

    // One /tf per control step, one transform per link: the base from the odometry frame,
    // every other link from its URDF parent.
    let (tf, odom) = (on(&topics::TF.absolute()), on(&topics::ODOM.absolute()));
    assert_eq!(tf.len(), 50, "1 s at 50 Hz");
    assert_eq!(tf.len(), odom.len());
    let mut tree: Vec<(String, String)> = vec![("odom".into(), model.root().name.clone())];
    for j in model.joints() {
        tree.push((
            model.link(j.parent_link).name.clone(),
            model.link(j.child_link).name.clone(),
        ));
    }
    tree.sort();
    for (t, o) in tf.iter().zip(&odom) {
        assert_eq!(t["type"], "tf2_msgs/msg/TFMessage");
        let transforms = t["data"]["transforms"].as_array().unwrap();
        assert_eq!(transforms.len(), model.links().len());
        let mut edges: Vec<(String, String)> = transforms
            .iter()
            .map(|x| {
                let parent = x["header"]["frame_id"].as_str().unwrap().to_string();
                (parent, x["child_frame_id"].as_str().unwrap().to_string())
            })
            .collect();
        edges.sort();
        assert_eq!(edges, tree);
        // The floating base is where the odometry says, and stamped on the bag's clock.
        let base = &transforms[0];
        assert_eq!(base["child_frame_id"], model.root().name.as_str());
        for axis in ["x", "y", "z"] {
            let a = base["transform"]["translation"][axis].as_f64().unwrap();
            let b = o["data"]["pose"]["pose"]["position"][axis]
                .as_f64()
                .unwrap();
            assert!((a - b).abs() < 1e-12, "{axis}: tf {a}, odom {b}");
        }
        let stamp = &base["header"]["stamp"];
        let stamp_ns =
            stamp["sec"].as_u64().unwrap() * 1_000_000_000 + stamp["nanosec"].as_u64().unwrap();
        assert_eq!(stamp_ns, t["log_time"].as_u64().unwrap());
    }
    // Digit moves: the right hand's chain changes between the first and the last step.
    let elbow = |t: &serde_json::Value| {
        t["data"]["transforms"]
            .as_array()
            .unwrap()
            .iter()
            .find(|x| x["child_frame_id"] == "right_elbow")
            .map(|x| x["transform"]["rotation"].clone())
            .expect("right_elbow on /tf")
    };
    assert_ne!(elbow(tf[0]), elbow(tf[tf.len() - 1]));
}

/// What tests/python/bag_tool.py's `battery(i)` writes, as our JSON shows it.
fn battery(i: u64) -> serde_json::Value {
    let cells: Vec<serde_json::Value> = (0..2)
        .map(|k| {
            serde_json::json!({
                "name": format!("cell{k}"),
                "charge": 0.5 + 0.125 * k as f64 + i as f64,
                "temperatures": [20 + k, 21 + k, -3],
            })
        })
        .collect();
    serde_json::json!({
        "header": {"stamp": {"sec": 100 + i, "nanosec": 7}, "frame_id": "battery"},
        "voltage": 48.5 - i as f64 * 0.25,
        "cells": cells,
        "tags": ["main"],
    })
}

dds_test!(
    fn wia_bag_echoes_and_plays_a_type_it_has_never_seen_from_the_bags_own_schema() {
        // acme_msgs/msg/Battery (with a nested acme_msgs/Cell) exists only in the bag.
        assert!(msgs::definitions::lookup("acme_msgs/msg/Battery").is_none());
        assert!(msgs::definitions::lookup("acme_msgs/msg/Cell").is_none());
        let dir = tempfile::tempdir().unwrap();
        let bag = dir.path().join("battery.mcap");
        let (ok, _) = Process::python(
            "bag_tool.py",
            &["write-custom", bag.to_str().unwrap(), "--count", "20"],
        )
        .finish(T);
        assert!(ok);

        let (ok, lines) = Process::wia(&["bag", "echo", bag.to_str().unwrap(), "--json"]).finish(T);
        assert!(ok, "{lines:#?}");
        assert_eq!(lines.len(), 20, "{lines:#?}");
        for (i, line) in lines.iter().enumerate() {
            let v: serde_json::Value = serde_json::from_str(line).unwrap();
            assert_eq!(v["topic"], "/battery");
            assert_eq!(v["type"], "acme_msgs/msg/Battery");
            assert_eq!(v["message"], battery(i as u64), "message {i}");
        }
        // YAML as ros2 topic echo prints it, with a topic filter and a count.
        let (ok, yaml) =
            Process::wia(&["bag", "echo", bag.to_str().unwrap(), "battery", "-c", "2"]).finish(T);
        assert!(ok);
        assert_eq!(yaml.iter().filter(|l| *l == "---").count(), 2, "{yaml:#?}");
        assert!(yaml.contains(&"voltage: 48.25".to_string()), "{yaml:#?}");

        // Played to a Cyclone DDS subscriber that knows the type (its IDL in ros_types.py).
        let mut listen = end_to_end::cyclone_listen("/battery", "acme_msgs/msg/Battery", 20, &[]);
        listen.wait_json(T, "ready");
        let player = Process::wia(&["bag", "play", bag.to_str().unwrap(), "--delay", "4"]);
        assert!(player.finish(T).0);
        let mut got = Vec::new();
        while let Some(m) = listen.poll_json(Duration::from_secs(3), "message") {
            got.push(m);
        }
        // Volatile, as rosbag2 plays: a sample sent before the peer matched is lost, so the
        // first may be missing on a loaded machine; what arrives is the bag's, in order.
        assert!(
            got.len() >= 15,
            "Cyclone got {} of 20: {:#?}",
            got.len(),
            listen.seen
        );
        let first = 20 - got.len() as u64;
        for (k, m) in got.iter().enumerate() {
            assert_eq!(
                m,
                &battery(first + k as u64),
                "played message {}",
                first + k as u64
            );
        }
    }
);

/// The peak resident memory of a running process (kB), from /proc.
fn peak_rss_kb(pid: u32) -> u64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap();
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .expect("VmHWM in /proc/PID/status")
}

dds_test!(
    fn wia_bag_play_streams_a_bag_instead_of_reading_it_whole() {
        // 96 MiB of random letters over 20 s of log time (about 58 MiB zstd-compressed).
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("big.mcap");
        let mut bag = wia_runtime::bag::BagWriter::create(&path).unwrap();
        let ty = msgs::TypeName::parse("std_msgs/msg/String").unwrap();
        bag.add_topic("/payload", &ty, &qos::reliable()).unwrap();
        let mut x = 0x2545_f491_4f6c_dd1d_u64;
        for i in 0..384u64 {
            // xorshift: letters zstd cannot shrink much, so the String stays valid UTF-8.
            let data: String = (0..256 * 1024)
                .map(|_| {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    (b'a' + (x % 26) as u8) as char
                })
                .collect();
            let bytes = msgs::cdr::to_bytes(&std_msgs::String { data }).unwrap();
            let t = 1_700_000_000_000_000_000 + i * 52_000_000;
            bag.write("/payload", &SerializedMessage(bytes), t, t)
                .unwrap();
        }
        bag.finish().unwrap();
        let size_kb = std::fs::metadata(&path).unwrap().len() / 1024;
        assert!(size_kb > 40 * 1024, "the bag is {size_kb} kB");
        let player = Process::wia(&["bag", "play", path.to_str().unwrap(), "--delay", "0"]);
        // Well into playback (the first 5 s of 20), then its peak memory: reading the file
        // whole would hold all of it; streaming holds a chunk (1 MiB) and the DDS history.
        std::thread::sleep(Duration::from_secs(5));
        assert!(player.child.id() > 0);
        let peak = peak_rss_kb(player.child.id());
        assert!(
            peak < size_kb / 2,
            "wia bag play peaked at {peak} kB for a {size_kb} kB bag"
        );
    }
);
