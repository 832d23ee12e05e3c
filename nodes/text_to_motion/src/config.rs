//! Model and training sizes (serde, stored as `config.json` next to the weights).
//! Scaled down from T2M-GPT's published sizes (listed in the crate README) to what trains
//! on a shared 2-core CPU; the README records the measured step times.

use serde::{Deserialize, Serialize};

/// Motion VQ-VAE sizes and training settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct VqConfig {
    /// Encoder/decoder channels (T2M-GPT: 512).
    pub width: usize,
    /// Code vector size (T2M-GPT: 512).
    pub code_dim: usize,
    /// Codebook size K (T2M-GPT: 512).
    pub codes: usize,
    /// Stride-2 stages (2 = temporal downsampling ×4).
    pub down_stages: usize,
    /// Residual blocks per stage; dilations grow ×`dilation_growth` (1, 3, 9).
    pub depth: usize,
    /// Dilation growth.
    pub dilation_growth: usize,
    /// Training window in feature frames (T2M-GPT: 64).
    pub window: usize,
    /// Batch size (T2M-GPT: 256).
    pub batch: usize,
    /// Adam learning rate.
    pub lr: f64,
    /// Weight of the velocity term (T2M-GPT: 0.5).
    pub vel_weight: f32,
    /// Commitment weight β (T2M-GPT: 0.02).
    pub beta: f32,
    /// EMA decay of the codebook.
    pub ema_decay: f32,
}

impl Default for VqConfig {
    fn default() -> Self {
        VqConfig {
            width: 128,
            code_dim: 128,
            codes: 256,
            down_stages: 2,
            depth: 3,
            dilation_growth: 3,
            window: 48,
            batch: 32,
            lr: 2e-4,
            vel_weight: 0.5,
            beta: 0.02,
            ema_decay: 0.99,
        }
    }
}

impl VqConfig {
    /// Frames per code (2^stages).
    pub fn downsample(&self) -> usize {
        1 << self.down_stages
    }
}

/// Text-conditioned transformer sizes and training settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct GptConfig {
    /// Width (T2M-GPT: 1024).
    pub width: usize,
    /// Layers (T2M-GPT: 9).
    pub layers: usize,
    /// Heads (T2M-GPT: 16).
    pub heads: usize,
    /// Feed-forward multiple.
    pub ff_mult: usize,
    /// Dropout.
    pub dropout: f64,
    /// Block: condition token + up to `block - 1` codes/end (T2M-GPT: 51).
    pub block: usize,
    /// Probability of keeping an input code during training (T2M-GPT: 0.5).
    pub pkeep: f32,
    /// Batch size.
    pub batch: usize,
    /// Adam learning rate.
    pub lr: f64,
}

impl Default for GptConfig {
    fn default() -> Self {
        GptConfig {
            width: 192,
            layers: 4,
            heads: 6,
            ff_mult: 4,
            dropout: 0.1,
            block: 51,
            pkeep: 0.5,
            batch: 32,
            lr: 2e-4,
        }
    }
}

/// Both stages.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct T2mConfig {
    /// The VQ-VAE.
    pub vqvae: VqConfig,
    /// The transformer.
    pub gpt: GptConfig,
}
