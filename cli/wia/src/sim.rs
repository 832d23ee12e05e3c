//! `wia sim`: stand tests and speed benchmarks of the Digit simulation (`digit_sim`), with the
//! same model, time step and solver settings the trainer uses (`SimConfig::default()` or a
//! JSON configuration file).

use std::path::PathBuf;

use anyhow::Context;
use clap::Subcommand;
use digit_sim::scenarios::{StandOptions, bench, stand};
use digit_sim::{SimConfig, SimShared};
use robot_model::RobotModel;

/// `wia sim` subcommands.
#[derive(Subcommand)]
pub enum SimCommand {
    /// Stand from the standing pose under PD; optionally push the pelvis at half time.
    Stand {
        /// Simulated seconds.
        #[arg(long, default_value_t = 10.0)]
        seconds: f64,
        /// Push force on the pelvis (N, forward), for 0.1 s at half time.
        #[arg(long, default_value_t = 0.0)]
        push_newtons: f64,
        /// Gravity tilted forward by this angle (degrees): standing on a slope.
        #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
        forward_tilt_deg: f64,
        /// Gravity tilted toward the robot's left by this angle (degrees).
        #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
        lateral_tilt_deg: f64,
        /// Simulation settings as JSON (a `digit_sim::SimConfig`; missing fields take defaults).
        #[arg(long)]
        config: Option<PathBuf>,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Simulated steps per second: one world on one thread, and a batch with `--envs`.
    Bench {
        /// Simulated seconds per world.
        #[arg(long, default_value_t = 5.0)]
        seconds: f64,
        /// Also step a batch of this many worlds in parallel.
        #[arg(long)]
        envs: Option<usize>,
        /// Worker threads for the batch (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Simulation settings as JSON (a `digit_sim::SimConfig`).
        #[arg(long)]
        config: Option<PathBuf>,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
}

fn load_config(path: &Option<PathBuf>) -> anyhow::Result<SimConfig> {
    match path {
        None => Ok(SimConfig::default()),
        Some(p) => {
            let text =
                std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
            serde_json::from_str(&text).with_context(|| format!("parsing {}", p.display()))
        }
    }
}

/// Runs a `wia sim` subcommand.
pub fn run(cmd: SimCommand) -> anyhow::Result<()> {
    match cmd {
        SimCommand::Stand {
            seconds,
            push_newtons,
            forward_tilt_deg,
            lateral_tilt_deg,
            config,
            json,
        } => {
            anyhow::ensure!(seconds > 0.0, "--seconds must be positive");
            anyhow::ensure!(
                forward_tilt_deg.abs() < 90.0 && lateral_tilt_deg.abs() < 90.0,
                "--forward-tilt-deg and --lateral-tilt-deg must be within ±90°"
            );
            let shared = SimShared::new(RobotModel::digit(), load_config(&config)?)?;
            let opts = StandOptions {
                seconds,
                push_newtons,
                forward_tilt_deg,
                lateral_tilt_deg,
                ..Default::default()
            };
            let r = stand(shared, &opts)?;
            if json {
                println!("{}", serde_json::to_string(&r)?);
            } else {
                println!(
                    "{} after {seconds} s{}{}: pelvis drop {:.1} mm, max loop error {:.3} mm, max hinge error {:.3} mm, {:.0} steps/s{}",
                    if r.fell { "fell" } else { "standing" },
                    if push_newtons != 0.0 {
                        format!(" (pushed {push_newtons} N for 0.1 s)")
                    } else {
                        String::new()
                    },
                    r.fell_at_s
                        .map_or(String::new(), |t| format!(" (fell at {t:.2} s)")),
                    r.pelvis_drop_m * 1e3,
                    r.max_loop_error_m * 1e3,
                    r.max_joint_error_m * 1e3,
                    r.steps_per_s,
                    if r.nan { ", simulation blew up" } else { "" },
                );
            }
            Ok(())
        }
        SimCommand::Bench {
            seconds,
            envs,
            threads,
            config,
            json,
        } => {
            anyhow::ensure!(seconds > 0.0, "--seconds must be positive");
            let shared = SimShared::new(RobotModel::digit(), load_config(&config)?)?;
            let threads = threads
                .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
            let r = bench(shared, seconds, envs, threads)?;
            if json {
                println!("{}", serde_json::to_string(&r)?);
            } else {
                println!(
                    "one world, one thread: {:.0} physics steps/s (dt {} s, {} solver iterations)",
                    r.steps_per_s, r.dt, r.solver_iterations
                );
                if let (Some(b), Some(n), Some(t)) = (r.batched_steps_per_s, r.envs, r.threads) {
                    println!("{n} worlds on {t} threads: {b:.0} physics steps/s in total");
                }
            }
            Ok(())
        }
    }
}
