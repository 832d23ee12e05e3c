//! What an import gives, whatever the file: the motion on the 22-joint skeleton and a
//! report of how it got there. Its own module so that each importer (`bvh`, `import`'s
//! `.npy` path) builds one without depending on the entry point that picks among them.

use serde::Serialize;

use crate::motion::Motion;

/// The kinds of motion file [`import_motion`](crate::import::import_motion) reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum MotionFormat {
    /// A BVH motion capture file.
    Bvh,
    /// A HumanML3D `new_joints` file: float32 (T, 22, 3), y up.
    Humanml3dNewJoints,
    /// The project's human motion: float32 (T, 22, 3), z up.
    WiaNpy,
}

impl MotionFormat {
    /// The name `--json` gives it (`bvh`, `humanml3d_new_joints`, `wia_npy`).
    pub fn name(self) -> &'static str {
        match self {
            MotionFormat::Bvh => "bvh",
            MotionFormat::Humanml3dNewJoints => "humanml3d_new_joints",
            MotionFormat::WiaNpy => "wia_npy",
        }
    }
}

/// Where one of the 22 joints came from.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JointSource {
    /// The 22-joint skeleton's name (`left_knee`).
    pub joint: String,
    /// What it was taken from, in words (`BVH joint 'LeftLeg'`, `interpolated between
    /// spine1 and head at 0.33`).
    pub from: String,
}

/// What an import did, for the log and for `--json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ImportReport {
    /// The file.
    pub path: String,
    /// Its format.
    pub format: MotionFormat,
    /// Frames in the file.
    pub source_frames: usize,
    /// The file's frame rate (a .npy stores none: the rate given for it).
    pub source_fps: f32,
    /// Frames after resampling.
    pub frames: usize,
    /// Frame rate after resampling (the project's human motion rate).
    pub fps: f32,
    /// The file's length unit, and how it was found.
    pub units: String,
    /// Metres per file unit.
    pub metres_per_unit: f64,
    /// The joints taken directly from the file.
    pub mapped: Vec<JointSource>,
    /// The joints the file lacks, filled in (interpolated along the chain, from an End
    /// Site).
    pub filled: Vec<JointSource>,
}

impl ImportReport {
    /// One line for the log: format, frames, units, and the filled joints.
    pub fn summary(&self) -> String {
        let filled = if self.filled.is_empty() {
            "nothing filled".to_string()
        } else {
            let f: Vec<String> = self
                .filled
                .iter()
                .map(|s| format!("{} ({})", s.joint, s.from))
                .collect();
            format!("filled {}", f.join(", "))
        };
        format!(
            "{}: {} of {} frames at {:.2} fps → {} frames at {} fps; units {}; mapped {} joints, {filled}",
            self.path,
            self.format.name(),
            self.source_frames,
            self.source_fps,
            self.frames,
            self.fps,
            self.units,
            self.mapped.len()
        )
    }
}

/// A motion file read onto the 22-joint skeleton, with what was done to it.
#[derive(Debug, Clone, PartialEq)]
pub struct Imported {
    /// The motion, project frame (z up), at the project's rate.
    pub motion: Motion,
    /// What the import did.
    pub report: ImportReport,
}
