//! The procedural corpus: kinematic soundness, semantic checks (passing their own,
//! failing others'), feature round trips, determinism, and the wording split.

use std::collections::HashSet;

use human_motion::checks::{
    check_action, check_clip, check_sequence, check_skill, max_bone_length_deviation,
    max_foot_slide, min_joint_height,
};
use human_motion::corpus::captions::HELD_OUT_MARKERS;
use human_motion::corpus::{
    ALL_SKILLS, Action, Corpus, CorpusConfig, Side, Skill, generate, motion_of,
};
use human_motion::dataset::Split;
use human_motion::features::{Features, max_joint_error};
use rand::SeedableRng;

fn corpus() -> Corpus {
    generate(7, 160)
}

#[test]
fn clips_are_kinematically_sound() {
    let c = corpus();
    let mut problems = Vec::new();
    for clip in &c.clips {
        let bone = max_bone_length_deviation(&clip.motion);
        let slide = max_foot_slide(&clip.motion, 0.015);
        let low = min_joint_height(&clip.motion);
        let d = clip.motion.duration_s();
        if bone > 1e-3 || slide > 0.01 || low < -1e-3 || !(2.0..=10.0).contains(&d) {
            problems.push(format!(
                "{} {}: bone {bone:.5} slide {slide:.4} low {low:.4} dur {d:.2}",
                clip.id,
                clip.label()
            ));
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn clips_pass_their_own_checks() {
    let c = corpus();
    let mut failures = Vec::new();
    for clip in &c.clips {
        for r in check_clip(clip) {
            if !r.passed {
                failures.push(format!(
                    "{} [{}] {}: {}",
                    clip.id,
                    clip.label(),
                    r.name,
                    r.detail
                ));
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn every_skill_is_covered_with_varied_parameters() {
    let c = generate(11, 300);
    for s in ALL_SKILLS {
        let n = c.clips.iter().filter(|k| k.skills().contains(&s)).count();
        assert!(n >= 5, "{} appears {n} times", s.name());
    }
    assert!(c.clips.iter().any(|k| k.segments.len() >= 2));
    let speeds: Vec<f64> = c
        .clips
        .iter()
        .flat_map(|k| &k.segments)
        .filter_map(|s| match s.action {
            Action::WalkForward { speed, .. } => Some(speed),
            _ => None,
        })
        .collect();
    let (lo, hi) = speeds
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
    assert!(hi - lo > 0.6, "walking speeds {lo}..{hi}");
}

fn action_motion(skill: Skill, side: Option<Side>, seed: u64) -> human_motion::Motion {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    loop {
        let a = Action::sample(skill, &mut rng, 6.0);
        if side.is_none() || a.side() == side {
            return motion_of(&[a], seed);
        }
    }
}

#[test]
fn checks_reject_other_skills() {
    use Skill::*;
    let l = Some(Side::Left);
    let r = Some(Side::Right);
    // (motion of, must fail the check of)
    type Target = (Skill, Option<Side>);
    let cases: &[(Target, &[Target])] = &[
        (
            (StandStill, None),
            &[
                (WalkForward, None),
                (WalkBackward, None),
                (Run, None),
                (HopForward, None),
                (JumpInPlace, None),
                (RaiseHand, None),
                (Wave, None),
                (Kick, None),
                (TurnAround, None),
                (Squat, None),
                (SideStep, None),
                (Celebrate, None),
                (BothHandsUp, None),
            ],
        ),
        (
            (WalkForward, None),
            &[
                (StandStill, None),
                (WalkBackward, None),
                (HopForward, None),
                (JumpInPlace, None),
                (SideStep, None),
            ],
        ),
        (
            (WalkBackward, None),
            &[(WalkForward, None), (StandStill, None)],
        ),
        (
            (RaiseHand, l),
            &[
                (RaiseHand, r),
                (Wave, l),
                (BothHandsUp, None),
                (StandStill, None),
            ],
        ),
        ((Wave, r), &[(Wave, l), (RaiseHand, l), (StandStill, None)]),
        (
            (Kick, l),
            &[(Kick, r), (StandStill, None), (WalkForward, None)],
        ),
        (
            (JumpInPlace, None),
            &[(WalkForward, None), (HopForward, None), (StandStill, None)],
        ),
        (
            (HopForward, None),
            &[(JumpInPlace, None), (WalkForward, None)],
        ),
        ((SideStep, l), &[(SideStep, r), (WalkForward, None)]),
        ((TurnAround, l), &[(TurnAround, r), (StandStill, None)]),
        ((Squat, None), &[(JumpInPlace, None), (StandStill, None)]),
        (
            (BothHandsUp, None),
            &[(RaiseHand, None), (StandStill, None)],
        ),
        ((Run, None), &[(WalkForward, None), (StandStill, None)]),
    ];
    let mut wrong = Vec::new();
    for seed in 0..3 {
        for ((skill, side), others) in cases {
            let m = action_motion(*skill, *side, 100 + seed);
            let own = check_skill(*skill, *side, &m);
            if !own.passed {
                wrong.push(format!("{} fails its own check: {}", own.name, own.detail));
            }
            for (o, os) in *others {
                let r = check_skill(*o, *os, &m);
                if r.passed {
                    wrong.push(format!(
                        "{} motion passes {}: {}",
                        own.name, r.name, r.detail
                    ));
                }
            }
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

#[test]
fn sequences_are_found_in_order() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let walk = Action::sample(Skill::WalkForward, &mut rng, 4.0);
    let wave = Action::Wave {
        side: Side::Right,
        frequency_hz: 2.0,
        waves: 3,
        amplitude: 0.4,
    };
    let m = motion_of(&[walk, wave], 9);
    let fwd = check_sequence(
        &[(Skill::WalkForward, None), (Skill::Wave, Some(Side::Right))],
        &m,
    );
    assert!(fwd.passed, "{}", fwd.detail);
    let back = check_sequence(
        &[(Skill::Wave, Some(Side::Right)), (Skill::WalkForward, None)],
        &m,
    );
    assert!(!back.passed);
}

#[test]
fn features_round_trip_within_a_millimetre() {
    let c = generate(3, 40);
    let mut worst = 0.0f64;
    for clip in &c.clips {
        let f = Features::from_motion(&clip.motion).unwrap();
        let back = f.to_motion();
        worst = worst.max(max_joint_error(&back, &clip.motion.canonicalized()));
    }
    assert!(worst < 1e-3, "worst round-trip error {worst} m");
}

#[test]
fn generation_is_deterministic() {
    let a = generate(42, 12);
    let b = Corpus::generate(&CorpusConfig::new(42, 12));
    for (x, y) in a.clips.iter().zip(&b.clips) {
        assert_eq!(x.motion, y.motion);
        assert_eq!(x.captions, y.captions);
    }
    let c = generate(43, 12);
    assert_ne!(a.clips[0].motion, c.clips[0].motion);
    // Clip i does not depend on how many clips are generated.
    assert_eq!(generate(42, 3).clips[2].motion, a.clips[2].motion);
}

#[test]
fn validation_wording_is_held_out() {
    let c = generate(5, 300);
    let train: HashSet<&String> = c.split(Split::Train).flat_map(|k| &k.captions).collect();
    let val: Vec<&String> = c
        .split(Split::Validation)
        .flat_map(|k| &k.captions)
        .collect();
    assert!(
        val.len() > 100 && train.len() > 1000,
        "{} val, {} train",
        val.len(),
        train.len()
    );
    for t in &train {
        assert!(
            !HELD_OUT_MARKERS.iter().any(|m| t.contains(m)),
            "train caption with held-out wording: {t}"
        );
    }
    for v in &val {
        assert!(
            !train.contains(v),
            "validation caption seen in training: {v}"
        );
        assert!(
            HELD_OUT_MARKERS.iter().any(|m| v.contains(m)),
            "validation caption without held-out wording: {v}"
        );
    }
    for clip in &c.clips {
        assert!(
            clip.captions.len() >= 6,
            "{}: {:?}",
            clip.label(),
            clip.captions
        );
    }
    let ds = c.to_dataset();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    let (item, cap) = ds.sample(Split::Validation, &mut rng).unwrap();
    assert!(item.captions.contains(cap));
}

#[test]
fn a_walk_check_result_is_reported() {
    let m = action_motion(Skill::WalkForward, None, 1);
    let r = check_action(
        &Action::sample(
            Skill::WalkForward,
            &mut rand_chacha::ChaCha8Rng::seed_from_u64(1),
            6.0,
        ),
        &m,
    );
    assert!(r.detail.contains("forward"));
}
