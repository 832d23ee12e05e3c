//! Checks of motion: kinematic soundness (bone lengths, foot sliding, floor
//! penetration) and per-skill semantic checks ("a walk moves forward", "a hop has
//! flight phases", "raising the right hand lifts the right wrist above the head" …),
//! usable on any motion on the 22-joint skeleton, generated or captured.
//!
//! Heights are measured from each foot joint's lowest point over the motion, so the
//! checks do not depend on where the floor was put.

use nalgebra::{Vector2, Vector3};
use serde::Serialize;

use crate::corpus::{Action, Clip, Side, Skill};
use crate::motion::Motion;
use crate::skeleton::{NUM_JOINTS, joint};

/// Outcome of a check.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CheckResult {
    /// What was checked, e.g. "raise_hand(right)".
    pub name: String,
    /// Whether the motion passed.
    pub passed: bool,
    /// The measurements behind the verdict.
    pub detail: String,
}

/// A foot off the floor: both its ankle and ball this much above their lowest height.
pub const FOOT_CLEARANCE: f64 = 0.03;
/// Wrist-above-head and similar postures must last this many frames (0.5 s at 20 fps).
pub const HOLD_FRAMES: usize = 10;

/// Largest change of any bone's length from its length in the first frame, metres.
pub fn max_bone_length_deviation(motion: &Motion) -> f64 {
    if motion.num_frames() == 0 {
        return 0.0;
    }
    let first = motion.bone_lengths(0);
    (0..motion.num_frames())
        .flat_map(|t| {
            let l = motion.bone_lengths(t);
            (1..NUM_JOINTS)
                .map(move |j| (l[j] - first[j]).abs())
                .collect::<Vec<_>>()
        })
        .fold(0.0, f64::max)
}

/// Largest horizontal movement of a foot joint (ankle or ball) between two frames in
/// which it is on the floor (within `margin` of its lowest height), metres per frame.
pub fn max_foot_slide(motion: &Motion, margin: f64) -> f64 {
    let mut worst = 0.0f64;
    for j in [
        joint::LEFT_ANKLE,
        joint::LEFT_FOOT,
        joint::RIGHT_ANKLE,
        joint::RIGHT_FOOT,
    ] {
        let low = (0..motion.num_frames())
            .map(|t| motion.joint(t, j).z)
            .fold(f64::INFINITY, f64::min);
        for t in 1..motion.num_frames() {
            let (a, b) = (motion.joint(t - 1, j), motion.joint(t, j));
            if a.z < low + margin && b.z < low + margin {
                worst = worst.max((b.xy() - a.xy()).norm());
            }
        }
    }
    worst
}

/// Lowest height of any joint over the motion (below 0 means under the floor z = 0).
pub fn min_joint_height(motion: &Motion) -> f64 {
    motion
        .frames
        .iter()
        .flatten()
        .map(|p| p[2] as f64)
        .fold(f64::INFINITY, f64::min)
}

/// Largest joint speed, m/s (a plausibility measure).
pub fn max_joint_speed(motion: &Motion) -> f64 {
    let mut worst = 0.0f64;
    for t in 1..motion.num_frames() {
        for j in 0..NUM_JOINTS {
            worst =
                worst.max((motion.joint(t, j) - motion.joint(t - 1, j)).norm() * motion.fps as f64);
        }
    }
    worst
}

/// Measurements shared by the semantic checks.
struct Measures<'a> {
    m: &'a Motion,
    n: usize,
    /// Lowest height of the ankles and of the balls of the feet.
    low_ankle: f64,
    low_ball: f64,
    /// Initial forward and left directions.
    fwd: Vector2<f64>,
    left: Vector2<f64>,
    /// Facing, unwrapped, relative to the start.
    heading: Vec<f64>,
}

impl<'a> Measures<'a> {
    fn new(m: &'a Motion) -> Self {
        let n = m.num_frames();
        let low = |a: usize, b: usize| {
            (0..n)
                .flat_map(|t| [m.joint(t, a).z, m.joint(t, b).z])
                .fold(f64::INFINITY, f64::min)
        };
        let yaw0 = m.facing_yaw(0);
        let mut heading = Vec::with_capacity(n);
        let mut prev = 0.0;
        for t in 0..n {
            let raw = m.facing_yaw(t) - yaw0;
            let mut d = raw - prev;
            d = (d + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
            prev += d;
            heading.push(prev);
        }
        Measures {
            m,
            n,
            low_ankle: low(joint::LEFT_ANKLE, joint::RIGHT_ANKLE),
            low_ball: low(joint::LEFT_FOOT, joint::RIGHT_FOOT),
            fwd: Vector2::new(yaw0.cos(), yaw0.sin()),
            left: Vector2::new(-yaw0.sin(), yaw0.cos()),
            heading,
        }
    }
    fn p(&self, t: usize, j: usize) -> Vector3<f64> {
        self.m.joint(t, j)
    }
    fn foot_joints(side: Side) -> (usize, usize) {
        match side {
            Side::Left => (joint::LEFT_ANKLE, joint::LEFT_FOOT),
            Side::Right => (joint::RIGHT_ANKLE, joint::RIGHT_FOOT),
        }
    }
    /// How far a foot is above the floor (the lower of its ankle's and ball's rise).
    fn foot_rise(&self, t: usize, side: Side) -> f64 {
        let (a, b) = Self::foot_joints(side);
        (self.p(t, a).z - self.low_ankle).min(self.p(t, b).z - self.low_ball)
    }
    /// Whether a foot leaves the floor at some point.
    fn lifted(&self, side: Side) -> bool {
        self.max_rise(side) > FOOT_CLEARANCE
    }
    fn up(&self, t: usize, side: Side) -> bool {
        self.foot_rise(t, side) > FOOT_CLEARANCE
    }
    /// Runs of at least two frames with both feet off the floor.
    fn flight_phases(&self) -> usize {
        let mut phases = 0;
        let mut run = 0;
        for t in 0..self.n {
            if self.up(t, Side::Left) && self.up(t, Side::Right) {
                run += 1;
                if run == 2 {
                    phases += 1;
                }
            } else {
                run = 0;
            }
        }
        phases
    }
    fn flight_frames(&self) -> usize {
        (0..self.n)
            .filter(|&t| self.up(t, Side::Left) && self.up(t, Side::Right))
            .count()
    }
    /// Pelvis displacement from first to last frame: (forward, left), initial frame.
    fn displacement(&self) -> (f64, f64) {
        let d = (self.p(self.n - 1, joint::PELVIS) - self.p(0, joint::PELVIS)).xy();
        (d.dot(&self.fwd), d.dot(&self.left))
    }
    /// Largest horizontal distance of the pelvis from where it started.
    fn max_excursion(&self) -> f64 {
        let p0 = self.p(0, joint::PELVIS).xy();
        (0..self.n)
            .map(|t| (self.p(t, joint::PELVIS).xy() - p0).norm())
            .fold(0.0, f64::max)
    }
    /// Fastest average pelvis speed over any one-second window, m/s.
    fn window_speed(&self) -> f64 {
        let w = (self.m.fps as usize).max(1);
        if self.n <= w {
            let (f, l) = self.displacement();
            return (f * f + l * l).sqrt() / (self.n as f64 / self.m.fps as f64).max(1e-6);
        }
        (0..self.n - w)
            .map(|t| {
                (self.p(t + w, joint::PELVIS).xy() - self.p(t, joint::PELVIS).xy()).norm()
                    * self.m.fps as f64
                    / w as f64
            })
            .fold(0.0, f64::max)
    }
    fn max_heading_change(&self) -> f64 {
        self.heading.iter().map(|h| h.abs()).fold(0.0, f64::max)
    }
    fn final_heading(&self) -> f64 {
        *self.heading.last().unwrap_or(&0.0)
    }
    fn max_rise(&self, side: Side) -> f64 {
        (0..self.n)
            .map(|t| self.foot_rise(t, side))
            .fold(f64::NEG_INFINITY, f64::max)
    }
    fn wrist(side: Side) -> usize {
        match side {
            Side::Left => joint::LEFT_WRIST,
            Side::Right => joint::RIGHT_WRIST,
        }
    }
    fn shoulder(side: Side) -> usize {
        match side {
            Side::Left => joint::LEFT_SHOULDER,
            Side::Right => joint::RIGHT_SHOULDER,
        }
    }
    /// Highest height of a wrist above its shoulder over the motion.
    fn wrist_peak_over_shoulder(&self, side: Side) -> f64 {
        (0..self.n)
            .map(|t| self.p(t, Self::wrist(side)).z - self.p(t, Self::shoulder(side)).z)
            .fold(f64::NEG_INFINITY, f64::max)
    }
    fn wrist_above_head(&self, t: usize, side: Side) -> bool {
        self.p(t, Self::wrist(side)).z > self.p(t, joint::HEAD).z
    }
    /// Longest run of frames for which `f` holds.
    fn longest(&self, f: impl Fn(usize) -> bool) -> usize {
        let (mut best, mut run) = (0, 0);
        for t in 0..self.n {
            run = if f(t) { run + 1 } else { 0 };
            best = best.max(run);
        }
        best
    }
    /// Body-frame forward and left axes at frame t (from the facing there).
    fn axes(&self, t: usize) -> (Vector2<f64>, Vector2<f64>) {
        let y = self.m.facing_yaw(t);
        (
            Vector2::new(y.cos(), y.sin()),
            Vector2::new(-y.sin(), y.cos()),
        )
    }
}

/// Number of swings between turning points of `x` that exceed `hysteresis`.
fn oscillations(x: &[f64], hysteresis: f64) -> usize {
    if x.is_empty() {
        return 0;
    }
    let (mut lo, mut hi) = (x[0], x[0]);
    let mut dir = 0i32; // +1 rising, -1 falling
    let mut swings = 0;
    for &v in x {
        match dir {
            0 => {
                lo = lo.min(v);
                hi = hi.max(v);
                if hi - lo > hysteresis {
                    dir = if v >= hi { 1 } else { -1 };
                    swings += 1;
                    (lo, hi) = (v, v);
                }
            }
            1 => {
                hi = hi.max(v);
                if hi - v > hysteresis {
                    dir = -1;
                    swings += 1;
                    lo = v;
                }
            }
            _ => {
                lo = lo.min(v);
                if v - lo > hysteresis {
                    dir = 1;
                    swings += 1;
                    hi = v;
                }
            }
        }
    }
    swings
}

fn result(name: String, passed: bool, detail: String) -> CheckResult {
    CheckResult {
        name,
        passed,
        detail,
    }
}

/// Whether a skill's motion passed, and the measurements behind the verdict.
type Verdict = (bool, String);

const RESOLVED: &str = "side resolved above";

/// Checks that `motion` shows `skill` (on `side`, where the skill has one; `None`
/// accepts either side).
pub fn check_skill(skill: Skill, side: Option<Side>, motion: &Motion) -> CheckResult {
    let name = match side {
        Some(s) => format!("{}({})", skill.name(), s.word()),
        None => skill.name().to_string(),
    };
    if motion.num_frames() < 4 {
        return result(name, false, "too short".into());
    }
    if side.is_none()
        && matches!(
            skill,
            Skill::RaiseHand | Skill::Wave | Skill::SideStep | Skill::Kick | Skill::TurnAround
        )
    {
        let l = check_skill(skill, Some(Side::Left), motion);
        let r = check_skill(skill, Some(Side::Right), motion);
        return result(
            name,
            l.passed || r.passed,
            format!("left: {}; right: {}", l.detail, r.detail),
        );
    }
    let m = Measures::new(motion);
    let (passed, detail) = match skill {
        Skill::WalkForward => walk_forward(&m),
        Skill::WalkBackward => walk_backward(&m),
        Skill::Run => run(&m),
        Skill::HopForward => hop_forward(&m),
        Skill::JumpInPlace => jump_in_place(&m),
        Skill::Celebrate => celebrate(&m),
        Skill::RaiseHand => raise_hand(&m, side.expect(RESOLVED)),
        Skill::BothHandsUp => both_hands_up(&m),
        Skill::Wave => wave(&m, side.expect(RESOLVED)),
        Skill::SideStep => side_step(&m, side.expect(RESOLVED)),
        Skill::Kick => kick(&m, side.expect(RESOLVED)),
        Skill::TurnAround => turn_around(&m, side.expect(RESOLVED)),
        Skill::Squat => squat(&m),
        Skill::StandStill => stand_still(&m),
    };
    result(name, passed, detail)
}

fn walk_forward(m: &Measures) -> Verdict {
    let (fwd, lat) = m.displacement();
    let ok = fwd >= 0.5
        && lat.abs() < 0.5 * fwd
        && m.lifted(Side::Left)
        && m.lifted(Side::Right)
        && m.flight_frames() * 20 < m.n
        && m.max_heading_change() < 0.8
        && m.window_speed() < 2.2;
    (
        ok,
        format!(
            "forward {fwd:.2} m, lateral {lat:.2} m, flight frames {}, top speed {:.2} m/s, heading change {:.0}°",
            m.flight_frames(),
            m.window_speed(),
            m.max_heading_change().to_degrees()
        ),
    )
}

fn walk_backward(m: &Measures) -> Verdict {
    let (fwd, lat) = m.displacement();
    let ok = fwd <= -0.4
        && lat.abs() < 0.5 * fwd.abs()
        && m.lifted(Side::Left)
        && m.lifted(Side::Right)
        && m.max_heading_change() < 0.8;
    (
        ok,
        format!(
            "forward {fwd:.2} m, lateral {lat:.2} m, heading change {:.0}°",
            m.max_heading_change().to_degrees()
        ),
    )
}

fn run(m: &Measures) -> Verdict {
    let (fwd, _) = m.displacement();
    let v = m.window_speed();
    (
        fwd >= 1.0 && v >= 1.9,
        format!("forward {fwd:.2} m, top speed {v:.2} m/s"),
    )
}

fn hop_forward(m: &Measures) -> Verdict {
    let (fwd, _) = m.displacement();
    let f = m.flight_phases();
    (
        f >= 1 && fwd >= 0.2 && m.max_heading_change() < 0.8,
        format!("flight phases {f}, forward {fwd:.2} m"),
    )
}

fn jump_in_place(m: &Measures) -> Verdict {
    let f = m.flight_phases();
    let e = m.max_excursion();
    (
        f >= 1 && e < 0.25,
        format!("flight phases {f}, pelvis excursion {e:.2} m"),
    )
}

fn celebrate(m: &Measures) -> Verdict {
    let f = m.flight_phases();
    let both = (0..m.n)
        .filter(|&t| m.wrist_above_head(t, Side::Left) && m.wrist_above_head(t, Side::Right))
        .count();
    let hz: Vec<f64> = (0..m.n)
        .map(|t| {
            m.p(t, joint::LEFT_WRIST).z + m.p(t, joint::RIGHT_WRIST).z - 2.0 * m.p(t, joint::HEAD).z
        })
        .collect();
    let swings = oscillations(&hz, 0.04);
    (
        f >= 2 && both >= HOLD_FRAMES && swings >= 3 && m.max_excursion() < 0.5,
        format!(
            "flight phases {f}, frames with both wrists over the head {both}, arm swings {swings}"
        ),
    )
}

fn raise_hand(m: &Measures, s: Side) -> Verdict {
    let up = m.longest(|t| m.wrist_above_head(t, s));
    let other_high = m.wrist_peak_over_shoulder(s.other());
    (
        up >= HOLD_FRAMES && other_high < 0.0,
        format!(
            "{} wrist over the head for {up} frames; other wrist peaks {other_high:.2} m relative to its shoulder",
            s.word()
        ),
    )
}

fn both_hands_up(m: &Measures) -> Verdict {
    let up = m.longest(|t| m.wrist_above_head(t, Side::Left) && m.wrist_above_head(t, Side::Right));
    (
        up >= HOLD_FRAMES,
        format!("both wrists over the head for {up} frames"),
    )
}

fn wave(m: &Measures, s: Side) -> Verdict {
    let (w, sh) = (Measures::wrist(s), Measures::shoulder(s));
    let above: Vec<usize> = (0..m.n)
        .filter(|&t| m.p(t, w).z > m.p(t, sh).z + 0.05)
        .collect();
    let lateral: Vec<f64> = above
        .iter()
        .map(|&t| {
            let (_, left) = m.axes(t);
            (m.p(t, w) - m.p(t, sh)).xy().dot(&left)
        })
        .collect();
    let swings = oscillations(&lateral, 0.04);
    let other_high = m.wrist_peak_over_shoulder(s.other());
    (
        above.len() >= HOLD_FRAMES && swings >= 3 && other_high < 0.0,
        format!(
            "{} wrist over the shoulder for {} frames, {swings} side-to-side swings",
            s.word(),
            above.len()
        ),
    )
}

fn side_step(m: &Measures, s: Side) -> Verdict {
    let (fwd, lat) = m.displacement();
    let toward = lat * s.sign();
    (
        toward >= 0.25
            && fwd.abs() < 0.5 * toward
            && m.max_heading_change() < 0.5
            && m.lifted(Side::Left)
            && m.lifted(Side::Right),
        format!(
            "toward the {} {toward:.2} m, forward {fwd:.2} m, heading change {:.0}°",
            s.word(),
            m.max_heading_change().to_degrees()
        ),
    )
}

fn kick(m: &Measures, s: Side) -> Verdict {
    let (ankle, _) = Measures::foot_joints(s);
    let best = (0..m.n)
        .filter(|&t| {
            let (f, _) = m.axes(t);
            (m.p(t, ankle) - m.p(t, joint::PELVIS)).xy().dot(&f) > 0.1
        })
        .map(|t| m.p(t, ankle).z - m.low_ankle)
        .fold(0.0, f64::max);
    let other = m.max_rise(s.other());
    (
        best >= 0.2 && other < FOOT_CLEARANCE,
        format!(
            "{} ankle rises {best:.2} m ahead of the pelvis; other foot rises {other:.3} m",
            s.word()
        ),
    )
}

fn turn_around(m: &Measures, s: Side) -> Verdict {
    let turned = m.final_heading() * s.sign();
    let e = m.max_excursion();
    (
        turned >= 2.1 && e < 0.5,
        format!(
            "turned {:.0}° to the {}, pelvis excursion {e:.2} m",
            turned.to_degrees(),
            s.word()
        ),
    )
}

fn squat(m: &Measures) -> Verdict {
    let z0 = m.p(0, joint::PELVIS).z;
    let zmin = (0..m.n)
        .map(|t| m.p(t, joint::PELVIS).z)
        .fold(f64::INFINITY, f64::min);
    let z1 = m.p(m.n - 1, joint::PELVIS).z;
    let rise = m.max_rise(Side::Left).max(m.max_rise(Side::Right));
    (
        z0 - zmin >= 0.15 && (z1 - z0).abs() < 0.05 && rise < FOOT_CLEARANCE,
        format!(
            "pelvis drops {:.2} m, ends {:.2} m from its start height, feet rise {rise:.3} m",
            z0 - zmin,
            z1 - z0
        ),
    )
}

fn stand_still(m: &Measures) -> Verdict {
    let e = m.max_excursion();
    let rise = m.max_rise(Side::Left).max(m.max_rise(Side::Right));
    let hands = (0..m.n)
        .flat_map(|t| {
            [Side::Left, Side::Right]
                .map(|s| m.p(t, Measures::wrist(s)).z - m.p(t, Measures::shoulder(s)).z)
        })
        .fold(f64::NEG_INFINITY, f64::max);
    (
        e < 0.08 && rise < 0.02 && hands < -0.15 && m.max_heading_change() < 0.17,
        format!(
            "pelvis excursion {e:.3} m, feet rise {rise:.3} m, highest wrist {hands:.2} m relative to its shoulder, heading change {:.0}°",
            m.max_heading_change().to_degrees()
        ),
    )
}

/// Checks a motion against an action (its skill and side).
pub fn check_action(action: &Action, motion: &Motion) -> CheckResult {
    check_skill(action.skill(), action.side(), motion)
}

/// Checks each segment of a corpus clip against its action.
pub fn check_clip(clip: &Clip) -> Vec<CheckResult> {
    clip.segments
        .iter()
        .map(|s| check_action(&s.action, &clip.motion.slice(s.frames.clone())))
        .collect()
}

/// Checks that `motion` shows the parts in order, searching for split frames (every
/// 5 frames) at which each part passes its own check.
pub fn check_sequence(parts: &[(Skill, Option<Side>)], motion: &Motion) -> CheckResult {
    let name = parts
        .iter()
        .map(|(k, s)| match s {
            Some(s) => format!("{}({})", k.name(), s.word()),
            None => k.name().to_string(),
        })
        .collect::<Vec<_>>()
        .join(" then ");
    fn search(parts: &[(Skill, Option<Side>)], motion: &Motion, from: usize) -> bool {
        let n = motion.num_frames();
        if parts.len() == 1 {
            return check_skill(parts[0].0, parts[0].1, &motion.slice(from..n)).passed;
        }
        let mut end = from + 10;
        while end + 10 <= n {
            if check_skill(parts[0].0, parts[0].1, &motion.slice(from..end)).passed
                && search(&parts[1..], motion, end)
            {
                return true;
            }
            end += 5;
        }
        false
    }
    let passed = !parts.is_empty() && search(parts, motion, 0);
    result(
        name,
        passed,
        if passed {
            "found a split where every part passes".into()
        } else {
            "no split where every part passes".into()
        },
    )
}
