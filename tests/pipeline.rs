//! The language → skill pipeline end to end, as a user drives it: `wia launch` of the nodes
//! and a language command from an Eclipse Cyclone DDS peer (standing in for `ros2 topic
//! pub`), inside a private network namespace. A small training budget keeps each test well
//! under two minutes on two cores: these tests check the pipeline, not the skill's quality.

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use end_to_end::Process;
use msgs::wia_msgs::{RefineResult, SkillReady, TrainProgress};
use wia_runtime::{Node, RosArgs, dds_test, topics};

/// Longest wait for a trained skill.
const T: Duration = Duration::from_secs(240);

/// `wia launch` of `nodes` in `dir` (its working directory: references, motions), with the
/// shipped parameter files, a library of the shipped skills plus `dir/local`, a fresh
/// conversation, and a small training budget.
fn launch(dir: &Path, nodes: &str, seconds: u32) -> Process {
    let root = end_to_end::repo_root();
    let mut cmd = Command::new(end_to_end::wia());
    cmd.current_dir(dir)
        .env("WIA_SKILLS", root.join("skills"))
        .env("WIA_LOCAL_SKILLS", dir.join("local"))
        .env("WIA_CONVERSATION", dir.join("conversation.json"))
        .args(["launch", "--nodes", nodes, "--params-dir"])
        .arg(root.join("params"))
        .args(["--seconds", &seconds.to_string(), "--"])
        // Each `-p` reaches the nodes that have the parameter.
        .args([
            "-p",
            "budget_steps:=20480",
            "-p",
            "envs:=16",
            "-p",
            "eval_episodes:=1",
            "-p",
            "eval_seconds:=4.0",
            "-p",
            "seconds:=3.0",
        ]);
    Process::spawn(cmd)
}

/// What an observer node sees of the pipeline.
struct Observer {
    _node: Node,
    status: wia_runtime::node::Subscription<RefineResult>,
    progress: wia_runtime::node::Subscription<TrainProgress>,
    ready: wia_runtime::node::Subscription<SkillReady>,
    statuses: Vec<RefineResult>,
    progresses: Vec<TrainProgress>,
    readies: Vec<SkillReady>,
}

impl Observer {
    fn new() -> Observer {
        let mut node = Node::new("observer", &RosArgs::default()).unwrap();
        Observer {
            status: node.subscribe_to(&topics::REFINE_STATUS).unwrap(),
            progress: node.subscribe_to(&topics::TRAIN_PROGRESS).unwrap(),
            ready: node.subscribe_to(&topics::SKILL_READY).unwrap(),
            _node: node,
            statuses: Vec::new(),
            progresses: Vec::new(),
            readies: Vec::new(),
        }
    }

    fn pump(&mut self) {
        while let Ok(Some((m, _))) = self.status.take() {
            eprintln!("refine_status: {} {} {}", m.request_id, m.status, m.message);
            self.statuses.push(m);
        }
        while let Ok(Some((m, _))) = self.progress.take() {
            self.progresses.push(m);
        }
        while let Ok(Some((m, _))) = self.ready.take() {
            eprintln!("skill_ready: {m:?}");
            self.readies.push(m);
        }
    }

    /// The request id refine_chat gave `command`.
    fn request_of(&self, command: &str) -> Option<String> {
        self.statuses
            .iter()
            .find(|s| s.command == command && s.status == "refined")
            .map(|s| s.request_id.clone())
    }

    /// The skill announced for `command`'s request.
    fn ready_for(&self, command: &str) -> Option<SkillReady> {
        let id = self.request_of(command)?;
        self.readies.iter().find(|r| r.request_id == id).cloned()
    }

    fn failure(&self) -> Option<&RefineResult> {
        self.statuses.iter().find(|s| s.status == "failed")
    }
}

dds_test!(
    fn one_command_published_once_becomes_the_skill_the_robot_runs() {
        let tmp = tempfile::tempdir().unwrap();
        let command = "raise your left hand";
        let launch = launch(
            tmp.path(),
            "digit_sim,policy_runner,text_to_motion,retarget,trainer,refine_chat",
            280,
        );
        let mut obs = Observer::new();
        let mut peer = Node::new("robot_observer", &RosArgs::default()).unwrap();
        let diagnostics = peer.subscribe_to(&topics::DIAGNOSTICS).unwrap();
        let targets = peer.subscribe_to(&topics::JOINT_TARGETS).unwrap();
        let odom = peer.subscribe_to(&topics::ODOM).unwrap();
        // `ros2 topic pub --once /command std_msgs/msg/String "{data: 'raise your left hand'}"`
        let json = format!(r#"{{"data": "{command}"}}"#);
        let publisher = end_to_end::cyclone_publish(
            &topics::COMMAND.absolute(),
            "std_msgs/msg/String",
            &json,
            1,
            1.0,
            &["--settle", "1.0", "--timeout", "120"],
        );
        let start = Instant::now();
        let mut ready = None;
        let mut min_height = f64::INFINITY;
        while ready.is_none() && start.elapsed() < T {
            obs.pump();
            if let Some(f) = obs.failure() {
                panic!("the pipeline failed: {f:?}");
            }
            ready = obs.ready_for(command);
            while let Ok(Some((o, _))) = odom.take() {
                min_height = min_height.min(o.pose.pose.position.z);
            }
            while let Ok(Some(_)) = targets.take() {}
            std::thread::sleep(Duration::from_millis(50));
        }
        let (ok, _) = publisher.finish(Duration::from_secs(30));
        assert!(ok, "the Cyclone publisher failed");
        let ready = ready.unwrap_or_else(|| {
            panic!(
                "no skill_ready for {command:?} within {T:?}; statuses {:#?}",
                obs.statuses
            )
        });
        eprintln!(
            "skill ready after {:.1} s: {}",
            start.elapsed().as_secs_f64(),
            ready.skill_name
        );
        // The runner switches to the new skill and drives the robot with it.
        let switched = Instant::now();
        let (mut running_new, mut n_targets, mut height_after) = (false, 0usize, f64::INFINITY);
        while switched.elapsed() < Duration::from_secs(30) && !(running_new && n_targets >= 150) {
            while let Ok(Some((m, _))) = diagnostics.take() {
                let s = &m.status[0];
                let value = |k: &str| {
                    s.values
                        .iter()
                        .find(|kv| kv.key == k)
                        .map(|kv| kv.value.clone())
                        .unwrap_or_default()
                };
                let now_new = value("skill") == ready.skill_name
                    && matches!(value("mode").as_str(), "running" | "blending");
                if now_new && !running_new {
                    // Count only targets published while the new skill runs.
                    while let Ok(Some(_)) = targets.take() {}
                    n_targets = 0;
                }
                running_new |= now_new;
            }
            while let Ok(Some(_)) = targets.take() {
                if running_new {
                    n_targets += 1;
                }
            }
            while let Ok(Some((o, _))) = odom.take() {
                min_height = min_height.min(o.pose.pose.position.z);
                if running_new {
                    height_after = height_after.min(o.pose.pose.position.z);
                }
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        launch.interrupt();
        let (ok, lines) = launch.finish(Duration::from_secs(60));
        assert!(
            running_new,
            "policy_runner never ran {} ({:?})",
            ready.skill_name, lines
        );
        assert!(
            n_targets >= 150,
            "{n_targets} /joint_targets from the new skill"
        );
        assert!(
            height_after > 0.8 && min_height > 0.8,
            "the robot fell: pelvis at {height_after:.3} m under the new skill, {min_height:.3} m lowest"
        );
        assert!(ok, "wia launch exited with an error: {lines:?}");
        // One command, one request, through every stage.
        let id = obs.request_of(command).unwrap();
        let ids: std::collections::BTreeSet<&str> = obs
            .progresses
            .iter()
            .map(|p| p.request_id.as_str())
            .collect();
        assert_eq!(ids.into_iter().collect::<Vec<_>>(), vec![id.as_str()]);
    }
);

dds_test!(
    fn a_command_repeated_at_one_hertz_trains_once() {
        let tmp = tempfile::tempdir().unwrap();
        let command = "raise your left hand";
        let launch = launch(
            tmp.path(),
            "text_to_motion,retarget,trainer,refine_chat",
            200,
        );
        let mut obs = Observer::new();
        // `ros2 topic pub /command …` without --once: 1 Hz, here for 12 s.
        let json = format!(r#"{{"data": "{command}"}}"#);
        let publisher = end_to_end::cyclone_publish(
            &topics::COMMAND.absolute(),
            "std_msgs/msg/String",
            &json,
            12,
            1.0,
            &["--settle", "1.0", "--timeout", "120"],
        );
        let start = Instant::now();
        while obs.ready_for(command).is_none() && start.elapsed() < T {
            obs.pump();
            if let Some(f) = obs.failure() {
                panic!("the pipeline failed: {f:?}");
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        let (ok, _) = publisher.finish(Duration::from_secs(60));
        assert!(ok, "the Cyclone publisher failed");
        // Anything a late copy would have started has had time to show.
        let settle = Instant::now();
        while settle.elapsed() < Duration::from_secs(4) {
            obs.pump();
            std::thread::sleep(Duration::from_millis(50));
        }
        launch.interrupt();
        let (ok, lines) = launch.finish(Duration::from_secs(60));
        assert!(ok, "wia launch exited with an error: {lines:?}");
        assert!(
            obs.ready_for(command).is_some(),
            "no skill_ready; statuses {:#?}",
            obs.statuses
        );
        let refined = obs
            .statuses
            .iter()
            .filter(|s| s.status == "refined")
            .count();
        let repeats = obs.statuses.iter().filter(|s| s.status == "repeat").count();
        let jobs: std::collections::BTreeSet<&str> = obs
            .progresses
            .iter()
            .map(|p| p.request_id.as_str())
            .collect();
        assert_eq!(refined, 1, "{:#?}", obs.statuses);
        assert!(repeats >= 8, "{repeats} repeats: {:#?}", obs.statuses);
        assert_eq!(jobs.len(), 1, "training jobs: {jobs:?}");
        assert_eq!(obs.readies.len(), 1, "{:#?}", obs.readies);
    }
);
