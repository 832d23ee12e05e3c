//! PD control of the motors through rapier's joint motors.
//!
//! Each motor joint carries an implicit spring–damper (`MotorModel::ForceBased`): the torque
//! `kp (q* − q) − (kd + damping) q̇` is solved inside the constraint solver with the new
//! velocity, so high gains stay stable at 2 ms, and the motor impulse is clamped to the
//! URDF effort limit in every substep.

use rapier3d::prelude::*;

use crate::config::SimConfig;
use crate::error::SimError;
use crate::mechanism::{JointDrive, Mechanism};
use crate::model::DigitWorld;

/// Per-motor control data, in motor order.
#[derive(Clone, Debug)]
pub struct MotorTable {
    /// Tree-joint index (into `Mechanism::joints`) of each motor.
    pub joint: Vec<usize>,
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
            joint: vec![0; n],
            state_index: vec![0; n],
            kp: vec![0.0; n],
            kd: vec![0.0; n],
            effort: vec![0.0; n],
            limits: vec![(f64::NEG_INFINITY, f64::INFINITY); n],
        };
        for (ji, j) in mech.joints.iter().enumerate() {
            if let JointDrive::Motor(m) = j.drive {
                let g = cfg.pd.gains_for(&mech.motor_names[m]);
                t.joint[m] = ji;
                t.state_index[m] = j.state_index;
                t.kp[m] = g.kp;
                t.kd[m] = g.kd + j.damping;
                t.effort[m] = j.effort;
                t.limits[m] = j.limits.unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
            }
        }
        t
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
        for (m, &t) in targets.iter().enumerate() {
            let (lo, hi) = motors.limits[m];
            // A NaN target would poison the solver: hold zero deflection instead.
            let t = if t.is_finite() { t.clamp(lo, hi) } else { 0.0 };
            if let Some(pd) = &mut self.explicit_pd {
                let slot = pd.slot_of_motor[m];
                pd.target[slot] = t;
                continue;
            }
            let h = self.joints[motors.joint[m]].handle;
            if let Some(j) = self.physics.impulse_joints.get_mut(h, false) {
                j.data.motors[JointAxis::AngX as usize].target_pos = t as f32;
            }
        }
        Ok(())
    }
}
