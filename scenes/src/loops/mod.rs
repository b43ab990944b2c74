//! The closed loops of the non-serial mechanisms on their `sim` twins: the
//! reference, the control law and the tick (sense → control → actuate →
//! step → observe), one control tick per physics step. Actuate, step and
//! sense are the one tick function of every mechanism, `sim::Rig::tick`, on
//! the twin's `sim::Plant` with the scene's `[hardware]` chain
//! ([`crate::hardware::Chain::rig`], [`crate::hardware::Chain::tick_torques`]),
//! as in the serial-arm loops of `runner` and `contact`. `sim` keeps the
//! physics (worlds, torque inputs, measurements); the laws live here. Each loop hands every
//! tick's sample to an observer (`run_*_observed`), which the scene runners
//! (`chapter7`, `hand`) use to record and guard the run as it comes.
//!
//! - [`parallel`]: §7.1 3-RRR circle tracking (IK + PD or computed torque).
//! - [`actuation`]: §8.3 3-RRR with actuated elbows (minimum norm, internal
//!   force, preload against a backlash band).
//! - [`wire`]: §7.3 wire body on a figure eight (tension distribution).
//! - [`gripper`]: §7.2 two-finger gripper, grasp and lift (force control).

pub mod actuation;
pub mod gripper;
pub mod parallel;
pub mod wire;
