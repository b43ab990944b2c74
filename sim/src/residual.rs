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

use mechanics::dynamics::{forward_dynamics, Dynamics, ForwardDynamicsWork};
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
