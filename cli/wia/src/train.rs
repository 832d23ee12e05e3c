//! `wia train`: train a skill from a reference motion (PPO + AMP, `trainer`); an existing
//! output directory resumes, `--init` warm-starts from another checkpoint.

use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::Args;
use trainer::env::ActionMode;
use trainer::reference::PreparedReference;
use trainer::{TrainConfig, Trainer};

/// `wia train` arguments.
#[derive(Args)]
pub struct TrainArgs {
    /// Reference motion file (`*.ref.json`).
    pub reference: PathBuf,
    /// Run directory (checkpoints, progress.csv, reward_curve.png); resumes when it exists.
    #[arg(long)]
    pub out: PathBuf,
    /// Warm start from this checkpoint (weights, normalisers and an adaptive learning rate; fresh optimisers).
    #[arg(long)]
    pub init: Option<PathBuf>,
    /// Environment-step budget (total, including what a resumed run already did).
    #[arg(long)]
    pub steps: Option<u64>,
    /// Parallel environments.
    #[arg(long)]
    pub envs: Option<usize>,
    /// Training settings as JSON (a `trainer::TrainConfig`; missing fields take defaults).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Simulation threads.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Action parameterisation: residual (around the reference pose) or absolute.
    #[arg(long)]
    pub action_mode: Option<String>,
    /// Weight of the task (tracking) reward.
    #[arg(long)]
    pub task_weight: Option<f64>,
    /// Weight of the AMP style reward.
    #[arg(long)]
    pub style_weight: Option<f64>,
    /// On a warm start (--init), give the actor a fresh output layer (first actions ≈ 0).
    #[arg(long)]
    pub reset_actor_head: bool,
    /// Train under the paper's domain randomisation (observation and action noise 0.02,
    /// gravity 0.4, friction 0.7–1.3, masses ±10 %).
    #[arg(long)]
    pub randomize: bool,
    /// Skill name for the manifest (default: the output directory's name).
    #[arg(long)]
    pub name: Option<String>,
    /// Print one JSON object at the end instead of a progress bar.
    #[arg(long)]
    pub json: bool,
}

/// Runs `wia train`.
pub fn run(a: TrainArgs) -> anyhow::Result<()> {
    let cfg = config(&a)?;
    let model = robot_model::RobotModel::digit();
    let shared = digit_sim::SimShared::new(model, digit_sim::SimConfig::default())?;
    let reference =
        PreparedReference::load(&a.reference, &shared.model, &shared.motors.state_index)?;
    let name = a
        .name
        .clone()
        .or_else(|| a.out.file_name().map(|n| n.to_string_lossy().into_owned()))
        .unwrap_or_else(|| "skill".into());
    let mut t = Trainer::new(
        cfg,
        reference,
        &a.reference.display().to_string(),
        &a.out,
        a.init.as_deref(),
        &name,
    )?;
    let dir = t.train(a.json)?;
    report(&t, &dir, a.json);
    Ok(())
}

/// The training configuration: `--config` over the defaults, then the other flags.
fn config(a: &TrainArgs) -> anyhow::Result<TrainConfig> {
    let mut cfg = match &a.config {
        Some(p) => config_file(p)?,
        None => TrainConfig::default(),
    };
    if let Some(s) = a.steps {
        cfg.total_steps = s;
    }
    if let Some(n) = a.envs {
        cfg.envs = n;
    }
    if let Some(s) = a.seed {
        cfg.seed = s;
    }
    if let Some(t) = a.threads {
        cfg.threads = t;
    }
    if let Some(m) = &a.action_mode {
        cfg.imitation.action_mode = match m.as_str() {
            "residual" => ActionMode::Residual,
            "absolute" => ActionMode::Absolute,
            other => anyhow::bail!("unknown action mode '{other}' (residual or absolute)"),
        };
    }
    if a.randomize {
        cfg.sim.randomization = digit_sim::DomainRandomization::paper();
    }
    if a.reset_actor_head {
        cfg.warm_start_reset_actor_head = true;
    }
    if let Some(w) = a.task_weight {
        cfg.imitation.task_weight = w;
    }
    if let Some(w) = a.style_weight {
        cfg.imitation.style_weight = w;
    }
    Ok(cfg)
}

/// A `--config` file: a JSON `TrainConfig`, possibly partial.
fn config_file(p: &Path) -> anyhow::Result<TrainConfig> {
    let user: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?,
    )
    .with_context(|| format!("parsing {}", p.display()))?;
    // Fields the file leaves out take today's defaults (not the ones a stored run
    // without them reads back).
    wia_runtime::params::overlay_on(&TrainConfig::default(), user)
        .with_context(|| format!("{} is not a training configuration", p.display()))
}

/// The end of `wia train`: one JSON object, or a line.
fn report(t: &Trainer, dir: &Path, json: bool) {
    let steps_per_s = t.steps() as f64 / t.manifest.wall_s.max(1e-9);
    if !json {
        println!(
            "checkpoint {} after {} steps, {:.0} s ({:.0} environment steps/s)",
            dir.display(),
            t.steps(),
            t.manifest.wall_s,
            steps_per_s
        );
        return;
    }
    let last = t.manifest.history.last().cloned();
    let (collect, learn) = last
        .as_ref()
        .map(|m| (m.collect_steps_per_s, m.learn_samples_per_s))
        .unwrap_or_default();
    println!(
        "{}",
        serde_json::json!({
            "checkpoint": dir,
            "steps": t.steps(),
            "wall_s": t.manifest.wall_s,
            "steps_per_s": steps_per_s,
            "collect_steps_per_s": collect,
            "learn_samples_per_s": learn,
            "last": last,
        })
    );
}
