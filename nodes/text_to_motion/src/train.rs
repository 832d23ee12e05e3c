//! Training of both stages with progress bars, periodic atomic checkpoints, resume
//! and loss curves. A run directory holds `config.json`, `mean.npy`/`std.npy`,
//! `vqvae.safetensors` + `vqvae_state.json` (step, codebook EMA statistics, losses),
//! `gpt.safetensors` + `gpt_state.json`, `embeddings.bin` and `*_loss.png`; a finished
//! run directory is a model directory ([`crate::model::T2m::load`]).
//!
//! Resume restores weights, step, EMA statistics and the loss history; the Adam moments
//! start afresh (safetensors does not keep parameter ids), which costs a few hundred
//! steps of warm-up.

use std::path::{Path, PathBuf};
use std::time::Instant;

use burn::module::Module;
use burn::nn::loss::SmoothL1LossConfig;
use burn::optim::{AdamConfig, GradientsParams};
use burn::tensor::{Device, Tensor};
use human_motion::FEATURE_DIM;
use indicatif::{ProgressBar, ProgressStyle};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::config::{GptConfig, T2mConfig, VqConfig};
use crate::data::{Data, EmbeddingCache};
use crate::error::{Error, Result};
use crate::gpt::Gpt;
use crate::model::{load_weights, save_weights};
use crate::text::TextEncoder;
use crate::util::{int_tensor, read_json, tensor, to_ivec, to_vec, write_json};
use crate::vqvae::VqVae;

/// Settings of one training run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Run directory.
    pub dir: PathBuf,
    /// Train until this step.
    pub steps: usize,
    /// Checkpoint every this many steps.
    pub checkpoint_every: usize,
    /// Continue from the run directory's checkpoint when there is one.
    pub resume: bool,
    /// Seed.
    pub seed: u64,
    /// Stop after this many seconds (checkpointing first), if set.
    pub max_seconds: Option<f64>,
}

/// Saved training state of the VQ-VAE besides its weights.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct VqState {
    /// Steps done.
    pub step: usize,
    /// EMA of code usage counts, K.
    pub code_count: Vec<f32>,
    /// EMA of code sums, K × D.
    pub code_sum: Vec<f32>,
    /// Loss history: (step, total, reconstruction, commitment, codes in use).
    pub losses: Vec<(usize, f32, f32, f32, usize)>,
    /// Seconds per step (recent mean).
    pub seconds_per_step: f64,
}

/// Saved training state of the transformer besides its weights.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct GptState {
    /// Steps done.
    pub step: usize,
    /// Loss history: (step, cross-entropy, accuracy).
    pub losses: Vec<(usize, f32, f32)>,
    /// Seconds per step (recent mean).
    pub seconds_per_step: f64,
}

fn bar(total: usize, done: usize, what: &str) -> ProgressBar {
    let pb = ProgressBar::new(total as u64).with_style(
        ProgressStyle::with_template(&format!(
            "{what} {{bar:30}} {{pos}}/{{len}} {{per_sec}} eta {{eta}} {{msg}}"
        ))
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    pb.set_position(done as u64);
    pb
}

/// Writes the config and statistics of a run (first call) or checks they match.
pub fn prepare_run_dir(dir: &Path, config: &T2mConfig, data: &Data) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let cfg = dir.join("config.json");
    if cfg.is_file() {
        let old: T2mConfig = read_json(&cfg)?;
        if old != *config {
            return Err(Error::Model {
                path: cfg,
                reason: "the run directory was made with another configuration; use a new --dir"
                    .into(),
            });
        }
    } else {
        write_json(&cfg, config)?;
    }
    data.stats
        .save(&dir.join("mean.npy"), &dir.join("std.npy"))?;
    Ok(())
}

/// A random batch of training windows `[B, W, 263]` (items shorter than the window
/// are skipped).
fn vq_batch(data: &Data, c: &VqConfig, rng: &mut impl Rng, device: &Device) -> Tensor<3> {
    let long: Vec<usize> = (0..data.train.len())
        .filter(|&i| data.train[i].frames >= c.window)
        .collect();
    let mut buf = Vec::with_capacity(c.batch * c.window * FEATURE_DIM);
    for _ in 0..c.batch {
        let it = &data.train[long[rng.random_range(0..long.len())]];
        let s = rng.random_range(0..=it.frames - c.window);
        buf.extend_from_slice(&it.norm[s * FEATURE_DIM..(s + c.window) * FEATURE_DIM]);
    }
    tensor(buf, [c.batch, c.window, FEATURE_DIM], device)
}

fn vel(x: Tensor<3>) -> Tensor<3> {
    let t = x.dims()[1];
    x.clone().narrow(1, 1, t - 1) - x.narrow(1, 0, t - 1)
}

/// The VQ-VAE's reconstruction terms (T2M-GPT): smooth-L1 of the features and of their
/// frame-to-frame velocities, `(features, velocities)`.
fn reconstruction_losses(recon: Tensor<3>, x: Tensor<3>) -> (Tensor<1>, Tensor<1>) {
    let l1 = SmoothL1LossConfig::new().init();
    let rec = l1.forward(recon.clone(), x.clone()).mean();
    let v = l1.forward(vel(recon), vel(x)).mean();
    (rec, v)
}

/// Steps timed since the last progress report, for the seconds-per-step mean.
#[derive(Default)]
struct StepTimes {
    steps: usize,
    seconds: f64,
}

impl StepTimes {
    fn add(&mut self, t0: Instant) {
        self.steps += 1;
        self.seconds += t0.elapsed().as_secs_f64();
    }
    /// Mean seconds per step since the last call.
    fn take_mean(&mut self) -> f64 {
        let mean = self.seconds / self.steps as f64;
        *self = StepTimes::default();
        mean
    }
}

/// Whether training step `step` reports progress (loss history, progress bar).
fn reports(step: usize, opts: &RunOptions) -> bool {
    step.is_multiple_of(10) || step == opts.steps
}

/// Trains (or continues training) the VQ-VAE.
pub fn train_vqvae(config: &T2mConfig, data: &Data, opts: &RunOptions) -> Result<VqState> {
    let c = &config.vqvae;
    prepare_run_dir(&opts.dir, config, data)?;
    let device = Device::flex().autodiff();
    let wpath = opts.dir.join("vqvae.safetensors");
    let spath = opts.dir.join("vqvae_state.json");
    let mut model = VqVae::new(c, &device);
    let mut state = VqState::default();
    if opts.resume && wpath.is_file() && spath.is_file() {
        load_weights(&mut model, &wpath)?;
        state = read_json(&spath)?;
        tracing::info!(step = state.step, "resuming the VQ-VAE");
    }
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed ^ state.step as u64);
    let mut optim = AdamConfig::new().init();
    let pb = bar(opts.steps, state.step, "vqvae");
    let start = Instant::now();
    let mut times = StepTimes::default();
    while state.step < opts.steps {
        let t0 = Instant::now();
        let x = vq_batch(data, c, &mut rng, &device);
        let out = model.forward_train(x.clone());
        let (rec, v) = reconstruction_losses(out.recon, x);
        let loss = rec.clone()
            + v.mul_scalar(c.vel_weight)
            + out.commit.clone().mul_scalar(c.beta).reshape([1]).sum();
        let lr = c.lr * (state.step as f64 / 200.0).clamp(0.05, 1.0);
        let grads = GradientsParams::from_grads(loss.backward(), &model);
        model = optim.step(lr, model, grads);
        let z = to_vec(out.latents.inner());
        let codes = to_ivec(out.codes.inner());
        let (cb, used) = state.update_codebook(c, &z, &codes, &mut rng);
        model.set_codebook(tensor(cb, [c.codes, c.code_dim], &device));

        state.step += 1;
        times.add(t0);
        if reports(state.step, opts) {
            let losses = (
                to_vec(loss.inner())[0],
                to_vec(rec.inner())[0],
                to_vec(out.commit.inner())[0],
            );
            state.record(losses, used, c.codes, times.take_mean(), &pb);
        }
        pb.set_position(state.step as u64);
        let out_of_time = checkpoint_if_due(opts, start, state.step, || {
            save_weights(&model.valid(), &wpath)?;
            write_json(&spath, &state)?;
            state.plot_losses(&opts.dir)
        })?;
        if out_of_time {
            break;
        }
    }
    pb.finish();
    Ok(state)
}

impl VqState {
    /// EMA codebook update with dead-code reset (T2M-GPT's QuantizeEMAReset) from a
    /// batch's latents `z` (one `code_dim` row per code) and their nearest codes: the new
    /// codebook, K × D, and how many codes are in use.
    fn update_codebook(
        &mut self,
        c: &VqConfig,
        z: &[f32],
        codes: &[i64],
        rng: &mut impl Rng,
    ) -> (Vec<f32>, usize) {
        let (k, dim) = (c.codes, c.code_dim);
        let n = codes.len();
        if self.code_count.is_empty() {
            // Initialise the codebook from encoder outputs.
            self.code_sum = (0..k)
                .flat_map(|i| z[(i % n) * dim..(i % n + 1) * dim].to_vec())
                .collect();
            self.code_count = vec![1.0; k];
        }
        let mut cnt = vec![0f32; k];
        let mut sum = vec![0f32; k * dim];
        for (i, &code) in codes.iter().enumerate() {
            let code = code as usize;
            cnt[code] += 1.0;
            for d in 0..dim {
                sum[code * dim + d] += z[i * dim + d];
            }
        }
        let g = c.ema_decay;
        let mut cb = vec![0f32; k * dim];
        let mut used = 0;
        for j in 0..k {
            self.code_count[j] = g * self.code_count[j] + (1.0 - g) * cnt[j];
            for d in 0..dim {
                self.code_sum[j * dim + d] =
                    g * self.code_sum[j * dim + d] + (1.0 - g) * sum[j * dim + d];
            }
            if self.code_count[j] >= 1.0 {
                used += 1;
                for d in 0..dim {
                    cb[j * dim + d] = self.code_sum[j * dim + d] / self.code_count[j];
                }
            } else {
                // Dead code: restart at a random latent of this batch.
                let r = rng.random_range(0..n);
                cb[j * dim..(j + 1) * dim].copy_from_slice(&z[r * dim..(r + 1) * dim]);
                self.code_sum[j * dim..(j + 1) * dim].copy_from_slice(&z[r * dim..(r + 1) * dim]);
                self.code_count[j] = 1.0;
            }
        }
        (cb, used)
    }

    /// Adds the (total, reconstruction, commitment) losses of this step to the history
    /// and the progress bar (and the log every 100 steps).
    fn record(
        &mut self,
        (total, r, cm): (f32, f32, f32),
        used: usize,
        k: usize,
        seconds_per_step: f64,
        pb: &ProgressBar,
    ) {
        self.losses.push((self.step, total, r, cm, used));
        self.seconds_per_step = seconds_per_step;
        pb.set_message(format!(
            "loss {total:.4} rec {r:.4} commit {cm:.4} used {used}/{k}"
        ));
        if self.step.is_multiple_of(100) {
            tracing::info!(
                step = self.step,
                loss = total,
                rec = r,
                commit = cm,
                used,
                s_per_step = self.seconds_per_step,
                "vqvae"
            );
        }
    }

    /// `vqvae_loss.png` in the run directory.
    fn plot_losses(&self, dir: &Path) -> Result<()> {
        let at = |k: fn(&(usize, f32, f32, f32, usize)) -> f32| -> Vec<(f32, f32)> {
            self.losses.iter().map(|l| (l.0 as f32, k(l))).collect()
        };
        let (total, rec, commit) = (at(|l| l.1), at(|l| l.2), at(|l| l.3));
        crate::plot::loss_curve(
            &dir.join("vqvae_loss.png"),
            &format!("VQ-VAE training losses: {}", dir.display()),
            &[
                ("total", &total),
                ("reconstruction", &rec),
                ("commitment", &commit),
            ],
        )
    }
}

/// Runs `save` (weights, state, loss curve) when a checkpoint is due after training step
/// `step`: every `checkpoint_every` steps, at the last step, and when the time budget has run
/// out. Returns whether it ran out (the loop stops, its checkpoint written).
fn checkpoint_if_due(
    opts: &RunOptions,
    start: Instant,
    step: usize,
    save: impl FnOnce() -> Result<()>,
) -> Result<bool> {
    let out_of_time = opts
        .max_seconds
        .is_some_and(|m| start.elapsed().as_secs_f64() > m);
    if step.is_multiple_of(opts.checkpoint_every) || step == opts.steps || out_of_time {
        save()?;
        if out_of_time {
            tracing::info!(step, "time budget reached; checkpoint written");
        }
    }
    Ok(out_of_time)
}

/// Code sequences of the training motions (4 frame offsets each, as augmentation),
/// with the motion's index.
pub fn tokenize(
    vq: &VqVae,
    data: &Data,
    down: usize,
    max_codes: usize,
    device: &Device,
) -> Vec<(usize, Vec<usize>)> {
    let mut out = Vec::new();
    for (i, it) in data.train.iter().enumerate() {
        for off in 0..down {
            let frames = ((it.frames.saturating_sub(off)) / down * down).min(max_codes * down);
            if frames < down {
                continue;
            }
            let x = tensor(
                it.norm[off * FEATURE_DIM..(off + frames) * FEATURE_DIM].to_vec(),
                [1, frames, FEATURE_DIM],
                device,
            );
            let codes = to_ivec(vq.encode(x))
                .into_iter()
                .map(|c| c as usize)
                .collect();
            out.push((i, codes));
        }
    }
    out
}

/// Trains (or continues training) the transformer on a trained VQ-VAE in the same run
/// directory.
pub fn train_gpt(
    config: &T2mConfig,
    data: &Data,
    text: &TextEncoder,
    opts: &RunOptions,
) -> Result<GptState> {
    let c = &config.gpt;
    let k = config.vqvae.codes;
    prepare_run_dir(&opts.dir, config, data)?;
    let (seqs, cache) = gpt_inputs(config, data, text, &opts.dir)?;

    let device = Device::flex().autodiff();
    let wpath = opts.dir.join("gpt.safetensors");
    let spath = opts.dir.join("gpt_state.json");
    let mut model = Gpt::new(c, k, &device);
    let mut state = GptState::default();
    if opts.resume && wpath.is_file() && spath.is_file() {
        load_weights(&mut model, &wpath)?;
        state = read_json(&spath)?;
        tracing::info!(step = state.step, "resuming the transformer");
    }
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed ^ (state.step as u64) << 1);
    let mut optim = AdamConfig::new().init();
    let pb = bar(opts.steps, state.step, "gpt");
    let start = Instant::now();
    let mut times = StepTimes::default();
    while state.step < opts.steps {
        let t0 = Instant::now();
        let batch = GptBatch::draw(&seqs, data, &cache, c, k, &mut rng);
        let (b, lmax, s) = (c.batch, batch.lmax, batch.lmax + 1);
        let logits = model.forward(
            tensor(batch.emb, [b, crate::text::EMBED_DIM], &device),
            int_tensor(batch.inp, [b, lmax], &device),
        );
        let targets = int_tensor(batch.tgt.clone(), [b, s], &device);
        let w = batch.weight;
        let loss = Gpt::loss(logits.clone(), targets, tensor(w.clone(), [b, s], &device));
        let lr = c.lr * (state.step as f64 / 200.0).clamp(0.05, 1.0);
        let grads = GradientsParams::from_grads(loss.backward(), &model);
        model = optim.step(lr, model, grads);
        state.step += 1;
        times.add(t0);
        if reports(state.step, opts) {
            let l = to_vec(loss.inner())[0];
            let acc = accuracy(&to_ivec(logits.inner().argmax(2)), &batch.tgt, &w);
            state.record(l, acc, times.take_mean(), &pb);
        }
        pb.set_position(state.step as u64);
        let out_of_time = checkpoint_if_due(opts, start, state.step, || {
            save_weights(&model.valid(), &wpath)?;
            write_json(&spath, &state)?;
            let pts: Vec<(f32, f32)> = state.losses.iter().map(|l| (l.0 as f32, l.1)).collect();
            crate::plot::loss_curve(
                &opts.dir.join("gpt_loss.png"),
                &format!("GPT training loss: {}", opts.dir.display()),
                &[("cross-entropy of the next code", &pts)],
            )
        })?;
        if out_of_time {
            break;
        }
    }
    pb.finish();
    Ok(state)
}

/// A training motion's code sequence, with the motion's index.
type Tokenized = (usize, Vec<usize>);

/// What the transformer trains on: the training motions as code sequences (through the
/// run's VQ-VAE) and their captions' embeddings (cached in the run directory).
fn gpt_inputs(
    config: &T2mConfig,
    data: &Data,
    text: &TextEncoder,
    dir: &Path,
) -> Result<(Vec<Tokenized>, EmbeddingCache)> {
    let plain = Device::flex();
    let mut vq = VqVae::new(&config.vqvae, &plain);
    load_weights(&mut vq, &dir.join("vqvae.safetensors"))?;
    tracing::info!("tokenising the training motions");
    let seqs = tokenize(
        &vq,
        data,
        config.vqvae.downsample(),
        config.gpt.block - 1,
        &plain,
    );
    let epath = dir.join("embeddings.bin");
    let mut cache = EmbeddingCache::load(&epath)?;
    cache.fill(text, data.train.iter().flat_map(|it| it.captions.clone()))?;
    cache.save(&epath)?;
    Ok((seqs, cache))
}

/// A transformer training batch, flattened row by row.
struct GptBatch {
    /// Caption embeddings, B × 384.
    emb: Vec<f32>,
    /// Input codes (corrupted, padded), B × `lmax`.
    inp: Vec<i64>,
    /// Target codes (the sequence, then its end), B × (`lmax` + 1).
    tgt: Vec<i64>,
    /// Loss weight of each target: 1, or 0 past the end.
    weight: Vec<f32>,
    /// Longest code sequence in the batch.
    lmax: usize,
}

impl GptBatch {
    /// Random sequences, each with one of its motion's captions. Codes `k` (end) and
    /// `k + 1` (padding) follow the codebook's.
    fn draw(
        seqs: &[Tokenized],
        data: &Data,
        cache: &EmbeddingCache,
        c: &GptConfig,
        k: usize,
        rng: &mut impl Rng,
    ) -> GptBatch {
        let (end, pad) = (k as i64, (k + 1) as i64);
        let batch: Vec<&Tokenized> = (0..c.batch)
            .map(|_| &seqs[rng.random_range(0..seqs.len())])
            .collect();
        let lmax = batch.iter().map(|s| s.1.len()).max().unwrap_or(1);
        let s = lmax + 1;
        let (mut inp, mut tgt, mut w, mut emb) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for (item, codes) in &batch {
            let it = &data.train[*item];
            let cap = &it.captions[rng.random_range(0..it.captions.len())];
            emb.extend_from_slice(cache.get(cap));
            for j in 0..lmax {
                inp.push(if j < codes.len() {
                    // T2M-GPT's corruption: keep a code with probability pkeep, else a random one.
                    if rng.random::<f32>() < c.pkeep {
                        codes[j] as i64
                    } else {
                        rng.random_range(0..k) as i64
                    }
                } else {
                    pad
                });
            }
            for j in 0..s {
                let (t, wt) = match j.cmp(&codes.len()) {
                    std::cmp::Ordering::Less => (codes[j] as i64, 1.0),
                    std::cmp::Ordering::Equal => (end, 1.0),
                    std::cmp::Ordering::Greater => (0, 0.0),
                };
                tgt.push(t);
                w.push(wt);
            }
        }
        GptBatch {
            emb,
            inp,
            tgt,
            weight: w,
            lmax,
        }
    }
}

/// Share of the weighted targets that the predictions hit.
fn accuracy(pred: &[i64], tgt: &[i64], w: &[f32]) -> f32 {
    let (mut hit, mut tot) = (0f32, 0f32);
    for i in 0..pred.len() {
        if w[i] > 0.0 {
            tot += 1.0;
            hit += (pred[i] == tgt[i]) as i32 as f32;
        }
    }
    hit / tot
}

impl GptState {
    /// Adds this step's cross-entropy and accuracy to the history and the progress bar
    /// (and the log every 100 steps).
    fn record(&mut self, l: f32, acc: f32, seconds_per_step: f64, pb: &ProgressBar) {
        self.losses.push((self.step, l, acc));
        self.seconds_per_step = seconds_per_step;
        pb.set_message(format!("ce {l:.3} acc {acc:.3}"));
        if self.step.is_multiple_of(100) {
            tracing::info!(
                step = self.step,
                ce = l,
                acc,
                s_per_step = self.seconds_per_step,
                "gpt"
            );
        }
    }
}

/// Settings of [`finetune_decoder`].
#[derive(Debug, Clone)]
pub struct DecoderFinetune {
    /// Model directory (as shipped: `config.json`, `mean.npy`, `std.npy`, `vqvae.safetensors`);
    /// its `vqvae.safetensors` is updated in place at every checkpoint.
    pub model_dir: PathBuf,
    /// Steps to train.
    pub steps: usize,
    /// Learning rate (default: half the VQ-VAE's).
    pub lr: Option<f64>,
    /// Weight of the velocity term (default: the VQ-VAE's `vel_weight`).
    pub vel_weight: Option<f32>,
    /// Checkpoint every this many steps.
    pub checkpoint_every: usize,
    /// Seed.
    pub seed: u64,
}

/// Fine-tunes the VQ-VAE *decoder* of a model directory with the encoder and the codebook
/// fixed, so the code sequences the transformer was trained on keep their meaning. Used where
/// the per-skill checks of the reconstructions (`reconstruction_rate` in `t2m eval`) show that
/// the decoder loses a skill the codes distinguish. Returns the (reconstruction, velocity)
/// losses of the last step.
pub fn finetune_decoder(data: &Data, opts: &DecoderFinetune) -> Result<(f32, f32)> {
    let config: T2mConfig = read_json(&opts.model_dir.join("config.json"))?;
    let c = &config.vqvae;
    let device = Device::flex().autodiff();
    let wpath = opts.model_dir.join("vqvae.safetensors");
    let mut model = VqVae::new(c, &device);
    load_weights(&mut model, &wpath)?;
    let lr = opts.lr.unwrap_or(c.lr * 0.5);
    let vel_weight = opts.vel_weight.unwrap_or(c.vel_weight);
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    let mut optim = AdamConfig::new().init();
    let pb = bar(opts.steps, 0, "decoder");
    let mut last = (f32::NAN, f32::NAN);
    for step in 1..=opts.steps {
        let x = vq_batch(data, c, &mut rng, &device);
        // Codes through the frozen encoder (argmin: no gradient reaches it), decoded through
        // the frozen codebook (no gradient by construction): only the decoder learns.
        let codes = model.encode(x.clone());
        let (rec, v) = reconstruction_losses(model.decode(codes), x);
        let loss = rec.clone() + v.clone().mul_scalar(vel_weight);
        let grads = GradientsParams::from_grads(loss.backward(), &model);
        model = optim.step(lr, model, grads);
        if step % 10 == 0 || step == opts.steps {
            last = (to_vec(rec.inner())[0], to_vec(v.inner())[0]);
            pb.set_message(format!("rec {:.4} vel {:.4}", last.0, last.1));
            if step % 100 == 0 {
                tracing::info!(step, rec = last.0, vel = last.1, "decoder");
            }
        }
        pb.set_position(step as u64);
        if step.is_multiple_of(opts.checkpoint_every.max(1)) || step == opts.steps {
            save_weights(&model.valid(), &wpath)?;
        }
    }
    pb.finish();
    Ok(last)
}
