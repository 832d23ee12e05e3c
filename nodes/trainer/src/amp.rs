//! Adversarial Motion Priors: the discriminator's least-squares objective with a gradient
//! penalty on reference samples, its update, and the style reward (the paper's Eq. 3).

use burn::grad_clipping::GradientClippingConfig;
use burn::module::Module;
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::tensor::{Device, Tensor};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::networks::{Discriminator, scalar, tensor2, to_vec};
use crate::normalizer::Normalizer;

/// Discriminator settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct AmpConfig {
    /// Hidden layer sizes.
    pub hidden: Vec<usize>,
    /// Adam learning rate.
    pub lr: f64,
    /// Gradient-penalty weight w_gp in (w_gp / 2)·E_ref‖∇D‖².
    pub grad_penalty: f32,
    /// Weight of ‖W_out‖² (logit regularisation, MimicKit 0.01).
    pub logit_reg: f32,
    /// Passes over the rollout's policy transitions per iteration.
    pub epochs: usize,
    /// Minibatch size (policy and reference samples each).
    pub minibatch: usize,
}

impl Default for AmpConfig {
    fn default() -> Self {
        Self {
            hidden: vec![256, 256],
            lr: 1e-4,
            grad_penalty: 10.0,
            logit_reg: 0.01,
            epochs: 1,
            minibatch: 512,
        }
    }
}

/// The style reward of Eq. 3: max(0, 1 − 0.25·(D − 1)²).
pub fn style_reward(d: f32) -> f32 {
    (1.0 - 0.25 * (d - 1.0) * (d - 1.0)).max(0.0)
}

/// Parts of the discriminator objective (scalar tensors) for one minibatch.
pub struct DiscLoss {
    /// Total: LSQ terms + (w_gp/2)·GP + logit regularisation.
    pub total: Tensor<1>,
    /// E_ref[(D − 1)²] + E_pol[(D + 1)²].
    pub lsq: Tensor<1>,
    /// E_ref[‖∇ₓD‖²].
    pub grad_penalty: Tensor<1>,
    /// Scores of the reference samples.
    pub d_ref: Tensor<1>,
    /// Scores of the policy samples.
    pub d_pol: Tensor<1>,
}

/// The discriminator objective on normalised reference and policy transitions.
pub fn disc_loss(
    d: &Discriminator,
    reference: Tensor<2>,
    policy: Tensor<2>,
    cfg: &AmpConfig,
) -> DiscLoss {
    let (d_ref, grad) = d.forward_with_input_grad(reference);
    let d_pol = d.forward(policy);
    let lsq = (d_ref.clone() - 1.0).square().mean() + (d_pol.clone() + 1.0).square().mean();
    let gp = grad.square().sum_dim(1).mean();
    let w = d.net.layers.last().expect("layers").weight.val();
    let reg = w.square().sum();
    let total =
        lsq.clone() + gp.clone().mul_scalar(0.5 * cfg.grad_penalty) + reg.mul_scalar(cfg.logit_reg);
    DiscLoss {
        total,
        lsq,
        grad_penalty: gp.reshape([1]),
        d_ref,
        d_pol,
    }
}

/// Statistics of one discriminator update.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize)]
pub struct AmpStats {
    /// Mean LSQ loss.
    pub loss: f32,
    /// Mean gradient penalty E‖∇D‖².
    pub grad_penalty: f32,
    /// Mean D on reference transitions.
    pub d_ref: f32,
    /// Mean D on policy transitions.
    pub d_pol: f32,
}

/// The discriminator, its optimiser and its input normaliser.
pub struct Amp {
    /// The discriminator (on the autodiff device).
    pub disc: Discriminator,
    /// Its optimiser.
    pub optim: ModuleOptimizer,
    /// Normaliser of single states (applied to s and s′ alike).
    pub norm: Normalizer,
    /// Settings.
    pub cfg: AmpConfig,
    /// The autodiff device.
    pub device: Device,
}

impl Amp {
    /// A fresh discriminator for `state_dim`-long states.
    pub fn new(state_dim: usize, cfg: AmpConfig, device: &Device) -> Self {
        Self {
            disc: Discriminator::new(state_dim, &cfg.hidden, device),
            optim: optimizer(),
            norm: Normalizer::new(state_dim),
            cfg,
            device: device.clone(),
        }
    }

    /// Normalised transitions `[s, s′]` (rows of `2 × dim` f32) from raw state pairs.
    pub fn inputs(&self, s: &[f64], s_next: &[f64]) -> Vec<f32> {
        let d = self.norm.dim();
        let (mut a, mut b) = (Vec::new(), Vec::new());
        self.norm.normalize(s, &mut a);
        self.norm.normalize(s_next, &mut b);
        let mut out = Vec::with_capacity(a.len() * 2);
        for (ra, rb) in a.chunks_exact(d).zip(b.chunks_exact(d)) {
            out.extend_from_slice(ra);
            out.extend_from_slice(rb);
        }
        out
    }

    /// Style rewards of raw transitions.
    pub fn style_rewards(&self, s: &[f64], s_next: &[f64]) -> (Vec<f32>, Vec<f32>) {
        let x = self.inputs(s, s_next);
        let n = x.len() / (2 * self.norm.dim());
        let disc = self.disc.valid();
        let dev = self.device.clone().inner();
        let d = to_vec(disc.forward(tensor2(&x, n, 2 * self.norm.dim(), &dev)));
        (d.iter().map(|&v| style_reward(v)).collect(), d)
    }

    /// Trains on the rollout's policy transitions and as many random reference transitions.
    /// `reference_obs` holds the reference frames' observations.
    pub fn update(
        &mut self,
        pol_s: &[f64],
        pol_next: &[f64],
        reference_obs: &[Vec<f64>],
        rng: &mut ChaCha8Rng,
    ) -> AmpStats {
        let d = self.norm.dim();
        let n = pol_s.len() / d;
        let mb = self.cfg.minibatch.min(n).max(1);
        let mut stats = AmpStats::default();
        let mut count = 0.0f32;
        for _ in 0..self.cfg.epochs {
            let mut idx: Vec<usize> = (0..n).collect();
            shuffle(&mut idx, rng);
            for chunk in idx.chunks(mb) {
                let m = chunk.len();
                let (mut ps, mut pn, mut rs, mut rn) = (
                    Vec::with_capacity(m * d),
                    Vec::with_capacity(m * d),
                    Vec::with_capacity(m * d),
                    Vec::with_capacity(m * d),
                );
                for &i in chunk {
                    ps.extend_from_slice(&pol_s[i * d..(i + 1) * d]);
                    pn.extend_from_slice(&pol_next[i * d..(i + 1) * d]);
                    let f = rng.random_range(0..reference_obs.len() - 1);
                    rs.extend_from_slice(&reference_obs[f]);
                    rn.extend_from_slice(&reference_obs[f + 1]);
                }
                // Both kinds update the normaliser, so that dimensions the reference holds
                // constant keep a scale the policy's jitter can be compared on.
                self.norm.update(&ps);
                self.norm.update(&rs);
                let xp = tensor2(&self.inputs(&ps, &pn), m, 2 * d, &self.device);
                let xr = tensor2(&self.inputs(&rs, &rn), m, 2 * d, &self.device);
                let loss = disc_loss(&self.disc, xr, xp, &self.cfg);
                stats.loss += scalar(loss.lsq.clone().detach());
                stats.grad_penalty += scalar(loss.grad_penalty.clone().detach());
                stats.d_ref += scalar(loss.d_ref.clone().detach().mean());
                stats.d_pol += scalar(loss.d_pol.clone().detach().mean());
                count += 1.0;
                let grads = GradientsParams::from_grads(loss.total.backward(), &self.disc);
                self.disc = self.optim.step(self.cfg.lr, self.disc.clone(), grads);
            }
        }
        if count > 0.0 {
            stats.loss /= count;
            stats.grad_penalty /= count;
            stats.d_ref /= count;
            stats.d_pol /= count;
        }
        stats
    }
}

/// The discriminator's optimiser (fresh state).
pub fn optimizer() -> ModuleOptimizer {
    AdamConfig::new()
        .with_grad_clipping(Some(GradientClippingConfig::Norm(1.0)))
        .init()
}

/// Fisher–Yates shuffle with our generator (reproducible across resumes).
pub fn shuffle(v: &mut [usize], rng: &mut ChaCha8Rng) {
    for i in (1..v.len()).rev() {
        let j = rng.random_range(0..=i);
        v.swap(i, j);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::networks::tensor1;

    #[test]
    fn style_reward_is_eq_3() {
        assert_eq!(style_reward(1.0), 1.0);
        assert!((style_reward(0.0) - 0.75).abs() < 1e-7);
        assert_eq!(style_reward(-1.0), 0.0);
        assert_eq!(style_reward(-3.0), 0.0);
        assert!((style_reward(2.0) - 0.75).abs() < 1e-7);
    }

    #[test]
    fn loss_and_gradient_penalty_match_the_formula() {
        let dev = Device::flex().autodiff();
        dev.seed(3);
        let cfg = AmpConfig {
            hidden: vec![8, 8],
            logit_reg: 0.0,
            ..Default::default()
        };
        let d = Discriminator::new(2, &cfg.hidden, &dev);
        let xr: Vec<f32> = vec![0.3, -0.2, 0.5, 0.1, -0.7, 0.4, 0.2, 0.9];
        let xp: Vec<f32> = vec![1.3, 0.2, -0.5, 0.6, 0.1, -0.4, 0.8, -0.1];
        let l = disc_loss(&d, tensor2(&xr, 2, 4, &dev), tensor2(&xp, 2, 4, &dev), &cfg);
        let dr = to_vec(l.d_ref.clone());
        let dp = to_vec(l.d_pol.clone());
        let lsq = ((dr[0] - 1.0).powi(2) + (dr[1] - 1.0).powi(2)) / 2.0
            + ((dp[0] + 1.0).powi(2) + (dp[1] + 1.0).powi(2)) / 2.0;
        assert!((scalar(l.lsq.clone()) - lsq).abs() < 1e-5);
        // Gradient penalty against central finite differences of D.
        let eval = |x: &[f32]| to_vec(d.valid().forward(tensor2(x, 1, 4, &dev.clone().inner())))[0];
        let mut gp = 0.0;
        for r in 0..2 {
            let row = &xr[r * 4..r * 4 + 4];
            for k in 0..4 {
                let (mut a, mut b) = (row.to_vec(), row.to_vec());
                a[k] += 1e-3;
                b[k] -= 1e-3;
                let g = (eval(&a) - eval(&b)) / 2e-3;
                gp += g * g;
            }
        }
        gp /= 2.0;
        let got = scalar(l.grad_penalty.clone());
        assert!(
            (got - gp).abs() < 1e-2 * gp.max(1e-3),
            "gp {got} vs finite differences {gp}"
        );
        let total = scalar(l.total.clone());
        assert!((total - (lsq + 5.0 * gp)).abs() < 1e-2 * total.abs().max(1.0));
        // The penalty is differentiable with respect to the weights.
        let grads = l.grad_penalty.backward();
        let w0 = d.net.layers[0].weight.val();
        assert!(w0.grad(&grads).is_some());
        let _ = tensor1(&[0.0], &dev);
    }
}
