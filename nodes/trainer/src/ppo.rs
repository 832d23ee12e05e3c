//! Proximal policy optimisation: clipped surrogate, value loss, entropy bonus, minibatch
//! epochs, gradient clipping and a KL-adaptive learning rate (rsl_rl's schedule).

use burn::grad_clipping::GradientClippingConfig;
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::tensor::{Device, Tensor};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::amp::shuffle;
use crate::networks::{ActorCritic, scalar, tensor1, tensor2};
use crate::storage::RolloutStorage;

/// PPO settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct PpoConfig {
    /// Hidden layer sizes of actor and critic.
    pub hidden: Vec<usize>,
    /// Initial action standard deviation (policy units).
    pub init_std: f32,
    /// Initial learning rate.
    pub lr: f64,
    /// Adapt the learning rate to keep the KL near this (None: fixed).
    pub desired_kl: Option<f64>,
    /// Lower bound of the adaptive learning rate.
    pub min_lr: f64,
    /// Upper bound of the adaptive learning rate.
    pub max_lr: f64,
    /// Discount.
    pub gamma: f32,
    /// GAE λ.
    pub lambda: f32,
    /// Surrogate clip ε.
    pub clip: f32,
    /// Value loss weight.
    pub value_coef: f32,
    /// Entropy bonus weight.
    pub entropy_coef: f32,
    /// Passes over the rollout.
    pub epochs: usize,
    /// Minibatches per pass.
    pub minibatches: usize,
    /// Gradient norm clip (per parameter tensor, burn's clipping).
    pub max_grad_norm: f32,
    /// Floor of the action standard deviation (policy units; 0: none): a learned σ with no
    /// entropy bonus only shrinks, and the leg skills need exploration to the end.
    #[serde(default)]
    pub min_std: f32,
    /// Clip the value loss as rsl_rl does: max((V − R)², (V_old + clip(V − V_old, ±c) − R)²).
    #[serde(default)]
    pub value_clip: Option<f32>,
    /// Normalise advantages per minibatch (rsl_rl, MimicKit) instead of over the rollout.
    #[serde(default)]
    pub minibatch_advantages: bool,
}

impl Default for PpoConfig {
    fn default() -> Self {
        Self {
            hidden: vec![256, 256],
            init_std: 0.1,
            lr: 3e-4,
            desired_kl: Some(0.01),
            // Measured: with a floor of 1e-5 the untrained critic's noisy advantages drove the
            // rate to the floor within two iterations.
            min_lr: 1e-4,
            max_lr: 1e-3,
            gamma: 0.99,
            lambda: 0.95,
            clip: 0.2,
            value_coef: 1.0,
            entropy_coef: 0.0,
            epochs: 5,
            minibatches: 4,
            max_grad_norm: 1.0,
            min_std: 0.05,
            value_clip: Some(0.2),
            minibatch_advantages: true,
        }
    }
}

/// Statistics of one PPO update.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize)]
pub struct PpoStats {
    /// Mean surrogate loss.
    pub surrogate: f32,
    /// Mean value loss.
    pub value_loss: f32,
    /// Mean approximate KL.
    pub kl: f32,
    /// Learning rate after the update.
    pub lr: f64,
    /// Mean action std after the update.
    pub action_std: f32,
}

/// The learner: actor-critic, optimiser, learning rate.
pub struct Ppo {
    /// Actor-critic on the autodiff device.
    pub model: ActorCritic,
    /// Adam state.
    pub optim: ModuleOptimizer,
    /// Current learning rate.
    pub lr: f64,
    /// Settings.
    pub cfg: PpoConfig,
    /// Autodiff device.
    pub device: Device,
}

impl Ppo {
    /// Fresh networks.
    pub fn new(obs: usize, act: usize, cfg: PpoConfig, device: &Device) -> Self {
        Self {
            model: ActorCritic::new(obs, act, &cfg.hidden, cfg.init_std, device),
            optim: optimizer(cfg.max_grad_norm),
            lr: cfg.lr,
            cfg,
            device: device.clone(),
        }
    }

    /// One update from a filled rollout (advantages computed).
    pub fn update(&mut self, st: &RolloutStorage, rng: &mut ChaCha8Rng) -> PpoStats {
        let n = st.len();
        let (od, ad) = (st.obs_dim, st.act_dim);
        // Advantages normalised over the whole rollout, or per minibatch below.
        let mut adv = st.advantages.clone();
        if !self.cfg.minibatch_advantages {
            normalize(&mut adv);
        }
        let mb = n.div_ceil(self.cfg.minibatches.max(1));
        let mut stats = PpoStats::default();
        let mut count = 0.0;
        for _ in 0..self.cfg.epochs {
            let mut idx: Vec<usize> = (0..n).collect();
            shuffle(&mut idx, rng);
            for chunk in idx.chunks(mb) {
                let m = chunk.len();
                let gather = |src: &[f32], w: usize| -> Vec<f32> {
                    let mut v = Vec::with_capacity(m * w);
                    for &i in chunk {
                        v.extend_from_slice(&src[i * w..(i + 1) * w]);
                    }
                    v
                };
                let dev = &self.device;
                let obs = tensor2(&gather(&st.obs, od), m, od, dev);
                let act = tensor2(&gather(&st.actions, ad), m, ad, dev);
                let old_mu = tensor2(&gather(&st.means, ad), m, ad, dev);
                let old_lp = tensor1(&gather(&st.log_probs, 1), dev);
                let mut a_mb = gather(&adv, 1);
                if self.cfg.minibatch_advantages {
                    normalize(&mut a_mb);
                }
                let a = tensor1(&a_mb, dev);
                let ret = tensor1(&gather(&st.returns, 1), dev);
                let mu = self.model.mean(obs.clone());
                let lp = self.model.log_prob(mu.clone(), act);
                let ratio = (lp - old_lp).exp();
                let s1 = ratio.clone() * a.clone();
                let s2 = ratio.clamp(1.0 - self.cfg.clip, 1.0 + self.cfg.clip) * a;
                let surrogate = -s1.min_pair(s2).mean();
                let v = self.model.value(obs);
                let value_loss = self.value_loss(v, ret, || tensor1(&gather(&st.values, 1), dev));
                let entropy = self.model.entropy();
                let loss = surrogate.clone() + value_loss.clone().mul_scalar(self.cfg.value_coef)
                    - entropy.mul_scalar(self.cfg.entropy_coef);
                // KL(old ‖ new) of diagonal Gaussians; the old std is the std before this
                // update's first step (state-independent), approximated by the current one.
                let kl = kl_same_std(&self.model, old_mu, mu.detach());
                stats.kl += kl;
                stats.surrogate += scalar(surrogate.detach());
                stats.value_loss += scalar(value_loss.detach());
                count += 1.0;
                self.adapt_learning_rate(kl as f64);
                let grads = GradientsParams::from_grads(loss.backward(), &self.model);
                self.model = self.optim.step(self.lr, self.model.clone(), grads);
                self.floor_std();
            }
        }
        stats.surrogate /= count;
        stats.value_loss /= count;
        stats.kl /= count;
        stats.lr = self.lr;
        let s = self.model.std();
        stats.action_std = s.iter().sum::<f32>() / s.len() as f32;
        stats
    }
}

impl Ppo {
    /// The value loss of predictions `v` against returns `ret`, clipped around the rollout's
    /// values (`old_values`) when [`PpoConfig::value_clip`] is set.
    fn value_loss(
        &self,
        v: Tensor<1>,
        ret: Tensor<1>,
        old_values: impl FnOnce() -> Tensor<1>,
    ) -> Tensor<1> {
        match self.cfg.value_clip {
            Some(c) => {
                let old_v = old_values();
                let clipped = old_v.clone() + (v.clone() - old_v).clamp(-c, c);
                let l1 = (v - ret.clone()).square();
                let l2 = (clipped - ret).square();
                l1.max_pair(l2).mean()
            }
            None => (v - ret).square().mean(),
        }
    }

    /// rsl_rl's adaptive schedule: the learning rate falls when a minibatch's KL exceeds
    /// twice [`PpoConfig::desired_kl`] and rises when it is under half of it.
    fn adapt_learning_rate(&mut self, kl: f64) {
        if let Some(target) = self.cfg.desired_kl {
            if kl > 2.0 * target {
                self.lr = (self.lr / 1.5).max(self.cfg.min_lr);
            } else if kl < 0.5 * target && kl > 0.0 {
                self.lr = (self.lr * 1.5).min(self.cfg.max_lr);
            }
        }
    }

    /// Keeps the action standard deviation at or above [`PpoConfig::min_std`].
    fn floor_std(&mut self) {
        if self.cfg.min_std > 0.0 {
            let floor = self.cfg.min_std.ln();
            self.model.log_std = self
                .model
                .log_std
                .clone()
                .map(|t| t.clamp_min(floor).detach().require_grad());
        }
    }
}

/// Shifts and scales `v` to mean 0 and standard deviation 1 (in place).
fn normalize(v: &mut [f32]) {
    let n = v.len().max(1) as f32;
    let mean = v.iter().sum::<f32>() / n;
    let var = v.iter().map(|a| (a - mean).powi(2)).sum::<f32>() / n;
    let sd = var.sqrt().max(1e-8);
    for a in v.iter_mut() {
        *a = (*a - mean) / sd;
    }
}

fn kl_same_std(model: &ActorCritic, old_mu: Tensor<2>, mu: Tensor<2>) -> f32 {
    let [_, a] = mu.dims();
    let var = model
        .log_std
        .val()
        .detach()
        .mul_scalar(2.0)
        .exp()
        .reshape([1, a]);
    scalar(
        ((old_mu - mu).square() / var.mul_scalar(2.0))
            .sum_dim(1)
            .mean(),
    )
}

/// The learner's optimiser (fresh state).
pub fn optimizer(max_grad_norm: f32) -> ModuleOptimizer {
    AdamConfig::new()
        .with_grad_clipping(Some(GradientClippingConfig::Norm(max_grad_norm)))
        .init()
}
