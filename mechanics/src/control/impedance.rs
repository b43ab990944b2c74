//! §9 (f) impedance control from the equation of motion and a force
//! sensor: the hand is made to respond to contact forces like a chosen
//! mass–damper–spring (Hogan).

use nalgebra::Vector6;

use super::computed_torque::apply_inverse_dynamics;
use super::{
    check_out, check_task_gains, task_param, task_values, wrench_of, CommandKind, ControlError, ControlModel,
    Controller, Param, Reference, SensedState, TaskSpace, WrenchFilter,
};
use crate::chain::Model;
use crate::error::ModelError;
use crate::transforms::pose_error;

/// Target impedance of [`ImpedanceControl`] (task diagonals, [`TaskSpace`] layout).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImpedanceGains {
    /// Target inertia M_d [kg; kg·m²] (> 0 on the task rows).
    pub md: Vector6<f64>,
    /// Target damping D_d [N·s/m; N·m·s/rad].
    pub dd: Vector6<f64>,
    /// Target stiffness K_d [N/m; N·m/rad].
    pub kd: Vector6<f64>,
    /// Low-pass cut-off of the force reading \[Hz\] (`None` = raw).
    pub filter_hz: Option<f64>,
}

impl ImpedanceGains {
    /// Equal target impedance on all rows.
    pub fn uniform(md: f64, dd: f64, kd: f64) -> Self {
        ImpedanceGains { md: Vector6::repeat(md), dd: Vector6::repeat(dd), kd: Vector6::repeat(kd), filter_hz: None }
    }
}

/// §9 (f) impedance control. Target behaviour of the hand, with F the
/// sensed wrench the hand exerts on the environment (so −F acts on the hand):
///
/// M_d (ẍ − ẍ_d) + D_d (ẋ − ẋ_d) + K_d (x − x_d) = −F.
///
/// Realised from the EoM M q̈ + h + g = τ − Jᵀ F by
///
/// ẍ* = ẍ_d + M_d⁻¹ (D_d (ẋ_d − ẋ) + K_d e − F),  e = x_d − x ([`crate::transforms::pose_error`]),
/// τ = M̂ J⁺ (ẍ* − J̇ q̇) + ĥ + ĝ + Jᵀ F
///
/// (the Jᵀ F term cancels the contact force the sensor measures). At rest
/// in contact K_d (x_d − x) = F: against a surface of stiffness k_w and a
/// reference penetration δ_ref (x_d beyond the undeformed surface) the steady
/// force is F = K_d k_w / (K_d + k_w) δ_ref — the target spring in series with
/// the wall; equivalently K_d × (reference penetration measured from the
/// deformed surface, x_d − x). Needs the force sensor; outputs torques.
#[derive(Debug, Clone)]
pub struct ImpedanceControl {
    /// Target impedance.
    pub gains: ImpedanceGains,
    /// Pseudo-inverse damping λ \[m\].
    pub lambda: f64,
    /// Null-space velocity damping [1/s] (m < n).
    pub k_null: f64,
    task: TaskSpace,
    cm: ControlModel,
    md_inv: Vector6<f64>,
    filter: WrenchFilter,
}

impl ImpedanceControl {
    /// Impedance control on the task rows; M_d must be > 0 on them.
    pub fn new(model: Model, task: TaskSpace, gains: ImpedanceGains) -> Result<Self, ModelError> {
        check_task_gains("dd", &gains.dd)?;
        check_task_gains("kd", &gains.kd)?;
        let mut md_inv = Vector6::zeros();
        for &r in task.selected() {
            crate::error::positive("md", gains.md[r])?;
            md_inv[r] = 1.0 / gains.md[r];
        }
        Ok(ImpedanceControl {
            filter: WrenchFilter::new(gains.filter_hz),
            gains,
            lambda: 1e-4,
            k_null: 10.0,
            task,
            cm: ControlModel::new(model),
            md_inv,
        })
    }
}

impl Controller for ImpedanceControl {
    fn name(&self) -> &'static str {
        "impedance"
    }

    fn params(&self) -> Vec<Param> {
        let (g, t) = (&self.gains, &self.task);
        vec![
            task_param(t),
            Param { name: "md", values: task_values(t, &g.md), unit: "kg | kg·m²" },
            Param { name: "dd", values: task_values(t, &g.dd), unit: "N·s/m | N·m·s/rad" },
            Param { name: "kd", values: task_values(t, &g.kd), unit: "N/m | N·m/rad" },
            Param::new("filter_hz", &[g.filter_hz.unwrap_or(0.0)], "Hz (0 = off)"),
        ]
    }

    fn command_kind(&self) -> CommandKind {
        CommandKind::Torque
    }

    fn dof(&self) -> usize {
        self.cm.dof()
    }

    fn needs_force_sensor(&self) -> bool {
        true
    }

    fn reset(&mut self) {
        self.filter.reset();
    }

    fn update(&mut self, dt: f64, s: &SensedState, r: &Reference, out: &mut [f64]) -> Result<(), ControlError> {
        let n = self.cm.dof();
        s.check(n)?;
        check_out(n, out)?;
        let raw = wrench_of(s, "impedance")?;
        let f = self.filter.apply(dt, &raw);
        let jdqd = self.cm.jacobian_dot(&s.q, &s.qd)?;
        let e = pose_error(&r.hand.pose(), &self.cm.kinematics().hand);
        let xd = self.cm.hand_velocity(&s.qd);
        let (h, g) = (&r.hand, &self.gains);
        let mut b = Vector6::zeros();
        for k in 0..6 {
            b[k] = h.acceleration[k] + self.md_inv[k] * (g.dd[k] * (h.velocity[k] - xd[k]) + g.kd[k] * e[k] - f[k]) - jdqd[k];
        }
        self.cm.resolve(&self.task, &b, self.lambda, self.k_null, &s.qd)?;
        self.cm.mass_and_bias(&s.q, &s.qd)?;
        apply_inverse_dynamics(&self.cm, false, &s.qd, out);
        self.cm.add_jt(&self.task, &f, out);
        Ok(())
    }
}
