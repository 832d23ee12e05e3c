//! One entry point for the motion files a user brings: BVH (CMU, Mixamo and similar
//! skeletons), HumanML3D `new_joints` .npy (y up) and the project's own .npy (z up, as
//! `wia motion --out` writes). Each import says what it mapped and what it filled, so a
//! user can see how their skeleton became the 22-joint one.

use std::path::Path;

use crate::bvh::{BvhOptions, load_bvh};
use crate::error::{Error, Result};
use crate::humanml3d::new_joints_from_array;
pub use crate::imported::{ImportReport, Imported, JointSource, MotionFormat};
use crate::motion::Motion;
use crate::npy::NpyArray;
use crate::skeleton::{FPS, JOINT_NAMES, NUM_JOINTS, joint};

/// Options of [`import_motion`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImportOptions {
    /// Frame rate of a .npy file (it stores none; HumanML3D's is 20).
    pub npy_fps: f32,
    /// How BVH files are read (units, resampling, floor).
    pub bvh: BvhOptions,
}

impl Default for ImportOptions {
    fn default() -> Self {
        Self {
            npy_fps: FPS,
            bvh: BvhOptions::default(),
        }
    }
}

/// Reads a motion file by its extension: `.bvh`, or `.npy` in either layout (HumanML3D's
/// y up or the project's z up, told apart by which axis the head is above the feet).
/// The result is at [`FPS`] (BVH resampled as `opts.bvh` says, .npy resampled from
/// `opts.npy_fps`).
pub fn import_motion(path: &Path, opts: &ImportOptions) -> Result<Imported> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("bvh") => load_bvh(path, &opts.bvh),
        Some("npy") => import_npy(path, opts.npy_fps),
        _ => Err(Error::UnsupportedMotion {
            path: path.to_path_buf(),
            reason: "expected a .bvh file or a float32 (T, 22, 3) .npy file (HumanML3D new_joints or the project's)".into(),
        }),
    }
}

/// The up axis of a (T, 22, 3) array: the axis along which the head is, on average,
/// farthest above the ankles; `None` when no axis clearly is.
fn up_axis(data: &[f32]) -> Option<usize> {
    let mut d = [0.0f64; 3];
    for f in data.chunks_exact(NUM_JOINTS * 3) {
        let p = |j: usize, k: usize| f[3 * j + k] as f64;
        for (k, dk) in d.iter_mut().enumerate() {
            *dk += p(joint::HEAD, k) - 0.5 * (p(joint::LEFT_ANKLE, k) + p(joint::RIGHT_ANKLE, k));
        }
    }
    let (best, &v) = d
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))
        .expect("three axes");
    // Upright: the up component dominates the horizontal ones.
    let others = d
        .iter()
        .enumerate()
        .filter(|(k, _)| *k != best)
        .map(|(_, x)| x.abs())
        .fold(0.0, f64::max);
    (v > 0.0 && v > 2.0 * others).then_some(best)
}

fn import_npy(path: &Path, fps: f32) -> Result<Imported> {
    if !(fps.is_finite() && fps > 0.0) {
        return Err(Error::UnsupportedMotion {
            path: path.to_path_buf(),
            reason: format!("the .npy frame rate must be positive, got {fps}"),
        });
    }
    let a = NpyArray::read(path)?;
    a.expect_shape(path, &[None, Some(NUM_JOINTS), Some(3)], "(T, 22, 3)")?;
    a.check_finite(path)?;
    let (format, motion) = match up_axis(&a.data) {
        Some(1) => (MotionFormat::Humanml3dNewJoints, new_joints_from_array(&a)?),
        Some(2) => (MotionFormat::WiaNpy, Motion::from_flat(FPS, &a.data)?),
        other => {
            return Err(Error::UnsupportedMotion {
                path: path.to_path_buf(),
                reason: format!(
                    "the head is not above the ankles along y (HumanML3D new_joints) or z (the project's .npy){}",
                    match other {
                        Some(0) =>
                            ": it is along x (a skeleton lying down, or another axis convention)",
                        _ => "",
                    }
                ),
            });
        }
    };
    let source_frames = motion.num_frames();
    let motion = Motion { fps, ..motion }.resampled(FPS);
    let report = ImportReport {
        path: path.display().to_string(),
        format,
        source_frames,
        source_fps: fps,
        frames: motion.num_frames(),
        fps: motion.fps,
        units: "metres (as the format defines)".into(),
        metres_per_unit: 1.0,
        mapped: JOINT_NAMES
            .iter()
            .enumerate()
            .map(|(k, j)| JointSource {
                joint: j.to_string(),
                from: format!("joint {k} of the file"),
            })
            .collect(),
        filled: Vec::new(),
    };
    Ok(Imported { motion, report })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::humanml3d::tests::walking;
    use crate::humanml3d::write_new_joints;
    use nalgebra::Vector3;

    #[test]
    fn both_npy_layouts_are_told_apart_and_read_alike() {
        let dir = tempfile::tempdir().unwrap();
        let m = walking(30);
        let ours = dir.path().join("ours.npy");
        let hml = dir.path().join("000001.NPY");
        m.save_npy(&ours).unwrap();
        write_new_joints(&hml, &m).unwrap();
        let a = import_motion(&ours, &ImportOptions::default()).unwrap();
        let b = import_motion(&hml, &ImportOptions::default()).unwrap();
        assert_eq!(a.report.format, MotionFormat::WiaNpy);
        assert_eq!(b.report.format, MotionFormat::Humanml3dNewJoints);
        assert_eq!(a.motion, m);
        assert_eq!(b.motion, m);
        assert_eq!(a.report.mapped.len(), NUM_JOINTS);
        // The name is the JSON's.
        let json = serde_json::to_value(&b.report).unwrap();
        assert_eq!(json["format"], b.report.format.name());
        // A 60 fps file is resampled to the project's 20.
        let opts = ImportOptions {
            npy_fps: 60.0,
            ..Default::default()
        };
        let c = import_motion(&ours, &opts).unwrap();
        assert_eq!((c.report.source_fps, c.report.fps), (60.0, FPS));
        assert_eq!(c.motion.num_frames(), 10);
    }

    #[test]
    fn unknown_files_and_lying_skeletons_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let e = import_motion(&dir.path().join("x.fbx"), &ImportOptions::default()).unwrap_err();
        assert!(e.to_string().contains(".bvh"), "{e}");
        // Lying down: the head is along +x from the feet.
        let m = walking(3).transformed(0.0, Vector3::zeros());
        let lying: Vec<[[f32; 3]; NUM_JOINTS]> = m
            .frames
            .iter()
            .map(|f| f.map(|p| [p[2], p[1], -p[0]]))
            .collect();
        let p = dir.path().join("lying.npy");
        Motion::new(FPS, lying).unwrap().save_npy(&p).unwrap();
        let e = import_motion(&p, &ImportOptions::default()).unwrap_err();
        assert!(e.to_string().contains("along x"), "{e}");
    }
}
