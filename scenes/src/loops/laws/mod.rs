//! The §7 laws, one file each (and its `pub mod` line here), each
//! registered by one line in its mechanism's `LAWS` ([`crate::loops::Laws`]):
//!
//! - 3-RRR ([`crate::loops::parallel::PlateLaw`]): [`parallel_ik_joint_pd`],
//!   [`parallel_computed_torque`], [`parallel_hybrid`] (contact tasks);
//! - 3-RRR with actuated elbows ([`crate::loops::actuation::RedundantLaw`]):
//!   [`redundant_computed_torque`];
//! - wire body ([`crate::loops::wire::WireLaw`]): [`tension_distribution`];
//! - two-finger gripper ([`crate::loops::gripper::GripperLaw`]): [`grasp_force`].

pub mod parallel_computed_torque;
pub mod parallel_hybrid;
pub mod parallel_ik_joint_pd;
pub mod grasp_force;
pub mod redundant_computed_torque;
pub mod tension_distribution;
