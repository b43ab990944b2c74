//! `resolved_acceleration`: §9 (c) computed torque in task space,
//! ẍ* = ẍ_d + K_v ė + K_p e, q̈* = J⁺ (ẍ* − J̇ q̇), τ = M̂ q̈* + ĥ + ĝ
//! ([`mechanics::control::ResolvedAcceleration`]). Position-only: in a
//! contact task it tracks the touching point and cannot produce the target
//! force.

use mechanics::control::ResolvedAcceleration;
use serde::Deserialize;

use super::{BuildContext, BuiltController, Entry};
use crate::error::SceneError;

/// Registry line.
pub const ENTRY: Entry = Entry {
    name: "resolved_acceleration",
    section: "§9 (c)",
    summary: "resolved acceleration: τ = M̂ J⁺ (ẍ_d + Kv ė + Kp e − J̇ q̇) + ĥ + ĝ (position only)",
    joint_space: true,
    contact: true,
    force_capable: false,
    task_space: true,
    build,
};

/// `[controller.resolved_acceleration]`.
#[derive(Debug, Clone, Default, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ResolvedTable {
    /// Position gains K_p [1/s²] (task; derived: ω²).
    pub kp: Option<Vec<f64>>,
    /// Velocity gains K_v [1/s] (task; derived: 2ω).
    pub kv: Option<Vec<f64>>,
}

fn build(ctx: &BuildContext) -> Result<BuiltController, SceneError> {
    let t: ResolvedTable = ctx.parse()?;
    let w = ctx.bandwidth;
    let ones = nalgebra::Vector6::repeat(1.0);
    let kp = ctx.task_gains("kp", &t.kp, || ones * (w * w), "ω² (critically damped servo, ω = controller.bandwidth)")?;
    let kv = ctx.task_gains("kv", &t.kv, || ones * (2.0 * w), "2ω")?;
    let law = ResolvedAcceleration::new(ctx.model.clone(), ctx.task(), kp, kv).map_err(|e| ctx.error("kp", "gains", e.to_string()))?;
    Ok(BuiltController { controller: Box::new(law), normal_stiffness: None })
}
