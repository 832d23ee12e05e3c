//! The motion VQ-VAE of T2M-GPT: a 1D convolutional encoder with two stride-2 stages
//! and dilated residual blocks, a codebook quantiser (EMA updates and dead-code reset,
//! done by the trainer outside autodiff), and the mirror-image decoder with nearest
//! upsampling. Inputs are normalised HumanML3D features `[batch, frames, 263]`.

use burn::module::{Module, Param};
use burn::nn::PaddingConfig1d;
use burn::nn::conv::{Conv1d, Conv1dConfig};
use burn::tensor::activation::relu;
use burn::tensor::{Device, Int, Tensor};
use human_motion::FEATURE_DIM;

use crate::config::VqConfig;

fn conv(
    cin: usize,
    cout: usize,
    k: usize,
    stride: usize,
    dil: usize,
    pad: usize,
    d: &Device,
) -> Conv1d {
    Conv1dConfig::new(cin, cout, k)
        .with_stride(stride)
        .with_dilation(dil)
        .with_padding(PaddingConfig1d::Explicit(pad, pad))
        .init(d)
}

/// ReLU → dilated conv 3 → ReLU → conv 1, plus the input.
#[derive(Module, Debug)]
pub struct ResBlock {
    conv1: Conv1d,
    conv2: Conv1d,
}

impl ResBlock {
    fn new(w: usize, dilation: usize, d: &Device) -> Self {
        ResBlock {
            conv1: conv(w, w, 3, 1, dilation, dilation, d),
            conv2: conv(w, w, 1, 1, 1, 0, d),
        }
    }
    fn forward(&self, x: Tensor<3>) -> Tensor<3> {
        let h = self
            .conv2
            .forward(relu(self.conv1.forward(relu(x.clone()))));
        x + h
    }
}

fn resnet(c: &VqConfig, d: &Device) -> Vec<ResBlock> {
    // Largest dilation first, as T2M-GPT's `reverse_dilation`.
    (0..c.depth)
        .rev()
        .map(|i| ResBlock::new(c.width, c.dilation_growth.pow(i as u32), d))
        .collect()
}

/// One stride-2 stage of the encoder.
#[derive(Module, Debug)]
pub struct Down {
    conv: Conv1d,
    res: Vec<ResBlock>,
}

/// One ×2 stage of the decoder.
#[derive(Module, Debug)]
pub struct Up {
    res: Vec<ResBlock>,
    conv: Conv1d,
}

/// The encoder: features `[B, 263, T]` → latents `[B, D, T / 4]`.
#[derive(Module, Debug)]
pub struct Encoder {
    conv_in: Conv1d,
    downs: Vec<Down>,
    conv_out: Conv1d,
}

/// The decoder: latents `[B, D, T / 4]` → features `[B, 263, T]`.
#[derive(Module, Debug)]
pub struct Decoder {
    conv_in: Conv1d,
    ups: Vec<Up>,
    conv_mid: Conv1d,
    conv_out: Conv1d,
}

/// The codebook (K × D), a parameter only so that it is saved with the weights; it is
/// updated by EMA, never by the optimiser.
#[derive(Module, Debug)]
pub struct Quantizer {
    /// Code vectors, `[K, D]`.
    pub codebook: Param<Tensor<2>>,
}

/// The VQ-VAE.
#[derive(Module, Debug)]
pub struct VqVae {
    /// Encoder.
    pub encoder: Encoder,
    /// Decoder.
    pub decoder: Decoder,
    /// Codebook.
    pub quantizer: Quantizer,
}

/// Outputs of a training forward pass.
#[derive(Debug)]
pub struct VqForward {
    /// Reconstruction, `[B, T, 263]`.
    pub recon: Tensor<3>,
    /// Encoder latents, flat `[B·T/4, D]` (for EMA).
    pub latents: Tensor<2>,
    /// Chosen codes, `[B·T/4]`.
    pub codes: Tensor<1, Int>,
    /// Commitment loss ‖z − sg(q)‖².
    pub commit: Tensor<1>,
}

impl VqVae {
    /// A freshly initialised VQ-VAE.
    pub fn new(c: &VqConfig, d: &Device) -> VqVae {
        let w = c.width;
        let encoder = Encoder {
            conv_in: conv(FEATURE_DIM, w, 3, 1, 1, 1, d),
            downs: (0..c.down_stages)
                .map(|_| Down {
                    conv: conv(w, w, 4, 2, 1, 1, d),
                    res: resnet(c, d),
                })
                .collect(),
            conv_out: conv(w, c.code_dim, 3, 1, 1, 1, d),
        };
        let decoder = Decoder {
            conv_in: conv(c.code_dim, w, 3, 1, 1, 1, d),
            ups: (0..c.down_stages)
                .map(|_| Up {
                    res: resnet(c, d),
                    conv: conv(w, w, 3, 1, 1, 1, d),
                })
                .collect(),
            conv_mid: conv(w, w, 3, 1, 1, 1, d),
            conv_out: conv(w, FEATURE_DIM, 3, 1, 1, 1, d),
        };
        let codebook = Tensor::random(
            [c.codes, c.code_dim],
            burn::tensor::Distribution::Normal(0.0, 1.0),
            d,
        );
        VqVae {
            encoder,
            decoder,
            quantizer: Quantizer {
                codebook: Param::from_tensor(codebook).set_require_grad(false),
            },
        }
    }

    /// Replaces the codebook (after an EMA update).
    pub fn set_codebook(&mut self, codebook: Tensor<2>) {
        self.quantizer.codebook = Param::from_tensor(codebook).set_require_grad(false);
    }

    /// Encoder latents `[B, T/4, D]` of features `[B, T, 263]`.
    pub fn encode_latents(&self, x: Tensor<3>) -> Tensor<3> {
        let mut h = relu(self.encoder.conv_in.forward(x.swap_dims(1, 2)));
        for s in &self.encoder.downs {
            h = s.conv.forward(h);
            for r in &s.res {
                h = r.forward(h);
            }
        }
        self.encoder.conv_out.forward(h).swap_dims(1, 2)
    }

    /// Nearest code of each latent row `[N, D]` → `[N]`.
    pub fn nearest(&self, z: Tensor<2>) -> Tensor<1, Int> {
        let cb = self.quantizer.codebook.val().detach();
        let z = z.detach();
        // ‖z‖² − 2 z·c + ‖c‖² (‖z‖² is constant per row, dropped).
        let cn = cb.clone().powf_scalar(2.0).sum_dim(1).swap_dims(0, 1); // [1, K]
        let dist = cn - z.matmul(cb.transpose()).mul_scalar(2.0);
        let [n, _] = dist.dims();
        dist.argmin(1).reshape([n])
    }

    /// Decodes latents `[B, T/4, D]` to features `[B, T, 263]`.
    pub fn decode_latents(&self, q: Tensor<3>) -> Tensor<3> {
        let mut h = relu(self.decoder.conv_in.forward(q.swap_dims(1, 2)));
        for s in &self.decoder.ups {
            for r in &s.res {
                h = r.forward(h);
            }
            let [b, c, t] = h.dims();
            h = h
                .unsqueeze_dim::<4>(3)
                .repeat_dim(3, 2)
                .reshape([b, c, 2 * t]);
            h = s.conv.forward(h);
        }
        let h = relu(self.decoder.conv_mid.forward(h));
        self.decoder.conv_out.forward(h).swap_dims(1, 2)
    }

    /// Training pass: encode, quantise with a straight-through estimator, decode.
    pub fn forward_train(&self, x: Tensor<3>) -> VqForward {
        let z = self.encode_latents(x);
        let [b, t, dim] = z.dims();
        let flat = z.clone().reshape([b * t, dim]);
        let codes = self.nearest(flat.clone());
        let q = self
            .quantizer
            .codebook
            .val()
            .detach()
            .select(0, codes.clone())
            .reshape([b, t, dim]);
        let commit = (z.clone() - q.clone()).powf_scalar(2.0).mean().reshape([1]);
        let q_st = z.clone() + (q - z).detach();
        VqForward {
            recon: self.decode_latents(q_st),
            latents: flat.detach(),
            codes,
            commit,
        }
    }

    /// Code indices `[B, T/4]` of features `[B, T, 263]`.
    pub fn encode(&self, x: Tensor<3>) -> Tensor<2, Int> {
        let z = self.encode_latents(x);
        let [b, t, dim] = z.dims();
        self.nearest(z.reshape([b * t, dim])).reshape([b, t])
    }

    /// Features `[B, 4·L, 263]` of code indices `[B, L]`.
    pub fn decode(&self, codes: Tensor<2, Int>) -> Tensor<3> {
        let [b, l] = codes.dims();
        let cb = self.quantizer.codebook.val();
        let dim = cb.dims()[1];
        let q = cb.select(0, codes.reshape([b * l])).reshape([b, l, dim]);
        self.decode_latents(q)
    }
}
