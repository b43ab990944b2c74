//! `pd`: joint PD with gravity compensation,
//! τ = K_p (q_d − q) + K_d (q̇_d − q̇) + ĝ(q)
//! (§9 (a) without the IK: the joint reference is the set-point;
//! [`mechanics::control::IkJointPd`] with [`JointSource::Joint`]). On
//! position- or velocity-type drivers the law sends q_d (or q̇_d + k (q_d − q)).

use mechanics::control::{IkJointPd, JointSource};
use serde::Deserialize;

use super::{BuildContext, BuiltController, Entry};
use crate::error::SceneError;

/// Registry line.
pub const ENTRY: Entry = Entry {
    name: "pd",
    section: "§9 (a)",
    summary: "joint PD + gravity compensation: τ = Kp e + Kd ė + ĝ(q)",
    joint_space: true,
    contact: false,
    force_capable: false,
    task_space: false,
    build,
};

/// `[controller.pd]`.
#[derive(Debug, Clone, Default, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PdGravityTable {
    /// Joint stiffness K_p [N·m/rad] (derived: M_ii(q0) ω²).
    pub kp: Option<Vec<f64>>,
    /// Joint damping K_d [N·m·s/rad] (derived: 2 M_ii(q0) ω).
    pub kd: Option<Vec<f64>>,
    /// Add the model's gravity torque ĝ(q) (default true).
    pub gravity_compensation: Option<bool>,
}

fn build(ctx: &BuildContext) -> Result<BuiltController, SceneError> {
    let t: PdGravityTable = ctx.parse()?;
    let (m, w) = (ctx.joint_inertia(), ctx.bandwidth);
    let kp = ctx.joint_gains("kp", &t.kp, || m.iter().map(|m| m * w * w).collect(), "M_ii(q0) ω² (critically damped joint, ω = controller.bandwidth)")?;
    let kd = ctx.joint_gains("kd", &t.kd, || m.iter().map(|m| 2.0 * m * w).collect(), "2 M_ii(q0) ω")?;
    let mut law = IkJointPd::new(ctx.model.clone(), JointSource::Joint, kp, kd)
        .map_err(|e| ctx.error("kp", "gains", e.to_string()))?
        .with_output(ctx.driver);
    law.gravity_compensation = t.gravity_compensation.unwrap_or(true);
    Ok(BuiltController { controller: Box::new(law), normal_stiffness: None })
}
