//! `hybrid`: §9 (e) hybrid position/force control in the task frame: the
//! surface-normal row force-controlled (PI), the other rows by resolved
//! acceleration ([`mechanics::control::HybridControl`]). Contact tasks only.

use mechanics::control::{HybridControl, HybridGains, DEFAULT_CONTACT_THRESHOLD};
use nalgebra::{Matrix3, Vector6};
use serde::Deserialize;

use super::{BuildContext, BuiltController, Entry};
use crate::error::SceneError;

/// Registry line.
pub const ENTRY: Entry = Entry {
    name: "hybrid",
    section: "§9 (e)",
    summary: "hybrid control: normal row PI force feedback, other rows resolved acceleration",
    joint_space: false,
    contact: true,
    force_capable: true,
    task_space: true,
    build,
};

/// `[controller.hybrid]`.
#[derive(Debug, Clone, Default, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct HybridTable {
    /// Position gains K_p [1/s²] (task; derived: ω²).
    pub kp: Option<Vec<f64>>,
    /// Velocity gains K_v [1/s] (task; derived: 2ω).
    pub kv: Option<Vec<f64>>,
    /// Force P gain K_f [-] (task; derived: 0.2).
    pub kf: Option<Vec<f64>>,
    /// Force I gain K_i [1/s] (task; derived: ω).
    pub ki: Option<Vec<f64>>,
    /// Force-row velocity damping D_f [1/s] (task; derived: 10ω).
    pub df: Option<Vec<f64>>,
    /// Anti-windup bound [N·s] (default 10).
    pub integral_limit: Option<f64>,
    /// Contact gate of the force integral \[N\] (integrate only while |F| ≥ it).
    pub contact_threshold: Option<f64>,
    /// Low-pass cut-off of the force reading \[Hz\].
    pub filter_hz: Option<f64>,
}

fn build(ctx: &BuildContext) -> Result<BuiltController, SceneError> {
    let t: HybridTable = ctx.parse()?;
    let w = ctx.bandwidth;
    let one = Vector6::repeat(1.0);
    let gains = HybridGains {
        kp: ctx.task_gains("kp", &t.kp, || one * (w * w), "ω² (ω = controller.bandwidth)")?,
        kv: ctx.task_gains("kv", &t.kv, || one * (2.0 * w), "2ω")?,
        kf: ctx.task_gains("kf", &t.kf, || one * 0.2, "0.2 (proportional force feedback)")?,
        ki: ctx.task_gains("ki", &t.ki, || one * w, "ω (integral rate)")?,
        df: ctx.task_gains("df", &t.df, || one * (10.0 * w), "10ω (force-row damping)")?,
        integral_limit: t.integral_limit.unwrap_or(10.0),
        contact_threshold: t.contact_threshold.unwrap_or(DEFAULT_CONTACT_THRESHOLD),
        filter_hz: t.filter_hz,
    };
    let normal_row = ctx.contact.map_or(0, |c| c.normal_row);
    let mut rows = [true; 6];
    rows[normal_row] = false;
    let law = HybridControl::new(ctx.model.clone(), ctx.task(), Matrix3::identity(), rows, gains)
        .map_err(|e| ctx.error("kp", "gains", e.to_string()))?;
    Ok(BuiltController { controller: Box::new(law), normal_stiffness: None })
}
