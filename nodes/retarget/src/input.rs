//! Checks of incoming human motions, from files and from `/human_motion` messages.
//!
//! Everything the solver would choke on is refused here, with a message that names the
//! problem: fewer than 2 frames, non-finite coordinates (with frame and joint), a joint
//! count other than 22, joint names that are not the HumanML3D skeleton's; a message of more
//! than [`MAX_MESSAGE_FRAMES`] frames or a prompt over [`MAX_PROMPT_CHARS`] characters.

use human_motion::Motion;
use human_motion::skeleton::{JOINT_NAMES, NUM_JOINTS};
use msgs::wia_msgs::HumanMotion;

use crate::error::RetargetError;

/// Checks a motion: positive rate, at least 2 frames, finite coordinates, and plausible
/// scale (a body, not a point).
pub fn validate_motion(motion: &Motion) -> Result<(), RetargetError> {
    let bad = |s: String| Err(RetargetError::BadInput(s));
    if !(motion.fps.is_finite() && motion.fps > 0.0) {
        return bad(format!("fps must be positive, got {}", motion.fps));
    }
    if motion.frames.len() < 2 {
        return bad(format!(
            "needs at least 2 frames, got {}",
            motion.frames.len()
        ));
    }
    for (t, f) in motion.frames.iter().enumerate() {
        for (j, p) in f.iter().enumerate() {
            if p.iter().any(|c| !c.is_finite()) {
                return bad(format!(
                    "non-finite position at frame {t}, joint {j} ({})",
                    JOINT_NAMES[j]
                ));
            }
        }
    }
    let leg = (motion.joint(0, 1) - motion.joint(0, 4)).norm();
    if !(leg > 0.05 && leg < 5.0) {
        return bad(format!(
            "left thigh is {leg:.3} m long in frame 0; expected metres on a human skeleton"
        ));
    }
    Ok(())
}

/// The most frames a `/human_motion` message may carry (60 s at 100 fps; generated motions
/// have at most 200).
pub const MAX_MESSAGE_FRAMES: usize = 6000;

/// The longest prompt a `/human_motion` message may carry, in characters (as text_to_motion).
pub const MAX_PROMPT_CHARS: usize = 2000;

/// Converts a `wia_msgs/HumanMotion` message into a [`Motion`] (joints reordered by name
/// into HumanML3D order) and checks it with [`validate_motion`].
pub fn motion_from_msg(msg: &HumanMotion) -> Result<Motion, RetargetError> {
    let bad = |s: String| Err(RetargetError::BadInput(s));
    if msg.frame_count as usize > MAX_MESSAGE_FRAMES {
        return bad(format!(
            "frame_count {} is over the limit of {MAX_MESSAGE_FRAMES} frames per message",
            msg.frame_count
        ));
    }
    let chars = msg.prompt.chars().count();
    if chars > MAX_PROMPT_CHARS {
        return bad(format!(
            "a prompt of {chars} characters; at most {MAX_PROMPT_CHARS}"
        ));
    }
    let nj = msg.joint_names.len();
    if nj != NUM_JOINTS {
        return bad(format!(
            "expected {NUM_JOINTS} joints (the HumanML3D skeleton), got {nj}"
        ));
    }
    let unknown: Vec<&str> = msg
        .joint_names
        .iter()
        .map(String::as_str)
        .filter(|n| !JOINT_NAMES.contains(n))
        .collect();
    if !unknown.is_empty() {
        return bad(format!(
            "unknown skeleton: joint names {unknown:?} are not HumanML3D joints ({})",
            JOINT_NAMES.join(", ")
        ));
    }
    let mut slot = [usize::MAX; NUM_JOINTS];
    for (k, name) in msg.joint_names.iter().enumerate() {
        let j = JOINT_NAMES.iter().position(|n| n == name).expect("checked");
        if slot[j] != usize::MAX {
            return bad(format!("joint '{name}' appears twice"));
        }
        slot[j] = k;
    }
    let frames = msg.frame_count as usize;
    if msg.positions.len() != frames * nj {
        return bad(format!(
            "frame_count {frames} × {nj} joints needs {} positions, got {}",
            frames * nj,
            msg.positions.len()
        ));
    }
    let motion = Motion {
        fps: msg.fps,
        frames: (0..frames)
            .map(|t| {
                std::array::from_fn(|j| {
                    let p = &msg.positions[t * nj + slot[j]];
                    [p.x as f32, p.y as f32, p.z as f32]
                })
            })
            .collect(),
    };
    validate_motion(&motion)?;
    Ok(motion)
}
