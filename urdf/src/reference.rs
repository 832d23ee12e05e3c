//! The reference-motion file: what retargeting writes and training imitates.
//!
//! A reference motion is the robot's base pose and every joint position per frame at a
//! fixed rate (the control rate, 50 Hz by default), with velocities by finite differences,
//! foot contact labels, and where it came from. It is stored as JSON with a schema version
//! (`*.ref.json`), written atomically. Joints are stored by name, so a file stays valid
//! when a model's joint order changes, and a file for another robot is refused by name.

use crate::{KinematicState, RobotModel};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The schema version this code writes and reads.
pub const SCHEMA_VERSION: u32 = 1;

/// What is wrong with a reference motion or its file.
#[derive(Debug, thiserror::Error)]
pub enum ReferenceError {
    #[error("{path}: {why}")]
    Io { path: String, why: String },
    #[error("{path}: not a reference motion file: {why}")]
    Format { path: String, why: String },
    #[error(
        "reference motion schema version {found} is not supported (this build reads {SCHEMA_VERSION})"
    )]
    Version { found: u32 },
    #[error("invalid reference motion: {0}")]
    Invalid(String),
}

/// Where a reference motion came from.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    /// What produced it, e.g. `wia retarget 0.1.0`.
    pub created_by: String,
    /// The source file (human motion) it was made from, if any.
    pub source: Option<String>,
    /// SHA-256 (hex) of the source file, if any.
    pub source_sha256: Option<String>,
    /// Free-form notes (solver settings, errors measured).
    #[serde(default)]
    pub notes: Vec<String>,
}

/// One frame: base pose and velocity in the world (z up), joints by the file's joint order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReferenceFrame {
    /// Base position, metres.
    pub root_position: [f64; 3],
    /// Base orientation as a unit quaternion `[x, y, z, w]`.
    pub root_orientation: [f64; 4],
    /// Base linear velocity, world axes, m/s.
    pub root_linear_velocity: [f64; 3],
    /// Base angular velocity, world axes, rad/s.
    pub root_angular_velocity: [f64; 3],
    /// Joint positions in [`ReferenceMotion::joint_names`] order.
    pub q: Vec<f64>,
    /// Joint velocities in the same order.
    pub qd: Vec<f64>,
    /// Foot contacts `[left, right]`.
    pub foot_contacts: [bool; 2],
}

/// A reference motion for one robot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReferenceMotion {
    pub schema_version: u32,
    /// The robot's name (the URDF's `<robot name>`).
    pub robot: String,
    /// Frames per second.
    pub fps: f64,
    /// The joints stored in each frame, by name.
    pub joint_names: Vec<String>,
    pub frames: Vec<ReferenceFrame>,
    /// The text prompt the motion was generated from, if any.
    pub prompt: Option<String>,
    pub provenance: Provenance,
}

impl ReferenceMotion {
    /// A reference motion from kinematic states of `model` (all of its joints, model order).
    /// Root and joint velocities are taken from the states as given; see
    /// [`ReferenceMotion::fill_velocities`] to compute them by finite differences.
    pub fn from_states(
        model: &RobotModel,
        fps: f64,
        states: &[KinematicState],
        contacts: &[[bool; 2]],
    ) -> Self {
        let frames = states
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let q = s.root_pose.rotation.quaternion();
                ReferenceFrame {
                    root_position: s.root_pose.translation.vector.into(),
                    root_orientation: [q.i, q.j, q.k, q.w],
                    root_linear_velocity: s.root_linear_velocity.into(),
                    root_angular_velocity: s.root_angular_velocity.into(),
                    q: s.q.clone(),
                    qd: s.qd.clone(),
                    foot_contacts: contacts.get(i).copied().unwrap_or([true, true]),
                }
            })
            .collect();
        ReferenceMotion {
            schema_version: SCHEMA_VERSION,
            robot: model.name().to_string(),
            fps,
            joint_names: (0..model.dof())
                .map(|j| model.joint(j).name.clone())
                .collect(),
            frames,
            prompt: None,
            provenance: Provenance::default(),
        }
    }

    /// Duration in seconds from the first frame to the last.
    pub fn duration(&self) -> f64 {
        (self.frames.len().saturating_sub(1)) as f64 / self.fps
    }

    /// Sets every velocity by central differences (one-sided at the ends), so positions and
    /// velocities are consistent. Angular velocity comes from the relative rotation.
    pub fn fill_velocities(&mut self) {
        let n = self.frames.len();
        if n < 2 {
            return;
        }
        let dt = 1.0 / self.fps;
        let pose = |f: &ReferenceFrame| {
            let [x, y, z, w] = f.root_orientation;
            UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z))
        };
        for i in 0..n {
            let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
            let span = (b - a) as f64 * dt;
            let (fa, fb) = (&self.frames[a], &self.frames[b]);
            let lin: Vector3<f64> =
                (Vector3::from(fb.root_position) - Vector3::from(fa.root_position)) / span;
            let rel = pose(fb) * pose(fa).inverse();
            let ang = rel.scaled_axis() / span;
            let qd: Vec<f64> =
                fb.q.iter()
                    .zip(&fa.q)
                    .map(|(qb, qa)| (qb - qa) / span)
                    .collect();
            let f = &mut self.frames[i];
            f.root_linear_velocity = lin.into();
            f.root_angular_velocity = ang.into();
            f.qd = qd;
        }
    }

    /// Checks the motion against a robot: same robot, known joints, at least two frames,
    /// positive rate, finite numbers, consistent lengths, unit quaternions.
    pub fn validate(&self, model: &RobotModel) -> Result<(), ReferenceError> {
        let bad = |s: String| Err(ReferenceError::Invalid(s));
        if self.schema_version != SCHEMA_VERSION {
            return Err(ReferenceError::Version {
                found: self.schema_version,
            });
        }
        if self.robot != model.name() {
            return bad(format!(
                "made for robot '{}', not '{}'",
                self.robot,
                model.name()
            ));
        }
        if !(self.fps.is_finite() && self.fps > 0.0) {
            return bad(format!("fps must be positive, got {}", self.fps));
        }
        if self.frames.len() < 2 {
            return bad(format!(
                "needs at least 2 frames, has {}",
                self.frames.len()
            ));
        }
        for name in &self.joint_names {
            if model.joint_index(name).is_err() {
                return bad(format!(
                    "unknown joint '{name}' for robot '{}'",
                    model.name()
                ));
            }
        }
        let n = self.joint_names.len();
        for (i, f) in self.frames.iter().enumerate() {
            if f.q.len() != n || f.qd.len() != n {
                return bad(format!(
                    "frame {i}: {} positions and {} velocities for {n} joints",
                    f.q.len(),
                    f.qd.len()
                ));
            }
            let numbers = f
                .root_position
                .iter()
                .chain(&f.root_orientation)
                .chain(&f.root_linear_velocity)
                .chain(&f.root_angular_velocity)
                .chain(&f.q)
                .chain(&f.qd);
            if let Some(x) = numbers.into_iter().find(|x| !x.is_finite()) {
                return bad(format!("frame {i}: non-finite value {x}"));
            }
            let norm = f.root_orientation.iter().map(|x| x * x).sum::<f64>().sqrt();
            if (norm - 1.0).abs() > 1e-3 {
                return bad(format!(
                    "frame {i}: root orientation is not a unit quaternion (norm {norm:.4})"
                ));
            }
        }
        Ok(())
    }

    /// Frame `i` as a kinematic state of `model`; joints the file lacks stay at 0.
    pub fn state(&self, model: &RobotModel, i: usize) -> Result<KinematicState, ReferenceError> {
        let f = self
            .frames
            .get(i)
            .ok_or_else(|| ReferenceError::Invalid(format!("no frame {i}")))?;
        let mut s = KinematicState::zero(model.dof());
        let [x, y, z, w] = f.root_orientation;
        s.root_pose = Isometry3::from_parts(
            Translation3::from(Vector3::from(f.root_position)),
            UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)),
        );
        s.root_linear_velocity = Vector3::from(f.root_linear_velocity);
        s.root_angular_velocity = Vector3::from(f.root_angular_velocity);
        for (k, name) in self.joint_names.iter().enumerate() {
            let j = model
                .joint_index(name)
                .map_err(|e| ReferenceError::Invalid(e.to_string()))?;
            s.q[j] = f.q[k];
            s.qd[j] = f.qd[k];
        }
        Ok(s)
    }

    /// Writes the file atomically (temporary file, fsync, rename).
    pub fn save(&self, path: &Path) -> Result<(), ReferenceError> {
        let io = |e: std::io::Error| ReferenceError::Io {
            path: path.display().to_string(),
            why: e.to_string(),
        };
        let text =
            serde_json::to_string(self).map_err(|e| ReferenceError::Invalid(e.to_string()))?;
        atomic_file::write(path, text.as_bytes()).map_err(io)
    }

    /// Reads a file and checks its schema version (not the robot: see [`Self::validate`]).
    pub fn load(path: &Path) -> Result<ReferenceMotion, ReferenceError> {
        let shown = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| ReferenceError::Io {
            path: shown.clone(),
            why: e.to_string(),
        })?;
        let value: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| ReferenceError::Format {
                path: shown.clone(),
                why: e.to_string(),
            })?;
        let version = value.get("schema_version").and_then(|v| v.as_u64());
        match version {
            Some(v) if v as u32 == SCHEMA_VERSION => {}
            Some(v) => return Err(ReferenceError::Version { found: v as u32 }),
            None => {
                return Err(ReferenceError::Format {
                    path: shown,
                    why: "no schema_version".into(),
                });
            }
        }
        serde_json::from_value(value).map_err(|e| ReferenceError::Format {
            path: shown,
            why: e.to_string(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> (RobotModel, ReferenceMotion) {
        let model = RobotModel::digit();
        let stand = model.standing_state();
        let states: Vec<KinematicState> = (0..50)
            .map(|i| {
                let mut s = stand.clone();
                s.root_pose.translation.vector.x = 0.01 * i as f64; // 0.5 m/s at 50 Hz
                let elbow = model.joint_index("right_elbow").unwrap();
                s.q[elbow] += 0.002 * i as f64;
                s
            })
            .collect();
        let mut r = ReferenceMotion::from_states(&model, 50.0, &states, &[]);
        r.fill_velocities();
        (model, r)
    }

    #[test]
    fn round_trips_through_a_file_and_velocities_are_consistent() {
        let (model, r) = sample();
        r.validate(&model).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("walk.ref.json");
        r.save(&path).unwrap();
        let back = ReferenceMotion::load(&path).unwrap();
        assert_eq!(back, r);
        let s = back.state(&model, 10).unwrap();
        assert!((s.root_linear_velocity.x - 0.5).abs() < 1e-9);
        let elbow = model.joint_index("right_elbow").unwrap();
        assert!((s.qd[elbow] - 0.1).abs() < 1e-9);
        assert!((r.duration() - 0.98).abs() < 1e-12);
    }

    #[test]
    fn bad_motions_and_files_are_refused_with_a_reason() {
        let (model, r) = sample();
        let mut nan = r.clone();
        nan.frames[3].q[0] = f64::NAN;
        assert!(
            nan.validate(&model)
                .unwrap_err()
                .to_string()
                .contains("frame 3")
        );
        let mut short = r.clone();
        short.frames.truncate(1);
        assert!(
            short
                .validate(&model)
                .unwrap_err()
                .to_string()
                .contains("at least 2 frames")
        );
        let mut unknown = r.clone();
        unknown.joint_names[0] = "tail".into();
        assert!(
            unknown
                .validate(&model)
                .unwrap_err()
                .to_string()
                .contains("unknown joint 'tail'")
        );
        let mut other = r.clone();
        other.robot = "cassie".into();
        assert!(other.validate(&model).is_err());
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("x.ref.json");
        std::fs::write(&path, "{\"schema_version\": 99}").unwrap();
        assert!(matches!(
            ReferenceMotion::load(&path),
            Err(ReferenceError::Version { found: 99 })
        ));
        std::fs::write(&path, "{\"schema_version\": 1, \"robot\": ").unwrap();
        assert!(matches!(
            ReferenceMotion::load(&path),
            Err(ReferenceError::Format { .. })
        ));
    }
}

/// The name of a reference file or skill for a prompt: lower-case ASCII words joined by
/// `_`, a leading "a person" dropped, at most 60 characters, `motion` when nothing is left
/// ("A person waves to a friend!" → `waves_to_a_friend`). The retarget node names its
/// files with it, the trainer node finds them with it, and skills are named with it.
pub fn slug(prompt: &str) -> String {
    let lower = prompt.to_ascii_lowercase();
    let mut words: Vec<&str> = lower
        .split(|c: char| !c.is_ascii_alphanumeric())
        .filter(|w| !w.is_empty())
        .collect();
    if words.len() > 2 && words[0] == "a" && words[1] == "person" {
        words.drain(..2);
    }
    let mut s = String::new();
    for w in words {
        if s.len() + w.len() + 1 > 60 {
            break;
        }
        if !s.is_empty() {
            s.push('_');
        }
        s.push_str(w);
    }
    if s.is_empty() { "motion".into() } else { s }
}

#[cfg(test)]
mod slug_tests {
    use super::slug;

    #[test]
    fn slugs() {
        assert_eq!(
            slug("a person walks forward slowly"),
            "walks_forward_slowly"
        );
        assert_eq!(slug("Wave to a friend!"), "wave_to_a_friend");
        assert_eq!(slug("   "), "motion");
        assert!(slug(&"very ".repeat(40)).len() <= 60);
    }
}
