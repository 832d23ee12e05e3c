//! Per-frame inverse kinematics as a sequential quadratic program solved with clarabel.
//!
//! Variables: the root position (3; its orientation is the target heading, upright) and
//! every movable joint except the stiff springs (held at rest). Each SQP iteration
//! linearises at the current pose with `robot_model`'s analytic Jacobians and solves
//!
//! ```text
//! min  Σ_ee w_ee ‖J_ee Δq − e_ee‖²            end-effectors relative to the root
//!    + Σ_feet w_o ‖J_ω Δq − e_rot‖²           feet flat, facing the heading
//!    + λ_prev ‖q + Δq − q_prev‖² + λ_nom ‖q + Δq − q_nom‖² + μ‖Δq‖²
//!    + w_root ‖p + Δp − p_target‖²
//!    + w_balance ‖(c + J_c Δq)_xy − c_target,xy‖²    centre of mass (balance)
//! s.t. J_loop Δq = −r_loop                    the achilles and toe rods close
//!      foot in contact: p_foot + Δ = anchor (x, y) and z = 0   (no sliding, on the floor)
//!      sole corners: z + Δz ≥ 0               (no ground penetration)
//!      lower ≤ q + Δq ≤ upper, |Δq| ≤ step    (joint limits; a trust region)
//! ```
//!
//! The pull toward the nominal (standing) pose keeps the redundant directions (elbow
//! swivel) from drifting into flipped poses, which previous-frame regularisation alone
//! allowed. Each frame starts from the previous frame's
//! solution (warm start) and runs a bounded number of iterations; what is left (end-effector
//! and loop errors) is reported per frame. A linearisation whose hard contact rows are
//! infeasible is re-solved with them as heavy penalties, so a frame always gets the best
//! pose within limits.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, SupportedConeT,
    ZeroConeT,
};
use nalgebra::{DMatrix, DVector, Isometry3, Matrix6xX, Translation3, UnitQuaternion, Vector3};
use robot_model::{KinematicState, RobotModel};

use crate::error::RetargetError;
use crate::targets::{FrameTargets, RobotMeasures};

/// Weights and limits of the solver.
#[derive(Debug, Clone, PartialEq)]
pub struct SolverConfig {
    /// SQP iterations per frame (warm-started frames).
    pub max_iterations: usize,
    /// SQP iterations for the first frame (which starts from the standing pose).
    pub first_frame_iterations: usize,
    /// Stop iterating when the largest joint step is below this, rad.
    pub step_tolerance: f64,
    /// Weight of each hand's position error, 1/m².
    pub w_hand: f64,
    /// Weight of each foot's position error, 1/m².
    pub w_foot: f64,
    /// Weight of a foot's orientation error in the air, 1/rad².
    pub w_foot_orientation: f64,
    /// ... and while it is in contact, 1/rad².
    pub w_foot_orientation_contact: f64,
    /// Weight of the root position's pull to its scaled human target, 1/m².
    pub w_root: f64,
    /// Weight of the centre of mass's horizontal pull to its balance target (over the
    /// stance foot in held single support, [`crate::balance`]), 1/m²; 0 (the default)
    /// leaves the human's balance as it maps, [`crate::balance::BALANCE_WEIGHT`] balances.
    pub w_balance: f64,
    /// How long the balance pull ramps in before lift-off and out after touchdown, s
    /// ([`crate::balance::BALANCE_RAMP_S`] by default): a longer ramp shifts the weight over
    /// the stance foot earlier and slower.
    pub balance_ramp_s: f64,
    /// Regularisation toward the previous frame, 1/rad².
    pub lambda_previous: f64,
    /// Regularisation toward the nominal (standing) pose, 1/rad².
    pub lambda_nominal: f64,
    /// Step damping (Levenberg–Marquardt style), 1/rad².
    pub damping: f64,
    /// Trust region: the largest joint step per iteration, rad.
    pub max_step: f64,
    /// Trust region of the root position per iteration, m.
    pub max_root_step: f64,
    /// Penalty weight of contact rows when they must be relaxed, 1/m².
    pub w_contact_soft: f64,
    /// Interior-point iteration limit of one QP.
    pub qp_max_iterations: u32,
    /// A frame whose largest end-effector error exceeds this is re-solved from the
    /// nominal pose (local minima of the warm start), metres.
    pub restart_error_m: f64,
    /// SQP iterations of such a restart.
    pub restart_iterations: usize,
}

impl Default for SolverConfig {
    fn default() -> Self {
        SolverConfig {
            max_iterations: 3,
            first_frame_iterations: 40,
            step_tolerance: 1e-4,
            w_hand: 1.0,
            w_foot: 4.0,
            w_foot_orientation: 0.02,
            w_foot_orientation_contact: 0.2,
            w_root: 0.05,
            w_balance: 0.0,
            balance_ramp_s: crate::balance::BALANCE_RAMP_S,
            lambda_previous: 2e-3,
            lambda_nominal: 5e-4,
            damping: 1e-5,
            max_step: 0.35,
            max_root_step: 0.15,
            w_contact_soft: 1e4,
            qp_max_iterations: 50,
            restart_error_m: 0.03,
            restart_iterations: 15,
        }
    }
}

/// A contact anchor: where a foot in contact must stay (world, z = 0).
pub type Anchor = Option<Vector3<f64>>;

/// The solved pose of one frame and what is left of its errors.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameSolution {
    /// The pose (velocities zero; see the reference motion for those).
    pub state: KinematicState,
    /// Position error of each end-effector relative to the root, metres.
    pub ee_error: [f64; 4],
    /// Largest loop residual, metres.
    pub loop_error: f64,
    /// SQP iterations run.
    pub iterations: usize,
    /// QPs that failed even with relaxed contacts (the step was skipped).
    pub qp_failures: usize,
    /// QPs that needed relaxed contacts.
    pub relaxed: usize,
}

/// The per-frame solver for one robot.
#[derive(Debug, Clone)]
pub struct FrameSolver {
    model: RobotModel,
    measures: RobotMeasures,
    config: SolverConfig,
    /// Joint index of each joint variable.
    vars: Vec<usize>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    nominal: Vec<f64>,
    /// The standing pose (springs at rest, loops closed).
    standing: KinematicState,
    /// Sole corners of the foot plate in the foot frame.
    corners: Vec<Vector3<f64>>,
}

/// Outcome of one QP.
enum Qp {
    Step(Vec<f64>),
    Failed,
}

impl FrameSolver {
    /// A solver for `model` (Digit or a robot with the same end-effector frames and limb
    /// links; see [`RobotMeasures::measure`]).
    pub fn new(model: &RobotModel, config: SolverConfig) -> Result<Self, RetargetError> {
        let measures = RobotMeasures::measure(model)?;
        let standing = model.standing_state();
        let vars: Vec<usize> = (0..model.dof())
            .filter(|&j| model.joint(j).spring_stiffness == 0.0)
            .collect();
        let lower = vars.iter().map(|&j| model.joint(j).lower).collect();
        let upper = vars.iter().map(|&j| model.joint(j).upper).collect();
        let nominal = vars.iter().map(|&j| standing.q[j]).collect();
        // Foot plate sole: the largest box collision of the toe-roll link, or the facts'
        // 0.235 × 0.08 m plate if the model has none.
        let (hx, hy) = foot_half_extents(model, measures.ee_links[2]).unwrap_or((0.1175, 0.04));
        let corners = [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)]
            .iter()
            .map(|(sx, sy)| Vector3::new(sx * hx, sy * hy, 0.0))
            .collect();
        Ok(FrameSolver {
            model: model.clone(),
            measures,
            config,
            vars,
            lower,
            upper,
            nominal,
            standing,
            corners,
        })
    }

    /// The robot model.
    pub fn model(&self) -> &RobotModel {
        &self.model
    }

    /// The robot's measured limbs.
    pub fn measures(&self) -> &RobotMeasures {
        &self.measures
    }

    /// The solver settings.
    pub fn config(&self) -> &SolverConfig {
        &self.config
    }

    /// The pose a first frame starts from: standing, moved to the target root and heading.
    pub fn initial_state(&self, t: &FrameTargets) -> KinematicState {
        let mut s = self.standing.clone();
        s.root_pose = root_pose(t);
        s
    }

    /// Solves one frame starting from `start` (the previous frame's solution, or
    /// [`FrameSolver::initial_state`]); `previous` is what the regularisation pulls toward.
    /// `anchors` pin feet in contact; a foot in contact without an anchor is put on the
    /// floor but may move horizontally (a touchdown).
    pub fn solve(
        &self,
        t: &FrameTargets,
        start: &KinematicState,
        previous: &KinematicState,
        anchors: [Anchor; 2],
        iterations: usize,
    ) -> FrameSolution {
        let mut s = start.clone();
        s.root_pose = Isometry3::from_parts(start.root_pose.translation, root_pose(t).rotation);
        // Start inside the limits, or the bound rows would be infeasible.
        for (i, &j) in self.vars.iter().enumerate() {
            s.q[j] = s.q[j].clamp(self.lower[i], self.upper[i]);
        }
        let q_prev: Vec<f64> = self.vars.iter().map(|&j| previous.q[j]).collect();
        let (mut done, mut failures, mut relaxed) = (0, 0, 0);
        for _ in 0..iterations {
            done += 1;
            let step = match self.qp(&s, t, &q_prev, anchors, false) {
                Qp::Step(x) => x,
                Qp::Failed => {
                    relaxed += 1;
                    match self.qp(&s, t, &q_prev, anchors, true) {
                        Qp::Step(x) => x,
                        Qp::Failed => {
                            failures += 1;
                            break;
                        }
                    }
                }
            };
            s.root_pose.translation.vector += Vector3::new(step[0], step[1], step[2]);
            let mut largest: f64 = 0.0;
            for (i, &j) in self.vars.iter().enumerate() {
                let dq = step[3 + i];
                largest = largest.max(dq.abs());
                // Interior-point solutions sit within ~1e-9 of a bound; clamp exactly.
                s.q[j] = (s.q[j] + dq).clamp(self.lower[i], self.upper[i]);
            }
            if largest < self.config.step_tolerance {
                break;
            }
        }
        // The linearised loop rows leave a second-order residual; close it exactly on the
        // loop-driven joints (the simulation closes the rods physically).
        if self.model.max_loop_error(&s) > 1e-8 {
            let _ = self.model.close_loops(&mut s);
            for (i, &j) in self.vars.iter().enumerate() {
                s.q[j] = s.q[j].clamp(self.lower[i], self.upper[i]);
            }
        }
        let ee_error = self.ee_errors(&s, t);
        FrameSolution {
            loop_error: self.model.max_loop_error(&s),
            state: s,
            ee_error,
            iterations: done,
            qp_failures: failures,
            relaxed,
        }
    }

    /// End-effector errors (relative to the root) of a pose against its targets, metres.
    pub fn ee_errors(&self, s: &KinematicState, t: &FrameTargets) -> [f64; 4] {
        let poses = self.model.forward_kinematics(s);
        let root = poses[0].translation.vector;
        std::array::from_fn(|k| {
            (poses[self.measures.ee_links[k]].translation.vector - root - t.ee_rel[k]).norm()
        })
    }

    /// World positions of the four end-effectors.
    pub fn ee_positions(&self, s: &KinematicState) -> [Vector3<f64>; 4] {
        let poses = self.model.forward_kinematics(s);
        std::array::from_fn(|k| poses[self.measures.ee_links[k]].translation.vector)
    }

    /// Lowest sole corner of each foot, metres above the floor.
    pub fn sole_heights(&self, s: &KinematicState) -> [f64; 2] {
        let poses = self.model.forward_kinematics(s);
        std::array::from_fn(|k| {
            let foot = poses[self.measures.ee_links[2 + k]];
            self.corners
                .iter()
                .map(|c| (foot * nalgebra::Point3::from(*c)).z)
                .fold(f64::INFINITY, f64::min)
        })
    }

    /// Number of joint variables outside their limits by more than `tol` in a pose.
    pub fn limit_violations(&self, s: &KinematicState, tol: f64) -> usize {
        self.vars
            .iter()
            .enumerate()
            .filter(|&(i, &j)| s.q[j] < self.lower[i] - tol || s.q[j] > self.upper[i] + tol)
            .count()
    }

    /// Builds and solves one QP at pose `s`.
    fn qp(
        &self,
        s: &KinematicState,
        t: &FrameTargets,
        q_prev: &[f64],
        anchors: [Anchor; 2],
        soft: bool,
    ) -> Qp {
        let poses = self.model.forward_kinematics(s);
        let root = poses[0].translation.vector;
        let mut qp = QpBuilder::new(3 + self.vars.len());
        for k in 0..4 {
            let link = self.measures.ee_links[k];
            let pk = poses[link].translation.vector;
            let jac =
                self.model
                    .point_jacobian_from_poses(&poses, link, &nalgebra::Point3::from(pk));
            let is_foot = k >= 2;
            let w = if is_foot {
                self.config.w_foot
            } else {
                self.config.w_hand
            };
            let err = t.ee_rel[k] - (pk - root);
            for r in 0..3 {
                qp.add(&self.joint_row(&jac, r), err[r], w);
            }
            if is_foot {
                let side = k - 2;
                let foot = Foot {
                    side,
                    pose: &poses[link],
                    jac: &jac,
                    anchor: anchors[side],
                };
                self.foot_orientation(&mut qp, t, &foot);
                if t.contacts[side] {
                    self.foot_contact(&mut qp, &foot, soft);
                }
                self.sole_above_floor(&mut qp, &foot);
            }
        }
        self.balance(&mut qp, &poses, t);
        self.regularise(&mut qp, s, t, root, q_prev);
        self.close_loops(&mut qp, s);
        self.solve_qp(qp, s)
    }

    /// Jacobian row `r` over the variables, the root translation left out (zeros).
    fn joint_row(&self, jac: &Matrix6xX<f64>, r: usize) -> Vec<f64> {
        let mut g = vec![0.0; 3 + self.vars.len()];
        for (i, &j) in self.vars.iter().enumerate() {
            g[3 + i] = jac[(r, 6 + j)];
        }
        g
    }

    /// The foot flat and facing the heading (soft; stronger in contact).
    fn foot_orientation(&self, qp: &mut QpBuilder, t: &FrameTargets, foot: &Foot<'_>) {
        let c = &self.config;
        let rot_des = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), t.yaw)
            * self.measures.foot_rotation[foot.side];
        let e_rot = (rot_des * foot.pose.rotation.inverse()).scaled_axis();
        let w_o = if t.contacts[foot.side] {
            c.w_foot_orientation_contact
        } else {
            c.w_foot_orientation
        };
        for r in 0..3 {
            qp.add(&self.joint_row(foot.jac, 3 + r), e_rot[r], w_o);
        }
    }

    /// A foot in contact on the floor and, when anchored, where it touched down: hard rows,
    /// or heavy penalties when `soft`.
    fn foot_contact(&self, qp: &mut QpBuilder, foot: &Foot<'_>, soft: bool) {
        let pk = foot.pose.translation.vector;
        let mut targets = vec![(2, -pk.z)];
        if let Some(a) = foot.anchor {
            targets.push((0, a.x - pk.x));
            targets.push((1, a.y - pk.y));
        }
        for (r, e) in targets {
            // World rows of the foot: root translation moves it one to one.
            let mut row = self.joint_row(foot.jac, r);
            row[r] = 1.0;
            if soft {
                qp.add(&row, e, self.config.w_contact_soft);
            } else {
                qp.eq_rows.push((row, e));
            }
        }
    }

    /// Sole corners above the floor: z_c + Δz_c ≥ 0, i.e. −Δz_c ≤ z_c.
    fn sole_above_floor(&self, qp: &mut QpBuilder, foot: &Foot<'_>) {
        let jac = foot.jac;
        for corner in &self.corners {
            let d = foot.pose.rotation * corner;
            let zc = foot.pose.translation.vector.z + d.z;
            let mut row = vec![0.0; qp.n];
            row[2] = -1.0;
            for (i, &j) in self.vars.iter().enumerate() {
                let col = 6 + j;
                // v_c = v + ω × d: z component v_z + ω_x d_y − ω_y d_x.
                row[3 + i] = -(jac[(2, col)] + jac[(3, col)] * d.y - jac[(4, col)] * d.x);
            }
            qp.ineq_rows.push((row, zc));
        }
    }

    /// The centre of mass pulled horizontally to the frame's balance target (soft).
    fn balance(&self, qp: &mut QpBuilder, poses: &[Isometry3<f64>], t: &FrameTargets) {
        let Some(target) = t.com_target else { return };
        if self.config.w_balance <= 0.0 {
            return;
        }
        let com = self.model.center_of_mass_from_poses(poses);
        let jac = self.model.com_jacobian_from_poses(poses);
        for r in 0..2 {
            // The root translation moves the centre of mass one to one.
            let mut row = vec![0.0; qp.n];
            row[r] = 1.0;
            for (i, &j) in self.vars.iter().enumerate() {
                row[3 + i] = jac[(r, 6 + j)];
            }
            qp.add(&row, target[r] - com[r], self.config.w_balance);
        }
    }

    /// Root pull toward the scaled human root, previous frame, nominal pose, damping.
    fn regularise(
        &self,
        qp: &mut QpBuilder,
        s: &KinematicState,
        t: &FrameTargets,
        root: Vector3<f64>,
        q_prev: &[f64],
    ) {
        let c = &self.config;
        for r in 0..3 {
            qp.p[(r, r)] += c.w_root + c.damping;
            qp.q[r] -= c.w_root * (t.root[r] - root[r]);
        }
        for (i, &j) in self.vars.iter().enumerate() {
            let a = 3 + i;
            qp.p[(a, a)] += c.lambda_previous + c.lambda_nominal + c.damping;
            qp.q[a] -= c.lambda_previous * (q_prev[i] - s.q[j])
                + c.lambda_nominal * (self.nominal[i] - s.q[j]);
        }
    }

    /// Loops: J Δq = −r (hard: the simulation's rods are rigid), ahead of the other
    /// equalities.
    fn close_loops(&self, qp: &mut QpBuilder, s: &KinematicState) {
        if self.model.loops().is_empty() {
            return;
        }
        let jl = self.model.loop_jacobian(s);
        let res = self.model.loop_residuals(s);
        for (l, r) in res.iter().enumerate() {
            let mut row = vec![0.0; qp.n];
            for (i, &j) in self.vars.iter().enumerate() {
                row[3 + i] = jl[(l, j)];
            }
            qp.eq_rows.insert(0, (row, -r));
        }
    }

    /// The trust region ∩ joint limits of each variable at `s`: how far it may move down
    /// and up.
    fn step_bounds(&self, s: &KinematicState, a: usize) -> (f64, f64) {
        let c = &self.config;
        if a < 3 {
            (c.max_root_step, c.max_root_step)
        } else {
            let i = a - 3;
            let qj = s.q[self.vars[i]];
            (
                (qj - self.lower[i]).min(c.max_step),
                (self.upper[i] - qj).min(c.max_step),
            )
        }
    }

    /// Assembles `A x + s = b` (zero cone: equalities, then nonnegative: ≤ rows and the
    /// step bounds) and solves it with clarabel.
    fn solve_qp(&self, qp: QpBuilder, s: &KinematicState) -> Qp {
        let n = qp.n;
        let n_eq = qp.eq_rows.len();
        let n_bounds = 2 * n;
        let m = n_eq + qp.ineq_rows.len() + n_bounds;
        let mut cols: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
        let mut b = Vec::with_capacity(m);
        for (r, (row, rhs)) in qp.eq_rows.iter().chain(qp.ineq_rows.iter()).enumerate() {
            for (a, &v) in row.iter().enumerate() {
                if v != 0.0 {
                    cols[a].push((r, v));
                }
            }
            b.push(*rhs);
        }
        let base = n_eq + qp.ineq_rows.len();
        for (a, col) in cols.iter_mut().enumerate() {
            let (lo, hi) = self.step_bounds(s, a);
            col.push((base + 2 * a, 1.0));
            col.push((base + 2 * a + 1, -1.0));
            b.push(hi.max(0.0));
            b.push(lo.max(0.0));
        }
        let cones: Vec<SupportedConeT<f64>> = if n_eq > 0 {
            vec![ZeroConeT(n_eq), NonnegativeConeT(m - n_eq)]
        } else {
            vec![NonnegativeConeT(m)]
        };
        let a_csc = csc_from_columns(m, n, cols);
        let p_csc = csc_upper(&qp.p);
        let settings = DefaultSettings {
            verbose: false,
            max_iter: self.config.qp_max_iterations,
            ..DefaultSettings::default()
        };
        let Ok(mut solver) =
            DefaultSolver::new(&p_csc, qp.q.as_slice(), &a_csc, &b, &cones, settings)
        else {
            return Qp::Failed;
        };
        solver.solve();
        match solver.solution.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {
                let x = solver.solution.x.clone();
                if x.iter().all(|v| v.is_finite()) {
                    Qp::Step(x)
                } else {
                    Qp::Failed
                }
            }
            _ => Qp::Failed,
        }
    }
}

/// One SQP iteration's QP as it is built: the objective ½ xᵀ P x + qᵀ x (P's upper
/// triangle) and the rows of A x = b and A x ≤ b, over x = (Δroot, Δq).
struct QpBuilder {
    n: usize,
    p: DMatrix<f64>,
    q: DVector<f64>,
    eq_rows: Vec<(Vec<f64>, f64)>,
    ineq_rows: Vec<(Vec<f64>, f64)>,
}

impl QpBuilder {
    fn new(n: usize) -> Self {
        QpBuilder {
            n,
            p: DMatrix::zeros(n, n),
            q: DVector::zeros(n),
            eq_rows: Vec::with_capacity(12),
            ineq_rows: Vec::with_capacity(8),
        }
    }

    /// Adds w (g·x − e)² to the objective.
    fn add(&mut self, g: &[f64], e: f64, w: f64) {
        let n = self.n;
        for a in 0..n {
            if g[a] == 0.0 {
                continue;
            }
            self.q[a] -= w * e * g[a];
            for b in a..n {
                self.p[(a, b)] += w * g[a] * g[b];
            }
        }
    }
}

/// A foot at the linearisation point: which side, its pose, its point Jacobian and its
/// contact anchor.
struct Foot<'a> {
    side: usize,
    pose: &'a Isometry3<f64>,
    jac: &'a Matrix6xX<f64>,
    anchor: Anchor,
}

/// The root pose a frame's targets ask for: target position, upright, target heading.
fn root_pose(t: &FrameTargets) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::from(t.root),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), t.yaw),
    )
}

/// Half extents (x, y) of the largest box collision on the foot frame's parent link.
fn foot_half_extents(model: &RobotModel, foot: usize) -> Option<(f64, f64)> {
    let parent = model.joint(model.link(foot).parent_joint?).parent_link;
    model
        .link(parent)
        .collisions
        .iter()
        .find_map(|c| match c.geometry {
            robot_model::Geometry::Box { size } => {
                Some((0.5 * size.x.max(size.y), 0.5 * size.x.min(size.y)))
            }
            _ => None,
        })
}

/// Upper triangle of a dense symmetric matrix as CSC.
fn csc_upper(p: &DMatrix<f64>) -> CscMatrix<f64> {
    let n = p.ncols();
    let mut colptr = Vec::with_capacity(n + 1);
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    colptr.push(0);
    for j in 0..n {
        for i in 0..=j {
            let v = p[(i, j)];
            if v != 0.0 {
                rowval.push(i);
                nzval.push(v);
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(n, n, colptr, rowval, nzval)
}

/// CSC from per-column (row, value) lists (rows ascending within each column).
fn csc_from_columns(m: usize, n: usize, mut cols: Vec<Vec<(usize, f64)>>) -> CscMatrix<f64> {
    let mut colptr = Vec::with_capacity(n + 1);
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    colptr.push(0);
    for col in cols.iter_mut() {
        col.sort_by_key(|e| e.0);
        for &(r, v) in col.iter() {
            rowval.push(r);
            nzval.push(v);
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(m, n, colptr, rowval, nzval)
}
