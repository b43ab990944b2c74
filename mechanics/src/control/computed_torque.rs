//! §9 (c) dynamic control from the equation of motion: a linearisation
//! compensator (M̂, ĥ, ĝ and friction τ̂_f of the controller's own model) plus
//! a servo compensator, in joint space ([`JointComputedTorque`], and the
//! generic legacy [`ComputedTorque`]); in task space it is the resolved
//! acceleration law of `control/resolved_acceleration.rs`
//! ([`super::ResolvedAcceleration`]).

use nalgebra::{DMatrix, DVector};

use super::{check_joint_gains, check_out, CommandKind, ControlError, ControlModel, Controller, Param, Reference, SensedState};
use crate::chain::Model;
use crate::dynamics::Dynamics;
use crate::error::ModelError;
use crate::trajectory::JointReference;

/// §9 (c) computed-torque control in joint space: linearisation compensator
/// plus servo compensator,
/// τ = M̂(q) (q̈_d + K_v (q̇_d − q̇) + K_p (q_d − q)) + ĥ(q, q̇) + ĝ(q),
/// where M̂, ĥ, ĝ come from the controller's own model (which may differ from
/// the simulated mechanism). With an exact model the closed loop is
/// ë + K_v ė + K_p e = 0 for e = q_d − q.
#[derive(Debug, Clone)]
pub struct ComputedTorque {
    /// Position gains K_p per joint [1/s²].
    pub kp: Vec<f64>,
    /// Velocity gains K_v per joint [1/s].
    pub kv: Vec<f64>,
    m: DMatrix<f64>,
    bias: DVector<f64>,
    qdd: Vec<f64>,
}

impl ComputedTorque {
    /// Gains per joint; all must be finite and ≥ 0, one per joint.
    pub fn new(kp: Vec<f64>, kv: Vec<f64>) -> Result<Self, ModelError> {
        if kv.len() != kp.len() {
            return Err(ModelError::WrongLength { what: "kv", got: kv.len(), expected: kp.len() });
        }
        for &k in kp.iter().chain(&kv) {
            crate::error::non_negative("gain", k)?;
        }
        let n = kp.len();
        Ok(ComputedTorque { kp, kv, m: DMatrix::zeros(n, n), bias: DVector::zeros(n), qdd: vec![0.0; n] })
    }

    /// Gains for a critically damped error response with natural frequency
    /// ω [rad/s] on every one of n joints: K_p = ω², K_v = 2ω.
    pub fn critically_damped(n: usize, omega: f64) -> Result<Self, ModelError> {
        crate::error::positive("omega", omega)?;
        Self::new(vec![omega * omega; n], vec![2.0 * omega; n])
    }

    /// Writes τ for the sensed state (q, q̇) and reference `r` into `tau`
    /// (no allocation): the servo acceleration q̈* = q̈_d + K_v ė + K_p e,
    /// then τ = M̂ q̈* + ĥ + ĝ by [`Dynamics::inverse_dynamics_into`] (one
    /// RNEA pass for a chain). Panics if lengths differ from the model's dof.
    pub fn torque<D: Dynamics>(
        &mut self,
        model: &D,
        data: &mut D::Data,
        q: &[f64],
        qd: &[f64],
        r: &JointReference,
        tau: &mut [f64],
    ) {
        let n = model.dof();
        assert!(q.len() == n && qd.len() == n && tau.len() == n && self.kp.len() == n, "length mismatch");
        for j in 0..n {
            self.qdd[j] = r.qdd[j] + self.kv[j] * (r.qd[j] - qd[j]) + self.kp[j] * (r.q[j] - q[j]);
        }
        model.inverse_dynamics_into(data, q, qd, &self.qdd, &mut self.m, &mut self.bias);
        tau.copy_from_slice(self.bias.as_slice());
    }
}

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
/// outputs torques. The [`Controller`] form of [`ComputedTorque`].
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
            let mut t = self.cm.bias[i];
            t += match self.friction {
                FrictionCompensation::Off => 0.0,
                FrictionCompensation::Sensed => self.cm.friction(i, s.qd[i]),
                FrictionCompensation::Reference => self.cm.friction(i, jr.qd[i]),
            };
            *o = t;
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
