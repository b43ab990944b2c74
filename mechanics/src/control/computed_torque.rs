//! §9 (c) dynamic control from the equation of motion: a linearisation
//! compensator (M̂, ĥ, ĝ and friction τ̂_f of the controller's own model) plus
//! a servo compensator, in joint space ([`JointComputedTorque`]); in task space it is the resolved
//! acceleration law of `control/resolved_acceleration.rs`
//! ([`super::ResolvedAcceleration`]).

use super::{check_joint_gains, check_out, CommandKind, ControlError, ControlModel, Controller, Param, Reference, SensedState};
use crate::chain::Model;
use crate::error::ModelError;

/// Which joint velocity the friction compensation τ̂_f(q̇) is evaluated at.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrictionCompensation {
    /// No friction compensation.
    Off,
    /// At the sensed velocity estimate q̇ (cancels friction when the estimate
    /// is good; noisy velocity makes the Coulomb term chatter).
    Sensed,
    /// At the reference velocity q̇_d (feed-forward; robust to velocity noise).
    Reference,
}

impl FrictionCompensation {
    fn as_f64(self) -> f64 {
        match self {
            FrictionCompensation::Off => 0.0,
            FrictionCompensation::Sensed => 1.0,
            FrictionCompensation::Reference => 2.0,
        }
    }
}

/// §9 (c) computed-torque control in joint space, the linearisation
/// compensator plus servo compensator of the textbook:
///
/// τ = M̂(q) (q̈_d + K_v (q̇_d − q̇) + K_p (q_d − q)) + ĥ(q, q̇) + ĝ(q) + τ̂_f,
///
/// with M̂, ĥ, ĝ from the controller's own [`ControlModel`] (which may differ
/// from the simulated mechanism: then the closed loop is only approximately
/// ë + K_v ė + K_p e = 0) and τ̂_f = b q̇ + f_c tanh(q̇ / v_s) of the model's
/// joint friction ([`FrictionCompensation`]). Reads `reference.joint`;
/// outputs torques.
#[derive(Debug, Clone)]
pub struct JointComputedTorque {
    /// Position gains K_p per joint [1/s²].
    pub kp: Vec<f64>,
    /// Velocity gains K_v per joint [1/s].
    pub kv: Vec<f64>,
    /// Friction compensation.
    pub friction: FrictionCompensation,
    cm: ControlModel,
}

impl JointComputedTorque {
    /// Gains per joint (finite, ≥ 0, one per joint of `model`), no friction compensation.
    pub fn new(model: Model, kp: Vec<f64>, kv: Vec<f64>) -> Result<Self, ModelError> {
        let n = model.dof();
        check_joint_gains("kp", &kp, n)?;
        check_joint_gains("kv", &kv, n)?;
        Ok(JointComputedTorque { kp, kv, friction: FrictionCompensation::Off, cm: ControlModel::new(model) })
    }

    /// Critically damped error dynamics of natural frequency ω [rad/s] on
    /// every joint: K_p = ω², K_v = 2ω.
    pub fn critically_damped(model: Model, omega: f64) -> Result<Self, ModelError> {
        crate::error::positive("omega", omega)?;
        let n = model.dof();
        Self::new(model, vec![omega * omega; n], vec![2.0 * omega; n])
    }

    /// With friction compensation `f`.
    pub fn with_friction(mut self, f: FrictionCompensation) -> Self {
        self.friction = f;
        self
    }

    /// The controller's model.
    pub fn control_model(&self) -> &ControlModel {
        &self.cm
    }
}

impl Controller for JointComputedTorque {
    fn name(&self) -> &'static str {
        "computed_torque"
    }

    fn params(&self) -> Vec<Param> {
        vec![
            Param::new("kp", &self.kp, "1/s²"),
            Param::new("kv", &self.kv, "1/s"),
            Param::new("friction_compensation (0 off, 1 sensed, 2 reference)", &[self.friction.as_f64()], "-"),
        ]
    }

    fn command_kind(&self) -> CommandKind {
        CommandKind::Torque
    }

    fn dof(&self) -> usize {
        self.cm.dof()
    }

    fn reset(&mut self) {}

    fn update(&mut self, _dt: f64, s: &SensedState, r: &Reference, out: &mut [f64]) -> Result<(), ControlError> {
        let n = self.cm.dof();
        s.check(n)?;
        check_out(n, out)?;
        let jr = &r.joint;
        if jr.q.len() != n || jr.qd.len() != n || jr.qdd.len() != n {
            return Err(ModelError::WrongLength { what: "reference.joint", got: jr.q.len(), expected: n }.into());
        }
        for i in 0..n {
            self.cm.qdd[i] = jr.qdd[i] + self.kv[i] * (jr.qd[i] - s.qd[i]) + self.kp[i] * (jr.q[i] - s.q[i]);
        }
        // τ = M̂ q̈* + ĥ + ĝ in one RNEA pass, then friction.
        self.cm.inverse_dynamics_of_qdd(&s.q, &s.qd)?;
        for (i, o) in out.iter_mut().enumerate() {
            *o = match self.friction {
                FrictionCompensation::Off => self.cm.bias[i],
                FrictionCompensation::Sensed => self.cm.bias[i] + self.cm.friction(i, s.qd[i]),
                FrictionCompensation::Reference => self.cm.bias[i] + self.cm.friction(i, jr.qd[i]),
            };
        }
        Ok(())
    }
}

/// out = M̂ q̈* + ĥ + ĝ (+ τ̂_f(q̇)), q̈* in `cm.qdd` (mass and bias already evaluated).
pub(crate) fn apply_inverse_dynamics(cm: &ControlModel, friction: bool, qd: &[f64], out: &mut [f64]) {
    let n = out.len();
    for (i, o) in out.iter_mut().enumerate() {
        let mut t = cm.bias[i];
        for j in 0..n {
            t += cm.m[(i, j)] * cm.qdd[j];
        }
        if friction {
            t += cm.friction(i, qd[i]);
        }
        *o = t;
    }
}
