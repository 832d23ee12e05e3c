//! Speed and stand benchmark of the Digit simulation: one thread, two threads, batched.
//!
//! `sim_bench [--seconds S] [--envs N] [--repeats R] [--iterations I] [--pgs P] [--warmstart]
//! [--locked-springs] [--armature A] [--gain FRAGMENT=KP,KD] [--stand] [--push F]`: prints one JSON line per run and
//! the median of the repeats.

use std::sync::Arc;

use digit_sim::scenarios::{StandOptions, bench_batch, bench_single_cpu, stand};
use digit_sim::{SimConfig, SimShared, SpringModel};
use robot_model::RobotModel;
use stats::median;

fn arg<T: std::str::FromStr>(args: &[String], name: &str) -> Option<T> {
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .and_then(|v| v.parse().ok())
}

type Error = Box<dyn std::error::Error>;

fn main() -> Result<(), Error> {
    let args: Vec<String> = std::env::args().collect();
    let seconds: f64 = arg(&args, "--seconds").unwrap_or(5.0);
    let envs: usize = arg(&args, "--envs").unwrap_or(0);
    let repeats: usize = arg(&args, "--repeats").unwrap_or(3);
    let shared: Arc<SimShared> = SimShared::new(RobotModel::digit(), sim_config(&args)?)?;
    if args.iter().any(|a| a == "--stand") {
        let opts = StandOptions {
            seconds,
            push_newtons: arg(&args, "--push").unwrap_or(0.0),
            ..Default::default()
        };
        let r = stand(shared, &opts)?;
        println!("{}", serde_json::to_string(&r)?);
        return Ok(());
    }
    bench(&shared, seconds, envs, repeats)
}

/// The default simulation configuration with the command line's changes.
fn sim_config(args: &[String]) -> Result<SimConfig, Error> {
    let mut cfg = SimConfig::default();
    if let Some(i) = arg(args, "--iterations") {
        cfg.solver.num_solver_iterations = i;
    }
    if let Some(p) = arg(args, "--pgs") {
        cfg.solver.num_internal_pgs_iterations = p;
    }
    if let Some(n) = arg(args, "--stab") {
        cfg.solver.num_internal_stabilization_iterations = n;
    }
    if let Some(a) = arg(args, "--rod-inertia") {
        cfg.rod_inertia = a;
    }
    if let Some(m) = arg(args, "--min-body-mass") {
        cfg.min_body_mass = m;
    }
    if let Some(a) = arg(args, "--armature") {
        cfg.armature_inertia = a;
    }
    if let Some(d) = arg(args, "--dt") {
        cfg.dt = d;
    }
    cfg.solver.warmstart_joints |= args.iter().any(|a| a == "--warmstart");
    if args.iter().any(|a| a == "--pd-springs") {
        cfg.springs = SpringModel::Pd;
    }
    if args.iter().any(|a| a == "--no-motor-limits") {
        cfg.motor_joint_limits = false;
    }
    if args.iter().any(|a| a == "--no-passive-limits") {
        cfg.passive_joint_limits = false;
    }
    if let Some(k) = arg::<f64>(args, "--spring-rods") {
        cfg.rods = digit_sim::config::RodModel::DistanceSpring {
            stiffness: k,
            damping: arg(args, "--rod-damping").unwrap_or(k * 0.002),
        };
    }
    if args.iter().any(|a| a == "--coupled-rods") {
        cfg.rods = digit_sim::config::RodModel::Coupled;
    }
    if args.iter().any(|a| a == "--bodies-rods") {
        cfg.rods = digit_sim::config::RodModel::Bodies;
    }
    if args.iter().any(|a| a == "--explicit") {
        cfg.pd_mode = digit_sim::config::PdMode::ExplicitTorque;
    }
    if let Some(s) = arg::<f64>(args, "--kd-scale") {
        for (_, g) in cfg.pd.by_name.iter_mut() {
            g.kd *= s;
        }
    }
    override_gains(&mut cfg, args)?;
    Ok(cfg)
}

/// `--gain FRAGMENT=KP,KD` (repeatable) overrides one motor group's PD gains.
fn override_gains(cfg: &mut SimConfig, args: &[String]) -> Result<(), Error> {
    for w in args.windows(2).filter(|w| w[0] == "--gain") {
        let parsed = w[1].split_once('=').and_then(|(frag, g)| {
            let (kp, kd) = g.split_once(',')?;
            Some((frag.to_string(), kp.parse().ok()?, kd.parse().ok()?))
        });
        let Some((frag, kp, kd)) = parsed else {
            return Err(format!("--gain wants FRAGMENT=KP,KD, got {:?}", w[1]).into());
        };
        match cfg.pd.by_name.iter_mut().find(|(f, _)| *f == frag) {
            Some((_, g)) => *g = digit_sim::config::Gains { kp, kd },
            None => cfg
                .pd
                .by_name
                .insert(0, (frag, digit_sim::config::Gains { kp, kd })),
        }
    }
    Ok(())
}

/// The speed runs: one JSON line per repeat, then the medians.
fn bench(shared: &Arc<SimShared>, seconds: f64, envs: usize, repeats: usize) -> Result<(), Error> {
    let mut one = Vec::new();
    let mut batched = Vec::new();
    let mut cpus = Vec::new();
    for _ in 0..repeats {
        let (s, cpu, f) = bench_single_cpu(shared.clone(), seconds)?;
        one.push(s);
        let cpu = cpu.unwrap_or(f64::NAN);
        cpus.push(cpu);
        let mut line = format!(
            "{{\"one_thread_steps_per_s\":{s:.0},\"per_cpu_second\":{cpu:.0},\"failures\":{f}"
        );
        if envs > 0 {
            let (b1, _, _) = bench_batch(shared.clone(), seconds, envs, 1)?;
            let (b2, _, f2) = bench_batch(shared.clone(), seconds, envs, 2)?;
            batched.push((b1, b2));
            line += &format!(
                ",\"envs\":{envs},\"batched_1_thread\":{b1:.0},\"batched_2_threads\":{b2:.0},\"batch_failures\":{f2}"
            );
        }
        println!("{line}}}");
    }
    let mut summary = format!(
        "{{\"median_one_thread_steps_per_s\":{:.0},\"median_per_cpu_second\":{:.0}",
        median(&one),
        median(&cpus)
    );
    if !batched.is_empty() {
        summary += &format!(
            ",\"median_batched_1_thread\":{:.0},\"median_batched_2_threads\":{:.0}",
            median(&batched.iter().map(|b| b.0).collect::<Vec<_>>()),
            median(&batched.iter().map(|b| b.1).collect::<Vec<_>>())
        );
    }
    println!("{summary}}}");
    Ok(())
}
