//! The physics-step sweep behind `SimConfig::training()`: for each time step × solver
//! setting at 50 Hz control, the fidelity checks against the fine model (`SimConfig::default`)
//! and the speed, as one JSON line per configuration.
//!
//! `cargo run --release -p digit_sim --example physics_sweep -- [REFERENCE.ref.json …]`
//!
//! Checks: standing 10 s (pelvis drop), 100 N × 0.1 s pushes in five directions, the largest
//! loop and hinge errors, and zero-action playback of each reference (its motor positions
//! and velocities as PD targets, from frame 0): the largest root distance from the fine
//! model's playback over the first 2 s, and when each falls. Speed: control steps per
//! CPU-second of one thread while standing.

use std::path::PathBuf;
use std::sync::Arc;

use digit_sim::scenarios::{StandOptions, bench_single_cpu, stand};
use digit_sim::{Articulation, DigitEnv, SimConfig, SimShared};
use nalgebra::Vector3;
use robot_model::RobotModel;
use robot_model::reference::ReferenceMotion;

/// Root positions at every control step of a playback, and the time of a fall.
type Playback = (Vec<Vector3<f64>>, Option<f64>);

/// Root positions at every control step of a zero-action playback, and the time of a fall.
fn playback(
    shared: &Arc<SimShared>,
    motion: &ReferenceMotion,
    seconds: f64,
    feedforward: bool,
) -> Result<Playback, Error> {
    let model = &shared.model;
    let mut env = DigitEnv::new(shared.clone(), 7)?;
    env.reset_to(&motion.state(model, 0)?)?;
    let ctrl_dt = shared.config.dt * shared.config.control_decimation as f64;
    let steps = ((seconds / ctrl_dt).round() as usize).min(motion.frames.len() - 1);
    let mut roots = Vec::with_capacity(steps);
    for k in 0..steps {
        let next = motion.state(model, k + 1)?;
        let q = shared.motor_positions(&next);
        let qd: Vec<f64> = shared
            .motors
            .state_index
            .iter()
            .map(|&s| next.qd[s])
            .collect();
        if feedforward {
            env.set_target_velocities(&qd)?;
        }
        let out = env.step(&q)?;
        roots.push(env.state().root_pose.translation.vector);
        if out.fell || out.blew_up {
            return Ok((roots, Some((k + 1) as f64 * ctrl_dt)));
        }
    }
    Ok((roots, None))
}

type Error = Box<dyn std::error::Error>;

/// One configuration of the sweep.
#[derive(Clone, Copy)]
struct Config {
    /// Physics step (s).
    dt: f64,
    /// Solver substeps per physics step.
    substeps: usize,
    /// PGS iterations per substep.
    pgs: usize,
    /// rapier's joint warm start.
    warmstart_joints: bool,
    /// Impulse joints or one multibody for the tree.
    articulation: Articulation,
}

const fn impulse(dt: f64, substeps: usize, pgs: usize) -> Config {
    Config {
        dt,
        substeps,
        pgs,
        warmstart_joints: false,
        articulation: Articulation::ImpulseJoints,
    }
}

/// At 50 Hz control.
const DEFAULT_CONFIGS: &[Config] = &[
    impulse(0.002, 2, 4),
    impulse(0.004, 2, 4),
    impulse(0.005, 1, 4),
    impulse(0.005, 2, 4),
    impulse(0.005, 2, 2),
    impulse(0.010, 1, 4),
    impulse(0.010, 2, 4),
    impulse(0.010, 4, 4),
    impulse(0.010, 5, 4),
    impulse(0.020, 4, 4),
];

fn main() -> Result<(), Error> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let custom = custom_configs(&args);
    let refs: Vec<PathBuf> = args
        .iter()
        .enumerate()
        .filter(|(i, a)| *a != "--configs" && (*i == 0 || args[i - 1] != "--configs"))
        .map(|(_, a)| PathBuf::from(a))
        .collect();
    let model = RobotModel::digit();
    let motions: Vec<(String, ReferenceMotion)> = refs
        .iter()
        .map(|p| {
            let name = p.file_name().map(|n| n.to_string_lossy().into_owned());
            Ok((name.unwrap_or_default(), ReferenceMotion::load(p)?))
        })
        .collect::<Result<_, Error>>()?;
    let configs = custom.as_deref().unwrap_or(DEFAULT_CONFIGS);
    let fine = SimShared::new(model.clone(), SimConfig::default())?;
    let fine_playback: Vec<_> = motions
        .iter()
        .map(|(_, m)| playback(&fine, m, 2.0, true))
        .collect::<Result<_, _>>()?;
    // Zero-action playback on the fine model without the velocity feed-forward, to 10 s.
    for (name, m) in &motions {
        let (_, ff) = playback(&fine, m, 10.0, true)?;
        let (_, no_ff) = playback(&fine, m, 10.0, false)?;
        let line = serde_json::json!({
            "reference": name,
            "fine_playback_fell_at_s": ff,
            "fine_playback_without_feedforward_fell_at_s": no_ff,
            "reference_s": m.duration(),
        });
        println!("{line}");
    }
    for &config in configs.iter() {
        let line = sweep_one(&model, config, &motions, &fine_playback)?;
        println!("{line}");
    }
    Ok(())
}

/// `--configs DT:SUBSTEPS:PGS[:w][:m],…` replaces the default list (`w`: joint warm start,
/// `m`: the tree as a multibody).
fn custom_configs(args: &[String]) -> Option<Vec<Config>> {
    args.iter()
        .position(|a| a == "--configs")
        .and_then(|i| args.get(i + 1))
        .map(|list| {
            list.split(',')
                .filter_map(|c| {
                    let v: Vec<&str> = c.split(':').collect();
                    let flag = |f: &str| v.iter().skip(3).any(|x| *x == f);
                    Some(Config {
                        dt: v.first()?.parse().ok()?,
                        substeps: v.get(1)?.parse().ok()?,
                        pgs: v.get(2)?.parse().ok()?,
                        warmstart_joints: flag("w"),
                        articulation: if flag("m") {
                            Articulation::Multibody
                        } else {
                            Articulation::ImpulseJoints
                        },
                    })
                })
                .collect()
        })
}

/// The checks and the speed of one configuration, as its JSON line.
fn sweep_one(
    model: &RobotModel,
    c: Config,
    motions: &[(String, ReferenceMotion)],
    fine_playback: &[Playback],
) -> Result<serde_json::Value, Error> {
    let cfg = SimConfig {
        dt: c.dt,
        control_decimation: (0.02 / c.dt).round() as usize,
        solver: digit_sim::SolverConfig {
            num_solver_iterations: c.substeps,
            num_internal_pgs_iterations: c.pgs,
            warmstart_joints: c.warmstart_joints,
            ..Default::default()
        },
        articulation: c.articulation,
        ..SimConfig::default()
    };
    let shared = SimShared::new(model.clone(), cfg)?;
    let st = stand(shared.clone(), &StandOptions::default())?;
    let pushes = pushes_survived(&shared)?;
    let (_, cpu, _) = bench_single_cpu(shared.clone(), 3.0)?;
    let physics_per_cpu_s = cpu.unwrap_or(f64::NAN);
    let mut plays = Vec::new();
    for ((name, m), (fine_roots, fine_fall)) in motions.iter().zip(fine_playback) {
        let (roots, fall) = playback(&shared, m, 2.0, true)?;
        let drift = roots
            .iter()
            .zip(fine_roots)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max);
        plays.push(serde_json::json!({
            "reference": name,
            "root_drift_vs_fine_m": drift,
            "fell_at_s": fall,
            "fine_fell_at_s": fine_fall,
        }));
    }
    Ok(serde_json::json!({
        "dt": c.dt,
        "control_decimation": shared.config.control_decimation,
        "substeps": c.substeps,
        "pgs": c.pgs,
        "warmstart_joints": c.warmstart_joints,
        "articulation": c.articulation,
        "solver_substeps_per_control_step": c.substeps * shared.config.control_decimation,
        "stands_10s": !st.fell,
        "pelvis_drop_m": st.pelvis_drop_m,
        "max_loop_error_m": st.max_loop_error_m,
        "max_joint_error_m": st.max_joint_error_m,
        "pushes_survived_of_5": pushes,
        "control_steps_per_cpu_s": physics_per_cpu_s / shared.config.control_decimation as f64,
        "playback": plays,
    }))
}

/// How many of five 100 N × 0.1 s pushes (±x, ±y, diagonal) the standing robot survives.
fn pushes_survived(shared: &Arc<SimShared>) -> Result<usize, Error> {
    let dirs = [
        Vector3::x(),
        -Vector3::x(),
        Vector3::y(),
        -Vector3::y(),
        Vector3::new(1.0, 1.0, 0.0),
    ];
    let mut pushes = 0;
    for d in dirs {
        let o = StandOptions {
            seconds: 4.0,
            push_newtons: 100.0,
            push_direction: d,
            ..Default::default()
        };
        if !stand(shared.clone(), &o)?.fell {
            pushes += 1;
        }
    }
    Ok(pushes)
}
