//! N environments stepped in parallel (rayon) behind a vectorised API for the trainer.

use std::sync::Arc;

use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use robot_model::KinematicState;

use crate::env::{DigitEnv, EnvCounters, SimShared, StepOutcome};
use crate::error::SimError;
use crate::randomization::DomainRandomization;

/// Task-specific hooks the trainer plugs into a batch: rewards, extra termination and the
/// state each episode starts from. Called from worker threads.
pub trait EnvHooks: Sync {
    /// Reward for a finished control step (before any reset).
    fn reward(
        &self,
        _env: usize,
        _state: &KinematicState,
        _action: &[f64],
        _outcome: &StepOutcome,
        _episode_steps: usize,
    ) -> f64 {
        0.0
    }

    /// Whether the task ends the episode here (in addition to falls, blow-ups and the time limit).
    fn terminate(&self, _env: usize, _state: &KinematicState, _episode_steps: usize) -> bool {
        false
    }

    /// Whether the task ends the episode here as a time limit: the episode ends but its
    /// last state is bootstrapped (it could have gone on), as at the episode step limit.
    fn truncate(&self, _env: usize, _state: &KinematicState, _episode_steps: usize) -> bool {
        false
    }

    /// Called before every control step of env `env` with its simulation, e.g. to set motor
    /// feed-forward velocities or an assistive wrench for that step.
    fn prepare_step(&self, _env: usize, _sim: &mut DigitEnv) -> Result<(), SimError> {
        Ok(())
    }

    /// The state a new episode starts from (reference-state initialisation); `None`: standing.
    fn reset_state(&self, _env: usize, _rng: &mut ChaCha8Rng) -> Option<KinematicState> {
        None
    }
}

/// Hooks with zero reward, no extra termination, standing resets.
pub struct NoHooks;
impl EnvHooks for NoHooks {}

/// The outputs of one batched control step, laid out env-major.
#[derive(Clone, Debug, Default)]
pub struct BatchStep {
    /// Observations to act on next (after the automatic reset of finished envs), `n × obs_dim`.
    pub observations: Vec<f64>,
    /// Observations at the end of the step, before any reset (for bootstrapping on time-outs).
    pub terminal_observations: Vec<f64>,
    /// Rewards from the hooks.
    pub rewards: Vec<f64>,
    /// Episode over (fall, blow-up, time limit or task termination); the env was reset.
    pub done: Vec<bool>,
    /// The robot fell.
    pub fell: Vec<bool>,
    /// The simulation blew up.
    pub blew_up: Vec<bool>,
    /// The time limit was reached.
    pub truncated: Vec<bool>,
    /// Kinematic state at the end of the step (before any reset).
    pub states: Vec<KinematicState>,
}

struct Slot {
    env: DigitEnv,
    obs: Vec<f64>,
    terminal_obs: Vec<f64>,
    reward: f64,
    outcome: StepOutcome,
    done: bool,
    final_state: KinematicState,
    error: Option<SimError>,
}

/// A batch of environments sharing one robot model and configuration.
pub struct BatchEnv {
    slots: Vec<Slot>,
    pool: Option<rayon::ThreadPool>,
    obs_dim: usize,
    act_dim: usize,
    out: BatchStep,
}

/// Seed of environment `i` in a batch seeded with `seed`.
pub fn env_seed(seed: u64, i: usize) -> u64 {
    seed ^ (i as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15)
}

impl BatchEnv {
    /// `n` environments on `threads` worker threads (1: the calling thread only).
    pub fn new(
        shared: Arc<SimShared>,
        n: usize,
        seed: u64,
        threads: usize,
    ) -> Result<Self, SimError> {
        let obs_dim = shared.observation_dim();
        let act_dim = shared.action_dim();
        let slots = (0..n)
            .map(|i| {
                let env = DigitEnv::new(shared.clone(), env_seed(seed, i))?;
                Ok(Slot {
                    env,
                    obs: vec![0.0; obs_dim],
                    terminal_obs: vec![0.0; obs_dim],
                    reward: 0.0,
                    outcome: StepOutcome::default(),
                    done: false,
                    final_state: KinematicState::zero(0),
                    error: None,
                })
            })
            .collect::<Result<Vec<_>, SimError>>()?;
        let pool = if threads > 1 {
            Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .thread_name(|i| format!("digit-sim-{i}"))
                    .build()
                    .map_err(|e| SimError::Config(format!("thread pool: {e}")))?,
            )
        } else {
            None
        };
        let mut b = Self {
            slots,
            pool,
            obs_dim,
            act_dim,
            out: BatchStep::default(),
        };
        b.gather_initial();
        Ok(b)
    }

    /// Number of environments.
    pub fn len(&self) -> usize {
        self.slots.len()
    }

    /// Whether the batch is empty.
    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }

    /// Observation length per environment.
    pub fn observation_dim(&self) -> usize {
        self.obs_dim
    }

    /// Action length per environment (motor position targets, rad, motor order).
    pub fn action_dim(&self) -> usize {
        self.act_dim
    }

    /// The environments (read access).
    pub fn envs(&self) -> impl Iterator<Item = &DigitEnv> {
        self.slots.iter().map(|s| &s.env)
    }

    /// Sets every environment's domain randomisation ([`DigitEnv::set_randomization`]).
    pub fn set_randomization(&mut self, dr: &DomainRandomization) {
        for s in &mut self.slots {
            s.env.set_randomization(dr.clone());
        }
    }

    /// Counters summed over the batch.
    pub fn counters(&self) -> EnvCounters {
        self.slots.iter().fold(EnvCounters::default(), |mut a, s| {
            let c = s.env.counters();
            a.episodes += c.episodes;
            a.falls += c.falls;
            a.blow_ups += c.blow_ups;
            a.physics_steps += c.physics_steps;
            a
        })
    }

    /// The last step's outputs (after [`BatchEnv::new`]: the initial observations).
    pub fn last(&self) -> &BatchStep {
        &self.out
    }

    /// Resets every environment (through the hooks' reset state) and returns the observations.
    pub fn reset_all<H: EnvHooks>(&mut self, hooks: &H) -> Result<&BatchStep, SimError> {
        for (i, s) in self.slots.iter_mut().enumerate() {
            match hooks.reset_state(i, s.env.rng()) {
                Some(st) => s.env.reset_to(&st)?,
                None => s.env.reset()?,
            }
        }
        self.gather_initial();
        Ok(&self.out)
    }

    /// One control step of every environment: `actions` holds `n × action_dim` motor targets.
    /// Finished environments are reset (hooks' reset state) and their new observation returned.
    pub fn step<H: EnvHooks>(
        &mut self,
        actions: &[f64],
        hooks: &H,
    ) -> Result<&BatchStep, SimError> {
        let n = self.slots.len();
        if actions.len() != n * self.act_dim {
            return Err(SimError::Dimension {
                what: "batched actions",
                expected: n * self.act_dim,
                got: actions.len(),
            });
        }
        let act_dim = self.act_dim;
        let work = |(i, (s, a)): (usize, (&mut Slot, &[f64]))| {
            s.error = None;
            let r = (|| -> Result<(), SimError> {
                hooks.prepare_step(i, &mut s.env)?;
                let mut outcome = s.env.step(a)?;
                let steps = s.env.episode_steps();
                let task_end = !outcome.blew_up && hooks.terminate(i, s.env.state(), steps);
                let task_limit =
                    !outcome.done() && !task_end && hooks.truncate(i, s.env.state(), steps);
                s.reward = hooks.reward(i, s.env.state(), a, &outcome, steps);
                s.env.observe_into(&mut s.terminal_obs);
                s.done = outcome.done() || task_end || task_limit;
                if task_end {
                    outcome.truncated = false;
                } else if task_limit {
                    outcome.truncated = true;
                }
                s.outcome = outcome;
                s.final_state.clone_from(s.env.state());
                if s.done {
                    match hooks.reset_state(i, s.env.rng()) {
                        Some(st) => s.env.reset_to(&st)?,
                        None => s.env.reset()?,
                    }
                    s.env.observe_into(&mut s.obs);
                } else {
                    s.obs.copy_from_slice(&s.terminal_obs);
                }
                Ok(())
            })();
            if let Err(e) = r {
                s.error = Some(e);
            }
        };
        match &self.pool {
            Some(pool) => pool.install(|| {
                self.slots
                    .par_iter_mut()
                    .zip(actions.par_chunks(act_dim))
                    .enumerate()
                    .for_each(work)
            }),
            None => self
                .slots
                .iter_mut()
                .zip(actions.chunks(act_dim))
                .enumerate()
                .for_each(work),
        }
        if let Some(e) = self.slots.iter_mut().find_map(|s| s.error.take()) {
            return Err(e);
        }
        self.gather();
        Ok(&self.out)
    }

    fn gather_initial(&mut self) {
        for s in &mut self.slots {
            s.env.observe_into(&mut s.obs);
            s.terminal_obs.copy_from_slice(&s.obs);
            s.reward = 0.0;
            s.outcome = StepOutcome::default();
            s.done = false;
            s.final_state.clone_from(s.env.state());
        }
        self.gather();
    }

    fn gather(&mut self) {
        let o = &mut self.out;
        o.observations.clear();
        o.terminal_observations.clear();
        o.rewards.clear();
        o.done.clear();
        o.fell.clear();
        o.blew_up.clear();
        o.truncated.clear();
        o.states
            .resize_with(self.slots.len(), || KinematicState::zero(0));
        for (k, s) in self.slots.iter().enumerate() {
            o.observations.extend_from_slice(&s.obs);
            o.terminal_observations.extend_from_slice(&s.terminal_obs);
            o.rewards.push(s.reward);
            o.done.push(s.done);
            o.fell.push(s.outcome.fell);
            o.blew_up.push(s.outcome.blew_up);
            o.truncated.push(s.outcome.truncated);
            o.states[k].clone_from(&s.final_state);
        }
    }
}
