//! # sim — the physics twin of a `mechanics` model
//!
//! A rapier3d-f64 world built from an analytic model: serial arms as
//! reduced-coordinate multibodies rooted on a fixed base, link mass properties
//! set exactly from the model (colliders carry no mass, joint damping zeroed,
//! no sleeping), joint torques applied as equal and opposite pairs on the two
//! bodies of each joint, and joint coordinates read back after each step.
//!
//! - [`builder`]: any serial `chain::Model` → [`ArmSpec`] (with logged
//!   adjustments for links the engine cannot represent).
//! - [`arm`]: the world ([`ArmWorld`]): arm, hand collider, environment, contact wrench.
//! - [`actuators`], [`sensors`], [`safety`], [`rig`]: the SPEC §1 hardware chain
//!   (D/A, driver amplifiers, encoders, force sensor with A/D, abnormal stop,
//!   control tick over physics steps). [`Rig::tick`] is the one tick function
//!   of every twin: each shows its actuated joints as a [`Plant`].
//! - [`gripper`]: §7.2 two-finger gripper twin (two finger multibodies, object on Coulomb contacts).
//! - [`parallel`]: §7.1 3-RRR twin (multibody tree closed by impulse joints; base and elbow torques).
//! - [`wire`]: §7.3 wire-driven body (unilateral wire forces).
//! - [`actuation`]: §8.3 a backlash band in one drive train; wire-body stiffness by a small push.
//!
//! Physics only: the control laws and closed loops on these twins are in
//! `scenes` (`scenes/src/loops/`, `runner`, `contact`).
//! - [`residual`], [`replay`]: model-vs-physics figures (SPEC "Model vs physics").
//!
//! glam types (rapier's API) appear only inside this crate: its public API
//! speaks nalgebra, like `mechanics`.

#![warn(missing_docs)]

pub mod actuation;
pub mod actuators;
pub mod arm;
pub mod builder;
mod convert;
pub mod error;
pub mod gripper;
pub mod parallel;
pub mod wire;
pub mod replay;
pub mod residual;
pub mod rig;
pub mod safety;
pub mod sensors;

pub use actuators::{Actuator, ActuatorBank, Dac, Driver, DriverMode};
pub use arm::{ArmSpec, ArmWorld, HandShape, HandSpec, Integrator, JointKind, LinkSpec, Material, ObjectId, StepOptions, MAX_APPROACH_SPEED};
pub use builder::{realisable_model, AdjustedField, Adjustment, BuildOptions, BuiltArm};
pub use error::SimError;
pub use replay::{EnergyLedger, Replay, ReplaySummary};
pub use residual::{EngineStepResidual, OneStepResidual};
pub use rig::{PhysicsStep, Plant, Readings, Rig, Work};
pub use safety::{Maintenance, SafetyLimits, StopCause, StopEvent};
pub use sensors::{Adc, Encoder, ForceSensor, JointSensors, Rng, VelocitySource};
