//! Left–right mirror images of states (reflection y → −y in the root frame), for symmetric
//! data augmentation and symmetry checks.
//!
//! A joint named `left_*` pairs with `right_*` (and vice versa); other joints pair with
//! themselves. The sign relating the two positions is found from the model itself, at the
//! zero pose: a revolute joint whose world axis is the mirror `M a` of its partner's turns
//! the opposite way (sign −1), one whose axis is `−M a` the same way (sign +1). In the Digit
//! model every right axis is the mirror of the left one, so the mirror of a pose swaps sides
//! and negates every angle.

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};

use crate::kinematics::KinematicState;
use crate::model::{JointKind, RobotModel};

const M: Matrix3<f64> = Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 1.0);

fn swap_side(name: &str) -> String {
    if let Some(rest) = name.strip_prefix("left") {
        format!("right{rest}")
    } else if let Some(rest) = name.strip_prefix("right") {
        format!("left{rest}")
    } else {
        name.to_owned()
    }
}

/// Mirror image of a pose through the world xz plane.
fn mirror_pose(p: &Isometry3<f64>) -> Isometry3<f64> {
    let r = M * p.rotation.to_rotation_matrix().matrix() * M;
    Isometry3::from_parts(
        Translation3::from(M * p.translation.vector),
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r)),
    )
}

impl RobotModel {
    /// For every movable joint, its mirror partner and the sign with which positions map
    /// (`q_partner = sign · q`). `None` when the model is not left–right symmetric at its zero
    /// pose (a partner is missing or the axes or positions do not mirror).
    pub fn mirror_map(&self) -> Option<Vec<(usize, f64)>> {
        let poses = self.forward_kinematics(&self.zero_state());
        let mut map = Vec::with_capacity(self.dof);
        for j in &self.joints[..self.dof] {
            let partner = self.joint_index(&swap_side(&j.name)).ok()?;
            let p = &self.joints[partner];
            if p.kind != j.kind {
                return None;
            }
            let (a, b) = (&poses[j.child_link], &poses[p.child_link]);
            if (M * a.translation.vector - b.translation.vector).norm() > 1e-6 {
                return None;
            }
            let axis_j = M * (a.rotation * j.axis.into_inner());
            let axis_p = b.rotation * p.axis.into_inner();
            let same = (axis_j - axis_p).norm() < 1e-6;
            let opposite = (axis_j + axis_p).norm() < 1e-6;
            // A reflection reverses rotations but not translations.
            let sign = match (j.kind, same, opposite) {
                (JointKind::Revolute, true, _) => -1.0,
                (JointKind::Revolute, _, true) => 1.0,
                (JointKind::Prismatic, true, _) => 1.0,
                (JointKind::Prismatic, _, true) => -1.0,
                _ => return None,
            };
            map.push((partner, sign));
        }
        Some(map)
    }

    /// The mirror image of `state` (y → −y): root pose and velocities reflected, each joint's
    /// position and velocity moved to its partner with the sign of [`RobotModel::mirror_map`].
    /// `None` when the model is not symmetric.
    pub fn mirror_state(&self, state: &KinematicState) -> Option<KinematicState> {
        let map = self.mirror_map()?;
        let mut out = state.clone();
        for (j, &(partner, sign)) in map.iter().enumerate() {
            out.q[partner] = sign * state.q[j];
            out.qd[partner] = sign * state.qd[j];
        }
        out.root_pose = mirror_pose(&state.root_pose);
        out.root_linear_velocity = M * state.root_linear_velocity;
        // Angular velocity is a pseudo-vector: a reflection flips it once more.
        out.root_angular_velocity = -(M * state.root_angular_velocity);
        Some(out)
    }

    /// Link index of each link's mirror partner (`left_*` ↔ `right_*`, others themselves).
    pub fn mirror_links(&self) -> Option<Vec<usize>> {
        self.links
            .iter()
            .map(|l| self.link_index(&swap_side(&l.name)).ok())
            .collect()
    }
}

/// The reflection y → −y applied to a vector (helper for checks on mirrored states).
pub fn mirror_vector(v: &Vector3<f64>) -> Vector3<f64> {
    M * v
}
