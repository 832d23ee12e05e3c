//! [`Motion`]: joint positions over time on the 22-joint skeleton.

use std::path::Path;

use nalgebra::{Rotation3, Vector3};

use crate::error::{Error, Result};
use crate::npy::NpyArray;
use crate::skeleton::{NUM_JOINTS, PARENTS, joint};

/// Joint positions of one frame: 22 × (x, y, z), metres.
pub type Frame = [[f32; 3]; NUM_JOINTS];

/// A motion: per frame, the positions of the 22 joints in metres, in the project's
/// frame (REP 103: z up, x forward, y left), sampled at `fps`.
#[derive(Debug, Clone, PartialEq)]
pub struct Motion {
    /// Frames per second.
    pub fps: f32,
    /// Joint positions, one [`Frame`] per time step.
    pub frames: Vec<Frame>,
}

impl Motion {
    /// A motion from frames; fails on non-finite coordinates.
    pub fn new(fps: f32, frames: Vec<Frame>) -> Result<Self> {
        if !(fps.is_finite() && fps > 0.0) {
            return Err(Error::InvalidMotion(format!(
                "fps must be positive, got {fps}"
            )));
        }
        for (t, f) in frames.iter().enumerate() {
            for (j, p) in f.iter().enumerate() {
                if p.iter().any(|c| !c.is_finite()) {
                    return Err(Error::InvalidMotion(format!(
                        "non-finite position at frame {t}, joint {j}"
                    )));
                }
            }
        }
        Ok(Self { fps, frames })
    }

    /// A motion from a flat C-order (T, 22, 3) buffer.
    pub fn from_flat(fps: f32, data: &[f32]) -> Result<Self> {
        if !data.len().is_multiple_of(NUM_JOINTS * 3) {
            return Err(Error::InvalidMotion(format!(
                "{} values is not a whole number of 22×3 frames",
                data.len()
            )));
        }
        let frames = data
            .chunks_exact(NUM_JOINTS * 3)
            .map(|c| {
                let mut f = [[0.0; 3]; NUM_JOINTS];
                for (j, p) in f.iter_mut().enumerate() {
                    p.copy_from_slice(&c[3 * j..3 * j + 3]);
                }
                f
            })
            .collect();
        Self::new(fps, frames)
    }

    /// The positions as a flat C-order (T, 22, 3) buffer.
    pub fn to_flat(&self) -> Vec<f32> {
        self.frames
            .iter()
            .flat_map(|f| f.iter().flatten().copied())
            .collect()
    }

    /// Number of frames.
    pub fn num_frames(&self) -> usize {
        self.frames.len()
    }

    /// Duration in seconds (`frames / fps`).
    pub fn duration_s(&self) -> f32 {
        self.frames.len() as f32 / self.fps
    }

    /// Position of joint `j` at frame `t`, in f64.
    pub fn joint(&self, t: usize, j: usize) -> Vector3<f64> {
        let p = self.frames[t][j];
        Vector3::new(p[0] as f64, p[1] as f64, p[2] as f64)
    }

    /// Frames `range` as a new motion.
    pub fn slice(&self, range: std::ops::Range<usize>) -> Motion {
        Motion {
            fps: self.fps,
            frames: self.frames[range].to_vec(),
        }
    }

    /// Length of every bone (parent → joint) at frame `t`; 0 for the pelvis.
    pub fn bone_lengths(&self, t: usize) -> [f64; NUM_JOINTS] {
        let mut l = [0.0; NUM_JOINTS];
        for (j, p) in PARENTS.iter().enumerate() {
            if let Some(p) = p {
                l[j] = (self.joint(t, j) - self.joint(t, *p)).norm();
            }
        }
        l
    }

    /// Facing direction at frame `t` as a yaw angle about +z (0 = facing +x), from the
    /// hips and shoulders as HumanML3D computes it: forward = up × (right − left).
    pub fn facing_yaw(&self, t: usize) -> f64 {
        let across = (self.joint(t, joint::RIGHT_HIP) - self.joint(t, joint::LEFT_HIP))
            + (self.joint(t, joint::RIGHT_SHOULDER) - self.joint(t, joint::LEFT_SHOULDER));
        let fwd = Vector3::z().cross(&across);
        fwd.y.atan2(fwd.x)
    }

    /// This motion rotated by `yaw` about the vertical axis through the origin, then
    /// moved by `translation`.
    pub fn transformed(&self, yaw: f64, translation: Vector3<f64>) -> Motion {
        let r = Rotation3::from_axis_angle(&Vector3::z_axis(), yaw);
        let frames = self
            .frames
            .iter()
            .map(|f| {
                f.map(|p| {
                    let q = r * Vector3::new(p[0] as f64, p[1] as f64, p[2] as f64) + translation;
                    [q.x as f32, q.y as f32, q.z as f32]
                })
            })
            .collect();
        Motion {
            fps: self.fps,
            frames,
        }
    }

    /// The motion moved as HumanML3D canonicalises: pelvis over the origin and facing
    /// +x at the first frame (heights unchanged).
    pub fn canonicalized(&self) -> Motion {
        if self.frames.is_empty() {
            return self.clone();
        }
        let yaw = self.facing_yaw(0);
        let root = self.joint(0, joint::PELVIS);
        let r = Rotation3::from_axis_angle(&Vector3::z_axis(), -yaw);
        let shifted = r * Vector3::new(root.x, root.y, 0.0);
        self.transformed(-yaw, -shifted)
    }

    /// Linearly resampled to `fps` (HumanML3D's data is at 20 fps).
    pub fn resampled(&self, fps: f32) -> Motion {
        if self.frames.len() < 2 || (fps - self.fps).abs() < 1e-6 {
            return Motion {
                fps,
                frames: self.frames.clone(),
            };
        }
        let duration = (self.frames.len() - 1) as f64 / self.fps as f64;
        let n = (duration * fps as f64).floor() as usize + 1;
        let frames = (0..n)
            .map(|i| {
                let s = i as f64 / fps as f64 * self.fps as f64;
                let a = (s.floor() as usize).min(self.frames.len() - 1);
                let b = (a + 1).min(self.frames.len() - 1);
                let w = (s - a as f64) as f32;
                let (fa, fb) = (&self.frames[a], &self.frames[b]);
                std::array::from_fn(|j| {
                    std::array::from_fn(|k| fa[j][k] * (1.0 - w) + fb[j][k] * w)
                })
            })
            .collect();
        Motion { fps, frames }
    }

    /// Writes the motion as a float32 (T, 22, 3) .npy file in the project's frame
    /// (z up), the format of `wia motion --out`. The write is atomic.
    pub fn save_npy(&self, path: &Path) -> Result<()> {
        NpyArray::new(vec![self.frames.len(), NUM_JOINTS, 3], self.to_flat())?.write_atomic(path)
    }

    /// Reads a float32 (T, 22, 3) .npy file in the project's frame (as written by
    /// [`Motion::save_npy`]) at `fps`.
    pub fn load_npy(path: &Path, fps: f32) -> Result<Motion> {
        let a = NpyArray::read(path)?;
        a.expect_shape(path, &[None, Some(NUM_JOINTS), Some(3)], "(T, 22, 3)")?;
        a.check_finite(path)?;
        Motion::from_flat(fps, &a.data)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::humanml3d::tests::walking;

    #[test]
    fn rest_pose_faces_forward_and_canonicalises() {
        let m = walking(5);
        assert!(m.facing_yaw(0).abs() < 1e-6);
        let turned = m.transformed(1.0, Vector3::new(3.0, -2.0, 0.0));
        assert!((turned.facing_yaw(0) - 1.0).abs() < 1e-6);
        let c = turned.canonicalized();
        for (a, b) in c.to_flat().iter().zip(m.to_flat()) {
            assert!((a - b).abs() < 1e-5);
        }
    }

    #[test]
    fn resampling_keeps_endpoints() {
        let m = walking(31);
        let r = m.resampled(10.0);
        assert_eq!(r.num_frames(), 16);
        assert!((r.frames[15][0][0] - m.frames[30][0][0]).abs() < 1e-5);
        assert!(Motion::from_flat(20.0, &[0.0; 5]).is_err());
        let mut bad = m.frames.clone();
        bad[2][3][1] = f32::NAN;
        assert!(Motion::new(20.0, bad).is_err());
    }
}
