//! Text to human motion for the project, after T2M-GPT (Zhang et al., CVPR 2023) as
//! "Words into Action" uses it: a sentence encoder (all-MiniLM-L6-v2 in burn), a motion
//! VQ-VAE over HumanML3D's 263 features, and a text-conditioned GPT over its codes;
//! training, evaluation and the shipped model in `models/t2m/`.
//!
//! Generation: prompt → [`text::TextEncoder`] (384 numbers) → [`gpt::Gpt::sample`]
//! (code indices) → [`vqvae::VqVae::decode`] (normalised features) →
//! [`human_motion::FeatureStats::denormalize`] → [`human_motion::Features::to_motion`]
//! (22 joints, z up, facing +x at the start, 20 fps). [`model::T2m`] does all of it.

pub mod config;
pub mod data;
pub mod error;
pub mod eval;
pub mod gpt;
pub mod model;
#[cfg(feature = "node")]
pub mod node;
pub mod plot;
pub mod text;
pub mod train;
pub mod util;
pub mod vqvae;

pub use config::{GptConfig, T2mConfig, VqConfig};
pub use error::{Error, Result};
/// The human motion library this crate builds on (re-exported for callers).
pub use human_motion;
pub use model::{GenerateOptions, Generated, T2m, default_model_dir};
pub use text::TextEncoder;
