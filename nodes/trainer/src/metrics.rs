//! What one training iteration measured: a row of `progress.csv`, the progress line and
//! `wia train --json` (a leaf module: the runner, the log and the checkpoint format read it).

use serde::{Deserialize, Serialize};

/// Metrics of one iteration (one CSV row).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct IterationMetrics {
    /// Iteration number (1-based).
    pub iteration: u64,
    /// Environment steps so far.
    pub steps: u64,
    /// Wall time so far (s).
    pub wall_s: f64,
    /// Collection speed (env steps per second of rollout time).
    pub collect_steps_per_s: f64,
    /// Learner speed (samples × epochs per second of PPO time).
    pub learn_samples_per_s: f64,
    /// Rollout time (s).
    pub collect_s: f64,
    /// PPO time (s).
    pub learn_s: f64,
    /// Discriminator time (s), style rewards included.
    pub disc_s: f64,
    /// Episodes finished in this iteration.
    pub episodes: usize,
    /// Mean length of those episodes (s).
    pub mean_episode_len_s: f64,
    /// Fraction of those that fell.
    pub fall_frac: f64,
    /// Mean style reward per step.
    pub style_reward: f64,
    /// Mean task reward per step.
    pub task_reward: f64,
    /// Mean D on reference transitions.
    pub d_ref: f64,
    /// Mean D on policy transitions.
    pub d_pol: f64,
    /// Discriminator LSQ loss.
    pub disc_loss: f64,
    /// Gradient penalty.
    pub grad_penalty: f64,
    /// Value loss.
    pub value_loss: f64,
    /// Surrogate loss.
    pub surrogate: f64,
    /// Approximate KL.
    pub kl: f64,
    /// Learning rate.
    pub lr: f64,
    /// Mean action std.
    pub action_std: f64,
    /// Environment steps per second of this iteration's wall time (collection, rewards and
    /// learning together).
    pub steps_per_s: f64,
    /// Scale of the assistive wrench during this iteration (0: none).
    pub assist_scale: f64,
    /// Fraction of the finished episodes that fell or drifted off the reference.
    pub fail_frac: f64,
    /// Strength of the domain randomisation during this iteration (0: none, 1: as set).
    pub randomization_strength: f64,
}
