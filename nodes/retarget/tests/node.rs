//! The retarget node over DDS (inside a private network namespace): a HumanMotion in,
//! the JointTrajectory and the base trajectory out, the reference file written and announced
//! on /reference_ready with the clip's request id (a bad clip announced with its reason).

use std::time::{Duration, Instant};

use human_motion::corpus::Skill;
use msgs::wia_msgs::ReferenceReady;
use retarget::skill_motion;
use wia_runtime::shutdown::Shutdown;
use wia_runtime::{Node, RosArgs, topics};

const T: Duration = Duration::from_secs(60);

wia_runtime::dds_test!(
    fn node_turns_a_human_motion_into_a_reference_trajectory() {
        let dir = tempfile::tempdir().unwrap();
        let out_dir = dir.path().join("refs");
        let line = [
            "retarget",
            "--ros-args",
            "-p",
            &format!("output_dir:={}", out_dir.display()),
        ];
        let (_, args) = RosArgs::split(line.map(String::from)).unwrap();
        let shutdown = Shutdown::manual();
        let stop = shutdown.clone();
        let node_thread = std::thread::spawn(move || retarget::node::run(&args, &stop));

        let mut node = Node::new("retarget_test", &RosArgs::default()).unwrap();
        let motions = node.publish_on(&topics::HUMAN_MOTION).unwrap();
        let joints = node.subscribe_to(&topics::REFERENCE_TRAJECTORY).unwrap();
        let base = node
            .subscribe_to(&topics::REFERENCE_BASE_TRAJECTORY)
            .unwrap();
        let ready = node.subscribe_to(&topics::REFERENCE_READY).unwrap();
        let mut bad = skill_motion(Skill::Wave, 0).to_message("", "broken", Default::default());
        bad.joint_names[0] = "tail".into();
        bad.request_id = "bad-1".into();
        let mut good =
            skill_motion(Skill::Wave, 0).to_message("", "wave hello", Default::default());
        good.request_id = "good-1".into();
        let start = Instant::now();
        let (mut got_j, mut got_b) = (None, None);
        let (mut ready_good, mut ready_bad) = (None::<ReferenceReady>, None::<ReferenceReady>);
        let mut last_pub = None::<Instant>;
        while (got_j.is_none() || got_b.is_none() || ready_good.is_none() || ready_bad.is_none())
            && start.elapsed() < T
        {
            // Volatile samples before discovery are lost: send again until answered (each
            // resend is a new clip, so wait long enough for one to be solved).
            if last_pub.is_none_or(|t| t.elapsed() > Duration::from_secs(3)) {
                motions.publish(bad.clone()).unwrap();
                motions.publish(good.clone()).unwrap();
                last_pub = Some(Instant::now());
            }
            if got_j.is_none() {
                got_j = joints.take().ok().flatten().map(|(m, _)| m);
            }
            if got_b.is_none() {
                got_b = base.take().ok().flatten().map(|(m, _)| m);
            }
            while let Ok(Some((r, _))) = ready.take() {
                match r.request_id.as_str() {
                    "good-1" => ready_good = Some(r),
                    "bad-1" => ready_bad = Some(r),
                    other => panic!("reference_ready for unknown request {other}"),
                }
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        shutdown.request();
        node_thread.join().unwrap().unwrap();
        let j = got_j.expect("no /reference_trajectory");
        let b = got_b.expect("no /reference_base_trajectory");
        let file = out_dir.join("wave_hello.ref.json");
        let reference = robot_model::reference::ReferenceMotion::load(&file).unwrap();
        assert_eq!(j.joint_names, reference.joint_names);
        assert_eq!(j.points.len(), reference.frames.len());
        assert!(j.points.len() > 100);
        assert_eq!(j.points[3].positions, reference.frames[3].q);
        assert_eq!(b.joint_names, vec!["base".to_string()]);
        assert_eq!(b.points.len(), j.points.len());
        assert_eq!(reference.prompt.as_deref(), Some("wave hello"));
        // The bad clip was refused without a file; the node kept running.
        assert!(!out_dir.join("broken.ref.json").exists());
        let good = ready_good.expect("no /reference_ready for the good clip");
        assert_eq!(
            std::path::Path::new(&good.reference_path),
            std::path::absolute(&file).unwrap()
        );
        assert_eq!(good.prompt, "wave hello");
        assert_eq!(good.frames as usize, reference.frames.len());
        let bad = ready_bad.expect("no /reference_ready for the bad clip");
        assert!(bad.reference_path.is_empty());
        assert!(bad.message.contains("tail"), "{}", bad.message);
    }
);

wia_runtime::dds_test!(
    fn a_flood_of_clips_is_refused_beyond_the_queue_and_the_node_keeps_answering() {
        let dir = tempfile::tempdir().unwrap();
        let line = [
            "retarget",
            "--ros-args",
            "-p",
            &format!("output_dir:={}", dir.path().display()),
            "-p",
            "max_queued:=2",
        ];
        let (_, args) = RosArgs::split(line.map(String::from)).unwrap();
        let shutdown = Shutdown::manual();
        let stop = shutdown.clone();
        let node_thread = std::thread::spawn(move || retarget::node::run(&args, &stop));
        let mut node = Node::new("retarget_flood", &RosArgs::default()).unwrap();
        let motions = node.publish_on(&topics::HUMAN_MOTION).unwrap();
        let ready = node.subscribe_to(&topics::REFERENCE_READY).unwrap();
        let clip = |id: &str| {
            let mut m =
                skill_motion(Skill::RaiseHand, 0).to_message("", "raise", Default::default());
            m.request_id = id.into();
            m
        };
        // Wait until the node answers (discovery), then flood it.
        let start = Instant::now();
        let mut answers: Vec<ReferenceReady> = Vec::new();
        let mut last_pub = None::<Instant>;
        while !answers.iter().any(|r| r.request_id == "hello") && start.elapsed() < T {
            if last_pub.is_none_or(|t| t.elapsed() > Duration::from_secs(3)) {
                motions.publish(clip("hello")).unwrap();
                last_pub = Some(Instant::now());
            }
            answers.extend(wia_runtime::node::drain(
                &ready,
                topics::REFERENCE_READY.name,
            ));
            std::thread::sleep(Duration::from_millis(20));
        }
        assert!(!answers.is_empty(), "the node never answered");
        // Garbage on the one subscribed topic, then the flood.
        wia_runtime::raw::publish_garbage(
            node.context(),
            &wia_runtime::topics::HUMAN_MOTION,
            5,
            50,
        )
        .unwrap();
        const FLOOD: usize = 30;
        for k in 0..FLOOD {
            motions.publish(clip(&format!("flood-{k}"))).unwrap();
        }
        answers.clear();
        let mut asked_after = false;
        while start.elapsed() < T && !answers.iter().any(|r| r.request_id == "after") {
            answers.extend(wia_runtime::node::drain(
                &ready,
                topics::REFERENCE_READY.name,
            ));
            let flood_answers = answers
                .iter()
                .filter(|r| r.request_id.starts_with("flood-"));
            if !asked_after && flood_answers.count() >= FLOOD {
                motions.publish(clip("after")).unwrap();
                asked_after = true;
            }
            if !asked_after && start.elapsed() > T / 2 {
                // Reliable keep-last may have dropped some of the flood: ask anyway.
                motions.publish(clip("after")).unwrap();
                asked_after = true;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        shutdown.request();
        node_thread.join().unwrap().unwrap();
        let flood: Vec<_> = answers
            .iter()
            .filter(|r| r.request_id.starts_with("flood-"))
            .collect();
        let refused = flood
            .iter()
            .filter(|r| r.message.contains("work queue is full"))
            .count();
        let done = flood
            .iter()
            .filter(|r| !r.reference_path.is_empty())
            .count();
        assert_eq!(
            refused + done,
            flood.len(),
            "every answer is a reference or a refusal"
        );
        assert!(refused >= 1, "nothing refused of {} answers", flood.len());
        assert!(done >= 2, "the queue's clips were solved: {done}");
        let after = answers.iter().find(|r| r.request_id == "after");
        assert!(
            after.is_some_and(|r| !r.reference_path.is_empty()),
            "the node did not answer after the flood"
        );
    }
);
