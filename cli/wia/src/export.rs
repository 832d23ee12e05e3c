//! `wia export SKILL --out DIR [--steps N] [--json]`: the trained actor as safetensors with
//! its observation normaliser, action map, reference motion and safety limits, a JSON
//! description (policy.json), a short recorded rollout on the simulated Digit to check a
//! reimplementation against, and the NumPy loader `wia_policy.py` that reproduces it.

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use policy_runner::ControllerConfig;

/// The NumPy loader, copied next to the export so the directory travels on its own.
const LOADER: &str = include_str!("../../../scripts/wia_policy.py");

/// `wia export` arguments.
#[derive(Args)]
pub struct ExportArgs {
    /// Skill name (`wia skills`) or a skill, run or checkpoint directory.
    pub skill: String,
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
    /// Control steps of the recorded rollout (50 per second).
    #[arg(long, default_value_t = 100)]
    pub steps: usize,
    /// Print the report as one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Runs `wia export`.
pub fn run(a: ExportArgs) -> anyhow::Result<()> {
    anyhow::ensure!(a.steps > 0, "--steps must be positive");
    let (shared, policy) = crate::run::load_skill(&a.skill)?;
    let mut report = policy_runner::export::export(
        policy,
        shared,
        &ControllerConfig::default(),
        a.steps,
        &a.out,
    )?;
    let loader = a.out.join("wia_policy.py");
    wia_runtime::bag::write_atomically(&loader, LOADER.as_bytes())
        .with_context(|| format!("writing {}", loader.display()))?;
    report.files.push("wia_policy.py".into());
    if a.json {
        println!("{}", serde_json::to_string(&report)?);
    } else {
        println!(
            "exported {} to {}: {} ({} observations → {} actions), {} recorded steps{}; check with `python3 {} {}`",
            report.skill,
            report.out,
            report.files.join(", "),
            report.observation_dim,
            report.action_dim,
            report.recorded_steps,
            if report.recorded_fell {
                " (the rollout fell and stopped)"
            } else {
                ""
            },
            loader.display(),
            report.out
        );
    }
    Ok(())
}
