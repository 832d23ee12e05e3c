//! Rollout storage and generalised advantage estimation.

/// One rollout: `steps × envs` transitions, time-major (`t * envs + e`).
#[derive(Clone, Debug, Default)]
pub struct RolloutStorage {
    /// Environments.
    pub envs: usize,
    /// Policy observation length.
    pub obs_dim: usize,
    /// Action length.
    pub act_dim: usize,
    /// Normalised policy observations the actions were taken on.
    pub obs: Vec<f32>,
    /// Sampled (unclipped) actions.
    pub actions: Vec<f32>,
    /// Log-probabilities of the actions under the rollout policy.
    pub log_probs: Vec<f32>,
    /// Action means of the rollout policy (for the KL estimate).
    pub means: Vec<f32>,
    /// Rewards (task + style, with the time-out bootstrap added).
    pub rewards: Vec<f32>,
    /// Episode ended here (any reason).
    pub dones: Vec<bool>,
    /// Value estimates V(s_t).
    pub values: Vec<f32>,
    /// Advantages (after [`RolloutStorage::compute_returns`]).
    pub advantages: Vec<f32>,
    /// Value targets.
    pub returns: Vec<f32>,
}

impl RolloutStorage {
    /// Empty storage for `envs` environments.
    pub fn new(envs: usize, obs_dim: usize, act_dim: usize) -> Self {
        Self {
            envs,
            obs_dim,
            act_dim,
            ..Default::default()
        }
    }

    /// Number of stored transitions.
    pub fn len(&self) -> usize {
        self.rewards.len()
    }

    /// Whether nothing is stored.
    pub fn is_empty(&self) -> bool {
        self.rewards.is_empty()
    }

    /// Drops everything (keeps the allocations).
    pub fn clear(&mut self) {
        self.obs.clear();
        self.actions.clear();
        self.log_probs.clear();
        self.means.clear();
        self.rewards.clear();
        self.dones.clear();
        self.values.clear();
        self.advantages.clear();
        self.returns.clear();
    }

    /// Computes advantages and returns with GAE(λ); `last_values` is V(s_T) per env.
    pub fn compute_returns(&mut self, last_values: &[f32], gamma: f32, lambda: f32) {
        let (adv, ret) = gae(
            &self.rewards,
            &self.values,
            &self.dones,
            last_values,
            self.envs,
            gamma,
            lambda,
        );
        self.advantages = adv;
        self.returns = ret;
    }
}

/// Generalised advantage estimation over time-major arrays (`t * envs + e`).
///
/// `dones[t]` cuts the recursion after step t (the next state belongs to a new episode);
/// time-outs are handled by the caller, which adds γ·V(terminal state) to the reward.
/// Returns `(advantages, returns = advantages + values)`.
// Rewards, values and dones are indexed by (step, env) together.
#[allow(clippy::needless_range_loop)]
pub fn gae(
    rewards: &[f32],
    values: &[f32],
    dones: &[bool],
    last_values: &[f32],
    envs: usize,
    gamma: f32,
    lambda: f32,
) -> (Vec<f32>, Vec<f32>) {
    let n = rewards.len();
    let steps = n / envs;
    let mut adv = vec![0.0f32; n];
    for e in 0..envs {
        let mut next_adv = 0.0f32;
        let mut next_value = last_values[e];
        for t in (0..steps).rev() {
            let i = t * envs + e;
            let not_done = if dones[i] { 0.0 } else { 1.0 };
            let delta = rewards[i] + gamma * next_value * not_done - values[i];
            next_adv = delta + gamma * lambda * not_done * next_adv;
            adv[i] = next_adv;
            next_value = values[i];
        }
    }
    let ret = adv.iter().zip(values).map(|(a, v)| a + v).collect();
    (adv, ret)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gae_matches_a_hand_computation() {
        // One env, three steps, episode ends after step 1.
        let (g, l) = (0.9f32, 0.8f32);
        let r = [1.0, 2.0, 3.0];
        let v = [0.5, 1.0, 1.5];
        let d = [false, true, false];
        let last = [2.0];
        let (adv, ret) = gae(&r, &v, &d, &last, 1, g, l);
        // t=2: δ = 3 + 0.9·2 − 1.5 = 3.3; A = 3.3
        // t=1 (done): δ = 2 − 1 = 1; A = 1
        // t=0: δ = 1 + 0.9·1 − 0.5 = 1.4; A = 1.4 + 0.9·0.8·1 = 2.12
        let want = [2.12f32, 1.0, 3.3];
        for k in 0..3 {
            assert!((adv[k] - want[k]).abs() < 1e-5, "{adv:?}");
            assert!((ret[k] - (want[k] + v[k])).abs() < 1e-5);
        }
    }

    #[test]
    fn gae_keeps_environments_apart() {
        // Two envs interleaved time-major; env 1 has zero reward.
        let r = [1.0, 0.0, 1.0, 0.0];
        let v = [0.0; 4];
        let d = [false; 4];
        let (adv, _) = gae(&r, &v, &d, &[0.0, 0.0], 2, 1.0, 1.0);
        assert_eq!(adv, vec![2.0, 0.0, 1.0, 0.0]);
    }
}
