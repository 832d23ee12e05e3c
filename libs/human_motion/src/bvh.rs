//! BVH import: parses HIERARCHY and MOTION (Euler rotation channels in any order,
//! position channels on any joint), computes joint positions, maps CMU-style joint
//! names (also Mixamo's and similar) onto the 22-joint skeleton, filling what the file
//! lacks (spine and neck joints interpolated along the chain, collars, toes from End
//! Sites), detects the length unit from the skeleton's height, converts y up to the
//! project's z up, and resamples to 20 fps.
//!
//! Parsing is bounded by the file: the `Frames:` count reserves no more rows than the data
//! present can fill, and the hierarchy is read without recursion, at most
//! [`MAX_DEPTH`] joints deep.

use std::path::Path;

use nalgebra::{Rotation3, Vector3};

use crate::coords::humanml3d_to_rep103;
use crate::error::{Error, Result};
use crate::imported::{ImportReport, Imported, JointSource, MotionFormat};
use crate::motion::{Frame, Motion};
use crate::skeleton::{FPS, JOINT_NAMES, NUM_JOINTS, Skeleton, joint};

/// Deepest JOINT nesting accepted (human skeletons with fingers are under 30 deep).
pub const MAX_DEPTH: usize = 256;

/// One channel of a BVH joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Channel {
    /// Translation along an axis (0 = x, 1 = y, 2 = z).
    Position(usize),
    /// Rotation about an axis, degrees.
    Rotation(usize),
}

/// A joint of the BVH hierarchy.
#[derive(Debug, Clone, PartialEq)]
pub struct BvhJoint {
    /// Name as in the file.
    pub name: String,
    /// Parent index (`None` for the root).
    pub parent: Option<usize>,
    /// Offset from the parent, file units.
    pub offset: Vector3<f64>,
    /// Channels, in file order.
    pub channels: Vec<Channel>,
    /// Offset of the joint's End Site, if it has one.
    pub end_site: Option<Vector3<f64>>,
}

/// A parsed BVH file.
#[derive(Debug, Clone, PartialEq)]
pub struct Bvh {
    /// Joints, parents before children, in file order.
    pub joints: Vec<BvhJoint>,
    /// Seconds per frame.
    pub frame_time: f64,
    /// Channel values, one row per frame (degrees for rotations, file units for positions).
    pub frames: Vec<Vec<f64>>,
}

/// How to scale BVH units to metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BvhScale {
    /// Detect the unit from the rest pose's height (head above the feet): metres,
    /// centimetres, millimetres, inches or CMU's 1/0.45 inch, whichever makes the head
    /// 1.0–2.0 m above the feet; when none does, scale the legs to the default skeleton's.
    Auto,
    /// Metres per file unit (0.01 for centimetres, 0.0254 for inches).
    MetresPerUnit(f64),
}

/// Options of [`load_bvh`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BvhOptions {
    /// Unit scaling.
    pub scale: BvhScale,
    /// Resample to this rate (`None` keeps the file's).
    pub target_fps: Option<f32>,
    /// Shift heights so the lowest joint over the motion is at z = 0, as HumanML3D does.
    pub put_on_floor: bool,
}

impl Default for BvhOptions {
    fn default() -> Self {
        Self {
            scale: BvhScale::Auto,
            target_fps: Some(FPS),
            put_on_floor: true,
        }
    }
}

struct Tokens<'a> {
    items: Vec<(usize, &'a str)>,
    at: usize,
    path: &'a Path,
}

impl<'a> Tokens<'a> {
    fn new(text: &'a str, path: &'a Path) -> Self {
        let items = text
            .lines()
            .enumerate()
            .flat_map(|(i, l)| l.split_whitespace().map(move |w| (i + 1, w)))
            .collect();
        Self { items, at: 0, path }
    }
    fn line(&self) -> usize {
        self.items
            .get(self.at.min(self.items.len().saturating_sub(1)))
            .map_or(0, |t| t.0)
    }
    fn remaining(&self) -> usize {
        self.items.len() - self.at
    }
    fn err(&self, reason: impl Into<String>) -> Error {
        Error::Bvh {
            path: self.path.to_path_buf(),
            line: self.line(),
            reason: reason.into(),
        }
    }
    fn next(&mut self) -> Result<&'a str> {
        let t = self
            .items
            .get(self.at)
            .map(|t| t.1)
            .ok_or_else(|| self.err("unexpected end of file"))?;
        self.at += 1;
        Ok(t)
    }
    fn peek(&self) -> Option<&'a str> {
        self.items.get(self.at).map(|t| t.1)
    }
    fn expect(&mut self, want: &str) -> Result<()> {
        let t = self.next()?;
        if t.eq_ignore_ascii_case(want) {
            Ok(())
        } else {
            self.at -= 1;
            Err(self.err(format!("expected {want:?}, found {t:?}")))
        }
    }
    fn number(&mut self) -> Result<f64> {
        let t = self.next()?;
        t.parse().map_err(|_| {
            self.at -= 1;
            self.err(format!("expected a number, found {t:?}"))
        })
    }
    fn vector(&mut self) -> Result<Vector3<f64>> {
        let v = Vector3::new(self.number()?, self.number()?, self.number()?);
        if v.iter().all(|c| c.is_finite()) {
            Ok(v)
        } else {
            Err(self.err("non-finite OFFSET"))
        }
    }
}

impl Bvh {
    /// Reads and parses a BVH file.
    pub fn read(path: &Path) -> Result<Bvh> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Self::parse(&text, path)
    }

    /// Parses BVH text; `path` only names the source in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Bvh> {
        let mut tk = Tokens::new(text, path);
        tk.expect("HIERARCHY")?;
        let joints = parse_hierarchy(&mut tk)?;
        tk.expect("MOTION")?;
        tk.expect("Frames:")?;
        let n = tk.number()?;
        if n < 0.0 || n.fract() != 0.0 {
            return Err(tk.err(format!("bad frame count {n}")));
        }
        tk.expect("Frame")?;
        tk.expect("Time:")?;
        let frame_time = tk.number()?;
        if !(frame_time > 0.0 && frame_time.is_finite()) {
            return Err(tk.err(format!("frame time {frame_time} must be positive")));
        }
        let per_frame: usize = joints.iter().map(|j: &BvhJoint| j.channels.len()).sum();
        if per_frame == 0 {
            return Err(tk.err("the hierarchy has no channels: nothing moves"));
        }
        // The count is the file's claim; reserve only what the data present can fill.
        let n = n as usize;
        let mut frames = Vec::with_capacity(n.min(tk.remaining() / per_frame));
        for f in 0..n {
            let mut row = Vec::with_capacity(per_frame);
            for _ in 0..per_frame {
                if tk.peek().is_none() {
                    return Err(Error::Bvh {
                        path: path.to_path_buf(),
                        line: tk.line(),
                        reason: format!(
                            "truncated: the header announces {n} frames of {per_frame} channels, data ends in frame {}",
                            f + 1
                        ),
                    });
                }
                let v = tk.number()?;
                if !v.is_finite() {
                    return Err(tk.err("non-finite channel value"));
                }
                row.push(v);
            }
            frames.push(row);
        }
        Ok(Bvh {
            joints,
            frame_time,
            frames,
        })
    }

    /// Global positions (file units, file axes) of every BVH joint at frame `f`; with
    /// `rest`, all channels are taken as zero (the rest pose).
    pub fn positions(&self, f: usize, rest: bool) -> Vec<Vector3<f64>> {
        self.poses(f, rest).into_iter().map(|(p, _)| p).collect()
    }

    /// Global position and rotation of every BVH joint at frame `f` (see [`Bvh::positions`]).
    fn poses(&self, f: usize, rest: bool) -> Vec<(Vector3<f64>, Rotation3<f64>)> {
        let mut out: Vec<(Vector3<f64>, Rotation3<f64>)> = Vec::with_capacity(self.joints.len());
        let mut c = 0;
        for j in &self.joints {
            let mut t = j.offset;
            let mut r = Rotation3::identity();
            for ch in &j.channels {
                let v = if rest { 0.0 } else { self.frames[f][c] };
                c += 1;
                match *ch {
                    Channel::Position(a) => t[a] += v,
                    Channel::Rotation(a) => {
                        let axis = [Vector3::x_axis(), Vector3::y_axis(), Vector3::z_axis()][a];
                        // Channels compose in file order: R = R1 · R2 · R3.
                        r *= Rotation3::from_axis_angle(&axis, v.to_radians());
                    }
                }
            }
            out.push(match j.parent {
                None => (t, r),
                Some(p) => {
                    let (pp, pr) = out[p];
                    (pp + pr * t, pr * r)
                }
            });
        }
        out
    }
}

/// Reads `ROOT name { … }` with its descendants, iteratively (a deep file cannot overflow
/// the stack).
fn parse_hierarchy(tk: &mut Tokens<'_>) -> Result<Vec<BvhJoint>> {
    tk.expect("ROOT")?;
    let mut joints = Vec::new();
    // Joints whose closing brace is still to come, innermost last.
    let mut open = vec![joint_header(tk, None, &mut joints)?];
    while let Some(&me) = open.last() {
        let t = tk.next()?;
        if t == "}" {
            open.pop();
        } else if t.eq_ignore_ascii_case("JOINT") {
            if open.len() >= MAX_DEPTH {
                return Err(tk.err(format!("JOINT nesting deeper than {MAX_DEPTH}")));
            }
            open.push(joint_header(tk, Some(me), &mut joints)?);
        } else if t.eq_ignore_ascii_case("End") {
            tk.expect("Site")?;
            tk.expect("{")?;
            tk.expect("OFFSET")?;
            joints[me].end_site = Some(tk.vector()?);
            tk.expect("}")?;
        } else {
            tk.at -= 1;
            return Err(tk.err(format!("expected JOINT, End Site or '}}', found {t:?}")));
        }
    }
    Ok(joints)
}

/// Reads a joint's name, `{`, OFFSET and CHANNELS; returns its index.
fn joint_header(
    tk: &mut Tokens<'_>,
    parent: Option<usize>,
    joints: &mut Vec<BvhJoint>,
) -> Result<usize> {
    let name = tk.next()?.to_string();
    tk.expect("{")?;
    tk.expect("OFFSET")?;
    let offset = tk.vector()?;
    let mut channels = Vec::new();
    if tk
        .peek()
        .is_some_and(|t| t.eq_ignore_ascii_case("CHANNELS"))
    {
        tk.next()?;
        let n = tk.number()?;
        if !(0.0..=6.0).contains(&n) || n.fract() != 0.0 {
            return Err(tk.err(format!("a joint has 0 to 6 channels, found {n}")));
        }
        for _ in 0..n as usize {
            let c = tk.next()?;
            let lower = c.to_ascii_lowercase();
            let axis = match lower.chars().next() {
                Some('x') => 0,
                Some('y') => 1,
                Some('z') => 2,
                _ => return Err(tk.err(format!("unknown channel {c:?}"))),
            };
            channels.push(match &lower[1..] {
                "position" => Channel::Position(axis),
                "rotation" => Channel::Rotation(axis),
                _ => return Err(tk.err(format!("unknown channel {c:?}"))),
            });
        }
    }
    joints.push(BvhJoint {
        name,
        parent,
        offset,
        channels,
        end_site: None,
    });
    Ok(joints.len() - 1)
}

/// Where a skeleton joint's position comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Source {
    /// A BVH joint.
    Joint(usize),
    /// The End Site of a BVH joint.
    EndSite(usize),
    /// A point between two skeleton joints mapped before it (lower chain positions first).
    Between(usize, usize, f64),
}

/// BVH joint names, normalised (lower case, no namespace, no separators), accepted for
/// each skeleton joint, first match wins. `l`/`r` variants are generated. `smpl`: the
/// file names its joints as SMPL does, where `Spine1` is the lowest spine joint,
/// `L_Foot` the toes and `L_Shoulder` the upper arm (in CMU's and Mixamo's naming,
/// `Spine1` is the second, `LeftFoot` the ankle and `LeftShoulder` the collar).
fn candidates(j: usize, smpl: bool) -> Vec<String> {
    let side = |names: &[&str], left: bool| -> Vec<String> {
        let (long, short) = if left { ("left", "l") } else { ("right", "r") };
        names
            .iter()
            .flat_map(|n| {
                [
                    format!("{long}{n}"),
                    format!("{short}{n}"),
                    format!("{n}{short}"),
                    format!("{n}{long}"),
                ]
            })
            .collect()
    };
    let plain = |names: &[&str]| names.iter().map(|s| s.to_string()).collect();
    use joint::*;
    let left = [
        LEFT_HIP,
        LEFT_KNEE,
        LEFT_ANKLE,
        LEFT_FOOT,
        LEFT_COLLAR,
        LEFT_SHOULDER,
        LEFT_ELBOW,
        LEFT_WRIST,
    ]
    .contains(&j);
    if smpl {
        return match j {
            PELVIS => plain(&["pelvis", "hips", "root"]),
            SPINE1 | SPINE2 | SPINE3 | NECK | HEAD => plain(&[JOINT_NAMES[j]]),
            LEFT_FOOT | RIGHT_FOOT => side(&["foot", "toe", "toes"], left),
            LEFT_COLLAR | RIGHT_COLLAR => side(&["collar", "clavicle"], left),
            LEFT_WRIST | RIGHT_WRIST => side(&["wrist", "hand"], left),
            // hip, knee, ankle, shoulder, elbow: the name after the side.
            _ => side(
                &[JOINT_NAMES[j].split('_').nth(1).expect("side_name")],
                left,
            ),
        };
    }
    match j {
        PELVIS => plain(&["hips", "pelvis", "hip", "root"]),
        LEFT_HIP | RIGHT_HIP => side(
            &["upleg", "hip", "thigh", "upperleg", "femur", "hipjoint"],
            j == LEFT_HIP,
        ),
        SPINE1 => plain(&["spine", "spine01", "abdomen", "lowerback", "spinelower"]),
        LEFT_KNEE | RIGHT_KNEE => side(
            &["leg", "knee", "shin", "calf", "lowerleg", "tibia"],
            j == LEFT_KNEE,
        ),
        SPINE2 => plain(&["spine1", "spine02", "chest", "spinemiddle"]),
        LEFT_ANKLE | RIGHT_ANKLE => side(&["foot", "ankle"], j == LEFT_ANKLE),
        SPINE3 => plain(&["spine2", "spine03", "upperchest", "chest2", "spineupper"]),
        LEFT_FOOT | RIGHT_FOOT => side(&["toebase", "toe", "toes", "ball", "toe0"], j == LEFT_FOOT),
        NECK => plain(&["neck", "neck1", "neck01"]),
        LEFT_COLLAR | RIGHT_COLLAR => side(&["shoulder", "collar", "clavicle"], j == LEFT_COLLAR),
        HEAD => plain(&["head"]),
        LEFT_SHOULDER | RIGHT_SHOULDER => side(
            &["arm", "upperarm", "shldr", "humerus", "uparm"],
            j == LEFT_SHOULDER,
        ),
        LEFT_ELBOW | RIGHT_ELBOW => {
            side(&["forearm", "elbow", "lowerarm", "radius"], j == LEFT_ELBOW)
        }
        _ => side(&["hand", "wrist"], j == LEFT_WRIST),
    }
}

fn normalise(name: &str) -> String {
    let base = name.rsplit(':').next().unwrap_or(name);
    base.chars()
        .filter(|c| c.is_ascii_alphanumeric())
        .map(|c| c.to_ascii_lowercase())
        .collect()
}

/// The spine from the pelvis to the head, as the 22-joint skeleton has it.
const SPINE_CHAIN: [usize; 6] = [
    joint::PELVIS,
    joint::SPINE1,
    joint::SPINE2,
    joint::SPINE3,
    joint::NECK,
    joint::HEAD,
];

/// The limbs the refusal names, with their joints.
const LIMBS: [(&str, &[usize]); 6] = [
    ("pelvis", &[joint::PELVIS]),
    ("head", &[joint::HEAD]),
    (
        "left leg",
        &[
            joint::LEFT_HIP,
            joint::LEFT_KNEE,
            joint::LEFT_ANKLE,
            joint::LEFT_FOOT,
        ],
    ),
    (
        "right leg",
        &[
            joint::RIGHT_HIP,
            joint::RIGHT_KNEE,
            joint::RIGHT_ANKLE,
            joint::RIGHT_FOOT,
        ],
    ),
    (
        "left arm",
        &[
            joint::LEFT_COLLAR,
            joint::LEFT_SHOULDER,
            joint::LEFT_ELBOW,
            joint::LEFT_WRIST,
        ],
    ),
    (
        "right arm",
        &[
            joint::RIGHT_COLLAR,
            joint::RIGHT_SHOULDER,
            joint::RIGHT_ELBOW,
            joint::RIGHT_WRIST,
        ],
    ),
];

/// Fills missing interior joints of the spine chain on the segment between the nearest
/// mapped joints below and above, at the default skeleton's proportions along the chain
/// (so Hips–Spine–Head gives spine2, spine3 and neck between Spine and Head).
fn fill_spine(src: &mut [Option<Source>; NUM_JOINTS]) {
    let bones = Skeleton::default().bone_lengths();
    let mut along = [0.0; SPINE_CHAIN.len()];
    for k in 1..SPINE_CHAIN.len() {
        along[k] = along[k - 1] + bones[SPINE_CHAIN[k]];
    }
    let known = SPINE_CHAIN.map(|j| src[j].is_some());
    for k in 1..SPINE_CHAIN.len() - 1 {
        if known[k] {
            continue;
        }
        let below = (0..k).rev().find(|&i| known[i]);
        let above = (k + 1..SPINE_CHAIN.len()).find(|&i| known[i]);
        if let (Some(a), Some(b)) = (below, above) {
            let t = (along[k] - along[a]) / (along[b] - along[a]);
            src[SPINE_CHAIN[k]] = Some(Source::Between(SPINE_CHAIN[a], SPINE_CHAIN[b], t));
        }
    }
}

/// Maps the BVH joints onto the 22 skeleton joints (a joint whose offset is zero, a
/// mere re-orientation node like CMU's `LowerBack` or `Neck`, is never used), filling
/// what is missing where the skeleton allows; refuses, naming the limbs, what it cannot.
fn map_joints(bvh: &Bvh, path: &Path) -> Result<[Source; NUM_JOINTS]> {
    let names: Vec<String> = bvh.joints.iter().map(|j| normalise(&j.name)).collect();
    let smpl = names
        .iter()
        .any(|n| ["spine3", "lankle", "leftankle", "anklel", "ankleleft"].contains(&n.as_str()));
    let usable = |i: usize| bvh.joints[i].parent.is_none() || bvh.joints[i].offset.norm() > 1e-9;
    let mut src: [Option<Source>; NUM_JOINTS] = [None; NUM_JOINTS];
    for (j, s) in src.iter_mut().enumerate() {
        for c in candidates(j, smpl) {
            if let Some(i) = names
                .iter()
                .enumerate()
                .position(|(i, n)| *n == c && usable(i))
            {
                *s = Some(Source::Joint(i));
                break;
            }
        }
    }
    use joint::*;
    // Fallbacks for joints many BVH skeletons lack. The root is the pelvis whatever its
    // name.
    src[PELVIS].get_or_insert(Source::Joint(0));
    for (end, parent) in [
        (LEFT_FOOT, LEFT_ANKLE),
        (RIGHT_FOOT, RIGHT_ANKLE),
        (HEAD, NECK),
    ] {
        if src[end].is_none()
            && let Some(Source::Joint(a)) = src[parent]
            && bvh.joints[a].end_site.is_some()
        {
            src[end] = Some(Source::EndSite(a));
        }
    }
    fill_spine(&mut src);
    for (collar, shoulder) in [(LEFT_COLLAR, LEFT_SHOULDER), (RIGHT_COLLAR, RIGHT_SHOULDER)] {
        if src[collar].is_none() && src[SPINE3].is_some() && src[shoulder].is_some() {
            src[collar] = Some(Source::Between(SPINE3, shoulder, 0.45));
        }
    }
    let missing: Vec<usize> = (0..NUM_JOINTS).filter(|&j| src[j].is_none()).collect();
    if !missing.is_empty() {
        // Blame the limbs that lack their own joints: a collar or spine joint that could
        // not be filled is missing for want of the head (or shoulder) it leans on.
        let own = |j: &usize| {
            !SPINE_CHAIN[1..5].contains(j)
                && ![(LEFT_COLLAR, LEFT_SHOULDER), (RIGHT_COLLAR, RIGHT_SHOULDER)]
                    .iter()
                    .any(|&(c, s)| c == *j && src[s].is_some())
        };
        return Err(Error::UnknownBvhJoints {
            path: path.to_path_buf(),
            limbs: LIMBS
                .iter()
                .filter(|(_, js)| js.iter().any(|j| own(j) && missing.contains(j)))
                .map(|(l, _)| l.to_string())
                .collect(),
            missing: missing
                .iter()
                .map(|&j| JOINT_NAMES[j].to_string())
                .collect(),
            found: bvh.joints.iter().map(|j| j.name.clone()).collect(),
        });
    }
    Ok(src.map(|s| s.expect("checked above")))
}

/// The mapped and the filled joints, in words.
fn describe(bvh: &Bvh, src: &[Source; NUM_JOINTS]) -> (Vec<JointSource>, Vec<JointSource>) {
    let (mut mapped, mut filled) = (Vec::new(), Vec::new());
    for (j, s) in src.iter().enumerate() {
        let (list, from) = match *s {
            Source::Joint(i) => (&mut mapped, format!("BVH joint '{}'", bvh.joints[i].name)),
            Source::EndSite(i) => (
                &mut filled,
                format!("End Site of BVH joint '{}'", bvh.joints[i].name),
            ),
            Source::Between(a, b, t) => (
                &mut filled,
                format!(
                    "interpolated between {} and {} at {t:.2}",
                    JOINT_NAMES[a], JOINT_NAMES[b]
                ),
            ),
        };
        list.push(JointSource {
            joint: JOINT_NAMES[j].to_string(),
            from,
        });
    }
    (mapped, filled)
}

fn resolve(
    bvh: &Bvh,
    src: &[Source; NUM_JOINTS],
    f: usize,
    rest: bool,
) -> [Vector3<f64>; NUM_JOINTS] {
    let poses = bvh.poses(f, rest);
    let mut out = [Vector3::zeros(); NUM_JOINTS];
    // Betweens refer to other skeleton joints: fill direct sources first, then the
    // Betweens in joint order (spine before collars, which lean on spine3).
    for pass in 0..2 {
        for j in 0..NUM_JOINTS {
            match (pass, src[j]) {
                (0, Source::Joint(i)) => out[j] = poses[i].0,
                (0, Source::EndSite(i)) => {
                    let (p, r) = poses[i];
                    out[j] = p + r * bvh.joints[i].end_site.expect("end site checked");
                }
                (1, Source::Between(a, b, t)) => out[j] = out[a] + (out[b] - out[a]) * t,
                _ => {}
            }
        }
    }
    out
}

/// Length units tried by [`BvhScale::Auto`], metres per unit.
const UNITS: [(&str, f64); 5] = [
    ("metres", 1.0),
    ("centimetres", 0.01),
    ("millimetres", 0.001),
    ("inches", 0.0254),
    ("CMU units (1/0.45 inch)", 0.0254 / 0.45),
];

/// Height of the head joint above the feet for people 1.15–2.25 m tall (the default
/// skeleton's is 1.52 m); the units above give disjoint ranges of file values.
const HEAD_HEIGHT_M: std::ops::RangeInclusive<f64> = 1.0..=2.0;

/// Metres per file unit and the unit in words.
fn units(
    bvh: &Bvh,
    src: &[Source; NUM_JOINTS],
    scale: BvhScale,
    path: &Path,
) -> Result<(f64, String)> {
    if let BvhScale::MetresPerUnit(s) = scale {
        return Ok((s, format!("{s} m per unit (given)")));
    }
    let rest = resolve(bvh, src, 0, true);
    // BVH is y up: the head's height above the lowest foot joint.
    let feet = [
        joint::LEFT_ANKLE,
        joint::RIGHT_ANKLE,
        joint::LEFT_FOOT,
        joint::RIGHT_FOOT,
    ]
    .map(|j| rest[j].y)
    .into_iter()
    .fold(f64::INFINITY, f64::min);
    let height = rest[joint::HEAD].y - feet;
    if let Some((name, s)) = UNITS
        .iter()
        .find(|(_, s)| HEAD_HEIGHT_M.contains(&(height * s)))
    {
        return Ok((
            *s,
            format!("{name} (detected: the rest pose's head is {height:.3} units above the feet)"),
        ));
    }
    let leg = (rest[joint::LEFT_KNEE] - rest[joint::LEFT_HIP]).norm()
        + (rest[joint::LEFT_ANKLE] - rest[joint::LEFT_KNEE]).norm();
    if leg < 1e-9 {
        return Err(Error::Bvh {
            path: path.to_path_buf(),
            line: 0,
            reason: "rest-pose leg has zero length; cannot scale automatically".into(),
        });
    }
    let s = Skeleton::default().leg_length() / leg;
    Ok((
        s,
        format!(
            "not recognised (the rest pose's head is {height:.3} units above the feet): scaled so the legs are {:.2} m",
            Skeleton::default().leg_length()
        ),
    ))
}

/// Converts a parsed BVH to a [`Motion`] on the 22-joint skeleton, with the report of
/// what was mapped, filled and detected.
pub fn bvh_to_motion(bvh: &Bvh, path: &Path, opts: &BvhOptions) -> Result<Imported> {
    if bvh.frames.is_empty() {
        return Err(Error::Bvh {
            path: path.to_path_buf(),
            line: 0,
            reason: "no frames".into(),
        });
    }
    let src = map_joints(bvh, path)?;
    let (scale, unit) = units(bvh, &src, opts.scale, path)?;
    let frames: Vec<Frame> = (0..bvh.frames.len())
        .map(|f| {
            resolve(bvh, &src, f, false).map(|p| {
                let q = p * scale;
                humanml3d_to_rep103([q.x as f32, q.y as f32, q.z as f32])
            })
        })
        .collect();
    let mut motion = Motion::new((1.0 / bvh.frame_time) as f32, frames)?;
    if opts.put_on_floor {
        let floor = motion
            .frames
            .iter()
            .flatten()
            .map(|p| p[2])
            .fold(f32::INFINITY, f32::min);
        for p in motion.frames.iter_mut().flatten() {
            p[2] -= floor;
        }
    }
    let source_fps = motion.fps;
    if let Some(fps) = opts.target_fps {
        motion = motion.resampled(fps);
    }
    let (mapped, filled) = describe(bvh, &src);
    let report = ImportReport {
        path: path.display().to_string(),
        format: MotionFormat::Bvh,
        source_frames: bvh.frames.len(),
        source_fps,
        frames: motion.num_frames(),
        fps: motion.fps,
        units: unit,
        metres_per_unit: scale,
        mapped,
        filled,
    };
    Ok(Imported { motion, report })
}

/// Reads a BVH file onto the 22-joint skeleton.
pub fn load_bvh(path: &Path, opts: &BvhOptions) -> Result<Imported> {
    let bvh = Bvh::read(path)?;
    bvh_to_motion(&bvh, path, opts)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A CMU-style skeleton, 80 units of leg, channel values given per joint name.
    fn cmu_bvh(frames: &[&[(&str, [f64; 3])]]) -> String {
        let mut s = String::from("HIERARCHY\n");
        let mut order: Vec<&str> = Vec::new();
        // Written out flat for clarity: (name, offset, number of closing braces after).
        let joints: &[(&str, [f64; 3], usize, bool)] = &[
            ("LeftUpLeg", [10.0, 0.0, 0.0], 0, false),
            ("LeftLeg", [0.0, -40.0, 0.0], 0, false),
            ("LeftFoot", [0.0, -40.0, 0.0], 0, false),
            ("LeftToeBase", [0.0, -5.0, 12.0], 4, true),
            ("RightUpLeg", [-10.0, 0.0, 0.0], 0, false),
            ("RightLeg", [0.0, -40.0, 0.0], 0, false),
            ("RightFoot", [0.0, -40.0, 0.0], 0, false),
            ("RightToeBase", [0.0, -5.0, 12.0], 4, true),
            ("Spine", [0.0, 10.0, 0.0], 0, false),
            ("Spine1", [0.0, 12.0, 0.0], 0, false),
            ("Neck", [0.0, 0.0, 0.0], 0, false),
            ("Neck1", [0.0, 20.0, 0.0], 0, false),
            ("Head", [0.0, 8.0, 0.0], 3, true),
            ("LeftShoulder", [0.0, 0.0, 0.0], 0, false),
            ("LeftArm", [15.0, 5.0, 0.0], 0, false),
            ("LeftForeArm", [25.0, 0.0, 0.0], 0, false),
            ("LeftHand", [24.0, 0.0, 0.0], 4, true),
            ("RightShoulder", [0.0, 0.0, 0.0], 0, false),
            ("RightArm", [-15.0, 5.0, 0.0], 0, false),
            ("RightForeArm", [-25.0, 0.0, 0.0], 0, false),
            ("RightHand", [-24.0, 0.0, 0.0], 6, true),
        ];
        s.push_str("ROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n");
        order.push("Hips");
        for (name, off, close, end) in joints {
            s.push_str(&format!(
                "JOINT {name}\n{{\nOFFSET {} {} {}\nCHANNELS 3 Zrotation Xrotation Yrotation\n",
                off[0], off[1], off[2]
            ));
            order.push(name);
            if *end {
                s.push_str("End Site\n{\nOFFSET 0 0 3\n}\n");
            }
            for _ in 0..*close {
                s.push_str("}\n");
            }
        }
        s.push_str("}\n");
        s.push_str(&format!(
            "MOTION\nFrames: {}\nFrame Time: 0.05\n",
            frames.len()
        ));
        for f in frames {
            let mut row = Vec::new();
            for name in &order {
                let v = f
                    .iter()
                    .find(|(n, _)| n == name)
                    .map(|x| x.1)
                    .unwrap_or([0.0; 3]);
                if *name == "Hips" {
                    let p = f
                        .iter()
                        .find(|(n, _)| *n == "pos")
                        .map(|x| x.1)
                        .unwrap_or([0.0, 90.0, 0.0]);
                    row.extend(p);
                }
                row.extend(v);
            }
            s.push_str(
                &row.iter()
                    .map(|v| v.to_string())
                    .collect::<Vec<_>>()
                    .join(" "),
            );
            s.push('\n');
        }
        s
    }

    fn import(text: &str) -> Result<Imported> {
        let p = Path::new("test.bvh");
        let opts = BvhOptions {
            put_on_floor: false,
            ..Default::default()
        };
        bvh_to_motion(&Bvh::parse(text, p)?, p, &opts)
    }

    fn load(text: &str) -> Result<Motion> {
        import(text).map(|i| i.motion)
    }

    #[test]
    fn rest_pose_maps_scales_and_turns_z_up() {
        let m = load(&cmu_bvh(&[&[]])).unwrap();
        let s = 0.01; // centimetres, detected
        let ankle = m.joint(0, joint::LEFT_ANKLE);
        let pelvis = m.joint(0, joint::PELVIS);
        assert!((pelvis.z - 90.0 * s).abs() < 1e-5);
        // Left (+x in y-up) becomes +y; down stays down.
        assert!((ankle - pelvis - Vector3::new(0.0, 10.0 * s, -80.0 * s)).norm() < 1e-5);
        // CMU's zero-length Neck is skipped for Neck1; spine3 and collars interpolated.
        assert!((m.joint(0, joint::NECK).z - (90.0 + 42.0) * s).abs() < 1e-5);
        let sp3 = m.joint(0, joint::SPINE3).z;
        assert!(sp3 > (90.0 + 22.0) * s && sp3 < (90.0 + 42.0) * s);
        // Toes come from LeftToeBase, forward is +x.
        assert!(m.joint(0, joint::LEFT_FOOT).x > 0.05);
    }

    #[test]
    fn euler_channels_compose_in_file_order() {
        // Knee bent 90° about x: the shank points backward (-z in y-up, -x here).
        let m = load(&cmu_bvh(&[&[("LeftLeg", [0.0, 90.0, 0.0])]])).unwrap();
        let s = 0.01; // centimetres, detected
        let d = m.joint(0, joint::LEFT_ANKLE) - m.joint(0, joint::LEFT_KNEE);
        assert!((d - Vector3::new(-40.0 * s, 0.0, 0.0)).norm() < 1e-5, "{d}");
        // Zrotation 90 then Xrotation 90 (file order Z X Y): R = Rz·Rx sends the thigh
        // (0,-40,0) to (0,0,-40), behind; the other order would send it sideways.
        let m = load(&cmu_bvh(&[&[("LeftUpLeg", [90.0, 90.0, 0.0])]])).unwrap();
        let d = m.joint(0, joint::LEFT_KNEE) - m.joint(0, joint::LEFT_HIP);
        assert!((d - Vector3::new(-40.0 * s, 0.0, 0.0)).norm() < 1e-5, "{d}");
    }

    #[test]
    fn root_motion_and_resampling() {
        let frames: Vec<Vec<(&str, [f64; 3])>> = (0..41).map(|_| vec![]).collect();
        let mut text = cmu_bvh(&frames.iter().map(|f| f.as_slice()).collect::<Vec<_>>());
        text = text.replace("Frame Time: 0.05", "Frame Time: 0.025");
        let m = load(&text).unwrap();
        assert_eq!(m.num_frames(), 21);
        assert_eq!(m.fps, 20.0);
    }

    #[test]
    fn clear_errors_for_unknown_joints_and_truncation() {
        let text = cmu_bvh(&[&[], &[]]);
        let renamed = text
            .replace("LeftForeArm", "Bone7")
            .replace("RightHand", "Bone9");
        match load(&renamed) {
            Err(Error::UnknownBvhJoints {
                missing,
                found,
                limbs,
                ..
            }) => {
                assert_eq!(limbs, ["left arm", "right arm"]);
                assert_eq!(
                    missing,
                    vec!["left_elbow".to_string(), "right_wrist".to_string()]
                );
                assert!(found.contains(&"Bone7".to_string()));
            }
            other => panic!("{other:?}"),
        }
        let truncated = text.trim_end().rsplit_once('\n').unwrap().0.to_string();
        let e = load(&truncated).unwrap_err();
        assert!(
            e.to_string().contains("truncated") && e.to_string().contains("test.bvh"),
            "{e}"
        );
        let e = load(&text.replace("OFFSET 10 0 0", "OFFSET 10 zero 0")).unwrap_err();
        assert!(matches!(e, Error::Bvh { line, .. } if line > 0), "{e}");
    }

    /// A BVH skeleton style: (BVH name, parent's BVH name, the 22-joint joint it stands
    /// for — `None` for a zero-offset node at its parent —, the joint its End Site is at).
    type Style = &'static [(&'static str, &'static str, Option<usize>, Option<usize>)];

    use joint::*;

    const SMPL_LIKE: Style = &[
        ("Pelvis", "", Some(PELVIS), None),
        ("L_Hip", "Pelvis", Some(LEFT_HIP), None),
        ("L_Knee", "L_Hip", Some(LEFT_KNEE), None),
        ("L_Ankle", "L_Knee", Some(LEFT_ANKLE), None),
        ("L_Foot", "L_Ankle", Some(LEFT_FOOT), None),
        ("R_Hip", "Pelvis", Some(RIGHT_HIP), None),
        ("R_Knee", "R_Hip", Some(RIGHT_KNEE), None),
        ("R_Ankle", "R_Knee", Some(RIGHT_ANKLE), None),
        ("R_Foot", "R_Ankle", Some(RIGHT_FOOT), None),
        ("Spine1", "Pelvis", Some(SPINE1), None),
        ("Spine2", "Spine1", Some(SPINE2), None),
        ("Spine3", "Spine2", Some(SPINE3), None),
        ("Neck", "Spine3", Some(NECK), None),
        ("Head", "Neck", Some(HEAD), None),
        ("L_Collar", "Spine3", Some(LEFT_COLLAR), None),
        ("L_Shoulder", "L_Collar", Some(LEFT_SHOULDER), None),
        ("L_Elbow", "L_Shoulder", Some(LEFT_ELBOW), None),
        ("L_Wrist", "L_Elbow", Some(LEFT_WRIST), None),
        ("R_Collar", "Spine3", Some(RIGHT_COLLAR), None),
        ("R_Shoulder", "R_Collar", Some(RIGHT_SHOULDER), None),
        ("R_Elbow", "R_Shoulder", Some(RIGHT_ELBOW), None),
        ("R_Wrist", "R_Elbow", Some(RIGHT_WRIST), None),
    ];

    /// CMU (cgspeed conversion): zero-offset LHipJoint, LowerBack, Neck and LeftShoulder
    /// nodes, two spine joints, Neck1.
    const CMU_LIKE: Style = &[
        ("Hips", "", Some(PELVIS), None),
        ("LHipJoint", "Hips", None, None),
        ("LeftUpLeg", "LHipJoint", Some(LEFT_HIP), None),
        ("LeftLeg", "LeftUpLeg", Some(LEFT_KNEE), None),
        ("LeftFoot", "LeftLeg", Some(LEFT_ANKLE), None),
        ("LeftToeBase", "LeftFoot", Some(LEFT_FOOT), None),
        ("RHipJoint", "Hips", None, None),
        ("RightUpLeg", "RHipJoint", Some(RIGHT_HIP), None),
        ("RightLeg", "RightUpLeg", Some(RIGHT_KNEE), None),
        ("RightFoot", "RightLeg", Some(RIGHT_ANKLE), None),
        ("RightToeBase", "RightFoot", Some(RIGHT_FOOT), None),
        ("LowerBack", "Hips", None, None),
        ("Spine", "LowerBack", Some(SPINE1), None),
        ("Spine1", "Spine", Some(SPINE2), None),
        ("Neck", "Spine1", None, None),
        ("Neck1", "Neck", Some(NECK), None),
        ("Head", "Neck1", Some(HEAD), None),
        ("LeftShoulder", "Spine1", None, None),
        ("LeftArm", "LeftShoulder", Some(LEFT_SHOULDER), None),
        ("LeftForeArm", "LeftArm", Some(LEFT_ELBOW), None),
        ("LeftHand", "LeftForeArm", Some(LEFT_WRIST), None),
        ("RightShoulder", "Spine1", None, None),
        ("RightArm", "RightShoulder", Some(RIGHT_SHOULDER), None),
        ("RightForeArm", "RightArm", Some(RIGHT_ELBOW), None),
        ("RightHand", "RightForeArm", Some(RIGHT_WRIST), None),
    ];

    const MIXAMO_LIKE: Style = &[
        ("mixamorig:Hips", "", Some(PELVIS), None),
        (
            "mixamorig:LeftUpLeg",
            "mixamorig:Hips",
            Some(LEFT_HIP),
            None,
        ),
        (
            "mixamorig:LeftLeg",
            "mixamorig:LeftUpLeg",
            Some(LEFT_KNEE),
            None,
        ),
        (
            "mixamorig:LeftFoot",
            "mixamorig:LeftLeg",
            Some(LEFT_ANKLE),
            None,
        ),
        (
            "mixamorig:LeftToeBase",
            "mixamorig:LeftFoot",
            Some(LEFT_FOOT),
            None,
        ),
        (
            "mixamorig:RightUpLeg",
            "mixamorig:Hips",
            Some(RIGHT_HIP),
            None,
        ),
        (
            "mixamorig:RightLeg",
            "mixamorig:RightUpLeg",
            Some(RIGHT_KNEE),
            None,
        ),
        (
            "mixamorig:RightFoot",
            "mixamorig:RightLeg",
            Some(RIGHT_ANKLE),
            None,
        ),
        (
            "mixamorig:RightToeBase",
            "mixamorig:RightFoot",
            Some(RIGHT_FOOT),
            None,
        ),
        ("mixamorig:Spine", "mixamorig:Hips", Some(SPINE1), None),
        ("mixamorig:Spine1", "mixamorig:Spine", Some(SPINE2), None),
        ("mixamorig:Spine2", "mixamorig:Spine1", Some(SPINE3), None),
        ("mixamorig:Neck", "mixamorig:Spine2", Some(NECK), None),
        ("mixamorig:Head", "mixamorig:Neck", Some(HEAD), None),
        (
            "mixamorig:LeftShoulder",
            "mixamorig:Spine2",
            Some(LEFT_COLLAR),
            None,
        ),
        (
            "mixamorig:LeftArm",
            "mixamorig:LeftShoulder",
            Some(LEFT_SHOULDER),
            None,
        ),
        (
            "mixamorig:LeftForeArm",
            "mixamorig:LeftArm",
            Some(LEFT_ELBOW),
            None,
        ),
        (
            "mixamorig:LeftHand",
            "mixamorig:LeftForeArm",
            Some(LEFT_WRIST),
            None,
        ),
        (
            "mixamorig:RightShoulder",
            "mixamorig:Spine2",
            Some(RIGHT_COLLAR),
            None,
        ),
        (
            "mixamorig:RightArm",
            "mixamorig:RightShoulder",
            Some(RIGHT_SHOULDER),
            None,
        ),
        (
            "mixamorig:RightForeArm",
            "mixamorig:RightArm",
            Some(RIGHT_ELBOW),
            None,
        ),
        (
            "mixamorig:RightHand",
            "mixamorig:RightForeArm",
            Some(RIGHT_WRIST),
            None,
        ),
    ];

    /// Hips–Spine–Head: one spine joint, no neck, no collars, toes only as End Sites.
    const MINIMAL: Style = &[
        ("Hips", "", Some(PELVIS), None),
        ("LeftUpLeg", "Hips", Some(LEFT_HIP), None),
        ("LeftLeg", "LeftUpLeg", Some(LEFT_KNEE), None),
        ("LeftFoot", "LeftLeg", Some(LEFT_ANKLE), Some(LEFT_FOOT)),
        ("RightUpLeg", "Hips", Some(RIGHT_HIP), None),
        ("RightLeg", "RightUpLeg", Some(RIGHT_KNEE), None),
        ("RightFoot", "RightLeg", Some(RIGHT_ANKLE), Some(RIGHT_FOOT)),
        ("Spine", "Hips", Some(SPINE1), None),
        ("Head", "Spine", Some(HEAD), None),
        ("LeftArm", "Spine", Some(LEFT_SHOULDER), None),
        ("LeftForeArm", "LeftArm", Some(LEFT_ELBOW), None),
        ("LeftHand", "LeftForeArm", Some(LEFT_WRIST), None),
        ("RightArm", "Spine", Some(RIGHT_SHOULDER), None),
        ("RightForeArm", "RightArm", Some(RIGHT_ELBOW), None),
        ("RightHand", "RightForeArm", Some(RIGHT_WRIST), None),
    ];

    /// The default skeleton standing (pelvis at 0.94 m), z up.
    fn rest() -> [Vector3<f64>; NUM_JOINTS] {
        Skeleton::default().rest_pose(Vector3::new(0.0, 0.0, 0.94))
    }

    fn y_up(v: Vector3<f64>, metres_per_unit: f64) -> [f64; 3] {
        crate::coords::rep103_to_humanml3d([v.x, v.y, v.z]).map(|c| c / metres_per_unit)
    }

    /// A BVH file of `style` in the default skeleton's proportions, in units of
    /// `metres_per_unit`, walking forward 5 cm a frame for `frames` frames at 100 fps.
    fn style_bvh(style: Style, metres_per_unit: f64, frames: usize) -> String {
        let r = rest();
        let pos = |name: &str| -> Vector3<f64> {
            let mut n = name;
            loop {
                let e = style.iter().find(|e| e.0 == n).expect("known joint");
                match e.2 {
                    Some(j) => return r[j],
                    None => n = e.1,
                }
            }
        };
        fn write(
            s: &mut String,
            style: Style,
            k: usize,
            pos: &dyn Fn(&str) -> Vector3<f64>,
            u: f64,
        ) {
            let (name, parent, _, end) = style[k];
            let off = if parent.is_empty() {
                [0.0; 3]
            } else {
                y_up(pos(name) - pos(parent), u)
            };
            let (kw, ch) = if parent.is_empty() {
                (
                    "ROOT",
                    "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation",
                )
            } else {
                ("JOINT", "CHANNELS 3 Zrotation Xrotation Yrotation")
            };
            s.push_str(&format!(
                "{kw} {name}\n{{\nOFFSET {} {} {}\n{ch}\n",
                off[0], off[1], off[2]
            ));
            if let Some(e) = end {
                let o = y_up(rest()[e] - pos(name), u);
                s.push_str(&format!(
                    "End Site\n{{\nOFFSET {} {} {}\n}}\n",
                    o[0], o[1], o[2]
                ));
            }
            for c in (0..style.len()).filter(|&c| style[c].1 == name) {
                write(s, style, c, pos, u);
            }
            s.push_str("}\n");
        }
        let mut s = String::from("HIERARCHY\n");
        write(&mut s, style, 0, &pos, metres_per_unit);
        s.push_str(&format!("MOTION\nFrames: {frames}\nFrame Time: 0.01\n"));
        for f in 0..frames {
            let root = y_up(
                r[PELVIS] + Vector3::new(0.05 * f as f64, 0.0, 0.0),
                metres_per_unit,
            );
            let mut row: Vec<String> = root.iter().map(|v| v.to_string()).collect();
            row.extend(std::iter::repeat_n("0".to_string(), 3 * style.len()));
            s.push_str(&row.join(" "));
            s.push('\n');
        }
        s
    }

    fn filled(i: &Imported) -> Vec<&str> {
        i.report.filled.iter().map(|s| s.joint.as_str()).collect()
    }

    /// Imports `style` and checks that the joints it maps sit where the default skeleton
    /// has them; returns the import.
    fn import_style(style: Style, metres_per_unit: f64, unit: &str) -> Imported {
        let i = import(&style_bvh(style, metres_per_unit, 21)).unwrap();
        assert!(i.report.units.starts_with(unit), "{}", i.report.units);
        assert!((i.report.metres_per_unit - metres_per_unit).abs() < 1e-12);
        // 21 frames at 100 fps → 5 frames at 20.
        assert_eq!((i.report.source_frames, i.report.frames), (21, 5));
        let r = rest();
        for s in &i.report.mapped {
            let j = crate::skeleton::joint_index(&s.joint).unwrap();
            let d = (i.motion.joint(0, j) - r[j]).norm();
            assert!(d < 1e-5, "{}: {d} m off ({})", s.joint, s.from);
        }
        // 4 source frames (0.04 s) per output frame at 5 cm each.
        let dx = i.motion.joint(1, PELVIS).x - i.motion.joint(0, PELVIS).x;
        assert!((dx - 0.25).abs() < 1e-5, "{dx}");
        assert_eq!(i.report.mapped.len() + i.report.filled.len(), NUM_JOINTS);
        i
    }

    #[test]
    fn smpl_like_skeletons_map_one_to_one_in_metres() {
        let i = import_style(SMPL_LIKE, 1.0, "metres");
        assert!(filled(&i).is_empty(), "{:?}", i.report.filled);
        // SMPL names: Spine1 is the lowest spine joint, L_Foot the toes.
        let by = |j: &str| &i.report.mapped.iter().find(|s| s.joint == j).unwrap().from;
        assert_eq!(by("spine1"), "BVH joint 'Spine1'");
        assert_eq!(by("left_foot"), "BVH joint 'L_Foot'");
        assert_eq!(by("left_shoulder"), "BVH joint 'L_Shoulder'");
    }

    #[test]
    fn cmu_like_skeletons_skip_zero_offset_nodes_and_fill_spine3_and_collars() {
        let i = import_style(CMU_LIKE, 0.0254 / 0.45, "CMU units");
        assert_eq!(filled(&i), ["spine3", "left_collar", "right_collar"]);
        let by = |j: &str| &i.report.mapped.iter().find(|s| s.joint == j).unwrap().from;
        assert_eq!(by("left_hip"), "BVH joint 'LeftUpLeg'");
        assert_eq!(by("neck"), "BVH joint 'Neck1'");
        assert_eq!(by("spine2"), "BVH joint 'Spine1'");
    }

    #[test]
    fn mixamo_like_skeletons_map_every_joint_in_centimetres() {
        let i = import_style(MIXAMO_LIKE, 0.01, "centimetres");
        assert!(filled(&i).is_empty(), "{:?}", i.report.filled);
        let by = |j: &str| &i.report.mapped.iter().find(|s| s.joint == j).unwrap().from;
        assert_eq!(by("left_collar"), "BVH joint 'mixamorig:LeftShoulder'");
        assert_eq!(by("left_elbow"), "BVH joint 'mixamorig:LeftForeArm'");
    }

    #[test]
    fn a_hips_spine_head_skeleton_is_filled_along_the_chain_in_inches() {
        let i = import_style(MINIMAL, 0.0254, "inches");
        assert_eq!(
            filled(&i),
            [
                "spine2",
                "spine3",
                "left_foot",
                "right_foot",
                "neck",
                "left_collar",
                "right_collar"
            ]
        );
        let r = rest();
        // Toes from the End Sites: exactly where the skeleton has them.
        for j in [LEFT_FOOT, RIGHT_FOOT] {
            assert!((i.motion.joint(0, j) - r[j]).norm() < 1e-5);
        }
        // Spine2, spine3 and neck lie on Spine → Head, in the chain's order and at its
        // proportions (the default spine's lengths 0.137, 0.055, 0.211 of 0.506 to the head).
        let (a, b) = (i.motion.joint(0, SPINE1), i.motion.joint(0, HEAD));
        let mut last = 0.0;
        for j in [SPINE2, SPINE3, NECK] {
            let p = i.motion.joint(0, j);
            let t = (p - a).dot(&(b - a)) / (b - a).norm_squared();
            assert!(((a + (b - a) * t) - p).norm() < 1e-6, "off the segment");
            assert!(t > last && t < 1.0, "{t}");
            last = t;
        }
        let bones = Skeleton::default().bone_lengths();
        let t_neck = (bones[SPINE2] + bones[SPINE3] + bones[NECK])
            / (bones[SPINE2] + bones[SPINE3] + bones[NECK] + bones[HEAD]);
        assert!((last - t_neck).abs() < 1e-6);
        let summary = i.report.summary();
        assert!(
            summary.contains("neck (interpolated between spine1 and head"),
            "{summary}"
        );
    }

    #[test]
    fn skeletons_missing_a_limb_are_refused_naming_it() {
        let no_left_arm: Vec<_> = MINIMAL
            .iter()
            .copied()
            .filter(|e| {
                !e.0.starts_with("LeftArm")
                    && !e.0.starts_with("LeftForeArm")
                    && !e.0.starts_with("LeftHand")
            })
            .collect();
        let style: Style = Box::leak(no_left_arm.into_boxed_slice());
        let e = import(&style_bvh(style, 0.01, 2)).unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("no left arm"), "{msg}");
        assert!(!msg.contains("right arm"), "{msg}");
        assert!(
            msg.contains("left_shoulder") && msg.contains("Hips"),
            "{msg}"
        );
        // No head and no legs: both named.
        let torso: Vec<_> = MINIMAL
            .iter()
            .copied()
            .filter(|e| !e.0.contains("Leg") && !e.0.contains("Foot") && e.0 != "Head")
            .collect();
        let style: Style = Box::leak(torso.into_boxed_slice());
        match import(&style_bvh(style, 0.01, 2)) {
            Err(Error::UnknownBvhJoints { limbs, .. }) => {
                assert_eq!(limbs, ["head", "left leg", "right leg"]);
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn unknown_units_fall_back_to_the_default_leg_length() {
        // Decimetres are not a unit BVH files use: 15 units of head height fits none.
        let i = import(&style_bvh(MIXAMO_LIKE, 0.1, 2)).unwrap();
        assert!(
            i.report.units.starts_with("not recognised"),
            "{}",
            i.report.units
        );
        let leg = (i.motion.joint(0, LEFT_KNEE) - i.motion.joint(0, LEFT_HIP)).norm()
            + (i.motion.joint(0, LEFT_ANKLE) - i.motion.joint(0, LEFT_KNEE)).norm();
        assert!(
            (leg - Skeleton::default().leg_length()).abs() < 1e-5,
            "{leg}"
        );
    }

    #[test]
    fn parsing_is_bounded_by_the_file() {
        let p = Path::new("big.bvh");
        // A frame count far beyond the data reserves nothing for it: a truncation error.
        let text = style_bvh(MINIMAL, 0.01, 1).replace("Frames: 1", "Frames: 1000000000000000");
        let e = Bvh::parse(&text, p).unwrap_err();
        assert!(e.to_string().contains("truncated"), "{e}");
        // Deep nesting: an error, not a stack overflow (100,000 levels).
        let depth = 100_000;
        let mut deep = String::from("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n");
        for _ in 0..depth {
            deep.push_str("JOINT b\n{\nOFFSET 0 1 0\n");
        }
        deep.push_str(&"}\n".repeat(depth + 1));
        deep.push_str("MOTION\nFrames: 1\nFrame Time: 0.1\n0\n");
        let e = Bvh::parse(&deep, p).unwrap_err();
        assert!(e.to_string().contains("deeper than 256"), "{e}");
        // At the limit it parses.
        let mut ok = String::from("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n");
        for _ in 1..MAX_DEPTH {
            ok.push_str("JOINT b\n{\nOFFSET 0 1 0\n");
        }
        ok.push_str(&"}\n".repeat(MAX_DEPTH));
        ok.push_str("MOTION\nFrames: 2\nFrame Time: 0.1\n0\n5\n");
        let b = Bvh::parse(&ok, p).unwrap();
        assert_eq!((b.joints.len(), b.frames.len()), (MAX_DEPTH, 2));
        // A hierarchy without channels cannot carry any frames.
        let none =
            "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\n}\nMOTION\nFrames: 99999999999\nFrame Time: 0.1\n";
        let e = Bvh::parse(none, p).unwrap_err();
        assert!(e.to_string().contains("no channels"), "{e}");
    }
}
