//! digit_sim: a rapier simulation of the Digit humanoid for training, policy tests and the
//! simulated Digit driver.
//!
//! The physical model is chosen by measurement (see the crate README): maximal coordinates —
//! every link a rigid body, joints as impulse joints; the closed loops coupled in joint
//! coordinates (each achilles rod, a parallelogram, as a rotation lock; the toe cranks and
//! rods as a linkage solved in [`linkage`]), PD through implicit force-based joint motors
//! clamped to the URDF effort limits, extra inertia on each joint's child in place of
//! armature, colliders on the feet only and a half-space ground; 2 solver substeps.
//!
//! - [`env::SimShared`] prepares a [`robot_model::RobotModel`] and a [`config::SimConfig`].
//! - [`env::DigitEnv`]: one robot — reset to any `KinematicState`, control steps, readback,
//!   `robot_model`'s observation, falls and blow-ups.
//! - [`batch::BatchEnv`]: N robots stepped in parallel with rayon, for the trainer.
//! - [`scenarios`]: stand tests and benchmarks behind `wia sim`.

pub mod batch;
pub mod config;
pub mod control;
pub mod driver;
pub mod env;
pub mod error;
pub mod frames;
pub mod linkage;
pub mod mechanism;
pub mod model;
#[cfg(feature = "node")]
pub mod node;
pub mod randomization;
pub mod scenarios;
pub mod state;

pub use batch::{BatchEnv, BatchStep, EnvHooks, NoHooks};
pub use config::{
    Articulation, Gains, PdConfig, RodModel, SimConfig, SolverConfig, SpringModel,
    TerminationConfig,
};
pub use env::{DigitEnv, EnvCounters, SimShared, StepOutcome};
pub use error::SimError;
pub use randomization::DomainRandomization;
