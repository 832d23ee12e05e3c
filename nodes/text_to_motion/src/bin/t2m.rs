//! `t2m`: train, ship, evaluate and benchmark the text-to-motion model.
//!
//! ```text
//! t2m vqvae --dir RUN --steps 4000            # stage 1 on the corpus (resumes RUN)
//! t2m gpt   --dir RUN --steps 3000            # stage 2 on RUN's VQ-VAE
//! t2m vqvae --dir RUN --humanml3d ~/HumanML3D # the same on a real HumanML3D directory
//! t2m ship  --dir RUN --to models/t2m         # copy the weights the repository ships
//! t2m eval  --model models/t2m                # metrics on validation paraphrases
//! t2m bench --model models/t2m                # generation latency, one thread
//! ```

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::{Args, Parser, Subcommand};
use text_to_motion::data::{DEFAULT_CORPUS, Data, Source};
use text_to_motion::model::{Manifest, default_model_dir};
use text_to_motion::train::{
    DecoderFinetune, GptState, RunOptions, VqState, finetune_decoder, train_gpt, train_vqvae,
};
use text_to_motion::util::{read_json, write_json};
use text_to_motion::{T2mConfig, TextEncoder, text};

#[derive(Parser)]
#[command(
    name = "t2m",
    about = "Train, ship, evaluate and benchmark text_to_motion"
)]
struct Cli {
    #[command(subcommand)]
    command: Cmd,
}

#[derive(Args, Clone)]
struct DataArgs {
    /// Train on a HumanML3D directory instead of the procedural corpus.
    #[arg(long)]
    humanml3d: Option<PathBuf>,
    /// Corpus seed.
    #[arg(long, default_value_t = 1)]
    corpus_seed: u64,
    /// Corpus clips.
    #[arg(long, default_value_t = 2000)]
    corpus_clips: usize,
}

impl DataArgs {
    fn source(&self) -> Source {
        match &self.humanml3d {
            Some(d) => Source::Humanml3d { dir: d.clone() },
            None => Source::Corpus {
                seed: self.corpus_seed,
                count: self.corpus_clips,
            },
        }
    }
}

#[derive(Args, Clone)]
struct RunArgs {
    /// Run directory (checkpoints, curves); an existing one resumes.
    #[arg(long)]
    dir: PathBuf,
    /// Train until this step.
    #[arg(long)]
    steps: usize,
    /// Checkpoint every this many steps.
    #[arg(long, default_value_t = 200)]
    checkpoint_every: usize,
    /// Start afresh even if the run directory has a checkpoint.
    #[arg(long)]
    no_resume: bool,
    /// Stop (after a checkpoint) after this many minutes.
    #[arg(long)]
    max_minutes: Option<f64>,
    /// Model sizes as JSON (default: the built-in T2mConfig).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    #[command(flatten)]
    data: DataArgs,
}

impl RunArgs {
    fn options(&self) -> RunOptions {
        RunOptions {
            dir: self.dir.clone(),
            steps: self.steps,
            checkpoint_every: self.checkpoint_every.max(1),
            resume: !self.no_resume,
            seed: self.seed,
            max_seconds: self.max_minutes.map(|m| m * 60.0),
        }
    }
    fn config(&self) -> Result<T2mConfig> {
        let existing = self.dir.join("config.json");
        Ok(match &self.config {
            Some(p) => read_json(p)?,
            None if existing.is_file() && !self.no_resume => read_json(&existing)?,
            None => T2mConfig::default(),
        })
    }
}

#[derive(Subcommand)]
enum Cmd {
    /// Train the motion VQ-VAE.
    Vqvae(RunArgs),
    /// Train the text-conditioned transformer (needs the run's VQ-VAE).
    Gpt {
        #[command(flatten)]
        run: RunArgs,
        /// The all-MiniLM-L6-v2 directory.
        #[arg(long)]
        text_encoder: Option<PathBuf>,
    },
    /// Copy a finished run's model files into a model directory with a manifest.
    Ship {
        /// Run directory.
        #[arg(long)]
        dir: PathBuf,
        /// Model directory (default: models/t2m).
        #[arg(long)]
        to: Option<PathBuf>,
    },
    /// Fine-tune a model directory's VQ-VAE decoder in place, encoder and codebook fixed (the
    /// transformer's codes keep their meaning). Copy the model directory first.
    Decoder {
        /// Model directory to update.
        #[arg(long)]
        model: PathBuf,
        /// Steps.
        #[arg(long)]
        steps: usize,
        /// Learning rate (default: half the VQ-VAE's).
        #[arg(long)]
        lr: Option<f64>,
        /// Weight of the velocity term (default: the VQ-VAE's).
        #[arg(long)]
        vel_weight: Option<f32>,
        /// Seed.
        #[arg(long, default_value_t = 0)]
        seed: u64,
    },
    /// Evaluate a model on validation paraphrases.
    Eval {
        /// Model directory (default: models/t2m).
        #[arg(long)]
        model: Option<PathBuf>,
        /// The all-MiniLM-L6-v2 directory.
        #[arg(long)]
        text_encoder: Option<PathBuf>,
        /// Evaluator training steps (when the model has no evaluator.safetensors yet).
        #[arg(long, default_value_t = 1500)]
        evaluator_steps: usize,
        /// At most this many validation clips.
        #[arg(long)]
        max_clips: Option<usize>,
        /// Seed.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Sampling temperature (default: the generation default).
        #[arg(long, requires = "top_k")]
        temperature: Option<f32>,
        /// Sampling top-k, 0 for all codes (default: the generation default).
        #[arg(long, requires = "temperature")]
        top_k: Option<usize>,
        /// Write the report as JSON here.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Generation latency (one thread), p50 over prompts.
    Bench {
        /// Model directory.
        #[arg(long)]
        model: Option<PathBuf>,
        /// Seconds of motion per prompt.
        #[arg(long, default_value_t = 4.0)]
        seconds: f32,
        /// Number of prompts.
        #[arg(long, default_value_t = 20)]
        prompts: usize,
    },
}

fn main() -> Result<()> {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info")),
        )
        .with_writer(std::io::stderr)
        .init();
    match Cli::parse().command {
        Cmd::Vqvae(run) => vqvae(&run),
        Cmd::Gpt { run, text_encoder } => gpt(&run, text_encoder),
        Cmd::Decoder {
            model,
            steps,
            lr,
            vel_weight,
            seed,
        } => decoder(DecoderFinetune {
            model_dir: model,
            steps,
            lr,
            vel_weight,
            checkpoint_every: 200,
            seed,
        }),
        Cmd::Ship { dir, to } => ship(&dir, &to.unwrap_or_else(default_model_dir)),
        Cmd::Eval {
            model,
            text_encoder,
            evaluator_steps,
            max_clips,
            seed,
            temperature,
            top_k,
            out,
        } => {
            let r = text_to_motion::eval::evaluate(&text_to_motion::eval::EvalOptions {
                model: model.unwrap_or_else(default_model_dir),
                text_encoder: text_encoder.unwrap_or_else(text::default_dir),
                evaluator_steps,
                max_clips,
                seed,
                sampling: temperature.zip(top_k),
                out,
            })
            .context("evaluation")?;
            println!("{}", serde_json::to_string_pretty(&r)?);
            Ok(())
        }
        Cmd::Bench {
            model,
            seconds,
            prompts,
        } => {
            let r = text_to_motion::eval::bench(
                &model.unwrap_or_else(default_model_dir),
                seconds,
                prompts,
            )?;
            println!("{}", serde_json::to_string_pretty(&r)?);
            Ok(())
        }
    }
}

/// Stage 1: the motion VQ-VAE.
fn vqvae(run: &RunArgs) -> Result<()> {
    let config = run.config()?;
    let data = Data::load(&run.data.source(), None)?;
    tracing::info!(
        train = data.train.len(),
        validation = data.validation.len(),
        "data"
    );
    let st = train_vqvae(&config, &data, &run.options())?;
    tracing::info!(
        step = st.step,
        s_per_step = st.seconds_per_step,
        "vqvae done"
    );
    Ok(())
}

/// Stage 2: the text-conditioned transformer over the run's VQ-VAE codes.
fn gpt(run: &RunArgs, text_encoder: Option<PathBuf>) -> Result<()> {
    let config = run.config()?;
    let data = Data::load(&run.data.source(), None)?;
    let dir = text_encoder.unwrap_or_else(text::default_dir);
    let enc = TextEncoder::load(&dir, &burn::tensor::Device::flex())?;
    let st = train_gpt(&config, &data, &enc, &run.options())?;
    tracing::info!(step = st.step, s_per_step = st.seconds_per_step, "gpt done");
    Ok(())
}

/// Fine-tunes a model directory's decoder and records it in the manifest.
fn decoder(opts: DecoderFinetune) -> Result<()> {
    let model = &opts.model_dir;
    let stats = text_to_motion::human_motion::FeatureStats::load(
        &model.join("mean.npy"),
        &model.join("std.npy"),
    )?;
    let data = Data::load(&DEFAULT_CORPUS, Some(stats))?;
    let (rec, vel) = finetune_decoder(&data, &opts)?;
    let (steps, lr, vel_weight) = (opts.steps, opts.lr, opts.vel_weight);
    let mpath = model.join("manifest.json");
    let mut manifest: Manifest = read_json(&mpath)?;
    manifest.decoder_finetune_steps += steps;
    if let Some(m) = manifest.metrics.as_object_mut() {
        m.insert(
            "decoder_finetune_last".into(),
            serde_json::json!({"steps": steps, "lr": lr, "vel_weight": vel_weight,
                "rec": rec, "vel": vel}),
        );
    }
    write_json(&mpath, &manifest)?;
    println!(
        "{}",
        serde_json::json!({"steps": steps, "rec": rec, "vel": vel})
    );
    Ok(())
}

/// The files a model directory ships, copied from a finished run.
const SHIPPED: [&str; 7] = [
    "config.json",
    "mean.npy",
    "std.npy",
    "vqvae.safetensors",
    "gpt.safetensors",
    "vqvae_loss.png",
    "gpt_loss.png",
];

/// Copies a finished run's model files to `to` and writes its manifest.
fn ship(dir: &Path, to: &Path) -> Result<()> {
    std::fs::create_dir_all(to)?;
    for f in SHIPPED {
        let src = dir.join(f);
        if !src.is_file() {
            bail!("{} is missing: train both stages first", src.display());
        }
        let bytes = std::fs::read(&src)?;
        text_to_motion::util::write_atomic(&to.join(f), &bytes)?;
    }
    let vq: VqState = read_json(&dir.join("vqvae_state.json"))?;
    let gpt: GptState = read_json(&dir.join("gpt_state.json"))?;
    let source = if DEFAULT_CORPUS
        == (Source::Corpus {
            seed: 1,
            count: 2000,
        }) {
        "procedural corpus (human_motion::corpus), seed 1, 2000 clips".to_string()
    } else {
        format!("{DEFAULT_CORPUS:?}")
    };
    let m = Manifest {
        schema: 1,
        data: source,
        vqvae_steps: vq.step,
        gpt_steps: gpt.step,
        decoder_finetune_steps: 0,
        metrics: serde_json::json!({
            "vqvae_final": vq.losses.last(),
            "vqvae_seconds_per_step": vq.seconds_per_step,
            "gpt_final": gpt.losses.last(),
            "gpt_seconds_per_step": gpt.seconds_per_step,
        }),
    };
    write_json(&to.join("manifest.json"), &m)?;
    println!("shipped {} → {}", dir.display(), to.display());
    Ok(())
}
