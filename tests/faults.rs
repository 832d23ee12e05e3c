//! Fault tests: runs killed with SIGKILL at moments spread over their work, then resumed or
//! listed. Nothing valid may be lost: a training run resumes from a complete checkpoint with
//! no fewer steps than it had, and a library skill that `wia learn` was replacing is still
//! there, complete.

use std::path::Path;
use std::process::Command;
use std::time::Duration;

use end_to_end::{Process, repo_root, wia};

const T: Duration = Duration::from_secs(600);

/// The delays before each kill (ms): fixed, so the test is the same every run, and spread so
/// that some land inside a checkpoint save (every iteration saves below).
const KILL_AFTER_MS: [u64; 6] = [900, 1400, 1750, 2100, 2600, 3300];

fn train(run: &Path, config: &Path, steps: u64) -> Command {
    let mut cmd = Command::new(wia());
    cmd.current_dir(repo_root()).args([
        "train",
        "skills/raise_right_hand/reference.ref.json",
        "--out",
        run.to_str().unwrap(),
        "--steps",
        &steps.to_string(),
        "--config",
        config.to_str().unwrap(),
        "--json",
    ]);
    cmd
}

#[test]
fn a_training_run_killed_during_its_checkpoints_resumes_each_time() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    let config = tmp.path().join("config.json");
    // Small iterations that each end with a checkpoint, so kills land in saves.
    std::fs::write(
        &config,
        r#"{"envs": 8, "rollout": 16, "checkpoint_every_s": 0.0, "threads": 1}"#,
    )
    .unwrap();
    // A budget no run reaches before its kill (about 1,500 steps/s with a save per
    // iteration); a resumed run keeps the largest budget it was given.
    const BUDGET: u64 = 20_000;
    let mut steps = 0u64;
    let mut kills = 0;
    for delay in KILL_AFTER_MS {
        let p = Process::spawn(train(&run, &config, BUDGET));
        std::thread::sleep(Duration::from_millis(delay));
        p.kill_hard();
        drop(p);
        let dir = match trainer::checkpoint::resolve(&run) {
            Ok(dir) => dir,
            // Killed before its first checkpoint was complete (`checkpoints/` holds only the
            // temporary one): there was nothing to lose yet.
            Err(_) if steps == 0 => continue,
            Err(e) => panic!("no checkpoint to resume after a kill at {delay} ms: {e}"),
        };
        kills += 1;
        let loaded = trainer::checkpoint::load(&dir)
            .unwrap_or_else(|e| panic!("{} does not load: {e}", dir.display()));
        assert!(
            loaded.manifest.steps >= steps,
            "a kill lost steps: {} after {steps}",
            loaded.manifest.steps
        );
        steps = loaded.manifest.steps;
    }
    assert!(kills >= 3, "only {kills} kills after the first checkpoint");
    assert!(steps > 0 && steps < BUDGET, "{steps}");
    // The run then finishes from where it was.
    let mut p = Process::spawn(train(&run, &config, BUDGET));
    let line = p.wait_line(T, |l| l.starts_with('{'));
    let (ok, lines) = p.finish(T);
    assert!(ok, "the resumed run failed: {lines:?}");
    let out: serde_json::Value = serde_json::from_str(&line).unwrap();
    assert!(out["steps"].as_u64().unwrap() >= BUDGET, "{out}");
}

#[test]
fn a_learn_killed_while_it_replaces_a_library_skill_leaves_a_complete_skill() {
    let tmp = tempfile::tempdir().unwrap();
    let library = tmp.path().join("library");
    let learn = |out: &str| {
        let mut cmd = Command::new(wia());
        cmd.current_dir(repo_root())
            .env("WIA_LOCAL_SKILLS", &library)
            .env("WIA_CONVERSATION", tmp.path().join("conversation.json"))
            .args([
                "learn",
                "raise your right hand",
                "--budget-steps",
                "4096",
                "--keep-unlearned",
                "--out",
                tmp.path().join(out).to_str().unwrap(),
                "--json",
            ]);
        cmd
    };
    let (ok, lines) = Process::spawn(learn("first")).finish(T);
    assert!(ok, "the first learn failed: {lines:?}");
    let skills: Vec<_> = std::fs::read_dir(&library)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(skills.len(), 1, "{skills:?}");
    let name = skills[0].file_name().unwrap().to_owned();
    // Later runs of the same command replace that skill; kill them at moments spread over
    // the whole run (the replacement is its last step).
    for (k, delay) in [3000u64, 6000, 9000, 12000].into_iter().enumerate() {
        let p = Process::spawn(learn(&format!("again{k}")));
        std::thread::sleep(Duration::from_millis(delay));
        p.kill_hard();
        drop(p);
        let skill = library.join(&name);
        assert!(
            skill.join("manifest.json").is_file() && skill.join("policy.bpk").is_file(),
            "the library skill is incomplete after a kill at {delay} ms"
        );
        trainer::checkpoint::load(&skill)
            .unwrap_or_else(|e| panic!("the library skill does not load after a kill: {e}"));
    }
}
