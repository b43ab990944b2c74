//! §3–§4 kinematics of serial chains: forward kinematics ([`fk`]), Jacobians
//! and J̇ ([`mod@jacobian`]), textbook closed forms ([`closed_form`]),
//! singularity and manipulability ([`singularity`]), twist transfer ([`twist`]).

pub mod closed_form;
pub mod fk;
pub mod jacobian;
pub mod singularity;
pub mod twist;

pub use fk::{fk_all, fk_hand};
pub use jacobian::{jacobian, jacobian_dot, jacobian_hand, point_jacobian, point_velocity};
