//! `computed_torque`: §9 (c) computed-torque control in joint space,
//! τ = M̂ (q̈_d + K_v ė + K_p e) + ĥ + ĝ (+ τ̂_f), e = q_d − q
//! ([`mechanics::control::JointComputedTorque`]).

use mechanics::control::{FrictionCompensation, JointComputedTorque};
use serde::Deserialize;

use super::{BuildContext, BuiltController, Entry};
use crate::error::SceneError;

/// Registry line.
pub const ENTRY: Entry = Entry {
    name: "computed_torque",
    section: "§9 (c)",
    summary: "computed torque in joint space: τ = M̂ (q̈_d + Kv ė + Kp e) + ĥ + ĝ",
    joint_space: true,
    contact: false,
    force_capable: false,
    task_space: false,
    build,
};

/// `[controller.computed_torque]`.
#[derive(Debug, Clone, Default, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ComputedTorqueTable {
    /// Position gains K_p per joint [1/s²] (derived: ω²).
    pub kp: Option<Vec<f64>>,
    /// Velocity gains K_v per joint [1/s] (derived: 2ω).
    pub kv: Option<Vec<f64>>,
    /// Friction compensation τ̂_f: `"off"` (default), `"sensed"` (at the
    /// sensed q̇) or `"reference"` (at q̇_d, feed-forward).
    pub friction_compensation: Option<String>,
}

fn build(ctx: &BuildContext) -> Result<BuiltController, SceneError> {
    let t: ComputedTorqueTable = ctx.parse()?;
    let (n, w) = (ctx.dof(), ctx.bandwidth);
    let kp = ctx.joint_gains("kp", &t.kp, || vec![w * w; n], "ω² (critically damped servo, ω = controller.bandwidth)")?;
    let kv = ctx.joint_gains("kv", &t.kv, || vec![2.0 * w; n], "2ω")?;
    let friction = match t.friction_compensation.as_deref() {
        None | Some("off") => FrictionCompensation::Off,
        Some("sensed") => FrictionCompensation::Sensed,
        Some("reference") => FrictionCompensation::Reference,
        Some(other) => return Err(ctx.error("friction_compensation", format!("{other:?}"), "one of off, sensed, reference")),
    };
    let law = JointComputedTorque::new(ctx.model.clone(), kp, kv).map_err(|e| ctx.error("kp", "gains", e.to_string()))?;
    Ok(BuiltController { controller: Box::new(law.with_friction(friction)), normal_stiffness: None })
}
