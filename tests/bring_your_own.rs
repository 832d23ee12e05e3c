//! Motion in, policy out: `wia retarget` and `wia learn --motion FILE` on hand-made BVH
//! files of several skeleton styles (tests/data) and on a HumanML3D `new_joints` file
//! written by NumPy; refusals name the missing limb; `wia retarget REF.ref.json` re-solves a
//! Digit reference with its balance; `wia export` round-trips through the
//! NumPy loader (scripts/wia_policy.py) in the test venv.

use std::path::Path;
use std::process::{Command, Output};

use end_to_end::{python, repo_root, wia};
use serde_json::Value;

fn run(cmd: &mut Command) -> Output {
    cmd.current_dir(repo_root())
        .env("RUST_BACKTRACE", "0")
        .output()
        .expect("runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// `wia retarget FILE --json` → its report (import included).
fn retarget(file: &Path, out: &Path) -> Value {
    let o = run(Command::new(wia()).args([
        "retarget",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]));
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(out.is_file());
    serde_json::from_slice(&o.stdout).expect("one JSON object")
}

fn joints(v: &Value) -> Vec<&str> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|s| s["joint"].as_str().unwrap())
        .collect()
}

#[test]
fn wia_retarget_reads_bvh_skeletons_and_reports_what_it_mapped_and_filled() {
    let tmp = tempfile::tempdir().unwrap();
    let data = repo_root().join("tests/data");
    let mixamo = retarget(
        &data.join("mixamo_wave_cm.bvh"),
        &tmp.path().join("m.ref.json"),
    );
    let i = &mixamo["import"];
    assert_eq!(i["format"], "bvh");
    assert!(
        i["units"].as_str().unwrap().starts_with("centimetres"),
        "{i}"
    );
    assert_eq!(joints(&i["mapped"]).len(), 22);
    assert!(joints(&i["filled"]).is_empty());
    // 45 frames at 30 fps → 1.5 s at the project's 20 fps, then 50 Hz on Digit.
    assert_eq!(
        (i["source_frames"].as_u64(), i["frames"].as_u64()),
        (Some(45), Some(30))
    );
    assert_eq!(mixamo["frames"], 73);
    assert!(
        mixamo["ee_error_mean_m"].as_f64().unwrap() < 0.05,
        "{mixamo}"
    );

    let minimal = retarget(
        &data.join("hips_spine_head_inches.bvh"),
        &tmp.path().join("h.ref.json"),
    );
    let i = &minimal["import"];
    assert!(i["units"].as_str().unwrap().starts_with("inches"), "{i}");
    let filled = joints(&i["filled"]);
    for j in [
        "spine2",
        "spine3",
        "neck",
        "left_collar",
        "right_collar",
        "left_foot",
    ] {
        assert!(filled.contains(&j), "{j} not filled: {filled:?}");
    }
    assert_eq!(joints(&i["mapped"]).len() + filled.len(), 22);
    // The same body moving the same way: Digit tracks both alike.
    let d =
        minimal["ee_error_mean_m"].as_f64().unwrap() - mixamo["ee_error_mean_m"].as_f64().unwrap();
    assert!(d.abs() < 0.01, "{minimal} vs {mixamo}");
}

#[test]
fn wia_retarget_refuses_a_skeleton_without_a_left_arm_naming_it() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("x.ref.json");
    let o = run(Command::new(wia()).args([
        "retarget",
        "tests/data/hips_spine_head_no_left_arm.bvh",
        "--out",
        out.to_str().unwrap(),
    ]));
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("no left arm") && e.contains("left_elbow"), "{e}");
    assert!(!e.contains("right arm"), "{e}");
    assert!(!out.exists());
    // Not a motion file at all.
    let o =
        run(Command::new(wia()).args(["retarget", "Cargo.toml", "--out", out.to_str().unwrap()]));
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("expected a .bvh file"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn wia_retarget_rebalances_a_digit_reference_and_refuses_a_broken_one() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("kick.ref.json");
    let o = run(Command::new(wia()).args([
        "retarget",
        "skills/kick/reference.ref.json",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]));
    assert!(o.status.success(), "{}", stderr(&o));
    let v: Value = serde_json::from_slice(&o.stdout).expect("one JSON object");
    let (before, after) = (&v["balance_before"], &v["balance"]);
    assert!(after["single_support_frames"].as_u64().unwrap() > 50, "{v}");
    assert!(after["max_m"].as_f64().unwrap() < 0.015, "{v}");
    assert!(
        after["mean_m"].as_f64().unwrap() <= before["mean_m"].as_f64().unwrap(),
        "{v}"
    );
    let written: Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
    let notes = written["provenance"]["notes"].to_string();
    assert!(notes.contains("rebalanced"), "{notes}");
    // A reference of the wrong robot's joints is refused by name, and nothing is written.
    let bad = tmp.path().join("bad.ref.json");
    let mut broken = written.clone();
    broken["joint_names"][0] = Value::from("tail_joint");
    std::fs::write(&bad, broken.to_string()).unwrap();
    let out2 = tmp.path().join("out2.ref.json");
    let o = run(Command::new(wia()).args([
        "retarget",
        bad.to_str().unwrap(),
        "--out",
        out2.to_str().unwrap(),
    ]));
    assert!(!o.status.success());
    assert!(stderr(&o).contains("tail_joint"), "{}", stderr(&o));
    assert!(!out2.exists());
}

#[test]
fn a_humanml3d_new_joints_file_written_by_numpy_retargets_as_the_same_motion_in_the_projects_npy() {
    let tmp = tempfile::tempdir().unwrap();
    let ours = tmp.path().join("ours.npy");
    let hml = tmp.path().join("000021.npy");
    // A synthetic corpus clip in the project's frame (z up) …
    let clip = &human_motion::corpus::generate(3, 1).clips[0];
    clip.motion.save_npy(&ours).unwrap();
    // … turned into HumanML3D's y-up layout by NumPy: (x, y, z)_ours = (z, x, y)_HumanML3D.
    let o = run(Command::new(python()).args([
        "-c",
        "import sys, numpy as np\n\
         a = np.load(sys.argv[1])\n\
         assert a.dtype == np.float32 and a.shape[1:] == (22, 3), a.shape\n\
         np.save(sys.argv[2], np.ascontiguousarray(a[:, :, [1, 2, 0]]))",
        ours.to_str().unwrap(),
        hml.to_str().unwrap(),
    ]));
    assert!(o.status.success(), "{}", stderr(&o));
    let a = retarget(&ours, &tmp.path().join("a.ref.json"));
    let b = retarget(&hml, &tmp.path().join("b.ref.json"));
    assert_eq!(a["import"]["format"], "wia_npy");
    assert_eq!(b["import"]["format"], "humanml3d_new_joints");
    for k in [
        "frames",
        "ee_error_mean_m",
        "ee_error_max_m",
        "joint_limit_violations",
    ] {
        assert_eq!(a[k], b[k], "{k}");
    }
}

#[test]
fn wia_learn_trains_on_the_users_bvh_without_text_to_motion() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("mine");
    let conversation = tmp.path().join("conversation.json");
    let o = run(Command::new(wia())
        .args([
            "learn",
            "my mocap wave",
            "--motion",
            "tests/data/hips_spine_head_inches.bvh",
            "--budget-steps",
            "1",
            "--no-library",
            "--out",
            out.to_str().unwrap(),
            "--json",
        ])
        .env("WIA_LOCAL_SKILLS", tmp.path().join("library"))
        .env("WIA_CONVERSATION", &conversation));
    // One iteration does not learn the skill (exit 1); the run and its summary are there.
    let s: Value =
        serde_json::from_slice(&o.stdout).unwrap_or_else(|e| panic!("{e}: {}", stderr(&o)));
    assert_eq!(s["prompt"], "my mocap wave");
    assert_eq!(s["skill"], "my_mocap_wave");
    assert!(
        s["motion_source"]
            .as_str()
            .unwrap()
            .contains("hips_spine_head_inches.bvh")
    );
    assert_eq!(s["import"]["format"], "bvh");
    assert!(joints(&s["import"]["filled"]).contains(&"neck"));
    assert!(s["train"]["steps"].as_u64().unwrap() > 0);
    assert_eq!(o.status.success(), s["learned"] == true, "{}", stderr(&o));
    assert!(out.join("reference.ref.json").is_file());
    assert!(out.join("human_motion.npy").is_file());
    let r: Value =
        serde_json::from_slice(&std::fs::read(out.join("reference.ref.json")).unwrap()).unwrap();
    assert!(r.to_string().contains("hips_spine_head_inches.bvh"));
    // The user's motion is not a turn of the conversation.
    assert!(!conversation.exists());
    // A motion that is not a file is refused before anything runs.
    let o = run(Command::new(wia()).args(["learn", "x", "--motion", "missing.bvh"]));
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("missing.bvh is not a file"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn wia_export_round_trips_through_the_numpy_loader() {
    let tmp = tempfile::tempdir().unwrap();
    // The kick sees the reference ahead and its previous action; the raise hand only the
    // robot and the phase.
    for (skill, dim) in [("kick", 177), ("raise_right_hand", 70)] {
        let out = tmp.path().join(skill);
        let o = run(Command::new(wia()).args([
            "export",
            skill,
            "--out",
            out.to_str().unwrap(),
            "--json",
        ]));
        assert!(o.status.success(), "{}", stderr(&o));
        let rep: Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(rep["observation_dim"], dim);
        assert_eq!(rep["recorded_steps"], 100);
        let d: Value =
            serde_json::from_slice(&std::fs::read(out.join("policy.json")).unwrap()).unwrap();
        assert_eq!(d["motors"].as_array().unwrap().len(), 20);
        assert_eq!(d["observation"]["names"].as_array().unwrap().len(), dim);
        assert_eq!(d["control_rate_hz"], 50.0);
        // The copy next to the export, run by the venv's NumPy.
        let o = run(Command::new(python()).args([
            out.join("wia_policy.py").to_str().unwrap(),
            out.to_str().unwrap(),
        ]));
        assert!(o.status.success(), "{}", stderr(&o));
        let c: Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(c["steps"], 100);
        assert!(
            c["max_abs_diff_action"].as_f64().unwrap() <= 1e-5,
            "{skill}: {c}"
        );
        assert!(
            c["max_abs_diff_target_rad"].as_f64().unwrap() <= 1e-5,
            "{skill}: {c}"
        );
        assert!(
            c["max_abs_diff_observation"].as_f64().unwrap() <= 1e-9,
            "{skill}: {c}"
        );
        assert!(
            c["max_abs_diff_anchor"].as_f64().unwrap() <= 1e-9,
            "{skill}: {c}"
        );
    }
    let o = run(Command::new(wia()).args(["export", "no_such_skill", "--out", "/nonexistent"]));
    assert!(!o.status.success());
    assert!(stderr(&o).contains("no_such_skill"), "{}", stderr(&o));
}
