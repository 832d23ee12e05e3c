//! A trained model directory (as shipped in `models/t2m/`): `config.json`,
//! `vqvae.safetensors`, `gpt.safetensors`, `mean.npy`, `std.npy`, `manifest.json`;
//! loading, saving, and text → motion generation.

use std::path::{Path, PathBuf};
use std::time::Instant;

use burn::module::Module;
use burn::store::{ModuleSnapshot, SafetensorsStore};
use burn::tensor::Device;
use human_motion::{FPS, FeatureStats, Motion};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::config::T2mConfig;
use crate::error::{Error, Result};
use crate::gpt::{Gpt, SampleOptions};
use crate::text::TextEncoder;
use crate::util::{int_tensor, read_json, to_vec};
use crate::vqvae::VqVae;

/// Saves a module's weights as safetensors, atomically.
pub fn save_weights<M: Module>(module: &M, path: &Path) -> Result<()> {
    let dir = path.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let replacement = atomic_file::Replacement::begin(path);
    let mut store = SafetensorsStore::from_file(replacement.temporary()).overwrite(true);
    module.save_into(&mut store).map_err(|e| Error::Weights {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    replacement.commit().map_err(|e| Error::io(path, e))
}

/// Loads safetensors weights into a module of the right shape; every parameter must
/// be present.
pub fn load_weights<M: Module>(module: &mut M, path: &Path) -> Result<()> {
    if !path.is_file() {
        return Err(Error::Model {
            path: path.to_path_buf(),
            reason: "missing".into(),
        });
    }
    let mut store = SafetensorsStore::from_file(path);
    let r = module.load_from(&mut store).map_err(|e| Error::Weights {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    if !r.missing.is_empty() || !r.errors.is_empty() {
        return Err(Error::Weights {
            path: path.to_path_buf(),
            reason: format!("missing {:?}, errors {:?}", r.missing, r.errors),
        });
    }
    Ok(())
}

/// What a model directory says about itself.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Manifest {
    /// Schema version.
    pub schema: u32,
    /// Training data, in words.
    pub data: String,
    /// VQ-VAE training steps.
    pub vqvae_steps: usize,
    /// Transformer training steps.
    pub gpt_steps: usize,
    /// Steps of decoder-only fine-tuning after the VQ-VAE (`t2m decoder`).
    #[serde(default)]
    pub decoder_finetune_steps: usize,
    /// Final losses and metrics.
    pub metrics: serde_json::Value,
}

/// The default shipped model directory: `$WIA_T2M_MODEL_DIR`, else `models/t2m` under
/// the workspace this crate was built in.
pub fn default_model_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("WIA_T2M_MODEL_DIR") {
        return PathBuf::from(d);
    }
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/t2m"))
}

/// A loaded text-to-motion model.
pub struct T2m {
    /// Sizes.
    pub config: T2mConfig,
    /// Feature normalisation.
    pub stats: FeatureStats,
    /// The VQ-VAE.
    pub vqvae: VqVae,
    /// The transformer.
    pub gpt: Gpt,
    /// The text encoder.
    pub text: TextEncoder,
    /// The device (flex).
    pub device: Device,
}

/// One generated motion and its timings.
#[derive(Debug, Clone)]
pub struct Generated {
    /// The motion (project frame, z up, facing +x at the start, 20 fps).
    pub motion: Motion,
    /// Codes sampled.
    pub codes: Vec<usize>,
    /// Milliseconds: text encoding, sampling, decoding (incl. features → joints).
    pub ms: [f64; 3],
}

impl Generated {
    /// Total generation time, ms.
    pub fn total_ms(&self) -> f64 {
        self.ms.iter().sum()
    }
}

/// Generation settings.
#[derive(Debug, Clone, Copy)]
pub struct GenerateOptions {
    /// Seed of the sampler.
    pub seed: u64,
    /// Wanted duration (rounded to whole codes of 0.2 s); `None` lets the model end.
    pub seconds: Option<f32>,
    /// Temperature.
    pub temperature: f32,
    /// Top-k.
    pub top_k: usize,
}

impl Default for GenerateOptions {
    fn default() -> Self {
        GenerateOptions {
            seed: 0,
            seconds: None,
            temperature: 1.0,
            top_k: 10,
        }
    }
}

impl T2m {
    /// Loads a model directory and the text encoder directory.
    pub fn load(model_dir: &Path, text_dir: &Path, device: &Device) -> Result<T2m> {
        let config: T2mConfig = read_json(&model_dir.join("config.json"))?;
        let stats = FeatureStats::load(&model_dir.join("mean.npy"), &model_dir.join("std.npy"))?;
        let mut vqvae = VqVae::new(&config.vqvae, device);
        load_weights(&mut vqvae, &model_dir.join("vqvae.safetensors"))?;
        let mut gpt = Gpt::new(&config.gpt, config.vqvae.codes, device);
        load_weights(&mut gpt, &model_dir.join("gpt.safetensors"))?;
        let text = TextEncoder::load(text_dir, device)?;
        Ok(T2m {
            config,
            stats,
            vqvae: vqvae.valid(),
            gpt: gpt.valid(),
            text,
            device: device.clone(),
        })
    }

    /// Loads on the CPU (burn's flex backend), the device every command uses.
    pub fn load_cpu(model_dir: &Path, text_dir: &Path) -> Result<T2m> {
        Self::load(model_dir, text_dir, &Device::flex())
    }

    /// Longest motion the transformer can produce, seconds.
    pub fn max_seconds(&self) -> f32 {
        ((self.gpt.block - 1) * self.config.vqvae.downsample()) as f32 / FPS
    }

    /// Generates a motion for a prompt (which must not be empty or whitespace).
    pub fn generate(&self, prompt: &str, opts: &GenerateOptions) -> Result<Generated> {
        if prompt.trim().is_empty() {
            return Err(Error::InvalidPrompt(
                "the prompt is empty or whitespace".into(),
            ));
        }
        let t0 = Instant::now();
        let emb = self.text.encode_one(prompt.trim())?;
        let t1 = Instant::now();
        let per = self.config.vqvae.downsample() as f32 / FPS;
        let codes_wanted = opts
            .seconds
            .map(|s| ((s / per).round() as usize).clamp(1, self.gpt.block - 1));
        let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
        let sample = SampleOptions {
            temperature: opts.temperature,
            top_k: opts.top_k,
            codes: codes_wanted,
        };
        let mut codes = self.gpt.sample(&emb, sample, &mut rng);
        if codes.is_empty() {
            // The model ended at once; one code (0.2 s) keeps the output well-formed.
            let mut s = sample;
            s.codes = Some(1);
            codes = self.gpt.sample(&emb, s, &mut rng);
        }
        let t2 = Instant::now();
        let motion = self.decode(&codes)?;
        let t3 = Instant::now();
        let ms = |a: Instant, b: Instant| (b - a).as_secs_f64() * 1e3;
        Ok(Generated {
            motion,
            codes,
            ms: [ms(t0, t1), ms(t1, t2), ms(t2, t3)],
        })
    }

    /// Decodes codes to a motion (features → joints; starts at the origin facing +x).
    pub fn decode(&self, codes: &[usize]) -> Result<Motion> {
        let l = codes.len();
        let t = int_tensor(
            codes.iter().map(|&c| c as i64).collect(),
            [1, l],
            &self.device,
        );
        let feats = to_vec(self.vqvae.decode(t));
        let f = self.stats.denormalize(FPS, &feats)?;
        Ok(f.to_motion())
    }
}
