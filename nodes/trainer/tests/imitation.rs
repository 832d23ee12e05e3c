//! The imitation task on the training simulation: the policy observation shows the reference
//! ahead, episodes end at the clip's end (no bootstrap), on deviation or on a joint leaving
//! its range, adaptive RSI counts each start frame's failures, a reference at the wrong
//! frame rate is refused, the assist holds up a walk the PD alone cannot, an untrained walk
//! fails its evaluation, and pipelined training counts its steps and resumes.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use digit_sim::SimShared;
use robot_model::RobotModel;
use trainer::config::with_episode_limit;
use trainer::env::{ImitationConfig, ImitationEnv};
use trainer::reference::PreparedReference;
use trainer::{TrainConfig, Trainer};

fn reference_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("references")
        .join(name)
}

fn shared(episode_s: f64) -> Arc<SimShared> {
    let c = with_episode_limit(digit_sim::SimConfig::training(), episode_s);
    SimShared::new(RobotModel::digit(), c).unwrap()
}

fn reference(shared: &SimShared, name: &str) -> PreparedReference {
    PreparedReference::load(
        &reference_path(name),
        &shared.model,
        &shared.motors.state_index,
    )
    .unwrap()
}

fn env(name: &str, cfg: ImitationConfig) -> ImitationEnv {
    let sh = shared(cfg.episode_s);
    let r = reference(&sh, name);
    ImitationEnv::new(sh, r, cfg, 1, 3, 1).unwrap()
}

/// Steps with zero actions until the episode ends; the number of steps and how it ended.
fn run_zero(env: &mut ImitationEnv) -> (usize, trainer::env::EpisodeStats, bool) {
    let zeros = vec![0.0f32; env.action_dim()];
    for k in 1..=2000 {
        let step = env.step(&zeros).unwrap();
        if step.done[0] {
            let truncated = step.truncated[0];
            let stats = env.take_finished()[0];
            return (k, stats, truncated);
        }
    }
    panic!("the episode did not end");
}

#[test]
fn the_policy_observation_shows_the_reference_ahead() {
    let cfg = ImitationConfig {
        rsi: false,
        ..ImitationConfig::default()
    };
    let e = env("walk_forward.ref.json", cfg);
    let motors = e.action_dim();
    assert_eq!(
        e.policy_obs_dim(),
        e.state_dim() + 1 + 3 * (9 + motors) + motors
    );
    let mut obs = Vec::new();
    e.policy_obs(&mut obs);
    assert_eq!(obs.len(), e.policy_obs_dim());
    // At frame 0 of the reference, one frame ahead: the root a step forward (a walk moves
    // about 1 m/s: 2 cm per 20 ms), level, and the reference's next motor pose.
    let ahead = &obs[e.state_dim() + 1..e.state_dim() + 1 + 9 + motors];
    let dp = (ahead[0].powi(2) + ahead[1].powi(2) + ahead[2].powi(2)).sqrt();
    assert!(dp < 0.05, "root offset one frame ahead {dp} m");
    assert!(
        (ahead[8] - 1.0).abs() < 0.05,
        "reference up axis {:?}",
        &ahead[6..9]
    );
    for (a, b) in ahead[9..].iter().zip(&e.reference.motor_q[1]) {
        assert!((a - b).abs() < 1e-12);
    }
    // The previous action starts at zero.
    assert!(obs[obs.len() - motors..].iter().all(|&a| a == 0.0));
}

#[test]
fn episodes_end_at_the_clip_terminal_or_after_a_bootstrapped_hold_and_early_on_deviation() {
    let cfg = ImitationConfig {
        rsi: false,
        max_deviation_m: None,
        episode_s: 20.0,
        ..ImitationConfig::default()
    };
    let mut e = env("raise_right_hand.ref.json", cfg.clone());
    let frames = e.reference.len();
    let (steps, stats, truncated) = run_zero(&mut e);
    let hold = (cfg.hold_end_s * e.reference.motion.fps).round() as usize;
    assert_eq!(
        steps,
        frames - 1 + hold,
        "the episode ends after the clip's held last frame"
    );
    // The held stance goes on on the robot: the episode's end after the hold bootstraps.
    assert!(truncated && !stats.fell && !stats.deviated);
    // Without a hold (or without its bootstrap), the clip's end is terminal.
    for c in [
        ImitationConfig {
            hold_end_s: 0.0,
            ..cfg.clone()
        },
        ImitationConfig {
            bootstrap_hold: false,
            ..cfg.clone()
        },
    ] {
        let mut e = env("raise_right_hand.ref.json", c.clone());
        let (steps, stats, truncated) = run_zero(&mut e);
        let hold = (c.hold_end_s * e.reference.motion.fps).round() as usize;
        assert_eq!(steps, frames - 1 + hold);
        assert!(!truncated && !stats.fell && !stats.deviated);
    }
    let tight = ImitationConfig {
        max_deviation_m: Some(1e-4),
        ..cfg
    };
    let mut e = env("raise_right_hand.ref.json", tight);
    let (steps, stats, _) = run_zero(&mut e);
    assert!(
        steps < 5 && stats.deviated && !stats.fell,
        "{steps} {stats:?}"
    );
}

#[test]
fn an_episode_ends_when_a_joint_leaves_its_range() {
    // A reference that holds the right shoulder roll 0.4 rad past its limit: the robot
    // starts there, and the episode fails at once unless the overshoot is allowed.
    let sh = shared(20.0);
    let mut motion = reference(&sh, "raise_right_hand.ref.json").motion;
    let k = sh.model.joint_index("right_shoulder_roll").unwrap();
    let past = sh.model.joint(k).lower - 0.4;
    for f in &mut motion.frames {
        f.q[k] = past;
        f.qd[k] = 0.0;
    }
    let run = |max_joint_overshoot| {
        let cfg = ImitationConfig {
            rsi: false,
            max_deviation_m: None,
            max_joint_overshoot,
            episode_s: 20.0,
            ..ImitationConfig::default()
        };
        let r = PreparedReference::from_motion(motion.clone(), &sh.model, &sh.motors.state_index)
            .unwrap();
        let mut e = ImitationEnv::new(sh.clone(), r, cfg, 1, 3, 1).unwrap();
        run_zero(&mut e)
    };
    let (steps, stats, truncated) = run(Some(0.1));
    assert!(
        steps == 1 && stats.deviated && !stats.fell && !truncated,
        "{steps} {stats:?}"
    );
    let (steps, stats, _) = run(None);
    assert!(steps > 50 && !stats.deviated, "{steps} {stats:?}");
}

#[test]
fn adaptive_rsi_counts_the_failures_of_each_start_frame() {
    // Zero actions on the walk fail from most starts: each failed start reads a failure rate
    // above the prior's 0.5, a start that reached the clip's end one below, others keep 0.5.
    let cfg = ImitationConfig {
        frame0_share: 0.0,
        rsi_failure_share: 0.5,
        ..ImitationConfig::default()
    };
    let mut e = env("walk_forward.ref.json", cfg);
    e.set_assist_scale(0.0);
    assert!(e.start_failure_rates().iter().all(|&r| r == 0.5));
    let mut outcome = std::collections::BTreeMap::new();
    for _ in 0..6 {
        let start = e.frames()[0];
        let (_, stats, _) = run_zero(&mut e);
        outcome.insert(start, stats.fell || stats.deviated);
    }
    assert!(outcome.values().any(|&failed| failed), "{outcome:?}");
    for (f, &r) in e.start_failure_rates().iter().enumerate() {
        match outcome.get(&f) {
            Some(true) => assert!(r > 0.5, "frame {f} failed: {r}"),
            Some(false) => assert!(r < 0.5, "frame {f} reached the end: {r}"),
            None => assert_eq!(r, 0.5, "frame {f}"),
        }
    }
}

#[test]
fn a_reference_at_another_frame_rate_is_refused() {
    let sh = shared(10.0);
    let mut motion = reference(&sh, "raise_right_hand.ref.json").motion;
    motion.fps = 25.0;
    let r = PreparedReference::from_motion(motion, &sh.model, &sh.motors.state_index).unwrap();
    let err = ImitationEnv::new(sh, r, ImitationConfig::default(), 1, 1, 1)
        .err()
        .expect("refused");
    assert!(err.to_string().contains("25 frames/s"), "{err}");
}

#[test]
fn the_assist_holds_up_a_walk_that_the_pd_alone_cannot() {
    let cfg = ImitationConfig {
        rsi: false,
        max_deviation_m: None,
        ..ImitationConfig::default()
    };
    let mut alone = env("walk_forward.ref.json", cfg.clone());
    alone.set_assist_scale(0.0);
    let (_, a, _) = run_zero(&mut alone);
    let mut helped = env("walk_forward.ref.json", cfg);
    helped.set_assist_scale(1.0);
    let (_, h, _) = run_zero(&mut helped);
    assert!(a.fell, "the reference alone falls: {a:?}");
    assert!(!h.fell && h.steps > a.steps, "alone {a:?}, assisted {h:?}");
}

#[test]
fn an_untrained_walk_fails_its_evaluation_and_pipelined_training_resumes() {
    let sh = shared(10.0);
    let path = reference_path("walk_forward.ref.json");
    let cfg = TrainConfig {
        envs: 2,
        rollout: 8,
        threads: 1,
        total_steps: 32,
        pipeline: true,
        ..TrainConfig::default()
    };
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("walk");
    // Given relative (tests run in the package directory), stored absolute: the run
    // evaluates from anywhere.
    let mut t = Trainer::new(
        cfg.clone(),
        reference(&sh, "walk_forward.ref.json"),
        "references/walk_forward.ref.json",
        &run,
        None,
        "walk",
    )
    .unwrap();
    let stored = Path::new(&t.manifest.reference);
    assert!(stored.is_absolute() && stored.is_file(), "{stored:?}");
    let ckpt = t.train(true).unwrap();
    assert_eq!(t.steps(), 32);
    assert!(t.manifest.history.iter().all(|m| m.steps_per_s > 0.0));
    drop(t);
    let more = TrainConfig {
        total_steps: 48,
        ..cfg
    };
    let mut t = Trainer::new(
        more,
        reference(&sh, "walk_forward.ref.json"),
        &path.display().to_string(),
        &run,
        None,
        "walk",
    )
    .unwrap();
    t.train(true).unwrap();
    assert_eq!(t.steps(), 48, "resumed where it stopped");
    let opts = trainer::eval::EvalOptions {
        episodes: 2,
        seconds: 5.0,
        threads: 1,
        ..Default::default()
    };
    let r = trainer::eval::evaluate_with(&ckpt, Some(&path), &opts).unwrap();
    assert!(r.fall_rate > 0.0, "{r:?}");
    assert!(r.distance_ratio.is_some_and(|d| d < 0.8), "{r:?}");
}

#[test]
fn the_held_last_frame_is_at_rest() {
    let sh = shared(10.0);
    let r = reference(&sh, "walk_forward.ref.json");
    let file_last = r.motion.frames.last().unwrap();
    assert!(
        file_last.qd.iter().any(|v| v.abs() > 0.1),
        "the test needs a clip that ends moving"
    );
    let last = r.len() - 1;
    assert!(r.motor_qd[last].iter().all(|&v| v == 0.0));
    assert_eq!(r.states[last].root_linear_velocity.norm(), 0.0);
    assert_eq!(
        r.observations[last],
        robot_model::observe(&sh.model, &r.states[last])
    );
    // Frames before it keep their velocities.
    assert!(r.motor_qd[last - 1].iter().any(|&v| v != 0.0));
}

#[test]
fn the_shipped_kick_keeps_its_swing_foot_off_the_ground_and_its_evaluation_animates() {
    let skills = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../skills");
    let dir = tempfile::tempdir().unwrap();
    let gif = dir.path().join("kick.gif");
    let opts = trainer::eval::EvalOptions {
        episodes: 1,
        seconds: 7.0,
        threads: 1,
        gif: Some(gif.clone()),
        ..Default::default()
    };
    let kick = trainer::eval::evaluate_with(&skills.join("kick"), None, &opts).unwrap();
    assert_eq!(kick.fall_rate, 0.0, "{kick:?}");
    // The episode's animation: 12.5 frames/s from t = 0 to its end, the robot moving.
    let a = kick.animation.as_ref().expect("an animation was asked for");
    let expected = (kick.mean_episode_len_s * trainer::animation::FPS + 1e-6).floor() as usize + 1;
    assert_eq!(a.frames, expected, "{a:?}");
    let read = figures::read_frames(&gif).unwrap();
    assert_eq!(read.canvases.len(), expected);
    assert_ne!(read.canvases[0], read.canvases[expected / 2]);
    let lifted = kick
        .swing_foot_lifted_frac
        .expect("the kick stands on one foot");
    assert!(lifted > 0.8, "{kick:?}");
    assert!(kick.swing_foot_clearance_m.unwrap() > trainer::eval::LIFTED_M);
    // A motion on both feet has no swing foot to measure.
    let raise =
        trainer::eval::evaluate_with(&skills.join("raise_right_hand"), None, &opts).unwrap();
    assert_eq!(raise.swing_foot_lifted_frac, None);
    assert_eq!(
        raise.flight_frac, None,
        "the raise-hand reference never leaves the ground"
    );
    // The celebration hops: the robot leaves the ground in much of the reference's flight.
    let celebrate = trainer::eval::evaluate_with(&skills.join("celebrate"), None, &opts).unwrap();
    let flight = celebrate
        .flight_frac
        .expect("the celebration's reference hops");
    assert!(flight > 0.25, "{celebrate:?}");
}
