//! The balance term (off by default): a slow kick's held single support gets its centre of
//! mass over the stance foot, with the stance foot still pinned, when retargeting and when
//! re-solving a reference `wia learn` made; a gait's short stances are left as they were.

use human_motion::corpus::Skill;
use retarget::balance::BALANCE_WEIGHT;
use retarget::{RetargetConfig, Retargeter, SolverConfig, skill_motion};
use robot_model::RobotModel;
use robot_model::reference::ReferenceMotion;

fn shipped(skill: &str) -> ReferenceMotion {
    let path = format!(
        "{}/../../skills/{skill}/reference.ref.json",
        env!("CARGO_MANIFEST_DIR")
    );
    ReferenceMotion::load(std::path::Path::new(&path)).unwrap()
}

/// A Digit retargeter with the balance term on and its ramp `ramp_s` long.
fn balancing(ramp_s: f64) -> Retargeter {
    let mut config = RetargetConfig::default();
    config.solver.w_balance = BALANCE_WEIGHT;
    config.solver.balance_ramp_s = ramp_s;
    Retargeter::new(&RobotModel::digit(), config).unwrap()
}

#[test]
fn retargeting_a_kick_balances_its_held_stance() {
    // The corpus kick played at half speed: a slow kick's single support lasts over 1 s.
    let mut motion = skill_motion(Skill::Kick, 0);
    motion.fps /= 2.0;
    let on = RetargetConfig {
        solver: SolverConfig {
            w_balance: BALANCE_WEIGHT,
            ..Default::default()
        },
        ..Default::default()
    };
    let model = RobotModel::digit();
    let unbalanced = Retargeter::digit()
        .retarget(&motion, None, Default::default())
        .unwrap()
        .report;
    let balanced = Retargeter::new(&model, on)
        .unwrap()
        .retarget(&motion, None, Default::default())
        .unwrap()
        .report;
    let what = format!("off {unbalanced:?}\non {balanced:?}");
    assert!(balanced.balance.single_support_frames > 50, "{what}");
    assert!(unbalanced.balance.mean_m > 0.03, "{what}");
    assert!(balanced.balance.mean_m < 0.015, "{what}");
    assert!(balanced.foot_slide_m < 0.01, "{what}");
    assert_eq!(balanced.joint_limit_violations, 0, "{what}");
}

#[test]
fn rebalancing_a_shipped_kick_keeps_the_stance_foot_pinned() {
    let r = Retargeter::digit();
    let kick = shipped("kick_slowly");
    let out = r.rebalance(&kick).unwrap();
    let rep = &out.report;
    let what = format!("{rep:?} before {:?}", out.before);
    assert!(rep.balance.single_support_frames > 50, "{what}");
    assert!(rep.balance.max_m < 0.015, "{what}");
    assert!(rep.foot_slide_m < 1e-3, "{what}");
    assert!(rep.loop_error_max_m < 1e-3, "{what}");
    assert_eq!(rep.joint_limit_violations, 0, "{what}");
    assert!(rep.min_sole_height_m > -1e-3, "{what}");
    out.reference.validate(r.solver().model()).unwrap();
    assert_eq!(out.reference.frames.len(), kick.frames.len());
    // The shift is spread out: no sideways root speed beyond the human's own.
    let fastest = out
        .reference
        .frames
        .iter()
        .map(|f| f.root_linear_velocity[1].abs())
        .fold(0.0, f64::max);
    assert!(fastest < 1.0, "sideways root speed {fastest} m/s");
}

#[test]
fn a_gait_with_short_stances_is_left_as_it_was() {
    let r = Retargeter::digit();
    let walk = shipped("walk_forward");
    let out = r.rebalance(&walk).unwrap();
    let rep = &out.report;
    assert!(rep.balance.single_support_frames > 50, "{rep:?}");
    // Re-solved to its own targets (3 SQP iterations a frame): the same motion.
    assert!(rep.ee_error_max_m < 0.03, "{rep:?}");
    assert!(
        (rep.balance.mean_m - out.before.mean_m).abs() < 0.01,
        "{rep:?}"
    );
}

#[test]
fn a_longer_balance_ramp_shifts_the_weight_slower() {
    let mut motion = skill_motion(Skill::Kick, 0);
    motion.fps /= 2.0;
    let peak_sideways_speed = |ramp_s: f64| {
        let out = balancing(ramp_s)
            .retarget(&motion, None, Default::default())
            .unwrap();
        assert!(out.report.balance.mean_m < 0.015, "{:?}", out.report);
        let noted = out
            .reference
            .provenance
            .notes
            .iter()
            .any(|n| n.contains("balance_ramp_s"));
        assert_eq!(noted, ramp_s != retarget::balance::BALANCE_RAMP_S);
        // Over the second before the first lift-off: the weight shift.
        let frames = &out.reference.frames;
        let lift_off = frames
            .iter()
            .position(|f| f.foot_contacts != [true, true])
            .unwrap();
        frames[lift_off.saturating_sub(out.reference.fps as usize)..lift_off]
            .iter()
            .map(|f| f.root_linear_velocity[1].abs())
            .fold(0.0, f64::max)
    };
    let (short, long) = (peak_sideways_speed(0.3), peak_sideways_speed(0.8));
    assert!(
        long < 0.8 * short,
        "peak sideways root speed before lift-off {short} → {long} m/s"
    );
    let mut bad = RetargetConfig::default();
    bad.solver.balance_ramp_s = 0.0;
    let err = Retargeter::new(&RobotModel::digit(), bad).err().unwrap();
    assert!(err.to_string().contains("balance_ramp_s"), "{err}");
}

#[test]
fn a_rebalanced_reference_notes_a_ramp_other_than_the_default() {
    let kick = shipped("kick_slowly");
    let note = |ramp_s: f64| {
        let out = balancing(ramp_s).rebalance(&kick).unwrap();
        out.reference.provenance.notes.last().unwrap().clone()
    };
    assert!(note(0.8).ends_with("; balance_ramp_s 0.8"), "{}", note(0.8));
    let default = note(retarget::balance::BALANCE_RAMP_S);
    assert!(default.starts_with("rebalanced: w_balance 50"), "{default}");
    assert!(!default.contains("balance_ramp_s"), "{default}");
}
