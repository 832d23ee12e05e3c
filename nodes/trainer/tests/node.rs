//! The trainer node over DDS, inside a private network namespace: a request trains (warm
//! start from the shipped skill) with queued/running/done progress and a `skill_ready`; bad
//! requests fail with a message naming the cause while the node keeps serving; cancel stops
//! a running job with a checkpoint that a later request resumes. Tiny budgets (2 envs × 64
//! steps per iteration) keep each test to seconds.

use std::path::{Path, PathBuf};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use msgs::std_msgs;
use msgs::wia_msgs::{SkillReady, TrainProgress, TrainRequest};
use trainer::node::NodeError;
use wia_runtime::node::{Publisher, Subscription};
use wia_runtime::shutdown::Shutdown;
use wia_runtime::{Node, RosArgs, topics};

const SKILL: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../skills/raise_right_hand");
const REFERENCE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../skills/raise_right_hand/reference.ref.json"
);
/// Environment steps per iteration with `envs:=2` (× the default 64-step rollout).
const ITER: u64 = 128;

fn start(skills: &Path, reference_dir: &Path) -> (Shutdown, JoinHandle<Result<(), NodeError>>) {
    let shutdown = Shutdown::manual();
    let node_shutdown = shutdown.clone();
    let (skills, refs) = (skills.display(), reference_dir.display());
    let argv: Vec<String> = [
        "trainer".to_string(),
        "--ros-args".into(),
        "-p".into(),
        format!("skills_dir:={skills}"),
        "-p".into(),
        format!("reference_dir:={refs}"),
        "-p".into(),
        // The requests name the shipped skill and its reference.
        concat!(
            "path_roots:=[",
            env!("CARGO_MANIFEST_DIR"),
            "/../../skills]"
        )
        .into(),
        "-p".into(),
        "envs:=2".into(),
        "-p".into(),
        "eval_episodes:=2".into(),
        "-p".into(),
        "eval_seconds:=1.0".into(),
    ]
    .into();
    let node = std::thread::spawn(move || {
        let (_, args) = RosArgs::split(argv).unwrap();
        trainer::node::run(&args, &node_shutdown)
    });
    (shutdown, node)
}

struct Peer {
    _node: Node,
    requests: Publisher<TrainRequest>,
    cancels: Publisher<std_msgs::String>,
    progress: Subscription<TrainProgress>,
    ready: Subscription<SkillReady>,
    log: Vec<TrainProgress>,
    readies: Vec<SkillReady>,
}

impl Peer {
    fn new() -> Peer {
        let mut node = Node::new("peer", &RosArgs::default()).unwrap();
        Peer {
            requests: node.publish_on(&topics::TRAIN_REQUEST).unwrap(),
            cancels: node.publish_on(&topics::TRAIN_CANCEL).unwrap(),
            progress: node.subscribe_to(&topics::TRAIN_PROGRESS).unwrap(),
            ready: node.subscribe_to(&topics::SKILL_READY).unwrap(),
            _node: node,
            log: Vec::new(),
            readies: Vec::new(),
        }
    }

    fn pump(&mut self) {
        while let Ok(Some((m, _))) = self.progress.take() {
            eprintln!(
                "progress {} {} steps {} reward {:.3}: {}",
                m.request_id, m.state, m.steps, m.mean_reward, m.message
            );
            self.log.push(m);
        }
        while let Ok(Some((m, _))) = self.ready.take() {
            self.readies.push(m);
        }
    }

    fn of(&self, id: &str) -> Vec<&TrainProgress> {
        self.log.iter().filter(|m| m.request_id == id).collect()
    }

    fn terminal(&self, id: &str) -> Option<&TrainProgress> {
        self.of(id)
            .into_iter()
            .find(|m| matches!(m.state.as_str(), "done" | "cancelled" | "failed"))
    }

    /// Waits until `done` holds, re-sending `resend` every second until the node answers
    /// about `id` (volatile QoS drops what precedes matching; the node ignores duplicates).
    fn wait(
        &mut self,
        node: &JoinHandle<Result<(), NodeError>>,
        id: &str,
        resend: &mut dyn FnMut(&Peer),
        secs: u64,
        done: &dyn Fn(&Peer) -> bool,
    ) -> bool {
        let deadline = Instant::now() + Duration::from_secs(secs);
        let mut sent: Option<Instant> = None;
        while Instant::now() < deadline && !node.is_finished() {
            self.pump();
            if done(self) {
                return true;
            }
            if self.of(id).is_empty() && sent.is_none_or(|t| t.elapsed() > Duration::from_secs(1)) {
                resend(self);
                sent = Some(Instant::now());
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        self.pump();
        done(self)
    }

    /// Sends `req` (until answered) and waits for its terminal progress message.
    fn run(
        &mut self,
        node: &JoinHandle<Result<(), NodeError>>,
        req: TrainRequest,
        secs: u64,
    ) -> TrainProgress {
        let id = req.request_id.clone();
        let ok = self.wait(
            node,
            &id,
            &mut |p: &Peer| p.requests.publish(req.clone()).unwrap(),
            secs,
            &|p: &Peer| p.terminal(&id).is_some(),
        );
        assert!(ok, "no terminal progress for {id}: {:#?}", self.of(&id));
        self.terminal(&id).unwrap().clone()
    }
}

fn request(id: &str, skill: &str, reference: &str, init: &str, budget: u64) -> TrainRequest {
    TrainRequest {
        request_id: id.into(),
        skill_name: skill.into(),
        prompt: String::new(),
        reference_path: reference.into(),
        init_checkpoint: init.into(),
        budget_steps: budget,
        ..Default::default()
    }
}

fn stop(shutdown: Shutdown, node: JoinHandle<Result<(), NodeError>>) {
    shutdown.request();
    node.join().unwrap().expect("node ran and stopped cleanly");
}

fn manifest(dir: &Path) -> trainer::checkpoint::Manifest {
    trainer::checkpoint::load(dir)
        .unwrap_or_else(|e| panic!("no checkpoint in {}: {e}", dir.display()))
        .manifest
}

wia_runtime::dds_test!(
    fn trains_a_skill_with_progress_and_skill_ready() {
        let skills = tempfile::tempdir().unwrap();
        let refs = tempfile::tempdir().unwrap();
        let (shutdown, node) = start(skills.path(), refs.path());
        let mut peer = Peer::new();
        let t0 = Instant::now();
        let end = peer.run(
            &node,
            request("r1", "raise_again", REFERENCE, SKILL, 2 * ITER),
            90,
        );
        let wall = t0.elapsed().as_secs_f64();
        // skill_ready is published before "done"; allow it to arrive.
        let deadline = Instant::now() + Duration::from_secs(5);
        while peer.readies.is_empty() && Instant::now() < deadline {
            peer.pump();
            std::thread::sleep(Duration::from_millis(20));
        }
        stop(shutdown, node);
        eprintln!("request to done: {wall:.1} s");
        assert_eq!(end.state, "done", "{end:#?}");
        let states: Vec<&str> = peer.of("r1").iter().map(|m| m.state.as_str()).collect();
        assert_eq!(states.first(), Some(&"queued"), "{states:?}");
        let iterations: Vec<u64> = peer
            .of("r1")
            .iter()
            .filter(|m| m.state == "running" && m.message.starts_with("iteration"))
            .map(|m| m.steps)
            .collect();
        assert_eq!(
            iterations,
            vec![ITER, 2 * ITER],
            "one message per iteration"
        );
        assert!(
            peer.of("r1")
                .iter()
                .filter(|m| m.message.starts_with("iteration"))
                .all(|m| m.mean_reward.is_finite() && m.mean_reward > 0.0),
            "iteration messages carry the mean reward"
        );
        assert_eq!(end.steps, 2 * ITER);
        assert_eq!(end.budget_steps, 2 * ITER);
        assert!(
            end.tracking_error_m.is_finite() && end.tracking_error_m < 0.5,
            "{end:#?}"
        );
        let ready = peer.readies.first().expect("no skill_ready");
        assert_eq!(ready.request_id, "r1");
        assert_eq!(ready.skill_name, "raise_again");
        assert_eq!(ready.steps, 2 * ITER);
        assert_eq!(ready.prompt, "stand still and raise your right hand");
        // Warm-started from the shipped skill: the arm already follows the reference.
        assert!(
            ready.tracking_error_m < 0.1 && ready.fall_rate == 0.0,
            "warm start lost the skill: {ready:#?}"
        );
        let ck = PathBuf::from(&ready.checkpoint);
        assert!(ck.join("policy.bpk").is_file(), "{}", ck.display());
        assert!(ck.starts_with(std::fs::canonicalize(skills.path()).unwrap()));
        let m = manifest(&ck);
        assert_eq!(m.steps, 2 * ITER);
        assert!(
            m.parent
                .as_deref()
                .is_some_and(|p| p.contains("raise_right_hand")),
            "manifest parent {:?}",
            m.parent
        );
        assert!(m.eval.is_some(), "evaluation stored in the manifest");
    }
);

wia_runtime::dds_test!(
    fn bad_requests_fail_and_the_node_keeps_serving() {
        let skills = tempfile::tempdir().unwrap();
        let refs = tempfile::tempdir().unwrap();
        let (shutdown, node) = start(skills.path(), refs.path());
        let mut peer = Peer::new();
        let missing = refs.path().join("no_such_motion.ref.json");
        let end = peer.run(
            &node,
            request("missing", "m", &missing.display().to_string(), "", ITER),
            30,
        );
        assert_eq!(end.state, "failed", "{end:#?}");
        assert!(
            end.message.contains("no_such_motion.ref.json"),
            "message does not name the file: {}",
            end.message
        );
        // A corrupt reference and an unreadable init checkpoint.
        let corrupt = refs.path().join("corrupt.ref.json");
        std::fs::write(&corrupt, "{ not json").unwrap();
        let end = peer.run(
            &node,
            request("corrupt", "c", &corrupt.display().to_string(), "", ITER),
            30,
        );
        assert_eq!(end.state, "failed", "{end:#?}");
        assert!(end.message.contains("corrupt.ref.json"), "{}", end.message);
        let bad_init = refs.path().join("not_a_checkpoint");
        std::fs::create_dir_all(&bad_init).unwrap();
        let end = peer.run(
            &node,
            request(
                "bad_init",
                "b",
                REFERENCE,
                &bad_init.display().to_string(),
                ITER,
            ),
            30,
        );
        assert_eq!(end.state, "failed", "{end:#?}");
        assert!(end.message.contains("not_a_checkpoint"), "{}", end.message);
        let end = peer.run(&node, request("evil", "../evil", REFERENCE, "", ITER), 30);
        assert_eq!(end.state, "failed", "{end:#?}");
        assert!(end.message.contains(".."), "{}", end.message);
        // No reference_path: the retarget node's file for the prompt, else a clear failure.
        let mut by_prompt = request("unknown_prompt", "", "", "", ITER);
        by_prompt.prompt = "do a backflip".into();
        let end = peer.run(&node, by_prompt, 30);
        assert_eq!(end.state, "failed", "{end:#?}");
        assert!(
            end.message.contains("do_a_backflip.ref.json"),
            "{}",
            end.message
        );
        std::fs::copy(
            REFERENCE,
            refs.path()
                .join("stand_still_and_raise_your_right_hand.ref.json"),
        )
        .unwrap();
        let mut good = request("good", "", "", SKILL, ITER);
        good.prompt = "Stand still and raise your right hand".into();
        let end = peer.run(&node, good, 60);
        stop(shutdown, node);
        assert_eq!(end.state, "done", "{end:#?}");
        assert_eq!(end.steps, ITER);
        assert_eq!(end.skill_name, "stand_still_and_raise_your_right_hand");
        assert!(
            !skills.path().join("evil").exists() && !skills.path().join("../evil").exists(),
            "a bad name must not create a directory"
        );
        for id in ["missing", "corrupt", "bad_init", "evil", "unknown_prompt"] {
            let states: Vec<&str> = peer.of(id).iter().map(|m| m.state.as_str()).collect();
            assert!(
                !states.contains(&"done") && states.last() == Some(&"failed"),
                "{id}: {states:?}"
            );
        }
    }
);

wia_runtime::dds_test!(
    fn cancel_stops_with_a_checkpoint_that_resumes() {
        let skills = tempfile::tempdir().unwrap();
        let refs = tempfile::tempdir().unwrap();
        let (shutdown, node) = start(skills.path(), refs.path());
        let mut peer = Peer::new();
        // A long job, and one queued behind it that is cancelled before it starts.
        let long = request("long", "raise_cancel", REFERENCE, SKILL, 1000 * ITER);
        let queued = request("behind", "other", REFERENCE, "", ITER);
        let running = peer.wait(
            &node,
            "long",
            &mut |p: &Peer| p.requests.publish(long.clone()).unwrap(),
            60,
            &|p: &Peer| {
                p.of("long")
                    .iter()
                    .any(|m| m.state == "running" && m.steps > 0)
            },
        );
        assert!(running, "the job did not start: {:#?}", peer.of("long"));
        let ok = peer.wait(
            &node,
            "behind",
            &mut |p: &Peer| p.requests.publish(queued.clone()).unwrap(),
            20,
            &|p: &Peer| p.of("behind").iter().any(|m| m.state == "queued"),
        );
        assert!(ok, "second request not queued");
        let cancel_until = |p: &mut Peer, id: &str, node: &JoinHandle<Result<(), NodeError>>| {
            let deadline = Instant::now() + Duration::from_secs(60);
            let mut sent: Option<Instant> = None;
            while Instant::now() < deadline && p.terminal(id).is_none() && !node.is_finished() {
                if sent.is_none_or(|t| t.elapsed() > Duration::from_secs(1)) {
                    p.cancels
                        .publish(std_msgs::String { data: id.into() })
                        .unwrap();
                    sent = Some(Instant::now());
                }
                std::thread::sleep(Duration::from_millis(20));
                p.pump();
            }
            p.terminal(id).cloned()
        };
        let behind = cancel_until(&mut peer, "behind", &node).expect("queued job not cancelled");
        assert_eq!(behind.state, "cancelled");
        let end = cancel_until(&mut peer, "long", &node).expect("running job not cancelled");
        assert_eq!(end.state, "cancelled", "{end:#?}");
        assert!(end.steps >= ITER && end.steps < 1000 * ITER, "{end:#?}");
        assert!(
            end.steps.is_multiple_of(ITER),
            "stops at an iteration boundary"
        );
        let run_dir = skills.path().join("raise_cancel");
        assert_eq!(
            manifest(&run_dir).steps,
            end.steps,
            "checkpoint at the stop"
        );
        assert!(peer.readies.is_empty(), "a cancelled job is no skill");
        // The same skill name resumes from that checkpoint, to the new budget.
        let resumed = peer.run(
            &node,
            request("resume", "raise_cancel", REFERENCE, "", end.steps + ITER),
            60,
        );
        // Shutdown stops a running job the same way: a checkpoint at an iteration boundary.
        let last = request("last", "raise_shutdown", REFERENCE, SKILL, 1000 * ITER);
        let started = peer.wait(
            &node,
            "last",
            &mut |p: &Peer| p.requests.publish(last.clone()).unwrap(),
            60,
            &|p: &Peer| {
                p.of("last")
                    .iter()
                    .any(|m| m.state == "running" && m.steps > 0)
            },
        );
        assert!(started, "{:#?}", peer.of("last"));
        stop(shutdown, node);
        let at_shutdown = manifest(&skills.path().join("raise_shutdown")).steps;
        assert!(
            at_shutdown >= ITER && at_shutdown.is_multiple_of(ITER),
            "{at_shutdown}"
        );
        assert_eq!(resumed.state, "done", "{resumed:#?}");
        assert_eq!(resumed.steps, end.steps + ITER);
        assert!(
            peer.of("resume")
                .iter()
                .any(|m| m.message.starts_with("resuming")),
            "{:#?}",
            peer.of("resume")
        );
        assert_eq!(manifest(&run_dir).steps, end.steps + ITER);
        assert!(
            !skills.path().join("other").exists(),
            "the cancelled queued job never ran"
        );
    }
);

wia_runtime::dds_test!(
    fn a_flood_of_train_requests_is_refused_beyond_the_queue_and_the_node_keeps_answering() {
        let skills = tempfile::tempdir().unwrap();
        let refs = tempfile::tempdir().unwrap();
        let (shutdown, node) = start(skills.path(), refs.path());
        let mut peer = Peer::new();
        // A long job runs while the flood arrives.
        let long = request("long", "long_job", REFERENCE, SKILL, 200 * ITER);
        let ok = peer.wait(
            &node,
            "long",
            &mut |p: &Peer| p.requests.publish(long.clone()).unwrap(),
            60,
            &|p: &Peer| p.of("long").iter().any(|m| m.state == "running"),
        );
        assert!(ok, "the long job did not start");
        // Garbage on the subscribed topics, then the flood.
        use wia_runtime::raw::publish_garbage;
        publish_garbage(peer._node.context(), &topics::TRAIN_REQUEST, 9, 50).unwrap();
        publish_garbage(peer._node.context(), &topics::TRAIN_CANCEL, 10, 50).unwrap();
        const FLOOD: usize = 200;
        for k in 0..FLOOD {
            let r = request(
                &format!("flood-{k}"),
                &format!("flood_{k}"),
                REFERENCE,
                SKILL,
                ITER,
            );
            peer.requests.publish(r).unwrap();
        }
        // Every flood request that arrived is queued or refused at once; a request after
        // the flood is answered.
        let after = request("after", "after_job", REFERENCE, SKILL, ITER);
        let answered = peer.wait(
            &node,
            "after",
            &mut |p: &Peer| p.requests.publish(after.clone()).unwrap(),
            60,
            &|p: &Peer| !p.of("after").is_empty(),
        );
        assert!(answered, "no answer to a request after the flood");
        peer.pump();
        let first = |id: &str| {
            peer.of(id)
                .first()
                .map(|m| (m.state.clone(), m.message.clone()))
        };
        let answers: Vec<_> = (0..FLOOD)
            .filter_map(|k| first(&format!("flood-{k}")))
            .collect();
        let queued = answers.iter().filter(|(s, _)| s == "queued").count();
        let refused = answers
            .iter()
            .filter(|(s, m)| s == "failed" && m.contains("queue is full"))
            .count();
        eprintln!(
            "flood of {FLOOD}: {} answered, {queued} queued, {refused} refused",
            answers.len()
        );
        assert_eq!(queued + refused, answers.len(), "{answers:?}");
        assert!(queued <= 8, "{queued} queued beyond max_queued 8");
        assert!(refused > 0, "nothing refused");
        stop(shutdown, node);
    }
);
