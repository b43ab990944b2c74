//! # mechanics — analytic robot mechanics
//!
//! The textbook (Nagai & Dobashi, *Robot Mechanics*, chapters 1–9) as a library on
//! nalgebra only: no physics engine, no GPU. Conventions are those of
//! the project (SI units, right-handed frames, Jacobian rows [v; ω], DH both
//! ways) and are stated once, in [`conventions`].
//!
//! Shape: an immutable model (a mechanism's parameters) and, where a computation
//! needs scratch space, a reusable workspace created once by the model
//! ([`dynamics::Dynamics::make_data`]); per-call functions allocate nothing.

pub mod actuation;
pub mod arms;
pub mod chain;
pub mod control;
pub mod conventions;
pub mod delta;
pub mod dynamics;
pub mod energy;
pub mod error;
pub mod friction;
pub mod hand;
pub mod ik;
pub mod inertia;
pub mod integrate;
pub mod kinematics;
pub mod mjcf;
pub mod mesh;
pub mod package;
pub mod parallel;
pub mod redundancy;
pub mod statics;
pub mod trajectory;
pub mod transforms;
pub mod urdf;
pub mod wire;

pub use error::ModelError;
