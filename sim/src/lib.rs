//! # sim — the physics twin of a `mechanics` model
//!
//! A rapier3d-f64 world built from an analytic model: serial arms as
//! reduced-coordinate multibodies rooted on a fixed base, link mass properties
//! set exactly from the model (colliders carry no mass, joint damping zeroed,
//! no sleeping), joint torques applied as equal and opposite pairs on the two
//! bodies of each joint, and joint coordinates read back after each step.
//!
//! glam types (rapier's API) appear only inside this crate: its public API
//! speaks nalgebra, like `mechanics`. [`residual`] holds the model-vs-physics
//! figures (SPEC "Model vs physics").

pub mod arm;
mod convert;
pub mod error;
pub mod residual;

pub use arm::{ArmSpec, ArmWorld, JointKind, LinkSpec, StepOptions};
pub use error::SimError;
pub use residual::OneStepResidual;
