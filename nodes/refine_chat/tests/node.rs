//! The refine_chat node over DDS, inside a private network namespace: a command on
//! `command` yields `motion_prompt` and `refine_status` with one request id; repeats are
//! one request; the `train_request` (warm-started from the shipped raise-hand skill) goes
//! out only once `reference_ready` names that request, with the reference's path; a second
//! command refines the first through the conversation file and waits while the first
//! trains; an empty command publishes nothing. Needs the text encoder.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use msgs::std_msgs;
use msgs::wia_msgs::{MotionPrompt, ReferenceReady, RefineResult, TrainProgress, TrainRequest};
use wia_runtime::node::Subscription;
use wia_runtime::shutdown::Shutdown;
use wia_runtime::{Node, RosArgs, topics};

/// What the peer received.
#[derive(Debug, Default)]
struct Got {
    prompts: Vec<MotionPrompt>,
    requests: Vec<TrainRequest>,
    status: Vec<RefineResult>,
}

impl Got {
    fn pump(
        &mut self,
        prompts: &Subscription<MotionPrompt>,
        requests: &Subscription<TrainRequest>,
        status: &Subscription<RefineResult>,
    ) {
        while let Ok(Some((m, _))) = prompts.take() {
            self.prompts.push(m);
        }
        while let Ok(Some((m, _))) = requests.take() {
            self.requests.push(m);
        }
        while let Ok(Some((m, _))) = status.take() {
            self.status.push(m);
        }
    }
}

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
            // The peer plays the trainer and answers late on purpose.
            "-p".into(),
            "trainer_ack_timeout_s:=120".into(),
        ];
        let node = std::thread::spawn(move || {
            let (_, args) = RosArgs::split(args).unwrap();
            refine_chat::node::run(&args, &node_shutdown)
        });
        let mut peer = Node::new("peer", &RosArgs::default()).unwrap();
        let prompts = peer.subscribe_to(&topics::MOTION_PROMPT).unwrap();
        let requests = peer.subscribe_to(&topics::TRAIN_REQUEST).unwrap();
        let status = peer.subscribe_to(&topics::REFINE_STATUS).unwrap();
        let commands = peer.publish_on(&topics::COMMAND).unwrap();
        let references = peer.publish_on(&topics::REFERENCE_READY).unwrap();
        let progress = peer.publish_on(&topics::TRAIN_PROGRESS).unwrap();
        let mut got = Got::default();
        let deadline = Instant::now() + Duration::from_secs(90);
        // Waits until `done(&got)`, calling `send` every `every` (volatile QoS drops what
        // precedes matching, so stimuli are repeated until answered).
        let wait = |got: &mut Got, every: f64, send: &dyn Fn(), done: &dyn Fn(&Got) -> bool| {
            let mut sent_at: Option<Instant> = None;
            while !done(got) {
                assert!(Instant::now() < deadline, "timed out; got {got:#?}");
                assert!(!node.is_finished(), "node stopped");
                if sent_at.is_none_or(|t| t.elapsed().as_secs_f64() > every) {
                    send();
                    sent_at = Some(Instant::now());
                }
                got.pump(&prompts, &requests, &status);
                std::thread::sleep(Duration::from_millis(20));
            }
        };
        let say = |c: &str| {
            commands
                .publish(std_msgs::String { data: c.into() })
                .unwrap()
        };
        let refined = |g: &Got, c: &str| {
            g.status
                .iter()
                .find(|s| s.command == c && s.status == "refined")
                .cloned()
        };
        // A command (an empty one first, which publishes nothing), re-sent until refined.
        wait(
            &mut got,
            2.0,
            &|| {
                say("  ");
                say("wave to a friend");
            },
            &|g| refined(g, "wave to a friend").is_some(),
        );
        let wave = refined(&got, "wave to a friend").unwrap();
        // Three more copies at once: repeats of the same request, not new ones.
        for _ in 0..3 {
            say("wave to a friend");
        }
        let repeats = |g: &Got| {
            g.status
                .iter()
                .filter(|s| s.status == "repeat" && s.request_id == wave.request_id)
                .count()
        };
        wait(&mut got, 1e9, &|| {}, &|g| repeats(g) >= 3);
        // Its motion prompt carries its request id; no train request before the reference.
        wait(&mut got, 1e9, &|| {}, &|g| {
            g.prompts.iter().any(|p| p.request_id == wave.request_id)
        });
        std::thread::sleep(Duration::from_millis(500));
        got.pump(&prompts, &requests, &status);
        assert!(
            got.requests.is_empty(),
            "train request before the reference: {got:#?}"
        );
        // The reference for another id releases nothing; the right one releases the request.
        let announce = |id: &str| {
            references
                .publish(ReferenceReady {
                    request_id: id.into(),
                    reference_path: format!("/refs/{id}.ref.json"),
                    ..Default::default()
                })
                .unwrap()
        };
        announce("someone-else");
        wait(&mut got, 1.0, &|| announce(&wave.request_id), &|g| {
            !g.requests.is_empty()
        });
        // The next command refines the first through the conversation; its reference comes
        // while the first trains, so it waits.
        wait(&mut got, 2.0, &|| say("slow down"), &|g| {
            refined(g, "slow down").is_some()
        });
        let slow = refined(&got, "slow down").unwrap();
        assert_ne!(slow.request_id, wave.request_id);
        wait(&mut got, 1.0, &|| announce(&slow.request_id), &|g| {
            g.status
                .iter()
                .any(|s| s.request_id == slow.request_id && s.status == "queued")
        });
        // The trainer finishes the first: the second goes out.
        let finish = || {
            progress
                .publish(TrainProgress {
                    request_id: wave.request_id.clone(),
                    state: "done".into(),
                    message: "checkpoint c".into(),
                    ..Default::default()
                })
                .unwrap()
        };
        wait(&mut got, 1.0, &finish, &|g| {
            g.requests.iter().any(|r| r.request_id == slow.request_id)
        });
        wait(&mut got, 1e9, &|| {}, &|g| {
            g.status
                .iter()
                .any(|s| s.request_id == wave.request_id && s.status == "done")
        });
        shutdown.request();
        node.join().unwrap().expect("node ran");
        let (got_status, got_requests) = (got.status.clone(), got.requests.clone());
        let got_prompts: Vec<String> = got.prompts.iter().map(|p| p.prompt.clone()).collect();
        // One request per command, however often it was sent.
        for c in ["wave to a friend", "slow down"] {
            let n = got_status
                .iter()
                .filter(|s| s.command == c && s.status == "refined")
                .count();
            assert_eq!(n, 1, "{c:?} refined {n} times");
        }
        assert_eq!(got_requests.len(), 2, "{got_requests:#?}");
        assert!(
            got_status.iter().all(|s| !s.command.trim().is_empty()),
            "empty command answered"
        );
        let wave = got_status
            .iter()
            .find(|s| s.command == "wave to a friend" && s.status == "refined")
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
        assert_eq!(req.request_id, wave.request_id);
        assert_eq!(
            req.reference_path,
            format!("/refs/{}.ref.json", wave.request_id)
        );
        assert!(got_prompts.contains(&wave.prompt));

        let slow = got_status
            .iter()
            .find(|s| s.command == "slow down" && s.status == "refined")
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

wia_runtime::dds_test!(
    fn garbage_on_every_subscribed_topic_and_a_flood_of_commands_leave_the_node_answering() {
        let tmp = tempfile::tempdir().unwrap();
        let args: Vec<String> = vec![
            "refine_chat".into(),
            "--ros-args".into(),
            "-p".into(),
            format!("conversation:={}", tmp.path().join("c.json").display()),
            "-p".into(),
            format!("local_skills_dir:={}", tmp.path().join("local").display()),
        ];
        let shutdown = Shutdown::manual();
        let node_shutdown = shutdown.clone();
        let node = std::thread::spawn(move || {
            let (_, args) = RosArgs::split(args).unwrap();
            refine_chat::node::run(&args, &node_shutdown)
        });
        let mut peer = Node::new("flooder", &RosArgs::default()).unwrap();
        let status = peer.subscribe_to(&topics::REFINE_STATUS).unwrap();
        let commands = peer.publish_on(&topics::COMMAND).unwrap();
        let say = |c: &str| {
            commands
                .publish(std_msgs::String { data: c.into() })
                .unwrap()
        };
        let deadline = Instant::now() + Duration::from_secs(90);
        let mut got: Vec<RefineResult> = Vec::new();
        let answered = |got: &[RefineResult], c: &str| got.iter().any(|s| s.command == c);
        // The node answers a first command (re-sent until discovery has matched).
        let mut sent_at: Option<Instant> = None;
        while !answered(&got, "walk forward") {
            assert!(Instant::now() < deadline, "no answer; got {got:#?}");
            if sent_at.is_none_or(|t| t.elapsed() > Duration::from_secs(2)) {
                say("walk forward");
                sent_at = Some(Instant::now());
            }
            got.extend(wia_runtime::node::drain(
                &status,
                topics::REFINE_STATUS.name,
            ));
            std::thread::sleep(Duration::from_millis(20));
        }
        // Garbage CDR on each subscribed topic.
        use wia_runtime::raw::publish_garbage;
        publish_garbage(peer.context(), &topics::COMMAND, 17, 50).unwrap();
        publish_garbage(peer.context(), &topics::REFERENCE_READY, 18, 50).unwrap();
        publish_garbage(peer.context(), &topics::TRAIN_PROGRESS, 19, 50).unwrap();
        // A flood: 1,000 new commands as fast as they go out. The node runs in this process,
        // so the process's resident memory bounds what the flood made it keep.
        let rss_mb = || {
            let statm = std::fs::read_to_string("/proc/self/statm").unwrap_or_default();
            let pages: f64 = statm
                .split(' ')
                .nth(1)
                .and_then(|p| p.parse().ok())
                .unwrap_or(0.0);
            pages * 4096.0 / 1e6
        };
        let rss_before = rss_mb();
        let t0 = Instant::now();
        for k in 0..1000 {
            say(&format!("wave {k}"));
        }
        let flood_s = t0.elapsed().as_secs_f64();
        // The node keeps answering: the flood's commands get statuses, most of them refused
        // by the rate limit, and a command after it is answered too.
        std::thread::sleep(Duration::from_secs(1));
        let mut probe_at: Option<Instant> = None;
        while !answered(&got, "raise your right hand") {
            assert!(Instant::now() < deadline, "no answer after the flood");
            assert!(!node.is_finished(), "the node stopped");
            if probe_at.is_none_or(|t| t.elapsed() > Duration::from_secs(2)) {
                say("raise your right hand");
                probe_at = Some(Instant::now());
            }
            got.extend(wia_runtime::node::drain(
                &status,
                topics::REFINE_STATUS.name,
            ));
            std::thread::sleep(Duration::from_millis(20));
        }
        let rss_after = rss_mb();
        shutdown.request();
        node.join().unwrap().unwrap();
        eprintln!("resident memory {rss_before:.0} MB before the flood, {rss_after:.0} MB after");
        assert!(
            rss_after - rss_before < 64.0,
            "the flood grew memory by {:.0} MB",
            rss_after - rss_before
        );
        let flood: Vec<_> = got
            .iter()
            .filter(|s| s.command.starts_with("wave "))
            .collect();
        let limited = flood.iter().filter(|s| s.status == "rate_limited").count();
        let refined = flood.iter().filter(|s| s.status == "refined").count();
        eprintln!(
            "flood of 1000 in {flood_s:.2} s: {} statuses, {refined} refined, {limited} rate limited",
            flood.len()
        );
        assert!(refined <= 30, "the rate limit let {refined} through");
        assert!(limited > 0, "nothing was rate limited: {}", flood.len());
    }
);
