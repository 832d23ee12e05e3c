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
use nalgebra::Isometry3;
use robot_model::KinematicState;

pub use crate::action::ActionMap;
use crate::checkpoint;
use crate::error::{Result, TrainError};
use crate::networks::{ActorCritic, tensor2, to_vec};
use crate::normalizer::Normalizer;
use crate::observation::{self, ObservationConfig, ObservationInput};
use crate::reference::PreparedReference;

/// One linear layer of the actor.
#[derive(Clone, Debug, PartialEq)]
pub struct ActorLayer {
    /// Input width.
    pub inputs: usize,
    /// Output width.
    pub outputs: usize,
    /// `[inputs, outputs]`, row-major.
    pub weight: Vec<f32>,
    /// `[outputs]`.
    pub bias: Vec<f32>,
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
    observation: ObservationConfig,
    model: robot_model::RobotModel,
    device: Device,
    obs_dim: usize,
    previous_action: Vec<f32>,
    anchor: Option<Isometry3<f64>>,
    feedforward: bool,
    raw: Vec<f64>,
    norm: Vec<f32>,
}

impl Policy {
    /// Loads a checkpoint, run or skill directory; `reference` overrides the reference
    /// motion (default: the manifest's path if it exists, else the copy in the checkpoint).
    pub fn load(ckpt: &Path, reference: Option<&Path>, shared: &SimShared) -> Result<Self> {
        let l = checkpoint::load(ckpt)?;
        let ref_path = l.reference_path(reference);
        let reference =
            PreparedReference::load(&ref_path, &shared.model, &shared.motors.state_index)?;
        let cfg = &l.manifest.config;
        let act_dim = shared.motors.len();
        let observation = cfg.imitation.observation.clone();
        let obs_dim = observation.dim(robot_model::observation_dim(&shared.model), act_dim);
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
            observation,
            model: shared.model.clone(),
            device,
            obs_dim,
            previous_action: vec![0.0; act_dim],
            anchor: None,
            feedforward: cfg.imitation.feedforward_velocity,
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

    /// Forgets the previous action and the reference's placement: the next [`Policy::act`]
    /// starts the skill afresh, with the reference placed where the robot then stands.
    pub fn restart(&mut self) {
        self.previous_action.fill(0.0);
        self.anchor = None;
    }

    /// Motor targets for the robot in `state` at reference frame `frame` (clamped to the
    /// motion). The first call after loading or [`Policy::restart`] places the reference on
    /// the robot (same heading and ground position as at `frame`).
    pub fn act(&mut self, state: &KinematicState, frame: usize) -> Vec<f64> {
        let f = self.reference.clamp(frame);
        let anchor = *self
            .anchor
            .get_or_insert_with(|| observation::anchor_at(&self.reference, f, state));
        let robot = robot_model::observe(&self.model, state);
        self.raw.clear();
        let input = ObservationInput {
            robot: &robot,
            state,
            frame: f,
            previous_action: &self.previous_action,
            anchor: &anchor,
        };
        observation::push(&self.observation, &self.reference, &input, &mut self.raw);
        debug_assert_eq!(self.raw.len(), self.obs_dim);
        self.obs_norm.normalize(&self.raw, &mut self.norm);
        let mean = to_vec(
            self.actor
                .mean(tensor2(&self.norm, 1, self.obs_dim, &self.device)),
        );
        let next = &self.reference.motor_q[self.reference.clamp(f + 1)];
        let mut out = Vec::with_capacity(self.actions.len());
        self.actions.targets(&mean, next, &mut out);
        let n = self.previous_action.len();
        self.previous_action.copy_from_slice(&mean[..n]);
        out
    }

    /// The raw (not yet normalised) observation of the last [`Policy::act`].
    pub fn last_observation(&self) -> &[f64] {
        &self.raw
    }

    /// The action (policy units, the actor's mean) of the last [`Policy::act`]; zeros
    /// before the first.
    pub fn last_action(&self) -> &[f32] {
        &self.previous_action
    }

    /// Where the reference was placed on the robot when the skill started (`None` before the
    /// first [`Policy::act`]).
    pub fn anchor(&self) -> Option<&Isometry3<f64>> {
        self.anchor.as_ref()
    }

    /// The observation normaliser.
    pub fn observation_normalizer(&self) -> &Normalizer {
        &self.obs_norm
    }

    /// What the policy observes beyond the robot observation.
    pub fn observation_config(&self) -> &ObservationConfig {
        &self.observation
    }

    /// The action → motor-target map.
    pub fn action_map(&self) -> &ActionMap {
        &self.actions
    }

    /// The actor's layers, input first: weight `[in, out]` row-major (`y = x·W + b`, ReLU
    /// between layers, the last linear) and bias `[out]`.
    pub fn actor_layers(&self) -> Vec<ActorLayer> {
        self.actor
            .actor
            .layers
            .iter()
            .map(|l| {
                let [inputs, outputs] = l.weight.val().dims();
                ActorLayer {
                    inputs,
                    outputs,
                    weight: to_vec(l.weight.val()),
                    bias: l
                        .bias
                        .as_ref()
                        .map_or_else(|| vec![0.0; outputs], |b| to_vec(b.val())),
                }
            })
            .collect()
    }

    /// The reference motor velocities at `frame` (clamped), the feed-forward the skill was
    /// trained with when [`Policy::feedforward_velocity`] is true.
    pub fn reference_velocities(&self, frame: usize) -> &[f64] {
        &self.reference.motor_qd[self.reference.clamp(frame)]
    }

    /// Whether the skill was trained with the reference's motor velocities as the motors'
    /// target velocities.
    pub fn feedforward_velocity(&self) -> bool {
        self.feedforward
    }
}
