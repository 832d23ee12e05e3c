//! Contact geometry: colliders on the feet only (or the configured links) and a half-space
//! ground.

use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use rapier3d::prelude::*;

use super::Build;
use crate::frames::to_pose;
use crate::mechanism::LinkCollider;

impl Build<'_> {
    /// Links that get colliders: every link on a foot's body, or the configured links.
    fn collider_links(&self) -> Vec<usize> {
        let (mech, link_body) = (self.mech, &self.link_body);
        if self.cfg.collider_links.is_empty() {
            let foot_bodies: Vec<usize> = mech.foot_links.iter().map(|&l| link_body[l].0).collect();
            (0..mech.links.len())
                .filter(|&l| foot_bodies.contains(&link_body[l].0))
                .collect()
        } else {
            self.cfg
                .collider_links
                .iter()
                .filter_map(|n| mech.link_index(n))
                .collect()
        }
    }

    /// Inserts the colliders of the contact links, in link order; returns their handles.
    pub(super) fn insert_colliders(&mut self) -> Vec<ColliderHandle> {
        let mech = self.mech;
        let wanted = self.collider_links();
        let mut foot_colliders = Vec::new();
        for (li, l) in mech.links.iter().enumerate() {
            if !wanted.contains(&li) {
                continue;
            }
            let (b, pose) = self.link_body[li];
            for c in &l.colliders {
                let col = collider(c, &pose)
                    .density(0.0)
                    .friction(self.cfg.friction as f32)
                    .build();
                let h = self.physics.colliders.insert_with_parent(
                    col,
                    self.bodies[b],
                    &mut self.physics.bodies,
                );
                foot_colliders.push(h);
            }
        }
        foot_colliders
    }

    /// Inserts the ground: a fixed body with a half-space collider (z up).
    pub(super) fn insert_ground(&mut self) -> ColliderHandle {
        let physics = &mut self.physics;
        let ground = physics.insert_body(RigidBodyBuilder::fixed());
        let gcol = ColliderBuilder::halfspace(nalgebra::Unit::new_unchecked(Vector::Z))
            .friction(self.cfg.friction as f32)
            .build();
        physics
            .colliders
            .insert_with_parent(gcol, ground, &mut physics.bodies)
    }
}

/// The collider of one link shape, placed by the link's pose `pose` in its body.
fn collider(c: &LinkCollider, pose: &Isometry3<f64>) -> ColliderBuilder {
    match c {
        LinkCollider::Cuboid {
            half_extents: h,
            origin,
        } => ColliderBuilder::cuboid(h.x as f32, h.y as f32, h.z as f32)
            .position(to_pose(&(pose * origin))),
        LinkCollider::Ball { radius, center } => {
            ColliderBuilder::ball(*radius as f32).position(to_pose(&Isometry3::from_parts(
                (pose * center).coords.into(),
                UnitQuaternion::identity(),
            )))
        }
        LinkCollider::Capsule {
            half_height,
            radius,
            origin,
        } => ColliderBuilder::capsule_z(*half_height as f32, *radius as f32)
            .position(to_pose(&(pose * origin))),
        LinkCollider::Cylinder {
            half_height,
            radius,
            origin,
        } => {
            // rapier's cylinder runs along y; URDF's along z.
            let y_to_z = Isometry3::rotation(Vector3::x() * std::f64::consts::FRAC_PI_2);
            ColliderBuilder::cylinder(*half_height as f32, *radius as f32)
                .position(to_pose(&(pose * origin * y_to_z)))
        }
    }
}
