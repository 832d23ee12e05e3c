//! The tree joints: hinges about each joint's axis (x of its joint frames), driven by
//! implicit force-based motors clamped to the effort limit, or welded (locked springs).

use nalgebra::{Isometry3, Translation3};
use rapier3d::prelude::*;

use super::{Build, JointHandle, SimJoint};
use crate::config::{Articulation, PdMode, SimConfig, SpringModel};
use crate::frames::{to_pose, x_to};
use crate::mechanism::{JointDrive, MechJoint, Mechanism};

impl Build<'_> {
    /// Inserts every tree joint, in the mechanism's joint order.
    pub(super) fn insert_tree_joints(&mut self) -> Vec<SimJoint> {
        let mech = self.mech;
        let mut joints = Vec::new();
        for j in &mech.joints {
            let (b1, p1) = self.link_body[j.parent];
            let (b2, p2) = self.link_body[j.child];
            let align = Isometry3::from_parts(Translation3::identity(), x_to(&j.axis));
            let frame1 = p1 * j.origin * align;
            let frame2 = p2 * align;
            let joint = tree_joint(j, &frame1, &frame2, mech, self.cfg).build();
            let (h1, h2) = (self.bodies[b1], self.bodies[b2]);
            let handle = match self.cfg.articulation {
                Articulation::ImpulseJoints => {
                    JointHandle::Impulse(self.physics.insert_impulse_joint(h1, h2, joint))
                }
                // The mechanism's joints form a tree rooted at the pelvis, so every child body
                // gets exactly one parent and the insertion cannot close a loop.
                Articulation::Multibody => JointHandle::Multibody(
                    self.physics
                        .multibody_joints
                        .insert(h1, h2, joint, true)
                        .expect("the mechanism's joints form a tree"),
                ),
            };
            joints.push(SimJoint {
                handle,
                body1: b1,
                body2: b2,
                frame1,
                frame2,
            });
        }
        joints
    }
}

/// The rapier joint of one tree joint between its two joint frames: its drive and, where the
/// configuration asks for them, its limits.
fn tree_joint(
    j: &MechJoint,
    frame1: &Isometry3<f64>,
    frame2: &Isometry3<f64>,
    mech: &Mechanism,
    cfg: &SimConfig,
) -> GenericJointBuilder {
    let welded = matches!(j.drive, JointDrive::Spring { .. }) && cfg.springs == SpringModel::Locked;
    let mask = if welded {
        JointAxesMask::LOCKED_FIXED_AXES
    } else {
        JointAxesMask::LOCKED_REVOLUTE_AXES
    };
    let builder = GenericJointBuilder::new(mask)
        .local_frame1(to_pose(frame1))
        .local_frame2(to_pose(frame2))
        .contacts_enabled(false);
    let mut builder = with_drive(builder, j, mech, cfg);
    let want_limits = match j.drive {
        JointDrive::Motor(_) | JointDrive::Linkage { .. } => cfg.motor_joint_limits,
        _ => cfg.passive_joint_limits,
    };
    if let (Some((lo, hi)), false, true) = (j.limits, welded, want_limits) {
        builder = builder.limits(JointAxis::AngX, [lo as f32, hi as f32]);
    }
    builder
}

/// Adds the joint's motor: PD toward the target for motors and linkage joints, a spring's
/// stiffness, or the joint damping. With explicit-torque PD, motors and passive joints get
/// no rapier motor (their torques are applied to the bodies); a welded spring none either.
fn with_drive(
    builder: GenericJointBuilder,
    j: &MechJoint,
    mech: &Mechanism,
    cfg: &SimConfig,
) -> GenericJointBuilder {
    let explicit = cfg.pd_mode == PdMode::ExplicitTorque;
    match j.drive {
        JointDrive::Motor(_) if explicit => builder,
        JointDrive::Passive if explicit => builder,
        JointDrive::Motor(m) => {
            let gains = cfg.pd.gains_for(&mech.motor_names[m]);
            builder
                .motor_model(JointAxis::AngX, MotorModel::ForceBased)
                .set_motor(
                    JointAxis::AngX,
                    0.0,
                    0.0,
                    gains.kp as f32,
                    (gains.kd + j.damping) as f32,
                )
                .motor_max_force(JointAxis::AngX, j.effort.min(1e9) as f32)
        }
        JointDrive::Spring { stiffness, rest } => match cfg.springs {
            SpringModel::Pd => builder
                .motor_model(JointAxis::AngX, MotorModel::ForceBased)
                .set_motor(
                    JointAxis::AngX,
                    rest as f32,
                    0.0,
                    stiffness as f32,
                    j.damping.max(1.0) as f32,
                ),
            SpringModel::Locked => builder,
        },
        JointDrive::Linkage { kp, kd, .. } => builder
            .motor_model(JointAxis::AngX, MotorModel::ForceBased)
            .set_motor(JointAxis::AngX, 0.0, 0.0, kp as f32, kd as f32)
            .motor_max_force(JointAxis::AngX, j.effort.min(1e9) as f32),
        JointDrive::Passive if j.damping > 0.0 => builder
            .motor_model(JointAxis::AngX, MotorModel::ForceBased)
            .set_motor(JointAxis::AngX, 0.0, 0.0, 0.0, j.damping as f32),
        JointDrive::Passive => builder,
    }
}
