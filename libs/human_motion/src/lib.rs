//! Human motion for the project: the 22-joint SMPL skeleton that HumanML3D uses, its
//! 263-number feature representation, importers (HumanML3D, BVH, .npy), foot contact
//! detection, a procedural motion corpus with captions, and semantic checks of motion.
//!
//! Conventions: metres, seconds, radians; the project's frame is ROS REP 103 (z up,
//! x forward, y left). HumanML3D's y-up data crosses into it only through
//! [`coords::humanml3d_to_rep103`].

pub mod bvh;
pub mod checks;
pub mod contact;
pub mod coords;
pub mod corpus;
pub mod dataset;
pub mod error;
pub mod features;
pub mod humanml3d;
pub mod import;
pub mod imported;
pub mod message;
pub mod motion;
pub mod npy;
pub mod skeleton;

pub use error::{Error, Result};
pub use features::{FEATURE_DIM, FeatureStats, Features};
pub use import::{ImportOptions, ImportReport, Imported, MotionFormat, import_motion};
pub use motion::Motion;
pub use skeleton::{FPS, NUM_JOINTS, Skeleton};
