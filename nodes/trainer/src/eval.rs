//! Evaluation of a trained policy: deterministic actions, episodes from the first reference
//! frame, falls, episode length, style reward and right-hand tracking error.

use std::path::Path;

use burn::module::Module;
use burn::tensor::Device;
use serde::{Deserialize, Serialize};

use crate::amp::Amp;
use crate::checkpoint;
use crate::env::ImitationEnv;
use crate::error::Result;
use crate::networks::{tensor2, to_vec};
use crate::ppo::Ppo;
use crate::reference::PreparedReference;
use crate::runner::sim_config;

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
}

/// Runs `episodes` deterministic episodes of at most `seconds` from the checkpoint at `ckpt`
/// (a checkpoint, run or skill directory) on its own reference motion (`reference`
/// overrides the stored path, which may be relative to the directory the run started in).
pub fn evaluate(
    ckpt: &Path,
    reference: Option<&Path>,
    episodes: usize,
    seconds: f64,
    threads: usize,
    seed: u64,
) -> Result<EvalResult> {
    let l = checkpoint::load(ckpt)?;
    let cfg = l.manifest.config.clone();
    let shared = digit_sim::SimShared::new(robot_model::RobotModel::digit(), sim_config(seconds))?;
    let ref_path = match reference {
        Some(p) => p.to_path_buf(),
        None => {
            let p = Path::new(&l.manifest.reference).to_path_buf();
            if p.is_file() {
                p
            } else {
                l.dir.join("reference.ref.json")
            }
        }
    };
    let prepared = PreparedReference::load(&ref_path, &shared.model, &shared.motors.state_index)?;
    let mut icfg = cfg.imitation.clone();
    icfg.rsi = false;
    let device = Device::flex().autodiff();
    let mut env = ImitationEnv::new(shared.clone(), prepared, icfg, episodes, seed, threads)?;
    let (od, ad, sd) = (env.policy_obs_dim(), env.action_dim(), env.state_dim());
    let mut ppo = Ppo::new(od, ad, cfg.ppo.clone(), &device);
    let mut amp = Amp::new(sd, cfg.amp.clone(), &device);
    checkpoint::load_networks(&l.dir, &mut ppo, &mut amp, false)?;
    amp.norm = l.state.disc_norm.clone();
    let norm_obs = l.state.obs_norm.clone();
    let infer = ppo.model.valid();
    let dev = device.inner();
    let max_steps = shared.config.termination.max_episode_steps;
    let hand = env.hand_slot();
    let mut alive = vec![true; episodes];
    let mut len = vec![0usize; episodes];
    let mut fell = vec![false; episodes];
    let (mut style_sum, mut track_sum, mut count) = (0.0, 0.0, 0usize);
    let (mut raw, mut norm) = (Vec::new(), Vec::new());
    for _ in 0..max_steps {
        if !alive.iter().any(|&a| a) {
            break;
        }
        env.policy_obs(&mut raw);
        norm_obs.normalize(&raw, &mut norm);
        let mu = to_vec(infer.mean(tensor2(&norm, episodes, od, &dev)));
        env.step(&mu)?;
        let step = env.batch.last().clone();
        let (style, _) = amp.style_rewards(&env.prev_obs, &step.terminal_observations);
        for e in 0..episodes {
            if !alive[e] {
                continue;
            }
            len[e] += 1;
            let f = env.terminal_frames[e];
            let sim = &step.terminal_observations[e * sd + hand..e * sd + hand + 3];
            let rf = &env.reference.observations[f][hand..hand + 3];
            track_sum += sim
                .iter()
                .zip(rf)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
                .sqrt();
            style_sum += style[e] as f64;
            count += 1;
            if step.done[e] {
                alive[e] = false;
                fell[e] = step.fell[e] || step.blew_up[e];
            }
        }
    }
    let ctrl_dt = shared.config.dt * shared.config.control_decimation as f64;
    Ok(EvalResult {
        fall_rate: fell.iter().filter(|&&f| f).count() as f64 / episodes as f64,
        mean_episode_len_s: len.iter().sum::<usize>() as f64 * ctrl_dt / episodes as f64,
        style_reward: style_sum / count.max(1) as f64,
        tracking_error_m: track_sum / count.max(1) as f64,
        episodes,
        seconds,
    })
}
