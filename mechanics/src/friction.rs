//! §6 friction term of a joint: viscous plus Coulomb friction (SPEC
//! "Conventions": part of the model), in the textbook's discontinuous form and
//! in a smooth form for simulation.
//!
//! Sign convention: τ_f is the torque (force, for a prismatic joint) that
//! friction **resists** motion with; it adds to the left side of the equation
//! of motion, M q̈ + h + g + τ_f(q̇) = τ ([`WithFriction`]). The friction of
//! a chain [`Model`]'s joints: [`joint_frictions`], [`friction_torques`],
//! [`with_joint_friction`].

use nalgebra::{DMatrix, DVector};

use crate::chain::Model;
use crate::energy::PotentialEnergy;
use crate::dynamics::Dynamics;
use crate::error::{non_negative, positive, ModelError};

/// Viscous + Coulomb friction of one joint (SI units; N·m for a revolute
/// joint, N for a prismatic one).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointFriction {
    /// Viscous coefficient b [N·m·s/rad or N·s/m] (≥ 0).
    pub viscous: f64,
    /// Coulomb friction magnitude f_c [N·m or N] (≥ 0).
    pub coulomb: f64,
    /// Velocity scale v_s of the smooth Coulomb term tanh(q̇ / v_s)
    /// [rad/s or m/s] (> 0): at |q̇| = v_s the smooth term is 76 % of f_c.
    pub smoothing_velocity: f64,
}

impl Default for JointFriction {
    /// No friction (b = 0, f_c = 0), smoothing velocity 1e-3.
    fn default() -> Self {
        JointFriction { viscous: 0.0, coulomb: 0.0, smoothing_velocity: 1e-3 }
    }
}

impl JointFriction {
    /// Checks the parameters: viscous and Coulomb coefficients finite and ≥ 0,
    /// smoothing velocity finite and > 0. The error names the offending field.
    pub fn new(viscous: f64, coulomb: f64, smoothing_velocity: f64) -> Result<Self, ModelError> {
        non_negative("viscous", viscous)?;
        non_negative("coulomb", coulomb)?;
        positive("smoothing_velocity", smoothing_velocity)?;
        Ok(JointFriction { viscous, coulomb, smoothing_velocity })
    }

    /// Friction-free joint (same as `Default`).
    pub fn none() -> Self {
        JointFriction::default()
    }

    /// §6 smooth friction torque τ_f = b q̇ + f_c tanh(q̇ / v_s) for joint velocity
    /// `qd` — continuous, for simulation and integration.
    pub fn torque(&self, qd: f64) -> f64 {
        self.viscous * qd + self.coulomb * (qd / self.smoothing_velocity).tanh()
    }

    /// §6 textbook (discontinuous) friction torque τ_f = b q̇ + f_c sgn(q̇),
    /// with sgn(0) = 0 (at rest the static-friction force is not determined
    /// by the velocity alone).
    pub fn torque_sign(&self, qd: f64) -> f64 {
        let s = if qd > 0.0 {
            1.0
        } else if qd < 0.0 {
            -1.0
        } else {
            0.0
        };
        self.viscous * qd + self.coulomb * s
    }
}

/// Writes the smooth friction torques of every joint, `out[i] =
/// friction[i].torque(qd[i])`. Panics if the lengths differ.
pub fn friction_torques_into(friction: &[JointFriction], qd: &[f64], out: &mut [f64]) {
    assert!(friction.len() == qd.len() && out.len() == qd.len(), "friction_torques_into: length mismatch");
    for ((o, f), v) in out.iter_mut().zip(friction).zip(qd) {
        *o = f.torque(*v);
    }
}

/// A model with joint friction added to its bias term: M q̈ + h + g + τ_f(q̇) = τ,
/// τ_f the smooth form ([`JointFriction::torque`]). Lets the integrators and
/// controllers of this crate treat a frictional mechanism as any other
/// [`Dynamics`].
#[derive(Debug, Clone)]
pub struct WithFriction<D> {
    /// The friction-free model.
    pub model: D,
    /// Friction of each joint, one per joint of `model`.
    pub friction: Vec<JointFriction>,
}

impl<D: Dynamics> WithFriction<D> {
    /// Wraps `model`; `friction` must have one entry per joint.
    pub fn new(model: D, friction: Vec<JointFriction>) -> Result<Self, ModelError> {
        if friction.len() != model.dof() {
            return Err(ModelError::WrongLength { what: "friction", got: friction.len(), expected: model.dof() });
        }
        Ok(WithFriction { model, friction })
    }
}

impl<D: Dynamics> Dynamics for WithFriction<D> {
    type Data = D::Data;

    fn dof(&self) -> usize {
        self.model.dof()
    }

    fn make_data(&self) -> D::Data {
        self.model.make_data()
    }

    fn mass_matrix_into(&self, data: &mut D::Data, q: &[f64], m: &mut DMatrix<f64>) {
        self.model.mass_matrix_into(data, q, m);
    }

    fn bias_into(&self, data: &mut D::Data, q: &[f64], qd: &[f64], out: &mut DVector<f64>) {
        self.model.bias_into(data, q, qd, out);
        for (i, f) in self.friction.iter().enumerate() {
            out[i] += f.torque(qd[i]);
        }
    }
}

impl<D: PotentialEnergy> PotentialEnergy for WithFriction<D> {
    fn potential_energy_at(&self, data: &mut D::Data, q: &[f64]) -> f64 {
        self.model.potential_energy_at(data, q)
    }
}

/// §6 the friction of every joint of `model` (its [`crate::chain::Friction`]
/// viscous b and Coulomb f_c) in the form of this file, with smooth
/// Coulomb velocity scale `smoothing_velocity` [rad/s or m/s] (> 0).
pub fn joint_frictions(model: &Model, smoothing_velocity: f64) -> Result<Vec<JointFriction>, ModelError> {
    model
        .joints()
        .iter()
        .map(|j| JointFriction::new(j.friction.viscous, j.friction.coulomb, smoothing_velocity))
        .collect()
}

/// §6 friction torques of a chain's joints, smooth form
/// τ_f,i = b_i q̇_i + f_c,i tanh(q̇_i / v_s) [N·m or N] (the torque friction
/// resists motion with: M q̈ + h + g + τ_f = τ), written into `out`.
pub fn friction_torques(
    model: &Model,
    qd: &[f64],
    smoothing_velocity: f64,
    out: &mut [f64],
) -> Result<(), ModelError> {
    model.check_q("qd", qd)?;
    model.check_q("out", out)?;
    crate::error::positive("smoothing_velocity", smoothing_velocity)?;
    for ((o, j), &v) in out.iter_mut().zip(model.joints()).zip(qd) {
        let f = JointFriction { viscous: j.friction.viscous, coulomb: j.friction.coulomb, smoothing_velocity };
        *o = f.torque(v);
    }
    Ok(())
}

/// §6 the chain with its joint friction in the equation of motion,
/// M q̈ + h + g + τ_f(q̇) = τ, as a [`Dynamics`] model (for the integrators,
/// controllers and model-vs-physics checks). `smoothing_velocity` as in
/// [`joint_frictions`].
pub fn with_joint_friction(model: &Model, smoothing_velocity: f64) -> Result<WithFriction<Model>, ModelError> {
    WithFriction::new(model.clone(), joint_frictions(model, smoothing_velocity)?)
}
