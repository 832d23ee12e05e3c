//! `wia eval`: evaluate a checkpoint or a skill by name (deterministic policy).

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use trainer::eval::{EvalOptions, EvalPhysics};

/// `wia eval` arguments.
#[derive(Args)]
pub struct EvalArgs {
    /// Checkpoint or run directory, or a skill name (`wia skills`).
    pub skill: String,
    /// Episodes (run in parallel).
    #[arg(long, default_value_t = 10)]
    pub episodes: usize,
    /// Episode length limit (s).
    #[arg(long, default_value_t = 10.0)]
    pub seconds: f64,
    /// Reference motion (default: the one the checkpoint names, or its `reference.ref.json`).
    #[arg(long)]
    pub reference: Option<PathBuf>,
    /// Simulation threads.
    #[arg(long, default_value_t = 2)]
    pub threads: usize,
    /// Seed of the evaluation environments.
    #[arg(long, default_value_t = 12345)]
    pub seed: u64,
    /// Start episodes at random reference frames (reference-state initialisation) instead
    /// of frame 0.
    #[arg(long)]
    pub random_phases: bool,
    /// The paper's domain randomisation during the episodes (observation and action noise
    /// 0.02, gravity 0.4).
    #[arg(long)]
    pub randomize: bool,
    /// Domain randomisation from a JSON file (`digit_sim::DomainRandomization` fields:
    /// observation_noise, action_noise, gravity_noise, friction_range, mass_scale_range),
    /// instead of --randomize's.
    #[arg(long, conflicts_with = "randomize")]
    pub randomization: Option<PathBuf>,
    /// Run on the fine simulation (the simulated driver's 2 ms steps) instead of the one the
    /// skill trained on.
    #[arg(long)]
    pub fine: bool,
    /// Write an animated GIF of the first episode (side and front views, the reference
    /// ghosted, 12.5 frames/s).
    #[arg(long)]
    pub gif: Option<PathBuf>,
    /// Store the result in the checkpoint's manifest (`eval`).
    #[arg(long)]
    pub save: bool,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Runs `wia eval`.
pub fn run(a: EvalArgs) -> anyhow::Result<()> {
    let roots = crate::skills::roots();
    let dir = skill_catalogue::find(&a.skill, &roots)
        .ok_or_else(|| anyhow::anyhow!("no checkpoint or skill named '{}'", a.skill))?;
    let opts = EvalOptions {
        episodes: a.episodes,
        seconds: a.seconds,
        threads: a.threads,
        seed: a.seed,
        random_phases: a.random_phases,
        randomization: match (&a.randomization, a.randomize) {
            (Some(p), _) => serde_json::from_str(
                &std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?,
            )
            .with_context(|| format!("parsing {} as a domain randomisation", p.display()))?,
            (None, true) => digit_sim::DomainRandomization::paper(),
            (None, false) => digit_sim::DomainRandomization::off(),
        },
        physics: if a.fine {
            EvalPhysics::Fine
        } else {
            EvalPhysics::Trained
        },
        gif: a.gif.clone(),
    };
    let r = trainer::eval::evaluate_with(&dir, a.reference.as_deref(), &opts)?;
    if a.save {
        trainer::eval::save_in_manifest(&dir, &r)?;
    }
    if a.json {
        println!("{}", serde_json::to_string(&r)?);
    } else {
        println!(
            "fall rate {:.2}, mean episode {:.2} s, root error {:.3} m, key-body error {:.3} m, distance {}, right-hand error {:.3} m, task reward {:.3}, style reward {:.3}{}{} ({} episodes of {} s){}",
            r.fall_rate,
            r.mean_episode_len_s,
            r.root_error_m,
            r.key_body_error_m,
            r.distance_ratio
                .map(|d| format!("{:.0} % of the reference's", 100.0 * d))
                .unwrap_or_else(|| "n/a (the reference stays in place)".into()),
            r.tracking_error_m,
            r.task_reward,
            r.style_reward,
            match (r.swing_foot_clearance_m, r.swing_foot_lifted_frac) {
                (Some(c), Some(f)) => format!(
                    ", swing foot {:.1} cm up, lifted {:.0} % of the single-support steps",
                    100.0 * c,
                    100.0 * f
                ),
                _ => String::new(),
            },
            r.flight_frac
                .map(|f| format!(
                    ", both feet off the ground in {:.0} % of the reference's flight steps",
                    100.0 * f
                ))
                .unwrap_or_default(),
            r.episodes,
            r.seconds,
            r.animation
                .as_ref()
                .map(describe_animation)
                .unwrap_or_default()
        );
        if a.randomization.is_some() || a.randomize {
            println!(
                "falls by gravity tilt: {}",
                describe_tilt_bins(&r.falls_by_tilt)
            );
        }
        if r.range_exits > 0 {
            println!(
                "{} of {} episodes took a joint more than {} rad past its limits (policy_runner refuses such states): {}",
                r.range_exits,
                r.episodes,
                robot_model::JOINT_RANGE_TOLERANCE,
                describe_range_exits(&r.episode_results)
            );
        }
    }
    Ok(())
}

/// "right_shoulder_roll 0.24 rad, …" for the episodes past the tolerance, worst first (five).
fn describe_range_exits(episodes: &[trainer::eval::EpisodeResult]) -> String {
    let mut past: Vec<_> = episodes.iter().filter(|e| e.left_runner_range()).collect();
    past.sort_by(|a, b| b.max_joint_overshoot.total_cmp(&a.max_joint_overshoot));
    past.iter()
        .take(5)
        .map(|e| {
            let joint = e.overshoot_joint.as_deref().unwrap_or("?");
            format!("{joint} {:.2} rad", e.max_joint_overshoot)
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// "0–1.5°: 0/84, …, ≥ 6°: 14/14".
fn describe_tilt_bins(bins: &[trainer::eval::TiltBin]) -> String {
    let bin = |b: &trainer::eval::TiltBin| match b.max_deg {
        Some(hi) => format!("{}–{hi}°: {}/{}", b.min_deg, b.falls, b.episodes),
        None => format!("≥ {}°: {}/{}", b.min_deg, b.falls, b.episodes),
    };
    bins.iter().map(bin).collect::<Vec<_>>().join(", ")
}

/// "; animation PATH (N frames, S s, K KB)" for the text output of `wia eval` and `wia run`.
pub fn describe_animation(a: &trainer::animation::AnimationReport) -> String {
    format!(
        "; animation {} ({} frames, {:.1} s, {} KB)",
        a.path,
        a.frames,
        a.seconds,
        a.bytes / 1024
    )
}
