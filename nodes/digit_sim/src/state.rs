//! Moving the rapier bodies to a given link configuration and reading joint coordinates back
//! from relative body poses.

use nalgebra::{DVector, Isometry3, Point3, Vector3};
use rapier3d::prelude::*;

use crate::frames::{from_pose, from_vec, joint_angle, rod_pose, to_pose, to_vec};
use crate::mechanism::Mechanism;
use crate::model::{DigitWorld, JointHandle, SimJoint};

/// Spatial velocity of a link: angular velocity and the velocity of the link frame's origin,
/// both in world axes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LinkTwist {
    /// Angular velocity (rad/s, world axes).
    pub angular: Vector3<f64>,
    /// Linear velocity of the link frame origin (m/s, world axes).
    pub linear: Vector3<f64>,
}

impl LinkTwist {
    /// Velocity of a world point rigidly attached to the link at `p`, given the link origin `o`.
    pub fn point_velocity(&self, o: &Point3<f64>, p: &Point3<f64>) -> Vector3<f64> {
        self.linear + self.angular.cross(&(p - o))
    }
}

impl DigitWorld {
    /// Places every body at the given link poses and velocities (world frame), zeroes
    /// applied forces and the joints' accumulated impulses.
    pub fn set_link_states(
        &mut self,
        mech: &Mechanism,
        poses: &[Isometry3<f64>],
        twists: &[LinkTwist],
    ) {
        for (b, link) in self.body_link.iter().enumerate() {
            let Some(li) = *link else { continue };
            let pose = poses[li];
            let tw = twists[li];
            let com_world = pose * Point3::from(from_vec(self.body_mass[b].local_com));
            let rb = &mut self.physics.bodies[self.bodies[b]];
            rb.set_position(to_pose(&pose), true);
            let v = tw.point_velocity(&Point3::from(pose.translation.vector), &com_world);
            rb.set_vels(
                RigidBodyVelocity {
                    linvel: to_vec(&v),
                    angvel: to_vec(&tw.angular),
                },
                true,
            );
            rb.reset_forces(false);
            rb.reset_torques(false);
        }
        for (r, rod) in self.rods.iter().zip(&mech.rods) {
            let Some(body) = r.body else {
                continue; // a distance spring: nothing to place
            };
            let a = poses[rod.link_a] * rod.anchor_a;
            let b = poses[rod.link_b] * rod.anchor_b;
            let va = twists[rod.link_a]
                .point_velocity(&Point3::from(poses[rod.link_a].translation.vector), &a);
            let vb = twists[rod.link_b]
                .point_velocity(&Point3::from(poses[rod.link_b].translation.vector), &b);
            let d = b - a;
            // Rod angular velocity perpendicular to its axis, from its end velocities.
            let w = d.cross(&(vb - va)) / d.norm_squared().max(1e-12);
            let pose = rod_pose(&a, &b);
            let com = pose * Point3::from(from_vec(self.body_mass[body].local_com));
            let rb = &mut self.physics.bodies[self.bodies[body]];
            rb.set_position(to_pose(&pose), true);
            let v = va + w.cross(&(com - a));
            rb.set_vels(
                RigidBodyVelocity {
                    linvel: to_vec(&v),
                    angvel: to_vec(&w),
                },
                true,
            );
            rb.reset_forces(false);
            rb.reset_torques(false);
        }
        for (_, j) in self.physics.impulse_joints.iter_mut() {
            j.impulses = Default::default();
        }
        self.place_multibodies();
        // Linkage solves start from the standing pose again, so an episode does not depend on
        // the previous one's last targets (bit for bit).
        for (t, l) in self.linkage_targets.iter_mut().zip(&self.linkages) {
            t.clone_from(&l.rest_passive);
        }
    }

    /// Moves each multibody to the placed bodies: its joint coordinates and velocities are read
    /// from the bodies' relative poses and velocities (as [`DigitWorld::read_joints`] reads them), its
    /// floating base from the root body, and the link bodies are then placed from them.
    fn place_multibodies(&mut self) {
        let mut moved = Vec::new();
        let root_vels = *self.physics.bodies[self.bodies[self.root_body]].vels();
        for j in &self.joints {
            let JointHandle::Multibody(h) = j.handle else {
                continue;
            };
            let (q, qd) = self.joint_reading(j);
            let Some((mb, link)) = self.physics.multibody_joints.get_mut(h) else {
                continue;
            };
            let l = mb.link(link).expect("a joint's link is in its multibody");
            if l.joint().ndofs() != 1 {
                continue; // welded
            }
            let dof = l.assembly_id();
            let mut disp = vec![0.0; mb.ndofs()];
            // The hinge's coordinate is its rotation about x (the first angular slot).
            disp[dof] = q as f32 - l.joint().coords()[3];
            mb.apply_displacements(&disp);
            let mut v = mb.generalized_velocity_mut();
            v[dof] = qd as f32;
            for k in 0..3 {
                v[k] = root_vels.linvel[k];
                v[3 + k] = root_vels.angvel[k];
            }
            if !moved.contains(&h) {
                moved.push(h);
            }
        }
        for h in moved {
            if let Some((mb, _)) = self.physics.multibody_joints.get_mut(h) {
                mb.forward_kinematics(&self.physics.bodies, true);
                mb.update_rigid_bodies(&mut self.physics.bodies, true);
            }
        }
    }

    /// A tree joint's angle and rate, from its two bodies' relative pose and angular velocity
    /// about the hinge axis.
    fn joint_reading(&self, j: &SimJoint) -> (f64, f64) {
        let b1 = &self.physics.bodies[self.bodies[j.body1]];
        let b2 = &self.physics.bodies[self.bodies[j.body2]];
        let (p1, p2) = (from_pose(b1.position()), from_pose(b2.position()));
        let q = joint_angle(&p1, &j.frame1, &p2, &j.frame2);
        let axis = (p1 * j.frame1).rotation * Vector3::x();
        let qd = (from_vec(b2.angvel()) - from_vec(b1.angvel())).dot(&axis);
        (q, qd)
    }

    /// World pose of a link.
    pub fn link_pose(&self, link: usize) -> Isometry3<f64> {
        let (b, in_body) = self.link_body[link];
        self.body_pose(b) * in_body
    }

    /// World twist of a link (angular velocity, velocity of the link origin).
    pub fn link_twist(&self, link: usize) -> LinkTwist {
        let (b, in_body) = self.link_body[link];
        let rb = &self.physics.bodies[self.bodies[b]];
        let body_pose = from_pose(rb.position());
        let pose = body_pose * in_body;
        let w = from_vec(rb.angvel());
        let com = (body_pose * Point3::from(from_vec(self.body_mass[b].local_com))).coords;
        let v = from_vec(rb.linvel()) + w.cross(&(pose.translation.vector - com));
        LinkTwist {
            angular: w,
            linear: v,
        }
    }

    /// Reads each tree joint's position and velocity into the state slots of `q`, `qd`.
    pub fn read_joints(&self, mech: &Mechanism, q: &mut [f64], qd: &mut [f64]) {
        for &(s, rest) in &mech.locked {
            q[s] = rest;
            qd[s] = 0.0;
        }
        for (j, mj) in self.joints.iter().zip(&mech.joints) {
            (q[mj.state_index], qd[mj.state_index]) = self.joint_reading(j);
        }
        // Motors of coupled linkages: their angles close the loops at the simulated passive
        // joints (warm-started from the last readback), their velocities are G ṗ.
        for l in &mech.linkages {
            let p: Vec<f64> = l.passive.iter().map(|j| q[j.slot]).collect();
            let pd = DVector::from_iterator(p.len(), l.passive.iter().map(|j| qd[j.slot]));
            let mut a: Vec<f64> = l.rods.iter().map(|r| q[r.motor_slot]).collect();
            if !a.iter().all(|v| v.is_finite()) {
                a.iter_mut().for_each(|v| *v = 0.0);
            }
            l.motors_from_passive(&p, &mut a);
            let ad = l.motor_jacobian(&a, &p) * pd;
            for (i, r) in l.rods.iter().enumerate() {
                q[r.motor_slot] = a[i];
                qd[r.motor_slot] = ad[i];
            }
        }
    }

    /// Whether every body pose and velocity is finite and within the given speed bounds.
    pub fn bodies_sane(&self, max_linear: f64, max_angular: f64) -> bool {
        self.bodies.iter().all(|&h| {
            let rb = &self.physics.bodies[h];
            let p = rb.position();
            let v = rb.linvel();
            let w = rb.angvel();
            p.translation.is_finite()
                && p.rotation.is_finite()
                && v.is_finite()
                && w.is_finite()
                && (v.length() as f64) <= max_linear
                && (w.length() as f64) <= max_angular
        })
    }

    /// Applies an external force (N, world) at the centre of mass of a link's body; rapier
    /// keeps it until [`DigitWorld::clear_forces`].
    pub fn add_force(&mut self, link: usize, force: Vector3<f64>) {
        let b = self.link_body[link].0;
        self.physics.bodies[self.bodies[b]].add_force(to_vec(&force), true);
    }

    /// Applies an external torque (N·m, world) to a link's body; rapier keeps it until
    /// [`DigitWorld::clear_forces`].
    pub fn add_torque(&mut self, link: usize, torque: Vector3<f64>) {
        let b = self.link_body[link].0;
        self.physics.bodies[self.bodies[b]].add_torque(to_vec(&torque), true);
    }

    /// Removes all external forces and torques (explicit PD torques are re-applied each step).
    pub fn clear_forces(&mut self) {
        for &h in &self.bodies {
            let rb = &mut self.physics.bodies[h];
            rb.reset_forces(false);
            rb.reset_torques(false);
        }
    }
}
