//! §7.2 scene: the two-finger hand closes on a disk resting on a pedestal,
//! squeezes it, lifts it and holds it, closed loop on its rapier twin
//! ([`crate::loops::gripper::run_lift_observed`] on `sim::gripper`). Frames show the physics bodies (fingers, fingertip
//! balls, the object with a mark for its rotation, the pedestal), the model's
//! ghost (the object at its reference and the fingers at the analytic IK of
//! the nominal grasp of that reference), the measured contact forces as arrows
//! pointing at the contacts and the friction cones as translucent wedges.
//! Plots: measured vs predicted normal and tangential force per contact, slip
//! and tracking error. Scene files name `[mechanism] kind = "hand_two_finger"`
//! (see `scenes/catalog/hand_two_finger_lift.toml`).

use std::path::{Path, PathBuf};

use mechanics::hand::{two_finger_hand, TwoFingerHand};
use nalgebra::{Isometry3, Point3, Vector2, Vector3};
use renders::{Camera, Color, DrawList, Material, Style};
use serde::Deserialize;
use sim::gripper::{nominal_grasp_round_tips, GripperOptions};

use crate::loops::gripper::{run_lift_observed, ExternalLoad, GripperGains, GripperSample, LiftPlan};

use crate::chapter7::Chapter7Summary;
use crate::error::{SceneError, SceneFile};
use crate::guard::until_error;
use crate::output::{io_err, LogFile, Staging};
use crate::runner::{CheckResult, FrameRenderer};
use crate::scene::{Output, Safety, StepSimulation};

/// The `[mechanism] kind` of a hand scene.
pub const STRUCTURE: &str = "hand_two_finger";

/// `[mechanism]` of a gripper scene: its kind, the fingertip radius and
/// link masses of the twin, and overrides of the builtin model's friction
/// coefficient and finger strength (as a serial arm's `[mechanism]` carries
/// its parameters).
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GripperMechanism {
    /// `"hand_two_finger"`.
    #[schemars(with = "GripperKind")]
    pub kind: String,
    /// Fingertip ball radius \[m\] (default: [`GripperOptions`]'s).
    pub tip_radius: Option<f64>,
    /// Finger link masses \[kg\] (default: [`GripperOptions`]'s).
    pub link_masses: Option<[f64; 2]>,
    /// Coulomb μ (model and engine; default: the builtin's).
    pub mu: Option<f64>,
    /// Finger strength f_max \[N\] (default: the builtin's).
    pub max_normal_force: Option<f64>,
}

/// `[mechanism] kind` of a gripper scene, for the scene format's JSON Schema.
#[derive(schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
#[allow(dead_code)] // a schema description only
enum GripperKind {
    /// The §7.2 two-finger gripper.
    HandTwoFinger,
}

/// The `[task] kind` of a gripper scene.
pub const TASK_KIND: &str = "grasp_and_lift";

/// A two-finger hand scene file (§7.2). `[mechanism]`, `[task]` and
/// `[simulation]` are required (every `[task]` key); the other tables are
/// optional (defaults: [`GripperGains`], [`GripperOptions`] and the builtin
/// `two_finger_hand`).
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GripperScene {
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
    /// `[mechanism] kind`, must be `"hand_two_finger"`.
    pub mechanism: GripperMechanism,
    /// `[simulation]`: duration (close, squeeze and lift of `[task]`, then
    /// the hold until the end), step and substeps (default 4: contacts).
    pub simulation: StepSimulation,
    /// `[task] kind = "grasp_and_lift"`: the grasp-and-lift plan.
    pub task: GripperTask,
    /// `[controller]`: the gripper's §7.2 law by name
    /// ([`crate::chapter7::laws`]: `grasp_force`, the only one shipped).
    pub controller: Option<GripperController>,
    /// An optional external force on the object.
    pub load: Option<LoadSpec>,
    /// §1 driver amplifiers, D/A and encoders of the four finger joints
    /// (finger 1's two, then finger 2's; [`crate::hardware`]; absent: ideal parts).
    #[serde(default)]
    pub hardware: crate::hardware::Hardware,
    /// `[safety]`: §1 abnormal-stop limits of the four finger joints
    /// (`effort` [N·m], `velocity` [rad/s]); a stop cuts the drivers and
    /// ends the run [`crate::loops::STOP_COAST`] later, and
    /// `checks.max_abnormal_stops` (default 0) fails it. The finger joints
    /// have no position limits and the gripper no wrist force sensor:
    /// `joint_limit` and `hand_force` are refused.
    #[serde(default)]
    pub safety: Option<Safety>,
    /// Frames.
    #[serde(default)]
    pub output: Output,
    /// Thresholds.
    #[serde(default)]
    pub checks: GripperChecks,
    /// The file it was read from.
    #[serde(skip)]
    pub path: PathBuf,
}

/// rapier substeps per physics step when `[simulation]` gives none (contacts).
const DEFAULT_SUBSTEPS: usize = 4;

/// `[controller]` of a gripper scene.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
pub struct GripperController {
    /// The law (one of [`crate::chapter7::laws`] for `hand_two_finger`).
    pub kind: String,
    /// `[controller.<law>]`: the gains of the law `kind` names ([`GainsSpec`];
    /// each key it lacks is [`GripperGains::default`]'s; checked at load).
    #[serde(flatten)]
    #[schemars(with = "GripperLawTables")]
    pub tables: std::collections::BTreeMap<String, toml::Value>,
}

/// The gain table of the shipped gripper law, for the scene format's JSON
/// Schema (a law added with `LAWS.register` takes the same keys).
#[derive(schemars::JsonSchema)]
#[allow(dead_code)] // a schema description only
struct GripperLawTables {
    /// `[controller.grasp_force]` (§7.2 + §9 (d)).
    grasp_force: Option<GainsSpec>,
}

/// `[task]` of a gripper scene: see [`LiftPlan`] (times \[s\], lengths \[m\], forces \[N\]).
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GripperTask {
    /// `"grasp_and_lift"`: close on the object, squeeze, lift, then hold until the end of the run.
    pub kind: String,
    /// Object centre on the pedestal at t = 0 \[m\].
    pub object_start: [f64; 2],
    /// Open fingertip gap to the object surface \[m\].
    pub open_gap: f64,
    /// Close phase \[s\].
    pub close_time: f64,
    /// Normal force at the end of the close phase \[N\].
    pub touch_force: f64,
    /// Squeeze phase \[s\].
    pub squeeze_time: f64,
    /// Regulated squeeze (f_min of the grasp-force solver) \[N\].
    pub squeeze_force: f64,
    /// Lift height \[m\].
    pub lift_height: f64,
    /// Lift duration \[s\] (then the hold, until `simulation.duration`).
    pub lift_time: f64,
}

/// `[controller.<law>]` of a gripper scene: any subset of [`GripperGains`] (names as its fields).
#[derive(Debug, Clone, Copy, Default, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GainsSpec {
    /// [N/m].
    pub tip_kp: Option<f64>,
    /// [N·s/m].
    pub tip_kd: Option<f64>,
    /// [1/s²].
    pub object_kp: Option<f64>,
    /// [1/s].
    pub object_kd: Option<f64>,
    /// [1/s²].
    pub rotation_kp: Option<f64>,
    /// [1/s].
    pub rotation_kd: Option<f64>,
    /// [N·s/m].
    pub contact_damping: Option<f64>,
    /// [1/s].
    pub internal_ki: Option<f64>,
}

/// `[load]`: an external force on the object from `start` on.
#[derive(Debug, Clone, Copy, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LoadSpec {
    /// Onset \[s\].
    pub start: f64,
    /// Force (x, y) \[N\].
    pub force: [f64; 2],
    /// Whether the controller knows it (default true).
    #[serde(default = "yes")]
    pub known: bool,
}

fn yes() -> bool {
    true
}

/// `[checks]` of a hand scene: each present threshold is a pass/fail line.
#[derive(Debug, Clone, Copy, Default, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GripperChecks {
    /// Max slip during the hold \[m\].
    pub max_slip: Option<f64>,
    /// Lowest allowed cone margin μ f_n − |f_t| over the hold \[N\] (0: inside the cones).
    pub min_cone_margin: Option<f64>,
    /// Max |f_meas − f_pred| / |f_pred| over the hold.
    pub max_prediction_error: Option<f64>,
    /// Lowest allowed lift \[m\].
    pub min_lift: Option<f64>,
    /// With `[safety]`: most abnormal stops allowed (default 0: a stop fails the run).
    pub max_abnormal_stops: Option<f64>,
}

impl SceneFile for GripperScene {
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

impl GripperScene {
    fn invalid(&self, field: &str, value: impl std::fmt::Display, rule: &str) -> SceneError {
        SceneError::invalid(&self.path, field, value, rule)
    }

    fn validate(&self) -> Result<(), SceneError> {
        if self.mechanism.kind != STRUCTURE {
            return Err(self.invalid("mechanism.kind", &self.mechanism.kind, "must be \"hand_two_finger\""));
        }
        if self.task.kind != TASK_KIND {
            return Err(self.invalid("task.kind", format!("{:?}", self.task.kind), &format!("the gripper's task is \"{TASK_KIND}\"")));
        }
        self.chain()?;
        crate::hardware::check_stop_limit(&self.path, self.safety.as_ref(), self.checks.max_abnormal_stops)?;
        self.law()?;
        let pos = |f: &str, v: f64| if v.is_finite() && v > 0.0 { Ok(()) } else { Err(self.invalid(f, v, "must be > 0")) };
        let p = &self.task;
        self.simulation.check(&self.path, crate::error::MAX_SUBSTEPS)?;
        for (f, v) in [
            ("task.open_gap", p.open_gap),
            ("task.close_time", p.close_time),
            ("task.touch_force", p.touch_force),
            ("task.squeeze_time", p.squeeze_time),
            ("task.squeeze_force", p.squeeze_force),
            ("task.lift_height", p.lift_height),
            ("task.lift_time", p.lift_time),
        ] {
            pos(f, v)?;
        }
        let duration = self.simulation.duration;
        let hold_start = p.close_time + p.squeeze_time + p.lift_time;
        if !(duration - hold_start >= self.simulation.dt) {
            return Err(self.invalid(
                "simulation.duration",
                duration,
                &format!("must be longer than task.close_time + squeeze_time + lift_time = {hold_start} s by at least one step (the rest of the run is the hold)"),
            ));
        }
        for (k, v) in p.object_start.iter().enumerate() {
            if !(v.is_finite() && v.abs() <= 10.0) {
                return Err(self.invalid(&format!("task.object_start[{k}]"), v, "must be a finite position within ±10 m"));
            }
        }
        let g = self.gain_table()?;
        let law = self.law()?;
        for (f, v) in [
            ("tip_kp", g.tip_kp),
            ("tip_kd", g.tip_kd),
            ("object_kp", g.object_kp),
            ("object_kd", g.object_kd),
            ("rotation_kp", g.rotation_kp),
            ("rotation_kd", g.rotation_kd),
            ("contact_damping", g.contact_damping),
            ("internal_ki", g.internal_ki),
        ] {
            if let Some(v) = v {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(self.invalid(&format!("controller.{law}.{f}"), v, "gains must be finite and >= 0"));
                }
            }
        }
        if g.tip_kp.is_some_and(|k| k <= 0.0) {
            return Err(self.invalid(&format!("controller.{law}.tip_kp"), 0.0, "must be > 0 (the touch preload is touch_force / tip_kp)"));
        }
        let h = &self.mechanism;
        if let Some(r) = h.tip_radius {
            if !(r.is_finite() && r > 1e-4 && r < 0.05) {
                return Err(self.invalid("mechanism.tip_radius", r, "must be in (0.1 mm, 5 cm)"));
            }
        }
        if let Some(m) = h.link_masses {
            for (k, v) in m.iter().enumerate() {
                if !(v.is_finite() && *v > 1e-6 && *v < 100.0) {
                    return Err(self.invalid(&format!("mechanism.link_masses[{k}]"), v, "must be in (1 mg, 100 kg)"));
                }
            }
        }
        if let Some(mu) = h.mu {
            if !(mu.is_finite() && mu > 0.0 && mu <= 10.0) {
                return Err(self.invalid("mechanism.mu", mu, "must be in (0, 10]"));
            }
        }
        if let Some(f) = h.max_normal_force {
            pos("mechanism.max_normal_force", f)?;
        }
        let f_max = self.model().max_normal_force;
        if p.touch_force > p.squeeze_force {
            return Err(self.invalid("task.touch_force", p.touch_force, "must be <= task.squeeze_force"));
        }
        if p.squeeze_force > f_max {
            return Err(self.invalid(
                "task.squeeze_force",
                p.squeeze_force,
                &format!("must be <= the finger strength mechanism.max_normal_force = {f_max} N (raise it or squeeze less)"),
            ));
        }
        if let Some(l) = &self.load {
            if !(l.start.is_finite() && l.start >= 0.0) {
                return Err(self.invalid("load.start", l.start, "must be finite and >= 0"));
            }
            for (k, v) in l.force.iter().enumerate() {
                if !(v.is_finite() && v.abs() <= 1e4) {
                    return Err(self.invalid(&format!("load.force[{k}]"), v, "must be finite, |F| <= 1e4 N"));
                }
            }
        }
        crate::error::check_output(&self.path, self.output.frame_rate, self.output.width, self.output.height, duration)?;
        self.output.refuse_joint_space_keys(&self.path, "the two-finger gripper")?;
        Ok(())
    }

    /// The analytic model of the scene: the builtin with the `[mechanism]` overrides.
    pub fn model(&self) -> TwoFingerHand {
        let mut m = two_finger_hand();
        if let Some(mu) = self.mechanism.mu {
            m.mu = mu;
        }
        if let Some(f) = self.mechanism.max_normal_force {
            m.max_normal_force = f;
        }
        m
    }

    /// Twin options of the scene.
    pub fn options(&self) -> GripperOptions {
        let d = GripperOptions::default();
        GripperOptions {
            dt: self.simulation.dt,
            substeps: self.simulation.substeps.unwrap_or(DEFAULT_SUBSTEPS),
            tip_radius: self.mechanism.tip_radius.unwrap_or(d.tip_radius),
            link_masses: self.mechanism.link_masses.unwrap_or(d.link_masses),
        }
    }

    /// Names of the finger joints in stop messages (finger 1's two, then finger 2's).
    pub fn joint_names() -> Vec<String> {
        (1..=2).flat_map(|f| (1..=2).map(move |j| format!("finger {f} joint {j}"))).collect()
    }

    /// The §1 hardware chain of the four finger joints: `[hardware]` with
    /// the abnormal stop of `[safety]` (errors name `hardware.<key>` or `safety.<key>`).
    pub fn chain(&self) -> Result<crate::hardware::Chain, SceneError> {
        let joints = crate::hardware::ActuatedJoints {
            ranges: &[(f64::NEG_INFINITY, f64::INFINITY); 4],
            no_ranges: "the gripper's finger joints have no position limits; drop the key",
            no_hand_force: Some("the gripper has no wrist force sensor (its contact forces are read at the fingertips); drop the key"),
        };
        self.hardware.chain(&self.path, self.safety.as_ref(), &joints)
    }

    /// The lift plan of the scene.
    pub fn lift_plan(&self) -> LiftPlan {
        let p = &self.task;
        LiftPlan {
            object_start: Vector2::from(p.object_start),
            open_gap: p.open_gap,
            close_time: p.close_time,
            touch_force: p.touch_force,
            squeeze_time: p.squeeze_time,
            squeeze_force: p.squeeze_force,
            lift_height: p.lift_height,
            lift_time: p.lift_time,
            hold_time: self.simulation.duration - (p.close_time + p.squeeze_time + p.lift_time),
        }
    }

    /// Controller gains and law of the scene (an unknown law is an error
    /// naming `controller.kind`).
    pub fn gripper_gains(&self) -> Result<GripperGains, SceneError> {
        let d = GripperGains::default();
        let g = self.gain_table()?;
        Ok(GripperGains {
            tip_kp: g.tip_kp.unwrap_or(d.tip_kp),
            tip_kd: g.tip_kd.unwrap_or(d.tip_kd),
            object_kp: g.object_kp.unwrap_or(d.object_kp),
            object_kd: g.object_kd.unwrap_or(d.object_kd),
            rotation_kp: g.rotation_kp.unwrap_or(d.rotation_kp),
            rotation_kd: g.rotation_kd.unwrap_or(d.rotation_kd),
            contact_damping: g.contact_damping.unwrap_or(d.contact_damping),
            internal_ki: g.internal_ki.unwrap_or(d.internal_ki),
            law: self.law()?,
        })
    }

    /// `[controller.<law>]` of the law the scene runs (empty when absent;
    /// tables of the gripper's other laws may be there too): a table for no
    /// gripper law, or a key that is not a gain, is an error naming
    /// `controller.<key>`.
    pub fn gain_table(&self) -> Result<GainsSpec, SceneError> {
        let law = self.law()?;
        let Some(c) = &self.controller else { return Ok(GainsSpec::default()) };
        let laws = crate::chapter7::laws_of(STRUCTURE);
        let mut out = GainsSpec::default();
        for (name, table) in &c.tables {
            let field = format!("controller.{name}");
            if !table.is_table() {
                return Err(self.invalid(&field, table, "[controller] takes `kind` and a [controller.<law>] table of a law's gains"));
            }
            if !laws.contains(&name.as_str()) {
                return Err(self.invalid(&field, "table", &format!("not a law of a {STRUCTURE} scene (one of {laws:?})")));
            }
            let g: GainsSpec = table.clone().try_into().map_err(|e: toml::de::Error| self.invalid(&field, "table", e.message()))?;
            if name == law {
                out = g;
            }
        }
        Ok(out)
    }

    /// The law the scene runs: its `[controller] kind`, else `grasp_force`
    /// (named as the registry spells it).
    pub fn law(&self) -> Result<&'static str, SceneError> {
        crate::chapter7::law_named(&self.path, STRUCTURE, self.controller.as_ref().map(|c| c.kind.as_str()), GripperGains::default().law)
    }
}

fn p3(v: &Vector2<f64>, z: f64) -> Point3<f64> {
    Point3::new(v.x, v.y, z)
}

const FORCE_SCALE: f64 = 0.008; // m of arrow per N
const CONE_LENGTH: f64 = 0.03; // m

/// One frame: pedestal, fingers and object from the physics, the model's
/// ghost, contact-force arrows (tail outside, tip at the contact, pointing
/// along the force on the object) and friction-cone wedges.
/// The frames' camera: [`crate::draw::fit_planar`] of what the run draws —
/// finger bases, the fingers open at the start (tips `open_gap` outside the
/// object) and closed on the object at its start and at the top of the lift
/// (elbows and tips by the fingers' IK, the elbows-outside branches the loop
/// uses), the object at both heights, the pedestal and the friction cones.
fn gripper_camera(model: &TwoFingerHand, opts: &GripperOptions, plan: &LiftPlan, width: u32, height: u32) -> Camera {
    use mechanics::parallel::Branch;
    let (r, rho) = (model.object.radius, opts.tip_radius);
    let mut points: Vec<Point3<f64>> = Vec::new();
    let mut disk = |c: Vector2<f64>, radius: f64| {
        points.push(Point3::new(c.x - radius, c.y - radius, 0.0));
        points.push(Point3::new(c.x + radius, c.y + radius, 0.0));
    };
    let o0 = plan.object_start;
    let lifted = o0 + Vector2::new(0.0, plan.lift_height);
    for (k, f) in model.fingers.iter().enumerate() {
        // Base block (half-size 0.01 × 0.008 below the joint).
        disk(f.base, 0.016);
        let side = if k == 0 { -1.0 } else { 1.0 };
        let branch = if k == 0 { Branch::Plus } else { Branch::Minus };
        for (centre, gap) in [(o0, plan.open_gap), (o0, 0.0), (lifted, 0.0)] {
            let tip = centre + Vector2::new(side * (r + rho + gap), 0.0);
            if let Some(q) = f.ik(&tip, branch) {
                disk(f.elbow(&q), 0.008);
                disk(f.fk(&q), rho);
            }
            // The friction cone at the contact opens outward by CONE_LENGTH.
            disk(centre + Vector2::new(side * r, 0.0), CONE_LENGTH);
        }
    }
    for c in [o0, lifted] {
        disk(c, r);
    }
    // Pedestal: 4 cm tall under the object's start.
    disk(Vector2::new(o0.x, o0.y - r - 0.04), 0.0);
    crate::draw::fit_planar(&renders::Bounds::of_points(&points), width, height)
}

fn hand_frame(model: &TwoFingerHand, opts: &GripperOptions, s: &GripperSample, start: &Vector2<f64>, ghost: Option<&mechanics::hand::Grasp>) -> DrawList {
    let mut list = DrawList::default();
    let r_link = 0.004;
    let rho = opts.tip_radius;
    let r = model.object.radius;
    // Pedestal (as built by the twin: half-width r/2, 4 cm tall, top at start.y − r).
    let top = start.y - r;
    list.cuboid(Isometry3::translation(start.x, top - 0.02, -0.01), Vector3::new(0.5 * r, 0.02, 0.01), Material::solid(Color::GREY));
    // Fingers from the measured joint angles.
    for (k, f) in model.fingers.iter().enumerate() {
        let elbow = f.elbow(&s.q[k]);
        let tip = s.tips[k];
        let c = crate::draw::link_color(k);
        list.cuboid(Isometry3::translation(f.base.x, f.base.y - 0.008, -0.008), Vector3::new(0.01, 0.008, 0.006), Material::solid(Color::DARK_GREY));
        list.capsule(p3(&f.base, 0.0), p3(&elbow, 0.0), r_link, Material::solid(c));
        list.capsule(p3(&elbow, 0.0), p3(&tip, 0.0), r_link, Material::solid(c));
        for p in [f.base, elbow] {
            list.cylinder(p3(&p, -0.8 * r_link), p3(&p, 0.8 * r_link), 1.3 * r_link, Material::solid(Color::DARK_GREY));
        }
        list.sphere(p3(&tip, 0.0), rho, Material::solid(Color::rgb(0.3, 0.3, 0.33)));
    }
    // Object (disk) and a radius mark showing its rotation.
    let o = s.object.position();
    list.cylinder(p3(&o, -0.006), p3(&o, 0.006), r, Material::solid(Color::rgb(0.85, 0.75, 0.35)));
    let mark = o + 0.8 * r * Vector2::new(s.object.phi.cos(), s.object.phi.sin());
    list.capsule(p3(&o, 0.007), p3(&mark, 0.007), 0.0015, Material::solid(Color::rgb(0.4, 0.3, 0.1)));
    // The model's ghost: object at its reference, fingers at the analytic IK of that grasp.
    let ghost_mat = Material { color: crate::draw::GHOST_COLOR, style: Style::Ghost };
    let oref = s.reference.position();
    list.cylinder(p3(&oref, 0.008), p3(&oref, 0.014), 1.02 * r, ghost_mat);
    if let Some(g) = ghost {
        for (k, f) in model.fingers.iter().enumerate() {
            let elbow = f.elbow(&g.finger_q[k]);
            let tip = f.fk(&g.finger_q[k]);
            list.capsule(p3(&f.base, 0.012), p3(&elbow, 0.012), 1.3 * r_link, ghost_mat);
            list.capsule(p3(&elbow, 0.012), p3(&tip, 0.012), 1.3 * r_link, ghost_mat);
        }
    }
    // Friction cones (wedges opening outward from each contact) and force arrows.
    let z = 0.02;
    for k in 0..2 {
        let c = s.contacts[k];
        let n = s.normals[k];
        let t = Vector2::new(-n.y, n.x);
        let mu = model.mu;
        let edge = |sgn: f64| c - CONE_LENGTH * (n + sgn * mu * t) / (1.0 + mu * mu).sqrt();
        let cone_color = Color { r: 0.2, g: 0.55, b: 0.9, a: 0.3 };
        list.trimesh(vec![p3(&c, z), p3(&edge(1.0), z), p3(&edge(-1.0), z)], vec![[0, 1, 2], [0, 2, 1]], Material { color: cone_color, style: Style::Ghost });
        list.polyline(vec![p3(&edge(1.0), z), p3(&c, z), p3(&edge(-1.0), z)], 0.0006, Material::solid(Color::rgb(0.15, 0.4, 0.75)));
        let f = s.measured[k];
        if f.norm() > 1e-6 {
            let tail = c - FORCE_SCALE * f;
            list.arrow(p3(&tail, z + 0.002), p3(&c, z + 0.002), 0.0012, Material::solid(Color::rgb(0.85, 0.15, 0.15)));
        }
        if s.predicted[k].x.is_finite() {
            let tail = c - FORCE_SCALE * s.predicted[k];
            list.polyline(vec![p3(&tail, z + 0.004), p3(&c, z + 0.004)], 0.0005, Material::solid(Color::rgb(0.1, 0.1, 0.1)));
        }
    }
    list
}

/// Runs a hand scene and writes `<out>/<name>/{log.csv, summary.json, plots/, frames/}`.
///
/// A run that stops with an error or a panic keeps what it wrote in
/// `<out>/<scene>.failed/` (see [`crate::output`]).
pub fn run_gripper(
    scene: &GripperScene,
    out: &Path,
    with_frames: bool,
    frames: &mut FrameRenderer,
    progress: &mut dyn FnMut(f64),
) -> Result<Chapter7Summary, SceneError> {
    crate::output::start_run(&scene.path);
    crate::output::keep_failure(run_gripper_staged(scene, out, with_frames, frames, progress))
}

/// The body of [`run_gripper`].
fn run_gripper_staged(
    scene: &GripperScene,
    out: &Path,
    with_frames: bool,
    frames: &mut FrameRenderer,
    progress: &mut dyn FnMut(f64),
) -> Result<Chapter7Summary, SceneError> {
    let name = scene.name.clone();
    let title = crate::draw::title_of(&scene.name, &scene.title);
    let sim_err = |source| SceneError::Sim { scene: name.clone(), source };
    let render_err = |source| SceneError::Render { scene: name.clone(), source };
    std::fs::create_dir_all(out).map_err(io_err(out))?;
    let want_frames = with_frames && scene.output.frame_rate > 0.0;
    let staging = Staging::new(out, &name, want_frames)?.animated(&scene.output);
    let model = scene.model();
    let opts = scene.options();
    let plan = scene.lift_plan();
    let load = scene.load.map(|l| ExternalLoad { start: l.start, force: Vector2::from(l.force), known: l.known });
    let log_path = staging.dir.join("log.csv");
    let mut log = LogFile::create(
        &log_path,
        &[
            "t", "phase", "x_ref", "y_ref", "x", "y", "phi", "f_n_1", "f_t_1", "f_n_2", "f_t_2", "f_n_1_pred", "f_t_1_pred", "f_n_2_pred",
            "f_t_2_pred", "internal", "internal_desired", "slip", "sliding", "tau_1_1", "tau_1_2", "tau_2_1", "tau_2_2", "feasible", "drives_on",
        ],
    )?;
    let every = if want_frames { ((1.0 / (scene.output.frame_rate * scene.simulation.dt)).round() as usize).max(1) } else { usize::MAX };
    let (w, h) = (scene.output.width, scene.output.height);
    let camera = gripper_camera(&model, &opts, &plan, w, h);
    let mut n_frames = 0;
    // The plotted series keep every `stride`-th tick (log.csv has them all).
    let ticks = (plan.duration() / scene.simulation.dt).round() as usize;
    let stride = crate::guard::plot_stride(ticks);
    let mut t_axis = Vec::new();
    let mut cols: Vec<Vec<f64>> = (0..11).map(|_| Vec::new()).collect();
    let guard = crate::guard::Guard::new(&name, scene.simulation.dt, scene.simulation.dt);
    let scale = plan.lift_height.max(plan.open_gap).max(0.01);
    let (mut k, mut failure) = (0usize, None);
    let mut observe = until_error(&mut failure, |s: &GripperSample| {
        guard.finite(k, "object pose (x, y, φ)", &[s.object.x, s.object.y, s.object.phi])?;
        let off = ((s.object.x - s.reference.x).powi(2) + (s.object.y - s.reference.y).powi(2)).sqrt();
        guard.deviation(k, "object distance from its reference", off, scale, "max(1 cm, lift height, open gap)")?;
        guard.finite(k, "finger torques τ", s.tau.as_slice())?;
        guard.finite(k, "sensed contact forces", &[s.measured_normal[0], s.measured_tangential[0], s.measured_normal[1], s.measured_tangential[1]])?;
        log.row(&[
            s.t,
            f64::from(s.phase.index()),
            s.reference.x,
            s.reference.y,
            s.object.x,
            s.object.y,
            s.object.phi,
            s.measured_normal[0],
            s.measured_tangential[0],
            s.measured_normal[1],
            s.measured_tangential[1],
            s.predicted_normal[0],
            s.predicted_tangential[0],
            s.predicted_normal[1],
            s.predicted_tangential[1],
            s.internal_measured,
            s.internal_desired,
            s.slip,
            s.sliding,
            s.tau[0],
            s.tau[1],
            s.tau[2],
            s.tau[3],
            f64::from(u8::from(s.feasible)),
            f64::from(u8::from(s.drives_on)),
        ])?;
        if k % stride == 0 {
            t_axis.push(s.t);
            let vals = [
            s.measured_normal[0],
            s.predicted_normal[0],
            s.measured_tangential[0],
            s.predicted_tangential[0],
            s.measured_normal[1],
            s.predicted_normal[1],
            s.measured_tangential[1],
            s.predicted_tangential[1],
            s.slip.max(1e-16),
            s.sliding.max(1e-16),
            (s.object.position() - s.reference.position()).norm().max(1e-16),
            ];
            for (c, v) in cols.iter_mut().zip(vals) {
                c.push(v);
            }
        }
        if want_frames && k % every == 0 {
            let ghost = nominal_grasp_round_tips(&model, s.reference.position(), opts.tip_radius).ok();
            let mut list = hand_frame(&model, &opts, s, &plan.object_start, ghost.as_ref());
            let text = crate::draw::TextSizes::for_height(h);
            list.title(&title, text.title);
            list.time_stamp_every(s.t, 1.0 / scene.output.frame_rate, text.label);
            let img = frames.get(w, h).map_err(render_err)?.render(&list, &camera).map_err(render_err)?;
            renders::save_png_atomic(&img, &staging.dir.join("frames").join(format!("{n_frames:06}.png"))).map_err(render_err)?;
            n_frames += 1;
        }
        k += 1;
        if k % 100 == 0 {
            progress(k as f64 / ticks.max(1) as f64);
        }
        Ok(())
    });
    let chain = scene.chain()?;
    let run = run_lift_observed(&model, opts, &plan, scene.gripper_gains()?, load, &chain, &mut observe).map_err(sim_err)?;
    drop(observe);
    failure.take().map_or(Ok(()), Err)?;
    log.finish()?;
    progress(1.0);
    write_plots(&staging.dir.join("plots"), &name, &title, &t_axis, &cols)?;

    // Time simulated: the whole run, unless an abnormal stop ended it; the
    // hold's figures are none when it ended before the hold.
    let simulated = if k < ticks { k as f64 * scene.simulation.dt } else { scene.simulation.duration };
    let held = |v: f64| if simulated > plan.hold_start() + 0.5 * scene.simulation.dt { v } else { f64::NAN };
    let (slip_hold, cone_margin, prediction) = (held(run.max_slip_hold), held(run.min_cone_margin), held(run.max_prediction_error));
    let mut metrics = std::collections::BTreeMap::new();
    metrics.insert("lift_m".to_string(), run.lift);
    metrics.insert("max_slip_hold_m".to_string(), slip_hold);
    metrics.insert("max_slip_lift_and_hold_m".to_string(), run.max_slip);
    metrics.insert("max_sliding_hold_m".to_string(), held(run.max_sliding_hold));
    metrics.insert("max_sliding_lift_and_hold_m".to_string(), run.max_sliding);
    metrics.insert("min_cone_margin_n".to_string(), cone_margin);
    metrics.insert("min_normal_force_hold_n".to_string(), held(run.min_normal_hold));
    metrics.insert("max_prediction_error".to_string(), prediction);
    metrics.insert("max_tracking_error_m".to_string(), run.max_tracking);
    metrics.insert("infeasible_ticks".to_string(), run.infeasible_ticks as f64);
    metrics.insert("real_time_factor".to_string(), simulated / run.wall_s.max(1e-9));
    let c = &scene.checks;
    let mut checks: Vec<CheckResult> = [
        CheckResult::if_set("max_slip", slip_hold, c.max_slip, true),
        CheckResult::if_set("min_cone_margin", cone_margin, c.min_cone_margin, false),
        CheckResult::if_set("max_prediction_error", prediction, c.max_prediction_error, true),
        CheckResult::if_set("min_lift", run.lift, c.min_lift, false),
    ]
    .into_iter()
    .flatten()
    .collect();

    let stop_events = crate::chapter7::stop_books(scene.safety.is_some(), &run.stops, &[], &GripperScene::joint_names(), c.max_abnormal_stops, &mut metrics, &mut checks);
    let passed = checks.iter().all(|c| c.pass);
    let summary = Chapter7Summary {
        scene: name,
        duration: simulated,
        ended_early: k < ticks,
        frames: n_frames,
        metrics,
        checks,
        passed,
        stop_events,
        out_dir: PathBuf::new(),
    };
    summary.finish(staging, &crate::draw::title_of(&scene.name, &scene.title))
}

/// `plots/contact_forces.{png,svg}` (measured solid, predicted dashed, per
/// contact) and `plots/slip.{png,svg}` (slip, sliding and tracking error,
/// log scale), titled `title` (`scene` names the scene in errors).
fn write_plots(dir: &Path, scene: &str, title: &str, t: &[f64], cols: &[Vec<f64>]) -> Result<(), SceneError> {
    use renders::plot::{LinePlot, Series};
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let plot_err = |plot: &str| {
        let plot = plot.to_string();
        move |source| SceneError::Plot { scene: scene.into(), plot, source }
    };
    let names = ["f_n contact 0", "f_t contact 0", "f_n contact 1", "f_t contact 1"];
    let mut p = LinePlot::new(format!("{title} — contact forces, measured (solid) vs predicted (dashed)"), ("time", "s"), ("force", "N"));
    for (i, nm) in names.iter().enumerate() {
        let c = Color::palette(i);
        p = p.series(Series::new(format!("{nm} measured"), t.to_vec(), cols[2 * i].clone()).color(c));
        // The prediction exists only for force-control ticks with a feasible wrench.
        let (tp, yp): (Vec<f64>, Vec<f64>) = t.iter().zip(&cols[2 * i + 1]).filter(|(_, y)| y.is_finite()).map(|(a, b)| (*a, *b)).unzip();
        if !tp.is_empty() {
            p = p.series(Series::new(format!("{nm} predicted"), tp, yp).color(c).dashed());
        }
    }
    for ext in ["png", "svg"] {
        p.save(&dir.join(format!("contact_forces.{ext}"))).map_err(plot_err("contact_forces"))?;
    }
    let p = LinePlot::new(format!("{title} — slip and tracking"), ("time", "s"), ("error", "m"))
        .error("slip since the lift start (material point vs fingertip) [m]", t, &cols[8], true)
        .error("sliding at the contacts since the lift start [m]", t, &cols[9], true)
        .error("object position error [m]", t, &cols[10], true);
    for ext in ["png", "svg"] {
        p.save(&dir.join(format!("slip.{ext}"))).map_err(plot_err("slip"))?;
    }
    Ok(())
}
