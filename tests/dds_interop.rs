//! ROS 2 interoperability over real DDS with Eclipse Cyclone DDS (PyPI `cyclonedds`) as an
//! independent peer. Every test here runs in a private network namespace.

use end_to_end::Process;
use msgs::std_msgs;
use msgs::trajectory_msgs::{JointTrajectory, JointTrajectoryPoint};
use std::time::{Duration, Instant};
use wia_runtime::{Node, RosArgs, dds_test, qos, topics};

const T: Duration = Duration::from_secs(30);

fn trajectory() -> JointTrajectory {
    let names: Vec<String> = (0..22).map(|i| format!("joint_{i}")).collect();
    JointTrajectory {
        header: std_msgs::Header {
            stamp: msgs::builtin_interfaces::Time { sec: 7, nanosec: 9 },
            frame_id: "base".into(),
        },
        joint_names: names,
        points: vec![JointTrajectoryPoint {
            positions: (0..22).map(|i| i as f64 * 0.01).collect(),
            velocities: vec![0.5; 22],
            time_from_start: msgs::builtin_interfaces::Duration {
                sec: 0,
                nanosec: 20_000_000,
            },
            ..Default::default()
        }],
    }
}

#[test]
fn our_cdr_bytes_equal_cyclone_dds_bytes() {
    let cases: Vec<(&str, serde_json::Value, Vec<u8>)> = vec![
        (
            "std_msgs/msg/String",
            serde_json::json!({"data": "walk forward"}),
            msgs::cdr::to_bytes(&std_msgs::String {
                data: "walk forward".into(),
            })
            .unwrap(),
        ),
        (
            "trajectory_msgs/msg/JointTrajectory",
            serde_json::to_value(trajectory()).unwrap(),
            msgs::cdr::to_bytes(&trajectory()).unwrap(),
        ),
        (
            "sensor_msgs/msg/JointState",
            serde_json::json!({"name": ["a", "b"], "position": [0.25, -1.0], "velocity": [], "effort": [3.0]}),
            msgs::cdr::to_bytes(&msgs::sensor_msgs::JointState {
                name: vec!["a".into(), "b".into()],
                position: vec![0.25, -1.0],
                effort: vec![3.0],
                ..Default::default()
            })
            .unwrap(),
        ),
    ];
    for (ty, json, ours) in cases {
        let mut p = Process::python(
            "cyclone_peer.py",
            &["serialize", "--type", ty, "--json", &json.to_string()],
        );
        let hex = p.wait_json(T, "cdr_hex");
        let theirs: Vec<u8> = (0..hex.as_str().unwrap().len() / 2)
            .map(|i| u8::from_str_radix(&hex.as_str().unwrap()[2 * i..2 * i + 2], 16).unwrap())
            .collect();
        assert_eq!(ours, theirs, "{ty}: CDR differs from Cyclone DDS");
    }
}

dds_test!(
    fn cyclone_receives_our_string_and_joint_trajectory() {
        let mut listen_s =
            end_to_end::cyclone_listen(&topics::COMMAND.absolute(), "std_msgs/msg/String", 3, &[]);
        let mut listen_t = end_to_end::cyclone_listen(
            &topics::REFERENCE_TRAJECTORY.absolute(),
            "trajectory_msgs/msg/JointTrajectory",
            1,
            &[],
        );
        listen_s.wait_json(T, "ready");
        listen_t.wait_json(T, "ready");
        let mut node = Node::new("talker", &RosArgs::default()).unwrap();
        let strings = node.publish_on(&topics::COMMAND).unwrap();
        let trajectories = node
            .publisher::<JointTrajectory>(topics::REFERENCE_TRAJECTORY.name, qos::reliable())
            .unwrap();
        // Publish until both peers have what they need: volatile samples before a match are lost.
        let start = Instant::now();
        let (mut got_s, mut got_t) = (Vec::new(), None);
        while (got_s.len() < 3 || got_t.is_none()) && start.elapsed() < T {
            strings
                .publish(std_msgs::String {
                    data: "walk forward".into(),
                })
                .unwrap();
            trajectories.publish(trajectory()).unwrap();
            std::thread::sleep(Duration::from_millis(100));
            while got_s.len() < 3 {
                match listen_s.poll_json(Duration::from_millis(1), "message") {
                    Some(m) => got_s.push(m),
                    None => break,
                }
            }
            if got_t.is_none() {
                got_t = listen_t.poll_json(Duration::from_millis(1), "message");
            }
        }
        assert_eq!(got_s.len(), 3, "Cyclone got {} strings", got_s.len());
        assert!(got_s.iter().all(|m| m["data"] == "walk forward"));
        let t = got_t.expect("Cyclone got the trajectory");
        assert_eq!(
            t,
            serde_json::to_value(trajectory()).unwrap(),
            "trajectory fields differ"
        );
    }
);

dds_test!(
    fn our_subscriber_and_wia_topic_echo_receive_cyclone_string() {
        let mut node = Node::new("listener", &RosArgs::default()).unwrap();
        let sub = node.subscribe_to(&topics::COMMAND).unwrap();
        let mut echo = Process::wia(&[
            "topic",
            "echo",
            &topics::COMMAND.absolute(),
            "--count",
            "1",
            "--timeout",
            "20",
        ]);
        let _publisher = end_to_end::cyclone_publish(
            &topics::COMMAND.absolute(),
            "std_msgs/msg/String",
            r#"{"data": "from cyclone"}"#,
            100,
            10.0,
            &[],
        );
        let start = Instant::now();
        let mut received = None;
        while received.is_none() && start.elapsed() < T {
            if let Ok(Some((m, _))) = sub.take() {
                received = Some(m.data);
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        assert_eq!(received.as_deref(), Some("from cyclone"));
        echo.wait_line(T, |l| l == "data: from cyclone");
        let (ok, lines) = echo.finish(T);
        assert!(ok, "wia topic echo failed: {lines:?}");
    }
);

dds_test!(
    fn wia_topic_pub_reaches_cyclone() {
        let mut listen =
            end_to_end::cyclone_listen(&topics::COMMAND.absolute(), "std_msgs/msg/String", 3, &[]);
        listen.wait_json(T, "ready");
        let publisher = Process::wia(&[
            "topic",
            "pub",
            "--times",
            "3",
            "--rate",
            "10",
            "-w",
            "10",
            &topics::COMMAND.absolute(),
            "std_msgs/msg/String",
            "{data: 'walk forward'}",
        ]);
        for _ in 0..3 {
            assert_eq!(listen.wait_json(T, "message")["data"], "walk forward");
        }
        let (ok, _) = publisher.finish(T);
        assert!(ok);
    }
);

dds_test!(
    fn latched_topic_reaches_a_late_subscriber() {
        let mut a = Node::new("describer", &RosArgs::default()).unwrap();
        let latched = a.publish_on(&topics::ROBOT_DESCRIPTION).unwrap();
        latched
            .publish(std_msgs::String {
                data: "<robot name='digit'/>".into(),
            })
            .unwrap();
        std::thread::sleep(Duration::from_millis(300));
        let mut b = Node::new("late", &RosArgs::default()).unwrap();
        let sub = b.subscribe_to(&topics::ROBOT_DESCRIPTION).unwrap();
        let start = Instant::now();
        let mut got = None;
        while got.is_none() && start.elapsed() < T {
            got = sub.take().ok().flatten().map(|(m, _)| m.data);
            std::thread::sleep(Duration::from_millis(10));
        }
        assert_eq!(got.as_deref(), Some("<robot name='digit'/>"));
    }
);

dds_test!(
    fn namespace_and_remapping_put_topics_where_ros_would() {
        let (_, args) = RosArgs::split(
            [
                "x",
                "--ros-args",
                "-r",
                "__ns:=/robot1",
                "-r",
                "command:=cmd",
            ]
            .map(String::from),
        )
        .unwrap();
        let mut node = Node::new("talker", &args).unwrap();
        assert_eq!(node.fully_qualified_name(), "/robot1/talker");
        let p = node.publish_on(&topics::COMMAND).unwrap();
        let mut listen = end_to_end::cyclone_listen("/robot1/cmd", "std_msgs/msg/String", 1, &[]);
        listen.wait_json(T, "ready");
        let start = Instant::now();
        loop {
            p.publish(std_msgs::String { data: "ns".into() }).unwrap();
            if let Some(m) = listen.poll_json(Duration::from_millis(200), "message") {
                assert_eq!(m["data"], "ns");
                break;
            }
            assert!(start.elapsed() < T, "no message on /robot1/cmd");
        }
    }
);

dds_test!(
    fn digit_sim_node_is_driven_by_a_cyclone_peer() {
        // The simulated Digit driver, in-process, with the shipped parameter file.
        let shutdown = wia_runtime::shutdown::Shutdown::manual();
        let sim_shutdown = shutdown.clone();
        let params = end_to_end::repo_root().join("params/digit_sim.yaml");
        let (_, args) = RosArgs::split(
            [
                "digit_sim",
                "--ros-args",
                "--params-file",
                params.to_str().unwrap(),
                "-p",
                "max_sim_seconds:=60.0",
            ]
            .map(String::from),
        )
        .unwrap();
        let sim = std::thread::spawn(move || digit_sim::node::run(&args, &sim_shutdown));
        // Cyclone reads /joint_states (best effort, as sensor data is offered) …
        let mut states = end_to_end::cyclone_listen(
            &topics::JOINT_STATES.absolute(),
            "sensor_msgs/msg/JointState",
            100000,
            &["--best-effort", "--timeout", "40"],
        );
        states.wait_json(T, "ready");
        let first = states.wait_json(T, "message");
        let names: Vec<String> = serde_json::from_value(first["name"].clone()).unwrap();
        let k = names
            .iter()
            .position(|n| n == "left_shoulder_pitch")
            .expect("left_shoulder_pitch in /joint_states");
        assert_eq!(names.len(), 30, "all joints: {names:?}");
        // … and its /joint_targets move the left arm.
        let target = serde_json::json!({
            "joint_names": ["left_shoulder_pitch"],
            "points": [{"positions": [0.5]}],
        });
        let _targets = end_to_end::cyclone_publish(
            &topics::JOINT_TARGETS.absolute(),
            "trajectory_msgs/msg/JointTrajectory",
            &target.to_string(),
            300,
            20.0,
            &[],
        );
        let start = Instant::now();
        let mut position = first["position"][k].as_f64().unwrap();
        while (position - 0.5).abs() > 0.05 && start.elapsed() < T {
            if let Some(m) = states.poll_json(Duration::from_millis(500), "message") {
                position = m["position"][k].as_f64().unwrap();
            }
        }
        assert!(
            (position - 0.5).abs() <= 0.05,
            "left_shoulder_pitch at {position:.3}, target 0.5"
        );
        shutdown.request();
        sim.join().unwrap().unwrap();
    }
);

dds_test!(
    fn default_qos_cyclone_subscribers_receive_joint_states() {
        // rclpy's `create_subscription(JointState, 'joint_states', cb, 10)`: reliable,
        // volatile, keep last 10 — it matches only a reliable writer, as ros2_control's
        // joint_state_broadcaster is. A best-effort reader matches as well.
        let shutdown = wia_runtime::shutdown::Shutdown::manual();
        let sim_shutdown = shutdown.clone();
        let params = end_to_end::repo_root().join("params/digit_sim.yaml");
        let (_, args) = RosArgs::split(
            [
                "digit_sim",
                "--ros-args",
                "--params-file",
                params.to_str().unwrap(),
                "-p",
                "max_sim_seconds:=60.0",
            ]
            .map(String::from),
        )
        .unwrap();
        let sim = std::thread::spawn(move || digit_sim::node::run(&args, &sim_shutdown));
        let mut reliable = end_to_end::cyclone_listen(
            &topics::JOINT_STATES.absolute(),
            "sensor_msgs/msg/JointState",
            20,
            &["--depth", "10", "--timeout", "40"],
        );
        let mut best_effort = end_to_end::cyclone_listen(
            &topics::JOINT_STATES.absolute(),
            "sensor_msgs/msg/JointState",
            20,
            &["--best-effort", "--timeout", "40"],
        );
        for (what, p) in [
            ("reliable", &mut reliable),
            ("best effort", &mut best_effort),
        ] {
            p.wait_json(T, "ready");
            let m = p
                .poll_json(T, "message")
                .unwrap_or_else(|| panic!("the {what} reader got no /joint_states"));
            let names: Vec<String> = serde_json::from_value(m["name"].clone()).unwrap();
            assert_eq!(names.len(), 30, "{what}: {names:?}");
        }
        let (ok, lines) = reliable.finish(T);
        assert!(ok, "the reliable reader did not get 20 messages: {lines:?}");
        let (ok, lines) = best_effort.finish(T);
        assert!(
            ok,
            "the best-effort reader did not get 20 messages: {lines:?}"
        );
        shutdown.request();
        sim.join().unwrap().unwrap();
    }
);

dds_test!(
    fn wia_topic_list_and_hz_see_a_cyclone_publisher() {
        let _publisher = end_to_end::cyclone_publish(
            &topics::COMMAND.absolute(),
            "std_msgs/msg/String",
            r#"{"data": "tick"}"#,
            400,
            20.0,
            &["--timeout", "0"],
        );
        let list = Process::wia(&["topic", "list", "--json", "--wait", "3"]);
        let (ok, lines) = list.finish(T);
        assert!(ok);
        let topics: serde_json::Value = serde_json::from_str(&lines.join("\n")).unwrap();
        let command = topics
            .as_array()
            .unwrap()
            .iter()
            .find(|t| t["name"] == topics::COMMAND.absolute())
            .expect("/command listed");
        assert_eq!(command["types"], serde_json::json!(["std_msgs/msg/String"]));
        let hz = Process::wia(&[
            "topic",
            "hz",
            &topics::COMMAND.absolute(),
            "--duration",
            "4",
            "--json",
        ]);
        let (ok, lines) = hz.finish(T);
        assert!(ok);
        let stats: serde_json::Value = serde_json::from_str(lines.last().unwrap()).unwrap();
        let rate = stats["average_hz"].as_f64().unwrap();
        // The peer sleeps 1/20 s after each write, so it publishes a little under 20 Hz.
        assert!(
            (15.0..21.0).contains(&rate),
            "measured {rate:.2} Hz for a 20 Hz publisher"
        );
    }
);

dds_test!(
    fn shipped_skill_runs_in_closed_loop_over_dds_and_cyclone_sees_it() {
        // digit_sim (the simulated driver) and policy_runner (the shipped raise-hand skill)
        // as two DDS participants, with their parameter files; Cyclone DDS listens to both
        // directions of the loop.
        let root = end_to_end::repo_root();
        let shutdown = wia_runtime::shutdown::Shutdown::manual();
        let args = |name: &str, extra: &[&str]| {
            let params = root.join(format!("params/{name}.yaml"));
            let mut v = vec![
                name.to_string(),
                "--ros-args".into(),
                "--params-file".into(),
                params.display().to_string(),
            ];
            for e in extra {
                v.push("-p".into());
                v.push(e.to_string());
            }
            RosArgs::split(v).unwrap().1
        };
        let sim_args = args("digit_sim", &["max_sim_seconds:=40.0"]);
        let skill = root.join("skills/raise_right_hand");
        let runner_args = args(
            "policy_runner",
            &[
                &format!("skill:={}", skill.display()),
                "max_seconds:=40.0",
                "command_topic:=forward_position_controller/commands",
            ],
        );
        let (s1, s2) = (shutdown.clone(), shutdown.clone());
        let sim = std::thread::spawn(move || digit_sim::node::run(&sim_args, &s1));
        let runner = std::thread::spawn(move || policy_runner::node::run(&runner_args, &s2));
        let listen = |topic: &str, ty: &str, best_effort: bool| {
            let extra: &[&str] = if best_effort { &["--best-effort"] } else { &[] };
            let mut p = end_to_end::cyclone_listen(
                topic,
                ty,
                100000,
                &[&["--timeout", "40"], extra].concat(),
            );
            p.wait_json(T, "ready");
            p
        };
        let mut targets = listen(
            &topics::JOINT_TARGETS.absolute(),
            "trajectory_msgs/msg/JointTrajectory",
            false,
        );
        let mut states = listen(
            &topics::JOINT_STATES.absolute(),
            "sensor_msgs/msg/JointState",
            true,
        );
        let mut peer = Node::new("observer", &RosArgs::default()).unwrap();
        let odom = peer.subscribe_to(&topics::ODOM).unwrap();
        let forward = peer
            .subscription::<std_msgs::Float64MultiArray>(
                "forward_position_controller/commands",
                qos::reliable(),
            )
            .unwrap();
        // The skill raises the right hand: the right shoulder's target leaves its standing
        // value while the robot keeps its pelvis up.
        let first = targets.wait_json(T, "message");
        let names: Vec<String> = serde_json::from_value(first["joint_names"].clone()).unwrap();
        assert_eq!(names.len(), 20, "one target per motor: {names:?}");
        let k = names
            .iter()
            .position(|n| n == "right_shoulder_pitch")
            .expect("right_shoulder_pitch targeted");
        let start_target = first["points"][0]["positions"][k].as_f64().unwrap();
        let (mut received, mut moved, mut min_height) = (1usize, 0.0f64, f64::INFINITY);
        let started = Instant::now();
        while started.elapsed() < Duration::from_secs(8) {
            if let Some(m) = targets.poll_json(Duration::from_millis(100), "message") {
                received += 1;
                let t = m["points"][0]["positions"][k].as_f64().unwrap();
                moved = moved.max((t - start_target).abs());
            }
            while let Ok(Some((o, _))) = odom.take() {
                min_height = min_height.min(o.pose.pose.position.z);
            }
        }
        let state = states.wait_json(T, "message");
        assert!(state["name"].as_array().unwrap().len() >= 22);
        // The same targets for a ros2_control forward command controller.
        let mut commands = 0;
        while let Ok(Some((m, _))) = forward.take() {
            assert_eq!(m.data.len(), 20);
            commands += 1;
        }
        assert!(commands > 0, "no forward_position_controller/commands");
        shutdown.request();
        sim.join().unwrap().unwrap();
        let stats = runner.join().unwrap().unwrap();
        assert!(
            received >= 100,
            "Cyclone saw {received} joint_targets in 8 s"
        );
        assert!(
            moved > 0.3,
            "right shoulder target moved only {moved:.3} rad"
        );
        assert!(
            min_height > 0.8,
            "pelvis dropped to {min_height:.3} m: the robot fell"
        );
        assert!(
            stats.targets_published >= 300,
            "runner published {}",
            stats.targets_published
        );
        eprintln!("policy_runner over DDS: {stats:?}, Cyclone saw {received} targets");
    }
);

dds_test!(
    fn wia_launch_makes_the_simulated_digit_perform_a_skill() {
        let root = end_to_end::repo_root();
        let skill = root.join("skills/raise_right_hand");
        let params = root.join("params");
        let launch = Process::wia(&[
            "launch",
            "--nodes",
            "digit_sim,policy_runner",
            "--skill",
            skill.to_str().unwrap(),
            "--params-dir",
            params.to_str().unwrap(),
            "--seconds",
            "25",
        ]);
        let mut peer = Node::new("observer", &RosArgs::default()).unwrap();
        let status = peer.subscribe_to(&topics::DIAGNOSTICS).unwrap();
        let targets = peer.subscribe_to(&topics::JOINT_TARGETS).unwrap();
        let odom = peer.subscribe_to(&topics::ODOM).unwrap();
        let start = Instant::now();
        let (mut running, mut n_targets, mut height) = (false, 0usize, 0.0);
        while start.elapsed() < T && !(running && n_targets >= 100) {
            while let Ok(Some((m, _))) = status.take() {
                let s = &m.status[0];
                let mode = s.values.iter().find(|kv| kv.key == "mode").unwrap();
                let name = s.values.iter().find(|kv| kv.key == "skill").unwrap();
                running |= mode.value == "running" && name.value == "raise_right_hand";
            }
            while let Ok(Some(_)) = targets.take() {
                n_targets += 1;
            }
            while let Ok(Some((o, _))) = odom.take() {
                height = o.pose.pose.position.z;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        launch.interrupt();
        let (ok, lines) = launch.finish(T);
        assert!(
            running,
            "no 'running raise_right_hand' on /diagnostics: {lines:?}"
        );
        assert!(n_targets >= 100, "{n_targets} joint_targets");
        assert!(height > 0.8, "pelvis at {height:.3} m");
        assert!(ok, "wia launch exited with an error: {lines:?}");
    }
);

dds_test!(
    fn refine_chat_answers_a_command_from_a_cyclone_peer() {
        // Cyclone DDS stands in for `ros2 topic pub /command std_msgs/msg/String
        // "{data: 'wave to a friend'}"`; the node answers on /motion_prompt and /refine_status.
        let root = end_to_end::repo_root();
        let tmp = tempfile::tempdir().unwrap();
        let shutdown = wia_runtime::shutdown::Shutdown::manual();
        let node_shutdown = shutdown.clone();
        let params = root.join("params/refine_chat.yaml");
        let (_, args) = RosArgs::split([
            "refine_chat".to_string(),
            "--ros-args".into(),
            "--params-file".into(),
            params.display().to_string(),
            "-p".into(),
            format!("conversation:={}", tmp.path().join("c.json").display()),
            "-p".into(),
            format!("skills_dir:={}", root.join("skills").display()),
            "-p".into(),
            format!("local_skills_dir:={}", tmp.path().join("local").display()),
        ])
        .unwrap();
        let node = std::thread::spawn(move || refine_chat::node::run(&args, &node_shutdown));
        let mut peer = Node::new("observer", &RosArgs::default()).unwrap();
        let prompts = peer.subscribe_to(&topics::MOTION_PROMPT).unwrap();
        let status = peer.subscribe_to(&topics::REFINE_STATUS).unwrap();
        let _cyclone = end_to_end::cyclone_publish(
            &topics::COMMAND.absolute(),
            "std_msgs/msg/String",
            r#"{"data": "wave to a friend"}"#,
            100,
            4.0,
            &[],
        );
        let start = Instant::now();
        let (mut prompt, mut result) = (None, None);
        while start.elapsed() < T && (prompt.is_none() || result.is_none()) {
            if let Ok(Some((m, _))) = prompts.take() {
                prompt = Some(m.prompt);
            }
            if let Ok(Some((m, _))) = status.take()
                && m.status == "refined"
            {
                result = Some(m);
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        shutdown.request();
        node.join().unwrap().unwrap();
        let prompt = prompt.expect("no /motion_prompt");
        let result = result.expect("no /refine_status");
        assert!(prompt.contains("wave"), "{prompt}");
        assert_eq!(result.command, "wave to a friend");
        assert!(result.has_closest, "{result:?}");
        assert!(
            result.init_checkpoint.contains("raise_right_hand")
                || result.init_checkpoint.contains("wave"),
            "{result:?}"
        );
    }
);

/// Starts digit_sim and policy_runner in this process with `extra` ROS arguments each;
/// returns their shutdown and threads.
fn sim_and_runner(
    extra: &[&str],
) -> (
    wia_runtime::shutdown::Shutdown,
    Vec<std::thread::JoinHandle<()>>,
) {
    let shutdown = wia_runtime::shutdown::Shutdown::manual();
    let root = end_to_end::repo_root();
    let mut threads = Vec::new();
    for name in ["digit_sim", "policy_runner"] {
        let params = root.join(format!("params/{name}.yaml"));
        let mut line = vec![
            name.to_string(),
            "--ros-args".into(),
            "--params-file".into(),
            params.display().to_string(),
        ];
        line.extend(extra.iter().map(|s| s.to_string()));
        let (_, args) = RosArgs::split(line).unwrap();
        let s = shutdown.clone();
        threads.push(std::thread::spawn(move || match name {
            "digit_sim" => digit_sim::node::run(&args, &s).unwrap(),
            _ => {
                policy_runner::node::run(&args, &s).unwrap();
            }
        }));
    }
    (shutdown, threads)
}

/// The first stamps of /clock, /joint_states and /diagnostics (seconds).
fn first_stamps() -> (f64, f64, f64) {
    let mut peer = Node::new("stamp_observer", &RosArgs::default()).unwrap();
    let clock = peer.subscribe_to(&topics::CLOCK).unwrap();
    let states = peer
        .subscription::<msgs::sensor_msgs::JointState>(
            topics::JOINT_STATES.name,
            qos::sensor_data(),
        )
        .unwrap();
    let diagnostics = peer.subscribe_to(&topics::DIAGNOSTICS).unwrap();
    let s = |t: msgs::builtin_interfaces::Time| t.as_nanos() as f64 * 1e-9;
    let (mut c, mut j, mut d) = (None, None, None);
    let start = Instant::now();
    while (c.is_none() || j.is_none() || d.is_none()) && start.elapsed() < T {
        if let Ok(Some((m, _))) = clock.take() {
            c.get_or_insert(s(m.clock));
        }
        if let Ok(Some((m, _))) = states.take() {
            j.get_or_insert(s(m.header.stamp));
        }
        if let Ok(Some((m, _))) = diagnostics.take() {
            // The runner's first status may precede the first /clock it hears.
            if m.header.stamp.as_nanos() > 0 {
                d.get_or_insert(s(m.header.stamp));
            }
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    (
        c.expect("no /clock"),
        j.expect("no /joint_states"),
        d.expect("no stamped /diagnostics"),
    )
}

dds_test!(
    fn use_sim_time_stamps_with_the_simulated_clock_and_wall_time_otherwise() {
        let wall = msgs::builtin_interfaces::Time::now().as_nanos() as f64 * 1e-9;
        // Simulated time: digit_sim publishes /clock from 0 and stamps with it; the runner,
        // also with use_sim_time, stamps /diagnostics with the /clock it hears.
        let (shutdown, threads) = sim_and_runner(&["-p", "use_sim_time:=true"]);
        let (c, j, d) = first_stamps();
        shutdown.request();
        threads.into_iter().for_each(|t| t.join().unwrap());
        assert!(c < 60.0, "/clock at {c} s is not simulated time");
        assert!(j < 60.0, "/joint_states stamped {j} s with use_sim_time");
        assert!(d < 60.0, "/diagnostics stamped {d} s with use_sim_time");
        // Wall time without it (the simulator still publishes /clock).
        let (shutdown, threads) = sim_and_runner(&[]);
        let (c, j, d) = first_stamps();
        shutdown.request();
        threads.into_iter().for_each(|t| t.join().unwrap());
        assert!(c < 60.0, "/clock at {c} s");
        assert!(
            (j - wall).abs() < 120.0,
            "/joint_states stamped {j}, wall {wall}"
        );
        assert!(
            (d - wall).abs() < 120.0,
            "/diagnostics stamped {d}, wall {wall}"
        );
    }
);

/// The retarget node binary (quick to start, logs one info line when ready) with its
/// references in `dir` and `ros` after `--ros-args`.
fn retarget_node(dir: &std::path::Path, ros: &[&str]) -> Process {
    let out = format!("output_dir:={}", dir.display());
    let mut args = vec!["--ros-args", "-p", &out];
    args.extend_from_slice(ros);
    Process::node("retarget", &args)
}

dds_test!(
    fn log_level_sets_what_a_node_prints_and_a_bad_level_is_named() {
        let dir = tempfile::tempdir().unwrap();
        // A bad level: the node refuses to start, naming it.
        let (ok, lines) = retarget_node(dir.path(), &["--log-level", "loud"]).finish(T);
        assert!(!ok, "started with a bad level: {lines:#?}");
        assert!(
            lines
                .iter()
                .any(|l| l.contains("'loud' is not a log level")),
            "{lines:#?}"
        );
        let ready = |l: &str| l.contains("retarget ready");
        let debug_line = |lines: &[String]| lines.iter().any(|l| l.contains("node started"));
        // Default (info): the debug line that comes before "ready" is not printed.
        let mut p = retarget_node(dir.path(), &[]);
        p.wait_line(T, ready);
        assert!(!debug_line(&p.seen), "{:#?}", p.seen);
        // The node's level, bare and by its logger name: the debug line is printed.
        for level in ["debug", "retarget:=debug"] {
            let mut p = retarget_node(dir.path(), &["--log-level", level]);
            p.wait_line(T, ready);
            assert!(debug_line(&p.seen), "--log-level {level}: {:#?}", p.seen);
        }
        // Another logger's level leaves the node's alone.
        let mut p = retarget_node(dir.path(), &["--log-level", "rustdds:=warn"]);
        p.wait_line(T, ready);
        assert!(!debug_line(&p.seen), "{:#?}", p.seen);
        // wia launch: the nodes share one logger, which the level after `--` sets.
        let out = format!("output_dir:={}", dir.path().display());
        for (level, shown) in [(None, false), (Some("debug"), true)] {
            let mut args = vec!["launch", "--nodes", "retarget", "--seconds", "30", "--"];
            args.extend(["-p", &out]);
            if let Some(l) = level {
                args.extend(["--log-level", l]);
            }
            let mut cmd = std::process::Command::new(end_to_end::wia());
            cmd.args(&args);
            let mut p = Process::spawn_reading_stderr(cmd);
            p.wait_line(T, ready);
            assert_eq!(debug_line(&p.seen), shown, "{level:?}: {:#?}", p.seen);
        }
    }
);

dds_test!(
    fn cyclone_receives_a_nodes_log_lines_on_rosout() {
        // rqt_console's subscription: reliable, transient local (lines logged before it
        // matched still come).
        let mut listen = end_to_end::cyclone_listen(
            &topics::ROSOUT.absolute(),
            "rcl_interfaces/msg/Log",
            100,
            &["--transient-local", "--depth", "1000", "--timeout", "30"],
        );
        listen.wait_json(T, "ready");
        let dir = tempfile::tempdir().unwrap();
        let mut node = retarget_node(dir.path(), &["--log-level", "debug"]);
        node.wait_line(T, |l| l.contains("retarget ready"));
        let (mut ready, mut started) = (None, None);
        let end = Instant::now() + T;
        while (ready.is_none() || started.is_none()) && Instant::now() < end {
            let Some(m) = listen.poll_json(Duration::from_millis(200), "message") else {
                continue;
            };
            let msg = m["msg"].as_str().unwrap_or_default();
            if msg.starts_with("retarget ready") {
                ready = Some(m);
            } else if msg.starts_with("node started") {
                started = Some(m);
            }
        }
        let ready =
            ready.unwrap_or_else(|| panic!("no 'retarget ready' on /rosout: {:#?}", listen.seen));
        assert_eq!(ready["level"], 20, "{ready}");
        assert_eq!(ready["name"], "retarget", "{ready}");
        assert!(
            ready["msg"].as_str().unwrap().contains("node=/retarget"),
            "fields follow the message: {ready}"
        );
        assert!(
            ready["file"].as_str().unwrap().ends_with("node.rs"),
            "{ready}"
        );
        assert_eq!(ready["function"], "retarget::node", "{ready}");
        assert!(ready["line"].as_u64().unwrap() > 0, "{ready}");
        assert!(
            ready["stamp"]["sec"].as_i64().unwrap() > 1_600_000_000,
            "{ready}"
        );
        // --log-level debug reaches /rosout too, with the debug severity.
        let started =
            started.unwrap_or_else(|| panic!("no debug line on /rosout: {:#?}", listen.seen));
        assert_eq!(started["level"], 10, "{started}");
    }
);

/// Whether a Cyclone subscriber on this host receives what `wia topic pub` sends with `env`.
fn cyclone_receives_with(env: &[(&str, &str)]) -> bool {
    let mut listen =
        end_to_end::cyclone_listen("/confined", "std_msgs/msg/String", 1, &["--timeout", "6"]);
    listen.wait_json(T, "ready");
    let mut cmd = std::process::Command::new(end_to_end::wia());
    cmd.args([
        "topic",
        "pub",
        "--times",
        "40",
        "--rate",
        "10",
        "/confined",
        "std_msgs/msg/String",
        "{data: 'here'}",
    ])
    .envs(env.iter().copied());
    let publisher = Process::spawn(cmd);
    let got = listen
        .poll_json(Duration::from_secs(6), "message")
        .is_some();
    drop(publisher);
    got
}

dds_test!(
    fn discovery_range_localhost_reaches_this_host_and_off_reaches_nobody() {
        assert!(cyclone_receives_with(&[(
            "ROS_AUTOMATIC_DISCOVERY_RANGE",
            "LOCALHOST"
        )]));
        assert!(cyclone_receives_with(&[("ROS_LOCALHOST_ONLY", "1")]));
        assert!(cyclone_receives_with(&[("WIA_DDS_INTERFACES", "lo")]));
        assert!(!cyclone_receives_with(&[(
            "ROS_AUTOMATIC_DISCOVERY_RANGE",
            "OFF"
        )]));
    }
);

dds_test!(
    fn unreadable_network_settings_are_refused_by_name() {
        for (var, value, named) in [
            (
                "ROS_AUTOMATIC_DISCOVERY_RANGE",
                "LAN",
                "ROS_AUTOMATIC_DISCOVERY_RANGE='LAN'",
            ),
            ("ROS_LOCALHOST_ONLY", "yes", "ROS_LOCALHOST_ONLY='yes'"),
            (
                "WIA_DDS_INTERFACES",
                "eth9",
                "no IPv4 interface named 'eth9'",
            ),
        ] {
            let out = std::process::Command::new(end_to_end::wia())
                .args(["topic", "list"])
                .env(var, value)
                .output()
                .unwrap();
            let err = String::from_utf8_lossy(&out.stderr);
            assert!(!out.status.success(), "{var}={value} accepted");
            assert!(err.contains(named), "{var}={value}: {err}");
        }
    }
);

dds_test!(
    fn policy_command_loads_only_skills_inside_the_skill_roots() {
        // A copy of a shipped skill outside every root is refused with the reason in
        // /diagnostics; the skill by its library name then starts.
        let root = end_to_end::repo_root();
        let outside = tempfile::tempdir().unwrap();
        let copy = outside.path().join("raise_right_hand");
        std::fs::create_dir(&copy).unwrap();
        for f in std::fs::read_dir(root.join("skills/raise_right_hand")).unwrap() {
            let f = f.unwrap().path();
            std::fs::copy(&f, copy.join(f.file_name().unwrap())).unwrap();
        }
        let shutdown = wia_runtime::shutdown::Shutdown::manual();
        let params = |name: &str, extra: &[String]| {
            let mut v = vec![
                name.to_string(),
                "--ros-args".into(),
                "--params-file".into(),
                root.join(format!("params/{name}.yaml"))
                    .display()
                    .to_string(),
            ];
            for e in extra {
                v.extend(["-p".to_string(), e.clone()]);
            }
            RosArgs::split(v).unwrap().1
        };
        let sim_args = params("digit_sim", &["max_sim_seconds:=40.0".into()]);
        let runner_args = params(
            "policy_runner",
            &[
                "max_seconds:=40.0".into(),
                "status_rate_hz:=10.0".into(),
                format!("skill_roots:=[{}]", root.join("skills").display()),
            ],
        );
        let (s1, s2) = (shutdown.clone(), shutdown.clone());
        let sim = std::thread::spawn(move || digit_sim::node::run(&sim_args, &s1));
        let runner = std::thread::spawn(move || policy_runner::node::run(&runner_args, &s2));
        let mut observer = Node::new("observer", &RosArgs::default()).unwrap();
        let diagnostics = observer.subscribe_to(&topics::DIAGNOSTICS).unwrap();
        // Garbage on every topic the two nodes subscribe; what follows shows they go on.
        {
            use wia_runtime::raw::publish_garbage;
            let ctx = observer.context();
            publish_garbage(ctx, &topics::JOINT_STATES, 40, 50).unwrap();
            publish_garbage(ctx, &topics::ODOM, 41, 50).unwrap();
            publish_garbage(ctx, &topics::POLICY_COMMAND, 42, 50).unwrap();
            publish_garbage(ctx, &topics::SKILL_READY, 43, 50).unwrap();
            publish_garbage(ctx, &topics::JOINT_TARGETS, 44, 50).unwrap();
        }
        // Waits until a /diagnostics status has `key` satisfying `pred`; returns its value.
        let wait_status = |key: &str, pred: &dyn Fn(&str) -> bool| -> Option<String> {
            let end = Instant::now() + T;
            while Instant::now() < end {
                for a in wia_runtime::node::drain(&diagnostics, topics::DIAGNOSTICS.name) {
                    for s in &a.status {
                        if let Some(kv) = s.values.iter().find(|kv| kv.key == key)
                            && pred(&kv.value)
                        {
                            return Some(kv.value.clone());
                        }
                    }
                }
                std::thread::sleep(Duration::from_millis(50));
            }
            None
        };
        let command = |data: String| {
            end_to_end::cyclone_publish(
                &topics::POLICY_COMMAND.absolute(),
                "std_msgs/msg/String",
                &serde_json::json!({ "data": data }).to_string(),
                5,
                2.0,
                &[],
            )
        };
        let refused = command(format!("start {}", copy.display()));
        let why = wait_status("last_error", &|v| !v.is_empty());
        drop(refused);
        let why = why.expect("no last_error in /diagnostics after a start from outside the roots");
        assert!(why.contains("outside the allowed skill roots"), "{why}");
        let accepted = command("start raise_right_hand".into());
        let skill = wait_status("skill", &|v| v == "raise_right_hand");
        drop(accepted);
        shutdown.request();
        sim.join().unwrap().unwrap();
        runner.join().unwrap().unwrap();
        assert!(skill.is_some(), "the library skill did not start");
    }
);

/// The TrainSkill action client (tests/python/train_skill_client.py, Cyclone DDS speaking
/// rmw_cyclonedds's request framing) sending `goal`; `extra` are further client arguments.
fn train_skill_client(goal: &serde_json::Value, extra: &[&str]) -> Process {
    let goal = goal.to_string();
    let mut args = vec!["send", "--goal", &goal];
    args.extend_from_slice(extra);
    Process::python("train_skill_client.py", &args)
}

/// The values of `key` in a process's JSON output lines.
fn json_lines(lines: &[String], key: &str) -> Vec<serde_json::Value> {
    lines
        .iter()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .filter_map(|v| v.get(key).cloned())
        .collect()
}

dds_test!(
    fn a_cyclone_action_client_trains_a_skill_and_cancels_one_on_train_skill() {
        // What `ros2 action send_goal /train_skill wia_msgs/action/TrainSkill "{…}" --feedback`
        // does on rmw_cyclonedds, against the trainer binary: a short warm-started training
        // (2 environments × 64 steps an iteration) that succeeds, one canceled mid-run, one
        // rejected.
        const ITER: u64 = 128;
        let root = end_to_end::repo_root();
        let tmp = tempfile::tempdir().unwrap();
        let skills = tmp.path().join("skills");
        let mut trainer = Process::node(
            "trainer",
            &[
                "--ros-args",
                "-p",
                &format!("skills_dir:={}", skills.display()),
                "-p",
                &format!("reference_dir:={}", tmp.path().display()),
                "-p",
                "envs:=2",
                "-p",
                "eval_episodes:=2",
                "-p",
                "eval_seconds:=1.0",
                "-p",
                "action_rpc_mapping:=cyclone",
            ],
        );
        trainer.wait_line(T, |l| l.contains("trainer ready"));
        let goal = |id: &str, skill: &str, budget: u64| {
            serde_json::json!({
                "request_id": id,
                "skill_name": skill,
                "reference_path": root.join("skills/raise_right_hand/reference.ref.json"),
                "init_checkpoint": root.join("skills/raise_right_hand"),
                "budget_steps": budget,
            })
        };
        let long = Duration::from_secs(180);

        // A goal the topic path would fail at once is rejected.
        let mut bad = train_skill_client(&goal("bad", "../evil", ITER), &[]);
        assert_eq!(bad.wait_json(T, "accepted"), false);
        assert!(bad.finish(T).0);
        trainer.wait_line(T, |l| l.contains("goal rejected") && l.contains(".."));

        // A goal trains: feedback each iteration, the result succeeded with its checkpoint.
        let mut ok = train_skill_client(
            &goal("act1", "raise_by_action", 2 * ITER),
            &["--timeout", "170"],
        );
        assert_eq!(ok.wait_json(T, "accepted"), true);
        let done = ok.wait_json(long, "result");
        let (exited, lines) = ok.finish(T);
        assert!(exited, "{lines:#?}");
        let feedback = json_lines(&lines, "feedback");
        let iterations: Vec<(u64, u64)> = feedback
            .iter()
            .filter(|f| f["state"] == "running" && f["iteration"].as_u64() > Some(0))
            .map(|f| {
                (
                    f["iteration"].as_u64().unwrap(),
                    f["steps"].as_u64().unwrap(),
                )
            })
            .collect();
        assert_eq!(iterations, vec![(1, ITER), (2, 2 * ITER)], "{feedback:#?}");
        assert!(
            feedback
                .iter()
                .all(|f| f["request_id"] == "act1" && f["budget_steps"] == 2 * ITER),
            "{feedback:#?}"
        );
        assert_eq!(done["status"], 4, "STATUS_SUCCEEDED: {done:#?}");
        let result = &done["result"];
        assert_eq!(result["state"], "done", "{result:#?}");
        assert_eq!(result["steps"], 2 * ITER);
        let checkpoint = std::path::PathBuf::from(result["checkpoint"].as_str().unwrap());
        assert!(checkpoint.join("policy.bpk").is_file(), "{result:#?}");
        assert!(checkpoint.starts_with(std::fs::canonicalize(&skills).unwrap()));
        assert!(
            result["fall_fraction"]
                .as_f64()
                .is_some_and(|f| (0.0..=1.0).contains(&f))
        );

        // A long goal canceled after two iterations ends canceled at an iteration boundary,
        // with its checkpoint.
        let mut c = train_skill_client(
            &goal("act2", "raise_cancelled", 1000 * ITER),
            &["--cancel-after-feedback", "2", "--timeout", "170"],
        );
        assert_eq!(c.wait_json(T, "accepted"), true);
        let reply = c.wait_json(long, "cancel_reply");
        let goal_id = c.wait_json(long, "goal_id");
        let (exited, lines) = c.finish(T);
        assert!(exited, "{lines:#?}");
        let end = json_lines(&lines, "result").pop().expect("a result");
        assert_eq!(reply["return_code"], 0, "ERROR_NONE: {reply:#?}");
        assert_eq!(
            reply["goals_canceling"],
            serde_json::json!([goal_id]),
            "{reply:#?}"
        );
        assert_eq!(end["status"], 5, "STATUS_CANCELED: {end:#?}");
        let result = &end["result"];
        assert_eq!(result["state"], "cancelled", "{result:#?}");
        let steps = result["steps"].as_u64().unwrap();
        assert!(
            (2 * ITER..1000 * ITER).contains(&steps) && steps.is_multiple_of(ITER),
            "{result:#?}"
        );
        let checkpoint = std::path::PathBuf::from(result["checkpoint"].as_str().unwrap());
        assert!(checkpoint.join("policy.bpk").is_file(), "{result:#?}");

        // The action's hidden topics: left out of `wia topic list` unless asked for, typed as
        // ROS names them, and `wia topic echo` decodes the (latched) goal states.
        let list = |extra: &[&str]| {
            let mut args = vec!["topic", "list", "--json"];
            args.extend_from_slice(extra);
            let (ok, lines) = Process::wia(&args).finish(T);
            assert!(ok, "wia topic list failed: {lines:#?}");
            serde_json::from_str::<serde_json::Value>(&lines.join("\n")).unwrap()
        };
        let topics = |v: &serde_json::Value| -> Vec<(String, String)> {
            v.as_array()
                .unwrap()
                .iter()
                .map(|t| {
                    (
                        t["name"].as_str().unwrap().to_string(),
                        t["types"][0].as_str().unwrap().to_string(),
                    )
                })
                .collect()
        };
        let visible = topics(&list(&[]));
        assert!(
            visible
                .iter()
                .any(|(n, _)| *n == topics::TRAIN_PROGRESS.absolute()),
            "{visible:?}"
        );
        assert!(
            !visible.iter().any(|(n, _)| n.contains("/_action/")),
            "{visible:?}"
        );
        let all = topics(&list(&["--include-hidden-topics"]));
        for (name, ty) in [
            (
                "/train_skill/_action/feedback",
                "wia_msgs/action/TrainSkill_FeedbackMessage",
            ),
            (
                "/train_skill/_action/status",
                "action_msgs/msg/GoalStatusArray",
            ),
        ] {
            assert!(
                all.contains(&(name.to_string(), ty.to_string())),
                "{name} [{ty}] not in {all:?}"
            );
        }
        let (ok, lines) = Process::wia(&[
            "topic",
            "echo",
            "/train_skill/_action/status",
            "--count",
            "1",
        ])
        .finish(T);
        let text = lines.join("\n");
        assert!(
            ok && text.contains("status_list:") && text.contains("uuid:"),
            "{text}"
        );
        // The newest goal states: both goals, ended. (A late subscriber of the latched status
        // gets the writer's retained history first, the newest last.)
        let mut reader = Node::new("status_reader", &RosArgs::default()).unwrap();
        let status = reader
            .subscription::<msgs::action_msgs::GoalStatusArray>(
                "/train_skill/_action/status",
                qos::latched(),
            )
            .unwrap();
        let start = Instant::now();
        let mut newest = None;
        while start.elapsed() < Duration::from_secs(5) {
            while let Ok(Some((m, _))) = status.take() {
                newest = Some(m);
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        let newest = newest.expect("no goal status");
        let mut states: Vec<(String, i8)> = newest
            .status_list
            .iter()
            .map(|s| (s.goal_info.goal_id.hex(), s.status))
            .collect();
        states.sort_by_key(|s| s.1);
        assert_eq!(states.len(), 2, "{states:?}");
        assert_eq!(
            (states[0].1, &states[1]),
            (4, &(goal_id.as_str().unwrap().to_string(), 5)),
            "{states:?}"
        );

        trainer.interrupt();
        let (stopped, _) = trainer.finish(T);
        assert!(stopped, "the trainer did not stop cleanly");
    }
);

dds_test!(
    fn with_the_enhanced_mapping_ros2_clients_action_client_trains_on_train_skill() {
        // `action_rpc_mapping:=enhanced` (DDS-RPC's enhanced mapping, what Fast DDS clients
        // speak), with ros2-client's ActionClient as the client: goal, feedback, result.
        use ros2_client::action::ActionClientQosPolicies;
        use wia_runtime::action::Wire;
        type TrainGoal = Wire<msgs::wia_msgs::TrainSkillGoal>;
        type TrainResult = Wire<msgs::wia_msgs::TrainSkillResult>;
        type TrainFeedback = Wire<msgs::wia_msgs::TrainSkillFeedback>;
        const ITER: u64 = 128;
        let root = end_to_end::repo_root();
        let tmp = tempfile::tempdir().unwrap();
        let mut trainer = Process::node(
            "trainer",
            &[
                "--ros-args",
                "-p",
                &format!("skills_dir:={}", tmp.path().display()),
                "-p",
                "envs:=2",
                "-p",
                "eval_episodes:=1",
                "-p",
                "eval_seconds:=0.5",
                "-p",
                "action_rpc_mapping:=enhanced",
            ],
        );
        trainer.wait_line(T, |l| l.contains("trainer ready"));
        let mut node = Node::new("enhanced_client", &RosArgs::default()).unwrap();
        let qos = ActionClientQosPolicies {
            goal_service: qos::reliable(),
            result_service: qos::reliable(),
            cancel_service: qos::reliable(),
            feedback_subscription: qos::reliable(),
            status_subscription: qos::latched(),
        };
        let client = node
            .inner()
            .create_action_client::<TrainGoal, TrainResult, TrainFeedback>(
                ros2_client::ServiceMapping::Enhanced,
                &ros2_client::Name::parse("/train_skill").unwrap(),
                &ros2_client::ActionTypeName::new("wia_msgs", "TrainSkill"),
                qos,
            )
            .unwrap();
        let goal = Wire(msgs::wia_msgs::TrainSkillGoal {
            request_id: "enhanced1".into(),
            skill_name: "raise_enhanced".into(),
            reference_path: root
                .join("skills/raise_right_hand/reference.ref.json")
                .display()
                .to_string(),
            init_checkpoint: root.join("skills/raise_right_hand").display().to_string(),
            budget_steps: ITER,
            ..Default::default()
        });
        // Re-sent until answered: requests sent before the server matched us are lost. A
        // repeat the server did get is rejected (its request id is taken).
        let start = Instant::now();
        let mut accepted = None;
        while accepted.is_none() && start.elapsed() < T {
            let (request, goal_id) = client.send_goal(goal.clone()).unwrap();
            let sent = Instant::now();
            while sent.elapsed() < Duration::from_secs(1) {
                if let Some(r) = client.receive_goal_response(request).unwrap() {
                    assert!(r.accepted, "goal rejected");
                    accepted = Some(goal_id);
                    break;
                }
                std::thread::sleep(Duration::from_millis(10));
            }
        }
        let goal_id = accepted.expect("no reply to the goal");
        let request = client.request_result(goal_id).unwrap();
        let (mut feedback, mut result) = (Vec::new(), None);
        let start = Instant::now();
        while result.is_none() && start.elapsed() < Duration::from_secs(120) {
            while let Some(f) = client.receive_feedback(goal_id).unwrap() {
                feedback.push(f.0);
            }
            result = client.receive_result(request).unwrap();
            std::thread::sleep(Duration::from_millis(10));
        }
        let (status, result) = result.expect("no result");
        assert_eq!(
            status,
            ros2_client::action::GoalStatusEnum::Succeeded,
            "{result:?}"
        );
        assert_eq!((result.0.state.as_str(), result.0.steps), ("done", ITER));
        assert!(
            std::path::Path::new(&result.0.checkpoint)
                .join("policy.bpk")
                .is_file()
        );
        assert!(
            feedback
                .iter()
                .any(|f| f.iteration == 1 && f.steps == ITER && f.state == "running"),
            "{feedback:#?}"
        );
        trainer.interrupt();
        assert!(trainer.finish(T).0, "the trainer did not stop cleanly");
    }
);
