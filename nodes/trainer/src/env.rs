//! The imitation environment over `digit_sim`'s [`BatchEnv`]: reference-state
//! initialisation, early termination on falls (the simulation's), PD targets from actions
//! (residual around the reference pose, or absolute), the phase, the task reward, and the
//! transitions the discriminator scores.

use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

use digit_sim::{BatchEnv, BatchStep, DigitEnv, EnvHooks, SimError, SimShared, StepOutcome};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use robot_model::KinematicState;

use crate::action::ActionMap;
pub use crate::config::{ActionMode, ImitationConfig};
use crate::error::{Result, TrainError};
use crate::observation::{self, ObservationInput};
use crate::reference::{PreparedReference, key_positions, right_hand_obs_slot};
use crate::rsi::StartSampler;
use crate::tracking::{self, TaskReward, TrackingErrors, tracking_reward};

/// Per-episode bookkeeping the trainer reports.
#[derive(Clone, Copy, Debug, Default)]
pub struct EpisodeStats {
    /// Control steps.
    pub steps: usize,
    /// Ended by a fall (or blow-up).
    pub fell: bool,
    /// Ended early by drifting from the reference (root or a key body beyond
    /// `max_deviation_m`) or a joint leaving its range (`max_joint_overshoot`): a failure
    /// like a fall, before the robot is on the ground.
    pub deviated: bool,
    /// Sum of the task reward.
    pub task_return: f64,
}

/// What the hooks need besides the reference and the settings: per-env start frames and
/// the fixed tables.
struct TaskState {
    reward: TaskReward,
    start: Vec<AtomicUsize>,
    starts: StartSampler,
    motor_slots: Vec<usize>,
    hand_slot: usize,
    assist_scale: f64,
}

struct Hooks<'a> {
    reference: &'a PreparedReference,
    start: &'a [AtomicUsize],
    starts: &'a StartSampler,
    cfg: &'a ImitationConfig,
    reward: &'a TaskReward,
    motor_slots: &'a [usize],
    hand_slot: usize,
    model: &'a robot_model::RobotModel,
    assist_scale: f64,
    frame0_share: f64,
}

impl<'a> Hooks<'a> {
    fn new(
        reference: &'a PreparedReference,
        cfg: &'a ImitationConfig,
        task: &'a TaskState,
        model: &'a robot_model::RobotModel,
    ) -> Self {
        Self {
            reference,
            start: &task.start,
            starts: &task.starts,
            cfg,
            reward: &task.reward,
            motor_slots: &task.motor_slots,
            hand_slot: task.hand_slot,
            model,
            assist_scale: task.assist_scale,
            frame0_share: if cfg.rsi { cfg.frame0_share } else { 1.0 },
        }
    }

    fn frame(&self, env: usize, steps: usize) -> usize {
        self.reference
            .clamp(self.start[env].load(Ordering::Relaxed) + steps)
    }

    fn task_reward(&self, env: usize, state: &KinematicState, steps: usize) -> f64 {
        let f = self.frame(env, steps);
        match self.reward {
            TaskReward::HandAndJoints {
                joint_sigma2,
                hand_sigma2,
            } => {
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
                0.5 * (-dq2 / joint_sigma2).exp() + 0.5 * (-dp2 / hand_sigma2).exp()
            }
            TaskReward::Tracking(w) => tracking_reward(w, &self.errors(f, state)),
        }
    }

    /// Whether env `env`'s episode has reached the clip's end (with the hold) at `steps`.
    fn at_clip_end(&self, env: usize, steps: usize) -> bool {
        let start = self.start[env].load(Ordering::Relaxed);
        self.cfg.end_at_clip && start + steps >= clip_end(self.reference, self.cfg)
    }

    fn errors(&self, f: usize, state: &KinematicState) -> TrackingErrors {
        let key = key_positions(self.model, state);
        tracking::errors(self.reference, f, state, self.motor_slots, &key)
    }
}

impl EnvHooks for Hooks<'_> {
    fn truncate(&self, env: usize, _state: &KinematicState, steps: usize) -> bool {
        self.at_clip_end(env, steps) && self.cfg.bootstrap_hold_end()
    }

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

    fn terminate(&self, env: usize, state: &KinematicState, steps: usize) -> bool {
        if self.at_clip_end(env, steps) && !self.cfg.bootstrap_hold_end() {
            return true;
        }
        if let Some(max) = self.cfg.max_joint_overshoot
            && self.model.largest_overshoot(&state.q).1 > max
        {
            return true;
        }
        match self.cfg.max_deviation_m {
            Some(max) => {
                let e = self.errors(self.frame(env, steps), state);
                e.root_position > max || e.key_max > max
            }
            None => false,
        }
    }

    fn prepare_step(&self, env: usize, sim: &mut DigitEnv) -> std::result::Result<(), SimError> {
        let next = self.frame(env, sim.episode_steps() + 1);
        if self.cfg.feedforward_velocity {
            sim.set_target_velocities(&self.reference.motor_qd[next])?;
        }
        if self.assist_scale > 0.0 {
            let (f, t) = self.cfg.assist.wrench(
                self.assist_scale,
                sim.state(),
                &self.reference.states[next],
            );
            sim.set_root_wrench(f, t);
        }
        Ok(())
    }

    fn reset_state(&self, env: usize, rng: &mut ChaCha8Rng) -> Option<KinematicState> {
        // The last frame is excluded so every start has a next frame for the residual base.
        let f = if self.cfg.rsi && rng.random::<f64>() >= self.frame0_share {
            self.starts.sample(rng)
        } else {
            0
        };
        self.start[env].store(f, Ordering::Relaxed);
        Some(self.reference.states[f].clone())
    }
}

/// The step (counted from frame 0) at which an episode ends with `end_at_clip`: the last
/// frame plus the hold.
fn clip_end(reference: &PreparedReference, cfg: &ImitationConfig) -> usize {
    let fps = reference.motion.fps;
    reference.len() - 1 + (cfg.hold_end_s.max(0.0) * fps).round() as usize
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
    task: TaskState,
    actions: ActionMap,
    targets: Vec<f64>,
    /// The last actions per env (policy units; zeros after a reset), `n × act_dim`.
    prev_actions: Vec<f32>,
    /// The actions of the last step (for the terminal observations), `n × act_dim`.
    step_actions: Vec<f32>,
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
    /// `n` environments on `threads` threads imitating `reference`. The reference must be
    /// sampled at the control rate (one frame per policy step).
    pub fn new(
        shared: Arc<SimShared>,
        reference: PreparedReference,
        cfg: ImitationConfig,
        n: usize,
        seed: u64,
        threads: usize,
    ) -> Result<Self> {
        let control_hz = 1.0 / (shared.config.dt * shared.config.control_decimation as f64);
        if (reference.motion.fps - control_hz).abs() > 1e-6 * control_hz {
            return Err(TrainError::Config(format!(
                "the reference motion has {} frames/s but the policy acts at {control_hz} Hz: \
                 retarget it at {control_hz} frames/s",
                reference.motion.fps
            )));
        }
        if reference.len() < 2 {
            return Err(TrainError::Config(
                "the reference motion needs at least 2 frames".into(),
            ));
        }
        let mut batch = BatchEnv::new(shared.clone(), n, seed, threads)?;
        let task = TaskState {
            reward: cfg.task_reward(),
            start: (0..n).map(|_| AtomicUsize::new(0)).collect(),
            starts: StartSampler::new(reference.len() - 1, cfg.rsi_failure_share),
            motor_slots: shared.motors.state_index.clone(),
            hand_slot: right_hand_obs_slot(&shared.model)?,
            assist_scale: cfg.assist.start_scale(),
        };
        batch.reset_all(&Hooks::new(&reference, &cfg, &task, &shared.model))?;
        let prev_obs = batch.last().observations.clone();
        let a_dim = batch.action_dim();
        Ok(Self {
            batch,
            actions: ActionMap::new(&shared, &cfg),
            shared,
            reference,
            cfg,
            task,
            targets: Vec::new(),
            prev_actions: vec![0.0; n * a_dim],
            step_actions: vec![0.0; n * a_dim],
            current: vec![EpisodeStats::default(); n],
            finished: Vec::new(),
            prev_obs,
            terminal_frames: vec![0; n],
        })
    }

    /// Scale of the assistive wrench in the coming steps (0: none).
    pub fn assist_scale(&self) -> f64 {
        self.task.assist_scale
    }

    /// Sets the assistive wrench's scale for the coming steps.
    pub fn set_assist_scale(&mut self, scale: f64) {
        self.task.assist_scale = scale.max(0.0);
    }

    /// Sets every environment's domain randomisation (a curriculum's current strength).
    pub fn set_randomization(&mut self, dr: &digit_sim::DomainRandomization) {
        self.batch.set_randomization(dr);
    }

    /// The domain randomisation in force (the first environment's; all share it).
    pub fn batch_randomization(&self) -> digit_sim::DomainRandomization {
        self.batch
            .envs()
            .next()
            .map(|e| e.randomization().clone())
            .unwrap_or_default()
    }

    /// Environments.
    pub fn len(&self) -> usize {
        self.task.start.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.task.start.is_empty()
    }

    /// Motor count.
    pub fn action_dim(&self) -> usize {
        self.shared.action_dim()
    }

    /// Length of the raw (robot) observation, the discriminator's state.
    pub fn state_dim(&self) -> usize {
        self.shared.observation_dim()
    }

    /// Length of the policy observation ([`crate::observation`]).
    pub fn policy_obs_dim(&self) -> usize {
        self.cfg
            .observation
            .dim(self.state_dim(), self.action_dim())
    }

    /// Observation slot of the right hand's x coordinate.
    pub fn hand_slot(&self) -> usize {
        self.task.hand_slot
    }

    /// Reference frame each env is at now.
    pub fn frames(&self) -> Vec<usize> {
        self.batch
            .envs()
            .zip(&self.task.start)
            .map(|(e, s)| {
                self.reference
                    .clamp(s.load(Ordering::Relaxed) + e.episode_steps())
            })
            .collect()
    }

    #[allow(clippy::too_many_arguments)]
    fn push_obs(
        &self,
        e: usize,
        robot: &[f64],
        state: &KinematicState,
        frame: usize,
        previous: &[f32],
        out: &mut Vec<f64>,
    ) {
        let a = self.action_dim();
        let input = ObservationInput {
            robot,
            state,
            frame,
            previous_action: &previous[e * a..(e + 1) * a],
            anchor: &nalgebra::Isometry3::identity(),
        };
        observation::push(&self.cfg.observation, &self.reference, &input, out);
    }

    /// Policy observations (raw, un-normalised), `n × policy_obs_dim`.
    pub fn policy_obs(&self, out: &mut Vec<f64>) {
        let d = self.state_dim();
        let obs = &self.batch.last().observations;
        out.clear();
        for (e, (env, f)) in self.batch.envs().zip(self.frames()).enumerate() {
            let robot = &obs[e * d..(e + 1) * d];
            self.push_obs(e, robot, env.state(), f, &self.prev_actions, out);
        }
    }

    /// Policy observation of the terminal states of the last step (before resets).
    pub fn terminal_policy_obs(&self, out: &mut Vec<f64>) {
        let d = self.state_dim();
        let step = self.batch.last();
        out.clear();
        for (e, &f) in self.terminal_frames.iter().enumerate() {
            let robot = &step.terminal_observations[e * d..(e + 1) * d];
            self.push_obs(e, robot, &step.states[e], f, &self.step_actions, out);
        }
    }

    fn start_of(&self, e: usize) -> usize {
        self.task.start[e].load(Ordering::Relaxed)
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
        let hooks = Hooks::new(&self.reference, &self.cfg, &self.task, &self.shared.model);
        let r = self.batch.step(&targets, &hooks).map(|_| ());
        self.targets = targets;
        r?;
        self.prev_actions.copy_from_slice(actions);
        self.step_actions.copy_from_slice(actions);
        let a_dim = self.action_dim();
        let step = self.batch.last();
        self.terminal_frames.resize(self.len(), 0);
        for e in 0..self.len() {
            let c = &mut self.current[e];
            c.steps += 1;
            c.task_return += step.rewards[e];
            self.terminal_frames[e] = self.reference.clamp(starts[e] + c.steps);
            if step.done[e] {
                c.fell = step.fell[e] || step.blew_up[e];
                let clip_end = starts[e] + c.steps >= clip_end(&self.reference, &self.cfg);
                c.deviated = !c.fell && !step.truncated[e] && !clip_end;
                self.task.starts.record(starts[e], c.fell || c.deviated);
                self.finished.push(*c);
                *c = EpisodeStats::default();
                self.prev_actions[e * a_dim..(e + 1) * a_dim].fill(0.0);
            }
        }
        Ok(self.batch.last())
    }

    /// The recent failure rate of episodes started at each reference frame (what adaptive
    /// RSI draws by).
    pub fn start_failure_rates(&self) -> Vec<f64> {
        self.task.starts.failure_rates()
    }

    /// Episodes finished since the last call.
    pub fn take_finished(&mut self) -> Vec<EpisodeStats> {
        std::mem::take(&mut self.finished)
    }
}
