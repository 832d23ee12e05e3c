//! PD control of the motors through rapier's joint motors.
//!
//! Each motor joint carries an implicit spring–damper (`MotorModel::ForceBased`): the torque
//! `kp (q* − q) − (kd + damping) q̇` is solved inside the constraint solver with the new
//! velocity, so high gains stay stable at 2 ms, and the motor impulse is clamped to the
//! URDF effort limit in every substep.

use rapier3d::prelude::*;

use crate::config::{Gains, SimConfig};
use crate::error::SimError;
use crate::mechanism::{JointDrive, Mechanism};
use crate::model::{DigitWorld, JointHandle};

/// Per-motor control data, in motor order.
#[derive(Clone, Debug)]
pub struct MotorTable {
    /// Tree-joint index (into `Mechanism::joints`) of each motor; `None` for a motor driving
    /// a crank linkage solved in joint coordinates (its targets go through the linkage).
    pub joint: Vec<Option<usize>>,
    /// Kinematic-state slot of each motor.
    pub state_index: Vec<usize>,
    /// Position gain (N·m/rad).
    pub kp: Vec<f64>,
    /// Velocity gain including joint damping (N·m·s/rad).
    pub kd: Vec<f64>,
    /// Torque limit (N·m).
    pub effort: Vec<f64>,
    /// Position limits (rad) targets are clamped to.
    pub limits: Vec<(f64, f64)>,
}

impl MotorTable {
    /// Collects the motors of a mechanism with the configured gains.
    pub fn new(mech: &Mechanism, cfg: &SimConfig) -> Self {
        let n = mech.motor_names.len();
        let mut t = Self {
            joint: vec![None; n],
            state_index: vec![0; n],
            kp: vec![0.0; n],
            kd: vec![0.0; n],
            effort: vec![0.0; n],
            limits: vec![(f64::NEG_INFINITY, f64::INFINITY); n],
        };
        let gains = |m: usize| cfg.pd.gains_for(&mech.motor_names[m]);
        for (ji, j) in mech.joints.iter().enumerate() {
            if let JointDrive::Motor(m) = j.drive {
                t.joint[m] = Some(ji);
                let limits = j.limits.unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
                t.set(m, gains(m), j.state_index, j.damping, j.effort, limits);
            }
        }
        // Motors of crank linkages: their joints were welded away; targets go through the
        // linkage (`joint` stays `None`).
        for r in mech.linkages.iter().flat_map(|l| &l.rods) {
            let m = r.motor;
            t.set(m, gains(m), r.motor_slot, r.damping, r.effort, r.limits);
        }
        t
    }

    /// One motor's row: state slot, the configured gains plus the joint's damping, torque
    /// and position limits.
    fn set(
        &mut self,
        m: usize,
        gains: Gains,
        slot: usize,
        damping: f64,
        effort: f64,
        limits: (f64, f64),
    ) {
        self.state_index[m] = slot;
        self.kp[m] = gains.kp;
        self.kd[m] = gains.kd + damping;
        self.effort[m] = effort;
        self.limits[m] = limits;
    }

    /// Number of motors.
    pub fn len(&self) -> usize {
        self.joint.len()
    }

    /// Whether there are no motors.
    pub fn is_empty(&self) -> bool {
        self.joint.is_empty()
    }

    /// The torques the PD law asks for at the given state and targets, clamped to the limits
    /// (an estimate of the applied torque, evaluated at the start of a step).
    pub fn torques(&self, targets: &[f64], q: &[f64], qd: &[f64], out: &mut [f64]) {
        for m in 0..self.len() {
            let s = self.state_index[m];
            let tau = self.kp[m] * (targets[m] - q[s]) - self.kd[m] * qd[s];
            out[m] = tau.clamp(-self.effort[m], self.effort[m]);
        }
    }
}

impl DigitWorld {
    /// Sets the motor position targets (rad, motor order), clamped to the joint limits.
    pub fn set_motor_targets(
        &mut self,
        motors: &MotorTable,
        targets: &[f64],
    ) -> Result<(), SimError> {
        if targets.len() != motors.len() {
            return Err(SimError::Dimension {
                what: "motor targets",
                expected: motors.len(),
                got: targets.len(),
            });
        }
        let clamped = |m: usize| {
            let (lo, hi) = motors.limits[m];
            // A NaN target would poison the solver: hold zero deflection instead.
            if targets[m].is_finite() {
                targets[m].clamp(lo, hi)
            } else {
                0.0
            }
        };
        for m in 0..targets.len() {
            let t = clamped(m);
            if let Some(pd) = &mut self.explicit_pd {
                let slot = pd.slot_of_motor[m];
                pd.target[slot] = t;
                continue;
            }
            if let Some(ji) = motors.joint[m] {
                self.set_joint_target(ji, t);
            }
        }
        for li in 0..self.linkages.len() {
            let linkage = &self.linkages[li];
            let a: Vec<f64> = linkage.rods.iter().map(|r| clamped(r.motor)).collect();
            let p = &mut self.linkage_targets[li];
            // Warm-started from the last targets; an unreachable target keeps the best fit.
            linkage.passive_from_motors(&a, p);
            let joints: Vec<(usize, f64)> = linkage
                .passive
                .iter()
                .zip(p.iter_mut())
                .map(|(j, q)| {
                    if !q.is_finite() {
                        *q = 0.0;
                    }
                    (j.joint, q.clamp(j.limits.0, j.limits.1))
                })
                .collect();
            for (ji, t) in joints {
                self.set_joint_target(ji, t);
            }
        }
        Ok(())
    }

    /// Sets the motors' target velocities (rad/s, motor order), the feed-forward of the PD law
    /// `kp (q* − q) + kd (q̇* − q̇)`: without it the damping opposes every commanded motion.
    /// Motors of crank linkages keep a zero target velocity (their joints are the linkage's).
    pub fn set_motor_velocities(&mut self, motors: &MotorTable, velocities: &[f64]) {
        for (m, &v) in velocities.iter().enumerate().take(motors.len()) {
            let (Some(ji), None) = (motors.joint[m], &self.explicit_pd) else {
                continue;
            };
            if let Some(j) = self.joint_data_mut(ji) {
                j.motors[JointAxis::AngX as usize].target_vel =
                    if v.is_finite() { v as f32 } else { 0.0 };
            }
        }
    }

    fn set_joint_target(&mut self, joint: usize, target: f64) {
        if let Some(j) = self.joint_data_mut(joint) {
            j.motors[JointAxis::AngX as usize].target_pos = target as f32;
        }
    }

    /// The rapier description (motors, limits) of a tree joint, impulse or multibody.
    fn joint_data_mut(&mut self, joint: usize) -> Option<&mut GenericJoint> {
        match self.joints[joint].handle {
            JointHandle::Impulse(h) => self
                .physics
                .impulse_joints
                .get_mut(h, false)
                .map(|j| &mut j.data),
            JointHandle::Multibody(h) => {
                let (mb, link) = self.physics.multibody_joints.get_mut(h)?;
                mb.link_mut(link).map(|l| &mut l.joint.data)
            }
        }
    }
}
