//! Evaluation of a trained policy: deterministic actions, episodes from the first reference
//! frame or random phases, optionally with domain randomisation and on the fine simulation;
//! falls, episode length, root and key-body tracking, distance travelled against the
//! reference, style reward and right-hand tracking error.

use std::path::Path;

use burn::module::Module;
use burn::tensor::Device;
use digit_sim::DomainRandomization;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::amp::Amp;
use crate::animation::{AnimationReport, SkillAnimation};
use crate::checkpoint;
use crate::config::sim_config;
use crate::env::ImitationEnv;
use crate::error::Result;
use crate::networks::{tensor2, to_vec};
use crate::ppo::Ppo;
use crate::reference::PreparedReference;
use crate::tracking;

/// Which simulation an evaluation runs on.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EvalPhysics {
    /// The simulation the run trained on (its manifest's).
    #[default]
    Trained,
    /// The fine simulation the simulated driver uses (2 ms steps): the transfer check.
    Fine,
}

/// How to evaluate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct EvalOptions {
    /// Episodes (run in parallel).
    pub episodes: usize,
    /// Episode length limit (s).
    pub seconds: f64,
    /// Simulation threads.
    pub threads: usize,
    /// Seed of the evaluation environments.
    pub seed: u64,
    /// Start episodes at random reference frames (reference-state initialisation) instead of
    /// frame 0.
    pub random_phases: bool,
    /// Domain randomisation during the episodes (`DomainRandomization::paper()`: observation
    /// and action noise 0.02, gravity 0.4).
    pub randomization: DomainRandomization,
    /// Simulation.
    pub physics: EvalPhysics,
    /// Write an animated GIF of the first episode here ([`crate::animation`]); not part of
    /// the settings stored with a result.
    #[serde(skip)]
    pub gif: Option<std::path::PathBuf>,
}

impl Default for EvalOptions {
    fn default() -> Self {
        Self {
            episodes: 10,
            seconds: 10.0,
            threads: 2,
            seed: 12345,
            random_phases: false,
            randomization: DomainRandomization::off(),
            physics: EvalPhysics::Trained,
            gif: None,
        }
    }
}

/// What `wia eval --json` prints.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct EvalResult {
    /// Fraction of episodes that ended in a fall (or blow-up) before the time limit.
    pub fall_rate: f64,
    /// Mean episode length (s).
    pub mean_episode_len_s: f64,
    /// Mean style reward max(0, 1 − 0.25(D − 1)²) per step.
    pub style_reward: f64,
    /// Mean distance (m) between the simulated and the reference right hand, relative to the
    /// pelvis in the heading frame, over all steps.
    pub tracking_error_m: f64,
    /// Episodes run.
    pub episodes: usize,
    /// Episode limit (s).
    pub seconds: f64,
    /// Mean distance (m) between the simulated and the reference root (world frame), over
    /// all steps.
    #[serde(default)]
    pub root_error_m: f64,
    /// Mean over the key bodies (hands, feet) and steps of their distance (m) from the
    /// reference, relative to the root.
    #[serde(default)]
    pub key_body_error_m: f64,
    /// Horizontal distance the root travelled over the episodes divided by the reference's
    /// over the same frames (1: all of it; episodes where the reference moves under 5 cm are
    /// left out; `None` when none moves).
    #[serde(default)]
    pub distance_ratio: Option<f64>,
    /// Mean task (tracking) reward per step.
    #[serde(default)]
    pub task_reward: f64,
    /// Over the steps where the reference stands on one foot: the mean height (m) of the
    /// robot's other foot above its height in the reference's first frame (`None` when the
    /// reference never stands on one foot).
    #[serde(default)]
    pub swing_foot_clearance_m: Option<f64>,
    /// Over the same steps: the fraction with the robot's swing foot more than
    /// [`LIFTED_M`] above that height (1: the foot stays off the ground through every
    /// single-support phase, as a kick's must).
    #[serde(default)]
    pub swing_foot_lifted_frac: Option<f64>,
    /// Over the steps where the reference has both feet off the ground (a hop's or a jump's
    /// flight): the fraction with both of the robot's feet more than [`LIFTED_M`] above
    /// their standing height (1: it leaves the ground whenever the reference does; `None`
    /// when the reference never leaves the ground).
    #[serde(default)]
    pub flight_frac: Option<f64>,
    /// The settings evaluated with.
    #[serde(default)]
    pub options: Option<EvalOptions>,
    /// Each episode: where it started, the gravity it ran under and how it ended.
    #[serde(default)]
    pub episode_results: Vec<EpisodeResult>,
    /// Falls by the tilt of the episode's gravity from the vertical ([`TILT_BINS_DEG`]): the
    /// randomised gravity is a ground slope the robot must balance on.
    #[serde(default)]
    pub falls_by_tilt: Vec<TiltBin>,
    /// Episodes in which a joint went farther than [`robot_model::JOINT_RANGE_TOLERANCE`]
    /// beyond its URDF limits: states `policy_runner` refuses to act on, so on the robot
    /// those episodes stop being controlled (they are counted here, not as falls).
    #[serde(default)]
    pub range_exits: usize,
    /// The animation of the first episode, when one was asked for.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub animation: Option<AnimationReport>,
}

/// One evaluation episode.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct EpisodeResult {
    /// Reference frame it started at.
    pub start_frame: usize,
    /// Gravity (m/s², world frame) of its physics, randomised or not.
    pub gravity: [f64; 3],
    /// Its length (s).
    pub length_s: f64,
    /// Whether it ended in a fall (or blow-up).
    pub fell: bool,
    /// The farthest any joint went beyond its URDF limits (rad or m; 0: always in range).
    #[serde(default)]
    pub max_joint_overshoot: f64,
    /// The joint that went farthest beyond its limits (`None` when none left them).
    #[serde(default)]
    pub overshoot_joint: Option<String>,
}

impl EpisodeResult {
    /// Whether a joint went farther than [`robot_model::JOINT_RANGE_TOLERANCE`] past its
    /// limits: a state `policy_runner` refuses.
    pub fn left_runner_range(&self) -> bool {
        self.max_joint_overshoot > robot_model::JOINT_RANGE_TOLERANCE
    }

    /// Angle (degrees) between its gravity and the world's vertical.
    pub fn tilt_deg(&self) -> f64 {
        let [x, y, z] = self.gravity;
        x.hypot(y).atan2(-z).to_degrees()
    }
}

/// Lower edges (degrees) of the gravity-tilt bins of [`EvalResult::falls_by_tilt`]; the
/// paper's σ 0.4 m/s² per axis tilts gravity by 2.3° at 1σ.
pub const TILT_BINS_DEG: [f64; 5] = [0.0, 1.5, 3.0, 4.5, 6.0];

/// Episodes and falls of the episodes whose gravity tilt is in `[min_deg, max_deg)`.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct TiltBin {
    /// Lower edge (degrees).
    pub min_deg: f64,
    /// Upper edge (degrees; `None` for the last bin, which is open).
    pub max_deg: Option<f64>,
    /// Episodes in the bin.
    pub episodes: usize,
    /// Of them, the ones that fell.
    pub falls: usize,
}

/// The episodes counted into [`TILT_BINS_DEG`]'s bins.
pub fn falls_by_tilt(episodes: &[EpisodeResult]) -> Vec<TiltBin> {
    let mut bins: Vec<TiltBin> = TILT_BINS_DEG
        .iter()
        .enumerate()
        .map(|(i, &min_deg)| TiltBin {
            min_deg,
            max_deg: TILT_BINS_DEG.get(i + 1).copied(),
            episodes: 0,
            falls: 0,
        })
        .collect();
    for e in episodes {
        let t = e.tilt_deg();
        if let Some(b) = bins.iter_mut().rev().find(|b| t >= b.min_deg) {
            b.episodes += 1;
            b.falls += usize::from(e.fell);
        }
    }
    bins
}

/// The episodes that left the runner's range ([`EpisodeResult::left_runner_range`]).
pub fn range_exits(episodes: &[EpisodeResult]) -> usize {
    episodes.iter().filter(|e| e.left_runner_range()).count()
}

/// Stores an evaluation in the manifest of the checkpoint `ckpt` resolves to (its `eval`
/// field), replacing the file atomically; what `wia eval --save` and the trainer node do.
pub fn save_in_manifest(ckpt: &Path, result: &EvalResult) -> Result<()> {
    let dir = checkpoint::resolve(ckpt)?;
    let path = dir.join(checkpoint::MANIFEST);
    let text = std::fs::read_to_string(&path).map_err(crate::error::io_err(&path))?;
    let bad = |why: String| crate::TrainError::Checkpoint {
        path: path.display().to_string(),
        why,
    };
    let mut m: serde_json::Value = serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
    m["eval"] = serde_json::to_value(result).map_err(|e| bad(e.to_string()))?;
    let bytes = serde_json::to_string_pretty(&m).map_err(|e| bad(e.to_string()))?;
    checkpoint::write_atomic(&path, bytes.as_bytes())
}

/// Height (m) above its standing height at which a foot counts as lifted.
pub const LIFTED_M: f64 = 0.02;

/// The swing foot's clearance over the reference's single-support phases, and the robot's
/// flight over the reference's.
#[derive(Clone, Debug)]
struct SwingFoot {
    /// Key-body slots of the left and right foot.
    slots: [usize; 2],
    /// Their heights (world z) in the reference's first frame.
    ground: [f64; 2],
    sum: f64,
    lifted: usize,
    count: usize,
    /// Reference flight steps, and those with both of the robot's feet lifted.
    flight: usize,
    flying: usize,
}

impl SwingFoot {
    fn new(model: &robot_model::RobotModel, reference: &PreparedReference) -> Option<Self> {
        let slot = |name: &str| {
            let link = model.link_index(name).ok()?;
            model.end_effectors().iter().position(|&l| l == link)
        };
        let slots = [slot("left_foot")?, slot("right_foot")?];
        let root_z = reference.states[0].root_pose.translation.z;
        let ground = slots.map(|k| root_z + reference.key_positions[0][k].z);
        Some(Self {
            slots,
            ground,
            sum: 0.0,
            lifted: 0,
            count: 0,
            flight: 0,
            flying: 0,
        })
    }

    /// Adds a step whose reference frame has foot `contacts`, with the robot's key bodies
    /// `key` (relative to its root at height `root_z`).
    fn add(&mut self, contacts: [bool; 2], root_z: f64, key: &[Vector3<f64>]) {
        let height = |foot: usize| root_z + key[self.slots[foot]].z - self.ground[foot];
        let swing = match contacts {
            [true, false] => 1,
            [false, true] => 0,
            [false, false] => {
                self.flight += 1;
                self.flying += usize::from(height(0) > LIFTED_M && height(1) > LIFTED_M);
                return;
            }
            [true, true] => return,
        };
        let h = height(swing);
        self.sum += h;
        self.lifted += usize::from(h > LIFTED_M);
        self.count += 1;
    }

    fn clearance(&self) -> Option<f64> {
        (self.count > 0).then(|| self.sum / self.count as f64)
    }

    fn lifted_frac(&self) -> Option<f64> {
        (self.count > 0).then(|| self.lifted as f64 / self.count as f64)
    }

    fn flight_frac(&self) -> Option<f64> {
        (self.flight > 0).then(|| self.flying as f64 / self.flight as f64)
    }
}

/// Per-episode accumulators of an evaluation.
#[derive(Clone, Debug, Default)]
struct EpisodeTrack {
    alive: bool,
    steps: usize,
    fell: bool,
    start_frame: usize,
    gravity: [f64; 3],
    /// The largest joint overshoot so far and its joint.
    overshoot: (usize, f64),
    start: Option<(Vector3<f64>, Vector3<f64>)>,
    end: Option<(Vector3<f64>, Vector3<f64>)>,
}

/// Per-step sums over all episodes of an evaluation.
#[derive(Clone, Debug, Default)]
struct StepSums {
    style: f64,
    hand: f64,
    root: f64,
    key: f64,
    task: f64,
    count: usize,
}

/// The trained networks an evaluation acts with: the actor's mean (no exploration), the
/// discriminator for the style reward and the observation normaliser.
struct EvalPolicy {
    actor: crate::networks::ActorCritic,
    amp: Amp,
    obs_norm: crate::normalizer::Normalizer,
    device: Device,
}

impl EvalPolicy {
    /// The networks of a loaded checkpoint for an environment of its dimensions.
    fn load(l: &checkpoint::Loaded, env: &ImitationEnv) -> Result<Self> {
        let cfg = &l.manifest.config;
        let device = Device::flex().autodiff();
        let (od, ad, sd) = (env.policy_obs_dim(), env.action_dim(), env.state_dim());
        let mut ppo = Ppo::new(od, ad, cfg.ppo.clone(), &device);
        let mut amp = Amp::new(sd, cfg.amp.clone(), &device);
        checkpoint::load_networks(&l.dir, &mut ppo, &mut amp, false)?;
        amp.norm = l.state.disc_norm.clone();
        Ok(Self {
            actor: ppo.model.valid(),
            amp,
            obs_norm: l.state.obs_norm.clone(),
            device: device.inner(),
        })
    }

    /// One deterministic step of every episode.
    fn step(&self, env: &mut ImitationEnv, raw: &mut Vec<f64>, norm: &mut Vec<f32>) -> Result<()> {
        env.policy_obs(raw);
        self.obs_norm.normalize(raw, norm);
        let (n, od) = (env.batch.len(), env.policy_obs_dim());
        let mu = to_vec(self.actor.mean(tensor2(norm, n, od, &self.device)));
        env.step(&mu)?;
        Ok(())
    }
}

/// Runs deterministic episodes of the checkpoint at `ckpt` (a checkpoint, run or skill
/// directory) on its own reference motion (`reference` overrides the stored path, which may
/// be relative to the directory the run started in), as `opts` says. No assist, no
/// early termination on deviation: an episode ends by a fall, the clip's end or the limit.
pub fn evaluate_with(
    ckpt: &Path,
    reference: Option<&Path>,
    opts: &EvalOptions,
) -> Result<EvalResult> {
    let l = checkpoint::load(ckpt)?;
    let shared = eval_simulation(&l.manifest.config, opts)?;
    let ref_path = l.reference_path(reference);
    let prepared = PreparedReference::load(&ref_path, &shared.model, &shared.motors.state_index)?;
    let task = eval_task(&l.manifest.config.imitation, opts);
    let mut env = ImitationEnv::new(
        shared.clone(),
        prepared,
        task,
        opts.episodes,
        opts.seed,
        opts.threads,
    )?;
    let policy = EvalPolicy::load(&l, &env)?;
    let ctrl_dt = shared.config.dt * shared.config.control_decimation as f64;
    let mut animation = animation_for(&l.manifest.name, opts);
    let mut eps = start_tracks(&env);
    if let (Some(a), Some((sim_env, f))) =
        (&mut animation, env.batch.envs().zip(env.frames()).next())
    {
        a.offer(0.0, sim_env.state(), Some(&env.reference.states[f]));
    }
    let mut sums = StepSums::default();
    let mut swing = SwingFoot::new(&shared.model, &env.reference);
    let (mut raw, mut norm) = (Vec::new(), Vec::new());
    for _ in 0..shared.config.termination.max_episode_steps {
        if !eps.iter().any(|e| e.alive) {
            break;
        }
        policy.step(&mut env, &mut raw, &mut norm)?;
        let step = env.batch.last().clone();
        let (style, _) = policy
            .amp
            .style_rewards(&env.prev_obs, &step.terminal_observations);
        for (e, ep) in eps.iter_mut().enumerate().filter(|(_, ep)| ep.alive) {
            ep.steps += 1;
            let f = env.terminal_frames[e];
            let state = &step.states[e];
            if let Some(a) = animation.as_mut().filter(|_| e == 0) {
                let t = ep.steps as f64 * ctrl_dt;
                a.offer(t, state, Some(&env.reference.states[f]));
            }
            let key = crate::reference::key_positions(&shared.model, state);
            if let Some(sw) = &mut swing {
                let contacts = env.reference.motion.frames[f].foot_contacts;
                sw.add(contacts, state.root_pose.translation.z, &key);
            }
            sums.add(&env, &step, e, &key);
            sums.style += style[e] as f64;
            let over = shared.model.largest_overshoot(&state.q);
            if over.1 > ep.overshoot.1 {
                ep.overshoot = over;
            }
            if step.done[e] {
                ep.alive = false;
                ep.fell = step.fell[e] || step.blew_up[e];
                let reference = env.reference.states[f].root_pose.translation.vector;
                ep.end = Some((state.root_pose.translation.vector, reference));
            }
        }
    }
    let animation = match (&animation, &opts.gif) {
        (Some(a), Some(path)) => Some(a.write(&shared.model, path)?),
        _ => None,
    };
    Ok(summarize(
        &eps,
        &sums,
        swing.as_ref(),
        &env,
        ctrl_dt,
        opts,
        animation,
    ))
}

/// The result of an evaluation from its episodes and step sums.
fn summarize(
    eps: &[EpisodeTrack],
    sums: &StepSums,
    swing: Option<&SwingFoot>,
    env: &ImitationEnv,
    ctrl_dt: f64,
    opts: &EvalOptions,
    animation: Option<AnimationReport>,
) -> EvalResult {
    let episodes = opts.episodes;
    let n = sums.count.max(1) as f64;
    let episode_results: Vec<EpisodeResult> = eps
        .iter()
        .map(|e| EpisodeResult {
            start_frame: e.start_frame,
            gravity: e.gravity,
            length_s: e.steps as f64 * ctrl_dt,
            fell: e.fell,
            max_joint_overshoot: e.overshoot.1,
            overshoot_joint: (e.overshoot.1 > 0.0)
                .then(|| env.shared.model.joint(e.overshoot.0).name.clone()),
        })
        .collect();
    EvalResult {
        fall_rate: eps.iter().filter(|e| e.fell).count() as f64 / episodes as f64,
        mean_episode_len_s: eps.iter().map(|e| e.steps).sum::<usize>() as f64 * ctrl_dt
            / episodes as f64,
        style_reward: sums.style / n,
        tracking_error_m: sums.hand / n,
        episodes,
        seconds: opts.seconds,
        root_error_m: sums.root / n,
        key_body_error_m: sums.key / n,
        distance_ratio: distance_ratio(eps, env),
        task_reward: sums.task / n,
        swing_foot_clearance_m: swing.and_then(SwingFoot::clearance),
        swing_foot_lifted_frac: swing.and_then(SwingFoot::lifted_frac),
        flight_frac: swing.and_then(SwingFoot::flight_frac),
        options: Some(opts.clone()),
        falls_by_tilt: falls_by_tilt(&episode_results),
        range_exits: range_exits(&episode_results),
        episode_results,
        animation,
    }
}

impl StepSums {
    /// Adds episode `e`'s tracking after `step` (its key bodies `key`); the style reward is
    /// added by the caller, which has the discriminator.
    fn add(
        &mut self,
        env: &ImitationEnv,
        step: &digit_sim::BatchStep,
        e: usize,
        key: &[Vector3<f64>],
    ) {
        let (sd, hand) = (env.state_dim(), env.hand_slot());
        let f = env.terminal_frames[e];
        let sim = &step.terminal_observations[e * sd + hand..e * sd + hand + 3];
        let rf = &env.reference.observations[f][hand..hand + 3];
        self.hand += sim
            .iter()
            .zip(rf)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
            .sqrt();
        let motors = &env.shared.motors.state_index;
        let te = tracking::errors(&env.reference, f, &step.states[e], motors, key);
        self.root += te.root_position;
        self.key += te.key_mean;
        self.task += step.rewards[e];
        self.count += 1;
    }
}

/// The simulation an evaluation runs on: the trained or the fine one, with `opts`'
/// randomisation.
fn eval_simulation(
    cfg: &crate::config::TrainConfig,
    opts: &EvalOptions,
) -> Result<std::sync::Arc<digit_sim::SimShared>> {
    let mut sim = match opts.physics {
        EvalPhysics::Trained => cfg.sim_config(opts.seconds),
        EvalPhysics::Fine => sim_config(opts.seconds),
    };
    sim.randomization = opts.randomization.clone();
    Ok(digit_sim::SimShared::new(
        robot_model::RobotModel::digit(),
        sim,
    )?)
}

/// The trained task without its training aids: no assist, no termination on deviation or
/// on a joint leaving its range (counted instead), starts at frame 0 or (`random_phases`)
/// anywhere, uniformly (not by the training's failure rates).
fn eval_task(
    trained: &crate::config::ImitationConfig,
    opts: &EvalOptions,
) -> crate::config::ImitationConfig {
    let mut task = trained.clone();
    task.rsi = opts.random_phases;
    task.frame0_share = 0.0;
    task.rsi_failure_share = 0.0;
    task.max_deviation_m = None;
    task.max_joint_overshoot = None;
    task.assist = crate::assist::AssistConfig::off();
    task
}

/// The animation of the first episode when `opts` asks for a GIF.
fn animation_for(name: &str, opts: &EvalOptions) -> Option<SkillAnimation> {
    opts.gif.as_ref()?;
    let sim = match opts.physics {
        EvalPhysics::Fine => ", fine simulation",
        EvalPhysics::Trained => "",
    };
    let n = opts.episodes;
    Some(SkillAnimation::new(format!(
        "{name}: evaluation, episode 1 of {n}{sim}"
    )))
}

/// Every episode alive, with where its root and its reference's start.
fn start_tracks(env: &ImitationEnv) -> Vec<EpisodeTrack> {
    env.batch
        .envs()
        .zip(env.frames())
        .map(|(sim_env, f)| EpisodeTrack {
            alive: true,
            start_frame: f,
            gravity: sim_env.episode_physics().gravity,
            start: Some((
                sim_env.state().root_pose.translation.vector,
                env.reference.states[f].root_pose.translation.vector,
            )),
            ..Default::default()
        })
        .collect()
}

/// Robot over reference horizontal travel, summed over the episodes whose reference moves
/// at least 5 cm; episodes still running at the limit are measured where they are.
/// The robot's travel is measured along the reference's direction.
fn distance_ratio(eps: &[EpisodeTrack], env: &ImitationEnv) -> Option<f64> {
    let planar = |v: Vector3<f64>| Vector3::new(v.x, v.y, 0.0);
    let (mut robot, mut reference) = (0.0, 0.0);
    for (e, ep) in eps.iter().enumerate() {
        let Some((p0, r0)) = ep.start else { continue };
        let (p1, r1) = ep.end.unwrap_or_else(|| {
            let f = env.terminal_frames[e];
            (
                env.batch.last().states[e].root_pose.translation.vector,
                env.reference.states[f].root_pose.translation.vector,
            )
        });
        let dr = planar(r1 - r0);
        if dr.norm() >= 0.05 {
            robot += planar(p1 - p0).dot(&dr) / dr.norm();
            reference += dr.norm();
        }
    }
    (reference > 0.0).then(|| robot / reference)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn episode(tilt_deg: f64, fell: bool) -> EpisodeResult {
        let t = tilt_deg.to_radians();
        EpisodeResult {
            start_frame: 0,
            gravity: [0.0, 9.81 * t.sin(), -9.81 * t.cos()],
            length_s: 1.0,
            fell,
            max_joint_overshoot: 0.0,
            overshoot_joint: None,
        }
    }

    #[test]
    fn evaluation_starts_are_uniform_and_without_training_aids() {
        let trained = crate::config::ImitationConfig {
            rsi_failure_share: 0.5,
            frame0_share: 0.2,
            ..Default::default()
        };
        let opts = EvalOptions {
            random_phases: true,
            ..Default::default()
        };
        let task = eval_task(&trained, &opts);
        assert!(task.rsi && task.frame0_share == 0.0 && task.rsi_failure_share == 0.0);
        assert!(task.max_deviation_m.is_none() && task.max_joint_overshoot.is_none());
        assert!(!task.assist.enabled);
    }

    #[test]
    fn range_exits_count_the_episodes_beyond_the_runners_tolerance() {
        let mut eps = [episode(0.0, false), episode(0.0, false), episode(0.0, true)];
        eps[0].max_joint_overshoot = robot_model::JOINT_RANGE_TOLERANCE + 0.03;
        eps[1].max_joint_overshoot = robot_model::JOINT_RANGE_TOLERANCE - 0.03;
        assert_eq!(range_exits(&eps), 1);
    }

    #[test]
    fn falls_are_counted_by_the_tilt_of_the_episode_gravity() {
        let eps = [
            episode(0.0, false),
            episode(1.4, true),
            episode(3.0, true),
            episode(4.4, false),
            episode(7.6, true),
            episode(20.0, true),
        ];
        assert!((eps[4].tilt_deg() - 7.6).abs() < 1e-9);
        let bins = falls_by_tilt(&eps);
        let counts: Vec<(usize, usize)> = bins.iter().map(|b| (b.episodes, b.falls)).collect();
        assert_eq!(counts, [(2, 1), (0, 0), (2, 1), (0, 0), (2, 2)]);
        assert_eq!(bins[4].max_deg, None);
        assert_eq!(bins[1].max_deg, Some(3.0));
    }
}
