//! Evaluation on validation paraphrases: VQ-VAE reconstruction (MPJPE), a contrastive
//! text–motion evaluator as HumanML3D's (R-precision top 1/2/3, FID, diversity),
//! per-skill semantic checks of generated motions, and generation latency.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use burn::module::Module;
use burn::nn::conv::{Conv1d, Conv1dConfig};
use burn::nn::{Linear, LinearConfig, PaddingConfig1d};
use burn::optim::{AdamConfig, GradientsParams};
use burn::tensor::activation::{log_softmax, relu};
use burn::tensor::{Device, Tensor};
use human_motion::checks::{check_action, check_sequence};
use human_motion::dataset::Split;
use human_motion::{FEATURE_DIM, FPS, Motion};
use indicatif::{ProgressBar, ProgressStyle};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::data::{DEFAULT_CORPUS, Data, EmbeddingCache, Item};
use crate::error::Result;
use crate::model::{GenerateOptions, T2m, load_weights, save_weights};
use crate::text::{self, EMBED_DIM};
use crate::util::{tensor, to_vec, write_json};

/// Size of the evaluator's joint embedding space.
pub const EVAL_DIM: usize = 128;
/// Frames the evaluator sees (longer motions are cropped at the middle, shorter padded
/// by repeating the last frame).
pub const EVAL_FRAMES: usize = 200;

/// Contrastive text–motion evaluator: a text MLP over the MiniLM embedding and a
/// convolutional motion encoder over normalised features, trained with a symmetric
/// InfoNCE loss (as HumanML3D's evaluator, which is trained contrastively too).
#[derive(Module, Debug)]
pub struct Evaluator {
    t1: Linear,
    t2: Linear,
    m1: Conv1d,
    m2: Conv1d,
    m3: Conv1d,
    mo: Linear,
}

fn unit(x: Tensor<2>) -> Tensor<2> {
    let n = x.clone().powf_scalar(2.0).sum_dim(1).sqrt().clamp_min(1e-6);
    x / n
}

impl Evaluator {
    /// A fresh evaluator.
    pub fn new(d: &Device) -> Evaluator {
        let c = |i, o| {
            Conv1dConfig::new(i, o, 4)
                .with_stride(2)
                .with_padding(PaddingConfig1d::Explicit(1, 1))
                .init(d)
        };
        Evaluator {
            t1: LinearConfig::new(EMBED_DIM, 256).init(d),
            t2: LinearConfig::new(256, EVAL_DIM).init(d),
            m1: c(FEATURE_DIM, 128),
            m2: c(128, 128),
            m3: c(128, 128),
            mo: LinearConfig::new(256, EVAL_DIM).init(d),
        }
    }

    /// Unit text embeddings `[B, 128]` of MiniLM embeddings `[B, 384]`.
    pub fn text(&self, e: Tensor<2>) -> Tensor<2> {
        unit(self.t2.forward(relu(self.t1.forward(e))))
    }

    /// Unit motion embeddings `[B, 128]` of normalised features `[B, T, 263]`
    /// (mean and max over time of the last conv layer).
    pub fn motion(&self, x: Tensor<3>) -> Tensor<2> {
        let h = relu(self.m1.forward(x.swap_dims(1, 2)));
        let h = relu(self.m2.forward(h));
        let h = relu(self.m3.forward(h));
        let [b, c, _] = h.dims();
        let pooled = Tensor::cat(
            vec![
                h.clone().mean_dim(2).reshape([b, c]),
                h.max_dim(2).reshape([b, c]),
            ],
            1,
        );
        unit(self.mo.forward(pooled))
    }
}

/// Normalised features cropped/padded to [`EVAL_FRAMES`].
pub fn eval_window(norm: &[f32]) -> Vec<f32> {
    let n = norm.len() / FEATURE_DIM;
    let start = n.saturating_sub(EVAL_FRAMES) / 2;
    (0..EVAL_FRAMES)
        .flat_map(|t| {
            let s = (start + t).min(n - 1);
            norm[s * FEATURE_DIM..(s + 1) * FEATURE_DIM].to_vec()
        })
        .collect()
}

/// Trains the evaluator on the training split (caption embeddings from `cache`).
pub fn train_evaluator(
    data: &Data,
    cache: &EmbeddingCache,
    steps: usize,
    seed: u64,
) -> Result<Evaluator> {
    let device = Device::flex().autodiff();
    let mut model = Evaluator::new(&device);
    let mut optim = AdamConfig::new().init();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let windows: Vec<Vec<f32>> = data.train.iter().map(|it| eval_window(&it.norm)).collect();
    let b = 64;
    let pb = ProgressBar::new(steps as u64).with_style(
        ProgressStyle::with_template("evaluator {bar:30} {pos}/{len} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    for step in 0..steps {
        let mut x = Vec::with_capacity(b * EVAL_FRAMES * FEATURE_DIM);
        let mut e = Vec::with_capacity(b * EMBED_DIM);
        let mut chosen = Vec::new();
        while chosen.len() < b {
            let i = rng.random_range(0..data.train.len());
            if !chosen.contains(&i) {
                chosen.push(i);
            }
        }
        for &i in &chosen {
            x.extend_from_slice(&windows[i]);
            let caps = &data.train[i].captions;
            e.extend_from_slice(cache.get(&caps[rng.random_range(0..caps.len())]));
        }
        let m = model.motion(tensor(x, [b, EVAL_FRAMES, FEATURE_DIM], &device));
        let t = model.text(tensor(e, [b, EMBED_DIM], &device));
        let logits = t.matmul(m.transpose()).div_scalar(0.1);
        let eye = tensor(
            (0..b * b)
                .map(|k| if k / b == k % b { 1.0 } else { 0.0 })
                .collect(),
            [b, b],
            &device,
        );
        let l1 = (log_softmax(logits.clone(), 1) * eye.clone())
            .sum()
            .neg()
            .div_scalar(b as f32);
        let l2 = (log_softmax(logits, 0) * eye)
            .sum()
            .neg()
            .div_scalar(b as f32);
        let loss = (l1 + l2).div_scalar(2.0);
        if step % 50 == 0 {
            pb.set_message(format!("infoNCE {:.3}", to_vec(loss.clone().inner())[0]));
        }
        let grads = GradientsParams::from_grads(loss.backward(), &model);
        model = optim.step(1e-3, model, grads);
        pb.inc(1);
    }
    pb.finish_and_clear();
    Ok(model.valid())
}

/// Fréchet distance between two sets of embeddings, with diagonal-free full
/// covariances: ‖μ₁−μ₂‖² + tr(Σ₁ + Σ₂ − 2(Σ₁Σ₂)^½), the square root through the
/// eigenvalues of Σ₁^½ Σ₂ Σ₁^½ (Jacobi iterations; d = 128).
pub fn fid(a: &[Vec<f32>], b: &[Vec<f32>]) -> f64 {
    let d = a[0].len();
    let stats = |x: &[Vec<f32>]| {
        let n = x.len() as f64;
        let mu: Vec<f64> = (0..d)
            .map(|j| x.iter().map(|v| v[j] as f64).sum::<f64>() / n)
            .collect();
        let mut cov = vec![0f64; d * d];
        for v in x {
            for i in 0..d {
                for j in 0..d {
                    cov[i * d + j] += (v[i] as f64 - mu[i]) * (v[j] as f64 - mu[j]);
                }
            }
        }
        cov.iter_mut().for_each(|c| *c /= (n - 1.0).max(1.0));
        (mu, cov)
    };
    let (m1, s1) = stats(a);
    let (m2, s2) = stats(b);
    let diff: f64 = m1.iter().zip(&m2).map(|(x, y)| (x - y).powi(2)).sum();
    let (e1, v1) = sym_eig(&s1, d);
    // Σ₁^½
    let mut r = vec![0f64; d * d];
    for i in 0..d {
        for j in 0..d {
            r[i * d + j] = (0..d)
                .map(|k| v1[i * d + k] * e1[k].max(0.0).sqrt() * v1[j * d + k])
                .sum();
        }
    }
    let mm = |a: &[f64], b: &[f64]| -> Vec<f64> {
        let mut c = vec![0f64; d * d];
        for i in 0..d {
            for k in 0..d {
                let aik = a[i * d + k];
                for j in 0..d {
                    c[i * d + j] += aik * b[k * d + j];
                }
            }
        }
        c
    };
    let m = mm(&mm(&r, &s2), &r);
    let (e, _) = sym_eig(&m, d);
    let tr_sqrt: f64 = e.iter().map(|x| x.max(0.0).sqrt()).sum();
    let tr1: f64 = (0..d).map(|i| s1[i * d + i]).sum();
    let tr2: f64 = (0..d).map(|i| s2[i * d + i]).sum();
    diff + tr1 + tr2 - 2.0 * tr_sqrt
}

/// Eigen-decomposition of a symmetric matrix (cyclic Jacobi): eigenvalues and
/// eigenvectors as columns.
fn sym_eig(a: &[f64], n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut a = a.to_vec();
    let mut v = vec![0f64; n * n];
    (0..n).for_each(|i| v[i * n + i] = 1.0);
    for _sweep in 0..30 {
        let off: f64 = (0..n)
            .flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| a[i * n + j].powi(2))
            .sum();
        if off < 1e-18 {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                let apq = a[p * n + q];
                if apq.abs() < 1e-300 {
                    continue;
                }
                let theta = (a[q * n + q] - a[p * n + p]) / (2.0 * apq);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..n {
                    let akp = a[k * n + p];
                    let akq = a[k * n + q];
                    a[k * n + p] = c * akp - s * akq;
                    a[k * n + q] = s * akp + c * akq;
                }
                for k in 0..n {
                    let apk = a[p * n + k];
                    let aqk = a[q * n + k];
                    a[p * n + k] = c * apk - s * aqk;
                    a[q * n + k] = s * apk + c * aqk;
                }
                for k in 0..n {
                    let vkp = v[k * n + p];
                    let vkq = v[k * n + q];
                    v[k * n + p] = c * vkp - s * vkq;
                    v[k * n + q] = s * vkp + c * vkq;
                }
            }
        }
    }
    ((0..n).map(|i| a[i * n + i]).collect(), v)
}

fn dist(a: &[f32], b: &[f32]) -> f32 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f32>()
        .sqrt()
}

/// R-precision (top 1, 2, 3) in groups of 32 (text i against the 32 motions of its
/// group, as HumanML3D), over the whole groups.
pub fn r_precision(texts: &[Vec<f32>], motions: &[Vec<f32>]) -> [f64; 3] {
    let g = 32;
    let mut hits = [0usize; 3];
    let mut n = 0usize;
    for start in (0..texts.len() / g * g).step_by(g) {
        for i in start..start + g {
            let d0 = dist(&texts[i], &motions[i]);
            let rank = (start..start + g)
                .filter(|&j| j != i && dist(&texts[i], &motions[j]) < d0)
                .count();
            for (k, h) in hits.iter_mut().enumerate() {
                if rank <= k {
                    *h += 1;
                }
            }
            n += 1;
        }
    }
    hits.map(|h| h as f64 / n.max(1) as f64)
}

/// Mean distance between `pairs` random pairs (HumanML3D uses 300).
pub fn diversity(x: &[Vec<f32>], pairs: usize, seed: u64) -> f64 {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut s = 0f64;
    for _ in 0..pairs {
        let i = rng.random_range(0..x.len());
        let j = rng.random_range(0..x.len());
        s += dist(&x[i], &x[j]) as f64;
    }
    s / pairs as f64
}

/// Mean per-joint position error (mm) of VQ-VAE reconstructions ([`reconstruct`]: features →
/// codes → features → joints, against the original features → joints), given as
/// `(original, reconstruction)` pairs: `(global, pelvis-aligned)`.
/// Global positions include the root trajectory, which the features hold as velocities
/// and the decoder integrates, so its drift grows with the clip; the pelvis-aligned error
/// (each frame's joints relative to its pelvis) measures the pose alone.
pub fn mpjpe_mm(pairs: &[(Motion, Motion)]) -> (f64, f64) {
    let (mut global, mut local, mut n) = (0f64, 0f64, 0usize);
    for (a, b) in pairs {
        for t in 0..a.num_frames().min(b.num_frames()) {
            let (pa, pb) = (a.joint(t, 0), b.joint(t, 0));
            for j in 0..human_motion::NUM_JOINTS {
                global += (a.joint(t, j) - b.joint(t, j)).norm();
                local += ((a.joint(t, j) - pa) - (b.joint(t, j) - pb)).norm();
                n += 1;
            }
        }
    }
    let n = n.max(1) as f64;
    (global / n * 1000.0, local / n * 1000.0)
}

/// A clip (cut to a multiple of the VQ-VAE's downsampling) and its VQ-VAE reconstruction,
/// as motions.
pub fn reconstruct(t2m: &T2m, it: &Item) -> Result<(Motion, Motion)> {
    let down = t2m.config.vqvae.downsample();
    let frames = it.frames / down * down;
    let x = it.norm[..frames * FEATURE_DIM].to_vec();
    let rec = to_vec(t2m.vqvae.decode(t2m.vqvae.encode(tensor(
        x.clone(),
        [1, frames, FEATURE_DIM],
        &t2m.device,
    ))));
    let a = t2m.stats.denormalize(FPS, &x)?.to_motion();
    let b = t2m.stats.denormalize(FPS, &rec)?.to_motion();
    Ok((a, b))
}

/// Evaluation settings.
#[derive(Debug, Clone)]
pub struct EvalOptions {
    /// Model directory.
    pub model: PathBuf,
    /// Text encoder directory.
    pub text_encoder: PathBuf,
    /// Evaluator training steps (the evaluator is cached as `evaluator.safetensors`
    /// in the model directory).
    pub evaluator_steps: usize,
    /// Use at most this many validation clips.
    pub max_clips: Option<usize>,
    /// Sampler seed.
    pub seed: u64,
    /// Sampling temperature and top-k (default: the model's generation defaults).
    pub sampling: Option<(f32, usize)>,
    /// Write the report here as JSON.
    pub out: Option<PathBuf>,
}

/// Per-skill outcome.
#[derive(Debug, Clone, Default, Serialize)]
pub struct SkillStat {
    /// Validation clips of the skill.
    pub clips: usize,
    /// Generated motions that passed the skill's check.
    pub passed: usize,
    /// passed / clips.
    pub rate: f64,
    /// The clips' own VQ-VAE reconstructions that pass the check, / clips: where this is low
    /// too, the codebook cannot express the skill and the transformer is not to blame.
    pub reconstruction_rate: f64,
}

/// The evaluation report.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// Validation clips (one held-out paraphrase each).
    pub clips: usize,
    /// Sampling temperature used.
    pub temperature: f32,
    /// Sampling top-k used (0: all codes).
    pub top_k: usize,
    /// VQ-VAE reconstruction MPJPE, mm (global joint positions).
    pub vq_mpjpe_mm: f64,
    /// VQ-VAE reconstruction MPJPE with each frame aligned at the pelvis, mm.
    pub vq_mpjpe_pelvis_aligned_mm: f64,
    /// R-precision top 1/2/3 of generated motions.
    pub r_precision: [f64; 3],
    /// R-precision of the real validation motions (the evaluator's ceiling).
    pub r_precision_real: [f64; 3],
    /// FID generated vs real validation motions.
    pub fid: f64,
    /// Diversity of generated motions.
    pub diversity: f64,
    /// Diversity of real motions.
    pub diversity_real: f64,
    /// Semantic checks per skill (single-skill clips) and for sequences.
    pub skills: BTreeMap<String, SkillStat>,
    /// All checks passed / all clips.
    pub check_rate: f64,
    /// Generation time per clip, ms (mean).
    pub mean_generation_ms: f64,
}

/// Runs the whole evaluation.
pub fn evaluate(opts: &EvalOptions) -> Result<Report> {
    let device = Device::flex();
    let t2m = T2m::load(&opts.model, &opts.text_encoder, &device)?;
    let data = Data::load(&DEFAULT_CORPUS, Some(t2m.stats.clone()))?;
    let mut val: Vec<&Item> = data.split(Split::Validation).iter().collect();
    if let Some(m) = opts.max_clips {
        val.truncate(m);
    }
    tracing::info!(clips = val.len(), "validation clips");
    // Each clip's reconstruction, once: for the MPJPE and for the checks' reconstruction rates.
    let reconstructions = val
        .iter()
        .map(|it| reconstruct(&t2m, it))
        .collect::<Result<Vec<_>>>()?;
    let (vq_mpjpe_mm, vq_mpjpe_pelvis_aligned_mm) = mpjpe_mm(&reconstructions);
    tracing::info!(vq_mpjpe_mm, vq_mpjpe_pelvis_aligned_mm, "reconstruction");

    let mut cache = EmbeddingCache::default();
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    let captions: Vec<String> = val
        .iter()
        .map(|it| it.captions[rng.random_range(0..it.captions.len())].clone())
        .collect();
    let evaluator = load_or_train_evaluator(opts, &t2m, &data, &mut cache)?;
    cache.fill(&t2m.text, captions.clone())?;

    let mut sampling = GenerateOptions::default();
    if let Some((temperature, top_k)) = opts.sampling {
        sampling.temperature = temperature;
        sampling.top_k = top_k;
    }
    let generated = generate_and_check(&t2m, &val, &captions, &sampling, opts.seed)?;
    let mut skills = generated.skills;
    reconstruction_rates(&mut skills, &val, &reconstructions);
    let real_m = embed_motions(
        &evaluator,
        &val.iter().map(|i| i.norm.clone()).collect::<Vec<_>>(),
        &device,
    );
    let gen_m = embed_motions(&evaluator, &generated.norms, &device);
    let texts = embed_texts(&evaluator, &captions, &cache, &device);
    let pairs = 300.min(val.len());
    let report = Report {
        clips: val.len(),
        temperature: sampling.temperature,
        top_k: sampling.top_k,
        vq_mpjpe_mm,
        vq_mpjpe_pelvis_aligned_mm,
        r_precision: r_precision(&texts, &gen_m),
        r_precision_real: r_precision(&texts, &real_m),
        fid: fid(&gen_m, &real_m),
        diversity: diversity(&gen_m, pairs, 7),
        diversity_real: diversity(&real_m, pairs, 7),
        skills,
        check_rate: generated.passed as f64 / val.len().max(1) as f64,
        mean_generation_ms: generated.ms / val.len().max(1) as f64,
    };
    if let Some(p) = &opts.out {
        write_json(p, &report)?;
    }
    Ok(report)
}

/// The evaluator: trained once on the training split (its captions embedded into
/// `cache`), cached with the model as `evaluator.safetensors`.
fn load_or_train_evaluator(
    opts: &EvalOptions,
    t2m: &T2m,
    data: &Data,
    cache: &mut EmbeddingCache,
) -> Result<Evaluator> {
    let epath = opts.model.join("evaluator.safetensors");
    if epath.is_file() {
        let mut e = Evaluator::new(&t2m.device);
        load_weights(&mut e, &epath)?;
        return Ok(e);
    }
    cache.fill(
        &t2m.text,
        data.train.iter().flat_map(|i| i.captions.clone()),
    )?;
    let e = train_evaluator(data, cache, opts.evaluator_steps, opts.seed)?;
    save_weights(&e, &epath)?;
    Ok(e)
}

/// Motions generated from the validation captions, checked.
struct Generated {
    /// Normalised features of each generated motion.
    norms: Vec<Vec<f32>>,
    /// Per-skill check outcomes (reconstruction rates not yet set).
    skills: BTreeMap<String, SkillStat>,
    /// Motions that passed their check.
    passed: usize,
    /// Total generation time, ms.
    ms: f64,
}

/// Generates a motion for each clip's caption (seed `seed + index`) and checks it
/// against the clip's actions.
fn generate_and_check(
    t2m: &T2m,
    val: &[&Item],
    captions: &[String],
    sampling: &GenerateOptions,
    seed: u64,
) -> Result<Generated> {
    let pb = ProgressBar::new(val.len() as u64).with_style(
        ProgressStyle::with_template("generating {bar:30} {pos}/{len} {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let mut out = Generated {
        norms: Vec::new(),
        skills: BTreeMap::new(),
        passed: 0,
        ms: 0.0,
    };
    for (k, (it, cap)) in val.iter().zip(captions).enumerate() {
        let g = t2m.generate(
            cap,
            &GenerateOptions {
                seed: seed + k as u64,
                ..*sampling
            },
        )?;
        out.ms += g.total_ms();
        let f = human_motion::Features::from_motion(&g.motion)?;
        out.norms.push(t2m.stats.normalize(&f));
        let (key, ok) = check_item(it, &g.motion);
        let s = out.skills.entry(key).or_default();
        s.clips += 1;
        s.passed += ok as usize;
        out.passed += ok as usize;
        pb.inc(1);
    }
    pb.finish_and_clear();
    Ok(out)
}

/// Sets each skill's pass rate, and the rate of the clips' own VQ-VAE reconstructions
/// (`(original, reconstruction)` per clip).
fn reconstruction_rates(
    skills: &mut BTreeMap<String, SkillStat>,
    val: &[&Item],
    reconstructions: &[(Motion, Motion)],
) {
    let mut reconstructed_passed: BTreeMap<String, usize> = BTreeMap::new();
    for (it, (_, rec)) in val.iter().zip(reconstructions) {
        let (key, ok) = check_item(it, rec);
        *reconstructed_passed.entry(key).or_default() += ok as usize;
    }
    for (key, s) in skills.iter_mut() {
        s.rate = s.passed as f64 / s.clips.max(1) as f64;
        s.reconstruction_rate =
            reconstructed_passed.get(key).copied().unwrap_or(0) as f64 / s.clips.max(1) as f64;
    }
}

/// The evaluator's motion embeddings of normalised features, in batches of 64.
fn embed_motions(evaluator: &Evaluator, norms: &[Vec<f32>], device: &Device) -> Vec<Vec<f32>> {
    norms
        .chunks(64)
        .flat_map(|c| {
            let b = c.len();
            let x: Vec<f32> = c.iter().flat_map(|n| eval_window(n)).collect();
            let e = to_vec(evaluator.motion(tensor(x, [b, EVAL_FRAMES, FEATURE_DIM], device)));
            e.chunks(EVAL_DIM).map(|v| v.to_vec()).collect::<Vec<_>>()
        })
        .collect()
}

/// The evaluator's text embeddings of captions (MiniLM embeddings from `cache`), in
/// batches of 64.
fn embed_texts(
    evaluator: &Evaluator,
    captions: &[String],
    cache: &EmbeddingCache,
    device: &Device,
) -> Vec<Vec<f32>> {
    captions
        .chunks(64)
        .flat_map(|c| {
            let b = c.len();
            let e: Vec<f32> = c.iter().flat_map(|s| cache.get(s).to_vec()).collect();
            let t = to_vec(evaluator.text(tensor(e, [b, EMBED_DIM], device)));
            t.chunks(EVAL_DIM).map(|v| v.to_vec()).collect::<Vec<_>>()
        })
        .collect()
}

/// The semantic check for a validation clip's generated motion: its skill's check for
/// a single-skill clip, the ordered sequence check for a sequence.
fn check_item(it: &Item, motion: &Motion) -> (String, bool) {
    if it.actions.len() == 1 {
        let a = &it.actions[0];
        (a.skill().name().to_string(), check_action(a, motion).passed)
    } else {
        let parts: Vec<_> = it.actions.iter().map(|a| (a.skill(), a.side())).collect();
        (
            "sequence".to_string(),
            check_sequence(&parts, motion).passed,
        )
    }
}

/// Latency report.
#[derive(Debug, Clone, Serialize)]
pub struct Bench {
    /// Prompts timed.
    pub prompts: usize,
    /// Seconds of motion each.
    pub seconds: f32,
    /// Total ms, median.
    pub p50_ms: f64,
    /// Total ms, 90th percentile.
    pub p90_ms: f64,
    /// Median ms of text encoding, sampling, decoding.
    pub p50_parts_ms: [f64; 3],
}

/// Times generation of `prompts` validation captions of `seconds` each (after one
/// warm-up), on the calling thread.
pub fn bench(model: &Path, seconds: f32, prompts: usize) -> Result<Bench> {
    let device = Device::flex();
    let t2m = T2m::load(model, &text::default_dir(), &device)?;
    let c = human_motion::corpus::generate(1, 400);
    let caps: Vec<String> = c
        .split(Split::Validation)
        .map(|cl| cl.captions[0].clone())
        .take(prompts.max(1))
        .collect();
    let opts = |seed| GenerateOptions {
        seed,
        seconds: Some(seconds),
        ..Default::default()
    };
    t2m.generate(&caps[0], &opts(0))?;
    let mut tot = Vec::new();
    let mut parts = [Vec::new(), Vec::new(), Vec::new()];
    for (i, cap) in caps.iter().enumerate() {
        let t = Instant::now();
        let g = t2m.generate(cap, &opts(i as u64))?;
        tot.push(t.elapsed().as_secs_f64() * 1e3);
        for (part, ms) in parts.iter_mut().zip(g.ms) {
            part.push(ms);
        }
    }
    let pct = |v: &mut Vec<f64>, p: f64| {
        v.sort_by(f64::total_cmp);
        v[((v.len() - 1) as f64 * p).round() as usize]
    };
    Ok(Bench {
        prompts: tot.len(),
        seconds,
        p50_ms: pct(&mut tot.clone(), 0.5),
        p90_ms: pct(&mut tot, 0.9),
        p50_parts_ms: [
            pct(&mut parts[0], 0.5),
            pct(&mut parts[1], 0.5),
            pct(&mut parts[2], 0.5),
        ],
    })
}
