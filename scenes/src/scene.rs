//! The scene file format (TOML) and its validation.
//!
//! Unknown keys are rejected (a typo never silently falls back to a default);
//! every validation error names the dotted field and the rule it breaks.
//! Example: `scenes/catalog/rr_computed_torque.toml`.

use std::path::{Path, PathBuf};

use mechanics::arms::PlanarRr;
use mechanics::chain::{builtins, Model};
use mechanics::ModelError;
use serde::Deserialize;

use crate::error::{SceneError, SceneFile};

/// A whole scene file.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Scene name; also the output folder `out/<name>/`. Letters, digits, `_`, `-`.
    pub name: String,
    /// Title of its frames and report row (default: the name made readable,
    /// [`crate::draw::humanise`]: `rr_press_wall` → "RR press wall").
    #[serde(default)]
    pub title: Option<String>,
    /// One line shown by `mechlab list`.
    #[serde(default)]
    pub description: String,
    /// Labels for `mechlab run --tag T` (optional, e.g. `tags = ["contact", "fast"]`).
    #[serde(default)]
    pub tags: Vec<String>,
    /// The mechanism and its parameters.
    pub mechanism: Mechanism,
    /// Initial joint state.
    pub initial: Initial,
    /// The joint reference the controller tracks (joint-space scenes; a
    /// contact scene takes its references from `[task]` instead).
    #[serde(default)]
    pub reference: Option<Reference>,
    /// The controller and its gains.
    pub controller: Controller,
    /// §9 fixed environment boxes (walls, tables); contact scenes.
    #[serde(default)]
    pub environment: Environment,
    /// Hand collider (read by the force sensor); contact scenes.
    #[serde(default)]
    pub hand: Option<Hand>,
    /// §1 hand force sensor with an optional A/D converter; contact scenes
    /// (absent: an ideal sensor).
    #[serde(default)]
    pub force_sensor: Option<ForceSensorSpec>,
    /// §1 abnormal-stop limits of the maintenance function (absent: none).
    #[serde(default)]
    pub safety: Option<Safety>,
    /// §1 driver amplifiers, D/A and encoders ([`crate::hardware`]; absent: ideal).
    #[serde(default)]
    pub hardware: crate::hardware::Hardware,
    /// §9 contact task (press / slide / guarded); when present the scene is
    /// run by [`crate::contact`] instead of the joint-space runner.
    #[serde(default)]
    pub task: Option<Task>,
    /// Duration and rates.
    pub simulation: Simulation,
    /// Frames and image size.
    #[serde(default)]
    pub output: Output,
    /// The frames' camera (`view`, `projection`, `azimuth`, `elevation`,
    /// `fill`; [`crate::draw::fit_camera`], as in figure files); absent: the
    /// automatic fit of planar and spatial frames.
    #[serde(default)]
    pub camera: Option<crate::draw::CameraSpec>,
    /// Thresholds that make the run (and CI) fail.
    #[serde(default)]
    pub checks: Checks,
    /// The file this scene was read from (set by [`Scene::load`]).
    #[serde(skip)]
    pub path: PathBuf,
}

/// `[mechanism]`: a builtin (with parameter overrides for `planar_rr`) or a
/// model file (TOML DH table, URDF or MuJoCo MJCF, path relative to the scene file).
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Mechanism {
    /// Mechanism kind, `"serial"` ([`crate::catalog::MECHANISM_KINDS`]).
    pub kind: String,
    /// Builtin name (`mechanics::chain::builtins::BUILTIN_NAMES`, e.g. `planar_rr`, `puma560`).
    pub builtin: Option<String>,
    /// Model file: `.toml` (DH table, `scenes::model_file`), `.urdf` or `.xml` (MuJoCo MJCF).
    pub file: Option<PathBuf>,
    /// URDF/MJCF: tip link (URDF) or body or site (MJCF) of the chain, its
    /// frame the hand (needed when the tree branches).
    pub tip: Option<String>,
    /// URDF/MJCF: root link or body of the chain (default: the tree's root;
    /// MJCF: the world body).
    pub root: Option<String>,
    /// URDF: folders (relative to the scene file) searched for `package://`
    /// packages before `ROS_PACKAGE_PATH` and `AMENT_PREFIX_PATH`.
    #[serde(default)]
    pub package_path: Vec<PathBuf>,
    /// URDF/MJCF: positions of off-chain moving joints (fingers) [rad or m];
    /// unlisted ones are held at 0 (mimic joints and MJCF `<equality><joint>`
    /// followers follow their leader).
    #[serde(default)]
    pub locked: std::collections::BTreeMap<String, f64>,
    /// Link 1 length \[m\] (planar_rr only).
    l1: Option<f64>,
    /// Link 2 length \[m\] (planar_rr only).
    l2: Option<f64>,
    /// Link 1 mass \[kg\] (planar_rr only).
    m1: Option<f64>,
    /// Link 2 mass \[kg\] (planar_rr only).
    m2: Option<f64>,
    /// Joint 1 to link-1 COM \[m\] (planar_rr only).
    lg1: Option<f64>,
    /// Joint 2 to link-2 COM \[m\] (planar_rr only).
    lg2: Option<f64>,
    /// Link 1 inertia about its COM around z [kg·m²] (planar_rr only).
    i1: Option<f64>,
    /// Link 2 inertia about its COM around z [kg·m²] (planar_rr only).
    i2: Option<f64>,
    /// Gravity along −y [m/s²] (planar_rr only; 0: horizontal plane).
    gravity: Option<f64>,
    /// Capsule radius used for drawing and collision \[m\].
    #[serde(default = "default_link_radius")]
    pub link_radius: f64,
    /// Joint position limits `[lower, upper]` [rad or m], one pair per joint,
    /// replacing the model's own (a builtin's, a URDF's `<limit>`); absent:
    /// the model's. `initial.q` must lie within them; the §8 joint-limit
    /// objective and the joint margins of a redundancy scene use them.
    #[serde(default)]
    pub limits: Option<Vec<[f64; 2]>>,
    /// Enforce the model's finite position limits (`limits`, a builtin's, a
    /// URDF's `<limit lower upper>`) in the twin as engine joint-limit
    /// constraints (serial scenes; joints without finite limits stay free).
    /// Refused when no joint has finite limits. Default false: the twin
    /// matches the unconstrained analytic model.
    #[serde(default)]
    pub joint_limits: bool,
    /// Contacts between non-adjacent links of the twin (link i with link
    /// i + 2 and beyond; the hand collider counts as part of the last link;
    /// neighbours never collide). Serial scenes; refused for arms with fewer
    /// than 3 joints or without link colliders (`link_radius = 0` and no
    /// model geometry). Default false: links pass through each other.
    #[serde(default)]
    pub self_collision: bool,
    /// Apply the model's viscous joint friction b (URDF `<dynamics
    /// damping>`, MJCF joint `damping`) in the twin as engine joint damping
    /// τ = −b q̇ (§6, integrated implicitly by the engine). Refused when no
    /// joint has viscous friction. Default false: the twin matches the
    /// frictionless analytic model the residuals compare against.
    #[serde(default)]
    pub joint_damping: bool,
    /// Apply the model's Coulomb joint friction f_c (URDF `<dynamics
    /// friction>`, MJCF `frictionloss`) in the twin: the joint sticks while
    /// |τ| ≤ f_c and slides against f_c (§6 friction; an engine velocity
    /// motor with target 0 and at most f_c). Refused when no joint has
    /// Coulomb friction. Default false (the residuals compare against the
    /// frictionless model; a controller's `friction_compensation` uses the
    /// model's values either way).
    #[serde(default)]
    pub joint_friction: bool,
}

impl Mechanism {
    /// The twin's build options of this `[mechanism]` (`link_radius`,
    /// `joint_limits`, `self_collision`) with the hand collider `hand`.
    pub fn build_options(&self, hand: Option<sim::arm::HandSpec>) -> sim::builder::BuildOptions {
        sim::builder::BuildOptions {
            link_radius: self.link_radius,
            hand,
            joint_limits: self.joint_limits,
            joint_damping: self.joint_damping,
            joint_friction: self.joint_friction,
            self_collision: self.self_collision,
            ..sim::builder::BuildOptions::default()
        }
    }

    /// Checks `joint_limits`, `joint_damping`, `joint_friction` and
    /// `self_collision` against the engine model `engine` (errors name the
    /// field): limits need a joint with finite limits, damping one with
    /// viscous friction, friction one with Coulomb friction, self-collision 3
    /// or more joints and link colliders.
    pub fn check_twin_options(&self, scene: &Path, engine: &Model) -> Result<(), SceneError> {
        if self.joint_limits && !engine.joints().iter().any(|j| j.limits.is_bounded()) {
            return Err(SceneError::invalid(
                scene,
                "mechanism.joint_limits",
                true,
                "no joint of this model has finite position limits; give `mechanism.limits` or drop the key",
            ));
        }
        if self.joint_damping && !engine.joints().iter().any(|j| j.friction.viscous > 0.0) {
            return Err(SceneError::invalid(
                scene,
                "mechanism.joint_damping",
                true,
                "no joint of this model has viscous friction (URDF <dynamics damping>, MJCF joint damping); drop the key",
            ));
        }
        if self.joint_friction && !engine.joints().iter().any(|j| j.friction.coulomb > 0.0) {
            return Err(SceneError::invalid(
                scene,
                "mechanism.joint_friction",
                true,
                "no joint of this model has Coulomb friction (URDF <dynamics friction>, MJCF joint frictionloss); drop the key",
            ));
        }
        if self.self_collision {
            if engine.dof() < 3 {
                return Err(SceneError::invalid(
                    scene,
                    "mechanism.self_collision",
                    true,
                    format!("a {}-joint arm has no non-adjacent links (needs 3 or more joints)", engine.dof()),
                ));
            }
            if self.link_radius <= 0.0 && engine.joints().iter().all(|j| j.geometry.is_empty()) {
                return Err(SceneError::invalid(
                    scene,
                    "mechanism.self_collision",
                    true,
                    "the links have no colliders (link_radius = 0 and no model geometry)",
                ));
            }
        }
        Ok(())
    }

    /// The analytic chain model of this `[mechanism]` of the scene file at
    /// `scene` (model files are found relative to it), with `limits`
    /// applied, and notes on its import (URDF/MJCF: warnings, and the locked
    /// off-chain joints with their folded mass). Paths in the notes are
    /// relative to the scene's folder (`../robots/…`), so `summary.json`
    /// does not depend on where the scene was read from (the embedded
    /// catalog is unpacked to a temporary folder).
    pub fn import(&self, scene: &Path) -> Result<(Model, Vec<String>), SceneError> {
        let (model, notes) = self.import_model(scene)?;
        let folder = scene.parent().map(|d| format!("{}/", d.display())).filter(|d| d != "/");
        let notes = match folder {
            Some(d) => notes.into_iter().map(|n| n.replace(&d, "")).collect(),
            None => notes,
        };
        Ok((self.with_limits(scene, model)?, notes))
    }

    /// `model` with this mechanism's `limits` (unchanged when absent);
    /// errors name `mechanism.limits`.
    pub fn with_limits(&self, scene: &Path, model: Model) -> Result<Model, SceneError> {
        let Some(limits) = &self.limits else { return Ok(model) };
        let invalid = |field: &str, value: String, rule: &str| SceneError::invalid(scene, field, value, rule);
        let n = model.dof();
        if limits.len() != n {
            return Err(invalid("mechanism.limits", format!("{limits:?}"), &format!("{n} pairs [lower, upper] [rad or m], one per joint")));
        }
        for (i, p) in limits.iter().enumerate() {
            if !(p[0].is_finite() && p[1].is_finite() && p[0] < p[1]) {
                return Err(invalid(&format!("mechanism.limits[{i}]"), format!("{p:?}"), "finite lower < upper [rad or m]"));
            }
        }
        let joints = model.joints().iter().zip(limits).map(|(j, l)| j.clone().with_position_limits(l[0], l[1])).collect();
        model.to_builder().with_joints(joints).build().map_err(|e| invalid("mechanism.limits", format!("{limits:?}"), &e.to_string()))
    }

    fn import_model(&self, scene: &Path) -> Result<(Model, Vec<String>), SceneError> {
        let m = self;
        let ext = m.file.as_ref().and_then(|f| f.extension()).and_then(|e| e.to_str());
        let (is_urdf, is_mjcf) = (ext == Some("urdf"), ext == Some("xml"));
        if (m.tip.is_some() || m.root.is_some() || !m.locked.is_empty()) && !(is_urdf || is_mjcf) {
            return Err(SceneError::invalid(scene, "mechanism", "tip/root/locked", "apply to a `file = \"….urdf\"` or `\"….xml\"` (MJCF) mechanism only"));
        }
        if !m.package_path.is_empty() && !is_urdf {
            return Err(SceneError::invalid(scene, "mechanism.package_path", format!("{:?}", m.package_path), "applies to a `file = \"….urdf\"` mechanism only"));
        }
        match (&m.builtin, &m.file) {
            (Some(_), Some(_)) => Err(SceneError::invalid(scene, "mechanism", "builtin and file", "give one of `builtin` or `file`")),
            (None, None) => Err(SceneError::invalid(scene, "mechanism", "{}", "needs `builtin = \"…\"` or `file = \"….toml|.urdf|.xml\"`")),
            (Some(name), None) => {
                if name == "planar_rr" {
                    return Ok((builtins::planar_rr_from(&checked_planar_rr(scene, m.overrides().apply(PlanarRr::default()), "mechanism")?), Vec::new()));
                }
                if !m.overrides().is_empty() {
                    return Err(SceneError::invalid(scene, "mechanism", name, "parameter overrides (l1, m2, …) apply to planar_rr only"));
                }
                let model = builtins::by_name(name).ok_or_else(|| {
                    SceneError::invalid(scene, 
                        "mechanism.builtin",
                        format!("{name:?}"),
                        format!("unknown mechanism; available: {}", builtins::BUILTIN_NAMES.join(", ")),
                    )
                })?;
                Ok((model, Vec::new()))
            }
            (None, Some(file)) => {
                let dir = scene.parent().unwrap_or(Path::new("."));
                let path = dir.join(file);
                if !m.overrides().is_empty() {
                    return Err(SceneError::invalid(scene, "mechanism", file.display(), "parameter overrides apply to planar_rr only"));
                }
                match path.extension().and_then(|e| e.to_str()) {
                    Some("toml") => Ok((crate::model_file::load_model(&path)?, Vec::new())),
                    Some("urdf") => {
                        let env = |k: &str| std::env::var(k).ok();
                        let opts = mechanics::urdf::UrdfOptions {
                            root: m.root.clone(),
                            tip: m.tip.clone(),
                            locked: m.locked.iter().map(|(k, v)| (k.clone(), *v)).collect(),
                            packages: mechanics::package::PackagePaths::explicit(
                                m.package_path.iter().map(|p| dir.join(p)).collect(),
                            )
                            .with_env(env("ROS_PACKAGE_PATH").as_deref(), env("AMENT_PREFIX_PATH").as_deref()),
                        };
                        let imp = mechanics::urdf::load_urdf(&path, &opts)
                            .map_err(|e| SceneError::invalid(scene, "mechanism.file", path.display(), e.to_string()))?;
                        let mut notes = imp.warnings;
                        notes.extend(locked_notes(&imp.model));
                        Ok((imp.model, notes))
                    }
                    Some("xml") => {
                        let opts = mechanics::mjcf::MjcfOptions {
                            root: m.root.clone(),
                            tip: m.tip.clone(),
                            locked: m.locked.iter().map(|(k, v)| (k.clone(), *v)).collect(),
                        };
                        let imp = mechanics::mjcf::load_mjcf(&path, &opts)
                            .map_err(|e| SceneError::invalid(scene, "mechanism.file", path.display(), e.to_string()))?;
                        let mut notes = imp.warnings;
                        notes.extend(locked_notes(&imp.model));
                        Ok((imp.model, notes))
                    }
                    _ => Err(SceneError::invalid(scene, "mechanism.file", file.display(), "must end in .toml (DH table), .urdf or .xml (MJCF)")),
                }
            }
        }
    }


    fn overrides(&self) -> ArmOverrides {
        ArmOverrides {
            l1: self.l1,
            l2: self.l2,
            m1: self.m1,
            m2: self.m2,
            lg1: self.lg1,
            lg2: self.lg2,
            i1: self.i1,
            i2: self.i2,
            gravity: self.gravity,
        }
    }
}

/// One note per locked off-chain joint of an imported model (URDF, MJCF).
fn locked_notes(model: &Model) -> impl Iterator<Item = String> + '_ {
    model
        .locked_joints()
        .iter()
        .map(|l| format!("joint `{}` locked at {} ({:.4} kg folded into link {})", l.name, l.position, l.mass, l.link))
}

/// `arm` checked as a planar RR arm, errors naming `<table>.<parameter>`.
fn checked_planar_rr(scene: &Path, arm: PlanarRr, table: &str) -> Result<PlanarRr, SceneError> {
    PlanarRr::new(arm).map_err(|e| match e {
        ModelError::InvalidParameter { name, value, rule } => SceneError::invalid(scene, &format!("{table}.{name}"), value, rule),
        other => SceneError::invalid(scene, table, "planar_rr", other.to_string()),
    })
}

fn default_link_radius() -> f64 {
    0.025
}

/// `[initial]`: joint state at t = 0.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Initial {
    /// q(0) \[rad\].
    pub q: Vec<f64>,
    /// q̇(0) [rad/s]; zeros when absent.
    #[serde(default)]
    pub qd: Option<Vec<f64>>,
}

/// `[reference]`: quintic rest-to-rest segments through joint waypoints,
/// listed here (`kind = "quintic"`) or played back from a taught program
/// (`kind = "playback"`, `file`: a `teach.toml` a run wrote, [`crate::teach`]).
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Reference {
    /// `quintic` (waypoints listed here) or `playback` (waypoints from `file`).
    pub kind: String,
    /// Joint waypoints \[rad\], the first one usually equal to `initial.q` (`quintic`).
    #[serde(default)]
    pub waypoints: Vec<Vec<f64>>,
    /// Duration of each segment \[s\] (`quintic`).
    #[serde(default)]
    pub segment_time: Option<f64>,
    /// Taught program to play back, relative to the scene file (`playback`).
    #[serde(default)]
    pub file: Option<PathBuf>,
}

/// `[controller]`: the law by name, where its gains come from, and one gain
/// table per law, `[controller.<law>]` (the law of `kind`; tables of other
/// laws are used by `mechlab compare`). The laws and their tables are those
/// of the registry ([`crate::controllers`]: `computed_torque`, `pd`,
/// `ik_joint_pd`, `restoring_force`, `resolved_acceleration`, `force`,
/// `hybrid`, `impedance`, `stiffness`, and any added with
/// [`crate::controllers::register`]); each gain is the table's key, else the
/// mechanism's preset (`scenes/presets/<builtin>.toml`), else derived from
/// the model with bandwidth `bandwidth`.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
pub struct Controller {
    /// Registered law name.
    pub kind: String,
    /// Where absent gains come from: `"default"` (the mechanism's presets,
    /// then derived; the default) or `"derived"` (every absent gain derived
    /// from the model).
    #[serde(default)]
    pub preset: Option<String>,
    /// Bandwidth ω of derived gains [rad/s] (default
    /// [`crate::controllers::DEFAULT_BANDWIDTH`]).
    #[serde(default)]
    pub bandwidth: Option<f64>,
    /// `[controller.<law>]` gain tables by law name (checked against the registry).
    #[serde(flatten)]
    #[schemars(with = "crate::controllers::Tables")]
    pub tables: std::collections::BTreeMap<String, toml::Value>,
}

/// `[environment]`: fixed boxes, `[[environment.box]]` entries.
#[derive(Debug, Clone, Default, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Environment {
    /// The boxes (walls, tables).
    #[serde(default, rename = "box")]
    pub boxes: Vec<EnvBox>,
}

/// One fixed box of the environment, in Σ0.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct EnvBox {
    /// Name (referred to by `task.surface`).
    pub name: String,
    /// Centre in Σ0 \[m\].
    pub position: [f64; 3],
    /// Orientation as roll, pitch, yaw (Rz(yaw) Ry(pitch) Rx(roll)) \[rad\]; default 0.
    #[serde(default)]
    pub rpy: [f64; 3],
    /// Full edge lengths along the box's x, y, z \[m\].
    pub size: [f64; 3],
    /// Coulomb friction μ (rapier averages the hand's and the box's μ) [-]; default 0.5.
    #[serde(default = "default_friction")]
    pub friction: f64,
    /// Restitution e ∈ [0, 1]; default 0.
    #[serde(default)]
    pub restitution: f64,
}

fn default_friction() -> f64 {
    0.5
}

/// `[hand]`: the hand collider at Σe.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Hand {
    /// Shape; supported: `"ball"` (centred at Σe).
    #[serde(default = "default_hand_shape")]
    pub shape: String,
    /// Ball radius \[m\] (make it larger than `mechanism.link_radius` so the ball, not a link, touches).
    pub radius: f64,
    /// Coulomb friction μ [-]; default 0.5.
    #[serde(default = "default_friction")]
    pub friction: f64,
    /// Restitution e ∈ [0, 1]; default 0.
    #[serde(default)]
    pub restitution: f64,
}

fn default_hand_shape() -> String {
    "ball".into()
}

/// `[force_sensor]`: §1 six-axis sensor at Σe through an A/D converter.
#[derive(Debug, Clone, Default, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ForceSensorSpec {
    /// A/D bits of the force channels (with `range`; absent: no quantisation).
    pub bits: Option<u32>,
    /// ± full-scale range of the force channels \[N\].
    pub range: Option<f64>,
    /// Gaussian noise standard deviation of the force channels \[N\]; default 0.
    #[serde(default)]
    pub noise_std: f64,
    /// ± full-scale range of the moment channels [N·m] (same bits; absent: exact moments).
    pub moment_range: Option<f64>,
    /// Noise seed (deterministic); default 1.
    #[serde(default = "one_u64")]
    pub seed: u64,
}

fn one_u64() -> u64 {
    1
}

/// `[safety]`: §1 abnormal-stop limits of the actuated joints, in every
/// scene kind; exceeding one cuts the drivers and ends the run
/// [`crate::loops::STOP_COAST`] later (the event is in `summary.json`).
#[derive(Debug, Clone, Default, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Safety {
    /// Largest force ‖f‖ on the hand's force sensor \[N\] (a serial arm, or
    /// the 3-RRR's tool in a contact task; refused by mechanisms without one).
    pub hand_force: Option<f64>,
    /// Largest |τ| demanded per actuated joint, one per joint [N·m for a
    /// revolute joint, N for a prismatic joint or a wire's tension].
    pub effort: Option<Vec<f64>>,
    /// Largest |q̇| per actuated joint, one per joint [rad/s, or m/s for a
    /// prismatic joint or a wire's length].
    pub velocity: Option<Vec<f64>>,
    /// Stop when a sensed joint position leaves the model's position limits
    /// (`mechanism.limits` or the model's own, e.g. URDF `<limit lower
    /// upper>`): `true` fires at the limits, a number m ≥ 0 [rad or m] fires
    /// m inside them (q < lower + m or q > upper − m). Joints without finite
    /// limits are not watched; refused when no joint has them (the §7
    /// mechanisms and the gripper have none).
    pub joint_limit: Option<JointLimitStop>,
}

/// The fix when `[safety] joint_limit` is given for a serial arm without finite joint limits.
pub const NO_JOINT_LIMITS: &str = "no joint of this model has finite position limits; give `mechanism.limits` or drop the key";

impl Safety {
    /// Checks the limits for the actuated joints whose position ranges are
    /// `ranges` [rad or m] (infinite where a joint has none), one per
    /// joint; errors name `safety.<key>`. `no_ranges` is the fix when
    /// `joint_limit` is given but no joint has a finite range;
    /// `no_hand_force`, when given, refuses `hand_force` with that reason
    /// (a mechanism without a force sensor).
    pub fn check(&self, path: &Path, ranges: &[(f64, f64)], no_ranges: &str, no_hand_force: Option<&str>) -> Result<(), SceneError> {
        let n = ranges.len();
        if let Some(f) = self.hand_force {
            if let Some(why) = no_hand_force {
                return Err(SceneError::invalid(path, "safety.hand_force", f, why));
            }
            if !(f.is_finite() && f > 0.0) {
                return Err(SceneError::invalid(path, "safety.hand_force", f, "must be a finite number > 0"));
            }
        }
        for (field, v) in [("safety.effort", &self.effort), ("safety.velocity", &self.velocity)] {
            if let Some(v) = v {
                if v.len() != n {
                    return Err(SceneError::invalid(path, field, format!("{v:?}"), format!("needs {n} entries, one per joint")));
                }
                if let Some(x) = v.iter().find(|x| !x.is_finite()) {
                    return Err(SceneError::invalid(path, field, x, "entries must be finite numbers"));
                }
                if let Some(x) = v.iter().find(|x| **x <= 0.0) {
                    return Err(SceneError::invalid(path, field, x, "limits must be > 0"));
                }
            }
        }
        if let Some(m) = self.joint_limit.and_then(|j| j.margin()) {
            let field = "safety.joint_limit";
            if !(m.is_finite() && m >= 0.0) {
                return Err(SceneError::invalid(path, field, m, "a margin inside the limits must be finite and >= 0 [rad or m]"));
            }
            let finite: Vec<(usize, f64)> =
                ranges.iter().enumerate().filter(|(_, (lo, hi))| lo.is_finite() && hi.is_finite()).map(|(i, (lo, hi))| (i, hi - lo)).collect();
            if finite.is_empty() {
                return Err(SceneError::invalid(path, field, m, no_ranges));
            }
            if let Some((i, range)) = finite.iter().find(|(_, r)| 2.0 * m >= *r) {
                return Err(SceneError::invalid(path, field, m, format!("the margin must be less than half of joint {}'s range {range} [rad or m]", i + 1)));
            }
        }
        Ok(())
    }
}

/// `safety.joint_limit`: `true` / `false`, or a margin inside the limits [rad or m].
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, schemars::JsonSchema)]
#[serde(untagged)]
pub enum JointLimitStop {
    /// `true`: stop at the limits; `false`: not watched.
    Enabled(bool),
    /// Stop this far inside the limits [rad or m].
    Margin(f64),
}

impl JointLimitStop {
    /// The margin inside the limits [rad or m]; `None` when not watched.
    pub fn margin(&self) -> Option<f64> {
        match *self {
            JointLimitStop::Enabled(true) => Some(0.0),
            JointLimitStop::Enabled(false) => None,
            JointLimitStop::Margin(m) => Some(m),
        }
    }
}

/// `[task]`: a §9 contact task against the surface of an environment box.
///
/// The surface is the face of box `surface` whose outward normal is `normal`
/// (an axis of Σ0: ±x, ±y or ±z). The hand presses along −normal; the
/// normal force F_n = −normal · f (f: force the hand exerts, Σ0) is positive
/// when pressing. Kinds:
/// * `press`: hand reference moves in `approach_time` to touch the surface,
///   then holds; the force reference ramps to `force` from `force_start`
///   over `force_ramp`.
/// * `slide`: as press, then after `press_time` slides `length` along
///   `direction` at `speed` (trapezoid with `accel`), keeping the force.
/// * `guarded`: moves along −normal at `approach_speed` until the sensed
///   normal force reaches `threshold`, then holds there and ramps the force
///   (`mechanics::trajectory::GuardedMove`).
///
/// Position-type controllers (stiffness, restoring force, impedance) are
/// given a reference penetration `press_depth` beyond the touching point;
/// absent, it is `force` / (their normal stiffness), so each is asked for
/// the same force by its own means.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Task {
    /// `press`, `slide` or `guarded`.
    pub kind: String,
    /// Name of the environment box whose face is pressed.
    pub surface: String,
    /// Outward unit normal of that face in Σ0 (±x, ±y or ±z).
    pub normal: [f64; 3],
    /// Desired normal force F_d \[N\] (> 0).
    pub force: f64,
    /// Approach duration (press, slide) \[s\]; default 0.3.
    pub approach_time: Option<f64>,
    /// Start of the force ramp (press, slide) \[s\]; default `approach_time`.
    pub force_start: Option<f64>,
    /// Force ramp duration \[s\]; default 0.3.
    pub force_ramp: Option<f64>,
    /// Reference penetration for position-type controllers \[m\].
    pub press_depth: Option<f64>,
    /// Slide: time in contact before sliding, from the force start \[s\]; default 0.5.
    pub press_time: Option<f64>,
    /// Slide: unit direction along the surface (Σ0).
    pub direction: Option<[f64; 3]>,
    /// Slide: length of the line \[m\].
    pub length: Option<f64>,
    /// Slide: path speed [m/s].
    pub speed: Option<f64>,
    /// Slide: path acceleration [m/s²]; default 1.
    pub accel: Option<f64>,
    /// Guarded: approach speed [m/s].
    pub approach_speed: Option<f64>,
    /// Guarded: approach acceleration [m/s²]; default 1.
    pub approach_accel: Option<f64>,
    /// Guarded: longest travel \[m\]; default 0.1.
    pub max_travel: Option<f64>,
    /// Guarded: contact threshold on the sensed normal force \[N\]; default 1.
    pub threshold: Option<f64>,
    /// Window at the end of the run over which `force_steady_error` is taken \[s\]; default 0.25.
    pub steady_window: Option<f64>,
}

/// `[simulation]` of a loop that runs one control tick per physics step:
/// the §8.1 redundancy variants, the §7 mechanisms (3-RRR, wire body) and
/// the §7.2 gripper. The keys mean what they mean in a serial arm's
/// [`Simulation`]; the control rate is 1/dt.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct StepSimulation {
    /// Simulated time \[s\] (redundancy: ≥ the move time, the rest is a
    /// hold; gripper: longer than close + squeeze + lift, the rest is the
    /// hold).
    pub duration: f64,
    /// Physics and control step \[s\].
    pub dt: f64,
    /// rapier substeps per physics step (default: 1 for a serial arm, 2 for
    /// the 3-RRR (loop-closure accuracy), 4 for the gripper (contacts); the
    /// wire body takes 1 only).
    #[serde(default)]
    pub substeps: Option<usize>,
    /// Override of the physics-step limit ([`crate::error::MAX_STEPS`]) for
    /// deliberately long runs.
    #[serde(default)]
    pub max_steps: Option<u64>,
}

impl StepSimulation {
    /// Checks every key (errors name `simulation.<key>`); `substeps` may be
    /// at most `max_substeps` (the mechanism's twin's limit).
    pub fn check(&self, path: &Path, max_substeps: usize) -> Result<(), SceneError> {
        for (field, v) in [("simulation.duration", self.duration), ("simulation.dt", self.dt)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(SceneError::invalid(path, field, v, "must be > 0"));
            }
        }
        if let Some(n) = self.substeps {
            if n == 0 || n > max_substeps {
                let rule = if max_substeps == 1 {
                    "this mechanism's twin takes one physics step per tick: 1 or absent".to_string()
                } else {
                    format!("must be in 1..={max_substeps}")
                };
                return Err(SceneError::invalid(path, "simulation.substeps", n, rule));
            }
        }
        crate::error::check_dt(path, "simulation.dt", self.dt)?;
        crate::error::check_steps(path, "simulation.dt", self.duration, self.dt, self.max_steps)
    }

    /// Control ticks of the run (one per physics step).
    pub fn ticks(&self) -> usize {
        (self.duration / self.dt).round() as usize
    }
}

/// `[simulation]`: duration and rates.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Simulation {
    /// Simulated time \[s\].
    pub duration: f64,
    /// Physics step \[s\].
    pub dt: f64,
    /// Control rate \[Hz\]; 1/(rate·dt) must be a whole number of physics steps.
    pub control_rate: f64,
    /// rapier substeps per physics step (1 keeps model and engine consistent).
    #[serde(default = "one")]
    pub substeps: usize,
    /// The engine's joint-space integrator (`sim::Integrator`): `"euler"`
    /// (semi-implicit Euler, all forces explicit: MuJoCo's scheme, the
    /// default), `"midpoint"` (energy-true at 1 ms) or `"semi_implicit"`
    /// (rapier's own, Coriolis terms linearly implicit).
    #[serde(default)]
    pub integrator: EngineIntegrator,
    /// Parameters of the *simulated* mechanism that differ from the analytic
    /// model in `[mechanism]` (model mismatch studies; the residual must then
    /// show a floor). Same keys as `[mechanism]`'s parameters.
    #[serde(default)]
    pub engine: ArmOverrides,
    /// Override of the physics-step limit ([`crate::error::MAX_STEPS`]) for
    /// deliberately long runs.
    #[serde(default)]
    pub max_steps: Option<u64>,
}

/// `[simulation] integrator` (see [`sim::Integrator`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum EngineIntegrator {
    /// Semi-implicit Euler with all forces explicit (MuJoCo's `Euler`).
    #[default]
    Euler,
    /// rapier's semi-implicit Euler with linearly implicit Coriolis terms.
    SemiImplicit,
    /// Explicit midpoint (RK2) in joint space.
    Midpoint,
}

impl EngineIntegrator {
    /// The same scheme on the analytic model (the joint-space replay of the
    /// engine's step, `mechanics::integrate`).
    pub fn model_scheme(self) -> mechanics::integrate::Integrator {
        match self {
            EngineIntegrator::Euler | EngineIntegrator::SemiImplicit => mechanics::integrate::Integrator::SemiImplicitEuler,
            EngineIntegrator::Midpoint => mechanics::integrate::Integrator::Midpoint,
        }
    }
}

impl From<EngineIntegrator> for sim::Integrator {
    fn from(i: EngineIntegrator) -> sim::Integrator {
        match i {
            EngineIntegrator::Euler => sim::Integrator::Euler,
            EngineIntegrator::SemiImplicit => sim::Integrator::SemiImplicit,
            EngineIntegrator::Midpoint => sim::Integrator::Midpoint,
        }
    }
}

/// Planar RR parameter overrides (SI units); absent keys keep their value.
#[derive(Debug, Clone, Default, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ArmOverrides {
    /// Link 1 length \[m\].
    pub l1: Option<f64>,
    /// Link 2 length \[m\].
    pub l2: Option<f64>,
    /// Link 1 mass \[kg\].
    pub m1: Option<f64>,
    /// Link 2 mass \[kg\].
    pub m2: Option<f64>,
    /// Joint 1 to link-1 COM \[m\].
    pub lg1: Option<f64>,
    /// Joint 2 to link-2 COM \[m\].
    pub lg2: Option<f64>,
    /// Link 1 inertia about its COM around z [kg·m²].
    pub i1: Option<f64>,
    /// Link 2 inertia about its COM around z [kg·m²].
    pub i2: Option<f64>,
    /// Gravity along −y [m/s²].
    pub gravity: Option<f64>,
}

impl ArmOverrides {
    fn is_empty(&self) -> bool {
        [self.l1, self.l2, self.m1, self.m2, self.lg1, self.lg2, self.i1, self.i2, self.gravity].iter().all(Option::is_none)
    }

    fn apply(&self, d: PlanarRr) -> PlanarRr {
        PlanarRr {
            l1: self.l1.unwrap_or(d.l1),
            l2: self.l2.unwrap_or(d.l2),
            m1: self.m1.unwrap_or(d.m1),
            m2: self.m2.unwrap_or(d.m2),
            lg1: self.lg1.unwrap_or(d.lg1),
            lg2: self.lg2.unwrap_or(d.lg2),
            i1: self.i1.unwrap_or(d.i1),
            i2: self.i2.unwrap_or(d.i2),
            gravity: self.gravity.unwrap_or(d.gravity),
        }
    }
}

fn one() -> usize {
    1
}

/// `[output]`: frames.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Output {
    /// Frames per second of simulated time (0: no frames).
    #[serde(default = "default_frame_rate")]
    pub frame_rate: f64,
    /// Image width \[px\].
    #[serde(default = "default_width")]
    pub width: u32,
    /// Image height \[px\].
    #[serde(default = "default_height")]
    pub height: u32,
    /// §1 teaching: record the sensed joint angles every `teach` seconds into
    /// `teach.toml`, a playback reference ([`crate::teach`]; absent: none).
    #[serde(default)]
    pub teach: Option<f64>,
    /// Also write `animation.gif` from the frames, playing in real time
    /// (every k-th frame when `frame_rate` > 50 fps; default false).
    #[serde(default)]
    pub gif: bool,
    /// Joint-space frames: draw the analytic model's ghost at
    /// q + K (q_model − q), the model-vs-physics difference magnified K
    /// times (the legend says so), for differences below a pixel; 1 ..= 1e6
    /// (absent: 1, the model as it is).
    #[serde(default)]
    pub ghost_gain: Option<f64>,
    /// Joint-space frames: an inset in the bottom-right corner (a third of
    /// the frame's width) that shows the hand magnified this many times
    /// against the full frame, with the model ghost at its true place, so a
    /// model-vs-physics difference below a pixel becomes visible; 2 ..= 1000
    /// (absent: no inset).
    #[serde(default)]
    pub error_inset: Option<f64>,
}

impl Output {
    /// Refuses the keys only joint-space serial-arm runs read (`teach`,
    /// `ghost_gain`, `error_inset`) in a scene of `kind`, naming the field.
    pub fn refuse_joint_space_keys(&self, path: &Path, kind: &str) -> Result<(), SceneError> {
        if let Some(t) = self.teach {
            return Err(SceneError::invalid(path, "output.teach", t, format!("the §1 teaching function records joint-space serial-arm runs, not {kind}; remove the key")));
        }
        if let Some(k) = self.ghost_gain {
            return Err(SceneError::invalid(path, "output.ghost_gain", k, format!("magnifies the model ghost of joint-space serial-arm frames; {kind} frames draw no ghost; remove the key")));
        }
        if let Some(k) = self.error_inset {
            return Err(SceneError::invalid(path, "output.error_inset", k, format!("magnifies the model-vs-physics difference of joint-space serial-arm frames; {kind} frames draw no model ghost; remove the key")));
        }
        Ok(())
    }
}

fn default_frame_rate() -> f64 {
    20.0
}
fn default_width() -> u32 {
    1920
}
fn default_height() -> u32 {
    1080
}

impl Default for Output {
    fn default() -> Self {
        Output { frame_rate: default_frame_rate(), width: default_width(), height: default_height(), teach: None, gif: false, ghost_gain: None, error_inset: None }
    }
}

/// `[checks]`: each present threshold becomes a pass/fail line in the summary.
#[derive(Debug, Clone, Default, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Checks {
    /// Upper bound on the RMS one-step model-vs-physics residual (relative).
    pub max_residual_rms: Option<f64>,
    /// Upper bound on the largest one-step residual (relative).
    pub max_residual: Option<f64>,
    /// Upper bound on the largest engine-exact residual (relative; against
    /// a model of the engine's step, `sim::EngineStepResidual`).
    pub max_engine_residual: Option<f64>,
    /// Upper bound on max over time of max over joints |q_ref − q| \[rad\].
    pub max_tracking_error: Option<f64>,
    /// Upper bound on max |q_sim − q_model| of the analytic replay \[rad\].
    pub max_replay_error: Option<f64>,
    /// Upper bound on the §6.3 energy drift max |E − E0 − W| of the simulated
    /// arm \[J\] (joint-space scenes).
    pub max_energy_drift: Option<f64>,
    /// Contact: upper bound on the RMS normal-force error from first contact \[N\].
    pub max_force_error_rms: Option<f64>,
    /// Contact: upper bound on max |F_n − F_d| over the final `task.steady_window` \[N\].
    pub max_force_steady_error: Option<f64>,
    /// Contact: upper bound on the peak normal-force overshoot over F_d \[N\].
    pub max_force_overshoot: Option<f64>,
    /// Contact: upper bound on the max tangential tracking error \[m\].
    pub max_tangential_error: Option<f64>,
    /// Contact: upper bound on the RMS tangential tracking error \[m\].
    pub max_tangential_rms: Option<f64>,
    /// Contact: upper bound on the impact peak force \[N\].
    pub max_impact_peak: Option<f64>,
    /// Contact: upper bound on the time out of contact after first contact \[s\].
    pub max_time_out_of_contact: Option<f64>,
    /// Upper bound on the number of abnormal stops (contact scenes; in a
    /// joint-space scene with `[safety]`, where it defaults to 0: a stop
    /// fails the run).
    pub max_abnormal_stops: Option<f64>,
}

impl SceneFile for Scene {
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

impl Scene {
    fn invalid(&self, field: &str, value: impl std::fmt::Display, rule: impl Into<String>) -> SceneError {
        SceneError::invalid(&self.path, field, value, rule)
    }

    /// True when the mechanism is the builtin planar RR arm (closed forms, overrides).
    pub fn is_planar_rr(&self) -> bool {
        self.mechanism.builtin.as_deref() == Some("planar_rr")
    }

    /// The planar RR arm with the file's overrides, checked (planar_rr only).
    pub fn planar_rr(&self) -> Result<PlanarRr, SceneError> {
        self.checked(self.mechanism.overrides().apply(PlanarRr::default()), "mechanism")
    }

    /// The simulated RR arm: [`Scene::planar_rr`] with `[simulation.engine]` applied.
    pub fn engine_planar_rr(&self) -> Result<PlanarRr, SceneError> {
        self.checked(self.simulation.engine.apply(self.planar_rr()?), "simulation.engine")
    }

    fn checked(&self, arm: PlanarRr, table: &str) -> Result<PlanarRr, SceneError> {
        checked_planar_rr(&self.path, arm, table)
    }

    /// The analytic chain model of `[mechanism]`.
    pub fn model(&self) -> Result<Model, SceneError> {
        self.model_import().map(|(m, _)| m)
    }

    /// The analytic chain model of `[mechanism]` and notes on its import
    /// (URDF: warnings, and the locked off-chain joints with their folded mass).
    pub fn model_import(&self) -> Result<(Model, Vec<String>), SceneError> {
        self.mechanism.import(&self.path)
    }

    /// The model the engine simulates: [`Scene::model`], or for planar_rr the
    /// arm with `[simulation.engine]` overrides (model-mismatch studies).
    pub fn engine_model(&self) -> Result<Model, SceneError> {
        if self.is_planar_rr() {
            return self.mechanism.with_limits(&self.path, builtins::planar_rr_from(&self.engine_planar_rr()?));
        }
        if !self.simulation.engine.is_empty() {
            return Err(self.invalid("simulation.engine", "overrides", "apply to planar_rr only"));
        }
        self.model()
    }

    /// Number of joints of the mechanism.
    pub fn dof(&self) -> Result<usize, SceneError> {
        Ok(self.model()?.dof())
    }

    /// Peak joint speed of the quintic reference \[rad/s\]: 1.875 |Δq| / T,
    /// the largest over segments and joints (0 without a reference). The
    /// scale of the divergence guard's speed bound ([`crate::guard`]).
    pub fn reference_peak_speed(&self) -> f64 {
        let Ok((waypoints, segment_time)) = self.joint_path() else { return 0.0 };
        let mut peak = 0.0f64;
        for w in waypoints.windows(2) {
            for (a, b) in w[0].iter().zip(&w[1]) {
                peak = peak.max(1.875 * (b - a).abs() / segment_time);
            }
        }
        peak
    }

    /// The joint waypoints [rad or m] and segment time \[s\] of `[reference]`:
    /// listed in the scene (`quintic`) or read from the taught program `file`
    /// (`playback`, relative to the scene file).
    pub fn joint_path(&self) -> Result<(Vec<Vec<f64>>, f64), SceneError> {
        let r = self.joint_reference()?;
        match r.kind.as_str() {
            "quintic" => {
                if r.file.is_some() {
                    return Err(self.invalid("reference.file", "given", "only for kind = \"playback\" (a quintic reference lists its waypoints)"));
                }
                let t = r.segment_time.ok_or_else(|| self.invalid("reference.segment_time", "missing", "a quintic reference needs segment_time [s]"))?;
                Ok((r.waypoints.clone(), t))
            }
            "playback" => {
                if !r.waypoints.is_empty() || r.segment_time.is_some() {
                    return Err(self.invalid("reference.waypoints", "given", "a playback reference takes waypoints and segment_time from its file"));
                }
                let file = r.file.as_ref().ok_or_else(|| self.invalid("reference.file", "missing", "a playback reference needs file = \"…/teach.toml\""))?;
                let path = self.path.parent().unwrap_or(Path::new(".")).join(file);
                let t = crate::teach::Taught::load(&path)?;
                Ok((t.waypoints, t.segment_time))
            }
            other => Err(self.invalid("reference.kind", format!("{other:?}"), "supported: \"quintic\", \"playback\"")),
        }
    }

    /// Fastest natural period of the closed loop \[s\] (for divergence
    /// hints): computed torque 2π / max over joints of max(√kp, kv) of its
    /// table (error dynamics ë + kv ė + kp e = 0, §6); otherwise, and for
    /// absent gains, 2π / (2ω) with ω the derived-gain bandwidth.
    pub fn natural_period(&self) -> f64 {
        let c = &self.controller;
        let w = c.bandwidth.unwrap_or(crate::controllers::DEFAULT_BANDWIDTH);
        let gains = |k: &str| -> Vec<f64> {
            c.tables
                .get(&c.kind)
                .and_then(|t| t.get(k))
                .and_then(|v| v.as_array())
                .map(|a| a.iter().filter_map(|x| x.as_float().or_else(|| x.as_integer().map(|i| i as f64))).collect())
                .unwrap_or_default()
        };
        let rate = if c.kind == "computed_torque" && !gains("kp").is_empty() {
            gains("kp").iter().map(|k| k.max(0.0).sqrt()).chain(gains("kv")).fold(0.0f64, f64::max)
        } else {
            2.0 * w
        };
        2.0 * std::f64::consts::PI / rate
    }

    /// Physics steps per control tick.
    pub fn steps_per_tick(&self) -> usize {
        (1.0 / (self.simulation.control_rate * self.simulation.dt)).round() as usize
    }

    /// A copy with the physics step and control rate set to `dt` (one step per
    /// tick) — for convergence studies.
    pub fn with_dt(&self, dt: f64) -> Scene {
        let mut s = self.clone();
        s.simulation.dt = dt;
        s.simulation.control_rate = 1.0 / dt;
        s
    }

    pub(crate) fn check_vec(&self, field: &str, v: &[f64], n: usize) -> Result<(), SceneError> {
        if v.len() != n {
            return Err(self.invalid(field, format!("{v:?}"), format!("needs {n} entries, one per joint")));
        }
        if let Some(x) = v.iter().find(|x| !x.is_finite()) {
            return Err(self.invalid(field, x, "entries must be finite numbers"));
        }
        Ok(())
    }

    /// A collider size \[m\] the engine handles: in [1e-4, 100] (parry's
    /// contact solvers break on astronomically large or vanishing shapes).
    pub(crate) fn check_size(&self, field: &str, v: f64) -> Result<(), SceneError> {
        if v.is_finite() && (1e-4..=100.0).contains(&v) {
            Ok(())
        } else {
            Err(self.invalid(field, v, "must be a size in [1e-4, 100] m"))
        }
    }

    pub(crate) fn check_positive(&self, field: &str, v: f64) -> Result<(), SceneError> {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(self.invalid(field, v, "must be a finite number > 0"))
        }
    }

    /// The joint reference (joint-space scenes; validated present).
    pub fn joint_reference(&self) -> Result<&Reference, SceneError> {
        self.reference.as_ref().ok_or_else(|| self.invalid("reference", "missing", "a scene without [task] needs [reference]"))
    }

    /// Joint-space scene rules: quintic reference, computed torque with kp/kv, no contact tables.
    fn validate_joint_space(&self, n: usize) -> Result<(), SceneError> {
        for (field, present) in [
            ("environment", !self.environment.boxes.is_empty()),
            ("hand", self.hand.is_some()),
            ("force_sensor", self.force_sensor.is_some()),
        ] {
            if present {
                return Err(self.invalid(field, "given", "applies to contact scenes only (add a [task])"));
            }
        }
        let c = &self.checks;
        for (field, v) in [
            ("checks.max_force_error_rms", c.max_force_error_rms),
            ("checks.max_force_steady_error", c.max_force_steady_error),
            ("checks.max_force_overshoot", c.max_force_overshoot),
            ("checks.max_tangential_error", c.max_tangential_error),
            ("checks.max_tangential_rms", c.max_tangential_rms),
            ("checks.max_impact_peak", c.max_impact_peak),
            ("checks.max_time_out_of_contact", c.max_time_out_of_contact),
        ] {
            if v.is_some() {
                return Err(self.invalid(field, v.unwrap_or(0.0), "applies to contact scenes only (add a [task])"));
            }
        }
        let (waypoints, segment_time) = self.joint_path()?;
        if waypoints.is_empty() {
            return Err(self.invalid("reference.waypoints", "[]", "needs at least one waypoint"));
        }
        for (i, w) in waypoints.iter().enumerate() {
            self.check_vec(&format!("reference.waypoints[{i}]"), w, n)?;
        }
        self.check_positive("reference.segment_time", segment_time)?;
        Ok(())
    }

    /// Contact scene rules (§9): environment, hand, task geometry, controller gains.
    fn validate_contact(&self, _n: usize) -> Result<(), SceneError> {
        if self.reference.is_some() {
            return Err(self.invalid("reference", "given", "a contact scene takes its references from [task]; remove [reference]"));
        }
        let c = &self.checks;
        for (field, v) in [
            ("checks.max_residual_rms", c.max_residual_rms),
            ("checks.max_residual", c.max_residual),
            ("checks.max_tracking_error", c.max_tracking_error),
            ("checks.max_replay_error", c.max_replay_error),
            ("checks.max_energy_drift", c.max_energy_drift),
        ] {
            if v.is_some() {
                return Err(self.invalid(field, v.unwrap_or(0.0), "applies to joint-space scenes only (without [task])"));
            }
        }
        for (i, b) in self.environment.boxes.iter().enumerate() {
            let f = |k: &str| format!("environment.box[{i}].{k}");
            if b.name.is_empty() {
                return Err(self.invalid(&f("name"), "\"\"", "give every box a name"));
            }
            if self.environment.boxes[..i].iter().any(|o| o.name == b.name) {
                return Err(self.invalid(&f("name"), &b.name, "box names must be unique"));
            }
            for (k, v) in b.position.iter().chain(&b.rpy).enumerate() {
                if !(v.is_finite() && v.abs() <= 1e3) {
                    return Err(self.invalid(&f(if k < 3 { "position" } else { "rpy" }), v, "must be finite, within ±1000 (m or rad)"));
                }
            }
            for v in b.size {
                self.check_size(&f("size"), v)?;
            }
            if !(b.friction.is_finite() && b.friction >= 0.0) {
                return Err(self.invalid(&f("friction"), b.friction, "must be >= 0"));
            }
            if !(0.0..=1.0).contains(&b.restitution) {
                return Err(self.invalid(&f("restitution"), b.restitution, "must be in [0, 1]"));
            }
        }
        let hand = self.hand.as_ref().ok_or_else(|| self.invalid("hand", "missing", "a contact scene needs [hand] (shape = \"ball\", radius)"))?;
        if hand.shape != "ball" {
            return Err(self.invalid("hand.shape", format!("{:?}", hand.shape), "supported: \"ball\""));
        }
        self.check_size("hand.radius", hand.radius)?;
        if !(hand.friction.is_finite() && hand.friction >= 0.0) {
            return Err(self.invalid("hand.friction", hand.friction, "must be >= 0"));
        }
        if !(0.0..=1.0).contains(&hand.restitution) {
            return Err(self.invalid("hand.restitution", hand.restitution, "must be in [0, 1]"));
        }
        if let Some(fs) = &self.force_sensor {
            if fs.bits.is_some() != fs.range.is_some() {
                return Err(self.invalid("force_sensor.bits/range", "one of them", "give both bits and range, or neither"));
            }
            if let Some(b) = fs.bits {
                if !(2..=32).contains(&b) {
                    return Err(self.invalid("force_sensor.bits", b, "must be in 2..=32"));
                }
            }
            if let Some(r) = fs.range {
                self.check_positive("force_sensor.range", r)?;
            }
            if let Some(r) = fs.moment_range {
                self.check_positive("force_sensor.moment_range", r)?;
            }
            if !(fs.noise_std.is_finite() && fs.noise_std >= 0.0) {
                return Err(self.invalid("force_sensor.noise_std", fs.noise_std, "must be >= 0"));
            }
        }
        crate::contact::validate_task(self)?;
        Ok(())
    }

    /// A validation error naming this scene's file, the dotted `field`, the
    /// offending `value` and the `rule` (for checks made outside this module).
    pub fn error(&self, field: &str, value: impl std::fmt::Display, rule: impl Into<String>) -> SceneError {
        self.invalid(field, value, rule)
    }

    /// Checks every rule the types cannot express.
    pub fn validate(&self) -> Result<(), SceneError> {
        crate::error::check_name(&self.path, &self.name)?;
        if self.mechanism.kind != "serial" {
            return Err(self.invalid("mechanism.kind", format!("{:?}", self.mechanism.kind), "a serial-arm scene has kind = \"serial\""));
        }
        let engine = self.engine_model()?;
        let n = engine.dof();
        self.check_size("mechanism.link_radius", self.mechanism.link_radius)?;
        if let Some(c) = &self.camera {
            c.validate().map_err(|(field, value, rule)| self.invalid(&field, value, rule))?;
        }
        self.check_vec("initial.q", &self.initial.q, n)?;
        crate::error::check_within_limits(&self.path, "initial.q", &self.initial.q, &engine)?;
        if let Some(qd) = &self.initial.qd {
            self.check_vec("initial.qd", qd, n)?;
        }
        if let Some(sf) = &self.safety {
            let ranges = crate::hardware::joint_ranges(&engine);
            sf.check(&self.path, &ranges, NO_JOINT_LIMITS, None)?;
        }
        crate::hardware::check_stop_limit(&self.path, self.safety.as_ref(), self.checks.max_abnormal_stops)?;
        self.mechanism.check_twin_options(&self.path, &engine)?;
        self.hardware.build(&self.path, n)?;
        crate::controllers::validate_tables(self)?;
        if self.task.is_some() {
            self.validate_contact(n)?;
        } else {
            self.validate_joint_space(n)?;
            crate::runner::check_controllers(self)?;
        }
        let s = &self.simulation;
        self.check_positive("simulation.duration", s.duration)?;
        self.check_positive("simulation.dt", s.dt)?;
        self.check_positive("simulation.control_rate", s.control_rate)?;
        if s.substeps == 0 || s.substeps > crate::error::MAX_SUBSTEPS {
            return Err(self.invalid("simulation.substeps", s.substeps, format!("must be in 1..={}", crate::error::MAX_SUBSTEPS)));
        }
        crate::error::check_dt(&self.path, "simulation.dt", s.dt)?;
        crate::error::check_steps(&self.path, "simulation.dt", s.duration, s.dt, s.max_steps)?;
        let ratio = 1.0 / (s.control_rate * s.dt);
        if ratio < 0.999 || (ratio - ratio.round()).abs() > 1e-6 * ratio {
            return Err(self.invalid(
                "simulation.control_rate",
                s.control_rate,
                format!("1/(control_rate·dt) = {ratio} must be a whole number ≥ 1 of physics steps per control tick"),
            ));
        }
        let o = &self.output;
        crate::error::check_output(&self.path, o.frame_rate, o.width, o.height, s.duration)?;
        if self.task.is_some() {
            o.refuse_joint_space_keys(&self.path, "a contact task")?;
        }
        if let Some(k) = o.ghost_gain {
            if !(k.is_finite() && (1.0..=1e6).contains(&k)) {
                return Err(self.invalid("output.ghost_gain", k, "a magnification in [1, 1e6]"));
            }
        }
        if let Some(k) = o.error_inset {
            if !(k.is_finite() && (2.0..=1000.0).contains(&k)) {
                return Err(self.invalid("output.error_inset", k, "a magnification in [2, 1000] (the inset's scale against the full frame)"));
            }
        }
        if let Some(t) = o.teach {
            if !(t.is_finite() && t >= 1.0 / s.control_rate && t <= s.duration) {
                return Err(self.invalid("output.teach", t, format!("must be a finite interval in [1/control_rate, duration] = [{}, {}] s", 1.0 / s.control_rate, s.duration)));
            }
        }
        let c = &self.checks;
        for (field, v) in [
            ("checks.max_residual_rms", c.max_residual_rms),
            ("checks.max_residual", c.max_residual),
            ("checks.max_tracking_error", c.max_tracking_error),
            ("checks.max_replay_error", c.max_replay_error),
            ("checks.max_energy_drift", c.max_energy_drift),
            ("checks.max_force_error_rms", c.max_force_error_rms),
            ("checks.max_force_steady_error", c.max_force_steady_error),
            ("checks.max_force_overshoot", c.max_force_overshoot),
            ("checks.max_tangential_error", c.max_tangential_error),
            ("checks.max_tangential_rms", c.max_tangential_rms),
            ("checks.max_impact_peak", c.max_impact_peak),
            ("checks.max_time_out_of_contact", c.max_time_out_of_contact),
            ("checks.max_abnormal_stops", c.max_abnormal_stops),
        ] {
            if let Some(v) = v {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(self.invalid(field, v, "thresholds must be finite and >= 0"));
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = include_str!("../catalog/rr_computed_torque.toml");

    /// `[mechanism] limits` replaces the model's joint limits in a serial
    /// scene: the model carries them, and a start outside them is refused.
    #[test]
    fn mechanism_limits_replace_the_models_and_bound_the_start() {
        let with = |limits: &str| GOOD.replace("link_radius = 0.025", &format!("link_radius = 0.025\nlimits = {limits}"));
        let s = Scene::parse(&with("[[-1.5, 1.5], [-2.0, 2.0]]"), Path::new("rr.toml")).unwrap();
        let m = s.model().unwrap();
        assert_eq!((m.joints()[0].limits.lower, m.joints()[1].limits.upper), (-1.5, 2.0));
        assert_eq!(s.engine_model().unwrap().joints()[0].limits.upper, 1.5, "the simulated arm has them too");
        let err = Scene::parse(&with("[[-1.0, 1.0], [-2.0, 2.0]]"), Path::new("rr.toml")).unwrap_err();
        assert!(matches!(&err, SceneError::Invalid { field, .. } if field == "initial.q[0]"), "{err}");
        let err = Scene::parse(&with("[[-1.5, 1.5]]"), Path::new("rr.toml")).unwrap_err();
        assert!(matches!(&err, SceneError::Invalid { field, .. } if field == "mechanism.limits"), "{err}");
    }

    #[test]
    fn catalog_scene_parses() {
        let s = Scene::parse(GOOD, Path::new("rr.toml")).unwrap();
        assert_eq!(s.name, "rr_computed_torque");
        // 1 kHz control, one 1 ms midpoint physics step per tick (issue 19).
        assert_eq!(s.steps_per_tick(), 1);
        assert_eq!(s.simulation.integrator, EngineIntegrator::Midpoint);
        assert_eq!(s.with_dt(5e-4).steps_per_tick(), 1);
    }

    #[test]
    fn parser_rejects_unknown_key_and_names_it() {
        let text = GOOD.replace("[simulation]", "[simulation]\ndamping = 0.1");
        let e = Scene::parse(&text, Path::new("rr.toml")).unwrap_err().to_string();
        assert!(e.contains("rr.toml") && e.contains("damping") && e.contains("line"), "{e}");
    }

    #[test]
    fn parser_rejects_negative_mass_and_names_the_field() {
        let text = GOOD.replace("m2 = 1.5", "m2 = -1.0");
        let e = Scene::parse(&text, Path::new("rr.toml")).unwrap_err().to_string();
        assert!(e.contains("mechanism.m2 = -1") && e.contains("> 0"), "{e}");
    }

    #[test]
    fn joint_space_scene_rejects_contact_tables_and_contact_scene_parses() {
        let text = GOOD.replace("[simulation]", "[hand]\nradius = 0.03\n\n[simulation]");
        let e = Scene::parse(&text, Path::new("rr.toml")).unwrap_err().to_string();
        assert!(e.contains("rr.toml") && e.contains("hand") && e.contains("[task]"), "{e}");
        let press = include_str!("../catalog/rr_press_wall.toml");
        let s = Scene::parse(press, Path::new("press.toml")).unwrap();
        assert_eq!(s.task.as_ref().unwrap().kind, "press");
        let text = press.replace("kind = \"force\"", "kind = \"forse\"");
        let e = Scene::parse(&text, Path::new("press.toml")).unwrap_err().to_string();
        assert!(e.contains("controller.kind") && e.contains("hybrid"), "{e}");
    }

    #[test]
    fn parser_rejects_wrong_length_and_fractional_tick() {
        let text = GOOD.replace("q = [-1.2, 0.3]", "q = [-1.2]");
        let e = Scene::parse(&text, Path::new("rr.toml")).unwrap_err().to_string();
        assert!(e.contains("initial.q") && e.contains("2 entries"), "{e}");
        let text = GOOD.replace("control_rate = 1000.0", "control_rate = 300.0");
        let e = Scene::parse(&text, Path::new("rr.toml")).unwrap_err().to_string();
        assert!(e.contains("simulation.control_rate"), "{e}");
    }

    /// The test scene `GOOD` with `mechanism` (a 7-joint arm's
    /// `[mechanism]` table) and a 7-joint start, reference and gains.
    fn seven_joint_scene(mechanism: &str) -> String {
        let start = GOOD.find("[mechanism]").unwrap();
        let end = GOOD.find("[initial]").unwrap();
        let seven = "[0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8]";
        format!("{}{mechanism}\n{}", &GOOD[..start], &GOOD[end..])
            .replace("q = [-1.2, 0.3]", &format!("q = {seven}"))
            .replace("[[-1.2, 0.3], [0.4, 1.6], [1.3, -1.0], [-0.3, 0.8]]", &format!("[{seven}, {seven}]"))
            .replace("[400.0, 400.0]", "[400.0, 400.0, 400.0, 400.0, 400.0, 400.0, 400.0]")
            .replace("[40.0, 40.0]", "[40.0, 40.0, 40.0, 40.0, 40.0, 40.0, 40.0]")
    }

    #[test]
    fn urdf_mechanism_takes_tip_package_path_and_locked_and_notes_the_locked_fingers() {
        let mechanism = r#"[mechanism]
kind = "serial"
file = "../robots/example-robot-data/robots/panda_description/urdf/panda.urdf"
tip = "panda_hand_tcp"
package_path = ["../robots"]
locked = { panda_finger_joint1 = 0.02 }
"#;
        let text = seven_joint_scene(mechanism);
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("catalog/panda_urdf_test.toml");
        let s = Scene::parse(&text, &path).unwrap();
        let (m, notes) = s.model_import().unwrap();
        assert_eq!(m.dof(), 7);
        assert_eq!(m.locked_joints()[0].position, 0.02);
        assert_eq!(m.locked_joints()[1].position, 0.02, "the mimic finger follows");
        // The visual meshes are not shipped (one note), then the locked fingers.
        assert_eq!(notes.len(), 3, "{notes:?}");
        assert!(notes[0].starts_with("11 visual shape(s) skipped"), "{notes:?}");
        assert!(notes[1].starts_with("joint `panda_finger_joint1` locked at 0.02"), "{notes:?}");
        assert!(m.joints().iter().all(|j| !j.geometry.is_empty()), "meshes found through package_path");
        let e = Scene::parse(&text.replace("panda_hand_tcp", "panda_nope"), &path).and_then(|s| s.model()).unwrap_err().to_string();
        assert!(e.contains("mechanism.file") && e.contains("tip link `panda_nope`"), "{e}");
        let e = Scene::parse(&GOOD.replace("link_radius = 0.025", "link_radius = 0.025\ntip = \"x\""), &path)
            .and_then(|s| s.model())
            .unwrap_err()
            .to_string();
        assert!(e.contains("apply to a `file"), "{e}");
    }

    #[test]
    fn mjcf_mechanism_takes_tip_and_locked_and_notes_the_locked_fingers() {
        let mechanism = r#"[mechanism]
kind = "serial"
file = "../robots/mujoco_menagerie/franka_emika_panda/panda.xml"
tip = "hand"
locked = { finger_joint2 = 0.02 }
"#;
        let text = seven_joint_scene(mechanism);
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("catalog/panda_mjcf_test.toml");
        let s = Scene::parse(&text, &path).unwrap();
        let (m, notes) = s.model_import().unwrap();
        assert_eq!(m.dof(), 7);
        let pos: Vec<f64> = m.locked_joints().iter().map(|l| l.position).collect();
        assert_eq!(pos, [0.02, 0.02], "finger_joint1 follows finger_joint2 (<equality><joint>)");
        assert!(notes.iter().any(|n| n.starts_with("joint `finger_joint1` locked at 0.02")), "{notes:?}");
        let e = Scene::parse(&text.replace("tip = \"hand\"", "tip = \"palm\""), &path).and_then(|s| s.model()).unwrap_err().to_string();
        assert!(e.contains("mechanism.file") && e.contains("tip `palm` is not a body or site"), "{e}");
        let e = Scene::parse(&text.replace("tip = \"hand\"", "package_path = [\"..\"]"), &path)
            .and_then(|s| s.model())
            .unwrap_err()
            .to_string();
        assert!(e.contains("mechanism.package_path") && e.contains(".urdf"), "{e}");
        let sdf = text.replace("panda.xml\"\ntip = \"hand\"\nlocked = { finger_joint2 = 0.02 }", "panda.sdf\"");
        let e = Scene::parse(&sdf, &path).and_then(|s| s.model()).unwrap_err().to_string();
        assert!(e.contains("must end in .toml (DH table), .urdf or .xml (MJCF)"), "{e}");
    }
}
