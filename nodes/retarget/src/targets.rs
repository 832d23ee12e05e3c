//! Retargeting targets: what the robot should do in each output frame, from the human.
//!
//! - End-effectors (hands, feet) relative to the pelvis, in the heading frame, scaled by
//!   robot/human limb-length ratios that are *measured* on both skeletons: the human's from
//!   the motion's own bone lengths, the robot's from forward kinematics of its standing
//!   pose. Each limb is scaled about its root (shoulder, hip), and the robot's own shoulder
//!   and hip positions are used, so a straight human arm maps onto a straight robot arm.
//! - Root: the human hip midpoint scaled by the leg ratio (height and horizontal path),
//!   heading (yaw) from the human hips.
//! - Foot contacts from the human feet (height and speed, `human_motion::contact`).

use human_motion::Motion;
use human_motion::contact::{ContactThresholds, detect_contacts};
use human_motion::skeleton::joint;
use nalgebra::{UnitQuaternion, Vector3};
use robot_model::RobotModel;
use stats::median;

use crate::error::RetargetError;

/// Indices of the four end-effectors in [`FrameTargets::ee_rel`] and everywhere else.
pub const LEFT_HAND: usize = 0;
/// Right hand.
pub const RIGHT_HAND: usize = 1;
/// Left foot.
pub const LEFT_FOOT: usize = 2;
/// Right foot.
pub const RIGHT_FOOT: usize = 3;
/// End-effector frame names on the robot, in target order.
pub const EE_NAMES: [&str; 4] = ["left_hand", "right_hand", "left_foot", "right_foot"];

/// Limb lengths and attachment points measured on the robot (standing pose, base frame).
#[derive(Debug, Clone, PartialEq)]
pub struct RobotMeasures {
    /// Link indices of the end-effector frames, [`EE_NAMES`] order.
    pub ee_links: [usize; 4],
    /// Shoulder (shoulder-pitch joint) positions in the base frame, left and right.
    pub shoulders: [Vector3<f64>; 2],
    /// Hip (hip-roll joint) positions in the base frame, left and right.
    pub hips: [Vector3<f64>; 2],
    /// Shoulder → elbow → hand, with the elbow straight (sum of the segments), metres.
    pub arm_length: f64,
    /// Hip → foot sole in the standing pose, metres.
    pub leg_length: f64,
    /// Standing orientation of each foot frame relative to the base.
    pub foot_rotation: [UnitQuaternion<f64>; 2],
}

impl RobotMeasures {
    /// Measures `model` (which needs the frames `left_hand` … `right_foot` and the links
    /// `*_shoulder_pitch`, `*_elbow`, `*_hip_roll`).
    pub fn measure(model: &RobotModel) -> Result<Self, RetargetError> {
        let link = |n: &str| {
            model
                .link_index(n)
                .map_err(|e| RetargetError::Model(format!("retargeting needs link '{n}': {e}")))
        };
        let ee_links = [
            link(EE_NAMES[0])?,
            link(EE_NAMES[1])?,
            link(EE_NAMES[2])?,
            link(EE_NAMES[3])?,
        ];
        let s = model.standing_state();
        let poses = model.forward_kinematics(&s);
        let base = poses[0];
        let rel = |l: usize| {
            base.inverse_transform_vector(&(poses[l].translation.vector - base.translation.vector))
        };
        let mut shoulders = [Vector3::zeros(); 2];
        let mut hips = [Vector3::zeros(); 2];
        let mut arm = [0.0; 2];
        let mut leg = [0.0; 2];
        let mut foot_rotation = [UnitQuaternion::identity(); 2];
        for (k, side) in ["left", "right"].iter().enumerate() {
            let sh = link(&format!("{side}_shoulder_pitch"))?;
            let el = link(&format!("{side}_elbow"))?;
            let hip = link(&format!("{side}_hip_roll"))?;
            shoulders[k] = rel(sh);
            hips[k] = rel(hip);
            arm[k] = (rel(el) - rel(sh)).norm() + (rel(ee_links[k]) - rel(el)).norm();
            leg[k] = (rel(ee_links[2 + k]) - rel(hip)).norm();
            foot_rotation[k] = base.rotation.inverse() * poses[ee_links[2 + k]].rotation;
        }
        Ok(RobotMeasures {
            ee_links,
            shoulders,
            hips,
            arm_length: 0.5 * (arm[0] + arm[1]),
            leg_length: 0.5 * (leg[0] + leg[1]),
            foot_rotation,
        })
    }
}

/// Limb lengths measured on a human motion (medians over its frames).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HumanMeasures {
    /// Shoulder → elbow → wrist, metres.
    pub arm_length: f64,
    /// Hip → knee → ankle plus the ankle's height over the sole, metres.
    pub leg_length: f64,
    /// Height of the ankle joint over the ball of the foot when the foot is flat, metres.
    pub ankle_height: f64,
}

impl HumanMeasures {
    /// Measures a motion (at least one frame).
    pub fn measure(motion: &Motion) -> Self {
        let n = motion.num_frames();
        let bone = |a: usize, b: usize| {
            median(
                &(0..n)
                    .map(|t| (motion.joint(t, a) - motion.joint(t, b)).norm())
                    .collect::<Vec<_>>(),
            )
        };
        let arm = 0.5
            * (bone(joint::LEFT_SHOULDER, joint::LEFT_ELBOW)
                + bone(joint::LEFT_ELBOW, joint::LEFT_WRIST)
                + bone(joint::RIGHT_SHOULDER, joint::RIGHT_ELBOW)
                + bone(joint::RIGHT_ELBOW, joint::RIGHT_WRIST));
        let thigh_shank = 0.5
            * (bone(joint::LEFT_HIP, joint::LEFT_KNEE)
                + bone(joint::LEFT_KNEE, joint::LEFT_ANKLE)
                + bone(joint::RIGHT_HIP, joint::RIGHT_KNEE)
                + bone(joint::RIGHT_KNEE, joint::RIGHT_ANKLE));
        // Flat-foot ankle height: over the frames where ankle and ball both rest.
        let contacts = detect_contacts(motion, &ContactThresholds::PHYSICAL);
        let mut flat = Vec::new();
        for (t, c) in contacts.iter().enumerate() {
            for (ankle, ball, k) in [
                (joint::LEFT_ANKLE, joint::LEFT_FOOT, 0),
                (joint::RIGHT_ANKLE, joint::RIGHT_FOOT, 2),
            ] {
                if c[k] && c[k + 1] {
                    flat.push(motion.joint(t, ankle).z - motion.joint(t, ball).z);
                }
            }
        }
        let ankle_height = if flat.is_empty() {
            (motion.joint(0, joint::LEFT_ANKLE).z - motion.joint(0, joint::LEFT_FOOT).z).max(0.0)
        } else {
            median(&flat).max(0.0)
        };
        HumanMeasures {
            arm_length: arm,
            leg_length: thigh_shank + ankle_height,
            ankle_height,
        }
    }
}

/// The scale factors robot / human.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scales {
    /// Arm length ratio.
    pub arm: f64,
    /// Leg length ratio (also scales the root's height and path).
    pub leg: f64,
}

/// What the robot should do in one output frame.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameTargets {
    /// Root (base origin) position target, world, metres.
    pub root: Vector3<f64>,
    /// Root heading (yaw about +z), radians, unwrapped over the motion.
    pub yaw: f64,
    /// End-effector positions minus the root position, world axes, [`EE_NAMES`] order.
    pub ee_rel: [Vector3<f64>; 4],
    /// Foot contacts, left and right.
    pub contacts: [bool; 2],
    /// Where the centre of mass is pulled horizontally (world; [`crate::balance`]), if
    /// anywhere.
    pub com_target: Option<Vector3<f64>>,
}

/// Targets for a whole motion at `fps`.
#[derive(Debug, Clone, PartialEq)]
pub struct MotionTargets {
    /// Output rate, frames per second.
    pub fps: f64,
    /// One entry per output frame.
    pub frames: Vec<FrameTargets>,
    /// The scale factors used.
    pub scales: Scales,
    /// The human measurements.
    pub human: HumanMeasures,
    /// The motion resampled to `fps` (what the targets were computed from).
    pub human_motion: Motion,
}

/// Heading of the hips: forward = (left hip − right hip) × up … turned to yaw.
fn hip_yaw(motion: &Motion, t: usize) -> f64 {
    let across = motion.joint(t, joint::LEFT_HIP) - motion.joint(t, joint::RIGHT_HIP);
    let fwd = across.cross(&Vector3::z());
    fwd.y.atan2(fwd.x)
}

/// Wraps an angle difference into (−π, π].
fn wrap(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    a - two_pi * ((a + std::f64::consts::PI) / two_pi).floor()
}

/// Computes the targets of `motion` for the robot measured in `robot`, at `fps`.
pub fn compute_targets(motion: &Motion, robot: &RobotMeasures, fps: f64) -> MotionTargets {
    let human = HumanMeasures::measure(motion);
    let scales = Scales {
        arm: robot.arm_length / human.arm_length,
        leg: robot.leg_length / human.leg_length,
    };
    // Contacts are detected at the corpus rate (the thresholds are per 20-fps frame), then
    // looked up by time.
    let at20 = motion.resampled(human_motion::FPS);
    let contacts20 = detect_contacts(&at20, &ContactThresholds::PHYSICAL);
    let m = motion.resampled(fps as f32);
    let hip_mid_robot = 0.5 * (robot.hips[0] + robot.hips[1]);
    let mut frames = Vec::with_capacity(m.num_frames());
    let mut prev_yaw: Option<f64> = None;
    for t in 0..m.num_frames() {
        let raw = hip_yaw(&m, t);
        let yaw = match prev_yaw {
            Some(p) => p + wrap(raw - p),
            None => raw,
        };
        prev_yaw = Some(yaw);
        let rot = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw);
        let local = |v: Vector3<f64>| rot.inverse_transform_vector(&v);
        let hip_mid = 0.5 * (m.joint(t, joint::LEFT_HIP) + m.joint(t, joint::RIGHT_HIP));
        let root = scales.leg * hip_mid - rot * hip_mid_robot;
        let mut ee_rel = [Vector3::zeros(); 4];
        for k in 0..2 {
            let (sh, wr, hip, ankle, ball) = if k == 0 {
                (
                    joint::LEFT_SHOULDER,
                    joint::LEFT_WRIST,
                    joint::LEFT_HIP,
                    joint::LEFT_ANKLE,
                    joint::LEFT_FOOT,
                )
            } else {
                (
                    joint::RIGHT_SHOULDER,
                    joint::RIGHT_WRIST,
                    joint::RIGHT_HIP,
                    joint::RIGHT_ANKLE,
                    joint::RIGHT_FOOT,
                )
            };
            let hand = robot.shoulders[k] + scales.arm * local(m.joint(t, wr) - m.joint(t, sh));
            let (a, b) = (m.joint(t, ankle), m.joint(t, ball));
            // Sole point under the middle of the foot: flat foot at z = 0.
            let sole = Vector3::new(
                0.5 * (a.x + b.x),
                0.5 * (a.y + b.y),
                0.5 * ((a.z - human.ankle_height) + b.z),
            );
            let foot = robot.hips[k] + scales.leg * local(sole - m.joint(t, hip));
            ee_rel[k] = rot * hand;
            ee_rel[2 + k] = rot * foot;
        }
        let time = t as f64 / fps;
        let i = ((time * human_motion::FPS as f64 + 1e-9).floor() as usize)
            .min(contacts20.len().saturating_sub(1));
        let c = contacts20.get(i).copied().unwrap_or([true; 4]);
        frames.push(FrameTargets {
            root,
            yaw,
            ee_rel,
            contacts: [c[0] || c[1], c[2] || c[3]],
            com_target: None,
        });
    }
    MotionTargets {
        fps,
        frames,
        scales,
        human,
        human_motion: m,
    }
}
