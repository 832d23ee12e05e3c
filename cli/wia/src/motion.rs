//! `wia motion "PROMPT" --out FILE.npy`: text → human motion with the shipped
//! text_to_motion model (float32 (frames, 22, 3) metres, z up, facing +x at the start,
//! 20 fps).

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use text_to_motion::{GenerateOptions, T2m, default_model_dir, text};

/// Arguments of `wia motion`.
#[derive(Args)]
pub struct MotionArgs {
    /// What the person does, e.g. "a person waves with the right hand".
    pub prompt: String,
    /// Output .npy file.
    #[arg(long)]
    pub out: PathBuf,
    /// Sampler seed.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Length in seconds (0.2 s steps, at most 10 s); default: the model ends the motion.
    #[arg(long)]
    pub seconds: Option<f32>,
    /// Also draw a strip of stick figures into this PNG.
    #[arg(long)]
    pub frames_png: Option<PathBuf>,
    /// Print {"frames", "fps", "duration_s", "generation_ms"} as JSON.
    #[arg(long)]
    pub json: bool,
    /// Model directory (default: the shipped models/t2m).
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// all-MiniLM-L6-v2 directory (default: $WIA_TEXT_ENCODER_DIR or the cache).
    #[arg(long)]
    pub text_encoder: Option<PathBuf>,
    /// Sampling temperature.
    #[arg(long, default_value_t = 1.0)]
    pub temperature: f32,
    /// Sampling top-k.
    #[arg(long, default_value_t = 10)]
    pub top_k: usize,
}

/// Runs `wia motion`.
pub fn run(a: MotionArgs) -> Result<()> {
    if let Some(s) = a.seconds {
        anyhow::ensure!(
            s > 0.0 && s <= 10.0,
            "--seconds must be in (0, 10], got {s}"
        );
    }
    let model = a.model.unwrap_or_else(default_model_dir);
    let enc = a.text_encoder.unwrap_or_else(text::default_dir);
    let t2m = T2m::load_cpu(&model, &enc)
        .with_context(|| format!("loading the model from {}", model.display()))?;
    let g = t2m.generate(
        &a.prompt,
        &GenerateOptions {
            seed: a.seed,
            seconds: a.seconds,
            temperature: a.temperature,
            top_k: a.top_k,
        },
    )?;
    g.motion
        .save_npy(&a.out)
        .with_context(|| format!("writing {}", a.out.display()))?;
    if let Some(png) = &a.frames_png {
        text_to_motion::plot::stick_strip(
            png,
            &format!("\"{}\": generated human motion", a.prompt),
            &g.motion,
            8,
        )?;
    }
    let info = serde_json::json!({
        "frames": g.motion.num_frames(),
        "fps": g.motion.fps,
        "duration_s": g.motion.duration_s(),
        "generation_ms": g.total_ms(),
    });
    if a.json {
        println!("{info}");
    } else {
        println!(
            "{} frames ({:.2} s at {} fps) in {:.0} ms → {}",
            g.motion.num_frames(),
            g.motion.duration_s(),
            g.motion.fps,
            g.total_ms(),
            a.out.display()
        );
    }
    Ok(())
}
