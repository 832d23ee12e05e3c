//! The training loop: rollouts on the imitation environment, style rewards from the
//! discriminator, GAE, PPO and discriminator updates, logs and periodic checkpoints.

use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use burn::module::Module;
use burn::tensor::Device;
use digit_sim::SimShared;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use robot_model::RobotModel;

use crate::amp::Amp;
use crate::checkpoint::{self, Manifest, RngState, TrainState};
use crate::config::{TrainConfig, inherit_policy_interface, randomization_strength};
use crate::env::{EpisodeStats, ImitationEnv};
use crate::error::{Result, TrainError};
use crate::metrics::IterationMetrics;
use crate::networks::{ActorCritic, tensor2, to_vec};
use crate::normalizer::Normalizer;
use crate::ppo::Ppo;
use crate::reference::PreparedReference;
use crate::storage::RolloutStorage;

/// How [`Trainer::train_with`] ended.
#[derive(Clone, Debug, PartialEq)]
pub struct TrainOutcome {
    /// The final checkpoint's directory.
    pub checkpoint: PathBuf,
    /// True when the hook stopped training before the step budget was reached.
    pub stopped: bool,
}

/// Standard normal draw as `f32` (`digit_sim`'s sampler).
pub fn normal(rng: &mut ChaCha8Rng) -> f32 {
    digit_sim::randomization::normal(rng) as f32
}

/// A training run.
pub struct Trainer {
    /// Settings.
    pub cfg: TrainConfig,
    /// Environments.
    pub env: ImitationEnv,
    /// Learner.
    pub ppo: Ppo,
    /// Discriminator.
    pub amp: Amp,
    /// Policy observation normaliser.
    pub obs_norm: Normalizer,
    /// Learner generator (sampling, minibatches).
    pub rng: ChaCha8Rng,
    /// Run directory.
    pub run_dir: PathBuf,
    /// Manifest (history, counters).
    pub manifest: Manifest,
    storage: RolloutStorage,
    /// The next rollout, collected beside the last update ([`TrainConfig::pipeline`]).
    pending: Option<Rollout>,
    /// Generator of the pipelined collector's action noise.
    collect_rng: ChaCha8Rng,
    /// The reference's observations (the discriminator's real transitions).
    reference_obs: Vec<Vec<f64>>,
    last_checkpoint: Instant,
    /// Where the last checkpoint went.
    pub last_checkpoint_dir: Option<PathBuf>,
}

impl Trainer {
    /// Starts or resumes a run. An existing `run_dir` with checkpoints resumes (its config
    /// wins, except `total_steps`); otherwise `init` warm-starts from a checkpoint (weights,
    /// normalisers and learning rate, fresh optimisers), or training starts from scratch.
    pub fn new(
        mut cfg: TrainConfig,
        reference: PreparedReference,
        reference_path: &str,
        run_dir: &Path,
        init: Option<&Path>,
        name: &str,
    ) -> Result<Self> {
        retain_freed_memory();
        let resume = checkpoint::resolve(run_dir).ok();
        let loaded = match &resume {
            Some(dir) => Some(checkpoint::load(dir)?),
            None => None,
        };
        if let Some(l) = &loaded {
            cfg = resumed_config(cfg.total_steps, l, run_dir, &reference)?;
        }
        let parent = match (&loaded, init) {
            (None, Some(init)) => Some(checkpoint::load(init)?),
            _ => None,
        };
        if let Some(p) = &parent {
            inherit_policy_interface(&mut cfg, &p.manifest.config);
        }
        let device = Device::flex().autodiff();
        device.seed(cfg.seed);
        let model = RobotModel::digit();
        let shared = SimShared::new(model, cfg.sim_config(cfg.imitation.episode_s))?;
        let env_seed = loaded
            .as_ref()
            .map(|l| l.state.env_seed)
            .unwrap_or(cfg.seed);
        let mut env = ImitationEnv::new(
            shared.clone(),
            reference.clone(),
            cfg.imitation.clone(),
            cfg.envs,
            env_seed,
            cfg.threads,
        )?;
        let (od, ad, sd) = (env.policy_obs_dim(), env.action_dim(), env.state_dim());
        let mut ppo = Ppo::new(od, ad, cfg.ppo.clone(), &device);
        let mut amp = Amp::new(sd, cfg.amp.clone(), &device);
        let mut obs_norm = Normalizer::new(od);
        let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed ^ 0xA11CE);
        let mut manifest = fresh_manifest(name, &reference, reference_path, &shared, &cfg);
        if let Some(l) = loaded {
            let learner = (&mut ppo, &mut amp, &mut obs_norm);
            manifest = resume_from(l, &cfg, learner, &mut rng, &mut env)?;
        } else if let Some(l) = parent {
            warm_start(&l, &cfg, (&mut ppo, &mut amp, &mut obs_norm), &mut env)?;
            manifest.parent = Some(l.dir.display().to_string());
        }
        std::fs::create_dir_all(run_dir).map_err(crate::error::io_err(run_dir))?;
        let storage = RolloutStorage::new(cfg.envs, od, ad);
        let collect_rng = ChaCha8Rng::seed_from_u64(cfg.seed ^ 0xC011EC7 ^ manifest.iterations);
        let reference_obs = env.reference.observations.clone();
        Ok(Self {
            pending: None,
            collect_rng,
            reference_obs,
            cfg,
            env,
            ppo,
            amp,
            obs_norm,
            rng,
            run_dir: run_dir.to_path_buf(),
            manifest,
            storage,
            last_checkpoint: Instant::now(),
            last_checkpoint_dir: None,
        })
    }

    /// Environment steps so far.
    pub fn steps(&self) -> u64 {
        self.manifest.steps
    }

    /// The training state to checkpoint.
    pub fn state(&self) -> TrainState {
        TrainState {
            obs_norm: self.obs_norm.clone(),
            disc_norm: self.amp.norm.clone(),
            rng: RngState::capture(&self.rng),
            lr: self.ppo.lr,
            env_seed: self
                .cfg
                .seed
                .wrapping_add(self.manifest.iterations.wrapping_mul(7919)),
            assist_scale: Some(self.env.assist_scale()),
        }
    }

    /// Writes a checkpoint, the CSV-independent curve PNG, and returns its directory.
    pub fn checkpoint(&mut self) -> Result<PathBuf> {
        let dir = checkpoint::save(
            &self.run_dir,
            &self.manifest,
            &self.state(),
            &self.ppo,
            &self.amp,
            2,
        )?;
        crate::log::plot(
            &self.run_dir.join("reward_curve.png"),
            &self.manifest.name,
            &self.manifest.history,
            self.cfg.imitation.episode_s,
        )?;
        self.last_checkpoint = Instant::now();
        self.last_checkpoint_dir = Some(dir.clone());
        Ok(dir)
    }

    /// One iteration: rollout, rewards, PPO update, discriminator update. With
    /// [`TrainConfig::pipeline`] the next rollout is collected on another thread with the
    /// current policy while the learner updates on this one (PPO's stored behaviour
    /// log-probabilities absorb the one-iteration lag), so both cores stay busy.
    pub fn iterate(&mut self) -> Result<IterationMetrics> {
        let t0 = Instant::now();
        let Trainer {
            cfg,
            env,
            ppo,
            amp,
            obs_norm,
            rng,
            manifest,
            storage,
            pending,
            collect_rng,
            run_dir,
            reference_obs,
            ..
        } = self;
        let mut learner = Learner {
            cfg,
            ppo,
            amp,
            rng,
            manifest,
            storage,
            reference_obs,
        };
        let strength = randomization_strength(cfg, learner.manifest.steps);
        env.set_randomization(&cfg.sim.randomization.scaled(strength));
        let infer = learner.ppo.model.valid();
        let (mut metrics, fail_frac) = if cfg.pipeline {
            let rollout = match pending.take() {
                Some(r) => r,
                None => collect(env, &infer, obs_norm, collect_rng, cfg.rollout)?,
            };
            let (next, learned) = std::thread::scope(|s| {
                let h = s.spawn(|| collect(env, &infer, obs_norm, collect_rng, cfg.rollout));
                let learned = learner.learn(rollout, &infer);
                (h.join(), learned)
            });
            let next =
                next.map_err(|_| TrainError::Diverged("the collector thread panicked".into()))??;
            *pending = Some(next);
            learned?
        } else {
            // Sequentially the learner's generator also draws the action noise (as runs
            // always have, so a resumed sequential run continues its stream).
            let rollout = collect(env, &infer, obs_norm, learner.rng, cfg.rollout)?;
            learner.learn(rollout, &infer)?
        };
        // From the scale in force now: pipelined, the next rollout has already started with
        // it, and each iteration's failures move it once.
        let next = cfg
            .imitation
            .assist
            .next_scale(env.assist_scale(), fail_frac);
        env.set_assist_scale(next);
        // Wall time after the collector has joined: the iteration's real cost.
        metrics.randomization_strength = strength;
        let wall = t0.elapsed().as_secs_f64();
        learner.manifest.wall_s += wall;
        metrics.wall_s = learner.manifest.wall_s;
        metrics.steps_per_s = (cfg.envs * cfg.rollout) as f64 / wall;
        crate::log::append_csv(&run_dir.join("progress.csv"), &metrics)?;
        learner.manifest.history.push(metrics.clone());
        Ok(metrics)
    }

    /// Trains until the step budget; checkpoints periodically and at the end.
    pub fn train(&mut self, quiet: bool) -> Result<PathBuf> {
        Ok(self
            .train_with(quiet, &mut |_| ControlFlow::Continue(()))?
            .checkpoint)
    }

    /// [`Trainer::train`] with a hook called after every iteration: it sees the iteration's
    /// metrics, and [`ControlFlow::Break`] stops training at that iteration boundary. Either
    /// way a final checkpoint is written, so a stopped run resumes later from the same run
    /// directory (`Trainer::new` on it) where it stopped.
    pub fn train_with(
        &mut self,
        quiet: bool,
        hook: &mut dyn FnMut(&IterationMetrics) -> ControlFlow<()>,
    ) -> Result<TrainOutcome> {
        let pb = crate::log::progress_bar(self.cfg.total_steps, self.manifest.steps, quiet);
        let mut stopped = false;
        while self.manifest.steps < self.cfg.total_steps {
            let m = self.iterate()?;
            pb.set_position(m.steps);
            pb.set_message(format!(
                "len {:.1}s fall {:.2} fail {:.2} task {:.3} assist {:.2} | {:.0} steps/s (collect {:.0})",
                m.mean_episode_len_s,
                m.fall_frac,
                m.fail_frac,
                m.task_reward,
                m.assist_scale,
                m.steps_per_s,
                m.collect_steps_per_s
            ));
            if hook(&m).is_break() {
                stopped = self.manifest.steps < self.cfg.total_steps;
                break;
            }
            if self.last_checkpoint.elapsed().as_secs_f64() >= self.cfg.checkpoint_every_s {
                self.checkpoint()?;
            }
        }
        pb.finish();
        Ok(TrainOutcome {
            checkpoint: self.checkpoint()?,
            stopped,
        })
    }
}

/// Tells glibc's allocator to keep freed blocks of up to 32 MB in the process (once per
/// process). By default it maps every block above 128 kB anew and unmaps it when freed, and
/// the learner frees tensors of 0.1–4 MB at every operation: the page faults, and the TLB
/// shootdowns each unmap sends to the collector's core, cost the pipelined run 13–15 % of its
/// throughput (4,407–4,485 against 5,057–5,195 steps/s, trainer README).
pub fn retain_freed_memory() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        #[cfg(all(target_os = "linux", target_env = "gnu"))]
        // SAFETY: mallopt only changes allocator parameters; it is called before the threads
        // that allocate heavily start, and glibc serialises it against allocation anyway.
        unsafe {
            libc::mallopt(libc::M_MMAP_THRESHOLD, 32 << 20);
            libc::mallopt(libc::M_TRIM_THRESHOLD, 128 << 20);
        }
    });
}

/// One rollout as collected, before the discriminator's rewards and the advantages.
pub struct Rollout {
    obs: Vec<f32>,
    actions: Vec<f32>,
    log_probs: Vec<f32>,
    means: Vec<f32>,
    dones: Vec<bool>,
    pol_s: Vec<f64>,
    pol_next: Vec<f64>,
    task: Vec<f32>,
    trunc_rows: Vec<usize>,
    trunc_obs: Vec<f32>,
    last_obs: Vec<f32>,
    finished: Vec<EpisodeStats>,
    collect_s: f64,
    assist_scale: f64,
}

/// Collects `t_len` steps of every environment with the (stochastic) policy `infer`.
fn collect(
    env: &mut ImitationEnv,
    infer: &ActorCritic,
    obs_norm: &mut Normalizer,
    rng: &mut ChaCha8Rng,
    t_len: usize,
) -> Result<Rollout> {
    let t0 = Instant::now();
    let n = env.len();
    let (od, ad, sd) = (env.policy_obs_dim(), env.action_dim(), env.state_dim());
    let dev = infer.log_std.val().device();
    let std = infer.std();
    let log_std: Vec<f32> = std.iter().map(|s| s.ln()).collect();
    let lp_const: f32 =
        log_std.iter().sum::<f32>() + 0.5 * ad as f32 * (2.0 * std::f32::consts::PI).ln();
    let cap = n * t_len;
    let mut r = Rollout {
        obs: Vec::with_capacity(cap * od),
        actions: Vec::with_capacity(cap * ad),
        log_probs: Vec::with_capacity(cap),
        means: Vec::with_capacity(cap * ad),
        dones: Vec::with_capacity(cap),
        pol_s: Vec::with_capacity(cap * sd),
        pol_next: Vec::with_capacity(cap * sd),
        task: Vec::with_capacity(cap),
        trunc_rows: Vec::new(),
        trunc_obs: Vec::new(),
        last_obs: Vec::new(),
        finished: Vec::new(),
        collect_s: 0.0,
        assist_scale: env.assist_scale(),
    };
    let mut raw = Vec::new();
    let mut norm = Vec::new();
    let mut actions = vec![0.0f32; n * ad];
    for t in 0..t_len {
        env.policy_obs(&mut raw);
        obs_norm.update(&raw);
        obs_norm.normalize(&raw, &mut norm);
        let mu = to_vec(infer.mean(tensor2(&norm, n, od, &dev)));
        for i in 0..n * ad {
            actions[i] = mu[i] + std[i % ad] * normal(rng);
        }
        for e in 0..n {
            let mut q = 0.0;
            for k in 0..ad {
                let z = (actions[e * ad + k] - mu[e * ad + k]) / std[k];
                q += z * z;
            }
            r.log_probs.push(-0.5 * q - lp_const);
        }
        r.obs.extend_from_slice(&norm);
        r.actions.extend_from_slice(&actions);
        r.means.extend_from_slice(&mu);
        env.step(&actions)?;
        let step = env.batch.last();
        r.pol_s.extend_from_slice(&env.prev_obs);
        r.pol_next.extend_from_slice(&step.terminal_observations);
        r.task.extend(step.rewards.iter().map(|&x| x as f32));
        r.dones.extend_from_slice(&step.done);
        if step.truncated.iter().any(|&x| x) {
            let truncated = step.truncated.clone();
            let mut tobs = Vec::new();
            env.terminal_policy_obs(&mut tobs);
            let mut tn = Vec::new();
            obs_norm.normalize(&tobs, &mut tn);
            for (e, _) in truncated.iter().enumerate().filter(|(_, x)| **x) {
                r.trunc_rows.push(t * n + e);
                r.trunc_obs.extend_from_slice(&tn[e * od..(e + 1) * od]);
            }
        }
    }
    env.policy_obs(&mut raw);
    obs_norm.normalize(&raw, &mut r.last_obs);
    r.finished = env.take_finished();
    r.collect_s = t0.elapsed().as_secs_f64();
    Ok(r)
}

/// The learner's side of a run: what a PPO and discriminator update touch.
struct Learner<'a> {
    cfg: &'a TrainConfig,
    ppo: &'a mut Ppo,
    amp: &'a mut Amp,
    rng: &'a mut ChaCha8Rng,
    manifest: &'a mut Manifest,
    storage: &'a mut RolloutStorage,
    reference_obs: &'a [Vec<f64>],
}

impl Learner<'_> {
    /// Rewards, advantages, the PPO and discriminator updates on `r`; returns the iteration's
    /// metrics (wall-time fields are the caller's) and the rollout's failure fraction (None:
    /// no episode ended). `infer` is the policy before this update (values of its states).
    fn learn(
        &mut self,
        r: Rollout,
        infer: &ActorCritic,
    ) -> Result<(IterationMetrics, Option<f64>)> {
        let cfg = self.cfg;
        let n = cfg.envs;
        let t_len = r.dones.len() / n.max(1);
        let od = r.obs.len() / r.dones.len().max(1);
        let dev = infer.log_std.val().device();
        let td = Instant::now();
        let rewards = self.rewards(&r, infer, od, &dev);
        let style_s = td.elapsed().as_secs_f64();
        let st = &mut *self.storage;
        st.clear();
        st.obs = r.obs;
        st.actions = r.actions;
        st.log_probs = r.log_probs;
        st.means = r.means;
        st.dones = r.dones;
        let last_values = to_vec(infer.value(tensor2(&r.last_obs, n, od, &dev)));
        st.values = to_vec(infer.value(tensor2(&st.obs, n * t_len, od, &dev)));
        st.rewards = rewards.total;
        st.compute_returns(&last_values, cfg.ppo.gamma, cfg.ppo.lambda);
        let tl = Instant::now();
        let ps = self.ppo.update(st, self.rng);
        let learn_s = tl.elapsed().as_secs_f64();
        let ta = Instant::now();
        let amp_stats = if cfg.imitation.style_weight > 0.0 {
            self.amp
                .update(&r.pol_s, &r.pol_next, self.reference_obs, self.rng)
        } else {
            Default::default()
        };
        let disc_s = ta.elapsed().as_secs_f64() + style_s;
        if !ps.value_loss.is_finite() || !ps.surrogate.is_finite() {
            return Err(TrainError::Diverged(format!("PPO losses {ps:?}")));
        }
        let episodes =
            EpisodeSummary::of(&r.finished, cfg.sim.dt * cfg.sim.control_decimation as f64);
        let samples = (n * t_len) as f64;
        self.manifest.steps += (n * t_len) as u64;
        self.manifest.iterations += 1;
        let m = IterationMetrics {
            iteration: self.manifest.iterations,
            steps: self.manifest.steps,
            wall_s: self.manifest.wall_s,
            collect_steps_per_s: samples / r.collect_s,
            learn_samples_per_s: samples * cfg.ppo.epochs as f64 / learn_s,
            collect_s: r.collect_s,
            learn_s,
            disc_s,
            episodes: r.finished.len(),
            mean_episode_len_s: episodes.mean_len_s,
            fall_frac: episodes.fall_frac.unwrap_or(0.0),
            style_reward: mean(&rewards.style),
            task_reward: mean(&r.task),
            d_ref: amp_stats.d_ref as f64,
            d_pol: mean(&rewards.d_policy),
            disc_loss: amp_stats.loss as f64,
            grad_penalty: amp_stats.grad_penalty as f64,
            value_loss: ps.value_loss as f64,
            surrogate: ps.surrogate as f64,
            kl: ps.kl as f64,
            lr: ps.lr,
            action_std: ps.action_std as f64,
            steps_per_s: 0.0,
            assist_scale: r.assist_scale,
            fail_frac: episodes.fail_frac.unwrap_or(0.0),
            // Set by `Trainer::iterate`, which sets the randomisation.
            randomization_strength: 0.0,
        };
        Ok((m, episodes.fail_frac))
    }

    /// The rollout's rewards: style (discriminator) and task, weighted, with the value of
    /// the state a time-out cut off added (bootstrap).
    fn rewards(&self, r: &Rollout, infer: &ActorCritic, od: usize, dev: &Device) -> Rewards {
        let im = &self.cfg.imitation;
        let samples = r.dones.len();
        let (style, d_policy) = if im.style_weight > 0.0 {
            self.amp.style_rewards(&r.pol_s, &r.pol_next)
        } else {
            (vec![0.0; samples], vec![0.0; samples])
        };
        let (ws, wt) = (im.style_weight as f32, im.task_weight as f32);
        let mut total: Vec<f32> = style
            .iter()
            .zip(&r.task)
            .map(|(s, t)| ws * s + wt * t)
            .collect();
        if !r.trunc_rows.is_empty() {
            let tv = to_vec(infer.value(tensor2(&r.trunc_obs, r.trunc_rows.len(), od, dev)));
            for (k, &i) in r.trunc_rows.iter().enumerate() {
                total[i] += self.cfg.ppo.gamma * tv[k];
            }
        }
        Rewards {
            total,
            style,
            d_policy,
        }
    }
}

/// One rollout's rewards per sample.
struct Rewards {
    /// What PPO learns from.
    total: Vec<f32>,
    /// The style reward alone.
    style: Vec<f32>,
    /// The discriminator's output on the policy's transitions.
    d_policy: Vec<f32>,
}

/// The episodes that ended in one rollout, summarised (`None`: no episode ended).
struct EpisodeSummary {
    fall_frac: Option<f64>,
    /// Falls and early ends for drifting off the reference: what the curriculum reads.
    fail_frac: Option<f64>,
    mean_len_s: f64,
}

impl EpisodeSummary {
    fn of(finished: &[EpisodeStats], ctrl_dt: f64) -> Self {
        let n = finished.len() as f64;
        let share = |f: &dyn Fn(&EpisodeStats) -> bool| {
            (!finished.is_empty()).then(|| finished.iter().filter(|e| f(e)).count() as f64 / n)
        };
        Self {
            fall_frac: share(&|e| e.fell),
            fail_frac: share(&|e| e.fell || e.deviated),
            mean_len_s: if finished.is_empty() {
                0.0
            } else {
                finished.iter().map(|e| e.steps as f64).sum::<f64>() * ctrl_dt / n
            },
        }
    }
}

/// Mean of `f32` samples as `f64` (0 for none).
fn mean(v: &[f32]) -> f64 {
    v.iter().map(|&x| x as f64).sum::<f64>() / v.len().max(1) as f64
}

/// The manifest of a run that has not trained yet.
fn fresh_manifest(
    name: &str,
    reference: &PreparedReference,
    reference_path: &str,
    shared: &SimShared,
    cfg: &TrainConfig,
) -> Manifest {
    Manifest {
        name: name.to_owned(),
        prompt: reference.motion.prompt.clone(),
        robot: shared.model.name().to_owned(),
        // Absolute, so that the run can be evaluated and shipped from any directory.
        reference: std::path::absolute(reference_path)
            .map_or_else(|_| reference_path.to_owned(), |p| p.display().to_string()),
        reference_sha256: reference.sha256.clone(),
        steps: 0,
        iterations: 0,
        wall_s: 0.0,
        parent: None,
        history: Vec::new(),
        eval: None,
        config: cfg.clone(),
    }
}

/// The stored run's settings for a resume with a step budget of at least `budget`; refused
/// when the run trained on another reference.
fn resumed_config(
    budget: u64,
    l: &checkpoint::Loaded,
    run_dir: &Path,
    reference: &PreparedReference,
) -> Result<TrainConfig> {
    let mut cfg = l.manifest.config.clone();
    cfg.total_steps = budget.max(cfg.total_steps);
    if l.manifest.reference_sha256 != reference.sha256 {
        return Err(TrainError::Config(format!(
            "{} was trained on another reference motion (sha256 {}), not {}",
            run_dir.display(),
            l.manifest.reference_sha256,
            reference.sha256
        )));
    }
    Ok(cfg)
}

/// The learner's networks and observation normaliser, as a resume or warm start fills them.
type LearnerParts<'a> = (&'a mut Ppo, &'a mut Amp, &'a mut Normalizer);

/// Restores a stored run (networks, optimisers, normalisers, random state, assist) and
/// returns its manifest with this run's settings.
fn resume_from(
    l: checkpoint::Loaded,
    cfg: &TrainConfig,
    (ppo, amp, obs_norm): LearnerParts<'_>,
    rng: &mut ChaCha8Rng,
    env: &mut ImitationEnv,
) -> Result<Manifest> {
    checkpoint::load_networks(&l.dir, ppo, amp, true)?;
    restore_state(&l.state, ppo, amp, obs_norm, rng, &l.dir)?;
    if let Some(a) = l.state.assist_scale {
        env.set_assist_scale(a);
    }
    let mut manifest = l.manifest;
    manifest.config = cfg.clone();
    tracing::info!(dir = %l.dir.display(), steps = manifest.steps, "resuming");
    Ok(manifest)
}

/// Starts from a parent checkpoint's weights, normalisers and learning rate (fresh optimisers).
fn warm_start(
    l: &checkpoint::Loaded,
    cfg: &TrainConfig,
    (ppo, amp, obs_norm): LearnerParts<'_>,
    env: &mut ImitationEnv,
) -> Result<()> {
    let fresh_head = ppo.model.actor.layers.last().cloned();
    checkpoint::load_networks(&l.dir, ppo, amp, false)?;
    if cfg.warm_start_reset_actor_head
        && let (Some(head), Some(last)) = (fresh_head, ppo.model.actor.layers.last_mut())
    {
        *last = head;
        tracing::info!("warm start with a fresh actor output layer");
    }
    *obs_norm = l.state.obs_norm.clone();
    amp.norm = l.state.disc_norm.clone();
    check_dims(obs_norm, env.policy_obs_dim(), &l.dir)?;
    ppo.lr = warm_start_lr(&cfg.ppo, l.state.lr);
    // A parent that needed no help no longer needs it; one that still did passes on what it
    // had left.
    if let Some(a) = l.state.assist_scale {
        env.set_assist_scale(a.min(env.assist_scale()));
    }
    tracing::info!(parent = %l.dir.display(), lr = ppo.lr, "warm start (weights, normalisers and learning rate; fresh optimisers)");
    Ok(())
}

/// The learning rate a warm start begins at: an adaptive one continues from the parent's
/// last (within this run's bounds), since fresh Adam moments move every weight by about the
/// rate on each of the first steps; a fixed one is this run's. Measured: the trainer node's
/// left hand warm-started from a raise hand tuned at 5e-5 (`tests/pipeline.rs`, 1,024
/// samples per update) fell on the simulated Digit in 2 of 2 runs starting at 3e-4 and
/// stood in 2 of 2 starting at 1e-4.
pub fn warm_start_lr(cfg: &crate::ppo::PpoConfig, parent_lr: f64) -> f64 {
    match cfg.desired_kl {
        Some(_) if parent_lr.is_finite() && parent_lr > 0.0 => {
            parent_lr.clamp(cfg.min_lr, cfg.max_lr)
        }
        _ => cfg.lr,
    }
}

fn check_dims(norm: &Normalizer, od: usize, dir: &Path) -> Result<()> {
    if norm.dim() != od {
        return Err(TrainError::Checkpoint {
            path: dir.display().to_string(),
            why: format!(
                "observation normaliser has {} dims, the environment {od}",
                norm.dim()
            ),
        });
    }
    Ok(())
}

/// Restores normalisers, generator and learning rate from a checkpoint's state.
pub fn restore_state(
    st: &TrainState,
    ppo: &mut Ppo,
    amp: &mut Amp,
    obs_norm: &mut Normalizer,
    rng: &mut ChaCha8Rng,
    dir: &Path,
) -> Result<()> {
    check_dims(&st.obs_norm, obs_norm.dim(), dir)?;
    *obs_norm = st.obs_norm.clone();
    amp.norm = st.disc_norm.clone();
    ppo.lr = st.lr;
    *rng = st.rng.restore().ok_or_else(|| TrainError::Checkpoint {
        path: dir.display().to_string(),
        why: "bad generator state".into(),
    })?;
    Ok(())
}

/// The shared simulation a run trained on, for episodes of at most `episode_s`.
pub fn shared_for(cfg: &TrainConfig, episode_s: f64) -> Result<Arc<SimShared>> {
    Ok(SimShared::new(
        RobotModel::digit(),
        cfg.sim_config(episode_s),
    )?)
}

#[cfg(test)]
mod tests {
    use super::warm_start_lr;
    use crate::ppo::PpoConfig;

    #[test]
    fn a_warm_start_continues_at_the_parents_rate_within_this_runs_bounds() {
        let adaptive = PpoConfig::default();
        assert_eq!(warm_start_lr(&adaptive, 2e-4), 2e-4);
        assert_eq!(warm_start_lr(&adaptive, 5e-5), adaptive.min_lr);
        assert_eq!(warm_start_lr(&adaptive, 5e-3), adaptive.max_lr);
        assert_eq!(warm_start_lr(&adaptive, f64::NAN), adaptive.lr);
        let fixed = PpoConfig {
            desired_kl: None,
            lr: 5e-5,
            ..PpoConfig::default()
        };
        assert_eq!(warm_start_lr(&fixed, 4e-4), 5e-5);
    }
}
