//! A trained policy ready to act: the actor network, the observation normaliser, the
//! reference motion it imitates and the action → motor-target map — everything a
//! controller needs outside training (`wia run`, the policy_runner node, evaluation).
//!
//! The same [`ActionMap`] turns actions into targets in training ([`crate::env`]) and
//! here, so a policy drives the robot exactly as it was trained to.

use std::path::{Path, PathBuf};

use burn::module::Module;
use burn::tensor::Device;
use digit_sim::SimShared;

use crate::checkpoint;
use crate::env::{ActionMode, ImitationConfig};
use crate::error::{Result, TrainError};
use crate::networks::{ActorCritic, tensor2, to_vec};
use crate::normalizer::Normalizer;
use crate::reference::PreparedReference;

/// Actions (policy units) → 20 motor position targets, as configured for training.
#[derive(Clone, Debug)]
pub struct ActionMap {
    mode: ActionMode,
    leg_scale: f64,
    arm_scale: f64,
    clip: f64,
    leg: Vec<bool>,
    centre: Vec<f64>,
    half: Vec<f64>,
}

impl ActionMap {
    /// The map for the robot in `shared` with the settings of `cfg`.
    pub fn new(shared: &SimShared, cfg: &ImitationConfig) -> Self {
        let names = &shared.mechanism.motor_names;
        let leg = names
            .iter()
            .map(|m| !(m.contains("shoulder") || m.contains("elbow")))
            .collect();
        let stand = shared.motor_positions(&shared.standing);
        let n = shared.motors.limits.len();
        let (mut centre, mut half) = (vec![0.0; n], vec![0.0; n]);
        for (m, &(lo, hi)) in shared.motors.limits.iter().enumerate() {
            if lo.is_finite() && hi.is_finite() {
                centre[m] = 0.5 * (lo + hi);
                half[m] = 0.5 * (hi - lo);
            } else {
                centre[m] = stand[m];
                half[m] = 1.0;
            }
        }
        Self {
            mode: cfg.action_mode,
            leg_scale: cfg.leg_scale,
            arm_scale: cfg.arm_scale,
            clip: cfg.action_clip,
            leg,
            centre,
            half,
        }
    }

    /// Motors.
    pub fn len(&self) -> usize {
        self.leg.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.leg.is_empty()
    }

    /// Appends the targets of one robot's `actions` to `out`; `next_reference` is the
    /// reference motor pose of the next frame (the residual mode's base).
    pub fn targets(&self, actions: &[f32], next_reference: &[f64], out: &mut Vec<f64>) {
        for (m, &a) in actions.iter().enumerate().take(self.len()) {
            let a = a as f64;
            out.push(match self.mode {
                ActionMode::Residual => {
                    let s = if self.leg[m] {
                        self.leg_scale
                    } else {
                        self.arm_scale
                    };
                    next_reference[m] + s * a.clamp(-self.clip, self.clip)
                }
                ActionMode::Absolute => self.centre[m] + self.half[m] * a.clamp(-1.0, 1.0),
            });
        }
    }
}

/// A trained policy on the inference backend (no autodiff), deterministic (the mean action).
pub struct Policy {
    /// The checkpoint directory it was loaded from.
    pub checkpoint: PathBuf,
    /// Skill name from the manifest.
    pub name: String,
    /// Prompt from the manifest, if any.
    pub prompt: Option<String>,
    /// The reference motion (phase and residual base).
    pub reference: PreparedReference,
    actor: ActorCritic,
    obs_norm: Normalizer,
    actions: ActionMap,
    device: Device,
    obs_dim: usize,
    raw: Vec<f64>,
    norm: Vec<f32>,
}

impl Policy {
    /// Loads a checkpoint, run or skill directory; `reference` overrides the reference
    /// motion (default: the manifest's path if it exists, else the copy in the checkpoint).
    pub fn load(ckpt: &Path, reference: Option<&Path>, shared: &SimShared) -> Result<Self> {
        let l = checkpoint::load(ckpt)?;
        let ref_path = match reference {
            Some(p) => p.to_path_buf(),
            None => {
                let p = PathBuf::from(&l.manifest.reference);
                if p.is_file() {
                    p
                } else {
                    l.dir.join("reference.ref.json")
                }
            }
        };
        let reference =
            PreparedReference::load(&ref_path, &shared.model, &shared.motors.state_index)?;
        let cfg = &l.manifest.config;
        let obs_dim = robot_model::observation_dim(&shared.model) + 1;
        let act_dim = shared.motors.len();
        if l.state.obs_norm.dim() != obs_dim {
            return Err(TrainError::Checkpoint {
                path: l.dir.display().to_string(),
                why: format!(
                    "observation normaliser has {} slots, this robot's policy observation {}",
                    l.state.obs_norm.dim(),
                    obs_dim
                ),
            });
        }
        // Built on the autodiff device (the networks mark their parameters as leaves), then
        // moved to the plain backend for inference.
        let train_device = Device::flex().autodiff();
        let device = train_device.clone().inner();
        let rec = burn::store::ModuleRecord::load(l.dir.join(checkpoint::POLICY)).map_err(|e| {
            TrainError::Checkpoint {
                path: l.dir.display().to_string(),
                why: format!("{}: {e}", checkpoint::POLICY),
            }
        })?;
        let actor = ActorCritic::new(
            obs_dim,
            act_dim,
            &cfg.ppo.hidden,
            cfg.ppo.init_std,
            &train_device,
        )
        .try_load_record(rec)
        .map_err(|e| TrainError::Checkpoint {
            path: l.dir.display().to_string(),
            why: format!("{}: {e}", checkpoint::POLICY),
        })?
        .valid();
        Ok(Self {
            checkpoint: l.dir.clone(),
            name: l.manifest.name.clone(),
            prompt: l.manifest.prompt.clone(),
            reference,
            actor,
            obs_norm: l.state.obs_norm.clone(),
            actions: ActionMap::new(shared, &cfg.imitation),
            device,
            obs_dim,
            raw: Vec::new(),
            norm: Vec::new(),
        })
    }

    /// Frames of the reference motion.
    pub fn frames(&self) -> usize {
        self.reference.len()
    }

    /// The reference motor pose at `frame` (clamped to the motion).
    pub fn reference_targets(&self, frame: usize) -> &[f64] {
        &self.reference.motor_q[self.reference.clamp(frame)]
    }

    /// Motor targets for the robot observation `observation` (THE observation,
    /// [`robot_model::observe`]) at reference frame `frame` (clamped to the motion).
    pub fn act(&mut self, observation: &[f64], frame: usize) -> Vec<f64> {
        let f = self.reference.clamp(frame);
        let last = (self.reference.len().max(2) - 1) as f64;
        self.raw.clear();
        self.raw.extend_from_slice(observation);
        self.raw.push(f as f64 / last);
        debug_assert_eq!(self.raw.len(), self.obs_dim);
        self.obs_norm.normalize(&self.raw, &mut self.norm);
        let mean = to_vec(
            self.actor
                .mean(tensor2(&self.norm, 1, self.obs_dim, &self.device)),
        );
        let next = &self.reference.motor_q[self.reference.clamp(f + 1)];
        let mut out = Vec::with_capacity(self.actions.len());
        self.actions.targets(&mean, next, &mut out);
        out
    }
}
