//! Applying a loop file to a model: its loops resolved against the links, and the joint
//! roles, springs, armature and standing pose it names.

use nalgebra::Vector3;

use super::RobotModel;
use crate::error::ModelError;
use crate::loops::{LOOP_FILE_SCHEMA_VERSION, LoopConstraint, LoopFile};

fn bad(m: String) -> ModelError {
    ModelError::BadLoopFile(m)
}

impl RobotModel {
    /// Applies a parsed loop file: loops, joint roles, springs, armature and standing pose.
    pub fn with_loop_file(mut self, file: LoopFile) -> Result<Self, ModelError> {
        if file.schema_version != LOOP_FILE_SCHEMA_VERSION {
            return Err(bad(format!(
                "schema_version {} is not supported (expected {LOOP_FILE_SCHEMA_VERSION})",
                file.schema_version
            )));
        }
        let loops = self.resolve_loops(&file)?;
        self.set_motors(&file)?;
        for (name, s) in &file.springs {
            let j = self.movable(name, "springs")?;
            self.joints[j].spring_stiffness = s.stiffness;
            self.joints[j].spring_rest = s.rest;
        }
        for (name, a) in &file.armature {
            let j = self.movable(name, "armature")?;
            self.joints[j].armature = *a;
        }
        self.set_observation_roles(&file)?;
        self.standing_pose = file
            .standing_pose
            .iter()
            .map(|(n, &q)| Ok((self.movable(n, "standing_pose")?, q)))
            .collect::<Result<_, ModelError>>()?;
        self.loops = loops;
        self.loop_file = Some(file);
        Ok(self)
    }

    /// The link named `n` in the file's `what`.
    fn named_link(&self, n: &str, what: &str) -> Result<usize, ModelError> {
        self.link_index(n)
            .map_err(|_| bad(format!("{what} names unknown link `{n}`")))
    }

    /// The movable joint named `n` in the file's `what`.
    fn movable(&self, n: &str, what: &str) -> Result<usize, ModelError> {
        let j = self
            .joint_index(n)
            .map_err(|_| bad(format!("{what} names unknown joint `{n}`")))?;
        if self.joints[j].is_movable() {
            Ok(j)
        } else {
            Err(bad(format!("{what} names fixed joint `{n}`")))
        }
    }

    /// The file's rods against this model's links; fails on a bad length or mass.
    fn resolve_loops(&self, file: &LoopFile) -> Result<Vec<LoopConstraint>, ModelError> {
        let mut loops = Vec::with_capacity(file.loops.len());
        for l in &file.loops {
            let what = format!("loop `{}`", l.name);
            if !(l.length.is_finite() && l.length > 0.0) {
                return Err(bad(format!("{what} has length {} (must be > 0)", l.length)));
            }
            if !(l.mass.is_finite() && l.mass >= 0.0) {
                return Err(bad(format!("{what} has mass {} (must be ≥ 0)", l.mass)));
            }
            loops.push(LoopConstraint {
                name: l.name.clone(),
                body_a: self.named_link(&l.body_a, &what)?,
                point_a: Vector3::from(l.point_a),
                body_b: self.named_link(&l.body_b, &what)?,
                point_b: Vector3::from(l.point_b),
                length: l.length,
                mass: l.mass,
            });
        }
        Ok(loops)
    }

    /// The file's motors (when it lists them) and, from them, the passive joints.
    fn set_motors(&mut self, file: &LoopFile) -> Result<(), ModelError> {
        if let Some(motors) = &file.motors {
            let motors: Vec<usize> = motors
                .iter()
                .map(|n| self.movable(n, "motors"))
                .collect::<Result<_, _>>()?;
            for j in &mut self.joints {
                j.is_motor = motors.contains(&j.index);
            }
            self.motors = motors;
        }
        self.passive = self
            .joints
            .iter()
            .filter(|j| j.is_movable() && !j.is_motor)
            .map(|j| j.index)
            .collect();
        Ok(())
    }

    /// Observed joints (default: the motors), end effectors (default: kept) and the joints
    /// closing the loops sets (default: the passive joints without a spring).
    fn set_observation_roles(&mut self, file: &LoopFile) -> Result<(), ModelError> {
        self.observed = match &file.observed_joints {
            Some(names) => names
                .iter()
                .map(|n| self.movable(n, "observed_joints"))
                .collect::<Result<_, _>>()?,
            None => self.motors.clone(),
        };
        if let Some(names) = &file.end_effectors {
            self.end_effectors = names
                .iter()
                .map(|n| self.named_link(n, "end_effectors"))
                .collect::<Result<_, _>>()?;
        }
        self.solved_joints = match &file.solved_joints {
            Some(names) => names
                .iter()
                .map(|n| self.movable(n, "solved_joints"))
                .collect::<Result<_, _>>()?,
            None => self
                .passive
                .iter()
                .copied()
                .filter(|&j| self.joints[j].spring_stiffness == 0.0)
                .collect(),
        };
        Ok(())
    }
}
