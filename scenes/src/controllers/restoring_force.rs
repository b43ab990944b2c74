//! `restoring_force`: §9 (b) hand restoring force, τ = Jᵀ K_p (x_d − x)
//! − K_v q̇ + ĝ(q) ([`mechanics::control::RestoringForce`]). In a contact
//! task its set-point lies F_d / K_p,n beyond the surface, so it asks for
//! the target force through its stiffness.

use mechanics::control::RestoringForce;
use serde::Deserialize;

use super::{BuildContext, BuiltController, Entry};
use crate::error::SceneError;

/// Registry line.
pub const ENTRY: Entry = Entry {
    name: "restoring_force",
    section: "§9 (b)",
    summary: "Jᵀ hand restoring force: τ = Jᵀ Kp (x_d − x) − Kv q̇ + ĝ(q)",
    joint_space: true,
    contact: true,
    force_capable: true,
    task_space: true,
    build,
};

/// `[controller.restoring_force]`.
#[derive(Debug, Clone, Default, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RestoringTable {
    /// Task stiffness K_p [N/m; N·m/rad] (task; derived: Λ_rr(q0) ω²).
    pub kp: Option<Vec<f64>>,
    /// Joint damping K_v [N·m·s/rad] (joint; derived: 2 M_ii(q0) ω).
    pub kv: Option<Vec<f64>>,
    /// Add ĝ(q) (default true).
    pub gravity_compensation: Option<bool>,
}

fn build(ctx: &BuildContext) -> Result<BuiltController, SceneError> {
    let t: RestoringTable = ctx.parse()?;
    let w = ctx.bandwidth;
    let kp = ctx.task_gains("kp", &t.kp, || ctx.task_inertia() * (w * w), "Λ_rr(q0) ω² (task-space inertia, ω = controller.bandwidth)")?;
    let kv = ctx.joint_gains("kv", &t.kv, || ctx.joint_inertia().iter().map(|m| 2.0 * m * w).collect(), "2 M_ii(q0) ω")?;
    let law = RestoringForce::new(ctx.model.clone(), ctx.task(), kp, kv)
        .map_err(|e| ctx.error("kp", "gains", e.to_string()))?
        .with_gravity_compensation(t.gravity_compensation.unwrap_or(true));
    let normal = ctx.contact.map(|c| kp[c.normal_row]);
    Ok(BuiltController { controller: Box::new(law), normal_stiffness: normal })
}
