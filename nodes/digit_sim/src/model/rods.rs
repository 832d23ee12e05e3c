//! The loop-closing rods: a body between two ball joints, or a stiff distance spring
//! ([`RodModel`]); parallelogram rods as a lock on their end bodies' relative rotation.

use nalgebra::{Isometry3, Translation3};
use rapier3d::prelude::*;

use super::{Build, SimRod};
use crate::config::RodModel;
use crate::frames::{rod_pose, to_pose, to_vec, x_to};
use crate::mechanism::MechRod;

impl Build<'_> {
    /// Inserts every rod of the mechanism, in its order: body frame at end A, x along the
    /// rod; or a stiff distance spring.
    pub(super) fn insert_rods(&mut self) -> Vec<SimRod> {
        let mech = self.mech;
        let mut rods = Vec::new();
        for rod in &mech.rods {
            let (ba, pa) = self.link_body[rod.link_a];
            let (bb, pb) = self.link_body[rod.link_b];
            let anchor_a = pa * rod.anchor_a;
            let anchor_b = pb * rod.anchor_b;
            if let RodModel::DistanceSpring { stiffness, damping } = self.cfg.rods {
                // One coupled linear row between the two anchors, driven to the rod length by
                // an implicit spring (the "stiff virtual spring" of the paper's IsaacGym
                // model); the rod's mass is left out (0.08–0.18 kg).
                let j = GenericJointBuilder::new(JointAxesMask::empty())
                    .coupled_axes(JointAxesMask::LIN_AXES)
                    .local_anchor1(to_vec(&anchor_a.coords))
                    .local_anchor2(to_vec(&anchor_b.coords))
                    .motor_model(JointAxis::LinX, MotorModel::ForceBased)
                    .set_motor(
                        JointAxis::LinX,
                        rod.length as f32,
                        0.0,
                        stiffness as f32,
                        damping as f32,
                    )
                    .contacts_enabled(false)
                    .build();
                self.physics
                    .insert_impulse_joint(self.bodies[ba], self.bodies[bb], j);
                rods.push(SimRod {
                    body: None,
                    length: rod.length,
                    end_a: (ba, anchor_a),
                    end_b: (bb, anchor_b),
                });
                continue;
            }
            let body = self.insert_rod_body(rod);
            let ja = SphericalJointBuilder::new()
                .local_anchor1(to_vec(&anchor_a.coords))
                .local_anchor2(Vector::ZERO)
                .contacts_enabled(false);
            let jb = SphericalJointBuilder::new()
                .local_anchor1(to_vec(&anchor_b.coords))
                .local_anchor2(Vector::new(rod.length as f32, 0.0, 0.0))
                .contacts_enabled(false);
            self.physics
                .insert_impulse_joint(self.bodies[ba], self.bodies[body], ja);
            self.physics
                .insert_impulse_joint(self.bodies[bb], self.bodies[body], jb);
            rods.push(SimRod {
                body: Some(body),
                length: rod.length,
                end_a: (ba, anchor_a),
                end_b: (bb, anchor_b),
            });
        }
        rods
    }

    /// Inserts the body of one rod between its ends' build positions; returns its index.
    fn insert_rod_body(&mut self, rod: &MechRod) -> usize {
        let (cfg, l) = (self.cfg, rod.length);
        let a = self.link_poses[rod.link_a] * rod.anchor_a;
        let b = self.link_poses[rod.link_b] * rod.anchor_b;
        let pose = rod_pose(&a, &b);
        let perp = rod.mass * l * l / 12.0 + cfg.rod_inertia;
        let axial = cfg.rod_inertia.max(1e-5);
        let mprops = MassProperties::new(
            Vector::new((l / 2.0) as f32, 0.0, 0.0),
            rod.mass as f32,
            Vector::new(axial as f32, perp as f32, perp as f32),
        );
        let rb = RigidBodyBuilder::dynamic()
            .pose(to_pose(&pose))
            .additional_mass_properties(mprops)
            .can_sleep(false)
            // The spin about the rod axis is free: damp it so it cannot wind up.
            .angular_damping(0.5)
            .build();
        let body = self.bodies.len();
        self.bodies.push(self.physics.insert_body(rb));
        self.body_mass.push(mprops);
        body
    }

    /// Parallelogram rods as a lock on the relative rotation of their end bodies about the
    /// parallelogram axis, at the relative rotation of the build pose.
    pub(super) fn insert_angle_locks(&mut self) -> Vec<SimRod> {
        let mut rods = Vec::new();
        for lock in &self.mech.angle_locks {
            let (ba, pa) = self.link_body[lock.link_a];
            let (bb, pb) = self.link_body[lock.link_b];
            let body_pose = |b: usize| {
                let link = self.body_link[b].expect("group bodies carry a link");
                self.link_poses[link]
            };
            let frame1 = Isometry3::from_parts(
                Translation3::from((pa * lock.anchor_a).coords),
                x_to(&(pa.rotation * lock.axis.into_inner())),
            );
            let frame2 = body_pose(bb).inverse() * body_pose(ba) * frame1;
            let j = GenericJointBuilder::new(JointAxesMask::ANG_X)
                .local_frame1(to_pose(&frame1))
                .local_frame2(to_pose(&frame2))
                .contacts_enabled(false)
                .build();
            self.physics
                .insert_impulse_joint(self.bodies[ba], self.bodies[bb], j);
            rods.push(SimRod {
                body: None,
                length: lock.length,
                end_a: (ba, pa * lock.anchor_a),
                end_b: (bb, pb * lock.anchor_b),
            });
        }
        rods
    }
}
