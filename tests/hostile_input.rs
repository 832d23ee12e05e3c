//! Hostile input never crashes: every parser of external data (BVH, .npy, reference files,
//! URDF, checkpoint state, MCAP bags, CDR from the network, typed and schema-driven) is fed
//! seeded mutations of a valid input — bytes flipped, set to edge values, ranges deleted,
//! duplicated or truncated, digits spliced in — and must return (`Ok` or an error), never
//! panic. The seeds are fixed, so a failure names a case that reproduces.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;
use std::process::Command;

use end_to_end::{repo_root, wia};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A mutation of `seed`: one to eight edits.
fn mutate(seed: &[u8], rng: &mut ChaCha8Rng) -> Vec<u8> {
    let mut b = seed.to_vec();
    for _ in 0..rng.random_range(1..=8) {
        if b.is_empty() {
            b.push(rng.random());
            continue;
        }
        let i = rng.random_range(0..b.len());
        match rng.random_range(0..7) {
            0 => b[i] ^= 1 << rng.random_range(0..8),
            1 => {
                b[i] =
                    [0u8, 0xff, 0x7f, 0x80, b'{', b'-', b'9', b'\n', b' '][rng.random_range(0..9)]
            }
            2 => {
                let end = (i + rng.random_range(1..64)).min(b.len());
                b.drain(i..end);
            }
            3 => {
                let end = (i + rng.random_range(1..64)).min(b.len());
                let chunk = b[i..end].to_vec();
                let at = rng.random_range(0..=b.len());
                b.splice(at..at, chunk);
            }
            4 => b.truncate(i),
            5 => {
                let digits = [
                    "0",
                    "-1",
                    "4294967295",
                    "1e308",
                    "NaN",
                    "99999999999",
                    "256",
                ][rng.random_range(0..7)];
                b.splice(i..i, digits.bytes());
            }
            _ => b[i] = rng.random(),
        }
    }
    b
}

/// Runs `parse` on `cases` mutations of `seed`; a panic fails with the case number.
fn fuzz(name: &str, seed: &[u8], cases: usize, mut parse: impl FnMut(&[u8])) {
    let mut rng = ChaCha8Rng::seed_from_u64(0x5eed ^ name.len() as u64);
    // The valid input itself parses without a panic too.
    parse(seed);
    for case in 0..cases {
        let input = mutate(seed, &mut rng);
        if catch_unwind(AssertUnwindSafe(|| parse(&input))).is_err() {
            let dump = std::env::temp_dir().join(format!("hostile-{name}-{case}.bin"));
            let _ = std::fs::write(&dump, &input);
            panic!("{name}: case {case} panicked (input in {})", dump.display());
        }
    }
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// Writes each case to `file` in a temporary directory and imports it as `wia retarget
/// FILE` and `wia learn --motion FILE` do (parse, skeleton mapping, resampling).
fn fuzz_motion_file(name: &str, file: &str, seed: &[u8], cases: usize) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(file);
    let opts = human_motion::import::ImportOptions::default();
    fuzz(name, seed, cases, |b| {
        std::fs::write(&path, b).unwrap();
        let _ = human_motion::import::import_motion(&path, &opts);
    });
}

#[test]
fn bvh_files() {
    for f in ["mixamo_wave_cm.bvh", "hips_spine_head_inches.bvh"] {
        let seed = std::fs::read(repo_root().join("tests/data").join(f)).unwrap();
        fuzz_motion_file(f, "motion.bvh", &seed, 2000);
        // The parser alone on text that is not even UTF-8.
        fuzz(&format!("{f} text"), &seed, 2000, |b| {
            let _ = human_motion::bvh::Bvh::parse(&text(b), Path::new(f));
        });
    }
}

#[test]
fn npy_arrays() {
    let wave = retarget::skill_motion(human_motion::corpus::Skill::Wave, 0);
    let m = human_motion::Motion::new(wave.fps, wave.frames[..20].to_vec()).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let seed_path = dir.path().join("walk.npy");
    m.save_npy(&seed_path).unwrap();
    let seed = std::fs::read(&seed_path).unwrap();
    fuzz_motion_file("npy", "motion.npy", &seed, 3000);
    fuzz("npy bytes", &seed, 3000, |b| {
        let _ = human_motion::npy::NpyArray::from_bytes(b, &seed_path);
    });
}

#[test]
fn reference_files() {
    let full =
        std::fs::read_to_string(repo_root().join("skills/raise_right_hand/reference.ref.json"))
            .unwrap();
    // A short clip keeps each case fast; its structure is the real file's.
    let mut v: serde_json::Value = serde_json::from_str(&full).unwrap();
    v["frames"].as_array_mut().unwrap().truncate(4);
    let seed = serde_json::to_vec_pretty(&v).unwrap();
    let model = robot_model::RobotModel::digit();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("r.ref.json");
    fuzz("reference", &seed, 2000, |b| {
        std::fs::write(&path, b).unwrap();
        if let Ok(r) = robot_model::reference::ReferenceMotion::load(&path)
            && r.validate(&model).is_ok()
        {
            let _ = r.state(&model, 0);
            let _ = r.state(&model, r.frames.len());
        }
    });
}

#[test]
fn urdf_descriptions() {
    let seed = std::fs::read(repo_root().join("urdf/digit.urdf")).unwrap();
    fuzz("urdf", &seed, 1000, |b| {
        if let Ok(m) = robot_model::RobotModel::from_urdf_str(&text(b)) {
            let s = m.standing_state();
            let _ = m.forward_kinematics(&s);
        }
    });
}

#[test]
fn checkpoint_state_and_manifest() {
    let skill = repo_root().join("skills/raise_right_hand");
    let dir = tempfile::tempdir().unwrap();
    let ckpt = dir.path().join("ckpt");
    std::fs::create_dir_all(&ckpt).unwrap();
    for e in std::fs::read_dir(&skill).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), ckpt.join(e.file_name())).unwrap();
    }
    for file in ["state.json", "manifest.json"] {
        let seed = std::fs::read(skill.join(file)).unwrap();
        fuzz(file, &seed, 1000, |b| {
            std::fs::write(ckpt.join(file), b).unwrap();
            let _ = trainer::checkpoint::load(&ckpt);
        });
        std::fs::copy(skill.join(file), ckpt.join(file)).unwrap();
    }
}

#[test]
fn mcap_bags() {
    let dir = tempfile::tempdir().unwrap();
    let bag = dir.path().join("run.mcap");
    let ok = Command::new(wia())
        .current_dir(repo_root())
        .args(["run", "raise_right_hand", "--seconds", "0.1", "--bag"])
        .arg(&bag)
        .status()
        .unwrap()
        .success();
    assert!(ok, "wia run --bag failed");
    let seed = std::fs::read(&bag).unwrap();
    let path = dir.path().join("mutated.mcap");
    fuzz("mcap", &seed, 2000, |b| {
        std::fs::write(&path, b).unwrap();
        let _ = wia_runtime::bag::info(&path);
        for recover in [false, true] {
            if let Ok(messages) = wia_runtime::bag::messages(&path, recover) {
                for m in messages.take(100_000) {
                    let _ = m;
                }
            }
        }
    });
}

#[test]
fn cdr_from_the_network() {
    use msgs::cdr::{from_bytes, to_bytes};
    let states = msgs::sensor_msgs::JointState {
        name: vec!["left_knee".into(), "right_knee".into()],
        position: vec![0.1, -0.2],
        velocity: vec![0.0, 1.0],
        effort: vec![],
        ..Default::default()
    };
    let request = msgs::wia_msgs::TrainRequest {
        request_id: "r1".into(),
        skill_name: "wave".into(),
        reference_path: "skills/x.ref.json".into(),
        budget_steps: 4096,
        ..Default::default()
    };
    let motion = retarget_free_human_motion();
    let seeds: [(&str, Vec<u8>); 3] = [
        ("sensor_msgs/msg/JointState", to_bytes(&states).unwrap()),
        ("wia_msgs/msg/TrainRequest", to_bytes(&request).unwrap()),
        ("wia_msgs/msg/HumanMotion", to_bytes(&motion).unwrap()),
    ];
    for (type_name, seed) in &seeds {
        let t = msgs::TypeName::parse(type_name).unwrap();
        let schemas = msgs::schema::SchemaSet::builtin(type_name).unwrap();
        fuzz(type_name, seed, 3000, |b| {
            let _ = msgs::dynamic::decode(&schemas, &t, b);
            match *type_name {
                "sensor_msgs/msg/JointState" => {
                    let _ = from_bytes::<msgs::sensor_msgs::JointState>(b);
                }
                "wia_msgs/msg/TrainRequest" => {
                    let _ = from_bytes::<msgs::wia_msgs::TrainRequest>(b);
                }
                _ => {
                    let _ = from_bytes::<msgs::wia_msgs::HumanMotion>(b);
                }
            }
        });
    }
}

/// A small HumanMotion message (3 frames of 22 joints).
fn retarget_free_human_motion() -> msgs::wia_msgs::HumanMotion {
    msgs::wia_msgs::HumanMotion {
        request_id: "m1".into(),
        prompt: "a person waves".into(),
        fps: 20.0,
        frame_count: 3,
        joint_names: human_motion::skeleton::JOINT_NAMES
            .iter()
            .map(|s| s.to_string())
            .collect(),
        positions: vec![msgs::geometry_msgs::Point::default(); 66],
        ..Default::default()
    }
}
