//! The whole retargeting: human motion → targets → per-frame SQP → reference motion, with
//! a quality report.

use std::time::Instant;

use human_motion::Motion;
use nalgebra::Vector3;
use robot_model::reference::{Provenance, ReferenceMotion};
use robot_model::{KinematicState, RobotModel};
use serde::{Deserialize, Serialize};

use crate::error::RetargetError;
use crate::input::validate_motion;
use crate::solver::{Anchor, FrameSolver, SolverConfig};
use crate::targets::{MotionTargets, compute_targets};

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
        mut provenance: Provenance,
    ) -> Result<Retargeted, RetargetError> {
        validate_motion(motion)?;
        let solver = &self.solver;
        let model = solver.model();
        let targets = compute_targets(motion, solver.measures(), self.config.fps);
        let n = targets.frames.len();
        if n < 2 {
            return Err(RetargetError::BadInput(format!(
                "motion lasts {:.3} s, shorter than one frame at {} Hz",
                motion.duration_s(),
                self.config.fps
            )));
        }
        let cfg = &self.config.solver;
        let started = Instant::now();
        let mut states: Vec<KinematicState> = Vec::with_capacity(n);
        let mut anchors: [Anchor; 2] = [None, None];
        let mut iterations = 0usize;
        let (mut relaxed, mut failed) = (0, 0);
        let mut errors: Vec<[f64; 4]> = Vec::with_capacity(n);
        let mut loop_max: f64 = 0.0;
        let mut restart_cooldown = 0usize;
        for t in targets.frames.iter() {
            for (side, a) in anchors.iter_mut().enumerate() {
                if !t.contacts[side] {
                    *a = None;
                }
            }
            let mut sol = match states.last() {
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
            restart_cooldown = restart_cooldown.saturating_sub(1);
            if let Some(prev) = states.last()
                && restart_cooldown == 0
                && sol.ee_error.iter().cloned().fold(0.0, f64::max) > cfg.restart_error_m
            {
                let mut init = solver.initial_state(t);
                init.root_pose.translation = sol.state.root_pose.translation;
                let retry = solver.solve(t, &init, prev, anchors, cfg.restart_iterations);
                iterations += retry.iterations;
                let (old, new) = (
                    sol.ee_error.iter().sum::<f64>(),
                    retry.ee_error.iter().sum::<f64>(),
                );
                if new < old - 1e-3 {
                    sol = retry;
                } else {
                    restart_cooldown = 10;
                }
            }
            iterations += sol.iterations;
            relaxed += sol.relaxed;
            failed += sol.qp_failures;
            loop_max = loop_max.max(sol.loop_error);
            errors.push(sol.ee_error);
            // A foot that just touched down is pinned where it landed.
            let feet = solver.ee_positions(&sol.state);
            for side in 0..2 {
                if t.contacts[side] && anchors[side].is_none() {
                    let f = feet[2 + side];
                    anchors[side] = Some(Vector3::new(f.x, f.y, 0.0));
                }
            }
            states.push(sol.state);
        }
        let solve_s = started.elapsed().as_secs_f64();

        // Quality over the solved frames.
        let mut limit_violations = 0;
        let mut min_sole = f64::INFINITY;
        let mut slide_phase: f64 = 0.0;
        let mut slide_frame: f64 = 0.0;
        let mut phase_start: [Option<Vector3<f64>>; 2] = [None, None];
        let mut prev_feet: Option<[Vector3<f64>; 4]> = None;
        for (i, s) in states.iter().enumerate() {
            limit_violations += solver.limit_violations(s, 1e-6);
            let soles = solver.sole_heights(s);
            min_sole = min_sole.min(soles[0]).min(soles[1]);
            let feet = solver.ee_positions(s);
            let c = targets.frames[i].contacts;
            let was = if i > 0 {
                targets.frames[i - 1].contacts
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
                slide_phase = slide_phase.max(horizontal(f - start));
                if was[side]
                    && let Some(pf) = &prev_feet
                {
                    slide_frame = slide_frame.max(horizontal(f - pf[2 + side]));
                }
            }
            prev_feet = Some(feet);
        }
        let mut sum = 0.0;
        let mut per_ee = [0.0; 4];
        let (mut max, mut worst, mut unreachable) = (0.0, 0, 0);
        for (i, e) in errors.iter().enumerate() {
            let frame_max = e.iter().cloned().fold(0.0, f64::max);
            if frame_max > max {
                max = frame_max;
                worst = i;
            }
            if frame_max > self.config.unreachable_error_m {
                unreachable += 1;
            }
            for k in 0..4 {
                per_ee[k] += e[k] / n as f64;
                sum += e[k];
            }
        }
        let report = RetargetReport {
            frames: n,
            ee_error_mean_m: sum / (4 * n) as f64,
            ee_error_max_m: max,
            joint_limit_violations: limit_violations,
            loop_error_max_m: loop_max,
            foot_slide_m: slide_phase,
            foot_slide_per_frame_m: slide_frame,
            min_sole_height_m: min_sole,
            frames_per_s: n as f64 / solve_s.max(1e-9),
            solve_s,
            iterations_mean: iterations as f64 / n as f64,
            relaxed_qps: relaxed,
            failed_qps: failed,
            unreachable_frames: unreachable,
            worst_frame: worst,
            scale_arm: targets.scales.arm,
            scale_leg: targets.scales.leg,
            ee_error_mean_per_ee_m: per_ee,
        };
        if unreachable > 0 {
            tracing::warn!(
                frames = unreachable,
                worst_frame = worst,
                ee_error_max_m = max,
                "some targets are out of the robot's reach: kept the best pose within the joint limits"
            );
        }

        let contacts: Vec<[bool; 2]> = targets.frames.iter().map(|t| t.contacts).collect();
        let mut reference =
            ReferenceMotion::from_states(model, self.config.fps, &states, &contacts);
        reference.fill_velocities();
        reference.prompt = prompt.map(str::to_string);
        provenance.notes.push(format!(
            "retarget: clarabel SQP, {} iterations/frame (first {}), w_hand {}, w_foot {}, lambda_previous {}, lambda_nominal {}",
            cfg.max_iterations, cfg.first_frame_iterations, cfg.w_hand, cfg.w_foot, cfg.lambda_previous, cfg.lambda_nominal
        ));
        provenance.notes.push(format!(
            "scales: arm {:.4}, leg {:.4}; ee_error_mean_m {:.5}, ee_error_max_m {:.5}, loop_error_max_m {:.2e}, foot_slide_m {:.5}",
            report.scale_arm, report.scale_leg, report.ee_error_mean_m, report.ee_error_max_m, report.loop_error_max_m, report.foot_slide_m
        ));
        reference.provenance = provenance;
        Ok(Retargeted {
            reference,
            report,
            states,
            targets,
        })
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
