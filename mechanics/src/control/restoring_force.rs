//! §9 (b) hand position control by the statics relation τ = Jᵀ F: the hand
//! is pulled to its reference by a virtual spring ("hand restoring force").

use nalgebra::Vector6;

use super::{
    check_joint_gains, check_out, check_task_gains, task_param, task_values, CommandKind, ControlError,
    ControlModel, Controller, Param, Reference, SensedState, TaskSpace,
};
use crate::chain::Model;
use crate::error::ModelError;
use crate::transforms::pose_error;

/// §9 (b) hand restoring force,
///
/// τ = Jᵀ(q) K_p (x_d − x) − K_v q̇ + ĝ(q),
///
/// x_d − x = [`crate::transforms::pose_error`] over the task rows, K_p a diagonal task
/// stiffness [N/m; N·m/rad], K_v joint damping [N·m·s/rad], ĝ the model's
/// gravity torque (optional: without it the hand settles where
/// K_p (x_d − x) = J⁻ᵀ g(q), the static balance of §5). Reads
/// `reference.hand` (pose only); outputs torques.
#[derive(Debug, Clone)]
pub struct RestoringForce {
    /// Task stiffness K_p (diagonal) [N/m; N·m/rad].
    pub kp: Vector6<f64>,
    /// Joint damping K_v [N·m·s/rad or N·s/m].
    pub kv: Vec<f64>,
    /// Add ĝ(q).
    pub gravity_compensation: bool,
    task: TaskSpace,
    cm: ControlModel,
}

impl RestoringForce {
    /// Gains (finite, ≥ 0); gravity compensation on.
    pub fn new(model: Model, task: TaskSpace, kp: Vector6<f64>, kv: Vec<f64>) -> Result<Self, ModelError> {
        check_task_gains("kp", &kp)?;
        check_joint_gains("kv", &kv, model.dof())?;
        Ok(RestoringForce { kp, kv, gravity_compensation: true, task, cm: ControlModel::new(model) })
    }

    /// With or without ĝ(q).
    pub fn with_gravity_compensation(mut self, on: bool) -> Self {
        self.gravity_compensation = on;
        self
    }
}

impl Controller for RestoringForce {
    fn name(&self) -> &'static str {
        "restoring_force"
    }

    fn params(&self) -> Vec<Param> {
        vec![
            task_param(&self.task),
            Param { name: "kp", values: task_values(&self.task, &self.kp), unit: "N/m | N·m/rad" },
            Param::new("kv", &self.kv, "N·m·s/rad"),
            Param::new("gravity_compensation", &[self.gravity_compensation as u8 as f64], "bool"),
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
        self.cm.gravity_and_jacobian(&s.q)?;
        let e = pose_error(&r.hand.pose(), &self.cm.kinematics().hand);
        let f = self.kp.component_mul(&e);
        for i in 0..n {
            out[i] = -self.kv[i] * s.qd[i] + if self.gravity_compensation { self.cm.g[i] } else { 0.0 };
        }
        self.cm.add_jt(&self.task, &f, out);
        Ok(())
    }
}
