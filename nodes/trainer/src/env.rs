//! The imitation environment over `digit_sim`'s [`BatchEnv`]: reference-state
//! initialisation, early termination on falls (the simulation's), PD targets from actions
//! (residual around the reference pose, or absolute), the phase, the task reward, and the
//! transitions the discriminator scores.

use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

use digit_sim::{BatchEnv, BatchStep, EnvHooks, SimShared, StepOutcome};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use robot_model::KinematicState;
use serde::{Deserialize, Serialize};

use crate::error::Result;
use crate::policy::ActionMap;
use crate::reference::{PreparedReference, right_hand_obs_slot};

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
    /// Episode length (s).
    pub episode_s: f64,
    /// Weight of the AMP style reward.
    pub style_weight: f64,
    /// Weight of the task (tracking) reward.
    pub task_weight: f64,
    /// Task reward: joint term scale σ² (rad²) in exp(−Σ Δq² / σ²) over the motors.
    pub joint_sigma2: f64,
    /// Task reward: hand term scale σ² (m²) in exp(−‖Δp_hand‖² / σ²).
    pub hand_sigma2: f64,
}

impl Default for ImitationConfig {
    fn default() -> Self {
        Self {
            action_mode: ActionMode::Residual,
            leg_scale: 0.1,
            arm_scale: 0.5,
            action_clip: 3.0,
            rsi: true,
            episode_s: 10.0,
            style_weight: 0.5,
            task_weight: 0.5,
            joint_sigma2: 0.5,
            hand_sigma2: 0.01,
        }
    }
}

/// Per-episode bookkeeping the trainer reports.
#[derive(Clone, Copy, Debug, Default)]
pub struct EpisodeStats {
    /// Control steps.
    pub steps: usize,
    /// Ended by a fall (or blow-up).
    pub fell: bool,
    /// Sum of the task reward.
    pub task_return: f64,
}

struct Hooks<'a> {
    reference: &'a PreparedReference,
    start: &'a [AtomicUsize],
    cfg: &'a ImitationConfig,
    motor_slots: &'a [usize],
    hand_slot: usize,
    model: &'a robot_model::RobotModel,
}

impl Hooks<'_> {
    fn task_reward(&self, env: usize, state: &KinematicState, steps: usize) -> f64 {
        let f = self
            .reference
            .clamp(self.start[env].load(Ordering::Relaxed) + steps);
        let rq = &self.reference.motor_q[f];
        let dq2: f64 = self
            .motor_slots
            .iter()
            .zip(rq)
            .map(|(&j, r)| (state.q[j] - r).powi(2))
            .sum();
        let hand = hand_position(self.model, state, self.hand_slot);
        let rh = &self.reference.observations[f][self.hand_slot..self.hand_slot + 3];
        let dp2: f64 = hand.iter().zip(rh).map(|(a, b)| (a - b).powi(2)).sum();
        0.5 * (-dq2 / self.cfg.joint_sigma2).exp() + 0.5 * (-dp2 / self.cfg.hand_sigma2).exp()
    }
}

impl EnvHooks for Hooks<'_> {
    fn reward(
        &self,
        env: usize,
        state: &KinematicState,
        _a: &[f64],
        _o: &StepOutcome,
        steps: usize,
    ) -> f64 {
        self.task_reward(env, state, steps)
    }

    fn reset_state(&self, env: usize, rng: &mut ChaCha8Rng) -> Option<KinematicState> {
        // The last frame is excluded so every start has a next frame for the residual base.
        let f = if self.cfg.rsi {
            rng.random_range(0..self.reference.len() - 1)
        } else {
            0
        };
        self.start[env].store(f, Ordering::Relaxed);
        Some(self.reference.states[f].clone())
    }
}

/// Right-hand position relative to the root in the heading frame (the observation's slots).
pub fn hand_position(
    model: &robot_model::RobotModel,
    state: &KinematicState,
    slot: usize,
) -> [f64; 3] {
    let o = robot_model::observe(model, state);
    [o[slot], o[slot + 1], o[slot + 2]]
}

/// The batch of imitation environments.
pub struct ImitationEnv {
    /// The simulated robots.
    pub batch: BatchEnv,
    /// Shared model and simulation settings.
    pub shared: Arc<SimShared>,
    /// The motion to imitate.
    pub reference: PreparedReference,
    /// Task settings.
    pub cfg: ImitationConfig,
    start: Vec<AtomicUsize>,
    motor_slots: Vec<usize>,
    actions: ActionMap,
    hand_slot: usize,
    targets: Vec<f64>,
    /// Current episode statistics per env.
    pub current: Vec<EpisodeStats>,
    /// Episodes finished since the last [`ImitationEnv::take_finished`].
    pub finished: Vec<EpisodeStats>,
    /// Raw observations before the last step (`s` of the transitions), `n × 69`.
    pub prev_obs: Vec<f64>,
    /// Reference frame of each env at the end of the last step (before any reset).
    pub terminal_frames: Vec<usize>,
}

impl ImitationEnv {
    /// `n` environments on `threads` threads imitating `reference`.
    pub fn new(
        shared: Arc<SimShared>,
        reference: PreparedReference,
        cfg: ImitationConfig,
        n: usize,
        seed: u64,
        threads: usize,
    ) -> Result<Self> {
        let mut batch = BatchEnv::new(shared.clone(), n, seed, threads)?;
        let motor_slots = shared.motors.state_index.clone();
        let actions = ActionMap::new(&shared, &cfg);
        let hand_slot = right_hand_obs_slot(&shared.model)?;
        let start: Vec<AtomicUsize> = (0..n).map(|_| AtomicUsize::new(0)).collect();
        {
            let hooks = Hooks {
                reference: &reference,
                start: &start,
                cfg: &cfg,
                motor_slots: &motor_slots,
                hand_slot,
                model: &shared.model,
            };
            batch.reset_all(&hooks)?;
        }
        let prev_obs = batch.last().observations.clone();
        Ok(Self {
            batch,
            shared,
            reference,
            cfg,
            start,
            motor_slots,
            actions,
            hand_slot,
            targets: Vec::new(),
            current: vec![EpisodeStats::default(); n],
            finished: Vec::new(),
            prev_obs,
            terminal_frames: vec![0; n],
        })
    }

    /// Environments.
    pub fn len(&self) -> usize {
        self.batch.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.batch.is_empty()
    }

    /// Motor count.
    pub fn action_dim(&self) -> usize {
        self.batch.action_dim()
    }

    /// Length of the raw (robot) observation, the discriminator's state.
    pub fn state_dim(&self) -> usize {
        self.batch.observation_dim()
    }

    /// Length of the policy observation: the robot observation and the phase.
    pub fn policy_obs_dim(&self) -> usize {
        self.state_dim() + 1
    }

    /// Observation slot of the right hand's x coordinate.
    pub fn hand_slot(&self) -> usize {
        self.hand_slot
    }

    /// Reference frame each env is at now.
    pub fn frames(&self) -> Vec<usize> {
        self.batch
            .envs()
            .zip(&self.start)
            .map(|(e, s)| {
                self.reference
                    .clamp(s.load(Ordering::Relaxed) + e.episode_steps())
            })
            .collect()
    }

    /// Policy observations (raw, un-normalised): robot observation then phase in [0, 1].
    pub fn policy_obs(&self, out: &mut Vec<f64>) {
        let d = self.state_dim();
        let obs = &self.batch.last().observations;
        let last = (self.reference.len() - 1) as f64;
        out.clear();
        for (e, f) in self.frames().into_iter().enumerate() {
            out.extend_from_slice(&obs[e * d..(e + 1) * d]);
            out.push(f as f64 / last);
        }
    }

    /// Policy observation of the terminal states of the last step (before resets).
    pub fn terminal_policy_obs(&self, out: &mut Vec<f64>) {
        let d = self.state_dim();
        let step = self.batch.last();
        let last = (self.reference.len() - 1) as f64;
        out.clear();
        for (e, &f) in self.terminal_frames.iter().enumerate() {
            out.extend_from_slice(&step.terminal_observations[e * d..(e + 1) * d]);
            out.push(f as f64 / last);
        }
    }

    fn start_of(&self, e: usize) -> usize {
        self.start[e].load(Ordering::Relaxed)
    }

    /// Motor targets for actions (`n × act_dim`, policy units).
    pub fn targets_for(&mut self, actions: &[f32]) -> &[f64] {
        let a_dim = self.action_dim();
        let frames = self.frames();
        self.targets.clear();
        for (e, f) in frames.into_iter().enumerate() {
            let next = &self.reference.motor_q[self.reference.clamp(f + 1)];
            self.actions.targets(
                &actions[e * a_dim..(e + 1) * a_dim],
                next,
                &mut self.targets,
            );
        }
        &self.targets
    }

    /// One control step of every env with policy actions; finished envs restart (RSI).
    // Several per-env arrays share the index.
    #[allow(clippy::needless_range_loop)]
    pub fn step(&mut self, actions: &[f32]) -> Result<&BatchStep> {
        self.prev_obs.clear();
        self.prev_obs
            .extend_from_slice(&self.batch.last().observations);
        let starts: Vec<usize> = (0..self.len()).map(|e| self.start_of(e)).collect();
        self.targets_for(actions);
        let targets = std::mem::take(&mut self.targets);
        {
            let hooks = Hooks {
                reference: &self.reference,
                start: &self.start,
                cfg: &self.cfg,
                motor_slots: &self.motor_slots,
                hand_slot: self.hand_slot,
                model: &self.shared.model,
            };
            self.batch.step(&targets, &hooks)?;
        }
        self.targets = targets;
        let step = self.batch.last();
        self.terminal_frames.resize(self.len(), 0);
        for e in 0..self.len() {
            let c = &mut self.current[e];
            c.steps += 1;
            c.task_return += step.rewards[e];
            self.terminal_frames[e] = self.reference.clamp(starts[e] + c.steps);
            if step.done[e] {
                c.fell = step.fell[e] || step.blew_up[e];
                self.finished.push(*c);
                *c = EpisodeStats::default();
            }
        }
        Ok(self.batch.last())
    }

    /// Episodes finished since the last call.
    pub fn take_finished(&mut self) -> Vec<EpisodeStats> {
        std::mem::take(&mut self.finished)
    }
}
