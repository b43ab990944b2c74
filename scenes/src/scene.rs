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

use crate::error::SceneError;

/// A whole scene file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Scene name; also the output folder `out/<name>/`. Letters, digits, `_`, `-`.
    pub name: String,
    /// One line shown by `mechlab list`.
    #[serde(default)]
    pub description: String,
    /// The mechanism and its parameters.
    pub mechanism: Mechanism,
    /// Initial joint state.
    pub initial: Initial,
    /// The joint reference the controller tracks.
    pub reference: Reference,
    /// The controller and its gains.
    pub controller: Controller,
    /// Duration and rates.
    pub simulation: Simulation,
    /// Frames and image size.
    #[serde(default)]
    pub output: Output,
    /// Thresholds that make the run (and CI) fail.
    #[serde(default)]
    pub checks: Checks,
    /// The file this scene was read from (set by [`Scene::load`]).
    #[serde(skip)]
    pub path: PathBuf,
}

/// `[mechanism]`: a builtin (with parameter overrides for `planar_rr`) or a
/// model file (TOML DH table or URDF, path relative to the scene file).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mechanism {
    /// Builtin name (`mechanics::chain::builtins::BUILTIN_NAMES`, e.g. `planar_rr`, `puma560`).
    pub builtin: Option<String>,
    /// Model file: `.toml` (DH table, `scenes::model_file`) or `.urdf`.
    pub file: Option<PathBuf>,
    /// Link 1 length [m] (planar_rr only).
    l1: Option<f64>,
    /// Link 2 length [m] (planar_rr only).
    l2: Option<f64>,
    /// Link 1 mass [kg] (planar_rr only).
    m1: Option<f64>,
    /// Link 2 mass [kg] (planar_rr only).
    m2: Option<f64>,
    /// Joint 1 to link-1 COM [m] (planar_rr only).
    lg1: Option<f64>,
    /// Joint 2 to link-2 COM [m] (planar_rr only).
    lg2: Option<f64>,
    /// Link 1 inertia about its COM around z [kg·m²] (planar_rr only).
    i1: Option<f64>,
    /// Link 2 inertia about its COM around z [kg·m²] (planar_rr only).
    i2: Option<f64>,
    /// Gravity along −y [m/s²] (planar_rr only; 0: horizontal plane).
    gravity: Option<f64>,
    /// Capsule radius used for drawing and collision [m].
    #[serde(default = "default_link_radius")]
    pub link_radius: f64,
}

impl Mechanism {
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

fn default_link_radius() -> f64 {
    0.025
}

/// `[initial]`: joint state at t = 0.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Initial {
    /// q(0) [rad].
    pub q: Vec<f64>,
    /// q̇(0) [rad/s]; zeros when absent.
    #[serde(default)]
    pub qd: Option<Vec<f64>>,
}

/// `[reference]`: quintic rest-to-rest segments through joint waypoints.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Reference {
    /// Profile; supported: `quintic`.
    pub kind: String,
    /// Joint waypoints [rad], the first one usually equal to `initial.q`.
    pub waypoints: Vec<Vec<f64>>,
    /// Duration of each segment [s].
    pub segment_time: f64,
}

/// `[controller]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Controller {
    /// Law; supported: `computed_torque` (§9 (c)).
    pub kind: String,
    /// Position gains per joint [1/s²].
    pub kp: Vec<f64>,
    /// Velocity gains per joint [1/s].
    pub kv: Vec<f64>,
}

/// `[simulation]`: duration and rates.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Simulation {
    /// Simulated time [s].
    pub duration: f64,
    /// Physics step [s].
    pub dt: f64,
    /// Control rate [Hz]; 1/(rate·dt) must be a whole number of physics steps.
    pub control_rate: f64,
    /// rapier substeps per physics step (1 keeps model and engine consistent).
    #[serde(default = "one")]
    pub substeps: usize,
    /// Parameters of the *simulated* mechanism that differ from the analytic
    /// model in `[mechanism]` (model mismatch studies; the residual must then
    /// show a floor). Same keys as `[mechanism]`'s parameters.
    #[serde(default)]
    pub engine: ArmOverrides,
}

/// Planar RR parameter overrides (SI units); absent keys keep their value.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmOverrides {
    /// Link 1 length [m].
    pub l1: Option<f64>,
    /// Link 2 length [m].
    pub l2: Option<f64>,
    /// Link 1 mass [kg].
    pub m1: Option<f64>,
    /// Link 2 mass [kg].
    pub m2: Option<f64>,
    /// Joint 1 to link-1 COM [m].
    pub lg1: Option<f64>,
    /// Joint 2 to link-2 COM [m].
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
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Output {
    /// Frames per second of simulated time (0: no frames).
    #[serde(default = "default_frame_rate")]
    pub frame_rate: f64,
    /// Image width [px].
    #[serde(default = "default_width")]
    pub width: u32,
    /// Image height [px].
    #[serde(default = "default_height")]
    pub height: u32,
}

fn default_frame_rate() -> f64 {
    20.0
}
fn default_width() -> u32 {
    640
}
fn default_height() -> u32 {
    480
}

impl Default for Output {
    fn default() -> Self {
        Output { frame_rate: default_frame_rate(), width: default_width(), height: default_height() }
    }
}

/// `[checks]`: each present threshold becomes a pass/fail line in the summary.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Checks {
    /// Upper bound on the RMS one-step model-vs-physics residual (relative).
    pub max_residual_rms: Option<f64>,
    /// Upper bound on the largest one-step residual (relative).
    pub max_residual: Option<f64>,
    /// Upper bound on max over time of max over joints |q_ref − q| [rad].
    pub max_tracking_error: Option<f64>,
    /// Upper bound on max |q_sim − q_model| of the analytic replay [rad].
    pub max_replay_error: Option<f64>,
}

impl Scene {
    /// Reads, parses and validates a scene file.
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io { path: path.into(), source })?;
        Scene::parse(&text, path)
    }

    /// Parses and validates scene text; `path` is used in messages.
    pub fn parse(text: &str, path: &Path) -> Result<Scene, SceneError> {
        let mut scene: Scene = toml::from_str(text)
            .map_err(|e| SceneError::Parse { path: path.into(), message: e.to_string().trim_end().to_string() })?;
        scene.path = path.into();
        scene.validate()?;
        Ok(scene)
    }

    fn invalid(&self, field: &str, value: impl std::fmt::Display, rule: impl Into<String>) -> SceneError {
        SceneError::Invalid { path: self.path.clone(), field: field.into(), value: value.to_string(), rule: rule.into() }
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
        PlanarRr::new(arm).map_err(|e| match e {
            ModelError::InvalidParameter { name, value, rule } => self.invalid(&format!("{table}.{name}"), value, rule),
            other => self.invalid(table, "planar_rr", other.to_string()),
        })
    }

    /// The analytic chain model of `[mechanism]`.
    pub fn model(&self) -> Result<Model, SceneError> {
        let m = &self.mechanism;
        match (&m.builtin, &m.file) {
            (Some(_), Some(_)) => Err(self.invalid("mechanism", "builtin and file", "give one of `builtin` or `file`")),
            (None, None) => Err(self.invalid("mechanism", "{}", "needs `builtin = \"…\"` or `file = \"….toml|.urdf\"`")),
            (Some(name), None) => {
                if name == "planar_rr" {
                    return Ok(builtins::planar_rr_from(&self.planar_rr()?));
                }
                if !m.overrides().is_empty() {
                    return Err(self.invalid("mechanism", name, "parameter overrides (l1, m2, …) apply to planar_rr only"));
                }
                builtins::by_name(name).ok_or_else(|| {
                    self.invalid(
                        "mechanism.builtin",
                        format!("{name:?}"),
                        format!("unknown mechanism; available: {}", builtins::BUILTIN_NAMES.join(", ")),
                    )
                })
            }
            (None, Some(file)) => {
                let path = self.path.parent().unwrap_or(Path::new(".")).join(file);
                if !m.overrides().is_empty() {
                    return Err(self.invalid("mechanism", file.display(), "parameter overrides apply to planar_rr only"));
                }
                match path.extension().and_then(|e| e.to_str()) {
                    Some("toml") => crate::model_file::load_model(&path),
                    Some("urdf") => mechanics::urdf::from_urdf_file(&path)
                        .map_err(|e| self.invalid("mechanism.file", path.display(), e.to_string())),
                    _ => Err(self.invalid("mechanism.file", file.display(), "must end in .toml (DH table) or .urdf")),
                }
            }
        }
    }

    /// The model the engine simulates: [`Scene::model`], or for planar_rr the
    /// arm with `[simulation.engine]` overrides (model-mismatch studies).
    pub fn engine_model(&self) -> Result<Model, SceneError> {
        if self.is_planar_rr() {
            return Ok(builtins::planar_rr_from(&self.engine_planar_rr()?));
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

    fn check_vec(&self, field: &str, v: &[f64], n: usize) -> Result<(), SceneError> {
        if v.len() != n {
            return Err(self.invalid(field, format!("{v:?}"), format!("needs {n} entries, one per joint")));
        }
        if let Some(x) = v.iter().find(|x| !x.is_finite()) {
            return Err(self.invalid(field, x, "entries must be finite numbers"));
        }
        Ok(())
    }

    fn check_positive(&self, field: &str, v: f64) -> Result<(), SceneError> {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(self.invalid(field, v, "must be a finite number > 0"))
        }
    }

    /// Checks every rule the types cannot express.
    pub fn validate(&self) -> Result<(), SceneError> {
        if self.name.is_empty() || !self.name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-') {
            return Err(self.invalid("name", format!("{:?}", self.name), "use letters, digits, '_' or '-' only"));
        }
        let n = self.engine_model()?.dof();
        self.check_positive("mechanism.link_radius", self.mechanism.link_radius)?;
        self.check_vec("initial.q", &self.initial.q, n)?;
        if let Some(qd) = &self.initial.qd {
            self.check_vec("initial.qd", qd, n)?;
        }
        if self.reference.kind != "quintic" {
            return Err(self.invalid("reference.kind", format!("{:?}", self.reference.kind), "supported: \"quintic\""));
        }
        if self.reference.waypoints.is_empty() {
            return Err(self.invalid("reference.waypoints", "[]", "needs at least one waypoint"));
        }
        for (i, w) in self.reference.waypoints.iter().enumerate() {
            self.check_vec(&format!("reference.waypoints[{i}]"), w, n)?;
        }
        self.check_positive("reference.segment_time", self.reference.segment_time)?;
        if self.controller.kind != "computed_torque" {
            return Err(self.invalid(
                "controller.kind",
                format!("{:?}", self.controller.kind),
                "supported: \"computed_torque\"",
            ));
        }
        for (field, gains) in [("controller.kp", &self.controller.kp), ("controller.kv", &self.controller.kv)] {
            self.check_vec(field, gains, n)?;
            if let Some(k) = gains.iter().find(|k| **k < 0.0) {
                return Err(self.invalid(field, k, "gains must be >= 0"));
            }
        }
        let s = &self.simulation;
        self.check_positive("simulation.duration", s.duration)?;
        self.check_positive("simulation.dt", s.dt)?;
        self.check_positive("simulation.control_rate", s.control_rate)?;
        if s.substeps == 0 {
            return Err(self.invalid("simulation.substeps", 0, "must be >= 1"));
        }
        let ratio = 1.0 / (s.control_rate * s.dt);
        if ratio < 0.999 || (ratio - ratio.round()).abs() > 1e-6 * ratio {
            return Err(self.invalid(
                "simulation.control_rate",
                s.control_rate,
                format!("1/(control_rate·dt) = {ratio} must be a whole number ≥ 1 of physics steps per control tick"),
            ));
        }
        let o = &self.output;
        if !(o.frame_rate.is_finite() && o.frame_rate >= 0.0) {
            return Err(self.invalid("output.frame_rate", o.frame_rate, "must be >= 0 (0: no frames)"));
        }
        if o.width == 0 || o.height == 0 {
            return Err(self.invalid("output.width/height", format!("{}x{}", o.width, o.height), "must be > 0"));
        }
        let c = &self.checks;
        for (field, v) in [
            ("checks.max_residual_rms", c.max_residual_rms),
            ("checks.max_residual", c.max_residual),
            ("checks.max_tracking_error", c.max_tracking_error),
            ("checks.max_replay_error", c.max_replay_error),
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

    #[test]
    fn catalog_scene_parses() {
        let s = Scene::parse(GOOD, Path::new("rr.toml")).unwrap();
        assert_eq!(s.name, "rr_computed_torque");
        assert_eq!(s.steps_per_tick(), 1);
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
    fn parser_rejects_wrong_length_and_fractional_tick() {
        let text = GOOD.replace("q = [-1.2, 0.3]", "q = [-1.2]");
        let e = Scene::parse(&text, Path::new("rr.toml")).unwrap_err().to_string();
        assert!(e.contains("initial.q") && e.contains("2 entries"), "{e}");
        let text = GOOD.replace("control_rate = 1000.0", "control_rate = 300.0");
        let e = Scene::parse(&text, Path::new("rr.toml")).unwrap_err().to_string();
        assert!(e.contains("simulation.control_rate"), "{e}");
    }
}
