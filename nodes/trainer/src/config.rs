//! The settings of the imitation task (a leaf module: the environment, the action map, the
//! checkpoint format and the deployed policy all read it).

use serde::{Deserialize, Serialize};

use crate::assist::AssistConfig;
use crate::observation::ObservationConfig;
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
