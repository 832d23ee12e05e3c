//! The settings of a training run and of its imitation task (read by the environment, the
//! action map, the checkpoint format, the runner and the deployed policy; it imports none of
//! them).

use digit_sim::SimConfig;
use serde::{Deserialize, Serialize};

use crate::amp::AmpConfig;
use crate::assist::AssistConfig;
use crate::observation::ObservationConfig;
use crate::ppo::PpoConfig;
use crate::tracking::TaskReward;

/// How a policy action becomes the 20 motor position targets.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ActionMode {
    /// `target = reference motor pose (next frame) + scale ⊙ clip(a)`.
    Residual,
    /// `target = joint-range centre + half range ⊙ clip(a, ±1)` (MimicKit's action bounds).
    Absolute,
}

/// Settings of the imitation task.
///
/// Fields added after the first skills were trained read their old behaviour when a stored
/// run's settings lack them (`legacy` serde defaults), so every checkpoint keeps acting as it
/// was trained; [`ImitationConfig::default`] is what new runs get.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ImitationConfig {
    /// Action parameterisation.
    pub action_mode: ActionMode,
    /// Residual scale of leg motors (rad per action unit).
    pub leg_scale: f64,
    /// Residual scale of arm motors (rad per action unit).
    pub arm_scale: f64,
    /// Actions are clipped to ±this (residual mode).
    pub action_clip: f64,
    /// Reference-state initialisation: episodes start at uniformly random frames
    /// (otherwise at frame 0).
    pub rsi: bool,
    /// With RSI, the share of episodes that start at frame 0 anyway (the paper: 0.5).
    #[serde(default)]
    pub frame0_share: f64,
    /// With RSI, the share of the other starts drawn in proportion to each frame's recent
    /// failure rate (adaptive RSI, [`crate::rsi::StartSampler`]; 0: uniform). A sampling
    /// setting: a warm start keeps the new run's.
    #[serde(default)]
    pub rsi_failure_share: f64,
    /// Longest episode (s).
    pub episode_s: f64,
    /// Weight of the AMP style reward.
    pub style_weight: f64,
    /// Weight of the task (tracking) reward.
    pub task_weight: f64,
    /// Task reward: joint term scale σ² (rad²) of [`TaskReward::HandAndJoints`] runs stored
    /// before the reward had a form of its own.
    pub joint_sigma2: f64,
    /// Task reward: hand term scale σ² (m²), as `joint_sigma2`.
    pub hand_sigma2: f64,
    /// The task reward's form (`None` in runs stored before it existed: hand and joints
    /// with `joint_sigma2`/`hand_sigma2`).
    #[serde(default)]
    pub reward: Option<TaskReward>,
    /// What the policy sees besides the robot observation and the phase.
    #[serde(default = "ObservationConfig::legacy")]
    pub observation: ObservationConfig,
    /// End the episode at the end of the clip, without bootstrapping (otherwise the last
    /// frame is held until the time limit and surviving samples are "stand at the last pose").
    #[serde(default)]
    pub end_at_clip: bool,
    /// With `end_at_clip`, the clip's last frame is held this long (s) before the episode
    /// ends: a skill runs on past its clip on the robot (the runner holds the last frame),
    /// so the policy must learn to settle there.
    #[serde(default)]
    pub hold_end_s: f64,
    /// With a hold, the episode's end after it is a time limit (bootstrapped) rather than a
    /// terminal state: the runner goes on holding the last frame, so the held stance must be
    /// one the policy can keep (without it, a kick that stood through its 2 s hold fell 1.8 s
    /// after it on the simulated Digit).
    #[serde(default)]
    pub bootstrap_hold: bool,
    /// End the episode when the root is farther than this (m) from the reference root, or
    /// a key body farther than this from its reference (relative to the root).
    #[serde(default)]
    pub max_deviation_m: Option<f64>,
    /// End the episode when a joint is farther than this (rad or m) beyond its URDF limits:
    /// the simulation lets joints past their range, the robot's hard stops and
    /// `policy_runner` do not (it refuses states beyond [`robot_model::JOINT_RANGE_TOLERANCE`]).
    #[serde(default)]
    pub max_joint_overshoot: Option<f64>,
    /// Feed the reference's motor velocities to the motors (the PD law's target velocity).
    #[serde(default)]
    pub feedforward_velocity: bool,
    /// The balance curriculum (an assistive wrench on the pelvis, faded out).
    #[serde(default = "AssistConfig::off")]
    pub assist: AssistConfig,
}

impl Default for ImitationConfig {
    fn default() -> Self {
        Self {
            action_mode: ActionMode::Residual,
            leg_scale: 0.1,
            arm_scale: 0.5,
            action_clip: 3.0,
            rsi: true,
            frame0_share: 0.2,
            rsi_failure_share: 0.0,
            episode_s: 10.0,
            style_weight: 0.0,
            task_weight: 1.0,
            joint_sigma2: 0.5,
            hand_sigma2: 0.01,
            reward: Some(TaskReward::default()),
            observation: ObservationConfig::default(),
            end_at_clip: true,
            hold_end_s: 2.0,
            bootstrap_hold: true,
            max_deviation_m: Some(0.5),
            max_joint_overshoot: Some(0.1),
            feedforward_velocity: true,
            assist: AssistConfig::default(),
        }
    }
}

impl ImitationConfig {
    /// Whether the end of the clip's hold is bootstrapped ([`ImitationConfig::bootstrap_hold`]).
    pub fn bootstrap_hold_end(&self) -> bool {
        self.bootstrap_hold && self.hold_end_s > 0.0
    }

    /// The task reward in force.
    pub fn task_reward(&self) -> TaskReward {
        self.reward.clone().unwrap_or(TaskReward::HandAndJoints {
            joint_sigma2: self.joint_sigma2,
            hand_sigma2: self.hand_sigma2,
        })
    }
}

/// Everything that defines a training run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct TrainConfig {
    /// Parallel environments.
    pub envs: usize,
    /// Rollout length per environment and iteration.
    pub rollout: usize,
    /// Environment-step budget.
    pub total_steps: u64,
    /// Seed of networks, sampling and environments.
    pub seed: u64,
    /// Simulation worker threads.
    pub threads: usize,
    /// Seconds between checkpoints.
    pub checkpoint_every_s: f64,
    /// Imitation task.
    pub imitation: ImitationConfig,
    /// Learner.
    pub ppo: PpoConfig,
    /// Discriminator.
    pub amp: AmpConfig,
    /// The simulation trained on (time step, solver, gains; the episode length comes from
    /// the imitation settings). Runs stored before it was recorded trained on the fine model.
    #[serde(default = "SimConfig::default")]
    pub sim: SimConfig,
    /// On a warm start, keep the parent's hidden layers, critic and normalisers but give the
    /// actor a fresh (near-zero) output layer, so the first actions are ≈ 0 — with residual
    /// actions, plain tracking of the new reference — instead of the parent skill's
    /// corrections for another motion.
    pub warm_start_reset_actor_head: bool,
    /// On a warm start, keep the parent's task too (reward, episode structure, curriculum;
    /// the episode length stays this run's). Off, the task is this run's, e.g. to give a
    /// skill trained before the clip's hold existed the hold (`wia train --config`).
    #[serde(default = "yes")]
    pub warm_start_keeps_task: bool,
    /// Collect the next rollout on another thread while the learner updates on this one.
    #[serde(default)]
    pub pipeline: bool,
    /// Environment steps over which the domain randomisation (`sim.randomization`) ramps in
    /// linearly from none, as in the paper (0: at full strength from the start).
    #[serde(default)]
    pub randomization_ramp_steps: u64,
}

impl Default for TrainConfig {
    fn default() -> Self {
        Self {
            // 4,096 samples per update (the anchors use 4k–130k; 1,024 was too noisy for the
            // leg skills).
            envs: 64,
            rollout: 64,
            total_steps: 1_000_000,
            seed: 1,
            threads: 2,
            checkpoint_every_s: 60.0,
            imitation: ImitationConfig::default(),
            ppo: PpoConfig::default(),
            amp: AmpConfig::default(),
            // No domain randomisation by default: trained under the paper's from the start, a
            // raise-hand policy fell as often under it (85 % vs 95 % of episodes) after
            // 650,000 steps (trainer README); `wia train --randomize` turns it on.
            sim: SimConfig::training(),
            warm_start_reset_actor_head: false,
            // Measured: a left-hand skill warm-started from the shipped raise hand on today's
            // task for 20k steps fell on the simulated Digit; on its parent's task it stands
            // (`tests/pipeline.rs`).
            warm_start_keeps_task: true,
            pipeline: true,
            // Measured on the kick (trainer README): a balancing policy fine-tuned under the
            // paper's randomisation at full strength first falls in most episodes.
            randomization_ramp_steps: 1_000_000,
        }
    }
}

impl TrainConfig {
    /// The simulation settings of this run for episodes of at most `episode_s`.
    pub fn sim_config(&self, episode_s: f64) -> SimConfig {
        with_episode_limit(self.sim.clone(), episode_s)
    }
}

/// The fine simulation (the driver's) for an episode length.
pub fn sim_config(episode_s: f64) -> SimConfig {
    with_episode_limit(SimConfig::default(), episode_s)
}

/// `c` with its episode limit set to `episode_s`.
pub fn with_episode_limit(mut c: SimConfig, episode_s: f64) -> SimConfig {
    c.termination.max_episode_steps =
        (episode_s / (c.dt * c.control_decimation as f64)).round() as usize;
    c
}

/// A warm start keeps what the parent's weights were trained against: its observation, its
/// action map and actuation, and its physics (a parent trained on the fine model without the
/// velocity feed-forward, warm-started on the training model with it, fell on the driver);
/// and its task unless [`TrainConfig::warm_start_keeps_task`] is off. The episode length, the
/// joint range it must keep (the robot's, not the parent's), the learner's settings and the
/// domain randomisation stay the new run's.
pub fn inherit_policy_interface(cfg: &mut TrainConfig, parent: &TrainConfig) {
    let (new, old) = (&mut cfg.imitation, &parent.imitation);
    if cfg.warm_start_keeps_task {
        if *new != *old {
            tracing::info!("warm start: the parent's task settings are kept");
            let (episode_s, overshoot, failure_share) = (
                new.episode_s,
                new.max_joint_overshoot,
                new.rsi_failure_share,
            );
            *new = old.clone();
            new.episode_s = episode_s;
            new.max_joint_overshoot = overshoot;
            new.rsi_failure_share = failure_share;
        }
    } else if new.observation != old.observation
        || new.action_mode != old.action_mode
        || new.leg_scale != old.leg_scale
        || new.arm_scale != old.arm_scale
        || new.action_clip != old.action_clip
        || new.feedforward_velocity != old.feedforward_velocity
    {
        tracing::info!("warm start: the parent's observation and action map are kept");
        new.observation = old.observation.clone();
        new.action_mode = old.action_mode;
        new.leg_scale = old.leg_scale;
        new.arm_scale = old.arm_scale;
        new.action_clip = old.action_clip;
        new.feedforward_velocity = old.feedforward_velocity;
    }
    let randomization = cfg.sim.randomization.clone();
    if cfg.sim != parent.sim {
        tracing::info!("warm start: the parent's simulation settings are kept");
        cfg.sim = parent.sim.clone();
    }
    cfg.sim.randomization = randomization;
}

/// `true` (a serde default).
fn yes() -> bool {
    true
}

/// Strength of the run's domain randomisation after `steps` environment steps: 0 without
/// any, ramping linearly to 1 over [`TrainConfig::randomization_ramp_steps`].
pub fn randomization_strength(cfg: &TrainConfig, steps: u64) -> f64 {
    if cfg.sim.randomization == digit_sim::DomainRandomization::off() {
        0.0
    } else if cfg.randomization_ramp_steps == 0 {
        1.0
    } else {
        (steps as f64 / cfg.randomization_ramp_steps as f64).min(1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_warm_start_keeps_the_parents_task_but_the_robots_joint_range() {
        let mut parent = TrainConfig::default();
        parent.imitation.hold_end_s = 0.0;
        parent.imitation.max_joint_overshoot = None;
        let mut cfg = TrainConfig::default();
        cfg.imitation.episode_s = 4.0;
        inherit_policy_interface(&mut cfg, &parent);
        assert_eq!(cfg.imitation.hold_end_s, 0.0, "the parent's task");
        assert_eq!(cfg.imitation.episode_s, 4.0);
        assert_eq!(
            cfg.imitation.max_joint_overshoot,
            ImitationConfig::default().max_joint_overshoot
        );
    }
}
