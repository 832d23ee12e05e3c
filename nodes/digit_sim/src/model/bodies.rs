//! One rigid body per link group (links welded by fixed joints), with the group's summed mass
//! properties and the extra inertia that stands in for armature.

use nalgebra::{Isometry3, Matrix3, Vector3};
use rapier3d::prelude::*;

use super::Build;
use crate::error::SimError;
use crate::frames::{to_mat, to_pose, to_vec};
use crate::mechanism::Mechanism;

/// For each link, its group's dense body index and the link pose in the group body; for each
/// group body, the link whose frame is the body frame.
pub(super) type LinkGroups = (Vec<(usize, Isometry3<f64>)>, Vec<Option<usize>>);

/// Numbers the link groups densely, in link order.
pub(super) fn link_groups(mech: &Mechanism) -> LinkGroups {
    let link_body_raw = mech.body_of_links();
    let mut group_of_link = vec![usize::MAX; mech.links.len()];
    let mut body_link = Vec::new();
    for (i, (carrier, _)) in link_body_raw.iter().enumerate() {
        if *carrier == i {
            group_of_link[i] = body_link.len();
            body_link.push(Some(i));
        }
    }
    let link_body: Vec<(usize, Isometry3<f64>)> = link_body_raw
        .iter()
        .map(|(c, p)| (group_of_link[*c], *p))
        .collect();
    (link_body, body_link)
}

impl Build<'_> {
    /// Extra inertia per group body: an armature substitute on each joint's child.
    fn extra_inertia(&self) -> Vec<Matrix3<f64>> {
        let (mech, cfg) = (self.mech, self.cfg);
        let mut extra_inertia = vec![Matrix3::<f64>::zeros(); self.body_link.len()];
        for j in &mech.joints {
            let (b, pose) = self.link_body[j.child];
            let axis_body = pose.rotation
                * (j.origin.rotation.inverse() * j.origin.rotation)
                * j.axis.into_inner();
            let iso = Matrix3::identity() * cfg.armature_inertia;
            let along = axis_body * axis_body.transpose() * j.armature;
            extra_inertia[b] += if cfg.use_model_armature && j.armature > cfg.armature_inertia {
                along
            } else {
                iso
            };
        }
        extra_inertia
    }

    /// Mass, centre of mass and inertia (about that centre, plus `extra`) of group `g`: the
    /// sum of its links, in the body frame.
    fn group_mass(&self, g: usize, extra: Matrix3<f64>) -> (f64, Vector3<f64>, Matrix3<f64>) {
        let (mech, link_body) = (self.mech, &self.link_body);
        let mut m = 0.0;
        let mut c = Vector3::zeros();
        for (li, l) in mech.links.iter().enumerate() {
            if link_body[li].0 == g {
                m += l.mass;
                c += l.mass * (link_body[li].1 * l.com).coords;
            }
        }
        let com = if m > 0.0 { c / m } else { Vector3::zeros() };
        let mut inertia = extra;
        for (li, l) in mech.links.iter().enumerate() {
            if link_body[li].0 == g {
                let pose = link_body[li].1;
                let r = pose.rotation.to_rotation_matrix();
                let d = (pose * l.com).coords - com;
                // Parallel-axis theorem about the group's centre of mass.
                inertia += r * l.inertia * r.transpose()
                    + l.mass * (Matrix3::identity() * d.dot(&d) - d * d.transpose());
            }
        }
        (m, com, inertia)
    }

    /// Inserts one dynamic body per link group, at its link's build pose.
    pub(super) fn insert_group_bodies(&mut self) -> Result<(), SimError> {
        let (mech, cfg) = (self.mech, self.cfg);
        let extra_inertia = self.extra_inertia();
        for (g, extra) in extra_inertia.into_iter().enumerate() {
            let (mut m, com, inertia) = self.group_mass(g, extra);
            let name = &mech.links[self.body_link[g].unwrap_or(0)].name;
            if m <= 0.0 {
                return Err(SimError::Model(format!("link {name} has no mass")));
            }
            // Ballast for solver conditioning: a very light body between two heavy ones (a
            // universal joint's cross) lets its joints drift apart under PGS.
            if m < cfg.min_body_mass {
                tracing::debug!(
                    body = %name,
                    from_kg = m,
                    to_kg = cfg.min_body_mass,
                    "ballasting a light body"
                );
                m = cfg.min_body_mass;
            }
            let mprops =
                MassProperties::with_inertia_matrix(to_vec(&com), m as f32, to_mat(&inertia));
            let link = self.body_link[g].expect("group bodies carry a link");
            let rb = RigidBodyBuilder::dynamic()
                .pose(to_pose(&self.link_poses[link]))
                .additional_mass_properties(mprops)
                .can_sleep(false)
                .build();
            self.bodies.push(self.physics.insert_body(rb));
            self.body_mass.push(mprops);
        }
        Ok(())
    }
}
