//! The text-conditioned GPT of T2M-GPT: a causal transformer whose first token is the
//! (projected) sentence embedding and whose next tokens are motion codes; it predicts
//! the next code or the end token. Trained with random code corruption (`pkeep`),
//! sampled with temperature and top-k from a seeded generator.

use burn::module::Module;
use burn::nn::activation::ActivationConfig;
use burn::nn::attention::generate_autoregressive_mask;
use burn::nn::transformer::{
    TransformerEncoder, TransformerEncoderAutoregressiveCache, TransformerEncoderConfig,
    TransformerEncoderInput,
};
use burn::nn::{Embedding, EmbeddingConfig, LayerNorm, LayerNormConfig, Linear, LinearConfig};
use burn::tensor::activation::log_softmax;
use burn::tensor::{Device, Int, Tensor};
use rand::Rng;

use crate::config::GptConfig;
use crate::text::EMBED_DIM;
use crate::util::{int_tensor, tensor, to_vec};

/// The transformer.
#[derive(Module, Debug)]
pub struct Gpt {
    cond: Linear,
    tok: Embedding,
    pos: Embedding,
    blocks: TransformerEncoder,
    ln_f: LayerNorm,
    head: Linear,
    /// Codebook size K: codes are 0..K, the end token is K, padding is K + 1.
    pub codes: usize,
    /// Longest sequence (condition + codes).
    pub block: usize,
}

/// Sampling settings.
#[derive(Debug, Clone, Copy)]
pub struct SampleOptions {
    /// Softmax temperature (> 0).
    pub temperature: f32,
    /// Keep only the k most likely tokens (0 = all).
    pub top_k: usize,
    /// Exactly this many codes (the end token is suppressed before and forced at it);
    /// `None` lets the model decide.
    pub codes: Option<usize>,
}

impl Default for SampleOptions {
    fn default() -> Self {
        SampleOptions {
            temperature: 1.0,
            top_k: 10,
            codes: None,
        }
    }
}

impl Gpt {
    /// A freshly initialised transformer over a codebook of `codes` entries.
    pub fn new(c: &GptConfig, codes: usize, d: &Device) -> Gpt {
        Gpt {
            cond: LinearConfig::new(EMBED_DIM, c.width).init(d),
            tok: EmbeddingConfig::new(codes + 2, c.width).init(d),
            pos: EmbeddingConfig::new(c.block, c.width).init(d),
            blocks: TransformerEncoderConfig::new(c.width, c.width * c.ff_mult, c.heads, c.layers)
                .with_norm_first(true)
                .with_dropout(c.dropout)
                .with_activation(ActivationConfig::Gelu)
                .init(d),
            ln_f: LayerNormConfig::new(c.width).init(d),
            head: LinearConfig::new(c.width, codes + 1).init(d),
            codes,
            block: c.block,
        }
    }

    /// The end token.
    pub fn end_token(&self) -> usize {
        self.codes
    }

    /// The padding token (input only).
    pub fn pad_token(&self) -> usize {
        self.codes + 1
    }

    /// Logits `[B, 1 + L, K + 1]` for text embeddings `[B, 384]` and input codes `[B, L]`.
    pub fn forward(&self, text: Tensor<2>, codes: Tensor<2, Int>) -> Tensor<3> {
        let [b, l] = codes.dims();
        let device = text.device();
        let x = self.embed(text, codes);
        let mask = generate_autoregressive_mask(b, l + 1, &device);
        let h = self
            .blocks
            .forward(TransformerEncoderInput::new(x).mask_attn(mask));
        self.head.forward(self.ln_f.forward(h))
    }

    /// Mean cross-entropy over the positions where `weights` is 1, for logits
    /// `[B, S, V]`, targets `[B, S]`.
    pub fn loss(logits: Tensor<3>, targets: Tensor<2, Int>, weights: Tensor<2>) -> Tensor<1> {
        let lp = log_softmax(logits, 2);
        let picked = lp
            .gather(2, targets.unsqueeze_dim::<3>(2))
            .squeeze_dim::<2>(2);
        let total = weights.clone().sum();
        (picked * weights).sum().neg().div(total).reshape([1])
    }

    /// The token embeddings plus positions `[B, 1 + L, W]` of a prefix.
    fn embed(&self, text: Tensor<2>, codes: Tensor<2, Int>) -> Tensor<3> {
        let [b, l] = codes.dims();
        let device = text.device();
        let c = self.cond.forward(text).unsqueeze_dim::<3>(1);
        let x = if l > 0 {
            Tensor::cat(vec![c, self.tok.forward(codes)], 1)
        } else {
            c
        };
        let n = l + 1;
        let pos = int_tensor((0..n as i64).collect(), [1, n], &device).repeat_dim(0, b);
        x + self.pos.forward(pos)
    }

    /// Samples code indices for one text embedding.
    ///
    /// Uses burn's autoregressive cache: each step runs the linear layers on the newest
    /// token only (keys, values and layer outputs of the prefix are kept), so a 4 s motion
    /// costs about one forward pass instead of twenty. `tests/model.rs` checks that the
    /// cached logits equal [`Gpt::forward`]'s.
    pub fn sample<R: Rng + ?Sized>(
        &self,
        text: &[f32],
        opts: SampleOptions,
        rng: &mut R,
    ) -> Vec<usize> {
        let mut stepper = self.stepper(text);
        let max = (self.block - 1).min(opts.codes.unwrap_or(usize::MAX));
        let mut out: Vec<usize> = Vec::new();
        while out.len() < max {
            let mut v = stepper.next_logits(&out);
            if opts.codes.is_some() {
                v[self.end_token()] = f32::NEG_INFINITY;
            }
            let tok = sample_logits(&mut v, opts.temperature, opts.top_k, rng);
            if tok == self.end_token() {
                break;
            }
            out.push(tok);
        }
        out
    }

    /// A cached next-token predictor for one text embedding.
    pub fn stepper(&self, text: &[f32]) -> Stepper<'_> {
        let device = self.cond.weight.val().device();
        Stepper {
            gpt: self,
            text: tensor(text.to_vec(), [1, EMBED_DIM], &device),
            cache: self.blocks.new_autoregressive_cache(),
            fed: 0,
        }
    }
}

/// Next-token logits for a growing prefix, with the transformer's autoregressive cache.
pub struct Stepper<'a> {
    gpt: &'a Gpt,
    text: Tensor<2>,
    cache: TransformerEncoderAutoregressiveCache,
    fed: usize,
}

impl Stepper<'_> {
    /// Logits over K codes + END after `prefix`; the prefix must extend the previous
    /// call's by exactly one code (or be empty on the first call).
    pub fn next_logits(&mut self, prefix: &[usize]) -> Vec<f32> {
        assert_eq!(
            prefix.len(),
            self.fed,
            "a stepper is fed one code at a time"
        );
        let device = self.text.device();
        let l = prefix.len();
        let inp = int_tensor(prefix.iter().map(|&c| c as i64).collect(), [1, l], &device);
        let x = self.gpt.embed(self.text.clone(), inp);
        let n = l + 1;
        let mask = generate_autoregressive_mask(1, n, &device);
        let h = self.gpt.blocks.forward_autoregressive_inference(
            TransformerEncoderInput::new(x).mask_attn(mask),
            &mut self.cache,
        );
        self.fed += 1;
        let last = h.narrow(1, l, 1);
        to_vec(self.gpt.head.forward(self.gpt.ln_f.forward(last)))
    }
}

/// Samples an index from logits with temperature and top-k.
pub fn sample_logits<R: Rng + ?Sized>(
    logits: &mut [f32],
    temperature: f32,
    top_k: usize,
    rng: &mut R,
) -> usize {
    let t = temperature.max(1e-4);
    if top_k > 0 && top_k < logits.len() {
        let mut sorted: Vec<f32> = logits.to_vec();
        sorted.sort_by(|a, b| b.total_cmp(a));
        let cut = sorted[top_k - 1];
        for x in logits.iter_mut() {
            if *x < cut {
                *x = f32::NEG_INFINITY;
            }
        }
    }
    let m = logits.iter().cloned().fold(f32::NEG_INFINITY, f32::max);
    let w: Vec<f64> = logits
        .iter()
        .map(|x| (((x - m) / t) as f64).exp())
        .collect();
    let sum: f64 = w.iter().sum();
    let mut r = rng.random::<f64>() * sum;
    for (i, wi) in w.iter().enumerate() {
        r -= wi;
        if r <= 0.0 {
            return i;
        }
    }
    w.iter().rposition(|x| *x > 0.0).unwrap_or(0)
}
