//! Static balance of the retargeted motion: in single support the robot's centre of mass
//! is pulled over the stance foot.
//!
//! A human's balance does not survive the change of body: Digit's legs carry a larger share
//! of its mass, so a human kick retargeted limb by limb leaves Digit's centre of mass 6–7 cm
//! inside its stance foot (measured on the kick slowly that `wia learn` made), and a
//! simulation started from such a frame falls. Only single support held for at least
//! [`BALANCE_MIN_STANCE_S`] is balanced: a walk's or a jog's short stances are dynamic (the
//! centre of mass passes over the foot, it does not rest there). The retargeting solves
//! twice: the second pass pulls the centre of mass from where the first put it, `c₀`, to
//! `c₀ + s (p_stance − c₀)`, where `s` ramps in over [`BALANCE_RAMP_S`] before a foot
//! lifts and out after it lands, so the weight shift is spread over time instead of
//! jumping at lift-off.

use std::ops::Range;

use nalgebra::Vector3;
use robot_model::reference::ReferenceMotion;
use robot_model::{KinematicState, RobotModel};
use serde::{Deserialize, Serialize};

/// The balance weight `wia retarget --balance` and [`crate::Retargeter::rebalance`] use
/// (1/m²): over ten times a foot's, so the centre of mass ends within 1 cm of the target.
pub const BALANCE_WEIGHT: f64 = 50.0;

/// How long the pull over the stance foot ramps in before lift-off and out after
/// touchdown, seconds.
pub const BALANCE_RAMP_S: f64 = 0.3;

/// The shortest single support that is balanced statically, seconds.
pub const BALANCE_MIN_STANCE_S: f64 = 1.0;

/// Contact gaps up to this long are detection glitches (the kick slowly's stance foot
/// "lifts" for 3 frames mid-kick and lands 4 cm over), closed before balancing, seconds.
pub const MAX_CONTACT_GAP_S: f64 = 0.1;

/// Closes each foot's contact gaps of at most `max_gap` frames between two contacts.
pub fn fill_contact_gaps(contacts: &mut [[bool; 2]], max_gap: usize) {
    let n = contacts.len();
    for side in 0..2 {
        let mut i = 0;
        while i < n {
            if contacts[i][side] {
                i += 1;
                continue;
            }
            let end = (i..n).find(|&j| contacts[j][side]).unwrap_or(n);
            if i > 0 && end < n && end - i <= max_gap {
                for c in &mut contacts[i..end] {
                    c[side] = true;
                }
            }
            i = end;
        }
    }
}

/// The foot a frame's centre of mass is moved over, and how far (0: not at all, 1: over
/// the foot).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BalanceTarget {
    /// 0: left, 1: right.
    pub foot: usize,
    /// Share of the way from the unbalanced centre of mass to the foot.
    pub weight: f64,
}

/// The foot alone on the ground, if one is (0: left, 1: right).
fn stance_foot(c: &[bool; 2]) -> Option<usize> {
    match c {
        [true, false] => Some(0),
        [false, true] => Some(1),
        _ => None,
    }
}

/// The runs of single support on one foot lasting at least `min_frames`, with that foot.
fn held_stances(contacts: &[[bool; 2]], min_frames: usize) -> Vec<(Range<usize>, usize)> {
    let n = contacts.len();
    let mut held = Vec::new();
    let mut start = 0;
    while start < n {
        let foot = stance_foot(&contacts[start]);
        let end = (start..n)
            .find(|&j| stance_foot(&contacts[j]) != foot)
            .unwrap_or(n);
        if let Some(foot) = foot
            && end - start >= min_frames
        {
            held.push((start..end, foot));
        }
        start = end;
    }
    held
}

/// The balance target of each frame from the foot contacts: full weight over the stance
/// foot in single support that lasts at least `min_stance_frames`, ramped linearly over
/// `ramp_frames` into the double support or flight on either side of it, none elsewhere.
pub fn plan_balance(
    contacts: &[[bool; 2]],
    min_stance_frames: usize,
    ramp_frames: usize,
) -> Vec<Option<BalanceTarget>> {
    let n = contacts.len();
    let held = held_stances(contacts, min_stance_frames);
    let mut plan: Vec<Option<BalanceTarget>> = vec![None; n];
    for (frames, foot) in &held {
        plan[frames.clone()].fill(Some(BalanceTarget {
            foot: *foot,
            weight: 1.0,
        }));
    }
    // Ramps from each held stance's ends; a frame between two keeps the nearer (stronger).
    let ramp = ramp_frames.max(1);
    for (frames, foot) in held {
        for d in 1..ramp {
            let weight = 1.0 - d as f64 / ramp as f64;
            let before = frames.start.checked_sub(d);
            let after = Some(frames.end - 1 + d).filter(|&j| j < n);
            for j in [before, after].into_iter().flatten() {
                if plan[j].is_none_or(|p| p.weight < weight) {
                    plan[j] = Some(BalanceTarget { foot, weight });
                }
            }
        }
    }
    plan
}

/// Horizontal distance of the centre of mass from the stance foot in the single-support
/// frames of a reference: what [`plan_balance`] corrects.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BalanceOffsets {
    /// Frames in single support.
    pub single_support_frames: usize,
    /// Mean horizontal distance, metres.
    pub mean_m: f64,
    /// Largest horizontal distance, metres.
    pub max_m: f64,
}

/// The centre of mass's horizontal distance from the stance foot over the single-support
/// frames of `states` (`foot_links`: left and right foot frames).
pub fn balance_offsets(
    model: &RobotModel,
    foot_links: [usize; 2],
    states: &[KinematicState],
    contacts: &[[bool; 2]],
) -> BalanceOffsets {
    let (mut sum, mut max, mut count) = (0.0, 0.0f64, 0usize);
    for (s, c) in states.iter().zip(contacts) {
        let Some(side) = stance_foot(c) else {
            continue;
        };
        let foot = foot_links[side];
        let poses = model.forward_kinematics(s);
        let d = model.center_of_mass_from_poses(&poses).coords - poses[foot].translation.vector;
        let h = Vector3::new(d.x, d.y, 0.0).norm();
        sum += h;
        max = max.max(h);
        count += 1;
    }
    BalanceOffsets {
        single_support_frames: count,
        mean_m: if count > 0 { sum / count as f64 } else { 0.0 },
        max_m: max,
    }
}

/// The foot contacts of a reference's frames.
pub fn contacts_of(reference: &ReferenceMotion) -> Vec<[bool; 2]> {
    reference.frames.iter().map(|f| f.foot_contacts).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn single_support_pulls_fully_and_ramps_out_on_both_sides() {
        let mut c = vec![[true, true]; 10];
        c.extend(vec![[true, false]; 5]);
        c.extend(vec![[false, false]; 2]);
        c.extend(vec![[true, true]; 10]);
        let p = plan_balance(&c, 3, 4);
        assert_eq!(p[0], None);
        assert_eq!(p[6], None);
        assert_eq!(p[7].unwrap().foot, 0);
        assert!((p[7].unwrap().weight - 0.25).abs() < 1e-12);
        assert!((p[9].unwrap().weight - 0.75).abs() < 1e-12);
        assert!(p[10..15].iter().all(|b| *b
            == Some(BalanceTarget {
                foot: 0,
                weight: 1.0
            })));
        // The flight after the stance keeps pulling over the last stance foot, fading.
        assert!((p[15].unwrap().weight - 0.75).abs() < 1e-12);
        assert!((p[17].unwrap().weight - 0.25).abs() < 1e-12);
        assert_eq!(p[18], None);
    }

    #[test]
    fn double_support_and_flight_far_from_a_stance_are_left_alone() {
        let c = vec![[true, true], [false, false], [true, true]];
        assert!(plan_balance(&c, 1, 15).iter().all(Option::is_none));
    }

    #[test]
    fn short_contact_gaps_close_and_real_swings_stay() {
        let mut c = vec![[true, true]; 3];
        c.extend(vec![[false, true]; 2]);
        c.extend(vec![[true, true]; 3]);
        c.extend(vec![[false, true]; 20]);
        c.extend(vec![[true, true]; 3]);
        c.extend(vec![[false, true]; 2]);
        fill_contact_gaps(&mut c, 5);
        assert!(c[3][0] && c[4][0], "the 2-frame gap closes");
        assert!(!c[8][0] && !c[27][0], "the 20-frame swing stays");
        assert!(
            !c[31][0] && !c[32][0],
            "a gap at the end is a lift-off, not a gap"
        );
        assert!(c.iter().all(|f| f[1]));
    }

    #[test]
    fn short_stances_of_a_gait_are_not_balanced() {
        let mut c = Vec::new();
        for _ in 0..4 {
            c.extend(vec![[true, false]; 10]);
            c.extend(vec![[true, true]; 3]);
            c.extend(vec![[false, true]; 10]);
            c.extend(vec![[true, true]; 3]);
        }
        assert!(plan_balance(&c, 25, 15).iter().all(Option::is_none));
        assert!(plan_balance(&c, 10, 15).iter().any(Option::is_some));
    }
}
