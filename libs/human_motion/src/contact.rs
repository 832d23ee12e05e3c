//! Foot contact detection from foot height and speed, as HumanML3D's feature
//! extraction (`foot_detect` in `motion_process.py`) does.

use crate::motion::Motion;
use crate::skeleton::joint;

/// The four foot joints whose contacts HumanML3D records, in feature order.
pub const CONTACT_JOINTS: [usize; 4] = [
    joint::LEFT_ANKLE,
    joint::LEFT_FOOT,
    joint::RIGHT_ANKLE,
    joint::RIGHT_FOOT,
];

/// Thresholds of [`detect_contacts`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactThresholds {
    /// A joint is in contact only if it moves less than this between two frames,
    /// metres per frame.
    pub max_step: f64,
    /// ... and is lower than this: for the ankle and for the ball of the foot, metres
    /// above the floor (z = 0).
    pub max_height: [f64; 2],
}

impl ContactThresholds {
    /// HumanML3D's values: squared displacement below 0.002 m² per frame (about
    /// 0.045 m per frame, 0.9 m/s at 20 fps) and heights below 3.0 m (ankle) and 2.0 m
    /// (foot), so in effect speed alone decides. Used for the 4 contact features, so
    /// that they match the real dataset's statistics.
    pub const HUMANML3D: Self = Self {
        max_step: 0.044_721_359_549_995_8, // sqrt(0.002)
        max_height: [3.0, 2.0],
    };

    /// A stricter, physical test for checking motion: the joint is within a few
    /// centimetres of its flat-foot height and moves under 0.25 m/s at 20 fps.
    pub const PHYSICAL: Self = Self {
        max_step: 0.0125,
        max_height: [0.10, 0.04],
    };
}

/// Per frame `t` in `0..T-1`, whether the left ankle, left foot, right ankle and right
/// foot are in contact: displacement from `t` to `t+1` below `max_step` and height at
/// `t` below `max_height`. One fewer entry than frames, as in HumanML3D.
pub fn detect_contacts(motion: &Motion, th: &ContactThresholds) -> Vec<[bool; 4]> {
    (0..motion.num_frames().saturating_sub(1))
        .map(|t| {
            let mut c = [false; 4];
            for (k, &j) in CONTACT_JOINTS.iter().enumerate() {
                let step = (motion.joint(t + 1, j) - motion.joint(t, j)).norm();
                let h = motion.joint(t, j).z;
                c[k] = step < th.max_step && h < th.max_height[k % 2];
            }
            c
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::skeleton::{NUM_JOINTS, Skeleton};
    use nalgebra::Vector3;

    #[test]
    fn moving_or_lifted_feet_are_not_in_contact() {
        let s = Skeleton::default();
        let frames: Vec<_> = (0..10)
            .map(|t| {
                let mut p = s.rest_pose(Vector3::new(0.0, 0.0, 0.94));
                // The left leg rises after frame 4; the right foot slides 5 cm per frame.
                for j in [joint::LEFT_ANKLE, joint::LEFT_FOOT] {
                    if t > 4 {
                        p[j].z += 0.2;
                    }
                }
                for j in [joint::RIGHT_ANKLE, joint::RIGHT_FOOT] {
                    p[j].x += 0.05 * t as f64;
                }
                let mut f = [[0.0f32; 3]; NUM_JOINTS];
                for j in 0..NUM_JOINTS {
                    f[j] = [p[j].x as f32, p[j].y as f32, p[j].z as f32];
                }
                f
            })
            .collect();
        let m = Motion::new(20.0, frames).unwrap();
        let c = detect_contacts(&m, &ContactThresholds::HUMANML3D);
        assert_eq!(c.len(), 9);
        assert!(c[0][0] && c[0][1]);
        assert!(
            !c[4][0],
            "the left ankle jumps 0.2 m between frames 4 and 5"
        );
        assert!(
            c[6][0],
            "HumanML3D's height limit is 3 m, so a still raised foot counts"
        );
        assert!(c.iter().all(|c| !c[2] && !c[3]), "the right foot slides");
        let p = detect_contacts(&m, &ContactThresholds::PHYSICAL);
        assert!(!p[6][0], "physically a foot 0.2 m up is not in contact");
    }
}
