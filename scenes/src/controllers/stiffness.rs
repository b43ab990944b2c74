//! `stiffness`: §9 (g) stiffness (compliance) control with a diagonal hand
//! stiffness, τ = Jᵀ K (x_d − x) − D q̇ + ĝ(q)
//! ([`mechanics::control::StiffnessControl`]). The same form as the §9 (b)
//! restoring force; here K is a designed *compliance* of the hand in
//! contact, so its defaults are half as stiff (derived K = Λ_rr ω² / 2,
//! presets half the restoring-force stiffness) with the same damping ratio
//! (D = √2 M_ii ω), and the contact set-point is F_d / K_n beyond the
//! surface — twice as deep as the restoring force's. In a compare table the
//! two rows differ by that compliance (slower, softer force build-up).

use mechanics::control::StiffnessControl;
use serde::Deserialize;

use super::{BuildContext, BuiltController, Entry};
use crate::error::SceneError;

/// Registry line.
pub const ENTRY: Entry = Entry {
    name: "stiffness",
    section: "§9 (g)",
    summary: "stiffness control: τ = Jᵀ K (x_d − x) − D q̇ + ĝ(q), diagonal K",
    joint_space: true,
    contact: true,
    force_capable: true,
    task_space: true,
    build,
};

/// `[controller.stiffness]`.
#[derive(Debug, Clone, Default, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct StiffnessTable {
    /// Hand stiffness K [N/m; N·m/rad] (task, diagonal; derived: Λ_rr(q0) ω² / 2).
    pub k: Option<Vec<f64>>,
    /// Joint damping D [N·m·s/rad] (joint; derived: √2 M_ii(q0) ω).
    pub d: Option<Vec<f64>>,
}

fn build(ctx: &BuildContext) -> Result<BuiltController, SceneError> {
    let t: StiffnessTable = ctx.parse()?;
    let w = ctx.bandwidth;
    let k = ctx.task_gains("k", &t.k, || ctx.task_inertia() * (0.5 * w * w), "Λ_rr(q0) ω² / 2 (a compliance half as stiff as restoring_force's, ω = controller.bandwidth)")?;
    let d = ctx.joint_gains("d", &t.d, || ctx.joint_inertia().iter().map(|m| std::f64::consts::SQRT_2 * m * w).collect(), "√2 M_ii(q0) ω")?;
    let law = StiffnessControl::diagonal(ctx.model.clone(), ctx.task(), k, d).map_err(|e| ctx.error("k", "gains", e.to_string()))?;
    let normal = ctx.contact.map(|c| k[c.normal_row]);
    Ok(BuiltController { controller: Box::new(law), normal_stiffness: normal })
}
