//! §7 scenes: the 3-RRR parallel link following a circle and the 4-wire body
//! following a figure-eight, closed loop on their rapier twins (`sim::parallel`,
//! `sim::wire`; the loops in [`crate::loops`]), with frames (physics body solid, the analytic model as a
//! ghost: the plate at the analytic FK of the *measured* active angles), a log,
//! plots and checks. Scene files name `[mechanism] kind = "parallel_3rrr" |
//! "wire_planar_4" | "parallel_3rrr_redundant"` (see
//! `scenes/catalog/parallel_3rrr_circle.toml`; the last is §8.3, the 3-RRR with
//! actuated elbows and a preloaded backlash joint,
//! `scenes/catalog/parallel_3rrr_preload.toml`).

use std::path::{Path, PathBuf};

use mechanics::parallel::{parallel_3rrr, Branches, Parallel3Rrr, PlanarPose};
use mechanics::wire::{wire_planar_4, TensionObjective, WireMechanism};
use nalgebra::{Isometry3, Point3, Vector2, Vector3};
use renders::{Camera, Color, DrawList, Material, Style};
use serde::Deserialize;
use sim::actuation::Backlash;
use sim::parallel::ParallelOptions;

use crate::loops::actuation::{run_circle_redundant_observed, InternalForce, RedundantSample, TaskGains};
use crate::loops::parallel::{run_circle_observed, run_press_observed, CircleReference, ParallelGains, ParallelSample, PressSample, PressTask};
use crate::loops::wire::{check_reference, run_figure_eight_observed, FigureEight, WireGains, WireSample};

use crate::error::{SceneError, SceneFile};
use crate::guard::until_error;
use crate::output::{io_err, write_atomic, LogFile, Staging};
use crate::runner::{CheckResult, FrameRenderer};
use crate::scene::{Output, Safety, StepSimulation};

/// Which chapter-7 structure a scene runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Structure {
    /// §7.1 3-RRR planar parallel link (`mechanics::parallel::parallel_3rrr`).
    #[serde(rename = "parallel_3rrr")]
    Parallel3rrr,
    /// §7.3 planar body on four wires (`mechanics::wire::wire_planar_4`).
    #[serde(rename = "wire_planar_4")]
    WirePlanar4,
    /// §8.3 the 3-RRR with its elbows actuated too (six actuators,
    /// [`crate::loops::actuation`]): minimum-norm actuation plus an internal force that
    /// preloads a joint with a backlash band (`[actuation]`).
    #[serde(rename = "parallel_3rrr_redundant")]
    Parallel3rrrRedundant,
}

impl Structure {
    /// The `[mechanism] kind` name.
    pub fn name(self) -> &'static str {
        match self {
            Structure::Parallel3rrr => "parallel_3rrr",
            Structure::WirePlanar4 => "wire_planar_4",
            Structure::Parallel3rrrRedundant => "parallel_3rrr_redundant",
        }
    }
}

/// `[actuation]` of a `parallel_3rrr_redundant` scene (§8.3): a backlash band on
/// the base joint of sub-arm 1 (θ₁) and the preload that removes it.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ActuationSpec {
    /// Half-width b of the backlash dead band at θ₁ \[rad\] (0: rigid transmission).
    #[serde(default)]
    pub backlash_band: f64,
    /// Mesh stiffness of the transmission [N·m/rad].
    #[serde(default = "mesh_stiffness")]
    pub mesh_stiffness: f64,
    /// Mesh damping [N·m·s/rad].
    #[serde(default = "mesh_damping")]
    pub mesh_damping: f64,
    /// Motor inertia reflected to the joint [kg·m²].
    #[serde(default = "motor_inertia")]
    pub motor_inertia: f64,
    /// Preload: minimum θ₁ torque [N·m] kept positive by the internal force (none: minimum norm only).
    pub preload_min_torque: Option<f64>,
    /// Also run without preload and report its tracking error (`max_tracking_error_no_preload_m`).
    #[serde(default)]
    pub compare_without_preload: bool,
}

fn mesh_stiffness() -> f64 {
    200.0
}
fn mesh_damping() -> f64 {
    0.45
}
fn motor_inertia() -> f64 {
    1e-3
}

/// A chapter-7 scene file.
/// `[mechanism]` of a chapter-7 scene: only its kind.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Chapter7Mechanism {
    /// `parallel_3rrr`, `parallel_3rrr_redundant` or `wire_planar_4`.
    pub kind: Structure,
}

#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Chapter7Scene {
    /// Scene name (output folder `out/<name>/`).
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
    /// `[mechanism] kind`: the structure.
    pub mechanism: Chapter7Mechanism,
    /// `[simulation]`: duration, step and substeps (one control tick per
    /// physics step; substeps default to 2 on the 3-RRR, 1 on the wire body).
    pub simulation: StepSimulation,
    /// Plate/body reference: centre (x, y) \[m\], size \[m\] (circle radius, or
    /// figure-eight half-widths a, b), frequency \[Hz\]. Absent in a contact
    /// task (`[task]`).
    #[serde(default)]
    pub reference: Option<PathSpec>,
    /// §9 contact task of the 3-RRR plate (`parallel_3rrr` only, instead of
    /// `[reference]`): the plate's tool (`[hand]`) presses a surface of
    /// `[[environment.box]]` under the law `hybrid` (or any 3-RRR law).
    #[serde(default)]
    pub task: Option<PlateTaskSpec>,
    /// `[hand]`: the plate's tool, a ball at the plate centre (contact tasks).
    #[serde(default)]
    pub hand: Option<crate::scene::Hand>,
    /// `[[environment.box]]`: fixed boxes the tool can touch (contact tasks).
    #[serde(default)]
    pub environment: crate::scene::Environment,
    /// `[force_sensor]`: the tool's force sensor with its A/D (contact tasks;
    /// absent: an ideal sensor).
    #[serde(default)]
    pub force_sensor: Option<crate::scene::ForceSensorSpec>,
    /// `[controller]`: the mechanism's §7 law by name ([`laws`]; absent: the
    /// mechanism's own law, [`Chapter7Scene::own_law`]) and its gains in
    /// `[controller.<law>]` over the mechanism's presets, so `mechlab
    /// compare` can set both.
    pub controller: Option<Chapter7Controller>,
    /// §8.3 actuation redundancy settings (`parallel_3rrr_redundant` only).
    pub actuation: Option<ActuationSpec>,
    /// §1 driver amplifiers, D/A and encoders of the actuated joints: the
    /// three base joints of `parallel_3rrr`, all six of
    /// `parallel_3rrr_redundant`, the four winches of `wire_planar_4` (their
    /// variable is the wire length \[m\]: an encoder's `gear_ratio` is
    /// 1 / drum radius \[1/m\], a torque driver's output is the wire tension
    /// \[N\]) ([`crate::hardware`]; absent: ideal parts).
    #[serde(default)]
    pub hardware: crate::hardware::Hardware,
    /// `[safety]`: §1 abnormal-stop limits of the actuated joints (`effort`
    /// [N·m, or N of wire tension], `velocity` [rad/s, or m/s of wire],
    /// and `hand_force` \[N\] on the plate's tool in a contact task); a stop
    /// cuts the drivers and ends the run [`crate::loops::STOP_COAST`] later,
    /// and `checks.max_abnormal_stops` (default 0) fails it. The §7
    /// mechanisms' joints have no position limits: `joint_limit` is refused.
    #[serde(default)]
    pub safety: Option<Safety>,
    /// Frames.
    #[serde(default)]
    pub output: Output,
    /// Thresholds.
    #[serde(default)]
    pub checks: Chapter7Checks,
    /// The file it was read from.
    #[serde(skip)]
    pub path: PathBuf,
}

/// `[task]` of a 3-RRR scene (§9 contact task of the plate; keys as in a
/// serial arm's `[task]`).
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PlateTaskSpec {
    /// `"press"`: push the surface with `force` along its inward normal.
    pub kind: String,
    /// Name of the `[[environment.box]]` to press; its face towards the plate's start is the surface.
    pub surface: String,
    /// Plate centre at the start (x, y) \[m\], Σ0 (plate angle 0); held across the normal.
    pub start: [f64; 2],
    /// Centre of the tool ball (`[hand]`) in the plate frame \[m\] (default
    /// (0, 0), the plate centre; the plate's own links collide with nothing).
    #[serde(default)]
    pub tool: Option<[f64; 2]>,
    /// Target normal force \[N\].
    pub force: f64,
    /// Time the force reference takes to ramp from 0 to `force` \[s\] (default 0.3).
    #[serde(default)]
    pub force_ramp: Option<f64>,
    /// Window at the end of the run for the steady force error \[s\] (default 0.25).
    #[serde(default)]
    pub steady_window: Option<f64>,
}

/// `[reference]` of a chapter-7 scene.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PathSpec {
    /// Centre of the path in Σ0 \[m\].
    pub centre: [f64; 2],
    /// Circle radius (3-RRR) \[m\].
    pub radius: Option<f64>,
    /// Figure-eight half-width along x (wire) \[m\].
    pub a: Option<f64>,
    /// Figure-eight half-height along y (wire) \[m\].
    pub b: Option<f64>,
    /// Repetition frequency \[Hz\].
    pub frequency_hz: f64,
}

/// The §7 laws by mechanism: (`[mechanism] kind`, law name, section, the
/// law), from each mechanism's registry (`LAWS` of
/// [`crate::loops::parallel`], [`crate::loops::actuation`],
/// [`crate::loops::wire`] and [`crate::loops::gripper`]; the laws themselves
/// are in `scenes/src/loops/laws/`). A scene's `[controller] kind` names one
/// of its mechanism's.
pub fn laws() -> Vec<(&'static str, &'static str, &'static str, &'static str)> {
    fn of<L: ?Sized, G>(mechanism: &'static str, laws: &crate::loops::Laws<L, G>) -> impl Iterator<Item = (&'static str, &'static str, &'static str, &'static str)> {
        laws.entries().into_iter().map(move |e| (mechanism, e.name, e.section, e.summary))
    }
    of(Structure::Parallel3rrr.name(), &crate::loops::parallel::LAWS)
        .chain(of(Structure::Parallel3rrrRedundant.name(), &crate::loops::actuation::LAWS))
        .chain(of(Structure::WirePlanar4.name(), &crate::loops::wire::LAWS))
        .chain(of(crate::gripper::STRUCTURE, &crate::loops::gripper::LAWS))
        .collect()
}

/// The laws of `[mechanism] kind` `mechanism` ([`laws`]).
pub fn laws_of(mechanism: &str) -> Vec<&'static str> {
    laws().into_iter().filter(|l| l.0 == mechanism).map(|l| l.1).collect()
}

/// The law a scene of `mechanism` (file `path`) runs, as its registry
/// spells it: its `[controller] kind` when the scene names one, else
/// `default`, the mechanism's own law. A name that is not one of its
/// [`laws`] is an error naming `controller.kind` and the laws it takes.
pub fn law_named(path: &Path, mechanism: &str, controller: Option<&str>, default: &'static str) -> Result<&'static str, SceneError> {
    let Some(name) = controller else { return Ok(default) };
    let laws = laws_of(mechanism);
    laws.iter().copied().find(|l| *l == name).ok_or_else(|| SceneError::invalid(path, "controller.kind", format!("{name:?}"), format!("a {mechanism} scene takes one of {laws:?}")))
}

/// `[controller]` of a chapter-7 scene: `kind` names one of the mechanism's
/// [`laws`]; `[controller.<law>]` gives a law's gains ([`LawGains`]): a
/// scene may carry tables for several of its mechanism's laws (as a serial
/// arm's scene does), the run uses the one of `kind`.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
pub struct Chapter7Controller {
    /// The law (one of the mechanism's [`laws`], e.g. `ik_joint_pd`,
    /// `computed_torque` or `hybrid` on the 3-RRR,
    /// `redundant_computed_torque`, `tension_distribution` on the wire body).
    pub kind: String,
    /// `[controller.<law>]`: the gains of the law `kind` names, over the
    /// mechanism's presets key by key (each read as a [`LawGains`] and
    /// checked at load).
    #[serde(flatten)]
    #[schemars(with = "LawTables")]
    pub tables: std::collections::BTreeMap<String, toml::Value>,
}

/// The gain tables of the shipped §7 laws, for the scene format's JSON
/// Schema (`[controller.<law>]`; a law added with `LAWS.register` takes the
/// same keys as the shipped laws of its mechanism).
#[derive(schemars::JsonSchema)]
#[allow(dead_code)] // a schema description only
struct LawTables {
    /// `[controller.ik_joint_pd]` (3-RRR, §7.1 + §9 (a)): `kp`, `kd`.
    ik_joint_pd: Option<LawGains>,
    /// `[controller.computed_torque]` (3-RRR, §7.1 + §9 (c)): `kp`, `kd`.
    computed_torque: Option<LawGains>,
    /// `[controller.hybrid]` (3-RRR contact task, §7.1 + §9 (e)): `kp`, `kd`, `force_gain`, `force_damping`.
    hybrid: Option<LawGains>,
    /// `[controller.redundant_computed_torque]` (3-RRR with actuated elbows, §8.3 + §9 (c)): `kp`, `kd`.
    redundant_computed_torque: Option<LawGains>,
    /// `[controller.tension_distribution]` (wire body, §7.3 + §9 (c)): `kp`, `kd`, `pretension`.
    tension_distribution: Option<LawGains>,
}

/// `[controller.<law>]` of a chapter-7 scene: the law's gains. A key the
/// scene leaves out comes from the mechanism's presets
/// (`scenes/presets/<mechanism>.toml`: the law's table, else its
/// `[default]` table, which also serves a law registered at run time).
#[derive(Debug, Clone, Copy, Default, PartialEq, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LawGains {
    /// Proportional gain (3-RRR: active-joint PD [N·m/rad]; wire: pose [1/s²]).
    pub kp: Option<f64>,
    /// Derivative gain (3-RRR [N·m·s/rad]; wire [1/s]).
    pub kd: Option<f64>,
    /// 3-RRR, `hybrid`: gain K_f on the force error (presets 0.5: on a
    /// stiff surface the error goes as (−K_f)ᵏ, so K_f < 1).
    pub force_gain: Option<f64>,
    /// 3-RRR, `hybrid`: damping K_v of the plate's speed along the push
    /// direction [N·s/m] (presets 200: the tool approaches the surface at
    /// about F_d / K_v).
    pub force_damping: Option<f64>,
    /// Wire: target pretension t₀ \[N\] of the tension distribution (absent: minimum norm).
    pub pretension: Option<f64>,
}

impl LawGains {
    /// Each key with its value, in the order of the fields.
    fn entries(&self) -> [(&'static str, Option<f64>); 5] {
        [("kp", self.kp), ("kd", self.kd), ("force_gain", self.force_gain), ("force_damping", self.force_damping), ("pretension", self.pretension)]
    }

    /// These gains, with the keys they lack taken from `under`.
    fn over(self, under: LawGains) -> LawGains {
        LawGains {
            kp: self.kp.or(under.kp),
            kd: self.kd.or(under.kd),
            force_gain: self.force_gain.or(under.force_gain),
            force_damping: self.force_damping.or(under.force_damping),
            pretension: self.pretension.or(under.pretension),
        }
    }
}

impl Structure {
    /// The [`LawGains`] keys the laws of this mechanism take (a law
    /// registered at run time gets the mechanism's whole gains struct).
    pub fn gain_keys(self) -> &'static [&'static str] {
        match self {
            Structure::Parallel3rrr => &["kp", "kd", "force_gain", "force_damping"],
            Structure::Parallel3rrrRedundant => &["kp", "kd"],
            Structure::WirePlanar4 => &["kp", "kd", "pretension"],
        }
    }

    /// The keys law `law` of this mechanism reads: the shipped 3-RRR
    /// position laws only kp and kd (the force keys are `hybrid`'s); any
    /// other law the mechanism's [`Structure::gain_keys`].
    pub fn law_keys(self, law: &str) -> &'static [&'static str] {
        match (self, law) {
            (Structure::Parallel3rrr, "ik_joint_pd" | "computed_torque") => &["kp", "kd"],
            _ => self.gain_keys(),
        }
    }

    /// The `[checks]` keys a scene of this mechanism can compute (`press`:
    /// with a 3-RRR contact task).
    pub fn check_keys(self, press: bool) -> &'static [&'static str] {
        match (self, press) {
            (Structure::Parallel3rrr, false) => &["max_tracking_error", "max_closure_drift", "max_fk_gap", "max_abnormal_stops"],
            (Structure::Parallel3rrr, true) => {
                &["max_closure_drift", "max_force_steady_error", "max_time_to_contact", "max_tangential_error", "max_abnormal_stops"]
            }
            (Structure::Parallel3rrrRedundant, _) => &["max_tracking_error", "max_closure_drift", "max_backlash_sign_changes", "max_abnormal_stops"],
            (Structure::WirePlanar4, _) => &["max_tracking_error", "min_tension", "max_abnormal_stops"],
        }
    }

    /// The presets of law `law` for this mechanism: its table in
    /// `scenes/presets/<mechanism>.toml` over the file's `[default]` table.
    pub fn preset_gains(self, law: &str) -> LawGains {
        let read = |table: &str| -> LawGains {
            crate::controllers::preset(self.name(), table).and_then(|t| toml::Value::Table(t).try_into().ok()).unwrap_or_default()
        };
        read(law).over(read("default"))
    }
}

/// `[checks]` of a chapter-7 scene: each present threshold is a pass/fail line.
#[derive(Debug, Clone, Default, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Chapter7Checks {
    /// Max plate/body position tracking error \[m\].
    pub max_tracking_error: Option<f64>,
    /// 3-RRR: max loop-closure drift \[m\].
    pub max_closure_drift: Option<f64>,
    /// 3-RRR: max gap between the measured plate and the analytic FK of the measured angles \[m\].
    pub max_fk_gap: Option<f64>,
    /// Wire: lowest allowed applied tension \[N\] (usually t_min): what the winches' drivers
    /// deliver after the `[hardware]` chain (D/A, driver gain and saturation), the tension the
    /// wires pull with.
    pub min_tension: Option<f64>,
    /// Redundant 3-RRR: most allowed sign changes of the commanded torque at the backlash joint.
    pub max_backlash_sign_changes: Option<f64>,
    /// 3-RRR contact task: max |F_n − F| over the steady window \[N\].
    pub max_force_steady_error: Option<f64>,
    /// 3-RRR contact task: latest allowed first contact \[s\] (always
    /// checked in a contact task, against the run's duration when absent: a
    /// surface the tool never touches fails it).
    pub max_time_to_contact: Option<f64>,
    /// 3-RRR contact task: max plate drift across the push direction \[m\].
    pub max_tangential_error: Option<f64>,
    /// With `[safety]`: most abnormal stops allowed (default 0: a stop fails the run).
    pub max_abnormal_stops: Option<f64>,
}

/// Summary of a chapter-7 run (`summary.json`).
#[derive(Debug, Clone, serde::Serialize)]
pub struct Chapter7Summary {
    /// Scene name.
    pub scene: String,
    /// Time simulated \[s\] (`simulation.duration`, unless an abnormal stop ended the run).
    pub duration: f64,
    /// Frames written.
    pub frames: usize,
    /// Named figures of the run.
    pub metrics: std::collections::BTreeMap<String, f64>,
    /// Every check.
    pub checks: Vec<CheckResult>,
    /// True when every check passed.
    pub passed: bool,
    /// Whether an abnormal stop ended the run before `simulation.duration`
    /// (`duration` is then the time simulated; absent from `summary.json`
    /// when false).
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub ended_early: bool,
    /// The abnormal stops of `[safety]`, with their time and cause (absent
    /// from `summary.json` when there were none).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub stop_events: Vec<crate::contact::StopRecord>,
    /// Output folder (not serialised).
    #[serde(skip)]
    pub out_dir: PathBuf,
}

impl Chapter7Summary {
    /// Writes `summary.json` (without the machine-dependent `real_time_factor`, so that it is
    /// deterministic) and moves the staged scene folder into place; returns the summary, the
    /// factor kept, naming its folder.
    pub(crate) fn finish(mut self, staging: Staging, title: &str) -> Result<Chapter7Summary, SceneError> {
        let mut json = self.clone();
        json.metrics.remove("real_time_factor");
        self.out_dir = staging.finish(title, &json)?;
        Ok(self)
    }
}

impl SceneFile for Chapter7Scene {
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

impl Chapter7Scene {
    fn invalid(&self, field: &str, value: impl std::fmt::Display, rule: &str) -> SceneError {
        SceneError::invalid(&self.path, field, value, rule)
    }

    /// The mechanism's own law, which a scene without `[controller]` runs:
    /// `ik_joint_pd` on the 3-RRR (`hybrid` in a contact task),
    /// `redundant_computed_torque` with actuated elbows,
    /// `tension_distribution` on the wire body.
    pub fn own_law(&self) -> &'static str {
        match self.mechanism.kind {
            Structure::Parallel3rrr if self.task.is_some() => "hybrid",
            Structure::Parallel3rrr => "ik_joint_pd",
            Structure::Parallel3rrrRedundant => "redundant_computed_torque",
            Structure::WirePlanar4 => "tension_distribution",
        }
    }

    /// The law the scene runs: its `[controller] kind`, else the
    /// mechanism's own law (named as its registry spells it).
    pub fn law(&self) -> Result<&'static str, SceneError> {
        law_named(&self.path, self.mechanism.kind.name(), self.controller.as_ref().map(|c| c.kind.as_str()), self.own_law())
    }

    /// The gains of the law the scene runs: `[controller.<law>]` over the
    /// mechanism's presets ([`Structure::preset_gains`]); every key the law
    /// reads ([`Structure::law_keys`]) but `pretension` must resolve (errors
    /// name `controller.<law>.<key>`).
    pub fn law_gains(&self) -> Result<(&'static str, LawGains), SceneError> {
        let law = self.law()?;
        // The table was checked at load (`validate`).
        let table = self.controller.as_ref().and_then(|c| c.tables.get(law)).and_then(|v| v.clone().try_into::<LawGains>().ok());
        let g = table.unwrap_or_default().over(self.mechanism.kind.preset_gains(law));
        let needed = self.mechanism.kind.law_keys(law);
        for (key, v) in g.entries() {
            // Every key the law reads must resolve; `pretension` is optional (absent: minimum norm).
            if v.is_none() && key != "pretension" && needed.contains(&key) {
                let file = format!("scenes/presets/{}.toml", self.mechanism.kind.name());
                return Err(self.invalid(&format!("controller.{law}.{key}"), "missing", &format!("the law needs {key}: give it in [controller.{law}] (no preset in {file})")));
            }
        }
        Ok((law, g))
    }

    /// The 3-RRR's gains of the law the scene runs ([`Chapter7Scene::law_gains`]).
    pub fn parallel_gains(&self) -> Result<ParallelGains, SceneError> {
        let (law, g) = self.law_gains()?;
        let (kp, kd) = (g.kp.unwrap_or_default(), g.kd.unwrap_or_default());
        // A law that does not read the force keys gets the presets' [default] ones (it ignores them).
        let (force_gain, force_damping) = (g.force_gain.unwrap_or_default(), g.force_damping.unwrap_or_default());
        Ok(ParallelGains { kp, kd, law, force_gain, force_damping })
    }

    /// `[reference]` or `[task]` (exactly one; a task only on the 3-RRR),
    /// `[hand]` and `[[environment.box]]` only with a task, and the task's keys.
    fn validate_task(&self) -> Result<(), SceneError> {
        let kind = self.mechanism.kind.name();
        let Some(task) = &self.task else {
            if self.reference.is_none() {
                return Err(self.invalid("reference", "missing", "a chapter-7 scene needs [reference] (the path to track), or on parallel_3rrr a [task] (a contact task)"));
            }
            for (given, field) in [(self.hand.is_some(), "hand"), (!self.environment.boxes.is_empty(), "environment"), (self.force_sensor.is_some(), "force_sensor")] {
                if given {
                    return Err(self.invalid(field, "given", "only for a contact task ([task])"));
                }
            }
            return Ok(());
        };
        if self.mechanism.kind != Structure::Parallel3rrr {
            return Err(self.invalid("task", "[task]", &format!("a contact task is for [mechanism] kind = \"parallel_3rrr\", not {kind}")));
        }
        if self.reference.is_some() {
            return Err(self.invalid("reference", "given", "a contact task ([task]) replaces [reference]: give one of them"));
        }
        if task.kind != "press" {
            return Err(self.invalid("task.kind", format!("{:?}", task.kind), "the 3-RRR plate takes kind = \"press\""));
        }
        let pos = |f: &str, v: f64| if v.is_finite() && v > 0.0 { Ok(()) } else { Err(self.invalid(f, v, "must be > 0")) };
        pos("task.force", task.force)?;
        pos("task.force_ramp", task.force_ramp.unwrap_or(PRESS_RAMP))?;
        pos("task.steady_window", task.steady_window.unwrap_or(PRESS_WINDOW))?;
        if !task.start.iter().all(|v| v.is_finite()) {
            return Err(self.invalid("task.start", format!("{:?}", task.start), "must be finite"));
        }
        if !task.tool.unwrap_or_default().iter().all(|v| v.is_finite()) {
            return Err(self.invalid("task.tool", format!("{:?}", task.tool), "must be finite"));
        }
        let Some(hand) = &self.hand else {
            return Err(self.invalid("hand", "missing", "a contact task needs [hand] (the plate's tool: radius, friction)"));
        };
        if hand.shape != "ball" {
            return Err(self.invalid("hand.shape", format!("{:?}", hand.shape), "supported: \"ball\""));
        }
        pos("hand.radius", hand.radius)?;
        for (k, v) in [("hand.friction", hand.friction), ("hand.restitution", hand.restitution)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(self.invalid(k, v, "must be >= 0"));
            }
        }
        for (i, b) in self.environment.boxes.iter().enumerate() {
            if !b.size.iter().all(|v| v.is_finite() && *v > 0.0) {
                return Err(self.invalid(&format!("environment.box[{i}].size"), format!("{:?}", b.size), "every side must be > 0"));
            }
            if !b.position.iter().chain(&b.rpy).all(|v| v.is_finite()) {
                return Err(self.invalid(&format!("environment.box[{i}]"), "position / rpy", "must be finite"));
            }
        }
        let names: Vec<&str> = self.environment.boxes.iter().map(|b| b.name.as_str()).collect();
        if !names.contains(&task.surface.as_str()) {
            return Err(self.invalid("task.surface", format!("{:?}", task.surface), &format!("must name an [[environment.box]] (boxes: {names:?})")));
        }
        // The surface's face and the tool's clearance from it.
        self.press_task(&PlanarPose::new(task.start[0], task.start[1], 0.0)).map(|_| ())
    }

    /// The 3-RRR press of `[task]` from the plate's `start` pose: the surface
    /// is the face of the named box towards the start (its outward normal in
    /// the plane), the push direction its inward normal; the tool must start
    /// clear of it.
    pub fn press_task(&self, start: &PlanarPose) -> Result<PressTask, SceneError> {
        let Some(task) = &self.task else { return Err(self.invalid("task", "missing", "a press needs [task] kind = \"press\"")) };
        let Some(hand) = &self.hand else { return Err(self.invalid("hand", "missing", "a contact task needs [hand] (the plate's tool: radius, friction)")) };
        let boxes: Vec<(Isometry3<f64>, Vector3<f64>, sim::Material)> = self
            .environment
            .boxes
            .iter()
            .map(|b| {
                let rot = nalgebra::UnitQuaternion::from_matrix(&crate::contact::box_rotation(&b.rpy));
                let pose = Isometry3::from_parts(nalgebra::Translation3::from(Vector3::from(b.position)), rot);
                (pose, Vector3::from(b.size) * 0.5, sim::Material { friction: b.friction, restitution: b.restitution })
            })
            .collect();
        let Some(i) = self.environment.boxes.iter().position(|b| b.name == task.surface) else {
            return Err(self.invalid("task.surface", format!("{:?}", task.surface), "must name an [[environment.box]]"));
        };
        let (pose, half, _) = &boxes[i];
        let offset = Vector2::from(task.tool.unwrap_or([0.0; 2]));
        let tool_at = start.position() + nalgebra::Rotation2::new(start.phi) * offset;
        let local = pose.inverse() * Point3::new(tool_at.x, tool_at.y, 0.0);
        let k = (0..3).max_by(|&a, &b| (local[a].abs() / half[a]).total_cmp(&(local[b].abs() / half[b]))).expect("three axes");
        let mut outward = Vector3::zeros();
        outward[k] = local[k].signum();
        let outward = pose.rotation * outward;
        if outward.z.abs() > 1e-6 {
            return Err(self.invalid("task.surface", format!("{:?}", task.surface), "the face towards task.start must be upright (its normal in the x–y plane of the plate)"));
        }
        let clearance = local[k].abs() - half[k] - hand.radius;
        if clearance <= 0.0 {
            return Err(self.invalid("task.start", format!("{:?}", task.start), &format!("the tool (radius {} m) starts inside or touching {:?}: move the start {:.4} m away", hand.radius, task.surface, -clearance + 1e-3)));
        }
        Ok(PressTask {
            start: *start,
            normal: -Vector2::new(outward.x, outward.y).normalize(),
            force: task.force,
            force_ramp: task.force_ramp.unwrap_or(PRESS_RAMP),
            tool_radius: hand.radius,
            tool_offset: offset,
            tool: sim::Material { friction: hand.friction, restitution: hand.restitution },
            boxes,
            steady_window: task.steady_window.unwrap_or(PRESS_WINDOW),
            force_sensor: crate::hardware::force_sensor(self.force_sensor.as_ref()).map_err(|e| self.invalid("force_sensor", "table", &e.to_string()))?,
        })
    }

    /// The actuated joints the hardware chain and `[safety]` act on: the
    /// three base joints of the 3-RRR, its six base and elbow joints with
    /// actuated elbows, or the wire body's winches.
    pub fn actuated_joints(&self) -> usize {
        match self.mechanism.kind {
            Structure::Parallel3rrr => 3,
            Structure::Parallel3rrrRedundant => 6,
            Structure::WirePlanar4 => wire_planar_4().num_wires(),
        }
    }

    /// Names of the actuated joints in stop messages, in [`Chapter7Scene::chain`]'s order.
    pub fn joint_names(&self) -> Vec<String> {
        match self.mechanism.kind {
            Structure::Parallel3rrr => (1..=3).map(|i| format!("base of arm {i}")).collect(),
            Structure::Parallel3rrrRedundant => (1..=3).map(|i| format!("base of arm {i}")).chain((1..=3).map(|i| format!("elbow of arm {i}"))).collect(),
            Structure::WirePlanar4 => (1..=self.actuated_joints()).map(|i| format!("winch {i}")).collect(),
        }
    }

    /// rapier substeps per physics step (`simulation.substeps`; default 2 on the 3-RRR, 1 on the wire body).
    pub fn substeps(&self) -> usize {
        self.simulation.substeps.unwrap_or(if self.mechanism.kind == Structure::WirePlanar4 { 1 } else { 2 })
    }

    /// The §1 hardware chain of the run: `[hardware]` with the abnormal stop
    /// of `[safety]` (errors name `hardware.<key>` or `safety.<key>`).
    pub fn chain(&self) -> Result<crate::hardware::Chain, SceneError> {
        let ranges = vec![(f64::NEG_INFINITY, f64::INFINITY); self.actuated_joints()];
        let no_ranges = format!("the actuated joints of a {} have no position limits; drop the key", self.mechanism.kind.name());
        let no_hand_force = self.task.is_none().then_some("hand_force watches the force sensor of the 3-RRR's tool: only in a contact task ([task] kind = \"press\")");
        self.hardware.chain(&self.path, self.safety.as_ref(), &crate::hardware::ActuatedJoints { ranges: &ranges, no_ranges: &no_ranges, no_hand_force })
    }

    fn validate(&self) -> Result<(), SceneError> {
        let pos = |f: &str, v: f64| if v.is_finite() && v > 0.0 { Ok(()) } else { Err(self.invalid(f, v, "must be > 0")) };
        let max_substeps = if self.mechanism.kind == Structure::WirePlanar4 { 1 } else { crate::error::MAX_SUBSTEPS };
        self.simulation.check(&self.path, max_substeps)?;
        self.validate_task()?;
        if let Some(r) = &self.reference {
            pos("reference.frequency_hz", r.frequency_hz)?;
            match self.mechanism.kind {
                Structure::Parallel3rrr | Structure::Parallel3rrrRedundant => pos("reference.radius", r.radius.unwrap_or(f64::NAN))?,
                Structure::WirePlanar4 => {
                    pos("reference.a", r.a.unwrap_or(f64::NAN))?;
                    pos("reference.b", r.b.unwrap_or(f64::NAN))?;
                }
            }
        }
        if let Some(a) = &self.actuation {
            if self.mechanism.kind != Structure::Parallel3rrrRedundant {
                return Err(self.invalid("actuation", "[actuation]", "only for [mechanism] kind = \"parallel_3rrr_redundant\""));
            }
            if !(a.backlash_band.is_finite() && a.backlash_band >= 0.0) {
                return Err(self.invalid("actuation.backlash_band", a.backlash_band, "must be >= 0"));
            }
            pos("actuation.mesh_stiffness", a.mesh_stiffness)?;
            pos("actuation.motor_inertia", a.motor_inertia)?;
            if !(a.mesh_damping.is_finite() && a.mesh_damping >= 0.0) {
                return Err(self.invalid("actuation.mesh_damping", a.mesh_damping, "must be >= 0"));
            }
            if let Some(t) = a.preload_min_torque {
                pos("actuation.preload_min_torque", t)?;
            }
        }
        if let Some(c) = &self.controller {
            let kind = self.mechanism.kind.name();
            law_named(&self.path, kind, Some(&c.kind), "")?;
            let laws = laws_of(kind);
            for (law, table) in &c.tables {
                let keys = self.mechanism.kind.law_keys(law);
                let field = format!("controller.{law}");
                if !table.is_table() {
                    return Err(self.invalid(&field, table, &format!("[controller] takes `kind` and one [controller.<law>] table of the law's gains ({})", keys.join(", "))));
                }
                if !laws.contains(&law.as_str()) {
                    return Err(self.invalid(&field, "table", &format!("not a law of a {kind} scene (one of {laws:?})")));
                }
                let g: LawGains = table.clone().try_into().map_err(|e: toml::de::Error| self.invalid(&field, "table", e.message()))?;
                for (key, v) in g.entries() {
                    let Some(v) = v else { continue };
                    if !keys.contains(&key) {
                        return Err(self.invalid(&format!("controller.{law}.{key}"), v, &format!("not a gain of the {kind} law {law} (its keys: {})", keys.join(", "))));
                    }
                    if !(v.is_finite() && v >= 0.0) {
                        return Err(self.invalid(&format!("controller.{law}.{key}"), v, "must be finite and >= 0"));
                    }
                }
            }
        }
        self.law_gains()?;
        if self.law()? == "hybrid" && self.task.is_none() {
            return Err(self.invalid(
                "controller.kind",
                "\"hybrid\"",
                "hybrid pushes the plate's tool against a surface: it needs a contact task ([task] kind = \"press\"), or name a tracking law",
            ));
        }
        let allowed = self.mechanism.kind.check_keys(self.task.is_some());
        // Every field, by its `[checks]` name: the pattern names them all, so a new field does
        // not compile until it is listed here.
        let Chapter7Checks {
            max_tracking_error,
            max_closure_drift,
            max_fk_gap,
            min_tension,
            max_backlash_sign_changes,
            max_force_steady_error,
            max_time_to_contact,
            max_tangential_error,
            max_abnormal_stops,
        } = self.checks;
        for (key, v) in [
            ("max_tracking_error", max_tracking_error),
            ("max_closure_drift", max_closure_drift),
            ("max_fk_gap", max_fk_gap),
            ("min_tension", min_tension),
            ("max_backlash_sign_changes", max_backlash_sign_changes),
            ("max_force_steady_error", max_force_steady_error),
            ("max_time_to_contact", max_time_to_contact),
            ("max_tangential_error", max_tangential_error),
            ("max_abnormal_stops", max_abnormal_stops),
        ] {
            if v.is_some() && !allowed.contains(&key) {
                let what = if self.task.is_some() { "a 3-RRR contact task" } else { self.mechanism.kind.name() };
                return Err(self.invalid(&format!("checks.{key}"), "set", &format!("not computed by {what} scene (its checks: {})", allowed.join(", "))));
            }
        }
        self.chain()?;
        crate::hardware::check_stop_limit(&self.path, self.safety.as_ref(), self.checks.max_abnormal_stops)?;
        crate::error::check_output(&self.path, self.output.frame_rate, self.output.width, self.output.height, self.simulation.duration)?;
        self.output.refuse_joint_space_keys(&self.path, "a §7 mechanism")?;
        Ok(())
    }
}

/// A plate-frame triangle (corners in Σ0) as three capsules.
fn triangle(list: &mut DrawList, c: &[Vector2<f64>; 3], z: f64, r: f64, mat: Material) {
    for i in 0..3 {
        let (a, b) = (c[i], c[(i + 1) % 3]);
        list.capsule(Point3::new(a.x, a.y, z), Point3::new(b.x, b.y, z), r, mat);
    }
}

fn p3(v: &Vector2<f64>, z: f64) -> Point3<f64> {
    Point3::new(v.x, v.y, z)
}

/// Frame of the 3-RRR: sub-arms from the measured active angles and plate,
/// the plate at the analytic FK of those angles as a ghost, the reference trail.
fn parallel_frame(model: &Parallel3Rrr, theta: &[f64; 3], plate: &PlanarPose, fk: &PlanarPose, trail: &[Point3<f64>]) -> DrawList {
    let r = 0.008;
    let mut list = DrawList::default();
    let joint = Material::solid(Color::DARK_GREY);
    let elbows = model.elbows(theta);
    let tips = model.plate_joints(plate);
    for (i, arm) in model.arms().iter().enumerate() {
        let c = crate::draw::link_color(i);
        list.capsule(p3(&arm.base, 0.0), p3(&elbows[i], 0.0), r, Material::solid(c));
        list.capsule(p3(&elbows[i], 0.0), p3(&tips[i], 0.0), r, Material::solid(c));
        list.cuboid(Isometry3::translation(arm.base.x, arm.base.y, -2.0 * r), Vector3::new(2.5 * r, 2.5 * r, r), Material::solid(Color::GREY));
        for p in [arm.base, elbows[i], tips[i]] {
            list.cylinder(p3(&p, -0.8 * r), p3(&p, 0.8 * r), 1.3 * r, joint);
        }
    }
    triangle(&mut list, &tips, 0.0, r, Material::solid(Color::rgb(0.35, 0.35, 0.4)));
    let ghost = model.plate_joints(fk);
    triangle(&mut list, &ghost, 2.0 * r, 1.3 * r, Material { color: crate::draw::GHOST_COLOR, style: Style::Ghost });
    if trail.len() > 1 {
        list.polyline(trail.to_vec(), 0.25 * r, Material::solid(Color::rgb(0.8, 0.2, 0.2)));
    }
    list
}

/// A frame of the 3-RRR press: the mechanism, its tool ball, the boxes, and
/// the measured contact force on the plate as an arrow from the ball's rim
/// (pointing out of the surface, [`crate::contact::ARROW_M_PER_N`], drawn
/// over everything).
fn press_frame(model: &Parallel3Rrr, s: &PressSample, press: &PressTask) -> DrawList {
    let mut list = parallel_frame(model, &s.theta, &s.plate, &s.plate, &[]);
    for (pose, half, _) in &press.boxes {
        list.cuboid(*pose, *half, Material::solid(Color::rgb(0.78, 0.74, 0.66)));
    }
    let centre = Point3::new(s.plate.x, s.plate.y, 0.0);
    let r = nalgebra::Rotation2::new(s.plate.phi) * press.tool_offset;
    let c = centre + Vector3::new(r.x, r.y, 0.0);
    if r.norm() > press.tool_radius {
        list.capsule(centre, c, 0.4 * press.tool_radius, Material::solid(Color::rgb(0.35, 0.35, 0.4)));
    }
    list.sphere(c, press.tool_radius, Material::solid(Color::rgb(0.35, 0.35, 0.4)));
    let f = Vector3::new(s.wrench.x, s.wrench.y, 0.0);
    if f.norm() > 0.2 {
        let from = c - f.normalize() * press.tool_radius + Vector3::z() * 2.0 * press.tool_radius;
        list.arrow(from, from - f * crate::contact::ARROW_M_PER_N, 0.004, Material { color: crate::contact::FORCE_COLOR, style: Style::Overlay });
    }
    list
}

/// The camera of the 3-RRR frames: an orthographic x–y view centred on the
/// region the drawing sweeps — base blocks, and the sub-arms and plate at the
/// IK of 48 reference poses over one period (duration, when shorter) on
/// `branches` — fitted to [`crate::draw::PLANAR_FILL`] of the frame's shorter
/// side (links of 8 mm radius as in [`parallel_frame`], base blocks of 2.5
/// radii half-width). `width` × `height` is the frame in pixels.
fn parallel_camera(model: &Parallel3Rrr, reference: &CircleReference, branches: Branches, duration: f64, width: u32, height: u32) -> Camera {
    let r = 0.008;
    let mut swept = renders::Bounds::EMPTY;
    for arm in model.arms() {
        swept.include_ball(&p3(&arm.base, 0.0), 3.6 * r);
    }
    let period = if reference.omega != 0.0 { std::f64::consts::TAU / reference.omega.abs() } else { duration };
    let span = period.min(duration).max(0.0);
    for k in 0..=48 {
        let pose = reference.at(span * k as f64 / 48.0).0;
        if let Ok(theta) = model.ik(&pose, branches) {
            for p in model.elbows(&theta).iter().chain(&model.plate_joints(&pose)) {
                swept.include_ball(&p3(p, 0.0), 1.3 * r);
            }
        }
    }
    crate::draw::fit_planar(&swept, width, height)
}

/// The colour scale of the wire frames \[N\]: the run's range of applied
/// tensions rounded out to 1-2-5 ticks (13–25 N reads 12–26 N in steps of
/// 2), so the colours tell the wires apart, with its colour bar.
#[derive(Debug, Clone, PartialEq)]
struct TensionScale {
    lo: f64,
    hi: f64,
    ticks: Vec<f64>,
}

impl TensionScale {
    /// The scale for applied tensions in [`lo`, `hi`] \[N\] (a flat range
    /// gets ±1 N, no range at all 0–1 N).
    fn fitting(lo: f64, hi: f64) -> TensionScale {
        let (lo, hi) = match (lo.is_finite() && hi.is_finite(), hi > lo) {
            (true, true) => (lo, hi),
            (true, false) => (lo - 1.0, lo + 1.0),
            (false, _) => (0.0, 1.0),
        };
        let step = crate::draw::nice_step((hi - lo) / 4.0);
        let (a, b) = ((lo / step).floor(), (hi / step).ceil());
        let ticks = (0..=(b - a) as usize).map(|i| ((a + i as f64) * step * 1e9).round() / 1e9).collect();
        TensionScale { lo: a * step, hi: b * step, ticks }
    }

    fn color(&self, t: f64) -> Color {
        renders::sequential_color(((t - self.lo) / (self.hi - self.lo)) as f32)
    }
}

/// Frame of the wire body: frame anchors, wires coloured by tension on
/// `scale` (with its colour bar), the body, its reference (ghost) and trail.
fn wire_frame(model: &WireMechanism, pose: &PlanarPose, reference: &PlanarPose, tensions: &[f64], trail: &[Point3<f64>], scale: &TensionScale, text: crate::draw::TextSizes) -> DrawList {
    let mut list = DrawList::default();
    let body: Vec<Vector2<f64>> = model.wires().iter().map(|w| pose.transform_point(&w.attachment)).collect();
    for (i, w) in model.wires().iter().enumerate() {
        list.sphere(p3(&w.anchor, 0.0), 0.015, Material::solid(Color::DARK_GREY));
        list.capsule(p3(&w.anchor, 0.0), p3(&body[i], 0.0), 0.004, Material::solid(scale.color(tensions[i])));
    }
    list.color_bar("wire tension", "N", scale.lo, scale.hi, &scale.ticks, renders::sequential_color, text.small);
    let half = model.wires().iter().map(|w| w.attachment.abs().max()).fold(0.0f64, f64::max).max(0.01);
    let rot = nalgebra::UnitQuaternion::from_axis_angle(&Vector3::z_axis(), pose.phi);
    list.cuboid(
        Isometry3::from_parts(nalgebra::Translation3::new(pose.x, pose.y, -0.01), rot),
        Vector3::new(half, half, 0.01),
        Material::solid(Color::rgb(0.16, 0.40, 0.72)),
    );
    let rrot = nalgebra::UnitQuaternion::from_axis_angle(&Vector3::z_axis(), reference.phi);
    list.cuboid(
        Isometry3::from_parts(nalgebra::Translation3::new(reference.x, reference.y, 0.02), rrot),
        Vector3::new(1.05 * half, 1.05 * half, 0.012),
        Material { color: crate::draw::GHOST_COLOR, style: Style::Ghost },
    );
    if trail.len() > 1 {
        list.polyline(trail.to_vec(), 0.002, Material::solid(Color::rgb(0.8, 0.2, 0.2)));
    }
    list
}

/// Adds the title and time stamp, renders `list` and writes it as the next
/// `frames/NNNNNN.png` under `dir`.
#[allow(clippy::too_many_arguments)]
/// §7.1 the branch combination whose IK of the start pose `p0` lies
/// farthest from both singularity types (min of the two distances); an error
/// naming `reference.centre` when no branch reaches it.
fn start_branches(scene: &Chapter7Scene, model: &Parallel3Rrr, p0: &PlanarPose) -> Result<Branches, SceneError> {
    model
        .most_dexterous_branches(p0)
        .ok_or_else(|| {
            let field = if scene.task.is_some() { "task.start" } else { "reference.centre" };
            scene.invalid(field, format!("({:.4}, {:.4})", p0.x, p0.y), "start pose is unreachable for every branch")
        })
}

/// Extent of the exported wire workspace grid, both axes \[m\] (inside the 1 m frame).
const WORKSPACE_RANGE: (f64, f64) = (-0.45, 0.45);
/// Default ramp time of a 3-RRR press's force reference \[s\].
const PRESS_RAMP: f64 = 0.3;
/// Default steady window of a 3-RRR press \[s\].
const PRESS_WINDOW: f64 = 0.25;
/// Cells per axis of the exported wire workspace grid.
const WORKSPACE_CELLS: usize = 91;
/// §7.3 the wrench-feasible workspace grid as a slide plot: feasible
/// cells coloured by their tension margin \[N\] (colour bar), infeasible
/// cells light red, axes in m at equal aspect, the reference path `path`
/// \[m\] in black; `width` × `height` px.
fn workspace_map(grid: &mechanics::wire::WorkspaceGrid, path: &[Vector2<f64>], title: &str, width: u32, height: u32) -> renders::plot::FieldMap {
    let (mut px, mut py): (Vec<f64>, Vec<f64>) = path.iter().map(|p| (p.x, p.y)).unzip();
    if let (Some(&x), Some(&y)) = (px.first(), py.first()) {
        px.push(x);
        py.push(y);
    }
    renders::plot::FieldMap {
        title: format!("{title} — wrench-feasible workspace (φ = 0): {:.0} % feasible", 100.0 * grid.feasible_fraction()),
        x_label: ("body x".into(), "m".into()),
        y_label: ("body y".into(), "m".into()),
        xs: grid.x.clone(),
        ys: grid.y.clone(),
        values: grid.margin.clone(),
        value_label: ("tension margin".into(), "N".into()),
        negative: "infeasible: a wire tension below tₘᵢₙ".into(),
        curves: vec![("reference path".into(), px, py)],
        width,
        height,
    }
}

/// One more tick `k` of `ticks` done; `progress` every 100 ticks.
fn count_tick(k: &mut usize, ticks: usize, progress: &mut dyn FnMut(f64)) {
    *k += 1;
    if k.is_multiple_of(100) {
        progress(*k as f64 / ticks.max(1) as f64);
    }
}

#[allow(clippy::too_many_arguments)]
fn save_frame(
    frames: &mut FrameRenderer,
    mut list: DrawList,
    camera: &Camera,
    (w, h): (u32, u32),
    title: &str,
    t: crate::draw::FrameTime,
    dir: &Path,
    count: &mut usize,
) -> Result<(), renders::RenderError> {
    let text = crate::draw::TextSizes::for_height(h);
    list.title(title, text.title);
    list.time_stamp_every(t.t, t.period, text.label);
    let img = frames.get(w, h)?.render(&list, camera)?;
    renders::save_png_atomic(&img, &dir.join("frames").join(format!("{count:06}.png")))?;
    *count += 1;
    Ok(())
}

/// Runs a chapter-7 scene and writes `<out>/<name>/{log.csv, summary.json, plots/, frames/}`.
///
/// A run that stops with an error or a panic keeps what it wrote in
/// `<out>/<scene>.failed/` (see [`crate::output`]).
pub fn run_chapter7(
    scene: &Chapter7Scene,
    out: &Path,
    with_frames: bool,
    frames: &mut FrameRenderer,
    progress: &mut dyn FnMut(f64),
) -> Result<Chapter7Summary, SceneError> {
    crate::output::start_run(&scene.path);
    crate::output::keep_failure(run_chapter7_staged(scene, out, with_frames, frames, progress))
}

/// The body of [`run_chapter7`].
fn run_chapter7_staged(
    scene: &Chapter7Scene,
    out: &Path,
    with_frames: bool,
    frames: &mut FrameRenderer,
    progress: &mut dyn FnMut(f64),
) -> Result<Chapter7Summary, SceneError> {
    let name = scene.name.clone();
    let sim_err = |source| SceneError::Sim { scene: name.clone(), source };
    let render_err = |source| SceneError::Render { scene: name.clone(), source };
    std::fs::create_dir_all(out).map_err(io_err(out))?;
    let title = crate::draw::title_of(&scene.name, &scene.title);
    let frame_period = 1.0 / scene.output.frame_rate;
    let guard = crate::guard::Guard::new(&name, scene.simulation.dt, scene.simulation.dt);
    // Size of the reference path, floored at 1 cm: the divergence bound's scale.
    let path = scene.reference.as_ref();
    let scale = path.map_or([None; 3], |r| [r.radius, r.a, r.b]).into_iter().flatten().fold(0.01f64, f64::max);
    const SCALE_BASIS: &str = "max(1 cm, the reference's radius or half-axes)";
    let want_frames = with_frames && scene.output.frame_rate > 0.0;
    let staging = Staging::new(out, &name, want_frames)?.animated(&scene.output);
    let omega = 2.0 * std::f64::consts::PI * path.map_or(0.0, |r| r.frequency_hz);
    let c = Vector2::from(path.map_or([0.0; 2], |r| r.centre));
    let every = if want_frames { ((1.0 / (scene.output.frame_rate * scene.simulation.dt)).round() as usize).max(1) } else { usize::MAX };
    let (w, h) = (scene.output.width, scene.output.height);
    let mut metrics = std::collections::BTreeMap::new();
    let mut checks = Vec::new();
    let mut row: Vec<f64> = Vec::with_capacity(32);
    let mut n_frames = 0;
    let mut series: Vec<(String, Vec<f64>)> = Vec::new();
    let mut t_axis = Vec::new();
    // The plotted series keep every `stride`-th tick, the trail every 20·stride-th.
    let ticks = (scene.simulation.duration / scene.simulation.dt).round() as usize;
    let stride = crate::guard::plot_stride(ticks);
    let log_path = staging.dir.join("log.csv");
    let mut failure = None;
    let mut stops: Vec<sim::StopEvent> = Vec::new();
    // Stops of a second run that a scene asks for (the redundant 3-RRR without its preload).
    let mut other_stops: Vec<crate::contact::StopRecord> = Vec::new();
    // Ticks the run took (fewer than `ticks` when an abnormal stop ended it).
    let ticks_run: usize;

    match scene.mechanism.kind {
        Structure::Parallel3rrr if scene.task.is_some() => {
            let task = scene.task.as_ref().expect("matched");
            let model = parallel_3rrr();
            let start = PlanarPose::new(task.start[0], task.start[1], 0.0);
            let branches = start_branches(scene, &model, &start)?;
            let press = scene.press_task(&start)?;
            let gains = scene.parallel_gains()?;
            let opts = ParallelOptions { dt: scene.simulation.dt, substeps: scene.substeps() };
            let chain = scene.chain()?;
            let mut log = LogFile::create(&log_path, &["t", "x", "y", "phi", "f_x", "f_y", "m_z", "f_n", "f_n_ref", "theta_1", "theta_2", "theta_3", "tau_1", "tau_2", "tau_3", "closure", "drives_on"])?;
            let camera = parallel_camera(&model, &CircleReference { centre: start.position(), radius: 0.0, omega: 0.0, phi: 0.0 }, branches, scene.simulation.duration, w, h);
            let (mut f_n, mut f_ref, mut clos) = (Vec::new(), Vec::new(), Vec::new());
            let mut k = 0usize;
            let run = run_press_observed(
                &model,
                opts,
                &press,
                branches,
                gains,
                &chain,
                scene.simulation.duration,
                &mut until_error(&mut failure, |s: &PressSample| {
                    guard.finite(k, "plate pose and joint angles", &[s.plate.x, s.plate.y, s.plate.phi, s.theta[0], s.theta[1], s.theta[2]])?;
                    guard.deviation(k, "plate distance from its start", (s.plate.position() - start.position()).norm(), scale, SCALE_BASIS)?;
                    guard.finite(k, "joint torques τ and contact force", &[s.tau[0], s.tau[1], s.tau[2], s.force])?;
                    row.clear();
                    row.extend([s.t, s.plate.x, s.plate.y, s.plate.phi, s.wrench.x, s.wrench.y, s.wrench.z, s.force, s.force_ref]);
                    row.extend(s.theta);
                    row.extend(s.tau);
                    row.extend([s.closure, f64::from(u8::from(s.drives_on))]);
                    log.row(&row)?;
                    if k.is_multiple_of(stride) {
                        t_axis.push(s.t);
                        f_n.push(s.force);
                        f_ref.push(s.force_ref);
                        clos.push(s.closure.max(1e-16));
                    }
                    if want_frames && k.is_multiple_of(every) {
                        let list = press_frame(&model, s, &press);
                        save_frame(frames, list, &camera, (w, h), &title, crate::draw::FrameTime { t: s.t, period: frame_period }, &staging.dir, &mut n_frames).map_err(render_err)?;
                    }
                    count_tick(&mut k, ticks, progress);
                    Ok(())
                }),
            )
            .map_err(sim_err)?;
            failure.take().map_or(Ok(()), Err)?;
            stops.clone_from(&run.stops);
            ticks_run = k;
            log.finish()?;
            series.push(("loop-closure error [m]".into(), clos));
            series.push(("F_n, measured [N]".into(), f_n));
            series.push(("F_d, reference [N]".into(), f_ref));
            let first = run.first_contact.unwrap_or(f64::INFINITY);
            metrics.insert("force_steady_error_n".into(), run.force_steady_error);
            metrics.insert("force_steady_mean_n".into(), run.force_steady_mean);
            metrics.insert("time_to_contact_s".into(), first);
            metrics.insert("max_closure_drift_m".into(), run.max_closure);
            metrics.insert("max_tangential_error_m".into(), run.max_tangential);
            metrics.insert("real_time_factor".into(), k as f64 * scene.simulation.dt / run.wall_s.max(1e-9));
            let c = &scene.checks;
            checks.extend(CheckResult::if_set("max_force_steady_error", run.force_steady_error, c.max_force_steady_error, true).map(|c| c.with_unit("N")));
            // Every contact task must touch its surface: never a silent pass.
            checks.push(CheckResult::new("max_time_to_contact", first, c.max_time_to_contact.unwrap_or(scene.simulation.duration), true).with_unit("s"));
            checks.extend(CheckResult::if_set("max_tangential_error", run.max_tangential, c.max_tangential_error, true).map(|c| c.with_unit("m")));
            checks.extend(CheckResult::if_set("max_closure_drift", run.max_closure, c.max_closure_drift, true));
        }
        Structure::Parallel3rrr => {
            let model = parallel_3rrr();
            let reference = CircleReference { centre: c, radius: path.and_then(|r| r.radius).unwrap_or(0.0), omega, phi: 0.0 };
            let branches = start_branches(scene, &model, &reference.at(0.0).0)?;
            let gains = scene.parallel_gains()?;
            let opts = ParallelOptions { dt: scene.simulation.dt, substeps: scene.substeps() };
            let chain = scene.chain()?;
            let mut log = LogFile::create(&log_path, &["t", "x_ref", "y_ref", "x", "y", "phi", "x_fk", "y_fk", "phi_fk", "theta_1", "theta_2", "theta_3", "tau_1", "tau_2", "tau_3", "closure", "drives_on"])?;
            let camera = parallel_camera(&model, &reference, branches, scene.simulation.duration, w, h);
            let mut trail = Vec::new();
            let (mut err, mut clos) = (Vec::new(), Vec::new());
            let mut k = 0usize;
            let run = run_circle_observed(
                &model,
                opts,
                &reference,
                branches,
                gains,
                &chain,
                scene.simulation.duration,
                &mut until_error(&mut failure, |s: &ParallelSample| {
                    guard.finite(k, "plate pose and joint angles", &[s.plate.x, s.plate.y, s.plate.phi, s.theta[0], s.theta[1], s.theta[2]])?;
                    guard.deviation(k, "plate distance from its reference", (s.plate.position() - s.reference.position()).norm(), scale, SCALE_BASIS)?;
                    guard.finite(k, "joint torques τ", &s.tau)?;
                    log.row(&[
                        s.t, s.reference.x, s.reference.y, s.plate.x, s.plate.y, s.plate.phi, s.fk.x, s.fk.y, s.fk.phi,
                        s.theta[0], s.theta[1], s.theta[2], s.tau[0], s.tau[1], s.tau[2], s.closure, f64::from(u8::from(s.drives_on)),
                    ])?;
                    if k.is_multiple_of(stride) {
                        t_axis.push(s.t);
                        err.push((s.plate.position() - s.reference.position()).norm().max(1e-16));
                        clos.push(s.closure.max(1e-16));
                    }
                    if k.is_multiple_of(20 * stride) {
                        trail.push(Point3::new(s.plate.x, s.plate.y, 0.02));
                    }
                    if want_frames && k.is_multiple_of(every) {
                        let list = parallel_frame(&model, &s.theta, &s.plate, &s.fk, &trail);
                        save_frame(frames, list, &camera, (w, h), &title, crate::draw::FrameTime { t: s.t, period: frame_period }, &staging.dir, &mut n_frames).map_err(render_err)?;
                    }
                    count_tick(&mut k, ticks, progress);
                    Ok(())
                }),
            )
            .map_err(sim_err)?;
            failure.take().map_or(Ok(()), Err)?;
            stops.clone_from(&run.stops);
            ticks_run = k;
            log.finish()?;
            series.push(("plate position error [m]".into(), err));
            series.push(("loop-closure error [m]".into(), clos));
            metrics.insert("max_tracking_error_m".into(), run.max_tracking);
            metrics.insert("max_closure_drift_m".into(), run.max_closure);
            metrics.insert("max_fk_gap_m".into(), run.max_fk_gap);
            metrics.insert("real_time_factor".into(), k as f64 * scene.simulation.dt / run.wall_s.max(1e-9));
            checks.extend(CheckResult::if_set("max_tracking_error", run.max_tracking, scene.checks.max_tracking_error, true).map(|c| c.with_unit("m")));
            checks.extend(CheckResult::if_set("max_closure_drift", run.max_closure, scene.checks.max_closure_drift, true));
            checks.extend(CheckResult::if_set("max_fk_gap", run.max_fk_gap, scene.checks.max_fk_gap, true));
        }
        Structure::Parallel3rrrRedundant => {
            let model = parallel_3rrr();
            let reference = CircleReference { centre: c, radius: path.and_then(|r| r.radius).unwrap_or(0.0), omega, phi: 0.0 };
            let branches = start_branches(scene, &model, &reference.at(0.0).0)?;
            let spec = scene.actuation.clone().unwrap_or(ActuationSpec {
                backlash_band: 0.0,
                mesh_stiffness: mesh_stiffness(),
                mesh_damping: mesh_damping(),
                motor_inertia: motor_inertia(),
                preload_min_torque: None,
                compare_without_preload: false,
            });
            const JOINT: usize = mechanics::actuation::base_joint(0);
            let backlash = Backlash {
                joint: JOINT,
                band: spec.backlash_band,
                stiffness: spec.mesh_stiffness,
                damping: spec.mesh_damping,
                motor_inertia: spec.motor_inertia,
                substeps: 10,
            };
            let internal = spec.preload_min_torque.map_or(InternalForce::None, |t| InternalForce::Preload { joint: JOINT, sign: 1.0, min_torque: t });
            let (law, g) = scene.law_gains()?;
            let gains = TaskGains { kp: g.kp.unwrap_or_default(), kd: g.kd.unwrap_or_default(), law };
            let opts = ParallelOptions { dt: scene.simulation.dt, substeps: scene.substeps() };
            let settle = 1.0f64.min(0.25 * scene.simulation.duration);
            if spec.compare_without_preload {
                let loose = run_circle_redundant_observed(
                    &model,
                    opts,
                    &reference,
                    branches,
                    gains,
                    InternalForce::None,
                    Some(backlash),
                    &scene.chain()?,
                    scene.simulation.duration,
                    settle,
                    &mut |_| std::ops::ControlFlow::Continue(()),
                )
                .map_err(sim_err)?;
                // A comparison run that an abnormal stop cut short has no figures to compare.
                let whole = loose.stops.is_empty();
                metrics.insert("max_tracking_error_no_preload_m".into(), if whole { loose.max_tracking } else { f64::NAN });
                metrics.insert("backlash_sign_changes_no_preload".into(), if whole { loose.sign_changes as f64 } else { f64::NAN });
                let names = scene.joint_names();
                other_stops.extend(loose.stops.iter().map(|e| {
                    let r = crate::contact::StopRecord::of(e, &names);
                    crate::contact::StopRecord { cause: format!("run without preload: {}", r.cause), ..r }
                }));
            }
            let mut log = LogFile::create(
                &log_path,
                &[
                    "t", "x_ref", "y_ref", "x", "y", "phi", "x_fk", "y_fk", "phi_fk", "theta_1", "theta_2", "theta_3", "tau_theta_1", "tau_alpha_1",
                    "tau_theta_2", "tau_alpha_2", "tau_theta_3", "tau_alpha_3", "tau_link_theta_1", "backlash_gap", "drives_on",
                ],
            )?;
            let camera = parallel_camera(&model, &reference, branches, scene.simulation.duration, w, h);
            let mut trail = Vec::new();
            let (mut err, mut clos) = (Vec::new(), Vec::new());
            let mut k = 0usize;
            let run = run_circle_redundant_observed(
                &model,
                opts,
                &reference,
                branches,
                gains,
                internal,
                Some(backlash),
                &scene.chain()?,
                scene.simulation.duration,
                settle,
                &mut until_error(&mut failure, |s: &RedundantSample| {
                    guard.finite(k, "plate pose and joint angles", &[s.plate.x, s.plate.y, s.plate.phi, s.theta[0], s.theta[1], s.theta[2]])?;
                    guard.deviation(k, "plate distance from its reference", (s.plate.position() - s.reference.position()).norm(), scale, SCALE_BASIS)?;
                    guard.finite(k, "commanded torques", &s.commanded)?;
                    row.clear();
                    row.extend([s.t, s.reference.x, s.reference.y, s.plate.x, s.plate.y, s.plate.phi, s.fk.x, s.fk.y, s.fk.phi, s.theta[0], s.theta[1], s.theta[2]]);
                    row.extend(s.commanded);
                    row.extend([s.applied[JOINT], s.backlash_gap, f64::from(u8::from(s.drives_on))]);
                    log.row(&row)?;
                    if k.is_multiple_of(stride) {
                        t_axis.push(s.t);
                        err.push((s.plate.position() - s.reference.position()).norm().max(1e-16));
                        clos.push((s.plate.position() - s.fk.position()).norm().max(1e-16));
                    }
                    if k.is_multiple_of(20 * stride) {
                        trail.push(Point3::new(s.plate.x, s.plate.y, 0.02));
                    }
                    if want_frames && k.is_multiple_of(every) {
                        let list = parallel_frame(&model, &s.theta, &s.plate, &s.fk, &trail);
                        save_frame(frames, list, &camera, (w, h), &title, crate::draw::FrameTime { t: s.t, period: frame_period }, &staging.dir, &mut n_frames).map_err(render_err)?;
                    }
                    count_tick(&mut k, ticks, progress);
                    Ok(())
                }),
            )
            .map_err(sim_err)?;
            failure.take().map_or(Ok(()), Err)?;
            stops.clone_from(&run.stops);
            ticks_run = k;
            log.finish()?;
            series.push(("plate position error [m]".into(), err));
            series.push(("plate vs FK of measured angles [m]".into(), clos));
            // The figures after `settle` s: none when an abnormal stop ended the run before.
            let settled = |v: f64| if k as f64 * scene.simulation.dt > settle { v } else { f64::NAN };
            let (tracking, sign_changes) = (settled(run.max_tracking), settled(run.sign_changes as f64));
            metrics.insert("max_tracking_error_m".into(), tracking);
            metrics.insert("max_closure_drift_m".into(), run.max_closure);
            metrics.insert("max_internal_wrench_residual".into(), run.max_wrench_residual);
            metrics.insert("backlash_sign_changes".into(), sign_changes);
            metrics.insert("backlash_ticks_teeth_apart".into(), settled(run.ticks_apart as f64));
            checks.extend(CheckResult::if_set("max_tracking_error", tracking, scene.checks.max_tracking_error, true).map(|c| c.with_unit("m")));
            checks.extend(CheckResult::if_set("max_closure_drift", run.max_closure, scene.checks.max_closure_drift, true));
            checks.extend(CheckResult::if_set("max_backlash_sign_changes", sign_changes, scene.checks.max_backlash_sign_changes, true));
        }
        Structure::WirePlanar4 => {
            let model = wire_planar_4();
            let reference = FigureEight {
                centre: c,
                a: path.and_then(|r| r.a).unwrap_or(0.0),
                b: path.and_then(|r| r.b).unwrap_or(0.0),
                omega,
                phi: 0.0,
            };
            check_reference(&model, &reference, scene.simulation.dt, scene.simulation.duration).map_err(sim_err)?;
            let (law, g) = scene.law_gains()?;
            let objective = g.pretension.map_or(TensionObjective::MinNorm, TensionObjective::Pretension);
            let gains = WireGains { kp: g.kp.unwrap_or_default(), kd: g.kd.unwrap_or_default(), objective, law };
            let m = model.num_wires();
            let columns: Vec<String> = ["t", "x_ref", "y_ref", "x", "y", "phi"]
                .map(String::from)
                .into_iter()
                .chain((1..=m).flat_map(|i| [format!("tension_{i}"), format!("length_{i}")]))
                .chain(["drives_on".to_string()])
                .collect();
            let mut log = LogFile::create(&log_path, &columns)?;
            let camera = Camera::planar_xy(Point3::origin(), 0.6);
            let mut trail = Vec::new();
            let mut err = Vec::new();
            let mut tens: Vec<Vec<f64>> = vec![Vec::new(); m];
            let mut path: Vec<Vector2<f64>> = Vec::new();
            // Frames are drawn after the run, when the range of the tensions
            // (the colour scale) is known: the sample and trail length of each.
            let mut frame_states: Vec<(WireSample, usize)> = Vec::new();
            let (mut t_lo, mut t_hi) = (f64::INFINITY, f64::NEG_INFINITY);
            let mut k = 0usize;
            let run = run_figure_eight_observed(
                &model,
                &reference,
                gains,
                &scene.chain()?,
                scene.simulation.dt,
                scene.simulation.duration,
                &mut until_error(&mut failure, |s: &WireSample| {
                    guard.finite(k, "body pose", &[s.pose.x, s.pose.y, s.pose.phi])?;
                    guard.deviation(k, "body distance from its reference", (s.pose.position() - s.reference.position()).norm(), scale, SCALE_BASIS)?;
                    guard.finite(k, "wire tensions", &s.applied)?;
                    row.clear();
                    row.extend([s.t, s.reference.x, s.reference.y, s.pose.x, s.pose.y, s.pose.phi]);
                    for i in 0..m {
                        row.extend([s.applied[i], s.lengths[i]]);
                    }
                    row.push(f64::from(u8::from(s.drives_on)));
                    log.row(&row)?;
                    if k.is_multiple_of(stride) {
                        t_axis.push(s.t);
                        err.push((s.pose.position() - s.reference.position()).norm().max(1e-16));
                        for i in 0..m {
                            tens[i].push(s.applied[i]);
                        }
                        path.push(s.reference.position());
                    }
                    if k.is_multiple_of(20 * stride) {
                        trail.push(Point3::new(s.pose.x, s.pose.y, 0.03));
                    }
                    for &a in &s.applied {
                        (t_lo, t_hi) = (t_lo.min(a), t_hi.max(a));
                    }
                    if want_frames && k.is_multiple_of(every) {
                        frame_states.push((s.clone(), trail.len()));
                    }
                    count_tick(&mut k, ticks, progress);
                    Ok(())
                }),
            )
            .map_err(sim_err)?;
            failure.take().map_or(Ok(()), Err)?;
            stops.clone_from(&run.stops);
            ticks_run = k;
            log.finish()?;
            let scale = TensionScale::fitting(t_lo, t_hi);
            for (s, trail_len) in &frame_states {
                let list = wire_frame(&model, &s.pose, &s.reference, &s.applied, &trail[..*trail_len], &scale, crate::draw::TextSizes::for_height(h));
                save_frame(frames, list, &camera, (w, h), &title, crate::draw::FrameTime { t: s.t, period: frame_period }, &staging.dir, &mut n_frames)
                    .map_err(render_err)?;
            }
            series.push(("body position error [m]".into(), err));
            for (i, t) in tens.into_iter().enumerate() {
                series.push((format!("tension {} [N]", i + 1), t));
            }
            metrics.insert("max_tracking_error_m".into(), run.max_tracking);
            metrics.insert("min_commanded_tension_n".into(), run.min_commanded);
            metrics.insert("min_applied_tension_n".into(), run.min_applied);
            checks.extend(CheckResult::if_set("max_tracking_error", run.max_tracking, scene.checks.max_tracking_error, true).map(|c| c.with_unit("m")));
            checks.extend(CheckResult::if_set("min_tension", run.min_applied, scene.checks.min_tension, false));
            // §7.3 wrench-feasible workspace (φ = 0, gravity only) as data and image.
            let grid = model.workspace(WORKSPACE_RANGE, WORKSPACE_RANGE, WORKSPACE_CELLS, WORKSPACE_CELLS, 0.0, &model.gravity_wrench());
            write_atomic(&staging.dir.join("workspace.csv"), grid.to_csv().as_bytes())?;
            let map = workspace_map(&grid, &path, &crate::draw::title_of(&scene.name, &scene.title), w, h);
            for file in ["workspace.png", "workspace.svg"] {
                map.save(&staging.dir.join(file)).map_err(|source| SceneError::Plot { scene: name.clone(), plot: file.into(), source })?;
            }
            metrics.insert("workspace_feasible_fraction".into(), grid.feasible_fraction());
        }
    }

    let stop_events = stop_books(scene.safety.is_some(), &stops, &other_stops, &scene.joint_names(), scene.checks.max_abnormal_stops, &mut metrics, &mut checks);
    progress(1.0);
    // The series in N: a press's normal force, or the wire tensions.
    let newtons = if scene.task.is_some() { ("normal force", "F_n", "force_vs_time") } else { ("wire tensions", "tension", "tensions") };
    write_plots(&staging.dir.join("plots"), &name, &crate::draw::title_of(&scene.name, &scene.title), &t_axis, &series, newtons)?;
    let passed = checks.iter().all(|c| c.pass);
    let summary = Chapter7Summary {
        scene: name,
        duration: if ticks_run < ticks { ticks_run as f64 * scene.simulation.dt } else { scene.simulation.duration },
        ended_early: ticks_run < ticks,
        frames: n_frames,
        metrics,
        checks,
        passed,
        stop_events,
        out_dir: PathBuf::new(),
    };
    summary.finish(staging, &crate::draw::title_of(&scene.name, &scene.title))
}

/// The books of a run's abnormal stops (`stops`, joints named by `names`,
/// and `others`, the stops of a second run the scene asked for) when the
/// scene has `[safety]`: the metric `abnormal_stops`, the check
/// `max_abnormal_stops` (limit `allowed`, default 0: a stop fails the run)
/// and the stop records of `summary.json`. Nothing without `[safety]`.
pub(crate) fn stop_books(
    safety: bool,
    stops: &[sim::StopEvent],
    others: &[crate::contact::StopRecord],
    names: &[String],
    allowed: Option<f64>,
    metrics: &mut std::collections::BTreeMap<String, f64>,
    checks: &mut Vec<CheckResult>,
) -> Vec<crate::contact::StopRecord> {
    if !safety {
        return Vec::new();
    }
    let records: Vec<crate::contact::StopRecord> = stops.iter().map(|e| crate::contact::StopRecord::of(e, names)).chain(others.iter().cloned()).collect();
    metrics.insert("abnormal_stops".into(), records.len() as f64);
    checks.extend(crate::hardware::stop_check("max_abnormal_stops", true, records.len(), allowed));
    records
}

/// `plots/`: `errors` (the series in m, log scale) and, when there are
/// series in N, a plot of them titled, labelled and named by `newtons`
/// (title, y label, file).
fn write_plots(dir: &Path, scene: &str, title: &str, t: &[f64], series: &[(String, Vec<f64>)], newtons: (&str, &str, &str)) -> Result<(), SceneError> {
    use renders::plot::{LinePlot, Series};
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let plot_err = |plot: &str| {
        let plot = plot.to_string();
        move |source| SceneError::Plot { scene: scene.into(), plot, source }
    };
    let (errors, rest): (Vec<_>, Vec<_>) = series.iter().partition(|(n, _)| n.ends_with("[m]"));
    let mut p = LinePlot::new(format!("{title} — errors"), ("time", "s"), ("error", "m"));
    for (n, v) in &errors {
        p = p.error(n, t, v, true);
    }
    for ext in ["png", "svg"] {
        p.save(&dir.join(format!("errors.{ext}"))).map_err(plot_err("errors"))?;
    }
    if !rest.is_empty() {
        let (what, label, file) = newtons;
        let mut p = LinePlot::new(format!("{title} — {what}"), ("time", "s"), (label, "N"));
        for (i, (n, v)) in rest.iter().enumerate() {
            p = p.series(Series::new(n.as_str(), t.to_vec(), v.clone()).color(Color::palette(i)));
        }
        for ext in ["png", "svg"] {
            p.save(&dir.join(format!("{file}.{ext}"))).map_err(plot_err(file))?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every §7 presets file is gain tables of its mechanism's laws (and
    /// `[default]`) with only the keys those laws take; every shipped law
    /// has its table, and `[default]` gives kp and kd, so a law registered
    /// at run time has gains too.
    #[test]
    fn presets_of_the_chapter7_mechanisms_are_gain_tables_of_their_laws() {
        for kind in [Structure::Parallel3rrr, Structure::Parallel3rrrRedundant, Structure::WirePlanar4] {
            let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("presets").join(format!("{}.toml", kind.name()));
            let table: toml::Table = std::fs::read_to_string(&file).unwrap().parse().unwrap();
            let laws = laws_of(kind.name());
            for (law, t) in &table {
                assert!(law == "default" || laws.contains(&law.as_str()), "{}: [{law}] is no law of it ({laws:?})", file.display());
                let g: LawGains = t.clone().try_into().unwrap_or_else(|e| panic!("{}: [{law}]: {e}", file.display()));
                for (key, v) in g.entries() {
                    assert!(v.is_none() || kind.gain_keys().contains(&key), "{}: [{law}] {key}", file.display());
                }
            }
            for law in laws.iter().copied().chain(["registered_later"]) {
                let g = kind.preset_gains(law);
                assert!(g.kp.is_some_and(|v| v > 0.0) && g.kd.is_some_and(|v| v > 0.0), "{}: {law}: {g:?}", kind.name());
                assert!(law == "registered_later" || table.contains_key(law), "{}: no [{law}]", file.display());
            }
        }
        // The hybrid law's force loop is in the 3-RRR's presets.
        let h = Structure::Parallel3rrr.preset_gains("hybrid");
        assert_eq!((h.force_gain, h.force_damping), (Some(0.5), Some(200.0)));
    }

    /// The wire colour scale fits the run's tensions: 13.5–25.3 N reads
    /// 12–26 N with ticks every 2 N, and the two ends of the range get
    /// colours far apart (the old 5–100 N scale gave both near-equal blues).
    #[test]
    fn tension_scale_fits_the_run_and_tells_the_wires_apart() {
        let s = TensionScale::fitting(13.5, 25.3);
        assert_eq!((s.lo, s.hi), (12.0, 26.0));
        assert_eq!(s.ticks, vec![12.0, 14.0, 16.0, 18.0, 20.0, 22.0, 24.0, 26.0]);
        let (a, b) = (s.color(13.5), s.color(25.3));
        let d = ((a.r - b.r).powi(2) + (a.g - b.g).powi(2) + (a.b - b.b).powi(2)).sqrt();
        assert!(d > 0.5, "colours of 13.5 and 25.3 N differ by {d}");
        let flat = TensionScale::fitting(15.0, 15.0);
        assert!(flat.lo < 15.0 && flat.hi > 15.0 && flat.ticks.len() >= 2, "{flat:?}");
        let none = TensionScale::fitting(f64::INFINITY, f64::NEG_INFINITY);
        assert!(none.lo < none.hi, "{none:?}");
    }
}
