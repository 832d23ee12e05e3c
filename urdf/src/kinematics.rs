//! Kinematic state, forward kinematics, Jacobians and the centre of mass.
//!
//! Jacobian convention: a frame Jacobian is `6 × (6 + dof)`. Rows 0–2 map to the linear
//! velocity of the frame's origin and rows 3–5 to its angular velocity, both in world axes.
//! Columns 0–2 are the root's linear velocity (of the root origin, world axes), columns
//! 3–5 the root's angular velocity (world axes), and column `6 + i` joint `i`'s velocity.
//! This matches [`KinematicState`]'s velocity layout, so `v = J · [v_root; ω_root; q̇]`.

use nalgebra::{DVector, Isometry3, Matrix6xX, Point3, Vector3};

use crate::error::ModelError;
use crate::model::{JointKind, RobotModel};

/// A robot drawn as line segments between world points ([`RobotModel::stick_figure`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StickFigure {
    /// Each non-root link's origin to its parent link's origin, in link order.
    pub links: Vec<[Vector3<f64>; 2]>,
    /// Each closed loop's rod, between its two attachment points.
    pub rods: Vec<[Vector3<f64>; 2]>,
}

/// Where the robot is and how it moves: floating root plus every movable joint.
#[derive(Debug, Clone, PartialEq)]
pub struct KinematicState {
    /// Pose of the root link frame in the world (z up).
    pub root_pose: Isometry3<f64>,
    /// Linear velocity of the root origin, world axes, m/s.
    pub root_linear_velocity: Vector3<f64>,
    /// Angular velocity of the root, world axes, rad/s.
    pub root_angular_velocity: Vector3<f64>,
    /// Joint positions by joint index (`0..model.dof()`), rad or m.
    pub q: Vec<f64>,
    /// Joint velocities by joint index, rad/s or m/s.
    pub qd: Vec<f64>,
}

impl KinematicState {
    /// Root at the world origin, all joints at 0, at rest.
    pub fn zero(dof: usize) -> Self {
        KinematicState {
            root_pose: Isometry3::identity(),
            root_linear_velocity: Vector3::zeros(),
            root_angular_velocity: Vector3::zeros(),
            q: vec![0.0; dof],
            qd: vec![0.0; dof],
        }
    }

    /// Position of the joint named `name`.
    pub fn position(&self, model: &RobotModel, name: &str) -> Result<f64, ModelError> {
        Ok(self.q[model.movable_index(name)?])
    }

    /// Sets the position of the joint named `name`.
    pub fn set_position(
        &mut self,
        model: &RobotModel,
        name: &str,
        q: f64,
    ) -> Result<(), ModelError> {
        self.q[model.movable_index(name)?] = q;
        Ok(())
    }

    /// The generalised velocity `[v_root; ω_root; q̇]` that multiplies a Jacobian.
    pub fn generalized_velocity(&self) -> DVector<f64> {
        let mut v = DVector::zeros(6 + self.qd.len());
        v.fixed_rows_mut::<3>(0)
            .copy_from(&self.root_linear_velocity);
        v.fixed_rows_mut::<3>(3)
            .copy_from(&self.root_angular_velocity);
        v.rows_mut(6, self.qd.len()).copy_from_slice(&self.qd);
        v
    }
}

impl RobotModel {
    /// Index of a movable joint by name (errors for unknown or fixed joints).
    pub(crate) fn movable_index(&self, name: &str) -> Result<usize, ModelError> {
        let j = self.joint_index(name)?;
        if self.joints[j].is_movable() {
            Ok(j)
        } else {
            Err(ModelError::UnknownJoint(format!(
                "{name} (a fixed joint has no position)"
            )))
        }
    }

    /// A state with the root at the origin and every joint at 0.
    pub fn zero_state(&self) -> KinematicState {
        KinematicState::zero(self.dof)
    }

    /// World pose of every link, by link index.
    ///
    /// # Panics
    /// If `state.q` does not have `dof()` entries.
    pub fn forward_kinematics(&self, state: &KinematicState) -> Vec<Isometry3<f64>> {
        assert_eq!(
            state.q.len(),
            self.dof,
            "KinematicState has {} joint positions, the model {} degrees of freedom",
            state.q.len(),
            self.dof
        );
        let mut poses = Vec::with_capacity(self.links.len());
        poses.push(state.root_pose);
        for link in &self.links[1..] {
            let j = &self.joints[link
                .parent_joint
                .expect("non-root links have a parent joint")];
            let q = if j.is_movable() {
                state.q[j.index]
            } else {
                0.0
            };
            // Links are in parent-first order, so the parent's pose is already known.
            poses.push(poses[j.parent_link] * j.origin * j.motion(q));
        }
        poses
    }

    /// The robot as a stick figure at link poses `poses` (from
    /// [`RobotModel::forward_kinematics`]): what figures and animations draw.
    pub fn stick_figure(&self, poses: &[Isometry3<f64>]) -> StickFigure {
        let links = self.links[1..]
            .iter()
            .map(|link| {
                let parent = self.joints[link
                    .parent_joint
                    .expect("non-root links have a parent joint")]
                .parent_link;
                [
                    poses[parent].translation.vector,
                    poses[link.index].translation.vector,
                ]
            })
            .collect();
        let rods = self
            .loops
            .iter()
            .map(|l| {
                [
                    (poses[l.body_a] * Point3::from(l.point_a)).coords,
                    (poses[l.body_b] * Point3::from(l.point_b)).coords,
                ]
            })
            .collect();
        StickFigure { links, rods }
    }

    /// Each non-root link's pose in its parent link's frame, as `(parent link, child link,
    /// pose)` in link order: the transforms robot_state_publisher puts on `/tf` (the root's
    /// world pose is `state.root_pose`). Composed along the tree they give
    /// [`RobotModel::forward_kinematics`].
    ///
    /// # Panics
    /// If `state.q` does not have `dof()` entries.
    pub fn joint_transforms(&self, state: &KinematicState) -> Vec<(usize, usize, Isometry3<f64>)> {
        assert_eq!(
            state.q.len(),
            self.dof,
            "state and model disagree on the dof"
        );
        self.links[1..]
            .iter()
            .map(|link| {
                let j = &self.joints[link
                    .parent_joint
                    .expect("non-root links have a parent joint")];
                let q = j.dof_index().map_or(0.0, |i| state.q[i]);
                (j.parent_link, link.index, j.origin * j.motion(q))
            })
            .collect()
    }

    /// World pose of one link.
    pub fn link_pose(&self, state: &KinematicState, link: usize) -> Isometry3<f64> {
        self.forward_kinematics(state)[link]
    }

    /// The Jacobian of a point fixed to `link` (given in world coordinates), from link poses
    /// computed by [`RobotModel::forward_kinematics`]. See the module docs for the layout.
    pub fn point_jacobian_from_poses(
        &self,
        poses: &[Isometry3<f64>],
        link: usize,
        point_world: &Point3<f64>,
    ) -> Matrix6xX<f64> {
        let mut jac = Matrix6xX::zeros(6 + self.dof);
        let root = poses[0].translation.vector;
        let r = point_world.coords - root;
        for k in 0..3 {
            jac[(k, k)] = 1.0;
            jac[(k + 3, k + 3)] = 1.0;
        }
        // Root angular velocity moves the point by ω × r: columns are −[r]×.
        jac[(0, 4)] = r.z;
        jac[(0, 5)] = -r.y;
        jac[(1, 3)] = -r.z;
        jac[(1, 5)] = r.x;
        jac[(2, 3)] = r.y;
        jac[(2, 4)] = -r.x;
        let mut current = link;
        while let Some(ji) = self.links[current].parent_joint {
            let j = &self.joints[ji];
            if j.is_movable() {
                // The joint frame is the child link frame; the axis is fixed in it.
                let child = &poses[j.child_link];
                let axis = child.rotation * j.axis.into_inner();
                let col = 6 + j.index;
                match j.kind {
                    JointKind::Revolute => {
                        let lin = axis.cross(&(point_world.coords - child.translation.vector));
                        jac.fixed_view_mut::<3, 1>(0, col).copy_from(&lin);
                        jac.fixed_view_mut::<3, 1>(3, col).copy_from(&axis);
                    }
                    JointKind::Prismatic => {
                        jac.fixed_view_mut::<3, 1>(0, col).copy_from(&axis);
                    }
                    JointKind::Fixed => {}
                }
            }
            current = j.parent_link;
        }
        jac
    }

    /// Jacobian of `link`'s frame origin (world-aligned, floating base first).
    pub fn frame_jacobian(&self, state: &KinematicState, link: usize) -> Matrix6xX<f64> {
        let poses = self.forward_kinematics(state);
        let p = Point3::from(poses[link].translation.vector);
        self.point_jacobian_from_poses(&poses, link, &p)
    }

    /// Jacobian of a point given in `link`'s frame.
    pub fn point_jacobian(
        &self,
        state: &KinematicState,
        link: usize,
        point_local: &Vector3<f64>,
    ) -> Matrix6xX<f64> {
        let poses = self.forward_kinematics(state);
        let p = poses[link] * Point3::from(*point_local);
        self.point_jacobian_from_poses(&poses, link, &p)
    }

    /// Linear and angular velocity (world axes) of `link`'s frame origin.
    pub fn frame_velocity(
        &self,
        state: &KinematicState,
        link: usize,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let v = self.frame_jacobian(state, link) * state.generalized_velocity();
        (
            Vector3::new(v[0], v[1], v[2]),
            Vector3::new(v[3], v[4], v[5]),
        )
    }

    /// Whole-body centre of mass in world coordinates; rods sit at their midpoints.
    pub fn center_of_mass(&self, state: &KinematicState) -> Point3<f64> {
        let poses = self.forward_kinematics(state);
        self.center_of_mass_from_poses(&poses)
    }

    /// Centre of mass from precomputed link poses.
    pub fn center_of_mass_from_poses(&self, poses: &[Isometry3<f64>]) -> Point3<f64> {
        let mut sum = Vector3::zeros();
        for (l, pose) in self.links.iter().zip(poses) {
            sum += l.mass * (pose * Point3::from(l.com)).coords;
        }
        for l in &self.loops {
            let a = poses[l.body_a] * Point3::from(l.point_a);
            let b = poses[l.body_b] * Point3::from(l.point_b);
            sum += l.mass * 0.5 * (a.coords + b.coords);
        }
        Point3::from(sum / self.total_mass())
    }

    /// Jacobian of the centre of mass, `3 × (6 + dof)` (rows of the linear part).
    pub fn com_jacobian(&self, state: &KinematicState) -> nalgebra::Matrix3xX<f64> {
        self.com_jacobian_from_poses(&self.forward_kinematics(state))
    }

    /// [`RobotModel::com_jacobian`] from link poses already computed.
    pub fn com_jacobian_from_poses(&self, poses: &[Isometry3<f64>]) -> nalgebra::Matrix3xX<f64> {
        let mut jac = nalgebra::Matrix3xX::zeros(6 + self.dof);
        let mut add = |link: usize, local: &Vector3<f64>, m: f64| {
            let p = poses[link] * Point3::from(*local);
            let j = self.point_jacobian_from_poses(poses, link, &p);
            jac += m * j.fixed_rows::<3>(0);
        };
        for l in &self.links {
            if l.mass > 0.0 {
                add(l.index, &l.com, l.mass);
            }
        }
        for l in &self.loops {
            add(l.body_a, &l.point_a, 0.5 * l.mass);
            add(l.body_b, &l.point_b, 0.5 * l.mass);
        }
        jac / self.total_mass()
    }
}
