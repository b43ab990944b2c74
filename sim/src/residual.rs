//! SPEC "Model vs physics" (1): the one-step residual between the engine's
//! joint acceleration and the analytic model's.
//!
//! q̈_sim = (q̇ₖ₊₁ − q̇ₖ)/dt from the engine; q̈_model = M⁻¹(τ − h − g) with M, h,
//! g evaluated at the state at the **start** of the step (what rapier's step
//! with one substep integrates; notes/rapier-0.36.md). The relative residual is
//!
//!   r = ‖q̈_sim − q̈_model‖ / (‖q̈_model‖ + ‖M⁻¹ g(q)‖),
//!
//! normalised by the size of the commanded acceleration plus the acceleration
//! gravity alone would cause, so that it stays meaningful when a controller
//! holds the arm nearly still against gravity (q̈ ≈ 0, forces large).
//!
//! [`EngineStepResidual`] (issue 19) compares instead with a model of the
//! engine's own step ([`crate::Integrator::Euler`] or
//! [`crate::Integrator::Midpoint`]): round-off when model and engine agree,
//! so it detects parameter errors of 1e-6.

use mechanics::chain::Model;
use mechanics::dynamics::{forward_dynamics, Dynamics, ForwardDynamicsWork};
use crate::Integrator;
use mechanics::ModelError;

/// Workspace computing the one-step residual for one model (no allocation per call).
pub struct OneStepResidual<D: Dynamics> {
    data: D::Data,
    work: ForwardDynamicsWork,
    qdd_model: Vec<f64>,
    qdd_gravity: Vec<f64>,
    zeros: Vec<f64>,
}

/// One residual sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResidualSample {
    /// ‖q̈_sim − q̈_model‖ [rad/s² or m/s²].
    pub absolute: f64,
    /// The normalised residual r (dimensionless), see the module doc.
    pub relative: f64,
}

impl<D: Dynamics> OneStepResidual<D> {
    /// Workspace for `model`.
    pub fn new(model: &D) -> Self {
        let n = model.dof();
        OneStepResidual {
            data: model.make_data(),
            work: ForwardDynamicsWork::new(n),
            qdd_model: vec![0.0; n],
            qdd_gravity: vec![0.0; n],
            zeros: vec![0.0; n],
        }
    }

    /// Residual of one step from state (q, q̇) under torques τ held over the
    /// step of length dt, after which the engine reports velocity `qd_next`.
    pub fn sample(
        &mut self,
        model: &D,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        qd_next: &[f64],
        dt: f64,
    ) -> Result<ResidualSample, ModelError> {
        forward_dynamics(model, &mut self.data, &mut self.work, q, qd, tau, &mut self.qdd_model)?;
        forward_dynamics(model, &mut self.data, &mut self.work, q, &self.zeros, &self.zeros, &mut self.qdd_gravity)?;
        let (mut diff2, mut model2, mut grav2) = (0.0, 0.0, 0.0);
        for i in 0..q.len() {
            let sim = (qd_next[i] - qd[i]) / dt;
            diff2 += (sim - self.qdd_model[i]).powi(2);
            model2 += self.qdd_model[i].powi(2);
            grav2 += self.qdd_gravity[i].powi(2);
        }
        let absolute = diff2.sqrt();
        let scale = model2.sqrt() + grav2.sqrt();
        let relative = if scale > 0.0 { absolute / scale } else { absolute };
        Ok(ResidualSample { absolute, relative })
    }

    /// The model's q̈ from the last [`OneStepResidual::sample`] call.
    pub fn model_acceleration(&self) -> &[f64] {
        &self.qdd_model
    }
}

/// Issue 19's engine-exact residual: the engine's step against a model of
/// that step, the engine's scheme computed with `mechanics` (M, h, g by the
/// chain's algorithms), the joint efforts τ held as generalised forces over
/// the step as the engine holds them. For [`Integrator::Midpoint`]:
///
///   q̈₀ = M⁻¹(τ − h − g) at (q, q̇);  q_m = q + dt/2·q̇,  q̇_m = q̇ + dt/2·q̈₀;
///   q̈₁ = M⁻¹(τ − h − g) at (q_m, q̇_m);
///   q̇⁺ = q̇ + dt·q̈₁,  q⁺ = q + dt·q̇_m.
///
/// For [`Integrator::Euler`]: q̈₁ = q̈₀, q̇⁺ = q̇ + dt·q̈₀,
/// q⁺ = q + dt·q̇⁺. [`Integrator::SemiImplicit`]'s implicit Coriolis block has
/// no model here: it is compared with the Euler model, so its residual is the
/// O(dt) difference of the two schemes, not round-off. The relative residual
/// is the larger of the velocity and position mismatches expressed as
/// accelerations,
///
///   r = max(‖q̇⁺_sim − q̇⁺_model‖/dt, ‖q⁺_sim − q⁺_model‖/(dt²/2)) / (‖q̈₁‖ + ‖M⁻¹ g(q)‖),
///
/// normalised like [`OneStepResidual`]. Contact-free steps only: round-off
/// (≤ 1e-9) when the engine integrates the model exactly, so any parameter
/// error of the engine's model shows.
pub struct EngineStepResidual {
    integrator: Integrator,
    data: <Model as Dynamics>::Data,
    work: ForwardDynamicsWork,
    qdd0: Vec<f64>,
    qdd1: Vec<f64>,
    qdd_gravity: Vec<f64>,
    q_mid: Vec<f64>,
    /// The velocity the position update integrates: q̇_m (midpoint) or q̇⁺ (Euler).
    qd_pos: Vec<f64>,
    zeros: Vec<f64>,
}

impl EngineStepResidual {
    /// Workspace for `model` stepped by the engine's `integrator`.
    pub fn new(model: &Model, integrator: Integrator) -> Self {
        let n = model.dof();
        EngineStepResidual {
            integrator,
            data: model.make_data(),
            work: ForwardDynamicsWork::new(n),
            qdd0: vec![0.0; n],
            qdd1: vec![0.0; n],
            qdd_gravity: vec![0.0; n],
            q_mid: vec![0.0; n],
            qd_pos: vec![0.0; n],
            zeros: vec![0.0; n],
        }
    }

    /// Residual of one step from (q, q̇) under torques τ held over the step
    /// of length dt, after which the engine reports (`q_next`, `qd_next`).
    #[allow(clippy::too_many_arguments)]
    pub fn sample(
        &mut self,
        model: &Model,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        q_next: &[f64],
        qd_next: &[f64],
        dt: f64,
    ) -> Result<ResidualSample, ModelError> {
        self.sample_with(None, model, q, qd, tau, q_next, qd_next, dt)
    }

    /// [`EngineStepResidual::sample`] for the step `start` has just sampled
    /// (the same model, state, τ and dt): reuses its start-of-step q̈₀ and
    /// gravity acceleration instead of solving them again. Bit-identical.
    #[allow(clippy::too_many_arguments)]
    pub fn sample_after(
        &mut self,
        start: &OneStepResidual<Model>,
        model: &Model,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        q_next: &[f64],
        qd_next: &[f64],
        dt: f64,
    ) -> Result<ResidualSample, ModelError> {
        self.sample_with(Some(start), model, q, qd, tau, q_next, qd_next, dt)
    }

    /// Both samples: q̈₀ and the gravity acceleration solved here, or taken from `start`.
    #[allow(clippy::too_many_arguments)]
    fn sample_with(
        &mut self,
        start: Option<&OneStepResidual<Model>>,
        model: &Model,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        q_next: &[f64],
        qd_next: &[f64],
        dt: f64,
    ) -> Result<ResidualSample, ModelError> {
        for (what, x) in [("q", q), ("qd", qd), ("tau", tau), ("q_next", q_next), ("qd_next", qd_next)] {
            model.check_q(what, x)?;
        }
        // The workspaces must have been made for a model of this size.
        model.check_q("the engine residual's q̈₀ (made for another model)", &self.qdd0)?;
        if let Some(start) = start {
            model.check_q("the one-step residual's q̈ (made for another model)", &start.qdd_model)?;
            self.qdd0.copy_from_slice(&start.qdd_model);
            self.qdd_gravity.copy_from_slice(&start.qdd_gravity);
        } else {
            forward_dynamics(model, &mut self.data, &mut self.work, q, qd, tau, &mut self.qdd0)?;
            forward_dynamics(model, &mut self.data, &mut self.work, q, &self.zeros, &self.zeros, &mut self.qdd_gravity)?;
        }
        let n = q.len();
        if self.integrator != Integrator::Midpoint {
            // Euler: the position update integrates q̇⁺ itself.
            for i in 0..n {
                self.qdd1[i] = self.qdd0[i];
                self.qd_pos[i] = qd[i] + dt * self.qdd0[i];
            }
            return Ok(self.compare(q, qd, q_next, qd_next, dt));
        }
        for i in 0..n {
            self.q_mid[i] = q[i] + 0.5 * dt * qd[i];
            self.qd_pos[i] = qd[i] + 0.5 * dt * self.qdd0[i];
        }
        forward_dynamics(model, &mut self.data, &mut self.work, &self.q_mid, &self.qd_pos, tau, &mut self.qdd1)?;
        Ok(self.compare(q, qd, q_next, qd_next, dt))
    }

    /// The residual of the engine's (`q_next`, `qd_next`) against the model's
    /// q̇⁺ = q̇ + dt·q̈₁, q⁺ = q + dt·q̇_pos.
    fn compare(&self, q: &[f64], qd: &[f64], q_next: &[f64], qd_next: &[f64], dt: f64) -> ResidualSample {
        let n = q.len();
        let (mut dv2, mut dq2, mut model2, mut grav2) = (0.0, 0.0, 0.0, 0.0);
        for i in 0..n {
            let qd_model = qd[i] + dt * self.qdd1[i];
            let q_model = q[i] + dt * self.qd_pos[i];
            dv2 += ((qd_next[i] - qd_model) / dt).powi(2);
            dq2 += ((q_next[i] - q_model) / (0.5 * dt * dt)).powi(2);
            model2 += self.qdd1[i].powi(2);
            grav2 += self.qdd_gravity[i].powi(2);
        }
        let absolute = dv2.sqrt().max(dq2.sqrt());
        let scale = model2.sqrt() + grav2.sqrt();
        let relative = if scale > 0.0 { absolute / scale } else { absolute };
        ResidualSample { absolute, relative }
    }
}
