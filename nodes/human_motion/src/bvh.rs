//! BVH import: parses HIERARCHY and MOTION (Euler rotation channels in any order,
//! position channels on any joint), computes joint positions, maps CMU-style joint
//! names (also Mixamo's and similar) onto the 22-joint skeleton, scales to metres,
//! converts y up to the project's z up, and resamples to 20 fps.

use std::path::Path;

use nalgebra::{Rotation3, Vector3};

use crate::coords::humanml3d_to_rep103;
use crate::error::{Error, Result};
use crate::motion::{Frame, Motion};
use crate::skeleton::{FPS, JOINT_NAMES, NUM_JOINTS, Skeleton, joint};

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
    /// Scale so the rest pose's hip–knee–ankle length equals the default skeleton's.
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
        tk.expect("ROOT")?;
        let mut joints = Vec::new();
        parse_joint(&mut tk, None, &mut joints)?;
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
        let mut frames = Vec::with_capacity(n as usize);
        for f in 0..n as usize {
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
        let mut pos = vec![Vector3::zeros(); self.joints.len()];
        let mut rot = vec![Rotation3::identity(); self.joints.len()];
        let mut c = 0;
        for (i, j) in self.joints.iter().enumerate() {
            let mut t = j.offset;
            let mut r = Rotation3::identity();
            for ch in &j.channels {
                let v = if rest { 0.0 } else { self.frames[f][c] };
                c += 1;
                match *ch {
                    Channel::Position(a) => t[a] += v,
                    Channel::Rotation(a) => {
                        let axis = match a {
                            0 => Vector3::x_axis(),
                            1 => Vector3::y_axis(),
                            _ => Vector3::z_axis(),
                        };
                        // Channels compose in file order: R = R1 · R2 · R3.
                        r *= Rotation3::from_axis_angle(&axis, v.to_radians());
                    }
                }
            }
            match j.parent {
                None => {
                    pos[i] = t;
                    rot[i] = r;
                }
                Some(p) => {
                    pos[i] = pos[p] + rot[p] * t;
                    rot[i] = rot[p] * r;
                }
            }
        }
        pos
    }
}

fn parse_joint(
    tk: &mut Tokens<'_>,
    parent: Option<usize>,
    joints: &mut Vec<BvhJoint>,
) -> Result<()> {
    let name = tk.next()?.to_string();
    tk.expect("{")?;
    tk.expect("OFFSET")?;
    let offset = Vector3::new(tk.number()?, tk.number()?, tk.number()?);
    let mut channels = Vec::new();
    if tk
        .peek()
        .is_some_and(|t| t.eq_ignore_ascii_case("CHANNELS"))
    {
        tk.next()?;
        let n = tk.number()? as usize;
        for _ in 0..n {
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
    let me = joints.len();
    joints.push(BvhJoint {
        name,
        parent,
        offset,
        channels,
        end_site: None,
    });
    loop {
        let t = tk.next()?;
        if t == "}" {
            return Ok(());
        } else if t.eq_ignore_ascii_case("JOINT") {
            parse_joint(tk, Some(me), joints)?;
        } else if t.eq_ignore_ascii_case("End") {
            tk.expect("Site")?;
            tk.expect("{")?;
            tk.expect("OFFSET")?;
            joints[me].end_site = Some(Vector3::new(tk.number()?, tk.number()?, tk.number()?));
            tk.expect("}")?;
        } else {
            tk.at -= 1;
            return Err(tk.err(format!("expected JOINT, End Site or '}}', found {t:?}")));
        }
    }
}

/// Where a skeleton joint's position comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Source {
    /// A BVH joint.
    Joint(usize),
    /// The End Site of a BVH joint.
    EndSite(usize),
    /// A point between two already mapped skeleton joints.
    Between(usize, usize, f64),
}

/// BVH joint names, normalised (lower case, no namespace, no separators), accepted for
/// each skeleton joint, first match wins. `l`/`r` variants are generated.
fn candidates(j: usize) -> Vec<String> {
    let side = |names: &[&str], left: bool| -> Vec<String> {
        let (long, short) = if left { ("left", "l") } else { ("right", "r") };
        names
            .iter()
            .flat_map(|n| {
                [
                    format!("{long}{n}"),
                    format!("{short}{n}"),
                    format!("{n}{short}"),
                ]
            })
            .collect()
    };
    let plain = |names: &[&str]| names.iter().map(|s| s.to_string()).collect();
    use joint::*;
    match j {
        PELVIS => plain(&["hips", "pelvis", "hip", "root"]),
        LEFT_HIP | RIGHT_HIP => side(&["upleg", "hip", "thigh", "upperleg"], j == LEFT_HIP),
        SPINE1 => plain(&["spine", "spine01", "abdomen", "lowerback"]),
        LEFT_KNEE | RIGHT_KNEE => {
            side(&["leg", "knee", "shin", "calf", "lowerleg"], j == LEFT_KNEE)
        }
        SPINE2 => plain(&["spine1", "spine02", "chest"]),
        LEFT_ANKLE | RIGHT_ANKLE => side(&["foot", "ankle"], j == LEFT_ANKLE),
        SPINE3 => plain(&["spine2", "spine03", "upperchest", "chest2"]),
        LEFT_FOOT | RIGHT_FOOT => side(&["toebase", "toe", "toes", "ball"], j == LEFT_FOOT),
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

/// Maps the BVH joints onto the 22 skeleton joints (a joint whose offset is zero, a
/// mere re-orientation node like CMU's `LowerBack` or `Neck`, is never used).
fn map_joints(bvh: &Bvh, path: &Path) -> Result<[Source; NUM_JOINTS]> {
    let names: Vec<String> = bvh.joints.iter().map(|j| normalise(&j.name)).collect();
    let usable = |i: usize| bvh.joints[i].parent.is_none() || bvh.joints[i].offset.norm() > 1e-9;
    let mut src: [Option<Source>; NUM_JOINTS] = [None; NUM_JOINTS];
    for (j, s) in src.iter_mut().enumerate() {
        for c in candidates(j) {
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
    // Fallbacks for joints many BVH skeletons lack.
    for (toe, ankle) in [(LEFT_FOOT, LEFT_ANKLE), (RIGHT_FOOT, RIGHT_ANKLE)] {
        if src[toe].is_none()
            && let Some(Source::Joint(a)) = src[ankle]
            && bvh.joints[a].end_site.is_some()
        {
            src[toe] = Some(Source::EndSite(a));
        }
    }
    if src[SPINE3].is_none() && src[SPINE2].is_some() && src[NECK].is_some() {
        src[SPINE3] = Some(Source::Between(SPINE2, NECK, 0.4));
    }
    for (collar, shoulder) in [(LEFT_COLLAR, LEFT_SHOULDER), (RIGHT_COLLAR, RIGHT_SHOULDER)] {
        if src[collar].is_none() && src[SPINE3].is_some() && src[shoulder].is_some() {
            src[collar] = Some(Source::Between(SPINE3, shoulder, 0.45));
        }
    }
    let missing: Vec<String> = (0..NUM_JOINTS)
        .filter(|&j| src[j].is_none())
        .map(|j| JOINT_NAMES[j].to_string())
        .collect();
    if !missing.is_empty() {
        return Err(Error::UnknownBvhJoints {
            path: path.to_path_buf(),
            missing,
            found: bvh.joints.iter().map(|j| j.name.clone()).collect(),
        });
    }
    Ok(src.map(|s| s.expect("checked above")))
}

fn resolve(
    bvh: &Bvh,
    src: &[Source; NUM_JOINTS],
    f: usize,
    rest: bool,
) -> [Vector3<f64>; NUM_JOINTS] {
    let p = bvh.positions(f, rest);
    let mut out = [Vector3::zeros(); NUM_JOINTS];
    // Betweens refer to other skeleton joints: fill direct sources first.
    for pass in 0..2 {
        for j in 0..NUM_JOINTS {
            match (pass, src[j]) {
                (0, Source::Joint(i)) => out[j] = p[i],
                (0, Source::EndSite(i)) => out[j] = end_site_position(bvh, f, rest, i),
                (1, Source::Between(a, b, t)) => out[j] = out[a] + (out[b] - out[a]) * t,
                _ => {}
            }
        }
    }
    out
}

/// Position of joint `i`'s End Site, which turns with `i`'s own rotation.
fn end_site_position(bvh: &Bvh, f: usize, rest: bool, i: usize) -> Vector3<f64> {
    let mut chain = vec![i];
    while let Some(p) = bvh.joints[*chain.last().expect("non-empty")].parent {
        chain.push(p);
    }
    let mut offsets = Vec::new();
    let mut c = 0;
    for j in &bvh.joints {
        offsets.push(c);
        c += j.channels.len();
    }
    let mut pos = Vector3::zeros();
    let mut rot = Rotation3::identity();
    for &k in chain.iter().rev() {
        let j = &bvh.joints[k];
        let mut t = j.offset;
        let mut r = Rotation3::identity();
        for (n, ch) in j.channels.iter().enumerate() {
            let v = if rest {
                0.0
            } else {
                bvh.frames[f][offsets[k] + n]
            };
            match *ch {
                Channel::Position(a) => t[a] += v,
                Channel::Rotation(a) => {
                    let axis = [Vector3::x_axis(), Vector3::y_axis(), Vector3::z_axis()][a];
                    r *= Rotation3::from_axis_angle(&axis, v.to_radians());
                }
            }
        }
        pos += rot * t;
        rot *= r;
    }
    pos + rot * bvh.joints[i].end_site.expect("end site checked")
}

/// Converts a parsed BVH to a [`Motion`] on the 22-joint skeleton.
pub fn bvh_to_motion(bvh: &Bvh, path: &Path, opts: &BvhOptions) -> Result<Motion> {
    if bvh.frames.is_empty() {
        return Err(Error::Bvh {
            path: path.to_path_buf(),
            line: 0,
            reason: "no frames".into(),
        });
    }
    let src = map_joints(bvh, path)?;
    let scale = match opts.scale {
        BvhScale::MetresPerUnit(s) => s,
        BvhScale::Auto => {
            let rest = resolve(bvh, &src, 0, true);
            let leg = (rest[joint::LEFT_KNEE] - rest[joint::LEFT_HIP]).norm()
                + (rest[joint::LEFT_ANKLE] - rest[joint::LEFT_KNEE]).norm();
            if leg < 1e-9 {
                return Err(Error::Bvh {
                    path: path.to_path_buf(),
                    line: 0,
                    reason: "rest-pose leg has zero length; cannot scale automatically".into(),
                });
            }
            Skeleton::default().leg_length() / leg
        }
    };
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
    if let Some(fps) = opts.target_fps {
        motion = motion.resampled(fps);
    }
    Ok(motion)
}

/// Reads a BVH file into a [`Motion`] on the 22-joint skeleton.
pub fn load_bvh(path: &Path, opts: &BvhOptions) -> Result<Motion> {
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

    fn load(text: &str) -> Result<Motion> {
        let p = Path::new("test.bvh");
        let opts = BvhOptions {
            put_on_floor: false,
            ..Default::default()
        };
        bvh_to_motion(&Bvh::parse(text, p)?, p, &opts)
    }

    #[test]
    fn rest_pose_maps_scales_and_turns_z_up() {
        let m = load(&cmu_bvh(&[&[]])).unwrap();
        let s = Skeleton::default().leg_length() / 80.0;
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
        let s = Skeleton::default().leg_length() / 80.0;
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
            Err(Error::UnknownBvhJoints { missing, found, .. }) => {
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
}
