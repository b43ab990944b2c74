//! `resolved_acceleration`: §9 (c) computed torque in task space,
//! ẍ* = ẍ_d + K_v ė + K_p e, q̈* = J⁺ (ẍ* − J̇ q̇), τ = M̂ q̈* + ĥ + ĝ
//! ([`mechanics::control::ResolvedAcceleration`]). Position-only: in a
//! contact task it tracks the touching point and cannot produce the target
//! force.
//!
//! On an arm with more joints n than task rows m the table may choose a §8.1
//! redundancy resolution, `null_space = "minimum_norm" | "joint_limits" |
//! "manipulability" | "obstacle"`: the same law with the SVD pseudo-inverse
//! and the null-space term (I − J⁺J)(k ∇H − k_null q̇)
//! ([`mechanics::control::RedundantResolvedAcceleration`], the law of the §8
//! redundancy scenes), in any joint-space or contact scene. Without it the
//! law keeps its damped least squares (λ = 1e-4 m) and null-space damping.

use mechanics::control::{RedundantResolvedAcceleration, ResolvedAcceleration};
use mechanics::redundancy::Secondary;
use nalgebra::Vector3;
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
    /// §8.1 redundancy resolution on an arm with more joints than task rows:
    /// `"minimum_norm"` (z = 0), `"joint_limits"`, `"manipulability"` or
    /// `"obstacle"` (z = k ∇H). Absent: damped least squares, no objective.
    pub null_space: Option<String>,
    /// Gain k of the objective's gradient ∇H (required by `joint_limits`,
    /// `manipulability`, `obstacle`; gives rad/s² per unit gradient).
    pub null_space_gain: Option<f64>,
    /// Null-space joint-velocity damping k_null [1/s] (default 10).
    pub null_damping: Option<f64>,
    /// `joint_limits` criterion: `"barrier"` (Zghal et al., default) or `"centering"` (Liégeois).
    pub joint_limit_criterion: Option<String>,
    /// `obstacle`: the point to keep away from, Σ0 \[m\].
    pub obstacle: Option<[f64; 3]>,
}

/// The values `null_space` takes.
pub const NULL_SPACE_NAMES: [&str; 4] = ["minimum_norm", "joint_limits", "manipulability", "obstacle"];

fn build(ctx: &BuildContext) -> Result<BuiltController, SceneError> {
    let t: ResolvedTable = ctx.parse()?;
    let w = ctx.bandwidth;
    let ones = nalgebra::Vector6::repeat(1.0);
    let kp = ctx.task_gains("kp", &t.kp, || ones * (w * w), "ω² (critically damped servo, ω = controller.bandwidth)")?;
    let kv = ctx.task_gains("kv", &t.kv, || ones * (2.0 * w), "2ω")?;
    let controller: Box<dyn mechanics::control::Controller> = match &t.null_space {
        None => Box::new(ResolvedAcceleration::new(ctx.model.clone(), ctx.task(), kp, kv).map_err(|e| ctx.error("kp", "gains", e.to_string()))?),
        Some(name) => redundant(ctx, &t, name, kp, kv)?,
    };
    Ok(BuiltController { controller, normal_stiffness: None })
}

/// The §8.1 secondary objective of `name` from the table.
fn secondary(ctx: &BuildContext, t: &ResolvedTable, name: &str) -> Result<Secondary, SceneError> {
    if !NULL_SPACE_NAMES.contains(&name) {
        return Err(ctx.error("null_space", format!("{name:?}"), format!("must be one of {NULL_SPACE_NAMES:?}")));
    }
    if name == "minimum_norm" {
        return Ok(Secondary::none());
    }
    let k = match t.null_space_gain {
        Some(k) if k.is_finite() && k > 0.0 => k,
        Some(k) => return Err(ctx.error("null_space_gain", k, "must be a finite number > 0")),
        None => return Err(ctx.error("null_space_gain", "missing", format!("null_space = {name:?} needs the gain k of z = k ∇H"))),
    };
    Ok(match name {
        "joint_limits" => {
            if ctx.model.joints().iter().any(|j| !j.limits.is_bounded()) {
                return Err(ctx.error("null_space", "\"joint_limits\"", "needs finite joint limits on every joint ([mechanism] limits, or the description's)"));
            }
            let name = t.joint_limit_criterion.as_deref().unwrap_or("barrier");
            let Some(criterion) = crate::redundancy::criterion_named(name) else {
                return Err(ctx.error("joint_limit_criterion", format!("{name:?}"), "must be \"barrier\" or \"centering\""));
            };
            Secondary::none().with_joint_limits(k, criterion)
        }
        "manipulability" => Secondary::none().with_manipulability(k),
        _ => {
            let Some(p) = t.obstacle else {
                return Err(ctx.error("obstacle", "missing", "null_space = \"obstacle\" needs the obstacle point [x, y, z] in Σ0 [m]"));
            };
            Secondary::none().with_obstacle(Vector3::from(p), k)
        }
    })
}

/// The redundant form of the law on (m task rows, n joints), for the sizes
/// of the §8 scenes and the spatial position task.
fn redundant(ctx: &BuildContext, t: &ResolvedTable, name: &str, kp: nalgebra::Vector6<f64>, kv: nalgebra::Vector6<f64>) -> Result<Box<dyn mechanics::control::Controller>, SceneError> {
    let secondary = secondary(ctx, t, name)?;
    let damping = t.null_damping.unwrap_or(10.0);
    if !(damping.is_finite() && damping >= 0.0) {
        return Err(ctx.error("null_damping", damping, "must be finite and >= 0"));
    }
    let task = ctx.task();
    let (m, n) = (task.dim(), ctx.dof());
    macro_rules! sizes {
        ($(($mm:literal, $nn:literal)),*) => {
            match (m, n) {
                $(($mm, $nn) => {
                    let mut rows = [0usize; $mm];
                    rows.copy_from_slice(task.selected());
                    let mut law = RedundantResolvedAcceleration::<$mm, $nn>::redundant(ctx.model.clone(), rows, 0.0, 0.0, damping)
                        .map_err(|e| ctx.error("null_space", format!("{name:?}"), e.to_string()))?
                        .with_secondary(secondary);
                    (law.kp, law.kv) = (kp, kv);
                    Ok(Box::new(law))
                })*
                _ => Err(ctx.error(
                    "null_space",
                    format!("{name:?}"),
                    format!("needs an arm with more joints than task rows ({m} rows, {n} joints); sizes run: 2 rows on 3–6 joints, 3 rows on 4–6, 6 rows on 7 or 8"),
                )),
            }
        };
    }
    sizes!((2, 3), (2, 4), (2, 5), (2, 6), (3, 4), (3, 5), (3, 6), (6, 7), (6, 8))
}
