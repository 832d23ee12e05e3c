//! Closing the kinematic loops: residuals, their Jacobian, the Gauss–Newton solve of the
//! loop-driven joints, and the standing pose (whose loops it closes).

use nalgebra::{DMatrix, DVector, Isometry3, Point3, UnitQuaternion, Vector3};

use crate::error::ModelError;
use crate::kinematics::KinematicState;
use crate::loops::LoopConstraint;
use crate::model::RobotModel;

impl RobotModel {
    /// World positions of both ends of every loop, from precomputed link poses.
    fn loop_points(
        &self,
        poses: &[Isometry3<f64>],
        l: &LoopConstraint,
    ) -> (Point3<f64>, Point3<f64>) {
        (
            poses[l.body_a] * Point3::from(l.point_a),
            poses[l.body_b] * Point3::from(l.point_b),
        )
    }

    /// Loop residuals `|p_a − p_b| − length`, metres, one per loop.
    pub fn loop_residuals(&self, state: &KinematicState) -> Vec<f64> {
        let poses = self.forward_kinematics(state);
        self.loops
            .iter()
            .map(|l| {
                let (a, b) = self.loop_points(&poses, l);
                (a - b).norm() - l.length
            })
            .collect()
    }

    /// Largest |loop residual| of a state, metres (0 for a model without loops).
    pub fn max_loop_error(&self, state: &KinematicState) -> f64 {
        self.loop_residuals(state)
            .iter()
            .fold(0.0, |m, r| m.max(r.abs()))
    }

    /// Jacobian of the loop residuals with respect to the joint positions, `n_loops × dof()`.
    /// (The residuals do not depend on the floating base, so its columns would be zero.)
    pub fn loop_jacobian(&self, state: &KinematicState) -> DMatrix<f64> {
        let poses = self.forward_kinematics(state);
        let mut jac = DMatrix::zeros(self.loops.len(), self.dof);
        for (row, l) in self.loops.iter().enumerate() {
            let (a, b) = self.loop_points(&poses, l);
            let d = a - b;
            let n = d.norm();
            if n < 1e-12 {
                continue;
            }
            let u = d / n;
            let ja = self.point_jacobian_from_poses(&poses, l.body_a, &a);
            let jb = self.point_jacobian_from_poses(&poses, l.body_b, &b);
            for c in 0..self.dof {
                let col = 6 + c;
                let dv = Vector3::new(
                    ja[(0, col)] - jb[(0, col)],
                    ja[(1, col)] - jb[(1, col)],
                    ja[(2, col)] - jb[(2, col)],
                );
                jac[(row, c)] = u.dot(&dv);
            }
        }
        jac
    }

    /// Sets the [`RobotModel::solved_joints`] so that every loop closes, keeping all other
    /// joints where they are (damped Gauss–Newton). Returns the largest residual left.
    /// Fails with [`ModelError::LoopsDidNotConverge`] above 1e-6 m after 100 iterations.
    pub fn close_loops(&self, state: &mut KinematicState) -> Result<f64, ModelError> {
        let solved = &self.solved_joints;
        if self.loops.is_empty() {
            return Ok(0.0);
        }
        let mut err = f64::INFINITY;
        for _ in 0..100 {
            let r = DVector::from_vec(self.loop_residuals(state));
            err = r.amax();
            if err < 1e-10 || solved.is_empty() {
                break;
            }
            let full = self.loop_jacobian(state);
            let j = DMatrix::from_fn(self.loops.len(), solved.len(), |i, k| full[(i, solved[k])]);
            // Levenberg–Marquardt step; the tiny damping only matters near singular poses.
            let jt = j.transpose();
            let mut h = &jt * &j;
            for k in 0..solved.len() {
                h[(k, k)] += 1e-9;
            }
            let Some(step) = h.cholesky().map(|c| c.solve(&(jt * &r))) else {
                break;
            };
            for (k, &jn) in solved.iter().enumerate() {
                state.q[jn] -= step[k].clamp(-0.2, 0.2);
            }
        }
        if err > 1e-6 {
            return Err(ModelError::LoopsDidNotConverge { residual_m: err });
        }
        Ok(err)
    }

    /// The standing pose: the loop file's joint positions (zeros otherwise), loop-driven
    /// joints solved so the loops close, root upright with the lowest foot frame (or, with
    /// no feet, the lowest end-effector or link frame) at z = 0.
    pub fn standing_state(&self) -> KinematicState {
        let mut s = self.zero_state();
        for &(j, q) in &self.standing_pose {
            s.q[j] = q;
        }
        // A failed closure leaves the best iterate; max_loop_error reports it to callers.
        let _ = self.close_loops(&mut s);
        let poses = self.forward_kinematics(&s);
        let feet: Vec<usize> = self
            .end_effectors
            .iter()
            .copied()
            .filter(|&l| self.links[l].name.contains("foot"))
            .collect();
        let candidates: Vec<usize> = if !feet.is_empty() {
            feet
        } else if !self.end_effectors.is_empty() {
            self.end_effectors.clone()
        } else {
            (0..self.links.len()).collect()
        };
        let lowest = candidates
            .iter()
            .map(|&l| poses[l].translation.z)
            .fold(f64::INFINITY, f64::min);
        s.root_pose = Isometry3::from_parts(
            nalgebra::Translation3::new(0.0, 0.0, -lowest),
            UnitQuaternion::identity(),
        );
        s
    }

    /// Root height of [`RobotModel::standing_state`], metres.
    pub fn standing_height(&self) -> f64 {
        self.standing_state().root_pose.translation.z
    }
}
