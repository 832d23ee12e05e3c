//! HumanML3D's 263-number motion representation, computed and inverted exactly as
//! HumanML3D's `process_file` and `recover_from_ric` do.
//!
//! The features are defined in HumanML3D's own frame (y up, the body facing +z); this
//! module converts at its boundary with [`crate::coords`]. Feature frame `t` describes
//! joint frame `t` and the step to `t + 1`, so `T` joint frames give `T − 1` feature
//! frames. Layout (`J = 22` joints):
//!
//! | range | size | content |
//! |---|---|---|
//! | `0..1` | 1 | root angular velocity about the up axis: **half** the yaw change per frame, negated (HumanML3D stores `arcsin` of the y part of the quaternion `r[t+1]·r[t]⁻¹`, where `r` turns the body's facing onto +z; a left turn is negative) |
//! | `1..3` | 2 | root linear velocity on the ground plane, metres per frame, in the body frame of `t + 1`: (left, forward) = HumanML3D (x, z) |
//! | `3..4` | 1 | root (pelvis) height, metres |
//! | `4..67` | 63 | joints 1–21 relative to the root: horizontal offset from the pelvis turned into the body frame, and absolute height; HumanML3D (x, y, z) per joint |
//! | `67..193` | 126 | joints 1–21: 6D continuous rotation (first two columns of the rotation matrix, column 0 then column 1) of the bone ending at the joint, relative to its parent along HumanML3D's kinematic chains, from HumanML3D's minimal-rotation inverse kinematics against `t2m_raw_offsets` |
//! | `193..259` | 66 | all 22 joints' velocities, `p[t+1] − p[t]` turned into the body frame of `t`, metres per frame |
//! | `259..263` | 4 | foot contacts (0/1): left ankle, left foot, right ankle, right foot ([`crate::contact`], HumanML3D thresholds) |
//!
//! The body's facing is HumanML3D's: forward = up × ((right hip − left hip) + (right
//! shoulder − left shoulder)), smoothed over time with a Gaussian of σ = 20 frames;
//! the first frame uses its unsmoothed facing (HumanML3D fixes its root rotation to the
//! identity after turning the motion to face +z). Two deliberate fixes, which change
//! nothing for ordinary data: the hips' "across" vector is right − left (HumanML3D's
//! inverse kinematics swaps the hip indices, so its hips and shoulders partly cancel),
//! and the per-frame yaw change is wrapped into (−π, π] before halving (HumanML3D's
//! `arcsin` flips sign when the facing passes 180° from the start).

use std::ops::Range;
use std::path::Path;

use nalgebra::{Matrix3, UnitQuaternion, Vector3};

use crate::contact::{ContactThresholds, detect_contacts};
use crate::coords::{humanml3d_to_rep103, rep103_to_humanml3d};
use crate::error::{Error, Result};
use crate::motion::{Frame, Motion};
use crate::npy::NpyArray;
use crate::skeleton::{KINEMATIC_CHAINS, NUM_JOINTS, joint};

/// Length of one feature vector.
pub const FEATURE_DIM: usize = 263;

/// Where each part of the feature vector lies.
pub mod layout {
    use std::ops::Range;
    /// Root angular velocity about the up axis (half-angle per frame, negated).
    pub const ROOT_ROT_VEL: Range<usize> = 0..1;
    /// Root linear velocity on the ground plane in the body frame (HumanML3D x, z).
    pub const ROOT_LIN_VEL: Range<usize> = 1..3;
    /// Root height.
    pub const ROOT_HEIGHT: Range<usize> = 3..4;
    /// Root-relative positions of joints 1..22 (21 × 3).
    pub const RIC: Range<usize> = 4..67;
    /// 6D rotations of joints 1..22 (21 × 6).
    pub const ROT6D: Range<usize> = 67..193;
    /// Local velocities of all 22 joints (22 × 3).
    pub const LOCAL_VEL: Range<usize> = 193..259;
    /// Foot contacts: left ankle, left foot, right ankle, right foot.
    pub const FOOT_CONTACT: Range<usize> = 259..263;
}

/// σ, in frames, of the Gaussian that smooths the facing direction (HumanML3D's value).
pub const FACING_SMOOTHING_SIGMA: f64 = 20.0;

/// `t2m_raw_offsets`: HumanML3D's rest direction of the bone ending at each joint, in
/// its y-up frame, against which the 6D rotations are measured.
const T2M_RAW_OFFSETS: [[f64; 3]; NUM_JOINTS] = [
    [0.0, 0.0, 0.0],
    [1.0, 0.0, 0.0],
    [-1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, -1.0, 0.0],
    [0.0, -1.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, -1.0, 0.0],
    [0.0, -1.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, 0.0, 1.0],
    [0.0, 0.0, 1.0],
    [0.0, 1.0, 0.0],
    [1.0, 0.0, 0.0],
    [-1.0, 0.0, 0.0],
    [0.0, 0.0, 1.0],
    [0.0, -1.0, 0.0],
    [0.0, -1.0, 0.0],
    [0.0, -1.0, 0.0],
    [0.0, -1.0, 0.0],
    [0.0, -1.0, 0.0],
    [0.0, -1.0, 0.0],
];

/// A sequence of 263-number feature vectors (HumanML3D's `new_joint_vecs`).
#[derive(Debug, Clone, PartialEq)]
pub struct Features {
    /// Frames per second.
    pub fps: f32,
    /// Feature vectors, flat, `num_frames() × 263`, C order.
    pub data: Vec<f32>,
}

impl Features {
    /// Features from a flat buffer of whole 263-vectors; fails on other lengths or NaN.
    pub fn from_flat(fps: f32, data: Vec<f32>) -> Result<Self> {
        if !data.len().is_multiple_of(FEATURE_DIM) {
            return Err(Error::InvalidMotion(format!(
                "{} values is not a whole number of {FEATURE_DIM}-vectors",
                data.len()
            )));
        }
        if let Some(i) = data.iter().position(|v| !v.is_finite()) {
            return Err(Error::InvalidMotion(format!(
                "non-finite feature at flat index {i}"
            )));
        }
        Ok(Self { fps, data })
    }

    /// Number of feature frames.
    pub fn num_frames(&self) -> usize {
        self.data.len() / FEATURE_DIM
    }

    /// Feature vector of frame `t`.
    pub fn frame(&self, t: usize) -> &[f32] {
        &self.data[t * FEATURE_DIM..(t + 1) * FEATURE_DIM]
    }

    /// Frames `range` (feature frames) as new features.
    pub fn slice(&self, range: Range<usize>) -> Features {
        Features {
            fps: self.fps,
            data: self.data[range.start * FEATURE_DIM..range.end * FEATURE_DIM].to_vec(),
        }
    }

    /// Computes the features of a motion (at least 2 frames). The motion should stand
    /// on the floor (z = 0 at the lowest joint), as HumanML3D's motions do; its
    /// position and facing do not matter (the features are relative).
    pub fn from_motion(motion: &Motion) -> Result<Features> {
        let n = motion.num_frames();
        if n < 2 {
            return Err(Error::InvalidMotion(format!(
                "features need at least 2 frames, got {n}"
            )));
        }
        let pos: Vec<[Vector3<f64>; NUM_JOINTS]> =
            motion.frames.iter().map(to_humanml3d_frame).collect();
        let yaw = facing_yaws_humanml3d(&pos);
        let r_rot: Vec<UnitQuaternion<f64>> = yaw
            .iter()
            .map(|&y| UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -y))
            .collect();
        let contacts = detect_contacts(motion, &ContactThresholds::HUMANML3D);
        let raw: [Vector3<f64>; NUM_JOINTS] = T2M_RAW_OFFSETS.map(Vector3::from);

        let mut data = Vec::with_capacity((n - 1) * FEATURE_DIM);
        for t in 0..n - 1 {
            let mut f = [0.0f64; FEATURE_DIM];
            let root = pos[t][joint::PELVIS];
            let d_yaw = wrap_angle(yaw[t + 1] - yaw[t]);
            f[0] = -d_yaw / 2.0;
            let v = r_rot[t + 1] * (pos[t + 1][joint::PELVIS] - root);
            f[1] = v.x;
            f[2] = v.z;
            f[3] = root.y;
            for j in 1..NUM_JOINTS {
                let rel = pos[t][j] - Vector3::new(root.x, 0.0, root.z);
                let local = r_rot[t] * rel;
                f[4 + 3 * (j - 1)..4 + 3 * j].copy_from_slice(local.as_slice());
            }
            let rot = chain_rotations(&pos[t], r_rot[t], &raw);
            for (j, q) in rot.iter().enumerate().skip(1) {
                let m = q.to_rotation_matrix();
                let m = m.matrix();
                let six = [
                    m[(0, 0)],
                    m[(1, 0)],
                    m[(2, 0)],
                    m[(0, 1)],
                    m[(1, 1)],
                    m[(2, 1)],
                ];
                let at = layout::ROT6D.start + 6 * (j - 1);
                f[at..at + 6].copy_from_slice(&six);
            }
            for (j, (next, now)) in pos[t + 1].iter().zip(&pos[t]).enumerate() {
                let lv = r_rot[t] * (next - now);
                let at = layout::LOCAL_VEL.start + 3 * j;
                f[at..at + 3].copy_from_slice(lv.as_slice());
            }
            for k in 0..4 {
                f[layout::FOOT_CONTACT.start + k] = if contacts[t][k] { 1.0 } else { 0.0 };
            }
            data.extend(f.iter().map(|&x| x as f32));
        }
        Ok(Features {
            fps: motion.fps,
            data,
        })
    }

    /// Joint positions from the features, as HumanML3D's `recover_from_ric`: the root
    /// path integrated from the root velocities, the other joints from their
    /// root-relative positions. The result starts with the pelvis over the origin,
    /// facing +x (the project's frame, z up).
    pub fn to_motion(&self) -> Motion {
        let n = self.num_frames();
        let mut frames: Vec<Frame> = Vec::with_capacity(n);
        let mut half_angle = 0.0f64;
        let mut root = Vector3::zeros();
        for t in 0..n {
            let f = self.frame(t);
            if t > 0 {
                half_angle += self.frame(t - 1)[0] as f64;
            }
            // recover_root_rot_pos: r = (cos a, 0, sin a, 0), i.e. a turn of 2a about y.
            let r = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 2.0 * half_angle);
            if t > 0 {
                let prev = self.frame(t - 1);
                root += r.inverse() * Vector3::new(prev[1] as f64, 0.0, prev[2] as f64);
            }
            let mut pos = [Vector3::zeros(); NUM_JOINTS];
            pos[0] = Vector3::new(root.x, f[3] as f64, root.z);
            for (j, p) in pos.iter_mut().enumerate().skip(1) {
                let at = 4 + 3 * (j - 1);
                let local = Vector3::new(f[at] as f64, f[at + 1] as f64, f[at + 2] as f64);
                *p = r.inverse() * local + Vector3::new(root.x, 0.0, root.z);
            }
            frames.push(from_humanml3d_frame(&pos));
        }
        Motion {
            fps: self.fps,
            frames,
        }
    }

    /// Like [`Features::to_motion`], then turned by `yaw` about z and moved by
    /// `translation` (to continue from a known pose).
    pub fn to_motion_at(&self, yaw: f64, translation: Vector3<f64>) -> Motion {
        self.to_motion().transformed(yaw, translation)
    }

    /// Writes the features as a float32 (T, 263) .npy file (HumanML3D's
    /// `new_joint_vecs` format), atomically.
    pub fn save_npy(&self, path: &Path) -> Result<()> {
        NpyArray::new(vec![self.num_frames(), FEATURE_DIM], self.data.clone())?.write_atomic(path)
    }
}

/// Facing yaw of every frame in the project's frame (radians about +z, 0 = facing +x),
/// as the features use it: Gaussian-smoothed over time, the first frame unsmoothed.
pub fn facing_yaws(motion: &Motion) -> Vec<f64> {
    let pos: Vec<_> = motion.frames.iter().map(to_humanml3d_frame).collect();
    // A turn about HumanML3D's +y is the same turn about the project's +z.
    facing_yaws_humanml3d(&pos)
}

fn to_humanml3d_frame(f: &Frame) -> [Vector3<f64>; NUM_JOINTS] {
    f.map(|p| {
        let h = rep103_to_humanml3d(p);
        Vector3::new(h[0] as f64, h[1] as f64, h[2] as f64)
    })
}

fn from_humanml3d_frame(p: &[Vector3<f64>; NUM_JOINTS]) -> Frame {
    p.map(|v| humanml3d_to_rep103([v.x as f32, v.y as f32, v.z as f32]))
}

/// Yaw about HumanML3D's +y of the facing direction (0 = facing +z).
fn facing_yaws_humanml3d(pos: &[[Vector3<f64>; NUM_JOINTS]]) -> Vec<f64> {
    let forward: Vec<Vector3<f64>> = pos
        .iter()
        .map(|p| {
            let across = (p[joint::RIGHT_HIP] - p[joint::LEFT_HIP])
                + (p[joint::RIGHT_SHOULDER] - p[joint::LEFT_SHOULDER]);
            let across = across.normalize();
            Vector3::y().cross(&across)
        })
        .collect();
    let smooth = gaussian_filter_nearest(&forward, FACING_SMOOTHING_SIGMA);
    smooth
        .iter()
        .enumerate()
        .map(|(t, f)| {
            let f = if t == 0 { forward[0] } else { *f };
            f.x.atan2(f.z)
        })
        .collect()
}

/// scipy's `gaussian_filter1d(x, sigma, mode='nearest')` (truncate 4).
pub(crate) fn gaussian_filter_nearest(x: &[Vector3<f64>], sigma: f64) -> Vec<Vector3<f64>> {
    gaussian_filter(x, sigma, (4.0 * sigma + 0.5) as isize)
}

/// Gaussian smoothing (σ in samples) with the kernel cut at `radius` samples, edges held
/// ("nearest"), for scalars and vectors alike.
pub(crate) fn gaussian_filter<T>(x: &[T], sigma: f64, radius: isize) -> Vec<T>
where
    T: Copy
        + std::ops::Add<Output = T>
        + std::ops::Mul<f64, Output = T>
        + std::ops::Div<f64, Output = T>,
{
    let w: Vec<f64> = (-radius..=radius)
        .map(|i| (-0.5 * (i as f64 / sigma).powi(2)).exp())
        .collect();
    let sum: f64 = w.iter().sum();
    let n = x.len() as isize;
    (0..n)
        .map(|t| {
            let at = |k: usize| x[(t + k as isize - radius).clamp(0, n - 1) as usize] * w[k];
            (1..w.len()).fold(at(0), |acc, k| acc + at(k)) / sum
        })
        .collect()
}

fn wrap_angle(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let mut a = a % two_pi;
    if a > std::f64::consts::PI {
        a -= two_pi;
    } else if a <= -std::f64::consts::PI {
        a += two_pi;
    }
    a
}

/// Shortest rotation turning unit `u` onto unit `v` (HumanML3D's `qbetween`), with a
/// half turn about a perpendicular axis where they are opposite.
fn between(u: &Vector3<f64>, v: &Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::rotation_between(u, v).unwrap_or_else(|| {
        let axis = if u.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let perp = nalgebra::Unit::new_normalize(u.cross(&axis));
        UnitQuaternion::from_axis_angle(&perp, std::f64::consts::PI)
    })
}

/// HumanML3D's `inverse_kinematics_np` for one frame: per joint, the local rotation
/// of the bone ending at it.
fn chain_rotations(
    p: &[Vector3<f64>; NUM_JOINTS],
    root_rot: UnitQuaternion<f64>,
    raw: &[Vector3<f64>; NUM_JOINTS],
) -> [UnitQuaternion<f64>; NUM_JOINTS] {
    let mut q = [UnitQuaternion::identity(); NUM_JOINTS];
    q[0] = root_rot;
    for chain in KINEMATIC_CHAINS {
        let mut r = root_rot;
        for w in chain.windows(2) {
            let bone = p[w[1]] - p[w[0]];
            let v = if bone.norm() > 1e-12 {
                bone.normalize()
            } else {
                raw[w[1]]
            };
            let global = between(&raw[w[1]], &v);
            q[w[1]] = r.inverse() * global;
            r = global;
        }
    }
    q
}

/// Per-dimension mean and standard deviation of features (HumanML3D's `Mean.npy` and
/// `Std.npy`), for normalising model inputs.
#[derive(Debug, Clone, PartialEq)]
pub struct FeatureStats {
    /// Mean of each of the 263 dimensions.
    pub mean: Vec<f32>,
    /// Standard deviation of each dimension.
    pub std: Vec<f32>,
}

/// The groups whose standard deviations HumanML3D's `mean_variance` averages.
const STD_GROUPS: [Range<usize>; 7] = [
    layout::ROOT_ROT_VEL,
    layout::ROOT_LIN_VEL,
    layout::ROOT_HEIGHT,
    layout::RIC,
    layout::ROT6D,
    layout::LOCAL_VEL,
    layout::FOOT_CONTACT,
];

impl FeatureStats {
    /// Statistics over all frames of `features`, as HumanML3D computes them: the
    /// standard deviation is averaged within each feature group (so that, for example,
    /// every joint position is scaled alike); a zero deviation becomes 1.
    pub fn compute<'a>(features: impl IntoIterator<Item = &'a Features>) -> Result<FeatureStats> {
        let mut sum = vec![0.0f64; FEATURE_DIM];
        let mut sq = vec![0.0f64; FEATURE_DIM];
        let mut n = 0usize;
        for f in features {
            for t in 0..f.num_frames() {
                for (k, v) in f.frame(t).iter().enumerate() {
                    sum[k] += *v as f64;
                    sq[k] += (*v as f64).powi(2);
                }
                n += 1;
            }
        }
        if n == 0 {
            return Err(Error::InvalidMotion(
                "no feature frames to compute statistics".into(),
            ));
        }
        let mean: Vec<f64> = sum.iter().map(|s| s / n as f64).collect();
        let mut std: Vec<f64> = sq
            .iter()
            .zip(&mean)
            .map(|(q, m)| (q / n as f64 - m * m).max(0.0).sqrt())
            .collect();
        for g in STD_GROUPS {
            let avg = std[g.clone()].iter().sum::<f64>() / g.len() as f64;
            for s in &mut std[g] {
                *s = if avg > 1e-8 { avg } else { 1.0 };
            }
        }
        Ok(FeatureStats {
            mean: mean.iter().map(|&m| m as f32).collect(),
            std: std.iter().map(|&s| s as f32).collect(),
        })
    }

    /// Reads `Mean.npy` and `Std.npy` (each shape (263,)).
    pub fn load(mean_path: &Path, std_path: &Path) -> Result<FeatureStats> {
        let read = |p: &Path| -> Result<Vec<f32>> {
            let a = NpyArray::read(p)?;
            a.expect_shape(p, &[Some(FEATURE_DIM)], "(263,)")?;
            a.check_finite(p)?;
            Ok(a.data)
        };
        let mean = read(mean_path)?;
        let std = read(std_path)?;
        if let Some(i) = std.iter().position(|s| *s <= 0.0) {
            return Err(Error::Dataset {
                path: std_path.to_path_buf(),
                reason: format!("standard deviation {} at index {i} is not positive", std[i]),
            });
        }
        Ok(FeatureStats { mean, std })
    }

    /// Writes `Mean.npy` and `Std.npy`.
    pub fn save(&self, mean_path: &Path, std_path: &Path) -> Result<()> {
        NpyArray::new(vec![FEATURE_DIM], self.mean.clone())?.write_atomic(mean_path)?;
        NpyArray::new(vec![FEATURE_DIM], self.std.clone())?.write_atomic(std_path)
    }

    /// `(x − mean) / std`, frame by frame.
    pub fn normalize(&self, f: &Features) -> Vec<f32> {
        f.data
            .chunks_exact(FEATURE_DIM)
            .flat_map(|fr| {
                fr.iter()
                    .zip(&self.mean)
                    .zip(&self.std)
                    .map(|((x, m), s)| (x - m) / s)
            })
            .collect()
    }

    /// Inverse of [`FeatureStats::normalize`].
    pub fn denormalize(&self, fps: f32, normalized: &[f32]) -> Result<Features> {
        let data = normalized
            .chunks(FEATURE_DIM)
            .flat_map(|fr| {
                fr.iter()
                    .zip(&self.mean)
                    .zip(&self.std)
                    .map(|((x, m), s)| x * s + m)
            })
            .collect();
        Features::from_flat(fps, data)
    }
}

/// Largest distance between corresponding joints of two motions over their common
/// frames (metres); used to measure round trips.
pub fn max_joint_error(a: &Motion, b: &Motion) -> f64 {
    let n = a.num_frames().min(b.num_frames());
    let mut worst = 0.0f64;
    for t in 0..n {
        for j in 0..NUM_JOINTS {
            worst = worst.max((a.joint(t, j) - b.joint(t, j)).norm());
        }
    }
    worst
}

/// The rotation matrix of a 6D rotation feature (Gram–Schmidt of its two columns).
pub fn rotation_from_6d(six: &[f32]) -> Matrix3<f64> {
    let a = Vector3::new(six[0] as f64, six[1] as f64, six[2] as f64).normalize();
    let b = Vector3::new(six[3] as f64, six[4] as f64, six[5] as f64);
    let b = (b - a * a.dot(&b)).normalize();
    let c = a.cross(&b);
    Matrix3::from_columns(&[a, b, c])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::skeleton::Skeleton;

    /// A stiff figure walking a curve and turning more than 180°.
    fn turning_motion(n: usize) -> Motion {
        let s = Skeleton::default();
        let frames = (0..n)
            .map(|t| {
                let a = 0.05 * t as f64; // 1 rad/s at 20 fps
                let yaw = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), a + 0.4);
                let mut local = [UnitQuaternion::identity(); NUM_JOINTS];
                local[0] = yaw;
                local[joint::LEFT_SHOULDER] =
                    UnitQuaternion::from_euler_angles(0.3 * (0.2 * t as f64).sin(), 0.0, -1.2);
                let root = Vector3::new(
                    2.0 + (a).cos(),
                    -1.0 + (a).sin(),
                    0.94 + 0.02 * (0.7 * t as f64).sin(),
                );
                s.forward_kinematics(root, &local)
                    .map(|p| [p.x as f32, p.y as f32, p.z as f32])
            })
            .collect();
        Motion::new(20.0, frames).unwrap()
    }

    #[test]
    fn layout_fills_263() {
        assert_eq!(layout::FOOT_CONTACT.end, FEATURE_DIM);
        assert_eq!(layout::RIC.len(), 21 * 3);
        assert_eq!(layout::ROT6D.len(), 21 * 6);
        assert_eq!(layout::LOCAL_VEL.len(), 22 * 3);
    }

    #[test]
    fn round_trip_within_a_millimetre_even_past_half_a_turn() {
        let m = turning_motion(140); // 7 rad of turning
        let f = Features::from_motion(&m).unwrap();
        assert_eq!(f.num_frames(), 139);
        let back = f.to_motion();
        let want = m.canonicalized();
        let err = max_joint_error(&back, &want);
        assert!(err < 1e-3, "round trip error {err} m");
        // Continuing from the original start pose reproduces the original.
        let yaw = m.facing_yaw(0);
        let root = m.joint(0, joint::PELVIS);
        let placed = f.to_motion_at(yaw, Vector3::new(root.x, root.y, 0.0));
        assert!(max_joint_error(&placed, &m) < 1e-3);
    }

    #[test]
    fn features_have_humanml3d_meaning() {
        // Walk straight along +x at 0.05 m per frame, facing +x.
        let s = Skeleton::default();
        let frames = (0..30)
            .map(|t| {
                s.rest_pose(Vector3::new(0.05 * t as f64, 0.0, 0.94))
                    .map(|p| [p.x as f32, p.y as f32, p.z as f32])
            })
            .collect();
        let f = Features::from_motion(&Motion::new(20.0, frames).unwrap()).unwrap();
        let fr = f.frame(10);
        assert!(fr[0].abs() < 1e-6);
        assert!(
            fr[1].abs() < 1e-6 && (fr[2] - 0.05).abs() < 1e-6,
            "forward is HumanML3D +z"
        );
        assert!((fr[3] - 0.94).abs() < 1e-6);
        // Left hip: HumanML3D +x is the person's left.
        assert!(fr[4] > 0.05);
        // The pelvis's local velocity is forward.
        assert!((fr[layout::LOCAL_VEL.start + 2] - 0.05).abs() < 1e-6);
        // The left hip's bone (pelvis → hip) starts from raw direction +x (left); its 6D
        // rotation's first column is the bone's direction, here out and down.
        let at = layout::ROT6D.start + 6 * (joint::LEFT_HIP - 1);
        let r = rotation_from_6d(&fr[at..at + 6]);
        let bone = Vector3::new(0.06, -0.085, 0.0).normalize();
        assert!((r.column(0) - bone).norm() < 1e-5);
        // The feet move 0.05 m per frame, over HumanML3D's contact threshold.
        assert_eq!(fr[layout::FOOT_CONTACT.start], 0.0);
    }

    #[test]
    fn turning_left_is_negative_rotation_velocity() {
        let m = turning_motion(60);
        let f = Features::from_motion(&m).unwrap();
        assert!(
            f.frame(40)[0] < -0.02 && f.frame(40)[0] > -0.03,
            "{}",
            f.frame(40)[0]
        );
    }

    #[test]
    fn stats_normalise_and_invert() {
        let f = Features::from_motion(&turning_motion(50)).unwrap();
        let st = FeatureStats::compute([&f]).unwrap();
        let n = st.normalize(&f);
        let back = st.denormalize(20.0, &n).unwrap();
        for (a, b) in back.data.iter().zip(&f.data) {
            assert!((a - b).abs() < 1e-4);
        }
        // Group-averaged deviations: all joint positions share one scale.
        assert!(st.std[layout::RIC].windows(2).all(|w| w[0] == w[1]));
    }
}
