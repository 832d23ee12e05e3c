//! The main job end to end: `wia learn` from a command to a trained skill in the library,
//! with its files; the bags it writes decode with the Python MCAP tools; the next command
//! of the conversation refines the new skill's prompt and picks it as the closest skill.

use std::process::Command;
use std::time::Duration;

use end_to_end::{Process, read_with_python, repo_root, wia};
use wia_runtime::topics;

const T: Duration = Duration::from_secs(600);

fn wia_in(dir: &std::path::Path, library: &std::path::Path, args: &[&str]) -> Process {
    let mut cmd = Command::new(wia());
    cmd.args(args)
        .current_dir(repo_root())
        .env("WIA_LOCAL_SKILLS", library)
        .env("WIA_CONVERSATION", dir.join("conversation.json"));
    Process::spawn(cmd)
}

#[test]
fn wia_learn_trains_a_skill_from_a_command_and_the_conversation_continues() {
    let tmp = tempfile::tempdir().unwrap();
    let library = tmp.path().join("library");
    let out = tmp.path().join("wave");
    let mut p = wia_in(
        tmp.path(),
        &library,
        &[
            "learn",
            "wave to a friend",
            "--budget-steps",
            "8192",
            "--out",
            out.to_str().unwrap(),
            "--json",
        ],
    );
    let line = p.wait_line(T, |l| l.starts_with('{'));
    let (ok, lines) = p.finish(T);
    assert!(ok, "wia learn failed: {lines:?}");
    let s: serde_json::Value = serde_json::from_str(&line).unwrap();
    let prompt = s["prompt"].as_str().unwrap().to_string();
    assert!(prompt.contains("wave"), "{prompt}");
    // A shipped arm-gesture skill (the wave, or the raise-hand one the paper warm-starts
    // the wave from) is the closest: a warm start.
    let closest = s["closest_prompt_in_history"]
        .as_str()
        .expect("a closest skill");
    assert!(
        closest.contains("wave") || closest.contains("raise"),
        "{closest}"
    );
    assert!(s["init_checkpoint"].as_str().unwrap().contains("skills"));
    assert_eq!(s["train"]["steps"], 8192);
    assert!(s["eval"]["fall_rate"].as_f64().is_some());
    assert!(s["rollout"]["targets_published"].as_u64().unwrap() > 0);
    for f in [
        "reference.ref.json",
        "human_motion.npy",
        "motion_frames.png",
        "reward_curve.png",
        "skill.gif",
        "session.mcap",
        "rollout.mcap",
        "summary.json",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let skill = std::path::PathBuf::from(s["skill_dir"].as_str().unwrap());
    assert!(skill.join("manifest.json").is_file());
    // The turn was recorded once the skill was in the library.
    let conv: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(tmp.path().join("conversation.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(conv["turns"].as_array().unwrap().len(), 1, "{conv}");
    assert_eq!(conv["current_prompt"], prompt.as_str());

    // Every pipeline topic decodes with the Python MCAP tools, in order.
    let bag = read_with_python(&out.join("session.mcap"), false);
    let recorded: Vec<&str> = bag["messages"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["topic"].as_str().unwrap())
        .collect();
    for t in [
        &topics::COMMAND.absolute(),
        &topics::MOTION_PROMPT.absolute(),
        &topics::REFINE_STATUS.absolute(),
        &topics::HUMAN_MOTION.absolute(),
        &topics::REFERENCE_TRAJECTORY.absolute(),
        &topics::TRAIN_PROGRESS.absolute(),
        &topics::SKILL_READY.absolute(),
    ] {
        assert!(recorded.contains(&t.as_str()), "{t} not in {recorded:?}");
    }
    let refine = bag["messages"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["topic"] == topics::REFINE_STATUS.absolute())
        .unwrap();
    assert_eq!(refine["data"]["prompt"], prompt.as_str());
    let rollout = read_with_python(&out.join("rollout.mcap"), false);
    let n_targets = rollout["messages"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|m| m["topic"] == topics::JOINT_TARGETS.absolute())
        .count();
    assert!(n_targets > 50, "{n_targets} joint_targets in rollout.mcap");

    // skill.gif animates that rollout: it decodes (the gif crate's decoder) to the frames
    // the summary reports, small, and the robot moves.
    let anim = &s["rollout"]["animation"];
    let gif = figures::read_frames(&out.join("skill.gif")).unwrap();
    assert_eq!(gif.canvases.len() as u64, anim["frames"].as_u64().unwrap());
    assert!(gif.canvases.len() >= 25, "{anim}");
    assert!(anim["bytes"].as_u64().unwrap() < 2_000_000, "{anim}");
    assert_ne!(gif.canvases.first(), gif.canvases.last());

    // `wia skills` lists it; the next command refines its prompt and picks it.
    let p = wia_in(tmp.path(), &library, &["skills", "--json"]);
    let (ok, lines) = p.finish(T);
    assert!(ok);
    assert!(lines.join("\n").contains(&prompt), "{lines:?}");
    let p = wia_in(
        tmp.path(),
        &library,
        &["refine", "slower", "--dry-run", "--json"],
    );
    let (ok, lines) = p.finish(T);
    assert!(ok, "{lines:?}");
    let r: serde_json::Value = serde_json::from_str(&lines.join("\n")).unwrap();
    // The closest skill is a wave (the one just trained or the shipped one: both are
    // compatible and close), and the new prompt keeps the wave and slows it.
    let closest = r["closest_prompt_in_history"]
        .as_str()
        .expect("a closest skill");
    assert!(closest.contains("wave"), "{r}");
    assert!(
        r["motion_history"]
            .as_array()
            .unwrap()
            .iter()
            .any(|p| p == prompt.as_str()),
        "the trained skill is in the history: {r}"
    );
    assert!(r["prompt"].as_str().unwrap().contains("slow"), "{r}");
    assert_ne!(r["prompt"], prompt.as_str(), "{r}");

    // Re-running into the same directory after the motion changed (here: the run's record of
    // its reference is altered, as a new text-to-motion model would change the motion) keeps
    // the old run beside the new one instead of failing or resuming on the wrong motion.
    let latest = std::fs::read_to_string(out.join("run/latest")).unwrap();
    let manifest = out
        .join("run/checkpoints")
        .join(latest.trim())
        .join("manifest.json");
    let mut m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&manifest).unwrap()).unwrap();
    m["reference_sha256"] = "0123456789abcdef".into();
    std::fs::write(&manifest, m.to_string()).unwrap();
    let p = wia_in(
        tmp.path(),
        &library,
        &[
            "learn",
            "wave to a friend",
            "--budget-steps",
            "1024",
            "--out",
            out.to_str().unwrap(),
            "--json",
        ],
    );
    let (ok, lines) = p.finish(T);
    assert!(ok, "the re-run failed: {lines:?}");
    assert!(
        out.join("run.0123456789ab/latest").is_file(),
        "old run kept"
    );
    assert!(out.join("run/latest").is_file(), "new run written");
}

#[test]
fn a_learn_that_fails_after_the_refine_step_leaves_the_conversation_as_it_was() {
    let tmp = tempfile::tempdir().unwrap();
    let library = tmp.path().join("library");
    let conversation = tmp.path().join("conversation.json");
    let before = r#"{"current_prompt": "a person walks forward", "turns": []}"#;
    std::fs::write(&conversation, before).unwrap();
    // The output directory cannot be made (a file is in the way): the run fails after the
    // command was refined.
    let blocked = tmp.path().join("blocked");
    std::fs::write(&blocked, "a file").unwrap();
    let p = wia_in(
        tmp.path(),
        &library,
        &["learn", "slow down", "--out", blocked.to_str().unwrap()],
    );
    let (ok, lines) = p.finish(T);
    assert!(!ok, "the run should fail: {lines:?}");
    assert_eq!(std::fs::read_to_string(&conversation).unwrap(), before);
}
