//! `trainer`: motion-imitation training for Digit — PPO with Adversarial Motion Priors in
//! burn (flex CPU backend), over `digit_sim`'s vectorised environments.
//!
//! Layout (as rsl_rl / MimicKit): [`env`] (imitation environment: reference-state
//! initialisation, early termination, actions → PD targets), [`networks`] (actor-critic,
//! discriminator), [`storage`] (rollouts, GAE), [`ppo`], [`amp`] (discriminator objective,
//! gradient penalty, style reward), [`normalizer`], [`checkpoint`], [`runner`] (the loop),
//! [`log`] (CSV, reward-curve PNG, progress bar), [`eval`], [`animation`] (a GIF of a
//! rollout: the simulated Digit and its reference), [`policy`] (a trained policy
//! for inference) (the skill library on disk is the `skill_catalogue` crate), [`reference`] (prepared reference motions and the raise-hand generator).

pub mod action;
pub mod amp;
pub mod animation;
pub mod assist;
pub mod checkpoint;
pub mod config;
pub mod env;
pub mod error;
pub mod eval;
pub mod log;
pub mod metrics;
pub mod networks;
#[cfg(feature = "node")]
pub mod node;
pub mod normalizer;
pub mod observation;
pub mod policy;
pub mod ppo;
pub mod reference;
pub mod rsi;
pub mod runner;
pub mod storage;
pub mod tracking;

pub use config::TrainConfig;
pub use error::{Result, TrainError};
pub use runner::Trainer;
