//! `force`: §9 (d) Jᵀ force control with PI force feedback,
//! τ = Jᵀ (F_d + K_f (F_d − F) + K_i ∫(F_d − F)) − Jᵀ D_x ẋ − K_v q̇ + ĝ(q)
//! ([`mechanics::control::ForceControl`]). Contact tasks only.

use mechanics::control::{ForceControl, ForceGains, DEFAULT_CONTACT_THRESHOLD};
use nalgebra::Vector6;
use serde::Deserialize;

use super::{BuildContext, BuiltController, Entry};
use crate::error::SceneError;

/// Registry line.
pub const ENTRY: Entry = Entry {
    name: "force",
    section: "§9 (d)",
    summary: "Jᵀ force control, PI on the sensed force: τ = Jᵀ (F_d + Kf e_F + Ki ∫e_F) − Jᵀ Dx ẋ − Kv q̇ + ĝ",
    joint_space: false,
    contact: true,
    force_capable: true,
    task_space: true,
    build,
};

/// `[controller.force]`.
#[derive(Debug, Clone, Default, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ForceTable {
    /// P gain on the force error K_f [-] (task; derived: 0.2).
    pub kf: Option<Vec<f64>>,
    /// I gain K_i [1/s] (task; derived: ω).
    pub ki: Option<Vec<f64>>,
    /// Hand damping D_x [N·s/m; N·m·s/rad] (task; derived: 2 Λ_rr(q0) ω).
    pub dx: Option<Vec<f64>>,
    /// Joint damping K_v [N·m·s/rad] (joint; derived: 0.2 M_ii(q0) ω).
    pub kv: Option<Vec<f64>>,
    /// Anti-windup bound [N·s] (default 10).
    pub integral_limit: Option<f64>,
    /// Contact gate of the force integral \[N\] (integrate only while |F| ≥ it).
    pub contact_threshold: Option<f64>,
    /// Low-pass cut-off of the force reading \[Hz\].
    pub filter_hz: Option<f64>,
}

fn build(ctx: &BuildContext) -> Result<BuiltController, SceneError> {
    let t: ForceTable = ctx.parse()?;
    let w = ctx.bandwidth;
    let gains = ForceGains {
        kf: ctx.task_gains("kf", &t.kf, || Vector6::repeat(0.2), "0.2 (proportional force feedback)")?,
        ki: ctx.task_gains("ki", &t.ki, || Vector6::repeat(w), "ω (integral rate, ω = controller.bandwidth)")?,
        dx: ctx.task_gains("dx", &t.dx, || ctx.task_inertia() * (2.0 * w), "2 Λ_rr(q0) ω (approach time constant 1/(2ω))")?,
        kv: ctx.joint_gains("kv", &t.kv, || ctx.joint_inertia().iter().map(|m| 0.2 * m * w).collect(), "0.2 M_ii(q0) ω")?,
        integral_limit: t.integral_limit.unwrap_or(10.0),
        contact_threshold: t.contact_threshold.unwrap_or(DEFAULT_CONTACT_THRESHOLD),
        filter_hz: t.filter_hz,
    };
    let law = ForceControl::new(ctx.model.clone(), ctx.task(), gains).map_err(|e| ctx.error("kf", "gains", e.to_string()))?;
    Ok(BuiltController { controller: Box::new(law), normal_stiffness: None })
}
