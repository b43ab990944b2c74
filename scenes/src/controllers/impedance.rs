//! `impedance`: §9 (f) impedance control from the equation of motion and the
//! force sensor, M_d (ẍ − ẍ_d) + D_d (ẋ − ẋ_d) + K_d (x − x_d) = −F
//! ([`mechanics::control::ImpedanceControl`]); the contact set-point is
//! F_d / K_d,n beyond the surface.

use mechanics::control::{ImpedanceControl, ImpedanceGains};
use serde::Deserialize;

use super::{BuildContext, BuiltController, Entry};
use crate::error::SceneError;

/// Registry line.
pub const ENTRY: Entry = Entry {
    name: "impedance",
    section: "§9 (f)",
    summary: "impedance control: Md (ẍ − ẍ_d) + Dd (ẋ − ẋ_d) + Kd (x − x_d) = −F",
    joint_space: true,
    contact: true,
    force_capable: true,
    task_space: true,
    build,
};

/// `[controller.impedance]`.
#[derive(Debug, Clone, Default, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ImpedanceTable {
    /// Target inertia M_d [kg; kg·m²] (task, > 0; derived: Λ_rr(q0)).
    pub md: Option<Vec<f64>>,
    /// Target damping D_d [N·s/m; N·m·s/rad] (task; derived: 2 Λ_rr(q0) ω).
    pub dd: Option<Vec<f64>>,
    /// Target stiffness K_d [N/m; N·m/rad] (task; derived: Λ_rr(q0) ω²).
    pub kd: Option<Vec<f64>>,
    /// Low-pass cut-off of the force reading \[Hz\].
    pub filter_hz: Option<f64>,
}

fn build(ctx: &BuildContext) -> Result<BuiltController, SceneError> {
    let t: ImpedanceTable = ctx.parse()?;
    let w = ctx.bandwidth;
    let lambda = ctx.task_inertia();
    let gains = ImpedanceGains {
        md: ctx.task_gains("md", &t.md, || lambda, "Λ_rr(q0) (the arm's own task-space inertia)")?,
        dd: ctx.task_gains("dd", &t.dd, || lambda * (2.0 * w), "2 Λ_rr(q0) ω (ω = controller.bandwidth)")?,
        kd: ctx.task_gains("kd", &t.kd, || lambda * (w * w), "Λ_rr(q0) ω²")?,
        filter_hz: t.filter_hz,
    };
    let normal = ctx.contact.map(|c| gains.kd[c.normal_row]);
    let law = ImpedanceControl::new(ctx.model.clone(), ctx.task(), gains).map_err(|e| ctx.error("md", "gains", e.to_string()))?;
    Ok(BuiltController { controller: Box::new(law), normal_stiffness: normal })
}
