//! The runner's safety behaviours and its closed loop on the shipped skill, without DDS:
//! stale state holds, bad state is refused, targets respect limits and the per-period
//! bound, switching blends smoothly, and a recorded bag replays to the same targets.

use std::path::PathBuf;
use std::sync::Arc;

use digit_sim::driver::{DriverConfig, SimDriver};
use digit_sim::{SimConfig, SimShared};
use policy_runner::local::{RunFiles, replay, run_local};
use policy_runner::state::{StateAssembler, StateError};
use policy_runner::{Controller, ControllerConfig, Mode};
use robot_model::RobotModel;
use trainer::policy::Policy;

fn skill() -> PathBuf {
    PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../skills/raise_right_hand"
    ))
}

fn setup() -> (Arc<SimShared>, Policy) {
    let shared = SimShared::new(RobotModel::digit(), SimConfig::default()).unwrap();
    let policy = Policy::load(&skill(), None, &shared).unwrap();
    (shared, policy)
}

/// A simulated robot feeding an assembler, as the node's subscriptions do.
struct Loop {
    driver: SimDriver,
    assembler: StateAssembler,
}

impl Loop {
    fn new(shared: &Arc<SimShared>) -> Self {
        Self {
            driver: SimDriver::new(shared.clone(), DriverConfig::default()).unwrap(),
            assembler: StateAssembler::new(&shared.model, 0.1),
        }
    }
    fn sense(&mut self) -> f64 {
        let now = self.driver.time_s();
        let stamp = self.driver.stamp();
        self.assembler
            .joint_states(self.driver.joint_state(stamp), now);
        self.assembler.odometry(self.driver.odometry(stamp), now);
        now
    }
    fn act(&mut self, names: &[String], targets: &Option<Vec<f64>>) {
        if let Some(t) = targets {
            let msg = policy_runner::controller::joint_targets(names, t, &[], self.driver.stamp());
            self.driver.apply_targets(&msg).unwrap();
        }
        self.driver.step().unwrap();
    }
}

#[test]
fn shipped_skill_stays_up_and_replays_bit_for_bit() {
    let (shared, policy) = setup();
    let dir = tempfile::tempdir().unwrap();
    let bag = dir.path().join("run.mcap");
    let r = run_local(
        shared.clone(),
        policy,
        ControllerConfig::default(),
        10.0,
        RunFiles {
            bag: Some(&bag),
            gif: None,
        },
    )
    .unwrap();
    assert!(!r.fell, "{r:?}");
    assert!(r.mean_pelvis_height_m > 0.85, "{r:?}");
    assert!(r.tracking_error_m < 0.05, "{r:?}");
    assert_eq!(r.targets_published, 500);
    let (_, policy) = setup();
    let rep = replay(shared, policy, ControllerConfig::default(), &bag).unwrap();
    assert_eq!(rep.targets_compared, 500);
    assert!(rep.max_abs_diff_rad < 1e-12, "{rep:?}");
}

#[test]
fn a_run_animates_the_simulated_digit_at_12_5_frames_per_second() {
    let (shared, policy) = setup();
    let dir = tempfile::tempdir().unwrap();
    let gif = dir.path().join("skill.gif");
    let files = RunFiles {
        bag: None,
        gif: Some(&gif),
    };
    let r = run_local(shared, policy, ControllerConfig::default(), 3.0, files).unwrap();
    let a = r.animation.expect("an animation was asked for");
    // 150 control steps at 50 Hz, one frame every fourth from t = 0.
    assert_eq!(a.frames, 38, "{a:?}");
    assert_eq!(a.bytes, std::fs::metadata(&gif).unwrap().len());
    let read = figures::read_frames(&gif).unwrap();
    assert_eq!(read.canvases.len(), 38);
    assert!(
        read.delays_cs.iter().all(|&d| d == 8),
        "{:?}",
        read.delays_cs
    );
    assert_eq!((read.width as u32, read.height as u32), (a.width, a.height));
    // Below the header (title, legend, time) the views change: the robot moves.
    let header = figures::HEADER_PX as usize * read.width * 4;
    let (first, last) = (&read.canvases[0], &read.canvases[37]);
    let changed = (header..first.len())
        .step_by(4)
        .filter(|&i| first[i..i + 3] != last[i..i + 3])
        .count();
    assert!(changed > 200, "{changed} pixels changed in the views");
}

#[test]
fn stale_state_holds_the_last_targets_and_resumes() {
    let (shared, policy) = setup();
    let mut l = Loop::new(&shared);
    let mut c = Controller::new(shared.clone(), ControllerConfig::default());
    let names = c.motor_names().to_vec();
    c.start(policy, 0.0);
    let mut last = None;
    for _ in 0..50 {
        let now = l.sense();
        let t = c.tick(now, l.assembler.state(now));
        last = t.targets.clone();
        l.act(&names, &t.targets);
    }
    // No new messages for 0.3 s (beyond max age 0.1 s): hold exactly the last targets.
    let t_stale = l.driver.time_s() + 0.3;
    let tick = c.tick(t_stale, l.assembler.state(t_stale));
    assert_eq!(tick.mode, Mode::Holding);
    assert_eq!(tick.targets, last);
    assert!(matches!(
        l.assembler.state(t_stale),
        Err(StateError::Stale { .. })
    ));
    let status = c.status(l.assembler.age_s(t_stale));
    assert_eq!(status.level, msgs::diagnostic_msgs::DiagnosticStatus::STALE);
    // Fresh state: back to the skill through a blend.
    let now = l.sense();
    let tick = c.tick(now + 0.3, l.assembler.state(now));
    assert!(tick.targets.is_some());
    assert!(matches!(tick.mode, Mode::Blending | Mode::Running));
}

#[test]
fn nan_or_out_of_range_state_is_refused_until_restarted() {
    let (shared, policy) = setup();
    let mut l = Loop::new(&shared);
    let mut c = Controller::new(shared.clone(), ControllerConfig::default());
    c.start(policy, 0.0);
    let now = l.sense();
    assert!(c.tick(now, l.assembler.state(now)).targets.is_some());
    // A NaN joint position.
    let mut js = l.driver.joint_state(l.driver.stamp());
    js.position[3] = f64::NAN;
    l.assembler.joint_states(js, now);
    let tick = c.tick(now, l.assembler.state(now));
    assert_eq!(tick.mode, Mode::Fault);
    assert_eq!(tick.targets, None);
    assert!(c.detail().contains("non-finite"), "{}", c.detail());
    // Still refused with good state: a fault latches until start or stop.
    let now = l.sense();
    assert_eq!(c.tick(now, l.assembler.state(now)).targets, None);
    assert_eq!(
        c.status(0.0).level,
        msgs::diagnostic_msgs::DiagnosticStatus::ERROR
    );
    // A joint far outside its range is refused too, with the joint named.
    let mut js = l.driver.joint_state(l.driver.stamp());
    let k = js.name.iter().position(|n| n == "left_knee").unwrap();
    js.position[k] = 3.0;
    l.assembler.joint_states(js, now);
    match l.assembler.state(now) {
        Err(StateError::OutOfRange(why)) => assert!(why.contains("left_knee"), "{why}"),
        other => panic!("expected out of range, got {other:?}"),
    }
    // Missing joints are named.
    let mut js = l.driver.joint_state(l.driver.stamp());
    js.name.truncate(5);
    js.position.truncate(5);
    js.velocity.truncate(5);
    l.assembler.joint_states(js, now);
    assert!(matches!(
        l.assembler.state(now),
        Err(StateError::MissingJoints(_))
    ));
    let (_, policy) = setup();
    let now = l.sense();
    c.start(policy, now);
    assert!(c.tick(now, l.assembler.state(now)).targets.is_some());
}

#[test]
fn targets_respect_limits_and_the_per_period_bound_while_switching() {
    let (shared, policy) = setup();
    let mut l = Loop::new(&shared);
    let cfg = ControllerConfig {
        blend_s: 0.5,
        max_step_rad: 0.05,
    };
    let mut c = Controller::new(shared.clone(), cfg.clone());
    let names = c.motor_names().to_vec();
    c.start(policy, 0.0);
    let mut prev: Option<Vec<f64>> = None;
    let mut max_step = 0.0f64;
    for k in 0..150 {
        if k == 60 {
            // Switch to a second copy of the skill, half a motion behind: a blend.
            let (_, p2) = setup();
            c.start(p2, l.driver.time_s() - 2.0);
        }
        let now = l.sense();
        let t = c.tick(now, l.assembler.state(now));
        let targets = t.targets.clone().expect("running");
        for (m, v) in targets.iter().enumerate() {
            let (lo, hi) = shared.motors.limits[m];
            assert!(*v >= lo - 1e-12 && *v <= hi + 1e-12, "{} = {v}", names[m]);
        }
        if let Some(p) = &prev {
            for (a, b) in targets.iter().zip(p) {
                max_step = max_step.max((a - b).abs());
            }
        }
        prev = Some(targets);
        l.act(&names, &t.targets);
    }
    assert!(max_step <= cfg.max_step_rad + 1e-12, "step {max_step}");
    assert!(max_step > 0.0);
    assert_eq!(c.mode(), Mode::Running);
    c.stop();
    let now = l.sense();
    assert_eq!(c.tick(now, l.assembler.state(now)).targets, None);
    assert_eq!(c.mode(), Mode::Idle);
}

#[test]
fn unknown_skills_and_corrupt_checkpoints_are_named() {
    let e = policy_runner::local::resolve_skill("no_such_skill_here").unwrap_err();
    assert!(e.to_string().contains("no_such_skill_here"), "{e}");
    // A corrupt checkpoint is an error naming the file, not a panic.
    let dir = tempfile::tempdir().unwrap();
    for f in [
        "manifest.json",
        "state.json",
        "policy.bpk",
        "reference.ref.json",
    ] {
        std::fs::copy(skill().join(f), dir.path().join(f)).unwrap();
    }
    std::fs::write(dir.path().join("policy.bpk"), b"not a record").unwrap();
    let shared = SimShared::new(RobotModel::digit(), SimConfig::default()).unwrap();
    let e = Policy::load(
        dir.path(),
        Some(&skill().join("reference.ref.json")),
        &shared,
    )
    .err()
    .expect("corrupt policy refused");
    assert!(e.to_string().contains("policy.bpk"), "{e}");
}
