//! `wia run SKILL_OR_CKPT --seconds S [--bag FILE] [--replay BAG] [--json]`: a trained skill
//! and the simulated Digit in one process (no DDS), through the policy runner's controller
//! and safety filter.

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use policy_runner::ControllerConfig;
use policy_runner::local::{RunFiles, replay, run_local};
use trainer::policy::Policy;

/// `wia run` arguments.
#[derive(Args)]
pub struct RunArgs {
    /// Skill name (see `wia skills`) or a checkpoint, run or skill directory.
    pub skill: String,
    /// Simulated seconds.
    #[arg(long, default_value_t = 10.0)]
    pub seconds: f64,
    /// Record what a user would see over DDS (joint_states, odom, imu, joint_targets,
    /// diagnostics) into this MCAP bag (`.mcap` file or rosbag2 directory).
    #[arg(long)]
    pub bag: Option<PathBuf>,
    /// Instead of simulating, feed this recorded bag's states to the policy and compare its
    /// targets with the recorded ones.
    #[arg(long, conflicts_with_all = ["bag", "gif"])]
    pub replay: Option<PathBuf>,
    /// Write an animated GIF of the run (side and front views, the reference ghosted,
    /// 12.5 frames/s).
    #[arg(long)]
    pub gif: Option<PathBuf>,
    /// Seconds to blend from the start pose into the skill.
    #[arg(long, default_value_t = policy_runner::ControllerConfig::default().blend_s)]
    pub blend_s: f64,
    /// Largest change of a motor target per control period (rad).
    #[arg(long, default_value_t = policy_runner::ControllerConfig::default().max_step_rad)]
    pub max_step_rad: f64,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// The skill named (library name or directory, as `wia run` resolves it) loaded for the
/// shipped Digit model with its default simulation.
pub fn load_skill(
    name_or_path: &str,
) -> anyhow::Result<(std::sync::Arc<digit_sim::SimShared>, Policy)> {
    let dir = policy_runner::local::resolve_skill(name_or_path)?;
    let shared = digit_sim::SimShared::new(
        robot_model::RobotModel::digit(),
        digit_sim::SimConfig::default(),
    )?;
    let policy =
        Policy::load(&dir, None, &shared).with_context(|| format!("loading {}", dir.display()))?;
    Ok((shared, policy))
}

/// Runs `wia run`.
pub fn run(a: RunArgs) -> anyhow::Result<()> {
    anyhow::ensure!(
        a.seconds.is_finite() && a.seconds > 0.0,
        "--seconds must be positive, got {}",
        a.seconds
    );
    let (shared, policy) = load_skill(&a.skill)?;
    let cfg = ControllerConfig {
        blend_s: a.blend_s,
        max_step_rad: a.max_step_rad,
    };
    if let Some(bag) = &a.replay {
        let r = replay(shared, policy, cfg, bag)?;
        if a.json {
            println!("{}", serde_json::to_string(&r)?);
        } else {
            println!(
                "{} recorded targets recomputed; largest difference {:.3e} rad",
                r.targets_compared, r.max_abs_diff_rad
            );
        }
        return Ok(());
    }
    let files = RunFiles {
        bag: a.bag.as_deref(),
        gif: a.gif.as_deref(),
    };
    let r = run_local(shared, policy, cfg, a.seconds, files)?;
    if a.json {
        println!("{}", serde_json::to_string(&r)?);
    } else {
        println!(
            "{}: {:.1} s, {} ({} falls), mean pelvis height {:.3} m, right-hand tracking {:.2} cm, \
             inference p50 {:.0} µs p99 {:.0} µs, {} target sets at {:.0} Hz{}{}",
            r.skill,
            r.seconds,
            if r.fell { "fell" } else { "stayed up" },
            r.falls,
            r.mean_pelvis_height_m,
            100.0 * r.tracking_error_m,
            r.inference_us_p50,
            r.inference_us_p99,
            r.targets_published,
            r.control_rate_hz,
            a.bag
                .as_ref()
                .map(|b| format!("; recorded {}", b.display()))
                .unwrap_or_default(),
            r.animation
                .as_ref()
                .map(crate::eval::describe_animation)
                .unwrap_or_default()
        );
    }
    Ok(())
}
