//! §8 redundancy scenes (issue 9 items 2 and 4): one hand task, several
//! redundancy resolutions side by side, each driving the rapier twin of a
//! redundant arm in closed loop.
//!
//! A redundancy scene is a serial-arm scene (`[mechanism] kind = "serial"`:
//! a builtin, a DH table or a URDF, with `limits`) whose `[task]` is a hand
//! path, `kind = "line"` (optionally with a rotation) or `"circle"`, timed
//! by a quintic blend (a `mechanics::trajectory::HandPath`, [`hand_path`]);
//! `[controller] kind = "resolved_acceleration"` with its task gains; and
//! `[redundancy]`, the null-space resolutions to compare and their objective
//! gains (see `scenes/catalog/planar_rrr_redundancy.toml`). The task rows
//! follow from the arm ([`task_rows`]): the hand position (v_x, v_y) for a
//! planar arm whose joints all turn about Σ0's z axis (SPEC §8 "3-DOF planar
//! arm on a 2-D task"), else the full hand pose [v; ω] ("7-DOF arm on a 6-D
//! task"); the arm must have more joints than task rows.
//!
//! Every variant runs the same §8.2 resolved-acceleration law, the registry's
//! `resolved_acceleration` (`mechanics/src/control/resolved_acceleration.rs`) with the SVD
//! pseudo-inverse and secondary objectives plugged in
//! ([`mechanics::control::RedundantResolvedAcceleration`]):
//! q̈ = J⁺(ẍ_d + K_v ė + K_p e − J̇q̇) + (I − J⁺J)(z − k_null q̇),
//! τ = M(q)q̈ + h + g (RNEA), applied to the simulated arm; only the
//! null-space term z = k ∇H differs ([`Variant`]):
//! none (z = 0, the minimum-norm resolution), joint-limit avoidance, the
//! manipulability gradient, or the distance from an obstacle point.
//!
//! Per control tick the state at the start of the tick is logged: hand
//! position error ‖p_d − p‖ \[m\] (and orientation error ‖rotvec(R_d Rᵀ)‖ \[rad\]
//! for the 6-D task), the smallest joint margin (distance to the nearer limit
//! as a fraction of the range; negative beyond a limit — the twin has no limit
//! stops, so an overrun shows as a negative margin), the task manipulability
//! w = √det(J_t J_tᵀ) and the obstacle distance \[m\] (nearest link-skeleton
//! point, as [`mechanics::redundancy::nearest_link_point`]). The per-tick
//! control-and-log stage ([`VariantLaw::tick`]) allocates nothing (tested):
//! series and the link poses of the frames to draw are reserved up front and
//! frames are rendered after the simulation. (rapier's own multibody step does
//! allocate a few small buffers per step.)
//!
//! Outputs under `<out>/<scene>/` (staged, renamed when complete):
//! `<variant>/log.csv` and `<variant>/frames/NNNNNN.png`; `strip.png` (one
//! row per variant, [`RedundancyOutput::strip_frames`] instants, each panel
//! labelled with the variant and the time); `plots/{joint_margin,
//! manipulability, hand_error, obstacle_distance}.{png,svg}` (one line per
//! variant); `table.{md,csv,json}` (a row of [`VariantFigures`] per variant);
//! `summary.json` (figures and checks; the checks gate the exit status).

use std::fmt::Write as _;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

use mechanics::chain::{JointKind, Model};
use mechanics::control::{RedundantResolvedAcceleration, SensedState};
use mechanics::dynamics::data::DynamicsData;
use mechanics::dynamics::Dynamics;
use mechanics::energy::{total_energy, EnergyWork};
use mechanics::redundancy::{nearest_link_point, JointLimitCriterion, PinvOptions, Secondary};
use mechanics::trajectory::{HandPath, HandReference, Timing};
use mechanics::transforms::{pose_error, rot_from_angle_axis, Transform};
use nalgebra::{Isometry3, Point3, Unit, Vector3, Vector6};
use renders::image::RgbaImage;
use renders::{Bounds, Camera, Color, DrawList, Material, View};
use serde::{Deserialize, Serialize};
use sim::builder::BuiltArm;
use sim::{ArmSpec, ArmWorld, Rig, StepOptions};

use crate::contact::RUN_COLORS;
use crate::draw;
use crate::error::{SceneError, SceneFile};
use crate::output::{indexed, io_err, write_atomic, LogFile, Staging};
use crate::runner::{CheckResult, FrameRenderer};

/// Names a scene may list in `redundancy.variants`, in the order of [`Variant`].
pub const VARIANT_NAMES: [&str; 4] = ["none", "joint_limits", "manipulability", "obstacle"];

/// `[task] kind` values of a redundancy scene (a hand path; the serial
/// contact tasks are `press`, `slide` and `guarded`).
pub const HAND_PATH_TASKS: [&str; 2] = ["line", "circle"];

/// The (task rows, joints) sizes a redundancy scene runs: the planar hand
/// position (2 rows) on 3 to 6 joints, the hand pose (6 rows) on 7 or 8.
pub const SIZES: [(usize, usize); 6] = [(2, 3), (2, 4), (2, 5), (2, 6), (6, 7), (6, 8)];

/// §8.1 one redundancy resolution: which secondary objective H(q) the null
/// space maximises (z = k ∇H; the task part is the same for all).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Variant {
    /// z = 0: the minimum-norm (plain pseudo-inverse) resolution.
    None,
    /// Joint-limit avoidance ([`mechanics::redundancy::joint_limit_barrier`]
    /// or [`mechanics::redundancy::joint_centering`]).
    JointLimits,
    /// Manipulability maximisation ([`mechanics::redundancy::manipulability_gradient`]).
    Manipulability,
    /// Obstacle avoidance ([`mechanics::redundancy::obstacle_distance_gradient`]).
    Obstacle,
}

impl Variant {
    /// The variant called `name` (one of [`VARIANT_NAMES`]).
    pub fn from_name(name: &str) -> Option<Variant> {
        Some(match name {
            "none" => Variant::None,
            "joint_limits" => Variant::JointLimits,
            "manipulability" => Variant::Manipulability,
            "obstacle" => Variant::Obstacle,
            _ => return None,
        })
    }

    /// Its scene-file name.
    pub fn name(self) -> &'static str {
        VARIANT_NAMES[self as usize]
    }
}

/// A redundancy scene file: a serial arm, a hand-path `[task]`, the
/// resolved-acceleration `[controller]` and the `[redundancy]` resolutions.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RedundancyScene {
    /// Scene name (output folder `<out>/<name>/`).
    pub name: String,
    /// Title of its frames and report row (default: the name made readable,
    /// [`crate::draw::humanise`]: `rr_press_wall` → "RR press wall").
    #[serde(default)]
    pub title: Option<String>,
    /// One line for `mechlab list`.
    #[serde(default)]
    pub description: String,
    /// Labels for `mechlab run --tag T` (optional, e.g. `tags = ["contact", "fast"]`).
    #[serde(default)]
    pub tags: Vec<String>,
    /// The redundant arm (`kind = "serial"`), its joint limits and link radius.
    pub mechanism: crate::scene::Mechanism,
    /// The start configuration.
    pub initial: crate::scene::Initial,
    /// The hand task (same for every variant).
    pub task: HandTask,
    /// The law and its task gains.
    pub controller: RedundancyController,
    /// The null-space resolutions to compare and their objective gains.
    pub redundancy: Resolution,
    /// Rates and duration.
    pub simulation: crate::scene::StepSimulation,
    /// §1 driver amplifiers, D/A and encoders of the arm's joints
    /// ([`crate::hardware`]; absent: ideal parts). The law sees the encoder
    /// readings; guards, figures and `log.csv` use the true state
    /// ([`VariantLaw::tick_sensed`]).
    #[serde(default)]
    pub hardware: crate::hardware::Hardware,
    /// `[safety]`: §1 abnormal-stop limits of the arm's joints (as in a
    /// joint-space scene); a stop cuts the drivers and ends that variant's
    /// run [`crate::loops::STOP_COAST`] later, and
    /// `checks.max_abnormal_stops` (default 0) fails it.
    #[serde(default)]
    pub safety: Option<crate::scene::Safety>,
    /// Frames and the strip.
    #[serde(default)]
    pub output: RedundancyOutput,
    /// Thresholds (pass/fail lines).
    #[serde(default)]
    pub checks: RedundancyChecks,
    /// The file it was read from.
    #[serde(skip)]
    pub path: PathBuf,
}

/// `[controller]` of a redundancy scene: the §8.2 resolved-acceleration law
/// (the registry's `resolved_acceleration`, with the SVD pseudo-inverse and
/// the null-space term of each resolution) and its task gains.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RedundancyController {
    /// `"resolved_acceleration"` (the one law with a null-space term).
    pub kind: String,
    /// `[controller.resolved_acceleration]`: K_p [1/s²] and K_v [1/s], one
    /// value for every task row or one per row; absent: ω², 2ω with
    /// ω = [`crate::controllers::DEFAULT_BANDWIDTH`] (critically damped).
    #[serde(default)]
    pub resolved_acceleration: crate::controllers::ResolvedTable,
}

/// Shape of the hand path.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum TaskKind {
    /// Straight line p(s) = p₀ + s Δp with the orientation turned about one
    /// fixed axis to Rot(r) R₀ (rotation vector r about base axes, |r| < π),
    /// s = quintic(t / move_time) ([`hand_path`]).
    Line,
    /// One turn about the centre p₀ + c (c = `centre_offset`) in the plane
    /// normal to `normal`, phase 2π·quintic(t / move_time), orientation held.
    Circle,
}

/// `[task]`: the hand task, relative to the start hand pose T_e(q₀) (Σ0 axes).
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct HandTask {
    /// Line or circle.
    pub kind: TaskKind,
    /// Line: hand displacement Δp over the move \[m\], Σ0.
    pub displacement: Option<[f64; 3]>,
    /// Line: orientation change as a rotation vector r \[rad\] about Σ0 axes,
    /// |r| < π (R_d turns from R₀ to Rot(r) R₀ about one fixed axis; ignored
    /// by planar tasks). Default zero.
    pub rotation: Option<[f64; 3]>,
    /// Circle: centre relative to the start hand point \[m\], Σ0.
    pub centre_offset: Option<[f64; 3]>,
    /// Circle: plane normal (Σ0; default z, the plane of a planar arm).
    pub normal: Option<[f64; 3]>,
    /// Duration of the move \[s\]; after it the hand holds the final pose.
    pub move_time: f64,
}

/// `[redundancy]`: the null-space resolutions to compare and their gains.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Resolution {
    /// Variants to run, by name (see [`VARIANT_NAMES`]), in display order.
    pub variants: Vec<String>,
    /// Null-space joint-velocity damping k_null [1/s] (every variant).
    pub null_damping: f64,
    /// Gain of the joint-limit gradient (gives rad/s²).
    #[serde(default)]
    pub joint_limit_gain: f64,
    /// `barrier` (Zghal et al., default) or `centering` (Liégeois).
    #[serde(default = "default_criterion")]
    pub joint_limit_criterion: String,
    /// Gain of the manipulability gradient ∇w.
    #[serde(default)]
    pub manipulability_gain: f64,
    /// Obstacle point, Σ0 \[m\] (its distance is logged for every variant).
    pub obstacle: Option<[f64; 3]>,
    /// Gain of the obstacle-distance gradient ∇d [1/(m·s²)·m].
    #[serde(default)]
    pub obstacle_gain: f64,
    /// σ_min below which the pseudo-inverse is damped (0: never), m/rad.
    #[serde(default = "default_damping_threshold")]
    pub damping_threshold: f64,
    /// Damping λ reached at σ_min = 0, m/rad.
    #[serde(default = "default_max_damping")]
    pub max_damping: f64,
}

/// The §8.1 joint-limit criterion a scene names: `"barrier"` (Zghal et al.)
/// or `"centering"` (Liégeois); `None` for any other name.
pub fn criterion_named(name: &str) -> Option<JointLimitCriterion> {
    match name {
        "barrier" => Some(JointLimitCriterion::Barrier),
        "centering" => Some(JointLimitCriterion::Centering),
        _ => None,
    }
}

fn default_criterion() -> String {
    "barrier".into()
}
fn default_damping_threshold() -> f64 {
    PinvOptions::default().damping_threshold
}
fn default_max_damping() -> f64 {
    PinvOptions::default().max_damping
}

/// `[output]`: per-variant frames and the strip.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RedundancyOutput {
    /// Frames per second of simulated time per variant (0: none, strip only).
    #[serde(default = "default_frame_rate")]
    pub frame_rate: f64,
    /// Frame width \[px\] (strip panels are half of it).
    #[serde(default = "default_width")]
    pub width: u32,
    /// Frame height \[px\].
    #[serde(default = "default_height")]
    pub height: u32,
    /// Instants per strip row (evenly spaced over the move, ≥ 2).
    #[serde(default = "default_strip_frames")]
    pub strip_frames: usize,
}

fn default_frame_rate() -> f64 {
    5.0
}
fn default_width() -> u32 {
    1920
}
fn default_height() -> u32 {
    1080
}
fn default_strip_frames() -> usize {
    4
}

impl Default for RedundancyOutput {
    fn default() -> Self {
        RedundancyOutput {
            frame_rate: default_frame_rate(),
            width: default_width(),
            height: default_height(),
            strip_frames: default_strip_frames(),
        }
    }
}

/// `[checks]`: each present threshold is a pass/fail line in `summary.json`.
#[derive(Debug, Clone, Default, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RedundancyChecks {
    /// Upper bound on every variant's max hand position error \[m\].
    pub max_hand_error: Option<f64>,
    /// Upper bound on every variant's max hand orientation error \[rad\] (6-D tasks).
    pub max_orientation_error: Option<f64>,
    /// Lower bound on the `joint_limits` variant's min joint margin (fraction of range).
    pub min_joint_margin: Option<f64>,
    /// Upper bound on the `none` variant's min joint margin: the task must
    /// drive the plain resolution to (or past) a limit for the comparison to mean something.
    pub max_none_joint_margin: Option<f64>,
    /// Lower bound on min w(`manipulability`) / min w(`none`) along the task.
    pub min_manipulability_ratio: Option<f64>,
    /// Lower bound on the `obstacle` variant's min obstacle distance \[m\].
    pub min_obstacle_distance: Option<f64>,
    /// With `[safety]`: most abnormal stops allowed in each variant's run
    /// (default 0: a stop fails the run).
    pub max_abnormal_stops: Option<f64>,
}

/// Figures of one variant's run (a row of `table.*`).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct VariantFigures {
    /// Variant name.
    pub variant: String,
    /// Smallest joint margin over joints and time, fraction of the range
    /// (negative: beyond a limit).
    pub min_joint_margin: f64,
    /// The joint (1-based) where it occurred.
    pub min_margin_joint: usize,
    /// Its time \[s\].
    pub min_margin_time: f64,
    /// Smallest task manipulability w = σ₁⋯σ_m along the run (m² for the
    /// planar position task; m³ for the 6×7 pose Jacobian, rows [v; ω]).
    pub min_manipulability: f64,
    /// Largest hand position error ‖p_d − p‖ \[m\].
    pub max_hand_error: f64,
    /// RMS hand position error \[m\].
    pub rms_hand_error: f64,
    /// Largest hand orientation error \[rad\] (6-D tasks only).
    pub max_orientation_error: Option<f64>,
    /// Smallest obstacle distance \[m\] (scenes with an obstacle point).
    pub min_obstacle_distance: Option<f64>,
    /// Effort ∫ τᵀτ dt \[N²m²s\].
    pub effort: f64,
    /// The abnormal stops of `[safety]` in this variant's run (absent when
    /// none); the run ends [`crate::loops::STOP_COAST`] after the first, and
    /// the figures above are then NaN (the task was not finished).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub stop_events: Vec<crate::contact::StopRecord>,
}

/// `table.json`.
#[derive(Debug, Clone, Serialize)]
pub struct RedundancyTable {
    /// Scene name.
    pub scene: String,
    /// Arm.
    pub arm: String,
    /// Task rows ([v_x, v_y] or [v; ω]).
    pub task_rows: Vec<usize>,
    /// One row per variant, in the scene's order.
    pub rows: Vec<VariantFigures>,
}

/// `summary.json` of a redundancy scene.
#[derive(Debug, Clone, Serialize)]
pub struct RedundancySummary {
    /// Scene name.
    pub scene: String,
    /// Simulated time per variant \[s\].
    pub duration: f64,
    /// Frames written (all variants).
    pub frames: usize,
    /// The comparison.
    pub table: RedundancyTable,
    /// Model changes the engine needed (applied to the analytic side too).
    pub adjustments: Vec<String>,
    /// Every check.
    pub checks: Vec<CheckResult>,
    /// True when every check passed.
    pub passed: bool,
    /// Output folder (not serialised).
    #[serde(skip)]
    pub out_dir: PathBuf,
}

impl SceneFile for RedundancyScene {
    fn set_path(&mut self, path: &Path) {
        self.path = path.into();
    }

    fn name(&self) -> &str {
        &self.name
    }

    fn check(&self) -> Result<(), SceneError> {
        self.validate()
    }
}

impl RedundancyScene {
    fn invalid(&self, field: &str, value: impl std::fmt::Display, rule: impl Into<String>) -> SceneError {
        SceneError::invalid(&self.path, field, value, rule)
    }

    /// The variants, parsed (validated at load).
    pub fn variants(&self) -> Vec<Variant> {
        self.redundancy.variants.iter().filter_map(|v| Variant::from_name(v)).collect()
    }

    /// The arm model: `[mechanism]` with its `limits`.
    pub fn model(&self) -> Result<Model, SceneError> {
        self.model_import().map(|(m, _)| m)
    }

    /// The arm model and the notes on its import (URDF warnings, locked joints).
    pub fn model_import(&self) -> Result<(Model, Vec<String>), SceneError> {
        self.mechanism.import(&self.path)
    }

    /// The task rows on the arm at q(0) ([`task_rows`]).
    pub fn rows(&self, model: &Model) -> Result<Vec<usize>, SceneError> {
        task_rows(model, &self.initial.q).map_err(|source| SceneError::Model { scene: self.name.clone(), source })
    }

    /// The task gains (K_p [1/s²], K_v [1/s]) as [`TaskSpace`] diagonals for
    /// the task `rows`: one value on every row, or one per row.
    ///
    /// [`TaskSpace`]: mechanics::control::TaskSpace
    pub fn gains(&self, rows: &[usize]) -> (Vector6<f64>, Vector6<f64>) {
        let w = crate::controllers::DEFAULT_BANDWIDTH;
        let t = &self.controller.resolved_acceleration;
        let diag = |v: &Option<Vec<f64>>, default: f64| crate::controllers::task_diagonal(rows, v.as_deref().unwrap_or(&[default]));
        (diag(&t.kp, w * w), diag(&t.kv, 2.0 * w))
    }

    fn criterion(&self) -> JointLimitCriterion {
        criterion_named(&self.redundancy.joint_limit_criterion).unwrap_or_default()
    }

    /// The secondary objectives of `variant` (§8.1).
    pub fn secondary(&self, variant: Variant) -> Secondary {
        let r = &self.redundancy;
        let mut s = Secondary::none();
        match variant {
            Variant::None => {}
            Variant::JointLimits => s = s.with_joint_limits(r.joint_limit_gain, self.criterion()),
            Variant::Manipulability => s = s.with_manipulability(r.manipulability_gain),
            Variant::Obstacle => {
                if let Some(p) = r.obstacle {
                    s = s.with_obstacle(Vector3::from(p), r.obstacle_gain);
                }
            }
        }
        s
    }

    /// The §1 hardware chain of the arm `model`'s joints: `[hardware]` with
    /// the abnormal stop of `[safety]` (errors name `hardware.<key>` or `safety.<key>`).
    pub fn chain(&self, model: &Model) -> Result<crate::hardware::Chain, SceneError> {
        let ranges = crate::hardware::joint_ranges(model);
        let joints = crate::hardware::ActuatedJoints { ranges: &ranges, no_ranges: crate::scene::NO_JOINT_LIMITS, no_hand_force: None };
        self.hardware.chain(&self.path, self.safety.as_ref(), &joints)
    }

    fn validate(&self) -> Result<(), SceneError> {
        let pos = |f: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(self.invalid(f, v, "must be a finite number > 0"))
            }
        };
        let non_neg = |f: &str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(self.invalid(f, v, "must be a finite number >= 0"))
            }
        };
        crate::error::check_name(&self.path, &self.name)?;
        if self.mechanism.kind != "serial" {
            return Err(self.invalid("mechanism.kind", format!("{:?}", self.mechanism.kind), "a redundancy scene drives a serial arm: kind = \"serial\""));
        }
        if self.controller.kind != "resolved_acceleration" {
            return Err(self.invalid(
                "controller.kind",
                format!("{:?}", self.controller.kind),
                "the [redundancy] resolutions are null-space terms of the resolved-acceleration law: kind = \"resolved_acceleration\"",
            ));
        }
        non_neg("mechanism.link_radius", self.mechanism.link_radius)?;
        let model = self.model()?;
        let n = model.dof();
        self.chain(&model)?;
        crate::hardware::check_stop_limit(&self.path, self.safety.as_ref(), self.checks.max_abnormal_stops)?;
        let q0 = &self.initial.q;
        if q0.len() != n || q0.iter().any(|v| !v.is_finite()) {
            return Err(self.invalid("initial.q", format!("{q0:?}"), format!("{n} finite joint values [rad or m]")));
        }
        if let Some(qd) = &self.initial.qd {
            if qd.len() != n || qd.iter().any(|v| !v.is_finite()) {
                return Err(self.invalid("initial.qd", format!("{qd:?}"), format!("{n} finite joint rates [rad/s or m/s]")));
            }
        }
        crate::error::check_within_limits(&self.path, "initial.q", q0, &model)?;
        let rows = self.rows(&model)?;
        let m = rows.len();
        let task = if m == 2 { "the planar hand position (v_x, v_y)" } else { "the hand pose [v; ω]" };
        if n <= m {
            return Err(self.invalid(
                "mechanism",
                model.name(),
                format!("{n} joints on a {m}-row task ({task}) leave no null space: a redundancy scene needs more joints than task rows"),
            ));
        }
        if !SIZES.contains(&(m, n)) {
            let sizes: Vec<String> = SIZES.iter().map(|(m, n)| format!("{n} joints on {m} rows")).collect();
            return Err(self.invalid("mechanism", model.name(), format!("{n} joints on {task}: a redundancy scene runs {}", sizes.join(", "))));
        }
        for (key, v, strict) in [("kp", &self.controller.resolved_acceleration.kp, true), ("kv", &self.controller.resolved_acceleration.kv, false)] {
            let Some(v) = v else { continue };
            let field = format!("controller.resolved_acceleration.{key}");
            if v.len() != 1 && v.len() != m {
                return Err(self.invalid(&field, format!("{v:?}"), format!("one value for every task row or {m}, one per row")));
            }
            for &x in v {
                if strict { pos(&field, x)? } else { non_neg(&field, x)? }
            }
        }
        // Task.
        let t = &self.task;
        pos("task.move_time", t.move_time)?;
        let finite3 = |f: &str, v: &Option<[f64; 3]>| match v {
            Some(a) if a.iter().any(|x| !x.is_finite()) => Err(self.invalid(f, format!("{a:?}"), "three finite numbers")),
            _ => Ok(()),
        };
        finite3("task.displacement", &t.displacement)?;
        finite3("task.rotation", &t.rotation)?;
        finite3("task.centre_offset", &t.centre_offset)?;
        finite3("task.normal", &t.normal)?;
        match t.kind {
            TaskKind::Line => {
                if t.displacement.is_none() && t.rotation.is_none() {
                    return Err(self.invalid("task.displacement", "missing", "a line needs a displacement [m] (and/or a rotation [rad])"));
                }
                if t.centre_offset.is_some() || t.normal.is_some() {
                    return Err(self.invalid("task.centre_offset", "set", "only for kind = \"circle\""));
                }
                if let Some(r) = t.rotation.filter(|r| Vector3::from(*r).norm() >= std::f64::consts::PI) {
                    return Err(self.invalid("task.rotation", format!("{r:?}"), "a line turns about one axis the short way: the rotation vector's norm must be < π rad"));
                }
            }
            TaskKind::Circle => {
                let c = t.centre_offset.ok_or_else(|| self.invalid("task.centre_offset", "missing", "a circle needs its centre relative to the start hand point [m]"))?;
                let nrm = Vector3::from(t.normal.unwrap_or([0.0, 0.0, 1.0]));
                if nrm.norm() < 1e-9 {
                    return Err(self.invalid("task.normal", format!("{:?}", t.normal), "a non-zero plane normal"));
                }
                if Vector3::from(c).cross(&nrm.normalize()).norm() < 1e-6 {
                    return Err(self.invalid("task.centre_offset", format!("{c:?}"), "must have a component in the circle's plane (radius > 0)"));
                }
                if t.displacement.is_some() || t.rotation.is_some() {
                    return Err(self.invalid("task.displacement", "set", "only for kind = \"line\""));
                }
            }
        }
        // Resolution.
        let r = &self.redundancy;
        if r.variants.is_empty() {
            return Err(self.invalid("redundancy.variants", "[]", format!("name one or more of: {}", VARIANT_NAMES.join(", "))));
        }
        for (i, v) in r.variants.iter().enumerate() {
            let field = format!("redundancy.variants[{i}]");
            if Variant::from_name(v).is_none() {
                return Err(self.invalid(&field, format!("{v:?}"), format!("unknown variant; one of: {}", VARIANT_NAMES.join(", "))));
            }
            if r.variants[..i].contains(v) {
                return Err(self.invalid(&field, format!("{v:?}"), "listed twice"));
            }
        }
        non_neg("redundancy.null_damping", r.null_damping)?;
        non_neg("redundancy.damping_threshold", r.damping_threshold)?;
        non_neg("redundancy.max_damping", r.max_damping)?;
        if criterion_named(&r.joint_limit_criterion).is_none() {
            return Err(self.invalid("redundancy.joint_limit_criterion", format!("{:?}", r.joint_limit_criterion), "\"barrier\" or \"centering\""));
        }
        finite3("redundancy.obstacle", &r.obstacle)?;
        let vs = self.variants();
        if vs.contains(&Variant::JointLimits) {
            pos("redundancy.joint_limit_gain", r.joint_limit_gain)?;
            if model.joints().iter().any(|j| !j.limits.is_bounded()) {
                return Err(self.invalid("mechanism.limits", "missing", "the joint_limits variant needs finite limits on every joint"));
            }
        }
        if vs.contains(&Variant::Manipulability) {
            pos("redundancy.manipulability_gain", r.manipulability_gain)?;
        }
        if vs.contains(&Variant::Obstacle) {
            if r.obstacle.is_none() {
                return Err(self.invalid("redundancy.obstacle", "missing", "the obstacle variant needs an obstacle point [x, y, z] [m]"));
            }
            pos("redundancy.obstacle_gain", r.obstacle_gain)?;
        }
        // Simulation and output.
        self.simulation.check(&self.path, crate::error::MAX_SUBSTEPS)?;
        if self.simulation.duration < t.move_time {
            return Err(self.invalid("simulation.duration", self.simulation.duration, format!("must cover task.move_time = {}", t.move_time)));
        }
        non_neg("output.frame_rate", self.output.frame_rate)?;
        if self.output.width < 32 || self.output.height < 32 {
            return Err(self.invalid("output.width", format!("{}x{}", self.output.width, self.output.height), "at least 32x32 px"));
        }
        crate::error::check_output(&self.path, self.output.frame_rate, self.output.width, self.output.height, self.simulation.duration)?;
        if self.output.strip_frames < 2 || self.output.strip_frames > 64 {
            return Err(self.invalid("output.strip_frames", self.output.strip_frames, "must be in 2..=64"));
        }
        // Checks must refer to variants that run.
        let c = &self.checks;
        for (field, set, needs) in [
            ("checks.min_joint_margin", c.min_joint_margin.is_some(), Variant::JointLimits),
            ("checks.max_none_joint_margin", c.max_none_joint_margin.is_some(), Variant::None),
            ("checks.min_manipulability_ratio", c.min_manipulability_ratio.is_some(), Variant::Manipulability),
            ("checks.min_manipulability_ratio", c.min_manipulability_ratio.is_some(), Variant::None),
            ("checks.min_obstacle_distance", c.min_obstacle_distance.is_some(), Variant::Obstacle),
        ] {
            if set && !vs.contains(&needs) {
                return Err(self.invalid(field, "set", format!("needs the {:?} variant in redundancy.variants", needs.name())));
            }
        }
        if c.max_orientation_error.is_some() && m != 6 {
            return Err(self.invalid("checks.max_orientation_error", "set", "only for a 6-D (pose) task"));
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------
// The hand task.
// ---------------------------------------------------------------------------

/// §9 the hand task as a [`HandPath`] from the start hand pose `start` (Σ0):
/// one rest-to-rest segment of `move_time` on the quintic time scaling
/// ([`Timing::Quintic`]) — a line to (p₀ + Δp, Rot(r) R₀), turning about one
/// fixed axis, or one full turn (2π) about p₀ + c right-handedly about
/// `normal` with the orientation held — then the end pose held. Errors as
/// [`HandPath::line_to`] and [`HandPath::circle`] (a circle needs a start
/// point off its axis).
pub fn hand_path(task: &HandTask, start: &Transform) -> Result<HandPath, mechanics::ModelError> {
    let path = HandPath::starting_at(start);
    let timing = Timing::Quintic(task.move_time);
    match task.kind {
        TaskKind::Line => {
            let r = Vector3::from(task.rotation.unwrap_or([0.0; 3]));
            let angle = r.norm();
            let rot = if angle > 0.0 { rot_from_angle_axis(&Unit::new_normalize(r), angle) * start.rot } else { start.rot };
            let p = start.pos + Vector3::from(task.displacement.unwrap_or([0.0; 3]));
            path.line_to(&Transform::new(rot, p), timing)
        }
        TaskKind::Circle => {
            let centre = start.pos + Vector3::from(task.centre_offset.unwrap_or([0.0; 3]));
            let normal = Vector3::from(task.normal.unwrap_or([0.0, 0.0, 1.0]));
            path.circle(centre, normal, std::f64::consts::TAU, timing)
        }
    }
}

// ---------------------------------------------------------------------------
// One variant in the sim.
// ---------------------------------------------------------------------------

/// Smallest joint margin at q: min over joints of
/// min(q − lower, upper − q) / (upper − lower) (negative beyond a limit), and
/// the joint (0-based). Joints without finite limits are skipped (margin +∞).
pub fn joint_margin(model: &Model, q: &[f64]) -> (f64, usize) {
    let mut best = (f64::INFINITY, 0);
    for (i, (j, &qi)) in model.joints().iter().zip(q).enumerate() {
        let (lo, hi) = (j.limits.lower, j.limits.upper);
        if !(lo.is_finite() && hi.is_finite()) || hi <= lo {
            continue;
        }
        let m = (qi - lo).min(hi - qi) / (hi - lo);
        if m < best.0 {
            best = (m, i);
        }
    }
    best
}

/// The task rows of [v; ω] a redundancy scene controls on `model`
/// (§8.1): (v_x, v_y), the hand position in Σ0's x–y plane, when every joint
/// is revolute about an axis parallel to Σ0's z at `q` — a planar arm,
/// which can neither lift the hand out of that plane nor tilt it — else all
/// six, the hand pose.
pub fn task_rows(model: &Model, q: &[f64]) -> Result<Vec<usize>, mechanics::ModelError> {
    let planar = model.joints().iter().all(|j| j.kind == JointKind::Revolute) && crate::controllers::is_planar(model, q)?;
    Ok(if planar { vec![0, 1] } else { (0..6).collect() })
}

/// Plotted series of one variant: one entry every `stride` ticks
/// ([`crate::guard::plot_stride`]; the full-rate record is its `log.csv`,
/// streamed as the run goes).
#[derive(Debug, Clone)]
pub struct VariantLog {
    /// Control ticks between entries.
    pub stride: usize,
    /// Time \[s\].
    pub t: Vec<f64>,
    /// Min joint margin (fraction of range).
    pub margin: Vec<f64>,
    /// Task manipulability w.
    pub manipulability: Vec<f64>,
    /// Hand position error \[m\].
    pub hand_error: Vec<f64>,
    /// Hand orientation error \[rad\] (6-D tasks; empty otherwise).
    pub orientation_error: Vec<f64>,
    /// Obstacle distance \[m\] (empty without an obstacle).
    pub obstacle: Vec<f64>,
}

/// What one variant's run produced.
#[derive(Debug, Clone)]
pub struct VariantRun {
    /// The variant.
    pub variant: Variant,
    /// Its figures.
    pub figures: VariantFigures,
    /// Its series.
    pub log: VariantLog,
    /// Ticks at which link poses were recorded (frames and strip), ascending.
    pub recorded_ticks: Vec<usize>,
    /// Min joint margin (fraction of range) at those ticks.
    pub recorded_margin: Vec<f64>,
    /// Link poses (engine, world) at those ticks, n per tick, flattened.
    pub poses: Vec<Isometry3<f64>>,
    /// Hand pose (engine) at those ticks.
    pub hands: Vec<Isometry3<f64>>,
}

/// The control-and-log stage of one variant's closed loop (M task rows, N
/// joints): at each tick, from the sensed (q, q̇), the resolved-acceleration
/// torque and one row of figures. Buffers are reserved for a given number of
/// ticks at construction; [`VariantLaw::tick`] allocates nothing within them.
#[derive(Debug, Clone)]
pub struct VariantLaw<const M: usize, const N: usize> {
    /// The variant.
    pub variant: Variant,
    /// The §8.2 law with the variant's secondary objectives.
    pub controller: RedundantResolvedAcceleration<M, N>,
    /// The hand task.
    pub path: HandPath,
    /// Task rows of [v; ω].
    pub rows: [usize; M],
    /// Obstacle point, Σ0 \[m\] (distance logged when set).
    pub obstacle: Option<Vector3<f64>>,
    /// Series so far.
    pub log: VariantLog,
    /// Figures so far (RMS hand error filled by [`VariantLaw::finish`]).
    pub figures: VariantFigures,
    /// The torque of the last tick [N·m].
    pub tau: [f64; N],
    /// The hand reference of the last tick (Σ0).
    pub reference: HandReference,
    /// The `log.csv` record of the last tick (see [`log_columns`]).
    pub row: Vec<f64>,
    /// Min joint margin of the last tick (fraction of range).
    pub margin: f64,
    /// Kinematics of the true joint state, when the sensors read another.
    truth: mechanics::chain::Data,
    err_sum2: f64,
    ticks_done: usize,
}

impl<const M: usize, const N: usize> VariantLaw<M, N> {
    /// The loop of `variant` of `scene` on `model` (the engine's realisable
    /// parameters), hand task from FK(q₀), series reserved for `ticks` + 1
    /// rows (at most [`crate::guard::RESERVE_MAX`]).
    pub fn new(scene: &RedundancyScene, model: &Model, rows: [usize; M], variant: Variant, ticks: usize) -> Result<Self, SceneError> {
        let model_err = |source| SceneError::Model { scene: scene.name.clone(), source };
        let r = &scene.redundancy;
        let mut controller = RedundantResolvedAcceleration::<M, N>::redundant(model.clone(), rows, 0.0, 0.0, r.null_damping)
            .map_err(model_err)?
            .with_secondary(scene.secondary(variant))
            .with_pinv_options(PinvOptions::damped(r.damping_threshold, r.max_damping));
        (controller.kp, controller.kv) = scene.gains(&rows);
        let path = hand_path(&scene.task, &model.fkine(&scene.initial.q).map_err(model_err)?).map_err(model_err)?;
        let obstacle = r.obstacle.map(Vector3::from);
        let six = M == 6;
        // Every stride-th tick is kept: at most RESERVE_MAX + 1 entries.
        let stride = crate::guard::plot_stride(ticks);
        let len = ticks.div_ceil(stride) + 1;
        let log = VariantLog {
            stride,
            t: Vec::with_capacity(len),
            margin: Vec::with_capacity(len),
            manipulability: Vec::with_capacity(len),
            hand_error: Vec::with_capacity(len),
            orientation_error: Vec::with_capacity(if six { len } else { 0 }),
            obstacle: Vec::with_capacity(if obstacle.is_some() { len } else { 0 }),
        };
        let figures = VariantFigures {
            variant: variant.name().into(),
            min_joint_margin: f64::INFINITY,
            min_margin_joint: 0,
            min_margin_time: 0.0,
            min_manipulability: f64::INFINITY,
            max_hand_error: 0.0,
            rms_hand_error: 0.0,
            max_orientation_error: six.then_some(0.0),
            min_obstacle_distance: obstacle.map(|_| f64::INFINITY),
            effort: 0.0,
            stop_events: Vec::new(),
        };
        let reference = HandReference::default();
        let row = Vec::with_capacity(3 * N + 6);
        let truth = mechanics::chain::Data::new(model);
        Ok(VariantLaw { variant, controller, path, rows, obstacle, log, figures, tau: [0.0; N], reference, row, margin: 0.0, truth, err_sum2: 0.0, ticks_done: 0 })
    }

    /// One tick at time `t` \[s\] from the exactly known state (q, q̇): the
    /// torque τ (also in `self.tau`, to apply over [t, t + dt)), the figures
    /// of that state, its `log.csv` line in `self.row` and, every `stride`
    /// ticks, an entry of the plotted series. Allocation-free.
    pub fn tick(&mut self, model: &Model, t: f64, q: &[f64; N], qd: &[f64; N]) -> Result<&[f64; N], mechanics::ModelError> {
        self.tick_sensed(model, t, (q, qd), (q, qd))
    }

    /// [`VariantLaw::tick`] with the law on the `sensed` state (q, q̇) (the
    /// encoder readings) and the figures and the log line of the `true` state:
    /// its hand error, joint margin and obstacle distance (the manipulability
    /// is the law's, of the sensed Jacobian). Allocation-free.
    pub fn tick_sensed(&mut self, model: &Model, t: f64, sensed: (&[f64; N], &[f64; N]), truth: (&[f64; N], &[f64; N])) -> Result<&[f64; N], mechanics::ModelError> {
        let ((qs, qds), (q, qd)) = (sensed, truth);
        self.path.sample_into(t, &mut self.reference);
        let desired = self.reference.pose();
        self.controller.tick(qs, qds, &self.reference, &mut self.tau)?;
        let ctrl = &self.controller;
        let exact = qs == q;
        let kin = if exact {
            ctrl.control_model().kinematics()
        } else {
            mechanics::kinematics::fk_all(model, &mut self.truth, q)?;
            &self.truth
        };
        let objectives = &ctrl.null_space.state;
        let (log, fig) = (&mut self.log, &mut self.figures);
        let keep = self.ticks_done.is_multiple_of(log.stride);
        let six = M == 6;
        let e = pose_error(&desired, &kin.hand);
        let hand_err = if six { e.fixed_rows::<3>(0).norm() } else { (e.x * e.x + e.y * e.y).sqrt() };
        let (margin, joint) = joint_margin(model, q);
        let w = objectives.manipulability;
        let row = &mut self.row;
        row.clear();
        row.push(t);
        row.extend(q.iter().chain(qd).chain(&self.tau));
        row.push(hand_err);
        if keep {
            log.t.push(t);
            log.margin.push(margin);
            log.manipulability.push(w);
            log.hand_error.push(hand_err);
        }
        if six {
            let re = e.fixed_rows::<3>(3).norm();
            row.push(re);
            if keep {
                log.orientation_error.push(re);
            }
            fig.max_orientation_error = fig.max_orientation_error.map(|m| m.max(re));
        }
        row.extend([margin, w]);
        if let Some(p) = self.obstacle {
            let d = match objectives.obstacle {
                Some(lp) if exact => lp.distance,
                _ => nearest_link_point(model, kin, &p).distance,
            };
            row.push(d);
            if keep {
                log.obstacle.push(d);
            }
            fig.min_obstacle_distance = fig.min_obstacle_distance.map(|m| m.min(d));
        }
        if margin < fig.min_joint_margin {
            fig.min_joint_margin = margin;
            fig.min_margin_joint = joint + 1;
            fig.min_margin_time = t;
        }
        fig.min_manipulability = fig.min_manipulability.min(w);
        fig.max_hand_error = fig.max_hand_error.max(hand_err);
        self.err_sum2 += hand_err * hand_err;
        self.margin = margin;
        self.ticks_done += 1;
        Ok(&self.tau)
    }

    /// Adds the effort of applying the last τ for `dt` \[s\] (∫ τᵀτ dt).
    pub fn add_effort(&mut self, dt: f64) {
        self.figures.effort += self.tau.iter().map(|x| x * x).sum::<f64>() * dt;
    }

    /// The figures (RMS over the logged rows filled in) and the series.
    pub fn finish(mut self) -> (VariantFigures, VariantLog) {
        self.figures.rms_hand_error = (self.err_sum2 / self.ticks_done.max(1) as f64).sqrt();
        (self.figures, self.log)
    }
}

/// Runs one variant of `scene` on the twin `built` (M task rows, N joints)
/// for `ticks` control ticks, recording link poses at `record` (ascending),
/// through the one loop [`crate::loops::run`] ([`VariantRun`]'s loop):
/// guard the true state (joint state finite, joint speeds bounded, energy
/// within 100 × (work put in + initial energy), §6.3) → the law on the
/// encoder readings and the log row ([`VariantLaw::tick_sensed`]) → record
/// poses when due → actuate and step; `progress` gets the fraction done.
#[allow(clippy::too_many_arguments)]
fn simulate<const M: usize, const N: usize>(
    scene: &RedundancyScene,
    built: &BuiltArm,
    rows: [usize; M],
    variant: Variant,
    ticks: usize,
    record: &[usize],
    log: &mut LogFile,
    progress: &mut dyn FnMut(f64),
) -> Result<VariantRun, SceneError> {
    let name = scene.name.clone();
    let sim_err = |source| SceneError::Sim { scene: name.clone(), source };
    let model = &built.model;
    let dt = scene.simulation.dt;
    let (mut q0, mut qd0) = ([0.0; N], [0.0; N]);
    q0.copy_from_slice(&scene.initial.q);
    if let Some(qd) = &scene.initial.qd {
        qd0.copy_from_slice(qd);
    }
    let world = ArmWorld::new(&built.spec, StepOptions { dt, substeps: scene.simulation.substeps.unwrap_or(1) }, &q0, &qd0)
        .map_err(sim_err)?;
    let chain = scene.chain(model)?;
    let mut rig = chain.rig(world).map_err(sim_err)?;
    let mut lp = VariantRunLoop {
        scene,
        model,
        law: VariantLaw::<M, N>::new(scene, model, rows, variant, ticks)?,
        // A hand task of move_time s moves no joint faster than ~ its whole
        // range per move_time; the guard allows 100× that (floored at 100 rad/s).
        guard: crate::guard::Guard::new(&name, dt, dt).with_speed_scale(std::f64::consts::TAU / scene.task.move_time, "2π rad / task.move_time"),
        log,
        progress,
        record,
        next_record: 0,
        poses: Vec::with_capacity(record.len() * N),
        hands: Vec::with_capacity(record.len()),
        margins: Vec::with_capacity(record.len()),
        ticks,
        dt,
        tick: 0,
        q: [0.0; N],
        qd: [0.0; N],
        energy_data: model.make_data(),
        energy_work: EnergyWork::new(N),
        energy0: None,
        work: 0.0,
        q_prev: q0,
    };
    crate::loops::run(&mut lp, &mut rig, &chain.adapter, ticks, &sim_err, &mut |_| ControlFlow::Continue(()))?;
    let (mut figures, log) = lp.law.finish();
    let names: Vec<String> = model.joints().iter().map(|j| j.name.clone()).collect();
    figures.stop_events = rig.events().iter().map(|e| crate::contact::StopRecord::of(e, &names)).collect();
    if !figures.stop_events.is_empty() {
        // The variant did not finish its task: no figures to rank it by (its checks fail).
        let f = &mut figures;
        (f.min_joint_margin, f.min_manipulability, f.max_hand_error, f.rms_hand_error, f.effort) = (f64::NAN, f64::NAN, f64::NAN, f64::NAN, f64::NAN);
        f.max_orientation_error = f.max_orientation_error.map(|_| f64::NAN);
        f.min_obstacle_distance = f.min_obstacle_distance.map(|_| f64::NAN);
    }
    // A run ended by an abnormal stop recorded only the ticks before its end.
    let recorded_ticks = record[..lp.next_record].to_vec();
    Ok(VariantRun { variant, figures, log, recorded_ticks, recorded_margin: lp.margins, poses: lp.poses, hands: lp.hands })
}

/// One variant's run for [`crate::loops::run`]: the guards and energy books
/// of the true state, the law on the encoders ([`VariantLaw`]), `log.csv`
/// and the recorded link poses of the frames.
struct VariantRunLoop<'a, const M: usize, const N: usize> {
    scene: &'a RedundancyScene,
    model: &'a Model,
    law: VariantLaw<M, N>,
    guard: crate::guard::Guard,
    log: &'a mut LogFile,
    progress: &'a mut dyn FnMut(f64),
    /// Ticks whose link poses, hand pose and joint margin are kept (ascending), and the next of them.
    record: &'a [usize],
    next_record: usize,
    poses: Vec<Isometry3<f64>>,
    hands: Vec<Isometry3<f64>>,
    margins: Vec<f64>,
    ticks: usize,
    dt: f64,
    tick: usize,
    /// True joint state at the start of the tick [rad, rad/s].
    q: [f64; N],
    qd: [f64; N],
    /// §6.3 energy books of the guard: E = T + V of the simulated arm, and
    /// the work τ·Δq of the torque held over each step.
    energy_data: DynamicsData,
    energy_work: EnergyWork,
    energy0: Option<f64>,
    work: f64,
    q_prev: [f64; N],
}

impl<const M: usize, const N: usize> VariantRunLoop<'_, M, N> {
    /// The law on the encoder readings (`sensed`) and the true start state,
    /// its `log.csv` row, and the poses of `world` when this tick is recorded.
    fn law_and_log(&mut self, t: f64, sensed: &SensedState, world: &ArmWorld) -> Result<(), SceneError> {
        let (mut q_sensed, mut qd_sensed) = ([0.0; N], [0.0; N]);
        q_sensed.copy_from_slice(&sensed.q);
        qd_sensed.copy_from_slice(&sensed.qd);
        let model_err = |source| SceneError::Model { scene: self.scene.name.clone(), source };
        self.law.tick_sensed(self.model, t, (&q_sensed, &qd_sensed), (&self.q, &self.qd)).map_err(model_err)?;
        self.guard.finite(self.tick, "joint torques τ", &self.law.tau)?;
        self.log.row(&self.law.row)?;
        if self.record.get(self.next_record) == Some(&self.tick) {
            self.margins.push(self.law.margin);
            for i in 0..N {
                self.poses.push(world.link_pose(i));
            }
            self.hands.push(world.hand_pose());
            self.next_record += 1;
        }
        Ok(())
    }
}

impl<const M: usize, const N: usize> crate::loops::ClosedLoop for VariantRunLoop<'_, M, N> {
    type Plant = ArmWorld;
    type Sample = ();
    type Error = SceneError;

    /// Guards and energy books of the true start state; the end state's law and row.
    fn begin(&mut self, tick: usize, t: f64, sensed: &SensedState, rig: &Rig) -> Result<ControlFlow<()>, SceneError> {
        self.tick = tick;
        let world = &rig.world;
        world.joint_positions(&mut self.q);
        world.joint_velocities(&mut self.qd);
        self.guard.finite(tick, "joint angles q", &self.q)?;
        self.guard.speeds(tick, &self.qd)?;
        let model_err = |source| SceneError::Model { scene: self.scene.name.clone(), source };
        let energy = total_energy(self.model, &mut self.energy_data, &mut self.energy_work, &self.q, &self.qd).map_err(model_err)?;
        let applied = world.applied_torques();
        for i in 0..N {
            self.work += applied[i] * (self.q[i] - self.q_prev[i]);
        }
        self.q_prev = self.q;
        self.guard.energy(tick, energy, *self.energy0.get_or_insert(energy), self.work)?;
        if tick == self.ticks || crate::loops::coast_over(rig, t) {
            // The end state (of the run, or of the coast after an abnormal stop): its row, no step after it.
            self.law_and_log(t, sensed, world)?;
            return Ok(ControlFlow::Break(()));
        }
        Ok(ControlFlow::Continue(()))
    }

    fn control(&mut self, t: f64, sensed: &SensedState, world: &mut ArmWorld, tau: &mut [f64]) -> Result<(), SceneError> {
        self.law_and_log(t, sensed, world)?;
        tau.copy_from_slice(&self.law.tau);
        Ok(())
    }

    fn record(&mut self, _: f64, _: &SensedState, _: &[f64], _: &Rig, _: Option<&sim::StopEvent>) -> Result<(), SceneError> {
        self.law.add_effort(self.dt);
        if self.tick.is_multiple_of(100) {
            (self.progress)(self.tick as f64 / self.ticks.max(1) as f64);
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------
// The scene run.
// ---------------------------------------------------------------------------

/// Runs every variant of `scene` and writes `<out>/<name>/` (see the module
/// docs). `with_frames`: render per-variant frames and the strip (needs a
/// wgpu adapter). Returns the summary; its checks gate the exit status.
///
/// A run that stops with an error or a panic keeps what it wrote in
/// `<out>/<scene>.failed/` (see [`crate::output`]).
pub fn run_redundancy(
    scene: &RedundancyScene,
    out: &Path,
    with_frames: bool,
    frames: &mut FrameRenderer,
    progress: &mut dyn FnMut(f64),
) -> Result<RedundancySummary, SceneError> {
    crate::output::start_run(&scene.path);
    crate::output::keep_failure(run_redundancy_staged(scene, out, with_frames, frames, progress))
}

/// The body of [`run_redundancy`].
fn run_redundancy_staged(
    scene: &RedundancyScene,
    out: &Path,
    with_frames: bool,
    frames: &mut FrameRenderer,
    progress: &mut dyn FnMut(f64),
) -> Result<RedundancySummary, SceneError> {
    let name = scene.name.clone();
    let sim_err = |source| SceneError::Sim { scene: name.clone(), source };
    let render_err = |source| SceneError::Render { scene: name.clone(), source };
    let build = scene.mechanism.build_options(None);
    let (model, notes) = scene.model_import()?;
    scene.mechanism.check_twin_options(&scene.path, &model)?;
    let rows = scene.rows(&model)?;
    let built = ArmSpec::from_model(&model, &build).map_err(sim_err)?;
    let dt = scene.simulation.dt;
    let ticks = (scene.simulation.duration / dt).round() as usize;
    let move_ticks = ((scene.task.move_time / dt).round() as usize).min(ticks);
    let want_frames = with_frames && scene.output.frame_rate > 0.0;
    let frame_every =
        if want_frames { ((1.0 / (scene.output.frame_rate * dt)).round() as usize).max(1) } else { usize::MAX };
    let sf = scene.output.strip_frames;
    let strip_ticks: Vec<usize> = (0..sf).map(|k| k * move_ticks / (sf - 1)).collect();
    let mut record: Vec<usize> = (0..=ticks).step_by(frame_every).collect();
    if with_frames {
        record.extend(&strip_ticks);
    }
    record.sort_unstable();
    record.dedup();

    let planar = rows.len() == 2;
    std::fs::create_dir_all(out).map_err(io_err(out))?;
    let staging = Staging::new(out, &name, false)?;
    let header = log_columns(built.model.dof(), !planar, scene.redundancy.obstacle.is_some());
    let mut runs = Vec::new();
    let variants = scene.variants();
    for (i, &v) in variants.iter().enumerate() {
        let n = variants.len() as f64;
        let mut variant_progress = |f: f64| progress((i as f64 + f) / n);
        let dir = staging.dir.join(v.name());
        std::fs::create_dir_all(&dir).map_err(io_err(&dir))?;
        let mut log = LogFile::create(&dir.join("log.csv"), &header)?;
        // One instance of the loop per size of SIZES (checked at load).
        macro_rules! sized {
            ($(($m:literal, $n:literal)),*) => {
                match (rows.len(), built.model.dof()) {
                    $(($m, $n) => {
                        let r: [usize; $m] = rows[..].try_into().expect("m rows");
                        simulate::<$m, $n>(scene, &built, r, v, ticks, &record, &mut log, &mut variant_progress)?
                    })*
                    (m, n) => return Err(scene.invalid("mechanism", format!("{n} joints on {m} rows"), "not a size of redundancy::SIZES")),
                }
            };
        }
        let run = sized!((2, 3), (2, 4), (2, 5), (2, 6), (6, 7), (6, 8));
        log.finish()?;
        runs.push(run);
    }
    progress(1.0);

    // Frames and the strip, from the recorded engine poses.
    let mut n_frames = 0;
    if with_frames {
        let shapes = draw::ArmShapes::of(&built.spec, &built.model);
        let model_err = |source| SceneError::Model { scene: name.clone(), source };
        let path = hand_path(&scene.task, &built.model.fkine(&scene.initial.q).map_err(model_err)?).map_err(model_err)?;
        let mut sample = HandReference::default();
        let trail: Vec<Point3<f64>> = (0..=60)
            .map(|k| {
                path.sample_into(scene.task.move_time * k as f64 / 60.0, &mut sample);
                Point3::from(sample.position)
            })
            .collect();
        let art = FrameArt { spec: &built.spec, shapes: &shapes, planar, trail: &trail, obstacle: scene.redundancy.obstacle, radius: scene.mechanism.link_radius };
        let (w, h) = (scene.output.width, scene.output.height);
        let (tw, th) = ((w / 2).max(16), (h / 2).max(16));
        let camera_full = art.camera(&runs, w, h);
        let camera_tile = art.camera(&runs, tw, th);
        // Two passes, one image size each (the renderer is rebuilt on a size change).
        for run in runs.iter().filter(|_| want_frames) {
            let dir = staging.dir.join(run.variant.name()).join("frames");
            std::fs::create_dir_all(&dir).map_err(io_err(&dir))?;
            let title = format!("{}: {}", crate::draw::title_of(&scene.name, &scene.title), run.variant.name().replace('_', " "));
            let period = 1.0 / scene.output.frame_rate;
            for (slot, &tick) in run.recorded_ticks.iter().enumerate().filter(|(_, &k)| k % frame_every == 0) {
                let list = art.frame(run, slot, &title, crate::draw::FrameTime { t: tick as f64 * dt, period }, crate::draw::TextSizes::for_height(h));
                let img = frames.get(w, h).map_err(render_err)?.render(&list, &camera_full).map_err(render_err)?;
                renders::save_png_atomic(&img, &dir.join(format!("{:06}.png", tick / frame_every))).map_err(render_err)?;
                n_frames += 1;
            }
        }
        // Strip tiles are half size; their text keeps the full frame's size
        // (a strip is read smaller than a frame).
        let strip_text = crate::draw::TextSizes::for_height(h);
        let mut grid: Vec<Vec<RgbaImage>> = Vec::new();
        for run in &runs {
            let mut row = Vec::new();
            for (slot, &tick) in run.recorded_ticks.iter().enumerate().filter(|(_, k)| strip_ticks.contains(k)) {
                let period = scene.task.move_time / (sf - 1) as f64;
                let list = art.frame(run, slot, &crate::draw::humanise(run.variant.name()), crate::draw::FrameTime { t: tick as f64 * dt, period }, strip_text);
                row.push(frames.get(tw, th).map_err(render_err)?.render(&list, &camera_tile).map_err(render_err)?);
            }
            grid.push(row);
        }
        let strip = crate::compare::tile_grid(&grid, tw, th);
        renders::save_png_atomic(&strip, &staging.dir.join("strip.png")).map_err(render_err)?;
    }

    let table = RedundancyTable {
        scene: name.clone(),
        arm: model.name().to_string(),
        task_rows: rows,
        rows: runs.iter().map(|r| r.figures.clone()).collect(),
    };
    write_plots(scene, &runs, &staging.dir.join("plots"))?;
    let json = serde_json::to_string_pretty(&table).expect("table serialises");
    write_atomic(&staging.dir.join("table.json"), format!("{json}\n").as_bytes())?;
    write_atomic(&staging.dir.join("table.csv"), table_csv(&table).as_bytes())?;
    write_atomic(&staging.dir.join("table.md"), table_md(&table).as_bytes())?;
    let checks = checks(scene, &table);
    let passed = checks.iter().all(|c| c.pass);
    let mut summary = RedundancySummary {
        scene: name,
        duration: ticks as f64 * dt,
        frames: n_frames,
        table,
        adjustments: notes.into_iter().chain(built.adjustments.iter().map(ToString::to_string)).collect(),
        checks,
        passed,
        out_dir: PathBuf::new(),
    };
    summary.out_dir = staging.finish(&crate::draw::title_of(&scene.name, &scene.title), &summary)?;
    Ok(summary)
}

/// Header of one variant's `log.csv` (rows: [`VariantLaw::tick`]): t \[s\];
/// q_1..q_n \[rad\]; qd_1..qd_n [rad/s]; tau_1..tau_n [N·m] (applied over
/// [t, t+dt)); hand_error \[m\]; orientation_error \[rad\] (6-D tasks, `six`);
/// min_joint_margin [fraction of range]; manipulability; obstacle_distance
/// \[m\] (with an obstacle, `obstacle`).
fn log_columns(n: usize, six: bool, obstacle: bool) -> Vec<String> {
    let mut c: Vec<String> = std::iter::once("t".to_string()).chain(["q", "qd", "tau"].into_iter().flat_map(|p| indexed(p, n))).collect();
    c.push("hand_error".into());
    if six {
        c.push("orientation_error".into());
    }
    c.extend(["min_joint_margin", "manipulability"].map(String::from));
    if obstacle {
        c.push("obstacle_distance".into());
    }
    c
}

/// What the frames draw besides the arm.
struct FrameArt<'a> {
    spec: &'a ArmSpec,
    shapes: &'a draw::ArmShapes,
    planar: bool,
    trail: &'a [Point3<f64>],
    obstacle: Option<[f64; 3]>,
    radius: f64,
}

impl FrameArt<'_> {
    /// Orthographic x–y view (planar, with headroom for the title and the
    /// legend) or an isometric perspective view, fitted to every recorded
    /// link origin of every variant.
    fn camera(&self, runs: &[VariantRun], w: u32, h: u32) -> Camera {
        let mut b = Bounds::of_points(self.trail);
        b.include(&(self.spec.base * Point3::origin()));
        for run in runs {
            for (pose, shape) in run.poses.iter().zip(self.shapes.links.iter().cycle()) {
                b.include_ball(&(pose * shape.b), self.radius);
                b.include_ball(&(pose * shape.a), self.radius);
            }
        }
        if let Some(o) = self.obstacle {
            b.include_ball(&Point3::from(o), 0.03);
        }
        if self.planar {
            // Headroom for the title above the arm and the legend below it.
            let span = (b.max.y - b.min.y).max((b.max.x - b.min.x) * h as f64 / w as f64);
            b.max.y += 0.14 * span;
            b.min.y -= 0.08 * span;
            Camera::planar_xy(b.center(), 1.0).fit_bounds(&b, w, h, 0.15)
        } else {
            Camera::perspective_view(View::Iso, &b, w, h, 40f64.to_radians())
        }
    }

    /// The arm of `run` at its recorded slot, the hand path (red), the
    /// obstacle point (a small red sphere: a point, its size means nothing —
/// distances are to the link skeleton) and the labels, in `text` sizes.
    fn frame(&self, run: &VariantRun, slot: usize, title: &str, t: crate::draw::FrameTime, text: crate::draw::TextSizes) -> DrawList {
        let n = self.shapes.links.len();
        let links = &run.poses[slot * n..(slot + 1) * n];
        let toward = if self.planar { Vector3::z() } else { Vector3::zeros() };
        let legend = format!(
            "{}: min joint margin {:.1} %   red: hand path{}",
            crate::draw::humanise(run.variant.name()),
            100.0 * run.recorded_margin[slot],
            if self.obstacle.is_some() { ", dot: obstacle point" } else { "" }
        );
        let mut list = draw::arm_frame_with_legend(
            &self.spec.base,
            links,
            &[],
            self.shapes,
            &run.hands[slot],
            self.radius,
            toward,
            title,
            t,
            &legend,
            text,
        );
        list.polyline(self.trail.to_vec(), 0.2 * self.radius, Material::solid(Color::rgb(0.8, 0.2, 0.2)));
        if let Some(o) = self.obstacle {
            list.sphere(Point3::from(o), 0.6 * self.radius, Material::solid(Color::rgb(0.85, 0.1, 0.1)));
        }
        list
    }
}

/// Overlaid plots, one line per variant: min joint margin [%] (with the
/// 5 % line of the check when set), manipulability, hand error (log) and
/// obstacle distance \[m\].
fn write_plots(scene: &RedundancyScene, runs: &[VariantRun], dir: &Path) -> Result<(), SceneError> {
    use renders::plot::{LinePlot, Series};
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let name = &crate::draw::title_of(&scene.name, &scene.title);
    let color = |i: usize| RUN_COLORS[i % RUN_COLORS.len()];
    let mut margin = LinePlot::new(format!("{name} — smallest joint margin"), ("time", "s"), ("min over joints of distance to limit / range", "%"));
    // w = σ₁⋯σ_m: m² for the planar position task, m³ for rows [v; ω].
    let w_unit = if runs.first().is_some_and(|r| r.figures.max_orientation_error.is_none()) { "m²" } else { "m³" };
    let mut manip = LinePlot::new(format!("{name} — task manipulability"), ("time", "s"), ("w = √det(J_t J_tᵀ)", w_unit));
    let mut err = LinePlot::new(format!("{name} — hand position error"), ("time", "s"), ("‖p_d − p‖", "m")).log_y(true);
    let mut obst = LinePlot::new(format!("{name} — obstacle distance"), ("time", "s"), ("nearest link point to obstacle", "m"));
    if let (Some(th), Some(first)) = (scene.checks.min_joint_margin, runs.first()) {
        let t = &first.log.t;
        let ends = vec![t[0], t[t.len() - 1]];
        margin = margin.series(Series::new(format!("{:.0} % (check)", 100.0 * th), ends, vec![100.0 * th; 2]).color(Color::DARK_GREY).dashed());
    }
    for (i, r) in runs.iter().enumerate() {
        let v = &crate::draw::humanise(r.variant.name());
        let t = r.log.t.clone();
        margin = margin.series(Series::new(v, t.clone(), r.log.margin.iter().map(|m| 100.0 * m).collect()).color(color(i)));
        manip = manip.series(Series::new(v, t.clone(), r.log.manipulability.clone()).color(color(i)));
        err = err.series(Series::new(v, t.clone(), r.log.hand_error.iter().map(|e| e.max(1e-12)).collect()).color(color(i)));
        if !r.log.obstacle.is_empty() {
            obst = obst.series(Series::new(v, t, r.log.obstacle.clone()).color(color(i)));
        }
    }
    let mut plots = vec![("joint_margin", margin), ("manipulability", manip), ("hand_error", err)];
    if scene.redundancy.obstacle.is_some() {
        plots.push(("obstacle_distance", obst));
    }
    for (file, plot) in &plots {
        for ext in ["png", "svg"] {
            let path = dir.join(format!("{file}.{ext}"));
            plot.save(&path).map_err(|source| SceneError::Plot { scene: scene.name.clone(), plot: format!("{file}.{ext}"), source })?;
        }
    }
    Ok(())
}

/// Column headers (with units) of `table.md`.
const COLUMNS: [&str; 8] = [
    "variant",
    "min joint margin [%] (joint, t [s])",
    "min manipulability",
    "max hand error [m]",
    "RMS hand error [m]",
    "max orientation error [rad]",
    "min obstacle distance [m]",
    "effort ∫τᵀτ dt [N²m²s]",
];

/// `table.md`: one row per variant.
pub fn table_md(t: &RedundancyTable) -> String {
    let opt = |v: Option<f64>, p: usize| v.map_or("—".to_string(), |x| format!("{x:.p$}"));
    let rows: Vec<Vec<String>> = t
        .rows
        .iter()
        .map(|r| {
            vec![
                r.variant.clone(),
                format!("{:.2} (q{}, {:.3})", 100.0 * r.min_joint_margin, r.min_margin_joint, r.min_margin_time),
                format!("{:.5}", r.min_manipulability),
                format!("{:.3e}", r.max_hand_error),
                format!("{:.3e}", r.rms_hand_error),
                r.max_orientation_error.map_or("—".into(), |x| format!("{x:.3e}")),
                opt(r.min_obstacle_distance, 4),
                format!("{:.4e}", r.effort),
            ]
        })
        .collect();
    let title = format!("# {} — {} on rows {:?}: redundancy resolutions (§8)\n\n", t.scene, t.arm, t.task_rows);
    title + &crate::compare::markdown_table(&COLUMNS, &rows)
}

/// `table.csv`: the same figures, full precision.
pub fn table_csv(t: &RedundancyTable) -> String {
    let mut s = String::from("variant,min_joint_margin,min_margin_joint,min_margin_time_s,min_manipulability,max_hand_error_m,rms_hand_error_m,max_orientation_error_rad,min_obstacle_distance_m,effort_N2m2s\n");
    let o = |v: Option<f64>| v.map_or(String::new(), |x| x.to_string());
    for r in &t.rows {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{}",
            r.variant,
            r.min_joint_margin,
            r.min_margin_joint,
            r.min_margin_time,
            r.min_manipulability,
            r.max_hand_error,
            r.rms_hand_error,
            o(r.max_orientation_error),
            o(r.min_obstacle_distance),
            r.effort
        );
    }
    s
}

/// The scene's checks against the table.
pub fn checks(scene: &RedundancyScene, t: &RedundancyTable) -> Vec<CheckResult> {
    let row = |v: Variant| t.rows.iter().find(|r| r.variant == v.name());
    let c = &scene.checks;
    let mut out = Vec::new();
    let mut push = |name: String, value: f64, threshold: f64, upper: bool| out.push(CheckResult::new(name, value, threshold, upper));
    if let Some(th) = c.max_hand_error {
        for r in &t.rows {
            push(format!("max_hand_error[{}]", r.variant), r.max_hand_error, th, true);
        }
    }
    if let Some(th) = c.max_orientation_error {
        for r in &t.rows {
            push(format!("max_orientation_error[{}]", r.variant), r.max_orientation_error.unwrap_or(f64::NAN), th, true);
        }
    }
    if let (Some(th), Some(r)) = (c.min_joint_margin, row(Variant::JointLimits)) {
        push("min_joint_margin[joint_limits]".into(), r.min_joint_margin, th, false);
    }
    if let (Some(th), Some(r)) = (c.max_none_joint_margin, row(Variant::None)) {
        push("max_none_joint_margin[none]".into(), r.min_joint_margin, th, true);
    }
    if let (Some(th), Some(m), Some(n)) = (c.min_manipulability_ratio, row(Variant::Manipulability), row(Variant::None)) {
        push("min_manipulability_ratio".into(), m.min_manipulability / n.min_manipulability, th, false);
    }
    if let (Some(th), Some(r)) = (c.min_obstacle_distance, row(Variant::Obstacle)) {
        push("min_obstacle_distance[obstacle]".into(), r.min_obstacle_distance.unwrap_or(f64::NAN), th, false);
    }
    for r in &t.rows {
        let name = format!("max_abnormal_stops[{}]", r.variant);
        out.extend(crate::hardware::stop_check(name, scene.safety.is_some(), r.stop_events.len(), c.max_abnormal_stops));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use mechanics::chain::builtins;

    fn task(kind: TaskKind) -> HandTask {
        HandTask {
            kind,
            displacement: (kind == TaskKind::Line).then_some([0.1, -0.2, 0.05]),
            rotation: (kind == TaskKind::Line).then_some([0.0, 0.3, -0.6]),
            centre_offset: (kind == TaskKind::Circle).then_some([0.05, 0.0, 0.0]),
            normal: (kind == TaskKind::Circle).then_some([0.0, 0.0, 1.0]),
            move_time: 1.5,
        }
    }

    /// The task as a trajectory::HandPath: twist and its rate match central
    /// differences of the sampled pose, and the path ends where it should
    /// (line: start + Δp, Rot(r) R₀; circle: back at the start), at rest.
    #[test]
    fn hand_path_twist_matches_finite_differences_and_ends_right() {
        let start = Transform::new(rot_from_angle_axis(&Vector3::x_axis(), 0.4), Vector3::new(0.3, 0.2, 0.5));
        let sample = |path: &HandPath, t: f64| {
            let mut r = HandReference::default();
            path.sample_into(t, &mut r);
            r
        };
        for kind in [TaskKind::Line, TaskKind::Circle] {
            let path = hand_path(&task(kind), &start).unwrap();
            let h = 1e-6;
            for &t in &[0.2, 0.75, 1.3] {
                let (m, o, p) = (sample(&path, t - h), sample(&path, t), sample(&path, t + h));
                let v_fd = (p.position - m.position) / (2.0 * h);
                let w_fd = rotation_vector_of(&(p.rotation * m.rotation.transpose())) / (2.0 * h);
                let a_fd = (p.velocity - m.velocity) / (2.0 * h);
                assert!((v_fd - o.velocity.fixed_rows::<3>(0)).norm() < 1e-6, "{kind:?} v at {t}");
                assert!((w_fd - o.velocity.fixed_rows::<3>(3)).norm() < 1e-6, "{kind:?} ω at {t}");
                assert!((a_fd - o.acceleration).norm() < 1e-4, "{kind:?} a at {t}");
            }
            let end = sample(&path, 1.5);
            assert!(end.velocity.norm() < 1e-12 && end.acceleration.norm() < 1e-12);
            let (expect, rot) = match kind {
                TaskKind::Line => (Vector3::new(0.4, 0.0, 0.55), rot_from_angle_axis(&Unit::new_normalize(Vector3::new(0.0, 0.3, -0.6)), 0.45f64.sqrt()) * start.rot),
                TaskKind::Circle => (start.pos, start.rot),
            };
            assert!((end.position - expect).norm() < 1e-12, "{kind:?} ends at {:?}", end.position);
            assert!((end.rotation - rot).abs().max() < 1e-12, "{kind:?} end orientation");
        }
    }

    fn rotation_vector_of(r: &nalgebra::Matrix3<f64>) -> Vector3<f64> {
        mechanics::transforms::rotation_vector(r)
    }

    #[test]
    fn joint_margin_is_a_signed_fraction_of_the_range() {
        let mut b = Model::builder("m");
        for j in builtins::planar_rrr().joints() {
            b = b.joint(j.clone().with_position_limits(-1.0, 1.0));
        }
        let m = b.build().unwrap();
        assert_eq!(joint_margin(&m, &[0.0, 0.5, 0.0]), (0.25, 1));
        let (beyond, joint) = joint_margin(&m, &[0.0, 0.0, -1.2]);
        assert!((beyond + 0.1).abs() < 1e-12 && joint == 2, "{beyond} at {joint}");
    }
}
