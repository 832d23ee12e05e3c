//! PD and damping torques computed outside the solver ([`PdMode::ExplicitTorque`]).

use nalgebra::Vector3;

use super::DigitWorld;
#[cfg(doc)]
use crate::config::PdMode;
use crate::config::SimConfig;
use crate::frames::{from_pose, from_vec, joint_angle, to_vec};
use crate::mechanism::{JointDrive, Mechanism};

/// Joint torques computed outside the solver, once per physics step.
#[derive(Clone, Debug, Default)]
pub struct ExplicitPd {
    /// Tree-joint index of each driven joint.
    pub joints: Vec<usize>,
    /// Position gain (N·m/rad); 0 for damping-only joints.
    pub kp: Vec<f64>,
    /// Velocity gain including joint damping (N·m·s/rad).
    pub kd: Vec<f64>,
    /// Torque limit (N·m).
    pub effort: Vec<f64>,
    /// Position target (rad).
    pub target: Vec<f64>,
    /// For each motor (motor order), its slot in these vectors.
    pub slot_of_motor: Vec<usize>,
}

impl ExplicitPd {
    /// The driven joints of a mechanism: every motor, and every damped passive joint.
    pub(super) fn for_mechanism(mech: &Mechanism, cfg: &SimConfig) -> Self {
        let mut e = ExplicitPd {
            slot_of_motor: vec![0; mech.motor_names.len()],
            ..Default::default()
        };
        for (ji, j) in mech.joints.iter().enumerate() {
            let (kp, kd, effort) = match j.drive {
                JointDrive::Motor(m) => {
                    let g = cfg.pd.gains_for(&mech.motor_names[m]);
                    e.slot_of_motor[m] = e.joints.len();
                    (g.kp, g.kd + j.damping, j.effort)
                }
                JointDrive::Passive if j.damping > 0.0 => (0.0, j.damping, f64::INFINITY),
                _ => continue,
            };
            e.joints.push(ji);
            e.kp.push(kp);
            e.kd.push(kd);
            e.effort.push(effort);
            e.target.push(0.0);
        }
        e
    }
}

impl DigitWorld {
    /// Sets this step's explicit PD torques on the bodies (replacing last step's torques).
    pub(super) fn apply_explicit_pd(&mut self) {
        let Some(pd) = &self.explicit_pd else { return };
        for &h in &self.bodies {
            self.physics.bodies[h].reset_torques(false);
        }
        for (k, &ji) in pd.joints.iter().enumerate() {
            let j = &self.joints[ji];
            let b1 = &self.physics.bodies[self.bodies[j.body1]];
            let b2 = &self.physics.bodies[self.bodies[j.body2]];
            let p1 = from_pose(b1.position());
            let p2 = from_pose(b2.position());
            let axis = (p1 * j.frame1).rotation * Vector3::x();
            let qd = (from_vec(b2.angvel()) - from_vec(b1.angvel())).dot(&axis);
            let q = joint_angle(&p1, &j.frame1, &p2, &j.frame2);
            let tau =
                (pd.kp[k] * (pd.target[k] - q) - pd.kd[k] * qd).clamp(-pd.effort[k], pd.effort[k]);
            let t = to_vec(&(axis * tau));
            self.physics.bodies[self.bodies[j.body2]].add_torque(t, false);
            self.physics.bodies[self.bodies[j.body1]].add_torque(-t, false);
        }
    }
}
