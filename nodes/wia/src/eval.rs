//! `wia eval`: evaluate a checkpoint or a skill by name (deterministic policy).

use std::path::PathBuf;

use clap::Args;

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
    let dir = trainer::skills::find(&a.skill, &roots)
        .ok_or_else(|| anyhow::anyhow!("no checkpoint or skill named '{}'", a.skill))?;
    let r = trainer::eval::evaluate(
        &dir,
        a.reference.as_deref(),
        a.episodes,
        a.seconds,
        a.threads,
        a.seed,
    )?;
    if a.save {
        let ck = trainer::checkpoint::resolve(&dir)?;
        let p = ck.join(trainer::checkpoint::MANIFEST);
        let mut m: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&p)?)?;
        m["eval"] = serde_json::to_value(&r)?;
        trainer::checkpoint::write_atomic(&p, serde_json::to_string_pretty(&m)?.as_bytes())?;
    }
    if a.json {
        println!("{}", serde_json::to_string(&r)?);
    } else {
        println!(
            "fall rate {:.2}, mean episode {:.2} s, style reward {:.3}, right-hand tracking error {:.3} m ({} episodes of {} s)",
            r.fall_rate,
            r.mean_episode_len_s,
            r.style_reward,
            r.tracking_error_m,
            r.episodes,
            r.seconds
        );
    }
    Ok(())
}
