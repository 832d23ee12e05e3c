//! The whole retargeting: human motion → targets → per-frame SQP → reference motion, with
//! a quality report.

use std::time::Instant;

use human_motion::Motion;
use nalgebra::Vector3;
use robot_model::reference::{Provenance, ReferenceMotion};
use robot_model::{KinematicState, RobotModel};
use serde::{Deserialize, Serialize};

use crate::balance::{
    BALANCE_MIN_STANCE_S, BALANCE_RAMP_S, BALANCE_WEIGHT, BalanceOffsets, MAX_CONTACT_GAP_S,
    balance_offsets, contacts_of, fill_contact_gaps, plan_balance,
};
use crate::error::RetargetError;
use crate::input::validate_motion;
use crate::solver::{Anchor, FrameSolution, FrameSolver, SolverConfig};
use crate::targets::{FrameTargets, MotionTargets, compute_targets};

/// Settings of a retargeting run.
#[derive(Debug, Clone, PartialEq)]
pub struct RetargetConfig {
    /// Output (control) rate of the reference motion, Hz.
    pub fps: f64,
    /// The per-frame solver.
    pub solver: SolverConfig,
    /// An end-effector error above this marks a frame as unreachable (warned), metres.
    pub unreachable_error_m: f64,
}

impl Default for RetargetConfig {
    fn default() -> Self {
        RetargetConfig {
            fps: 50.0,
            solver: SolverConfig::default(),
            unreachable_error_m: 0.05,
        }
    }
}

/// How well a motion was retargeted (the `wia retarget --json` fields and more).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RetargetReport {
    /// Output frames.
    pub frames: usize,
    /// Mean end-effector error relative to the root, after scaling, metres.
    pub ee_error_mean_m: f64,
    /// Largest end-effector error, metres.
    pub ee_error_max_m: f64,
    /// Joint positions outside their limits (frames × joints, 1e-6 rad tolerance).
    pub joint_limit_violations: usize,
    /// Largest loop (rod length) residual, metres.
    pub loop_error_max_m: f64,
    /// Largest horizontal drift of a foot during one contact phase, metres.
    pub foot_slide_m: f64,
    /// Largest horizontal foot displacement between two frames in contact, metres.
    pub foot_slide_per_frame_m: f64,
    /// Lowest sole corner over the motion (negative: below the floor), metres.
    pub min_sole_height_m: f64,
    /// Solved frames per second of solver time (one thread).
    pub frames_per_s: f64,
    /// Solver wall time, seconds.
    pub solve_s: f64,
    /// Mean SQP iterations per frame.
    pub iterations_mean: f64,
    /// QPs that needed relaxed contact rows.
    pub relaxed_qps: usize,
    /// QPs that failed outright (their step skipped).
    pub failed_qps: usize,
    /// Frames with an end-effector error above the unreachable threshold.
    pub unreachable_frames: usize,
    /// The frame with the largest end-effector error.
    pub worst_frame: usize,
    /// Arm and leg scale factors (robot / human).
    pub scale_arm: f64,
    /// Leg scale factor (also for root height and path).
    pub scale_leg: f64,
    /// Mean error per end-effector (left hand, right hand, left foot, right foot), metres.
    pub ee_error_mean_per_ee_m: [f64; 4],
    /// The centre of mass's horizontal distance from the stance foot over the single-support
    /// frames ([`crate::balance`]).
    pub balance: BalanceOffsets,
}

/// An existing reference re-solved with the balance term ([`Retargeter::rebalance`]).
#[derive(Debug, Clone)]
pub struct Rebalanced {
    /// The re-solved reference (same frames, contacts, prompt; a note added).
    pub reference: ReferenceMotion,
    /// How well it was solved (end-effector errors against the original's, relative to the
    /// root; balance offsets after).
    pub report: RetargetReport,
    /// Balance offsets of the original.
    pub before: BalanceOffsets,
}

/// The result of retargeting one motion.
#[derive(Debug, Clone)]
pub struct Retargeted {
    /// The reference motion (what is saved and published).
    pub reference: ReferenceMotion,
    /// Quality and speed.
    pub report: RetargetReport,
    /// The solved poses, one per output frame.
    pub states: Vec<KinematicState>,
    /// The targets they were solved for.
    pub targets: MotionTargets,
}

/// Retargets human motions onto one robot.
#[derive(Debug, Clone)]
pub struct Retargeter {
    solver: FrameSolver,
    config: RetargetConfig,
}

impl Retargeter {
    /// A retargeter for `model`.
    pub fn new(model: &RobotModel, config: RetargetConfig) -> Result<Self, RetargetError> {
        if !(config.fps.is_finite() && config.fps > 0.0) {
            return Err(RetargetError::BadInput(format!(
                "output fps must be positive, got {}",
                config.fps
            )));
        }
        let ramp = config.solver.balance_ramp_s;
        if !(ramp.is_finite() && ramp > 0.0) {
            return Err(RetargetError::BadInput(format!(
                "balance_ramp_s must be positive, got {ramp}"
            )));
        }
        Ok(Retargeter {
            solver: FrameSolver::new(model, config.solver.clone())?,
            config,
        })
    }

    /// A retargeter for the shipped Digit model with default settings.
    pub fn digit() -> Self {
        Self::new(&RobotModel::digit(), RetargetConfig::default())
            .expect("Digit has every frame retargeting needs")
    }

    /// The per-frame solver.
    pub fn solver(&self) -> &FrameSolver {
        &self.solver
    }

    /// The settings.
    pub fn config(&self) -> &RetargetConfig {
        &self.config
    }

    /// Retargets `motion` (validated first). `prompt` and `provenance` go into the
    /// reference motion; solver settings and the measured errors are added to its notes.
    pub fn retarget(
        &self,
        motion: &Motion,
        prompt: Option<&str>,
        provenance: Provenance,
    ) -> Result<Retargeted, RetargetError> {
        validate_motion(motion)?;
        let mut targets = compute_targets(motion, self.solver.measures(), self.config.fps);
        if targets.frames.len() < 2 {
            return Err(RetargetError::BadInput(format!(
                "motion lasts {:.3} s, shorter than one frame at {} Hz",
                motion.duration_s(),
                self.config.fps
            )));
        }
        let solved = self.solve_balanced(&mut targets.frames, self.config.fps);
        let scales = [targets.scales.arm, targets.scales.leg];
        let report = self.report(&targets.frames, scales, &solved);
        if report.unreachable_frames > 0 {
            tracing::warn!(
                frames = report.unreachable_frames,
                worst_frame = report.worst_frame,
                ee_error_max_m = report.ee_error_max_m,
                "some targets are out of the robot's reach: kept the best pose within the joint limits"
            );
        }
        let reference = self.reference(&targets, &solved.states, &report, prompt, provenance);
        Ok(Retargeted {
            reference,
            report,
            states: solved.states,
            targets,
        })
    }

    /// Re-solves a robot reference with the balance term (its weight from the settings,
    /// [`crate::balance::BALANCE_WEIGHT`] when they leave it off): each frame's targets are
    /// its own root and end-effectors (relative to the root), its contacts are kept (short
    /// gaps closed), and the centre of mass is moved over the stance foot in held single
    /// support. Velocities are recomputed from the new poses.
    pub fn rebalance(&self, reference: &ReferenceMotion) -> Result<Rebalanced, RetargetError> {
        if self.config.solver.w_balance <= 0.0 {
            let mut config = self.config.clone();
            config.solver.w_balance = BALANCE_WEIGHT;
            return Retargeter::new(self.solver.model(), config)?.rebalance(reference);
        }
        let model = self.solver.model();
        reference
            .validate(model)
            .map_err(|e| RetargetError::BadInput(e.to_string()))?;
        let states = (0..reference.frames.len())
            .map(|i| reference.state(model, i))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| RetargetError::BadInput(e.to_string()))?;
        let mut frames = self.own_targets(&states, &contacts_of(reference));
        let solved = self.solve_balanced(&mut frames, reference.fps);
        let contacts: Vec<[bool; 2]> = frames.iter().map(|t| t.contacts).collect();
        let before = self.balance_of(&states, &contacts);
        let report = self.report(&frames, [1.0, 1.0], &solved);
        let mut out = ReferenceMotion::from_states(model, reference.fps, &solved.states, &contacts);
        out.fill_velocities();
        out.prompt = reference.prompt.clone();
        out.provenance = reference.provenance.clone();
        let mut note = format!(
            "rebalanced: w_balance {}, centre of mass over the stance foot mean {:.4} → {:.4} m, max {:.4} → {:.4} m; ee_error_max_m {:.5}",
            self.config.solver.w_balance,
            before.mean_m,
            report.balance.mean_m,
            before.max_m,
            report.balance.max_m,
            report.ee_error_max_m
        );
        note += &ramp_note(&self.config.solver);
        out.provenance.notes.push(note);
        Ok(Rebalanced {
            reference: out,
            before,
            report,
        })
    }

    /// A robot motion's own root, heading and end-effectors (relative to the root) as targets.
    fn own_targets(&self, states: &[KinematicState], contacts: &[[bool; 2]]) -> Vec<FrameTargets> {
        let model = self.solver.model();
        let links = self.solver.measures().ee_links;
        states
            .iter()
            .zip(contacts)
            .map(|(s, &contacts)| {
                let poses = model.forward_kinematics(s);
                let root = poses[0].translation.vector;
                let x = poses[0].rotation * Vector3::x();
                FrameTargets {
                    root,
                    yaw: x.y.atan2(x.x),
                    ee_rel: std::array::from_fn(|k| poses[links[k]].translation.vector - root),
                    contacts,
                    com_target: None,
                }
            })
            .collect()
    }

    /// Solves the frames with the balance term when it is on: short contact gaps are
    /// closed ([`fill_contact_gaps`]), a first pass solves without it, and a second pulls
    /// each planned frame's centre of mass from where the first put it toward the stance
    /// foot by the plan's weight ([`plan_balance`]), so the shift ramps in and out
    /// linearly. The counts and time of both passes are reported.
    fn solve_balanced(&self, frames: &mut [FrameTargets], fps: f64) -> SolvedFrames {
        if self.config.solver.w_balance <= 0.0 {
            return self.solve_frames(frames);
        }
        let mut contacts: Vec<[bool; 2]> = frames.iter().map(|t| t.contacts).collect();
        fill_contact_gaps(&mut contacts, (MAX_CONTACT_GAP_S * fps).round() as usize);
        for (t, c) in frames.iter_mut().zip(&contacts) {
            t.contacts = *c;
            t.com_target = None;
        }
        let plan = plan_balance(
            &contacts,
            (BALANCE_MIN_STANCE_S * fps).round() as usize,
            (self.config.solver.balance_ramp_s * fps).round() as usize,
        );
        let first = self.solve_frames(frames);
        if plan.iter().all(Option::is_none) {
            return first;
        }
        let model = self.solver.model();
        let links = self.solver.measures().ee_links;
        for ((t, b), s) in frames.iter_mut().zip(&plan).zip(&first.states) {
            if let Some(b) = b {
                let poses = model.forward_kinematics(s);
                let com = model.center_of_mass_from_poses(&poses).coords;
                let foot = poses[links[2 + b.foot]].translation.vector;
                t.com_target = Some(com + b.weight * (foot - com));
            }
        }
        let mut second = self.solve_frames(frames);
        second.iterations += first.iterations;
        second.relaxed += first.relaxed;
        second.failed += first.failed;
        second.solve_s += first.solve_s;
        second
    }

    /// Balance offsets of solved poses.
    fn balance_of(&self, states: &[KinematicState], contacts: &[[bool; 2]]) -> BalanceOffsets {
        let l = self.solver.measures().ee_links;
        balance_offsets(self.solver.model(), [l[2], l[3]], states, contacts)
    }

    /// Solves every frame in order, each warm-started from the previous one, with feet
    /// pinned where they touched down while their contact lasts.
    fn solve_frames(&self, targets: &[FrameTargets]) -> SolvedFrames {
        let n = targets.len();
        let started = Instant::now();
        let mut out = SolvedFrames {
            states: Vec::with_capacity(n),
            errors: Vec::with_capacity(n),
            iterations: 0,
            relaxed: 0,
            failed: 0,
            loop_max: 0.0,
            solve_s: 0.0,
        };
        let mut anchors: [Anchor; 2] = [None, None];
        let mut restart_cooldown = 0usize;
        for t in targets.iter() {
            for (side, a) in anchors.iter_mut().enumerate() {
                if !t.contacts[side] {
                    *a = None;
                }
            }
            let sol = self.solve_frame(t, &mut out, anchors, &mut restart_cooldown);
            out.iterations += sol.iterations;
            out.relaxed += sol.relaxed;
            out.failed += sol.qp_failures;
            out.loop_max = out.loop_max.max(sol.loop_error);
            out.errors.push(sol.ee_error);
            // A foot that just touched down is pinned where it landed.
            let feet = self.solver.ee_positions(&sol.state);
            for side in 0..2 {
                if t.contacts[side] && anchors[side].is_none() {
                    let f = feet[2 + side];
                    anchors[side] = Some(Vector3::new(f.x, f.y, 0.0));
                }
            }
            out.states.push(sol.state);
        }
        out.solve_s = started.elapsed().as_secs_f64();
        out
    }

    /// One frame: from the standing pose (the first) or the previous frame's solution, and
    /// once more from the nominal pose when that stays far off. A restart's iterations are
    /// counted into `solved` whether it is kept or not.
    fn solve_frame(
        &self,
        t: &FrameTargets,
        solved: &mut SolvedFrames,
        anchors: [Anchor; 2],
        restart_cooldown: &mut usize,
    ) -> FrameSolution {
        let (solver, cfg) = (&self.solver, &self.config.solver);
        let mut sol = match solved.states.last() {
            None => {
                let init = solver.initial_state(t);
                solver.solve(t, &init, &init, anchors, cfg.first_frame_iterations)
            }
            Some(prev) => solver.solve(t, prev, prev, anchors, cfg.max_iterations),
        };
        // A warm start can sit in a local minimum (an arm at a bound while another
        // joint would reach); retry such frames from the nominal pose, keep the better.
        // A restart that did not help is not tried again for a while: the target is
        // then simply out of reach (e.g. an elbow bent past the robot's limit).
        *restart_cooldown = restart_cooldown.saturating_sub(1);
        if let Some(prev) = solved.states.last()
            && *restart_cooldown == 0
            && sol.ee_error.iter().cloned().fold(0.0, f64::max) > cfg.restart_error_m
        {
            let mut init = solver.initial_state(t);
            init.root_pose.translation = sol.state.root_pose.translation;
            let retry = solver.solve(t, &init, prev, anchors, cfg.restart_iterations);
            solved.iterations += retry.iterations;
            let (old, new) = (
                sol.ee_error.iter().sum::<f64>(),
                retry.ee_error.iter().sum::<f64>(),
            );
            if new < old - 1e-3 {
                sol = retry;
            } else {
                *restart_cooldown = 10;
            }
        }
        sol
    }

    /// The quality report of the solved frames.
    /// `scales`: the arm and leg ratios the targets were scaled by (1 for a robot's own).
    fn report(
        &self,
        frames: &[FrameTargets],
        scales: [f64; 2],
        solved: &SolvedFrames,
    ) -> RetargetReport {
        let n = frames.len();
        let feet = self.feet_quality(frames, &solved.states);
        let errors = ErrorSummary::of(&solved.errors, self.config.unreachable_error_m);
        let contacts: Vec<[bool; 2]> = frames.iter().map(|t| t.contacts).collect();
        RetargetReport {
            frames: n,
            ee_error_mean_m: errors.sum / (4 * n) as f64,
            ee_error_max_m: errors.max,
            joint_limit_violations: feet.limit_violations,
            loop_error_max_m: solved.loop_max,
            foot_slide_m: feet.slide_phase,
            foot_slide_per_frame_m: feet.slide_frame,
            min_sole_height_m: feet.min_sole,
            frames_per_s: n as f64 / solved.solve_s.max(1e-9),
            solve_s: solved.solve_s,
            iterations_mean: solved.iterations as f64 / n as f64,
            relaxed_qps: solved.relaxed,
            failed_qps: solved.failed,
            unreachable_frames: errors.unreachable,
            worst_frame: errors.worst,
            scale_arm: scales[0],
            scale_leg: scales[1],
            ee_error_mean_per_ee_m: errors.per_ee,
            balance: self.balance_of(&solved.states, &contacts),
        }
    }

    /// Joint limits, sole heights and foot sliding over the solved frames.
    fn feet_quality(&self, targets: &[FrameTargets], states: &[KinematicState]) -> FeetQuality {
        let solver = &self.solver;
        let mut q = FeetQuality {
            limit_violations: 0,
            min_sole: f64::INFINITY,
            slide_phase: 0.0,
            slide_frame: 0.0,
        };
        let mut phase_start: [Option<Vector3<f64>>; 2] = [None, None];
        let mut prev_feet: Option<[Vector3<f64>; 4]> = None;
        for (i, s) in states.iter().enumerate() {
            q.limit_violations += solver.limit_violations(s, 1e-6);
            let soles = solver.sole_heights(s);
            q.min_sole = q.min_sole.min(soles[0]).min(soles[1]);
            let feet = solver.ee_positions(s);
            let c = targets[i].contacts;
            let was = if i > 0 {
                targets[i - 1].contacts
            } else {
                [false; 2]
            };
            for side in 0..2 {
                let f = feet[2 + side];
                if !c[side] {
                    phase_start[side] = None;
                    continue;
                }
                let start = *phase_start[side].get_or_insert(f);
                q.slide_phase = q.slide_phase.max(horizontal(f - start));
                if was[side]
                    && let Some(pf) = &prev_feet
                {
                    q.slide_frame = q.slide_frame.max(horizontal(f - pf[2 + side]));
                }
            }
            prev_feet = Some(feet);
        }
        q
    }

    /// The reference motion of the solved poses, with its velocities, prompt and
    /// provenance (solver settings, scales and errors in the notes).
    fn reference(
        &self,
        targets: &MotionTargets,
        states: &[KinematicState],
        report: &RetargetReport,
        prompt: Option<&str>,
        mut provenance: Provenance,
    ) -> ReferenceMotion {
        let cfg = &self.config.solver;
        let contacts: Vec<[bool; 2]> = targets.frames.iter().map(|t| t.contacts).collect();
        let mut reference =
            ReferenceMotion::from_states(self.solver.model(), self.config.fps, states, &contacts);
        reference.fill_velocities();
        reference.prompt = prompt.map(str::to_string);
        provenance.notes.push(format!(
            "retarget: clarabel SQP, {} iterations/frame (first {}), w_hand {}, w_foot {}, w_balance {}, lambda_previous {}, lambda_nominal {}{}",
            cfg.max_iterations, cfg.first_frame_iterations, cfg.w_hand, cfg.w_foot, cfg.w_balance, cfg.lambda_previous, cfg.lambda_nominal,
            ramp_note(cfg)
        ));
        provenance.notes.push(format!(
            "scales: arm {:.4}, leg {:.4}; ee_error_mean_m {:.5}, ee_error_max_m {:.5}, loop_error_max_m {:.2e}, foot_slide_m {:.5}",
            report.scale_arm, report.scale_leg, report.ee_error_mean_m, report.ee_error_max_m, report.loop_error_max_m, report.foot_slide_m
        ));
        reference.provenance = provenance;
        reference
    }
}

/// The balance ramp for a provenance note when it is not the default (`; balance_ramp_s S`),
/// so references solved with the default keep their notes.
fn ramp_note(cfg: &SolverConfig) -> String {
    if cfg.balance_ramp_s == BALANCE_RAMP_S {
        String::new()
    } else {
        format!("; balance_ramp_s {}", cfg.balance_ramp_s)
    }
}

/// The solved frames and the solver's counts over them.
struct SolvedFrames {
    states: Vec<KinematicState>,
    /// End-effector errors of each frame.
    errors: Vec<[f64; 4]>,
    /// SQP iterations, restarts included.
    iterations: usize,
    relaxed: usize,
    failed: usize,
    loop_max: f64,
    /// Solver wall time, seconds.
    solve_s: f64,
}

/// How the feet and joints behaved over the solved frames.
struct FeetQuality {
    limit_violations: usize,
    min_sole: f64,
    /// Largest drift over one contact phase.
    slide_phase: f64,
    /// Largest displacement between two frames in contact.
    slide_frame: f64,
}

/// End-effector errors over the frames.
struct ErrorSummary {
    sum: f64,
    per_ee: [f64; 4],
    max: f64,
    worst: usize,
    unreachable: usize,
}

impl ErrorSummary {
    /// Over `errors`; a frame whose largest error exceeds `unreachable_m` is unreachable.
    fn of(errors: &[[f64; 4]], unreachable_m: f64) -> Self {
        let n = errors.len();
        let mut s = ErrorSummary {
            sum: 0.0,
            per_ee: [0.0; 4],
            max: 0.0,
            worst: 0,
            unreachable: 0,
        };
        for (i, e) in errors.iter().enumerate() {
            let frame_max = e.iter().cloned().fold(0.0, f64::max);
            if frame_max > s.max {
                s.max = frame_max;
                s.worst = i;
            }
            if frame_max > unreachable_m {
                s.unreachable += 1;
            }
            for (k, &ek) in e.iter().enumerate() {
                s.per_ee[k] += ek / n as f64;
                s.sum += ek;
            }
        }
        s
    }
}

fn horizontal(v: Vector3<f64>) -> f64 {
    (v.x * v.x + v.y * v.y).sqrt()
}

/// SHA-256 of bytes as lowercase hex (for [`Provenance::source_sha256`]).
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::Digest;
    sha2::Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}
