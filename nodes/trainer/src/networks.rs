//! The networks: a ReLU MLP, the actor-critic (Gaussian policy with a state-independent
//! log standard deviation, separate value network) and the AMP discriminator.
//!
//! ReLU, not ELU: ELU is five unfused ops in burn flex and made a training step 1.6× slower
//! when measured. ReLU also makes the discriminator's input gradient exactly
//! computable in the forward graph (see [`Discriminator::forward_with_input_grad`]).

use burn::module::{Module, Param};
use burn::nn::{Linear, LinearConfig};
use burn::tensor::activation::relu;
use burn::tensor::{Device, Tensor, TensorData};

/// A multilayer perceptron with ReLU between layers and a linear output.
#[derive(Module, Debug)]
pub struct Mlp {
    /// Layers, input first.
    pub layers: Vec<Linear>,
}

impl Mlp {
    /// `input → hidden… → output`; the output layer's weights are scaled by `out_scale`
    /// (small initial actions, as MimicKit initialises its actor ×0.01).
    pub fn new(
        input: usize,
        hidden: &[usize],
        output: usize,
        out_scale: f32,
        device: &Device,
    ) -> Self {
        let mut dims = vec![input];
        dims.extend_from_slice(hidden);
        dims.push(output);
        let mut layers: Vec<Linear> = dims
            .windows(2)
            .map(|w| LinearConfig::new(w[0], w[1]).init(device))
            .collect();
        if out_scale != 1.0 {
            let last = layers.last_mut().expect("at least one layer");
            // Detached and re-marked as a leaf, or the scaling would stay in every graph.
            last.weight = last
                .weight
                .clone()
                .map(|w| w.mul_scalar(out_scale).detach().require_grad());
            if let Some(b) = last.bias.take() {
                last.bias = Some(b.map(|b| b.mul_scalar(0.0).detach().require_grad()));
            }
        }
        Self { layers }
    }

    /// Forward pass.
    pub fn forward(&self, x: Tensor<2>) -> Tensor<2> {
        let n = self.layers.len();
        let mut h = x;
        for (i, l) in self.layers.iter().enumerate() {
            h = l.forward(h);
            if i + 1 < n {
                h = relu(h);
            }
        }
        h
    }
}

/// The policy (Gaussian, mean from an MLP, state-independent log std) and the value function.
#[derive(Module, Debug)]
pub struct ActorCritic {
    /// Action mean network.
    pub actor: Mlp,
    /// Value network.
    pub critic: Mlp,
    /// Log standard deviation per action dimension.
    pub log_std: Param<Tensor<1>>,
}

impl ActorCritic {
    /// New networks; `init_std` is the initial action standard deviation (action units).
    pub fn new(obs: usize, act: usize, hidden: &[usize], init_std: f32, device: &Device) -> Self {
        Self {
            actor: Mlp::new(obs, hidden, act, 0.01, device),
            critic: Mlp::new(obs, hidden, 1, 1.0, device),
            log_std: Param::from_tensor(Tensor::full([act], init_std.ln(), device)),
        }
    }

    /// Action means `[B, act]`.
    pub fn mean(&self, obs: Tensor<2>) -> Tensor<2> {
        self.actor.forward(obs)
    }

    /// Values `[B]`.
    pub fn value(&self, obs: Tensor<2>) -> Tensor<1> {
        let [b, _] = obs.dims();
        self.critic.forward(obs).reshape([b])
    }

    /// Log-probabilities `[B]` of `actions` under N(mean, exp(log_std)²), summed over dims.
    pub fn log_prob(&self, mean: Tensor<2>, actions: Tensor<2>) -> Tensor<1> {
        let [b, a] = mean.dims();
        let log_std = self.log_std.val().reshape([1, a]);
        let z = (actions - mean) / log_std.clone().exp();
        let lp = z.square().mul_scalar(-0.5) - log_std - 0.5 * (2.0 * std::f32::consts::PI).ln();
        lp.sum_dim(1).reshape([b])
    }

    /// Entropy of the (state-independent) Gaussian, a scalar tensor `[1]`.
    pub fn entropy(&self) -> Tensor<1> {
        let c = 0.5 + 0.5 * (2.0 * std::f32::consts::PI).ln();
        self.log_std.val().add_scalar(c).sum()
    }

    /// Current action standard deviations.
    pub fn std(&self) -> Vec<f32> {
        to_vec(self.log_std.val().exp())
    }
}

/// The AMP discriminator D(s, s′) on normalised state transitions.
#[derive(Module, Debug)]
pub struct Discriminator {
    /// The network, input `2 × obs` → 1.
    pub net: Mlp,
}

impl Discriminator {
    /// New discriminator for transitions of `obs`-long states.
    pub fn new(obs: usize, hidden: &[usize], device: &Device) -> Self {
        Self {
            net: Mlp::new(2 * obs, hidden, 1, 1.0, device),
        }
    }

    /// Scores `[B]`.
    pub fn forward(&self, x: Tensor<2>) -> Tensor<1> {
        let [b, _] = x.dims();
        self.net.forward(x).reshape([b])
    }

    /// Scores `[B]` and their gradient with respect to the input `[B, in]`, built in the
    /// forward graph so that a penalty on it can be differentiated with respect to the
    /// weights. For a ReLU network D(x) = W_L·m_{L−1}⊙(…m_1⊙(W_1 x + b_1)…) + b_L, with the
    /// masks m_l = 1[pre-activation > 0] locally constant, ∇ₓD = W_1ᵀ (m_1 ⊙ … (m_{L−1} ⊙ W_Lᵀ)):
    /// exact almost everywhere, and what double back-propagation would give (burn's
    /// autodiff has no second-order gradients).
    pub fn forward_with_input_grad(&self, x: Tensor<2>) -> (Tensor<1>, Tensor<2>) {
        let [b, _] = x.dims();
        let layers = &self.net.layers;
        let n = layers.len();
        let mut masks = Vec::with_capacity(n - 1);
        let mut h = x;
        for (i, l) in layers.iter().enumerate() {
            h = l.forward(h);
            if i + 1 < n {
                masks.push(h.clone().detach().greater_elem(0.0).float());
                h = relu(h);
            }
        }
        let score = h.reshape([b]);
        // Back through the layers: g = ∂D/∂(output of layer l−1).
        let w_last = layers[n - 1].weight.val(); // [h, 1]
        let [hl, _] = w_last.dims();
        let mut g = masks[n - 2].clone() * w_last.reshape([1, hl]); // [B, h_{L-1}]
        for l in (0..n - 1).rev() {
            g = g.matmul(layers[l].weight.val().transpose()); // [B, in_l]
            if l > 0 {
                g = g * masks[l - 1].clone();
            }
        }
        (score, g)
    }
}

/// A `[rows, cols]` tensor from f32 data.
pub fn tensor2(data: &[f32], rows: usize, cols: usize, device: &Device) -> Tensor<2> {
    Tensor::from_data(TensorData::new(data.to_vec(), [rows, cols]), device)
}

/// A `[n]` tensor from f32 data.
pub fn tensor1(data: &[f32], device: &Device) -> Tensor<1> {
    Tensor::from_data(TensorData::new(data.to_vec(), [data.len()]), device)
}

/// A tensor's values as f32.
pub fn to_vec<const D: usize>(t: Tensor<D>) -> Vec<f32> {
    t.into_data()
        .convert::<f32>()
        .try_to_vec::<f32>()
        .expect("f32 tensor data")
}

/// A scalar tensor's value.
pub fn scalar(t: Tensor<1>) -> f32 {
    to_vec(t)[0]
}
