//! `ik_joint_pd`: §9 (a) IK of the hand reference, then joint PD with gravity
//! compensation ([`mechanics::control::IkJointPd`], one damped Newton step
//! per tick). On position- or velocity-type drivers it sends the IK
//! set-point instead of a torque. Position-only: in a contact task it holds
//! the touching point and cannot produce the target force.

use mechanics::control::{IkJointPd, JointSource};
use serde::Deserialize;

use super::{BuildContext, BuiltController, Entry};
use crate::error::SceneError;

/// Registry line.
pub const ENTRY: Entry = Entry {
    name: "ik_joint_pd",
    section: "§9 (a)",
    summary: "IK of the hand reference, then joint PD + ĝ (position only)",
    joint_space: true,
    contact: true,
    force_capable: false,
    task_space: true,
    build,
};

/// `[controller.ik_joint_pd]`.
#[derive(Debug, Clone, Default, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct IkJointPdTable {
    /// Joint stiffness K_p [N·m/rad] (joint; derived: M_ii(q0) ω²).
    pub kp: Option<Vec<f64>>,
    /// Joint damping K_d [N·m·s/rad] (joint; derived: 2 M_ii(q0) ω).
    pub kd: Option<Vec<f64>>,
}

fn build(ctx: &BuildContext) -> Result<BuiltController, SceneError> {
    let t: IkJointPdTable = ctx.parse()?;
    let (m, w) = (ctx.joint_inertia(), ctx.bandwidth);
    let kp = ctx.joint_gains("kp", &t.kp, || m.iter().map(|m| m * w * w).collect(), "M_ii(q0) ω² (critically damped joint, ω = controller.bandwidth)")?;
    let kd = ctx.joint_gains("kd", &t.kd, || m.iter().map(|m| 2.0 * m * w).collect(), "2 M_ii(q0) ω")?;
    let source = JointSource::HandIk { task: ctx.task(), iterations: 1, lambda: 1e-3 };
    let law = IkJointPd::new(ctx.model.clone(), source, kp, kd)
        .map_err(|e| ctx.error("kp", "gains", e.to_string()))?
        .with_output(ctx.driver);
    Ok(BuiltController { controller: Box::new(law), normal_stiffness: None })
}
