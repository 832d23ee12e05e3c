//! Retargeting quality on the paper's skills, bad input, unreachable targets, the
//! reference file round trip and the ROS message conversion.

use human_motion::Motion;
use human_motion::corpus::Skill;
use human_motion::skeleton::NUM_JOINTS;
use retarget::input::motion_from_msg;
use retarget::ros::{BASE_JOINT, base_trajectory, joint_trajectory};
use retarget::{RetargetError, Retargeter, skill_motion};
use robot_model::reference::ReferenceMotion;

/// The bars: mean end-effector error < 3 cm, no joint-limit violations, loop
/// error < 1 mm, foot sliding in contact < 1 cm, feet not below the floor.
fn check_skill(skill: Skill) {
    let r = Retargeter::digit();
    for seed in 0..2 {
        let out = r
            .retarget(
                &skill_motion(skill, seed),
                Some(skill.name()),
                Default::default(),
            )
            .unwrap();
        let rep = &out.report;
        let what = format!("{}/{seed}: {rep:?}", skill.name());
        assert!(rep.ee_error_mean_m < 0.03, "{what}");
        assert_eq!(rep.joint_limit_violations, 0, "{what}");
        assert!(rep.loop_error_max_m < 1e-3, "{what}");
        assert!(rep.foot_slide_m < 0.01, "{what}");
        assert!(rep.min_sole_height_m > -1e-3, "{what}");
        out.reference.validate(r.solver().model()).unwrap();
        assert_eq!(out.reference.fps, 50.0);
    }
}

#[test]
fn walk_forward_meets_the_bars() {
    check_skill(Skill::WalkForward);
}
#[test]
fn hop_forward_meets_the_bars() {
    check_skill(Skill::HopForward);
}
#[test]
fn raise_hand_meets_the_bars() {
    check_skill(Skill::RaiseHand);
}
#[test]
fn wave_meets_the_bars() {
    check_skill(Skill::Wave);
}
#[test]
fn side_step_meets_the_bars() {
    check_skill(Skill::SideStep);
}
#[test]
fn celebrate_meets_the_bars() {
    check_skill(Skill::Celebrate);
}
#[test]
fn kick_meets_the_bars() {
    check_skill(Skill::Kick);
}

#[test]
fn walking_moves_the_robot_forward_and_feet_touch_the_floor() {
    let r = Retargeter::digit();
    let out = r
        .retarget(
            &skill_motion(Skill::WalkForward, 1),
            None,
            Default::default(),
        )
        .unwrap();
    let first = out.states.first().unwrap().root_pose.translation.x;
    let last = out.states.last().unwrap().root_pose.translation.x;
    assert!(last - first > 0.4, "robot walked {} m", last - first);
    let contacts = &out.reference.frames;
    assert!(contacts.iter().any(|f| f.foot_contacts == [true, false]));
    assert!(contacts.iter().any(|f| f.foot_contacts == [false, true]));
}

fn walk() -> Motion {
    skill_motion(Skill::WalkForward, 0)
}

#[test]
fn bad_input_is_refused_with_the_reason() {
    let r = Retargeter::digit();
    let mut nan = walk();
    nan.frames[5][3][1] = f32::NAN;
    let e = r
        .retarget(&nan, None, Default::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("frame 5") && e.contains("joint 3"), "{e}");
    let mut short = walk();
    short.frames.truncate(1);
    let e = r
        .retarget(&short, None, Default::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("at least 2 frames"), "{e}");

    let msg = walk().to_message("", "walk", Default::default());
    assert_eq!(motion_from_msg(&msg).unwrap().frames, walk().frames);
    let mut wrong_count = msg.clone();
    wrong_count.joint_names.pop();
    let e = motion_from_msg(&wrong_count).unwrap_err().to_string();
    assert!(e.contains("expected 22 joints"), "{e}");
    let mut unknown = msg.clone();
    unknown.joint_names[4] = "tail".into();
    let e = motion_from_msg(&unknown).unwrap_err().to_string();
    assert!(e.contains("unknown skeleton") && e.contains("tail"), "{e}");
    let mut missing = msg.clone();
    missing.positions.pop();
    let e = motion_from_msg(&missing).unwrap_err().to_string();
    assert!(e.contains("positions"), "{e}");
    let mut nan_msg = msg.clone();
    nan_msg.positions[2 * NUM_JOINTS + 7].z = f64::NAN;
    let e = motion_from_msg(&nan_msg).unwrap_err().to_string();
    assert!(e.contains("frame 2") && e.contains("joint 7"), "{e}");
    // Joints may come in any order: they are matched by name.
    let mut shuffled = msg.clone();
    shuffled.joint_names.swap(0, 21);
    for f in 0..msg.frame_count as usize {
        shuffled.positions.swap(f * NUM_JOINTS, f * NUM_JOINTS + 21);
    }
    assert_eq!(motion_from_msg(&shuffled).unwrap().frames, walk().frames);
    assert!(matches!(
        motion_from_msg(&HumanMotionEmpty::msg()),
        Err(RetargetError::BadInput(_))
    ));
    // Message limits: refused before anything is allocated for the frames.
    let mut huge = msg.clone();
    huge.frame_count = u32::MAX;
    let e = motion_from_msg(&huge).unwrap_err().to_string();
    assert!(e.contains("over the limit of 6000 frames"), "{e}");
    let mut wordy = msg.clone();
    wordy.prompt = "walk ".repeat(500);
    let e = motion_from_msg(&wordy).unwrap_err().to_string();
    assert!(e.contains("2500 characters"), "{e}");
}

struct HumanMotionEmpty;
impl HumanMotionEmpty {
    fn msg() -> msgs::wia_msgs::HumanMotion {
        let mut m = walk().to_message("", "", Default::default());
        m.frame_count = 0;
        m.positions.clear();
        m
    }
}

#[test]
fn unreachable_targets_give_the_best_pose_within_limits_and_report_the_error() {
    let r = Retargeter::digit();
    // Stretch the left arm to three times its length: the hand cannot get there.
    let mut m = skill_motion(Skill::RaiseHand, 0);
    for f in &mut m.frames {
        let sh = f[16];
        for j in [18, 20] {
            for k in 0..3 {
                f[j][k] = sh[k] + 3.0 * (f[j][k] - sh[k]);
            }
        }
    }
    let out = r.retarget(&m, None, Default::default()).unwrap();
    let rep = &out.report;
    assert!(rep.ee_error_max_m > 0.3, "{rep:?}");
    assert!(rep.unreachable_frames > 0, "{rep:?}");
    assert_eq!(rep.joint_limit_violations, 0, "{rep:?}");
    assert!(rep.loop_error_max_m < 1e-3, "{rep:?}");
    // Best effort: the hand goes as far toward the target as the arm allows.
    let w = rep.worst_frame;
    let s = &out.states[w];
    let shoulder =
        s.root_pose.translation.vector + s.root_pose.rotation * r.solver().measures().shoulders[0];
    let target = s.root_pose.translation.vector + out.targets.frames[w].ee_rel[0];
    let hand = r.solver().ee_positions(s)[0];
    let arm = r.solver().measures().arm_length;
    assert!(
        (target - hand).norm() < (target - shoulder).norm() - 0.5 * arm,
        "the hand did not reach toward its target: hand {hand:?}, shoulder {shoulder:?}, target {target:?}"
    );
    // The other limbs are unaffected.
    assert!(rep.ee_error_mean_per_ee_m[1] < 0.03, "{rep:?}");
}

#[test]
fn reference_file_round_trips_and_converts_to_trajectories() {
    let r = Retargeter::digit();
    let out = r
        .retarget(&walk(), Some("walk forward"), Default::default())
        .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("walk.ref.json");
    out.reference.save(&path).unwrap();
    let back = ReferenceMotion::load(&path).unwrap();
    assert_eq!(back, out.reference);
    back.validate(r.solver().model()).unwrap();
    assert_eq!(back.prompt.as_deref(), Some("walk forward"));
    // Velocities are the central differences of the positions.
    let (a, b) = (&back.frames[10], &back.frames[12]);
    for j in 0..back.joint_names.len() {
        let fd = (b.q[j] - a.q[j]) * back.fps / 2.0;
        assert!((back.frames[11].qd[j] - fd).abs() < 1e-9);
    }
    let jt = joint_trajectory(&back, Default::default());
    assert_eq!(jt.joint_names, back.joint_names);
    assert_eq!(jt.points.len(), back.frames.len());
    assert_eq!(jt.points[7].positions, back.frames[7].q);
    assert_eq!(jt.points[7].velocities, back.frames[7].qd);
    assert!((jt.points[25].time_from_start.as_secs_f64() - 0.5).abs() < 1e-9);
    let bt = base_trajectory(&back, Default::default(), "world");
    assert_eq!(bt.joint_names, vec![BASE_JOINT.to_string()]);
    assert_eq!(bt.header.frame_id, "world");
    assert_eq!(bt.points.len(), back.frames.len());
    let t = &bt.points[30].transforms[0];
    assert_eq!(
        [t.translation.x, t.translation.y, t.translation.z],
        back.frames[30].root_position
    );
    assert_eq!(
        bt.points[30].velocities[0].linear.x,
        back.frames[30].root_linear_velocity[0]
    );
}

#[test]
fn frames_png_is_written() {
    let r = Retargeter::digit();
    let out = r
        .retarget(&skill_motion(Skill::Wave, 0), None, Default::default())
        .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("frames.png");
    retarget::draw::draw_frames(r.solver().model(), &out, 4, &path).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(&bytes[1..4], b"PNG");
}
