//! Reference runs shared by the `wia sim` commands, the bench binary and the tests: standing
//! under PD (optionally pushed) and speed benchmarks.

use std::sync::Arc;
use std::time::Instant;

use nalgebra::Vector3;
use serde::Serialize;

use crate::batch::{BatchEnv, NoHooks};
use crate::env::{DigitEnv, SimShared};
use crate::error::SimError;

/// CPU time this thread has run (s), from Linux's schedstat; `None` elsewhere. On a shared
/// machine, steps per CPU second is steadier than steps per wall second.
pub fn thread_cpu_seconds() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = s.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

/// Settings of a stand test.
#[derive(Clone, Debug)]
pub struct StandOptions {
    /// Simulated duration (s).
    pub seconds: f64,
    /// Push force on the pelvis (N), along +x (forward); 0: no push.
    pub push_newtons: f64,
    /// Push direction in world axes (normalised before use).
    pub push_direction: Vector3<f64>,
    /// Push duration (s), starting at half time.
    pub push_seconds: f64,
    /// Random seed of the environment.
    pub seed: u64,
    /// Gravity tilted toward +x (forward) by this angle (degrees): standing on a slope of
    /// that angle, as a randomised gravity makes the robot do.
    pub forward_tilt_deg: f64,
    /// Gravity tilted toward +y (the robot's left) by this angle (degrees).
    pub lateral_tilt_deg: f64,
}

impl Default for StandOptions {
    fn default() -> Self {
        Self {
            seconds: 10.0,
            push_newtons: 0.0,
            push_direction: Vector3::x(),
            push_seconds: 0.1,
            seed: 0,
            forward_tilt_deg: 0.0,
            lateral_tilt_deg: 0.0,
        }
    }
}

/// Result of a stand test (the `wia sim stand --json` fields plus details).
#[derive(Clone, Debug, Serialize)]
pub struct StandReport {
    /// The robot fell (pelvis low or tilted) or the simulation blew up.
    pub fell: bool,
    /// Largest drop of the pelvis below its starting height over the run (m).
    pub pelvis_drop_m: f64,
    /// A non-finite value or absurd velocity appeared.
    pub nan: bool,
    /// Largest rod ball-joint separation over the run (m).
    pub max_loop_error_m: f64,
    /// Largest hinge anchor separation over the run (m).
    pub max_joint_error_m: f64,
    /// Physics steps per wall-clock second (one thread, this run).
    pub steps_per_s: f64,
    /// Physics steps simulated.
    pub steps: u64,
    /// Pelvis height at the start and end (m).
    pub start_height_m: f64,
    /// Pelvis height at the end (m).
    pub end_height_m: f64,
    /// Largest horizontal travel of the pelvis (m).
    pub max_travel_m: f64,
    /// When the robot was first seen fallen (s), if it fell.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fell_at_s: Option<f64>,
}

/// The gravity vector of a stand test: `g` along −z, tilted by the options' angles.
fn tilted_gravity(g: f64, opts: &StandOptions) -> Vector3<f64> {
    let (f, l) = (
        opts.forward_tilt_deg.to_radians(),
        opts.lateral_tilt_deg.to_radians(),
    );
    Vector3::new(f.tan(), l.tan(), -1.0).normalize() * g
}

/// Stands the robot from the standing pose under PD for `opts.seconds`, holding the standing
/// motor targets, with an optional push on the pelvis at half time.
pub fn stand(shared: Arc<SimShared>, opts: &StandOptions) -> Result<StandReport, SimError> {
    let cfg = &shared.config;
    let dt = cfg.dt;
    let decim = cfg.control_decimation;
    let mut env = DigitEnv::new(shared.clone(), opts.seed)?;
    let targets = shared.motor_positions(&shared.standing);
    let start = env.pelvis_height();
    let start_xy = env.state().root_pose.translation.vector.xy();
    let total = (opts.seconds / dt).round() as u64;
    let push_start = total / 2;
    let push_end = push_start + (opts.push_seconds / dt).round() as u64;
    let dir = opts
        .push_direction
        .try_normalize(1e-12)
        .unwrap_or_else(Vector3::x);
    let root = shared.mechanism.root;
    env.world_mut()
        .set_motor_targets(&shared.motors, &targets)?;
    if opts.forward_tilt_deg != 0.0 || opts.lateral_tilt_deg != 0.0 {
        env.set_gravity(tilted_gravity(cfg.gravity, opts).into());
    }

    let mut report = StandReport {
        fell: false,
        pelvis_drop_m: 0.0,
        nan: false,
        max_loop_error_m: env.world().max_loop_error(),
        max_joint_error_m: env.world().max_joint_error(),
        steps_per_s: 0.0,
        steps: 0,
        start_height_m: start,
        end_height_m: start,
        max_travel_m: 0.0,
        fell_at_s: None,
    };
    let t0 = Instant::now();
    let mut physics_time = 0.0;
    for k in 0..total {
        if opts.push_newtons != 0.0 {
            if k == push_start {
                env.world_mut().add_force(root, dir * opts.push_newtons);
            } else if k == push_end {
                env.world_mut().clear_forces();
            }
        }
        let s = Instant::now();
        let sane = env.step_physics();
        physics_time += s.elapsed().as_secs_f64();
        report.steps += 1;
        if !sane {
            report.nan = true;
            report.fell = true;
            report.fell_at_s = Some((k + 1) as f64 * dt);
            break;
        }
        if (k + 1) % decim as u64 == 0 || k + 1 == total {
            env.read_state();
            let h = env.pelvis_height();
            report.pelvis_drop_m = report.pelvis_drop_m.max(start - h);
            report.end_height_m = h;
            let xy = env.state().root_pose.translation.vector.xy();
            report.max_travel_m = report.max_travel_m.max((xy - start_xy).norm());
            report.max_loop_error_m = report.max_loop_error_m.max(env.world().max_loop_error());
            report.max_joint_error_m = report.max_joint_error_m.max(env.world().max_joint_error());
            if env.has_fallen() && !report.fell {
                report.fell = true;
                report.fell_at_s = Some((k + 1) as f64 * dt);
            }
        }
    }
    let _ = t0;
    report.steps_per_s = report.steps as f64 / physics_time.max(1e-9);
    Ok(report)
}

/// Result of a speed benchmark (the `wia sim bench --json` fields).
#[derive(Clone, Debug, Serialize)]
pub struct BenchReport {
    /// Physics steps per second, one world on one thread, standing under PD with the
    /// control loop (target update every `control_decimation` steps, state readback).
    pub steps_per_s: f64,
    /// Physics steps per CPU-second of the benchmarking thread (steadier on a shared machine).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cpu_steps_per_s: Option<f64>,
    /// Physics steps per second summed over the batch, when a batch was run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub batched_steps_per_s: Option<f64>,
    /// Number of environments in the batch.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub envs: Option<usize>,
    /// Worker threads of the batch.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub threads: Option<usize>,
    /// Control steps (actions) per second summed over the batch.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub batched_control_steps_per_s: Option<f64>,
    /// Time step (s) and substeps used.
    pub dt: f64,
    /// Solver iterations (substeps) per step.
    pub solver_iterations: usize,
    /// Episodes that ended in a fall or blow-up during the benchmark (should be 0).
    pub failures: u64,
}

/// One world on one thread: `seconds` of simulated standing through the control loop.
pub fn bench_single(shared: Arc<SimShared>, seconds: f64) -> Result<(f64, u64), SimError> {
    bench_single_cpu(shared, seconds).map(|(wall, _, f)| (wall, f))
}

/// As [`bench_single`], also returning steps per CPU second of the calling thread.
pub fn bench_single_cpu(
    shared: Arc<SimShared>,
    seconds: f64,
) -> Result<(f64, Option<f64>, u64), SimError> {
    let mut env = DigitEnv::new(shared.clone(), 0)?;
    let targets = shared.motor_positions(&shared.standing);
    let control_steps = (seconds / (shared.config.dt * shared.config.control_decimation as f64))
        .ceil()
        .max(1.0) as u64;
    let mut failures = 0;
    let c0 = thread_cpu_seconds();
    let t0 = Instant::now();
    for _ in 0..control_steps {
        let out = env.step(&targets)?;
        if out.fell || out.blew_up {
            failures += 1;
            env.reset()?;
        } else if out.truncated {
            env.reset()?;
        }
    }
    let wall = t0.elapsed().as_secs_f64();
    let steps = env.counters().physics_steps as f64;
    let cpu = match (c0, thread_cpu_seconds()) {
        (Some(a), Some(b)) if b > a => Some(steps / (b - a)),
        _ => None,
    };
    Ok((steps / wall, cpu, failures))
}

/// A batch of `envs` worlds on `threads` threads, `seconds` of simulated standing each.
pub fn bench_batch(
    shared: Arc<SimShared>,
    seconds: f64,
    envs: usize,
    threads: usize,
) -> Result<(f64, f64, u64), SimError> {
    let mut batch = BatchEnv::new(shared.clone(), envs, 0, threads)?;
    let targets = shared.motor_positions(&shared.standing);
    let actions: Vec<f64> = (0..envs).flat_map(|_| targets.iter().copied()).collect();
    let control_steps = (seconds / (shared.config.dt * shared.config.control_decimation as f64))
        .ceil()
        .max(1.0) as u64;
    let before = batch.counters();
    let t0 = Instant::now();
    for _ in 0..control_steps {
        batch.step(&actions, &NoHooks)?;
    }
    let wall = t0.elapsed().as_secs_f64();
    let after = batch.counters();
    let steps = (after.physics_steps - before.physics_steps) as f64;
    let failures = (after.falls + after.blow_ups) - (before.falls + before.blow_ups);
    Ok((
        steps / wall,
        (control_steps as f64 * envs as f64) / wall,
        failures,
    ))
}

/// Runs [`bench_single`] and, with `envs`, [`bench_batch`].
pub fn bench(
    shared: Arc<SimShared>,
    seconds: f64,
    envs: Option<usize>,
    threads: usize,
) -> Result<BenchReport, SimError> {
    let (single, cpu, mut failures) = bench_single_cpu(shared.clone(), seconds)?;
    let mut r = BenchReport {
        steps_per_s: single,
        cpu_steps_per_s: cpu,
        batched_steps_per_s: None,
        envs: None,
        threads: None,
        batched_control_steps_per_s: None,
        dt: shared.config.dt,
        solver_iterations: shared.config.solver.num_solver_iterations,
        failures: 0,
    };
    if let Some(n) = envs {
        let (steps, control, f) = bench_batch(shared, seconds, n, threads)?;
        r.batched_steps_per_s = Some(steps);
        r.batched_control_steps_per_s = Some(control);
        r.envs = Some(n);
        r.threads = Some(threads);
        failures += f;
    }
    r.failures = failures;
    Ok(r)
}
