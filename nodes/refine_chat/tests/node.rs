//! The refine_chat node over DDS, inside a private network namespace: a command on
//! `command` yields `motion_prompt`, `train_request` (warm-started from the shipped
//! raise-hand skill) and `refine_status`; an empty command publishes nothing; a second
//! command refines the first through the conversation file. Needs the text encoder.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use msgs::std_msgs;
use msgs::wia_msgs::{RefineResult, TrainRequest};
use wia_runtime::shutdown::Shutdown;
use wia_runtime::{Node, RosArgs, qos};

wia_runtime::dds_test!(
    fn command_in_prompt_and_train_request_out() {
        let tmp = tempfile::tempdir().unwrap();
        let conv = tmp.path().join("conversation.json");
        let local = tmp.path().join("local_skills");
        // A library holding only the shipped raise-hand skill, so the expected answers do
        // not change when more skills are shipped.
        let shipped = tmp.path().join("shipped");
        let src = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../skills/raise_right_hand");
        std::fs::create_dir_all(shipped.join("raise_right_hand")).unwrap();
        for e in std::fs::read_dir(&src).unwrap() {
            let e = e.unwrap();
            std::fs::copy(
                e.path(),
                shipped.join("raise_right_hand").join(e.file_name()),
            )
            .unwrap();
        }
        let shutdown = Shutdown::manual();
        let node_shutdown = shutdown.clone();
        let args: Vec<String> = vec![
            "refine_chat".into(),
            "--ros-args".into(),
            "-p".into(),
            format!("conversation:={}", conv.display()),
            "-p".into(),
            format!("skills_dir:={}", shipped.display()),
            "-p".into(),
            format!("local_skills_dir:={}", local.display()),
            "-p".into(),
            "budget_steps:=1234".into(),
        ];
        let node = std::thread::spawn(move || {
            let (_, args) = RosArgs::split(args).unwrap();
            refine_chat::node::run(&args, &node_shutdown)
        });
        let mut peer = Node::new("peer", &RosArgs::default()).unwrap();
        let prompts = peer
            .subscription::<std_msgs::String>("motion_prompt", qos::reliable())
            .unwrap();
        let requests = peer
            .subscription::<TrainRequest>("train_request", qos::reliable())
            .unwrap();
        let status = peer
            .subscription::<RefineResult>("refine_status", qos::reliable())
            .unwrap();
        let commands = peer
            .publisher::<std_msgs::String>("command", qos::reliable())
            .unwrap();
        let mut got_prompts: Vec<String> = Vec::new();
        let mut got_requests: Vec<TrainRequest> = Vec::new();
        let mut got_status: Vec<RefineResult> = Vec::new();
        // Each command is re-sent until its status arrives (volatile QoS drops what
        // precedes matching); repeating either command does not change its answer.
        for command in ["wave to a friend", "slow down"] {
            let deadline = Instant::now() + Duration::from_secs(60);
            let mut sent_at: Option<Instant> = None;
            loop {
                assert!(Instant::now() < deadline, "no answer to {command:?}");
                assert!(!node.is_finished(), "node stopped");
                if sent_at.is_none_or(|t| t.elapsed() > Duration::from_secs(2)) {
                    commands
                        .publish(std_msgs::String { data: "  ".into() })
                        .unwrap();
                    commands
                        .publish(std_msgs::String {
                            data: command.into(),
                        })
                        .unwrap();
                    sent_at = Some(Instant::now());
                }
                while let Ok(Some((m, _))) = prompts.take() {
                    got_prompts.push(m.data);
                }
                while let Ok(Some((m, _))) = requests.take() {
                    got_requests.push(m);
                }
                while let Ok(Some((m, _))) = status.take() {
                    got_status.push(m);
                }
                let done = got_status.iter().any(|s| s.command == command)
                    && got_requests.iter().any(|r| {
                        got_status
                            .iter()
                            .any(|s| s.command == command && s.prompt == r.prompt)
                    })
                    && got_status
                        .last()
                        .is_some_and(|s| got_prompts.contains(&s.prompt));
                if done {
                    break;
                }
                std::thread::sleep(Duration::from_millis(20));
            }
        }
        shutdown.request();
        node.join().unwrap().expect("node ran");

        assert!(
            got_status.iter().all(|s| !s.command.trim().is_empty()),
            "empty command answered"
        );
        let wave = got_status
            .iter()
            .find(|s| s.command == "wave to a friend")
            .unwrap();
        assert_eq!(
            wave.prompt,
            "a person waves to a friend with the right hand"
        );
        assert!(wave.has_closest);
        assert_eq!(
            wave.closest_prompt_in_history,
            "stand still and raise your right hand"
        );
        assert!(
            wave.init_checkpoint.ends_with("raise_right_hand"),
            "{}",
            wave.init_checkpoint
        );
        assert_eq!(wave.backend, "embedded");
        assert_eq!(
            wave.motion_history,
            vec![
                "stand still and raise your right hand".to_string(),
                wave.prompt.clone()
            ]
        );
        let req = got_requests
            .iter()
            .find(|r| r.prompt == wave.prompt)
            .unwrap();
        assert_eq!(req.init_checkpoint, wave.init_checkpoint);
        assert_eq!(req.budget_steps, 1234);
        assert_eq!(req.skill_name, "waves_to_a_friend_with_the_right_hand");
        assert_eq!(req.reference_path, "");
        assert!(!req.request_id.is_empty());
        assert!(got_prompts.contains(&wave.prompt));

        let slow = got_status
            .iter()
            .find(|s| s.command == "slow down")
            .unwrap();
        assert_eq!(
            slow.prompt,
            "a person waves to a friend with the right hand slowly"
        );
        assert_eq!(
            slow.closest_prompt_in_history,
            "stand still and raise your right hand"
        );

        let c = refine_chat::Conversation::load(&conv).unwrap();
        assert_eq!(c.current_prompt.as_deref(), Some(slow.prompt.as_str()));
        assert!(c.turns.len() >= 2);
        assert!(c.turns.iter().all(|t| !t.command.trim().is_empty()));
    }
);
