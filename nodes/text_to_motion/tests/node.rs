//! The text_to_motion node over DDS, inside a private network namespace: a prompt on
//! `motion_prompt` yields a `human_motion` message and a motion file; an empty prompt
//! is rejected (no message) without stopping the node. Needs the shipped model and the
//! text encoder (scripts/setup-test-env.sh).

use std::time::{Duration, Instant};

use msgs::wia_msgs::{HumanMotion, MotionPrompt};
use wia_runtime::shutdown::Shutdown;
use wia_runtime::{Node, RosArgs, topics};

wia_runtime::dds_test!(
    fn prompt_in_motion_out() {
        let out = tempfile::tempdir().unwrap();
        let shutdown = Shutdown::manual();
        let node_shutdown = shutdown.clone();
        let out_dir = out.path().display().to_string();
        let node = std::thread::spawn(move || {
            let (_, args) = RosArgs::split([
                "text_to_motion".to_string(),
                "--ros-args".into(),
                "-p".into(),
                format!("output_dir:={out_dir}"),
                "-p".into(),
                "seconds:=2.0".into(),
            ])
            .unwrap();
            text_to_motion::node::run(&args, &node_shutdown)
        });
        let mut peer = Node::new("peer", &RosArgs::default()).unwrap();
        let motions = peer.subscribe_to(&topics::HUMAN_MOTION).unwrap();
        let prompts = peer.publish_on(&topics::MOTION_PROMPT).unwrap();
        // Garbage first: the node skips what does not decode and then answers the prompt.
        wia_runtime::raw::publish_garbage(
            peer.context(),
            &wia_runtime::topics::MOTION_PROMPT,
            3,
            50,
        )
        .unwrap();
        let deadline = Instant::now() + Duration::from_secs(60);
        let mut got: Option<HumanMotion> = None;
        let mut sent_at: Option<Instant> = None;
        while Instant::now() < deadline && got.is_none() {
            if node.is_finished() {
                break;
            }
            // Re-sent until matched (volatile QoS drops what precedes matching); an empty
            // prompt first, which the node must reject without publishing.
            if sent_at.is_none_or(|t| t.elapsed() > Duration::from_secs(2)) {
                prompts
                    .publish(MotionPrompt {
                        request_id: "blank".into(),
                        prompt: "   ".into(),
                        ..Default::default()
                    })
                    .unwrap();
                prompts
                    .publish(MotionPrompt {
                        request_id: "req-7".into(),
                        prompt: "a person waves with the right hand".into(),
                        ..Default::default()
                    })
                    .unwrap();
                sent_at = Some(Instant::now());
            }
            if let Ok(Some((m, _))) = motions.take() {
                got = Some(m);
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        shutdown.request();
        let result = node.join().unwrap();
        result.expect("node ran");
        let m = got.expect("no human_motion received");
        assert_eq!(m.prompt, "a person waves with the right hand");
        assert_eq!(
            m.request_id, "req-7",
            "the request id travels with the motion"
        );
        assert_eq!(m.joint_names.len(), 22);
        assert_eq!(m.frame_count, 40, "2 s at 20 fps");
        assert_eq!(m.positions.len(), 40 * 22);
        assert!((m.fps - 20.0).abs() < 1e-6);
        let files: Vec<_> = std::fs::read_dir(out.path()).unwrap().collect();
        assert!(!files.is_empty(), "no motion file written");
    }
);
