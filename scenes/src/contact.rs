//! §9 contact tasks on the physics twin: a scene with a `[task]` (press a
//! wall, slide along a table, guarded move then hold) run with one of the
//! chapter's controllers, seeing only the sensors (encoder q, q̇, the force
//! sensor through its A/D) of a [`sim::Rig`] with the maintenance function.
//!
//! The run is a [`crate::loops::ClosedLoop`] (`ContactLoop`) driven by the
//! one loop [`crate::loops::run`]; per control tick (sense → reference →
//! control → actuate → step → log):
//! 1. **sense**: [`sim::Readings`] → [`SensedState`]; the sensor wrench (Σe
//!    axes) is turned into Σ0 axes with the controller-side FK of the sensed q;
//! 2. **reference**: the task's hand path / guarded move and force profile
//!    ([`TaskReference`]);
//! 3. **control**: `Controller::update`;
//! 4. **actuate + step**: `sim::Rig::tick_observed` (drivers, physics
//!    steps, sensors, abnormal-stop check);
//! 5. **log**: one `log.csv` row (see [`LOG_COLUMNS`]), written as the run
//!    goes; the figures accumulate tick by tick
//!    ([`ContactMetricsAccumulator`]) and the plotted series keep at most
//!    [`crate::guard::RESERVE_MAX`] points (every k-th tick), so memory does
//!    not grow with `duration`.
//!
//! A run ends at `simulation.duration`, or at the tick at which the
//! maintenance function cuts the drivers (the event is in `summary.json`).
//!
//! Sign conventions (from `mechanics::control`): the wrench is the one the
//! hand exerts on the environment, Σ0 axes; with the surface's outward
//! normal n the normal force is F_n = −n · f (positive when pressing) and the
//! force reference is F_d = −F n. The tangential error is the distance from
//! the hand to its reference projected on the surface, ‖(I − n nᵀ)(p_d − p)‖.

use std::collections::VecDeque;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

use mechanics::chain::{Data, Model};
use mechanics::control::metrics::{ContactMetrics, ContactMetricsAccumulator, ContactThresholds};
use mechanics::control::{CommandKind, Controller, Reference, SensedState};
use mechanics::dynamics::data::DynamicsData;
use mechanics::dynamics::Dynamics;
use mechanics::energy::{total_energy, EnergyWork};
use mechanics::kinematics::fk_all;
use mechanics::trajectory::{ForceProfile, GuardedMove, HandPath, Timing};
use mechanics::transforms::{rot_from_rpy, Rpy, Transform};
use nalgebra::{Isometry3, Matrix3, Point3, Translation3, UnitQuaternion, Vector3, Vector6};
use renders::{Camera, Color, DrawList, Material as DrawMaterial, Style};
use serde::Serialize;
use sim::builder::{realisable_model, BuildOptions};
use sim::{ArmSpec, ArmWorld, HandShape, HandSpec, Material, Rig, StepOptions};

use crate::draw;
use crate::error::SceneError;
use crate::output::{indexed, io_err, LogFile, Staging};
use crate::runner::{CheckResult, FrameRenderer, RunOptions, SceneSummary};
use crate::controllers::{BuiltController, ContactRows};
use crate::scene::{Scene, Task};

/// Columns of a contact scene's `log.csv` (per joint i = 1…n: q_i, qd_i, tau_i).
pub const LOG_COLUMNS: &str = "t [s]; q_1..q_n [rad]; qd_1..qd_n [rad/s]; tau_1..tau_n [N·m] (applied over [t, t+dt)); \
hand_x,y,z [m] (physics, Σ0); f_x,f_y,f_z [N], m_x,m_y,m_z [N·m] (sensor, hand on environment, Σ0 axes); \
f_n, f_n_ref [N] (normal force, positive pressing); tangential_error [m]; drives_on (1/0); \
energy, torque_work, contact_work [J]";

/// Colours of the runs in overlaid plots (one per controller, cycling).
pub const RUN_COLORS: [Color; 7] = [
    Color { r: 0.16, g: 0.40, b: 0.72, a: 1.0 },
    Color { r: 0.90, g: 0.50, b: 0.12, a: 1.0 },
    Color { r: 0.20, g: 0.60, b: 0.35, a: 1.0 },
    Color { r: 0.80, g: 0.15, b: 0.20, a: 1.0 },
    Color { r: 0.55, g: 0.35, b: 0.70, a: 1.0 },
    Color { r: 0.10, g: 0.65, b: 0.70, a: 1.0 },
    Color { r: 0.50, g: 0.40, b: 0.20, a: 1.0 },
];

/// Penetration of an arm link into an environment box at t = 0 above which
/// the run warns \[m\] (below it: touching, e.g. a base resting on a table).
const LINK_OVERLAP_TOLERANCE: f64 = 1e-6;

/// Default reference penetration of controllers without a normal stiffness \[m\].
const DEFAULT_PRESS_DEPTH: f64 = 0.005;

/// Length of the contact-force arrow in the frames per newton \[m/N\] (1 cm/N).
pub const ARROW_M_PER_N: f64 = 0.01;

/// Colour of the contact-force arrow: purple, apart from the red/green/blue
/// frame axes (the x axis of Σe lies along a pressing hand's force).
pub const FORCE_COLOR: Color = Color { r: 0.55, g: 0.2, b: 0.75, a: 1.0 };

/// Index (0, 1, 2) of the Σ0 axis the (axis-aligned, unit) normal lies on.
fn normal_axis(n: &[f64; 3]) -> Option<usize> {
    let nz: Vec<usize> = (0..3).filter(|&k| n[k] != 0.0).collect();
    (nz.len() == 1 && n[nz[0]].abs() == 1.0).then(|| nz[0])
}

/// `[task]` rules (called by [`Scene::validate`]): kind, surface, normal,
/// kind-specific keys, and the controller named in `controller.kind` plus
/// every per-controller table present must build.
pub fn validate_task(scene: &Scene) -> Result<(), SceneError> {
    let t = scene.task.as_ref().expect("contact scene");
    if !["press", "slide", "guarded"].contains(&t.kind.as_str()) {
        return Err(scene.error("task.kind", format!("{:?}", t.kind), "supported: \"press\", \"slide\", \"guarded\""));
    }
    if !scene.environment.boxes.iter().any(|b| b.name == t.surface) {
        let names: Vec<&str> = scene.environment.boxes.iter().map(|b| b.name.as_str()).collect();
        return Err(scene.error("task.surface", format!("{:?}", t.surface), format!("no such [[environment.box]]; boxes: {names:?}")));
    }
    let axis = normal_axis(&t.normal)
        .ok_or_else(|| scene.error("task.normal", format!("{:?}", t.normal), "must be a unit axis of Σ0: ±x, ±y or ±z"))?;
    scene.check_positive("task.force", t.force)?;
    for (k, v) in [
        ("task.approach_time", t.approach_time),
        ("task.force_ramp", t.force_ramp),
        ("task.length", t.length),
        ("task.speed", t.speed),
        ("task.accel", t.accel),
        ("task.approach_speed", t.approach_speed),
        ("task.approach_accel", t.approach_accel),
        ("task.max_travel", t.max_travel),
        ("task.threshold", t.threshold),
        ("task.steady_window", t.steady_window),
    ] {
        if let Some(v) = v {
            scene.check_positive(k, v)?;
        }
    }
    for (k, v) in [("task.force_start", t.force_start), ("task.press_depth", t.press_depth), ("task.press_time", t.press_time)] {
        if let Some(v) = v {
            if !(v.is_finite() && v >= 0.0) {
                return Err(scene.error(k, v, "must be >= 0"));
            }
        }
    }
    if t.kind == "slide" {
        let d = t.direction.ok_or_else(|| scene.error("task.direction", "missing", "a slide needs a unit direction along the surface"))?;
        let dv = Vector3::from(d);
        if (dv.norm() - 1.0).abs() > 1e-6 || dv.dot(&Vector3::from(t.normal)).abs() > 1e-6 {
            return Err(scene.error("task.direction", format!("{d:?}"), "must be a unit vector perpendicular to task.normal"));
        }
        if t.length.is_none() || t.speed.is_none() {
            return Err(scene.error("task.length/speed", "missing", "a slide needs length [m] and speed [m/s]"));
        }
    }
    if t.kind == "guarded" && t.approach_speed.is_none() {
        return Err(scene.error("task.approach_speed", "missing", "a guarded move needs approach_speed [m/s]"));
    }
    let model = scene.model()?;
    let planar = crate::controllers::is_planar(&model, &scene.initial.q).map_err(|e| scene.error("initial.q", format!("{:?}", scene.initial.q), e.to_string()))?;
    if planar && axis == 2 {
        return Err(scene.error("task.normal", format!("{:?}", t.normal), "a planar (x–y) arm needs a normal along ±x or ±y"));
    }
    let chain = scene.hardware.build(&scene.path, model.dof())?;
    crate::controllers::check_all(scene, &model, planar, Some(ContactRows { normal_row: axis }), chain.adapter.driver_kind())
}

// ---------------------------------------------------------------------------
// The task reference.
// ---------------------------------------------------------------------------

/// The hand and force reference of a contact task (Σ0).
pub enum TaskReference {
    /// Press / slide: a hand path (lines and holds) and a force ramp.
    Path {
        /// Hand path.
        path: HandPath,
        /// Force reference (hand on the environment).
        force: ForceProfile,
    },
    /// Guarded move: approach until contact, then hold and ramp the force.
    Guarded(GuardedMove),
}

impl TaskReference {
    /// Writes the hand and force parts of `r` at time `t` \[s\] given the
    /// sensed wrench (Σ0, for the guarded move's switch).
    pub fn update(&mut self, t: f64, wrench: Option<&Vector6<f64>>, r: &mut Reference) {
        match self {
            TaskReference::Path { path, force } => {
                path.sample_into(t, &mut r.hand);
                r.force = force.sample(t);
            }
            TaskReference::Guarded(g) => {
                g.update(t, wrench, r);
            }
        }
    }
}

/// The geometry of a contact task, in Σ0.
#[derive(Debug, Clone, Copy)]
pub struct TaskGeometry {
    /// Outward unit normal n of the pressed face.
    pub normal: Vector3<f64>,
    /// Σ0 axis of n (0, 1, 2) = the force row of the task.
    pub axis: usize,
    /// A point of the face \[m\].
    pub surface_point: Vector3<f64>,
    /// Hand start pose (FK of `initial.q`).
    pub start: Transform,
    /// Hand centre position that just touches the face, straight along −n from the start \[m\].
    pub touch: Vector3<f64>,
}

impl TaskGeometry {
    /// Geometry of `task` for a hand ball of radius `radius` starting at `start`.
    pub fn new(scene: &Scene, task: &Task, start: Transform, radius: f64) -> TaskGeometry {
        let b = scene.environment.boxes.iter().find(|b| b.name == task.surface).expect("validated surface");
        let n = Vector3::from(task.normal);
        let rot = box_rotation(&b.rpy);
        let local = rot.transpose() * n;
        let half = Vector3::from(b.size) * 0.5;
        let offset: f64 = (0..3).map(|i| local[i].abs() * half[i]).sum();
        let surface_point = Vector3::from(b.position) + n * offset;
        let height = n.dot(&(start.pos - surface_point));
        let touch = start.pos - n * (height - radius);
        TaskGeometry { normal: n, axis: normal_axis(&task.normal).expect("validated normal"), surface_point, start, touch }
    }

    /// Normal force F_n = −n · f \[N\] of a wrench f (hand on the environment, Σ0).
    pub fn normal_force(&self, w: &Vector6<f64>) -> f64 {
        -self.normal.dot(&Vector3::new(w[0], w[1], w[2]))
    }

    /// ‖(I − n nᵀ)(p_d − p)‖ \[m\].
    pub fn tangential_error(&self, p_ref: &Vector3<f64>, p: &Vector3<f64>) -> f64 {
        let e = p_ref - p;
        (e - self.normal * self.normal.dot(&e)).norm()
    }
}

/// Warnings for each environment box the hand ball (centre `p` in the arm's
/// base frame, radius `r`) intersects at t = 0: the run starts in contact.
fn start_overlaps(scene: &Scene, p: &Vector3<f64>, r: f64) -> Vec<String> {
    let mut out = Vec::new();
    for (i, b) in scene.environment.boxes.iter().enumerate() {
        let local = box_rotation(&b.rpy).transpose() * (p - Vector3::from(b.position));
        let half = Vector3::from(b.size) * 0.5;
        let nearest = Vector3::new(local.x.clamp(-half.x, half.x), local.y.clamp(-half.y, half.y), local.z.clamp(-half.z, half.z));
        let depth = r - (local - nearest).norm();
        if depth > 0.0 {
            out.push(format!(
                "environment.box[{i}] ({:?}) intersects the hand at t = 0 (by {depth:.3e} m): the run starts in contact; move the box or change initial.q",
                b.name
            ));
        }
    }
    out
}

pub(crate) fn box_rotation(rpy: &[f64; 3]) -> Matrix3<f64> {
    rot_from_rpy(Rpy { roll: rpy[0], pitch: rpy[1], yaw: rpy[2] })
}

/// The task's reference for a controller whose reference penetration is
/// `depth` \[m\] (beyond the touching point along −n).
pub fn task_reference(task: &Task, g: &TaskGeometry, depth: f64) -> Result<TaskReference, mechanics::ModelError> {
    let n = g.normal;
    let rot = g.start.rot;
    let approach = task.approach_time.unwrap_or(0.3);
    let force_start = task.force_start.unwrap_or(approach);
    let ramp = task.force_ramp.unwrap_or(0.3);
    let f = -n * task.force;
    let force = ForceProfile { target: Vector6::new(f.x, f.y, f.z, 0.0, 0.0, 0.0), start: force_start, ramp };
    let pressed = Transform::new(rot, g.touch - n * depth);
    match task.kind.as_str() {
        "press" => {
            let path = HandPath::starting_at(&g.start).line_to(&pressed, Timing::Quintic(approach))?;
            Ok(TaskReference::Path { path, force })
        }
        "slide" => {
            let slide_start = force_start + task.press_time.unwrap_or(0.5);
            let dir = Vector3::from(task.direction.expect("validated"));
            let end = Transform::new(rot, pressed.pos + dir * task.length.expect("validated"));
            let timing = Timing::Trapezoid { v_max: task.speed.expect("validated"), a_max: task.accel.unwrap_or(1.0) };
            let path = HandPath::starting_at(&g.start)
                .line_to(&pressed, Timing::Quintic(approach))?
                .hold((slide_start - approach).max(0.0))?
                .line_to(&end, timing)?;
            Ok(TaskReference::Path { path, force })
        }
        _ => {
            let mut gm = GuardedMove::new(
                &g.start,
                -n,
                task.approach_speed.expect("validated"),
                task.approach_accel.unwrap_or(1.0),
                task.max_travel.unwrap_or(0.1),
                task.threshold.unwrap_or(1.0),
            )?;
            gm.press_depth = depth;
            gm.hold_force = task.force;
            gm.force_ramp = ramp;
            Ok(TaskReference::Guarded(gm))
        }
    }
}

// ---------------------------------------------------------------------------
// The run.
// ---------------------------------------------------------------------------

/// An abnormal stop as written to `summary.json`.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct StopRecord {
    /// Time of the stop \[s\].
    pub time: f64,
    /// Cause, as the maintenance function words it.
    pub cause: String,
}

impl StopRecord {
    /// The record of `event`, its joint named from `names` (the actuated
    /// joints' names, in order; [`sim::StopEvent::describe`]).
    pub fn of(event: &sim::StopEvent, names: &[String]) -> StopRecord {
        StopRecord { time: event.time, cause: event.describe(names) }
    }
}

/// A controller parameter as written to `summary.json`.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ParamRecord {
    /// Name.
    pub name: String,
    /// Values.
    pub values: Vec<f64>,
    /// Unit.
    pub unit: String,
}

/// §9 figures of one contact run (`summary.json` → `contact`), the issue-7
/// metrics ([`ContactMetrics`]) plus the steady force error.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ContactFigures {
    /// Task kind.
    pub task: String,
    /// Controller name (`mechanics::control::Controller::name`).
    pub controller: String,
    /// Whether the law can produce a commanded force ([`crate::controllers::Entry::force_capable`]).
    pub force_capable: bool,
    /// Its gains and options.
    pub params: Vec<ParamRecord>,
    /// Final normal-force target F_d \[N\].
    pub force_target: f64,
    /// Reference penetration given to the controller \[m\].
    pub press_depth: f64,
    /// RMS normal-force error from first contact \[N\].
    pub force_rms_error: f64,
    /// max |F_n − F_d| over the final steady window \[N\].
    pub force_steady_error: f64,
    /// Mean F_n over the final steady window \[N\].
    pub force_steady_mean: f64,
    /// Peak overshoot over F_d \[N\].
    pub force_overshoot: f64,
    /// 2 % settling time from first contact \[s\] (null: never settled).
    pub settling_time: Option<f64>,
    /// RMS tangential error \[m\].
    pub tangential_rms: f64,
    /// Max tangential error \[m\].
    pub tangential_max: f64,
    /// Largest normal force within 0.1 s of first contact \[N\].
    pub impact_peak: Option<f64>,
    /// First contact time \[s\].
    pub first_contact: Option<f64>,
    /// Time out of contact after first contact \[s\].
    pub time_out_of_contact: f64,
    /// ∫ τᵀτ dt [N²·m²·s].
    pub effort: f64,
    /// Number of abnormal stops.
    pub abnormal_stops: usize,
    /// The stops (time, cause).
    pub stop_events: Vec<StopRecord>,
    /// True when the run ended before `simulation.duration` (abnormal stop).
    pub ended_early: bool,
    /// §6.3 work of the joint torques over the run \[J\] (`sim::Work`).
    pub torque_work: f64,
    /// §6.3 work of the contact forces on the hand over the run \[J\]
    /// (negative: friction and contact damping dissipate).
    pub contact_work: f64,
    /// §6.3 largest |E − E0 − W_τ − W_c| over ticks \[J\]: the energy the
    /// engine's integration made or lost (E = T + V of the simulated arm).
    pub energy_drift_max: f64,
}

/// Plotted series of a contact run: one entry every [`ContactLog::stride`]
/// control ticks, and the last tick (the full-rate record is `log.csv`).
#[derive(Debug, Clone, Default)]
pub struct ContactLog {
    /// Control ticks between entries (1: every tick; runs longer than
    /// [`crate::guard::RESERVE_MAX`] ticks keep every k-th).
    pub stride: usize,
    /// Time \[s\].
    pub t: Vec<f64>,
    /// Joint angles, n per tick, row-major \[rad\].
    pub q: Vec<f64>,
    /// Joint rates as sensed, n per tick [rad/s].
    pub qd: Vec<f64>,
    /// Applied torques, n per tick [N·m].
    pub tau: Vec<f64>,
    /// Physics hand position (Σ0) \[m\].
    pub hand: Vec<Vector3<f64>>,
    /// Hand reference position (Σ0) \[m\].
    pub hand_ref: Vec<Vector3<f64>>,
    /// Sensed wrench (hand on environment, Σ0).
    pub wrench: Vec<Vector6<f64>>,
    /// Normal force \[N\].
    pub fn_: Vec<f64>,
    /// Normal force reference \[N\].
    pub fn_ref: Vec<f64>,
    /// Tangential error \[m\].
    pub tangential: Vec<f64>,
    /// Drivers cut (after the tick).
    pub stopped: Vec<bool>,
    /// E = T + V of the simulated arm \[J\].
    pub energy: Vec<f64>,
    /// Work of the joint torques since t = 0 \[J\].
    pub torque_work: Vec<f64>,
    /// Work of the contact forces since t = 0 \[J\].
    pub contact_work: Vec<f64>,
}

impl ContactLog {
    /// An empty log of an `n`-joint arm for a run of `ticks` ticks, with its
    /// stride ([`crate::guard::plot_stride`]) and room for every entry, so
    /// the control loop never reallocates.
    pub fn for_ticks(n: usize, ticks: usize) -> ContactLog {
        let stride = crate::guard::plot_stride(ticks);
        let ticks = ticks.div_ceil(stride) + 1;
        ContactLog {
            stride,
            t: Vec::with_capacity(ticks),
            q: Vec::with_capacity(n * ticks),
            qd: Vec::with_capacity(n * ticks),
            tau: Vec::with_capacity(n * ticks),
            hand: Vec::with_capacity(ticks),
            hand_ref: Vec::with_capacity(ticks),
            wrench: Vec::with_capacity(ticks),
            fn_: Vec::with_capacity(ticks),
            fn_ref: Vec::with_capacity(ticks),
            tangential: Vec::with_capacity(ticks),
            stopped: Vec::with_capacity(ticks),
            energy: Vec::with_capacity(ticks),
            torque_work: Vec::with_capacity(ticks),
            contact_work: Vec::with_capacity(ticks),
        }
    }
}

/// Result of [`simulate`].
pub struct ContactRun {
    /// The figures.
    pub figures: ContactFigures,
    /// The plotted series (decimated on long runs).
    pub log: ContactLog,
    /// Simulated time: the end of the last tick, the time of log.csv's last
    /// row (the scene's duration unless an abnormal stop ended it early) \[s\].
    pub duration: f64,
    /// Number of joints.
    pub n: usize,
    /// Physics steps taken.
    pub physics_steps: usize,
    /// Control ticks taken.
    pub ticks: usize,
    /// Model changes for the engine.
    pub adjustments: Vec<String>,
    /// Task geometry.
    pub geometry: TaskGeometry,
    /// Warnings about the scene found while running (e.g. the hand starting
    /// inside an environment box, or never touching the surface).
    pub warnings: Vec<String>,
    /// Gains derived from the model ([`crate::controllers`]).
    pub gain_notes: Vec<String>,
}

/// What a frame needs besides the state: the fixed scene parts.
pub struct FrameContext<'a> {
    spec: &'a ArmSpec,
    shapes: draw::ArmShapes,
    boxes: Vec<(Isometry3<f64>, Vector3<f64>)>,
    camera: Camera,
    toward_viewer: Vector3<f64>,
    radius: f64,
    hand_radius: f64,
    title: String,
    /// Time between frames \[s\].
    frame_period: f64,
    /// Text sizes for the frame height.
    text: draw::TextSizes,
}

impl FrameContext<'_> {
    /// Draw list of the current state: arm (physics body), environment
    /// boxes, hand ball, contact-force arrow (the environment's reaction on
    /// the hand, −f, [`ARROW_M_PER_N`], so it points out of the surface; in
    /// [`FORCE_COLOR`], apart from the red/green/blue frame axes; an overlay,
    /// so the arm's own links never hide it).
    fn draw(&self, world: &ArmWorld, wrench0: &Vector6<f64>, t: f64) -> DrawList {
        let body = world.link_poses();
        let mut list =
            draw::arm_frame_with_legend(
                &self.spec.base,
                &body,
                &[],
                &self.shapes,
                &world.hand_pose(),
                self.radius,
                self.toward_viewer,
                &self.title,
                draw::FrameTime { t, period: self.frame_period },
                "physics (rapier)   purple arrow: contact force on the hand (1 cm/N)",
                self.text,
            );
        // Spatial views look through the boxes (translucent) so a hand behind a wall stays visible.
        let wall = if self.toward_viewer == Vector3::zeros() {
            DrawMaterial { color: Color { r: 0.78, g: 0.74, b: 0.66, a: 0.35 }, style: Style::Ghost }
        } else {
            DrawMaterial { color: Color { r: 0.78, g: 0.74, b: 0.66, a: 1.0 }, style: Style::Solid }
        };
        for (pose, half) in &self.boxes {
            list.cuboid(*pose, *half, wall);
        }
        let hand = world.hand_pose();
        let c = Point3::from(hand.translation.vector);
        list.sphere(c, self.hand_radius, DrawMaterial { color: Color { r: 0.35, g: 0.35, b: 0.4, a: 1.0 }, style: Style::Solid });
        let f = self.spec.base.rotation * Vector3::new(wrench0[0], wrench0[1], wrench0[2]);
        if f.norm() > 0.2 {
            // From the ball's rim, drawn over everything (a tool or a wall in
            // front of the hand never hides it).
            let from = c - f.normalize() * self.hand_radius + self.toward_viewer * 2.0 * self.hand_radius;
            list.arrow(from, from - f * ARROW_M_PER_N, 0.004, DrawMaterial { color: FORCE_COLOR, style: Style::Overlay });
        }
        list
    }
}

/// Runs the contact task of `scene` with controller `kind` (gains: the
/// preset merged with `[controller.<kind>]`). `frame` is called at the ticks `frame_at`
/// selects with the draw list and time, for rendering.
pub fn simulate(
    scene: &Scene,
    kind: &str,
    frame_at: &dyn Fn(usize, usize) -> bool,
    frame: &mut dyn FnMut(&FrameContext, DrawList, f64) -> Result<(), SceneError>,
    progress: &mut dyn FnMut(f64),
    log_csv: Option<&Path>,
) -> Result<ContactRun, SceneError> {
    let name = scene.name.clone();
    let sim_err = |source| SceneError::Sim { scene: name.clone(), source };
    let model_err = |source| SceneError::Model { scene: name.clone(), source };
    let task = scene.task.as_ref().expect("contact scene");
    let hand = scene.hand.as_ref().expect("validated hand");
    let hand_spec = HandSpec {
        shape: HandShape::Ball { radius: hand.radius },
        material: Material { friction: hand.friction, restitution: hand.restitution },
    };
    let build = BuildOptions { hand: Some(hand_spec), ..scene.mechanism.build_options(None) };
    let built = ArmSpec::from_model(&scene.engine_model()?, &build).map_err(sim_err)?;
    let spec = built.spec;
    let (model, adjustments) = realisable_model(&scene.model()?, &build).map_err(sim_err)?;
    let n = model.dof();
    let q0 = scene.initial.q.clone();
    let qd0 = scene.initial.qd.clone().unwrap_or_else(|| vec![0.0; n]);
    let dt = scene.simulation.dt;
    let mut world = ArmWorld::new(&spec, StepOptions { dt, substeps: scene.simulation.substeps }, &q0, &qd0).map_err(sim_err)?;
    let overlaps = crate::runner::start_overlap_warnings(&world, &spec, &model);
    let (mut boxes, mut box_ids) = (Vec::new(), Vec::new());
    for b in &scene.environment.boxes {
        let rot = UnitQuaternion::from_matrix(&box_rotation(&b.rpy));
        let pose = spec.base * Isometry3::from_parts(Translation3::from(Vector3::from(b.position)), rot);
        let half = Vector3::from(b.size) * 0.5;
        box_ids.push(world.add_static_box(&pose, &half, Material { friction: b.friction, restitution: b.restitution }));
        boxes.push((pose, half));
    }
    let steps_per_tick = scene.steps_per_tick();
    let hw_err = |source| SceneError::Sim { scene: name.clone(), source };
    let force_sensor = crate::hardware::force_sensor(scene.force_sensor.as_ref()).map_err(hw_err)?;
    let ranges = crate::hardware::joint_ranges(&model);
    let joints = crate::hardware::ActuatedJoints { ranges: &ranges, no_ranges: crate::scene::NO_JOINT_LIMITS, no_hand_force: None };
    let chain = scene.hardware.chain(&scene.path, scene.safety.as_ref(), &joints)?;
    let adapter = chain.adapter;
    let mut rig =
        Rig::new(world, chain.actuators, chain.sensors, Some(force_sensor), chain.maintenance, steps_per_tick).map_err(sim_err)?;
    let period = rig.tick_period();

    let planar = crate::controllers::is_planar(&model, &q0).map_err(model_err)?;
    let start = model.fkine(&q0).map_err(model_err)?;
    let geometry = TaskGeometry::new(scene, task, start, hand.radius);
    let (BuiltController { controller: mut ctrl, normal_stiffness }, gain_notes) = crate::controllers::build(
        scene,
        kind,
        &model,
        planar,
        Some(ContactRows { normal_row: geometry.axis }),
        adapter.driver_kind(),
    )?;
    let command_kind = ctrl.command_kind();
    let depth = task.press_depth.unwrap_or(match normal_stiffness {
        Some(k) if k > 0.0 => task.force / k,
        _ => DEFAULT_PRESS_DEPTH,
    });
    let reference_gen = task_reference(task, &geometry, depth).map_err(model_err)?;
    ctrl.reset();

    let fctx = frame_context(scene, kind, &spec, &model, &q0, &geometry, boxes, planar).map_err(model_err)?;

    let ticks = (scene.simulation.duration * scene.simulation.control_rate).round() as usize;
    let log_csv = match log_csv {
        Some(path) => Some(LogFile::create(path, &log_columns(n))?),
        None => None,
    };
    let mut lp = ContactLoop {
        scene,
        kind,
        model: &model,
        geometry: &geometry,
        fctx: &fctx,
        frame_at,
        frame,
        progress,
        box_ids: &box_ids,
        hand_radius: hand.radius,
        ctrl,
        command_kind,
        reference_gen,
        reference: Reference::zeros(n),
        kin: Data::new(&model),
        guard: crate::guard::Guard::new(&name, period, dt).with_speed_scale(0.0, "1 rad/s (contact tasks move slowly)"),
        base_inv: spec.base.inverse(),
        ticks,
        period,
        steps_per_tick,
        tick: 0,
        log: ContactLog::for_ticks(n, ticks),
        metrics: ContactMetricsAccumulator::new(task.force, ContactThresholds::default()),
        window: task.steady_window.unwrap_or(0.25),
        tail: VecDeque::new(),
        row: Vec::with_capacity(3 * n + 17),
        log_csv,
        t_last: 0.0,
        physics_steps: 0,
        ticks_taken: 0,
        ended_early: false,
        q_true: vec![0.0; n],
        qd_true: vec![0.0; n],
        energy_data: model.make_data(),
        energy_work: EnergyWork::new(n),
        energy0: None,
        drift_max: 0.0,
        warnings: overlaps,
        start: TickStart::default(),
    };
    crate::loops::run(&mut lp, &mut rig, &adapter, ticks, &sim_err, &mut |_| ControlFlow::Continue(()))?;
    if let Some(out) = lp.log_csv.take() {
        out.finish()?;
    }
    (lp.progress)(1.0);

    let names: Vec<String> = model.joints().iter().map(|j| j.name.clone()).collect();
    let mut figures = figures(task, kind, &*lp.ctrl, depth, &lp.metrics.finish(), &lp.tail, rig.events(), &names, lp.ended_early);
    let mut warnings = lp.warnings;
    if figures.first_contact.is_none() {
        warnings.push(format!(
            "the hand never touched surface {:?} in {:.3} s (hand-to-surface distance at the start {:.4} m): the surface may be out of reach, or the gains too soft",
            task.surface,
            lp.t_last,
            geometry.normal.dot(&(geometry.start.pos - geometry.surface_point)) - hand.radius,
        ));
    }
    (figures.torque_work, figures.contact_work, figures.energy_drift_max) = (rig.work().torque, rig.work().contact, lp.drift_max);
    Ok(ContactRun {
        figures,
        log: lp.log,
        duration: lp.ticks_taken as f64 * period,
        n,
        physics_steps: lp.physics_steps,
        ticks: lp.ticks_taken,
        adjustments: adjustments.iter().map(ToString::to_string).collect(),
        geometry,
        warnings,
        gain_notes,
    })
}

/// What a contact tick records of its start state ([`ContactLoop`]'s
/// `begin`) for its `log.csv` row after the step.
#[derive(Default)]
struct TickStart {
    /// Sensed wrench, Σ0 axes [N, N·m]; true hand position, Σ0 \[m\].
    w0: Vector6<f64>,
    p_true: Vector3<f64>,
    /// E = T + V of the true state \[J\] and the rig's work books so far.
    energy: f64,
    work: sim::Work,
}

/// The contact task's closed loop for [`crate::loops::run`] (module doc):
/// the law on the encoders and the force sensor, the task reference, the
/// frames, the force figures and `log.csv`.
struct ContactLoop<'a> {
    scene: &'a Scene,
    kind: &'a str,
    model: &'a Model,
    geometry: &'a TaskGeometry,
    fctx: &'a FrameContext<'a>,
    frame_at: &'a dyn Fn(usize, usize) -> bool,
    frame: &'a mut dyn FnMut(&FrameContext, DrawList, f64) -> Result<(), SceneError>,
    progress: &'a mut dyn FnMut(f64),
    /// The engine's ids of the scene's `[[environment.box]]`es, in order.
    box_ids: &'a [sim::ObjectId],
    hand_radius: f64,
    ctrl: Box<dyn Controller>,
    command_kind: CommandKind,
    reference_gen: TaskReference,
    reference: Reference,
    kin: Data,
    guard: crate::guard::Guard,
    base_inv: Isometry3<f64>,
    ticks: usize,
    period: f64,
    steps_per_tick: usize,
    tick: usize,
    log: ContactLog,
    metrics: ContactMetricsAccumulator,
    /// The steady-force window \[s\] and its (t, F_n) samples.
    window: f64,
    tail: VecDeque<(f64, f64)>,
    row: Vec<f64>,
    log_csv: Option<LogFile>,
    t_last: f64,
    physics_steps: usize,
    ticks_taken: usize,
    /// Whether an abnormal stop cut the drivers (the run ends after the coast, `loops::coast_over`).
    ended_early: bool,
    q_true: Vec<f64>,
    qd_true: Vec<f64>,
    energy_data: DynamicsData,
    energy_work: EnergyWork,
    energy0: Option<f64>,
    drift_max: f64,
    warnings: Vec<String>,
    start: TickStart,
}

impl ContactLoop<'_> {
    fn model_err(&self, source: mechanics::ModelError) -> SceneError {
        SceneError::Model { scene: self.scene.name.clone(), source }
    }

    /// E = T + V of the arm's true state \[J\].
    fn true_energy(&mut self, world: &ArmWorld) -> Result<f64, SceneError> {
        world.joint_positions(&mut self.q_true);
        world.joint_velocities(&mut self.qd_true);
        total_energy(self.model, &mut self.energy_data, &mut self.energy_work, &self.q_true, &self.qd_true).map_err(|e| self.model_err(e))
    }

    /// The `log.csv` row of the tick started at `t`: sensed joints, `tau`,
    /// the start state and the books.
    fn write_row(&mut self, t: f64, sensed: &SensedState, tau: &[f64], force: [f64; 3], stopped: bool) -> Result<(), SceneError> {
        let Some(out) = self.log_csv.as_mut() else { return Ok(()) };
        let s = &self.start;
        log_row(&mut self.row, t, [&sensed.q, &sensed.qd, tau], &s.p_true, &s.w0, force, stopped, [s.energy, s.work.torque, s.work.contact]);
        out.row(&self.row)
    }
}

impl crate::loops::ClosedLoop for ContactLoop<'_> {
    type Plant = ArmWorld;
    type Sample = ();
    type Error = SceneError;

    fn command_kind(&self) -> CommandKind {
        self.command_kind
    }

    /// The encoders, and the force sensor's wrench turned into Σ0 axes with
    /// the controller-side FK of the sensed q.
    fn sense(&mut self, rig: &Rig, t: f64, sensed: &mut SensedState) -> Result<(), SceneError> {
        crate::hardware::Chain::sense(rig, t, sensed);
        fk_all(self.model, &mut self.kin, &sensed.q).map_err(|e| self.model_err(e))?;
        sensed.set_wrench_from_hand_axes(&self.kin.hand.rot, &rig.readings().wrench);
        Ok(())
    }

    /// Guards, the task reference, frames, the start state's books; the end
    /// state (or the end of the coast after a stop) closes `log.csv`.
    fn begin(&mut self, tick: usize, t: f64, sensed: &SensedState, rig: &Rig) -> Result<ControlFlow<()>, SceneError> {
        self.tick = tick;
        let w0 = sensed.wrench.expect("set by sense");
        self.guard.finite(tick, "joint angles q", &sensed.q)?;
        self.guard.speeds(tick, &sensed.qd)?;
        self.guard.finite(tick, "sensed wrench", w0.as_slice())?;
        self.reference_gen.update(t, Some(&w0), &mut self.reference);
        if (self.frame_at)(tick, self.ticks) {
            let list = self.fctx.draw(&rig.world, &w0, t);
            (self.frame)(self.fctx, list, t)?;
        }
        self.start.w0 = w0;
        self.start.p_true = (self.base_inv * rig.world.hand_pose()).translation.vector;
        if tick == self.ticks || crate::loops::coast_over(rig, t) {
            // The end state at t = T closes log.csv (its torque columns hold
            // the last command, as the drivers do); the figures cover the ticks.
            if self.log_csv.is_some() {
                (self.start.energy, self.start.work) = (self.true_energy(&rig.world)?, rig.work());
                let g = self.geometry;
                let force = [g.normal_force(&w0), g.normal_force(&self.reference.force), g.tangential_error(&self.reference.hand.position, &self.start.p_true)];
                self.write_row(t, sensed, rig.world.applied_torques(), force, !rig.readings().drives_on)?;
            }
            return Ok(ControlFlow::Break(()));
        }
        if tick == 0 {
            self.warnings.extend(start_overlaps(self.scene, &self.start.p_true, self.hand_radius));
            for (link, id, depth) in rig.world.link_overlaps(LINK_OVERLAP_TOLERANCE) {
                let i = self.box_ids.iter().position(|b| *b == id).expect("every fixed object is a scene box");
                self.warnings.push(format!(
                    "environment.box[{i}] ({:?}) intersects arm link {} at t = 0 (by {depth:.3e} m): the run starts with the arm inside it; move the box or change initial.q",
                    self.scene.environment.boxes[i].name,
                    link + 1
                ));
            }
        }
        let energy = self.true_energy(&rig.world)?;
        let work = rig.work();
        let e0 = *self.energy0.get_or_insert(energy);
        self.drift_max = self.drift_max.max((energy - e0 - work.torque - work.contact).abs());
        self.guard.energy(tick, energy, e0, work.torque + work.contact)?;
        (self.start.energy, self.start.work) = (energy, work);
        Ok(ControlFlow::Continue(()))
    }

    fn control(&mut self, t: f64, sensed: &SensedState, _: &mut ArmWorld, u: &mut [f64]) -> Result<(), SceneError> {
        let (scene, kind) = (self.scene, self.kind);
        self.ctrl
            .update(self.period, sensed, &self.reference, u)
            .map_err(|e| scene.error(&format!("controller.{kind}"), format!("t = {t:.4} s"), e.to_string()))?;
        self.guard.finite(self.tick, "controller output u", u)
    }

    /// The tick's force figures, series and `log.csv` row: the state at `t`
    /// and the torque applied over [t, t + period).
    fn record(&mut self, t: f64, sensed: &SensedState, _: &[f64], rig: &Rig, fired: Option<&sim::StopEvent>) -> Result<(), SceneError> {
        let tick = self.tick;
        let tau = rig.world.applied_torques();
        self.guard.finite(tick, "applied torques τ", tau)?;
        self.physics_steps += self.steps_per_tick;
        self.ticks_taken += 1;
        if fired.is_some() {
            // Drivers cut: a short coast (τ = 0) is logged, then the run ends (`loops::coast_over`).
            self.ended_early = true;
        }
        let (g, s) = (self.geometry, &self.start);
        let (f_n, f_ref) = (g.normal_force(&s.w0), g.normal_force(&self.reference.force));
        let tangential = g.tangential_error(&self.reference.hand.position, &s.p_true);
        let stopped = !rig.readings().drives_on;
        self.metrics.push(t, f_n, f_ref, tangential, tau, stopped);
        self.tail.push_back((t, f_n));
        while self.tail.front().is_some_and(|&(tk, _)| tk < t - self.window) {
            self.tail.pop_front();
        }
        self.t_last = t;
        self.write_row(t, sensed, tau, [f_n, f_ref, tangential], stopped)?;
        let last_logged = tick + 1 == self.ticks || crate::loops::coast_over(rig, t + self.period);
        let (l, s) = (&mut self.log, &self.start);
        if tick.is_multiple_of(l.stride) || last_logged {
            l.t.push(t);
            l.q.extend_from_slice(&sensed.q);
            l.qd.extend_from_slice(&sensed.qd);
            l.tau.extend_from_slice(tau);
            l.hand.push(s.p_true);
            l.hand_ref.push(self.reference.hand.position);
            l.wrench.push(s.w0);
            l.fn_.push(f_n);
            l.fn_ref.push(f_ref);
            l.tangential.push(tangential);
            l.stopped.push(stopped);
            l.energy.push(s.energy);
            l.torque_work.push(s.work.torque);
            l.contact_work.push(s.work.contact);
        }
        if tick.is_multiple_of(100) {
            (self.progress)(tick as f64 / self.ticks.max(1) as f64);
        }
        Ok(())
    }
}

/// The run's [`ContactFigures`] from its accumulated metrics `m` and the
/// normal-force samples (t, F_n) of the last `steady_window` seconds `tail`.
#[allow(clippy::too_many_arguments)]
fn figures(
    task: &Task,
    kind: &str,
    ctrl: &dyn Controller,
    depth: f64,
    m: &ContactMetrics,
    tail: &VecDeque<(f64, f64)>,
    events: &[sim::StopEvent],
    joint_names: &[String],
    ended_early: bool,
) -> ContactFigures {
    let steady_err = tail.iter().fold(0.0f64, |a, (_, f)| a.max((f - task.force).abs()));
    let steady_mean = if tail.is_empty() { 0.0 } else { tail.iter().map(|(_, f)| f).sum::<f64>() / tail.len() as f64 };
    ContactFigures {
        task: task.kind.clone(),
        controller: ctrl.name().into(),
        force_capable: crate::controllers::find(kind).is_some_and(|e| e.force_capable),
        params: ctrl.params().into_iter().map(|p| ParamRecord { name: p.name.into(), values: p.values, unit: p.unit.into() }).collect(),
        force_target: task.force,
        press_depth: depth,
        force_rms_error: m.force_rms_error,
        force_steady_error: steady_err,
        force_steady_mean: steady_mean,
        force_overshoot: m.force_overshoot,
        settling_time: m.settling_time,
        tangential_rms: m.tangential_rms,
        tangential_max: m.tangential_max,
        impact_peak: m.impact_peak,
        first_contact: m.first_contact,
        time_out_of_contact: m.time_out_of_contact,
        effort: m.effort,
        abnormal_stops: m.abnormal_stops,
        stop_events: events.iter().map(|e| StopRecord::of(e, joint_names)).collect(),
        ended_early,
        torque_work: 0.0,
        contact_work: 0.0,
        energy_drift_max: 0.0,
    }
}

/// Camera and fixed draw parts: planar arms an orthographic x–y view framing
/// the reach and the touch point; spatial arms an isometric perspective view
/// of the arm at q0 and the task's working area.
#[allow(clippy::too_many_arguments)]
fn frame_context<'a>(
    scene: &Scene,
    kind: &str,
    spec: &'a ArmSpec,
    model: &Model,
    q0: &[f64],
    g: &TaskGeometry,
    boxes: Vec<(Isometry3<f64>, Vector3<f64>)>,
    planar: bool,
) -> Result<FrameContext<'a>, mechanics::ModelError> {
    let shapes = draw::ArmShapes::of(spec, model);
    let mut d = Data::new(model);
    fk_all(model, &mut d, q0)?;
    let hand_radius = scene.hand.as_ref().map_or(0.02, |h| h.radius);
    let links: Vec<Point3<f64>> = d.frames.iter().map(|f| spec.base * Point3::from(f.pos)).collect();
    // The hand where it starts, touches and (sliding) ends; the force arrow
    // out of the surface at the task force (1 cm/N, from the ball's rim).
    let mut hands = vec![spec.base * Point3::from(g.start.pos), spec.base * Point3::from(g.touch)];
    let mut force = 0.0;
    if let Some(task) = &scene.task {
        if let (Some(dir), Some(len)) = (task.direction, task.length) {
            hands.push(spec.base * Point3::from(g.touch + Vector3::from(dir) * len));
        }
        force = task.force.abs();
    }
    let o = spec.base * Point3::origin();
    // What the frames draw: the links' drawings at q0, the hand balls, the force arrow's tip.
    let r = scene.mechanism.link_radius;
    let n = spec.base.rotation * g.normal;
    let arrow_tip = spec.base * Point3::from(g.touch) + n * (hand_radius + ARROW_M_PER_N * force);
    let mut drawn: Vec<Point3<f64>> = links.clone();
    for (shape, f) in shapes.links.iter().zip(&d.frames[1..]) {
        drawn.extend(shape.corners(&(spec.base * f.to_isometry()), r));
    }
    drawn.extend(shapes.base_corners(&spec.base));
    for h in &hands {
        let rr = Vector3::repeat(hand_radius);
        drawn.extend([h - rr, h + rr]);
    }
    drawn.push(arrow_tip);
    drawn.extend(draw::frame_decor_points(&spec.base, &hands, r));
    let (w, h) = (scene.output.width, scene.output.height);
    let (mut camera, mut toward) = if planar {
        let mut extra: Vec<(Point3<f64>, f64)> = hands.iter().map(|h| (*h, hand_radius)).collect();
        extra.push((arrow_tip, 0.0));
        (draw::planar_camera(&links, &hands, &extra, &o, r, w, h), Vector3::z())
    } else {
        (draw::spatial_camera(&drawn, w, h), Vector3::zeros())
    };
    if let Some(view) = &scene.camera {
        // The spec was validated with the scene, so the fit cannot refuse it.
        let extent = if view.fits_reach() { draw::reach_extent(&spec.base, &shapes.links, r, planar) } else { draw::Extent::of_points(&drawn) };
        if let Ok(c) = draw::fit_camera(view, &extent, planar, w, h) {
            camera = c;
            toward = if view.is_planar_top(planar) { Vector3::z() } else { Vector3::zeros() };
        }
    }
    // "… — force control", "… — IK joint PD control".
    let law = draw::humanise(kind);
    let law = if law.split(' ').next().is_some_and(|w| w.chars().all(|c| c.is_ascii_uppercase())) { law } else { law[..1].to_lowercase() + &law[1..] };
    let title = format!("{} — {law} control", draw::title_of(&scene.name, &scene.title));
    let frame_period = 1.0 / scene.output.frame_rate;
    let text = draw::TextSizes::for_height(scene.output.height);
    Ok(FrameContext { spec, shapes, boxes, camera, toward_viewer: toward, radius: scene.mechanism.link_radius, hand_radius, title, frame_period, text })
}

impl FrameContext<'_> {
    /// The camera of the frames.
    pub fn camera(&self) -> &Camera {
        &self.camera
    }
}

/// Runs a contact scene with its `controller.kind` and writes
/// `<out>/<name>/{log.csv, summary.json, plots/, frames/}` (called by
/// [`crate::run_scene`] when the scene has a `[task]`).
pub fn run_contact_scene(
    scene: &Scene,
    opts: &RunOptions,
    frames: &mut FrameRenderer,
    progress: &mut dyn FnMut(f64),
) -> Result<SceneSummary, SceneError> {
    let name = scene.name.clone();
    let render_err = |source| SceneError::Render { scene: name.clone(), source };
    std::fs::create_dir_all(&opts.out).map_err(io_err(&opts.out))?;
    let want_frames = opts.frames && scene.output.frame_rate > 0.0;
    let staging = Staging::new(&opts.out, &name, want_frames)?.animated(&scene.output);
    let frame_every = if want_frames {
        ((scene.simulation.control_rate / scene.output.frame_rate).round() as usize).max(1)
    } else {
        usize::MAX
    };
    let mut written = 0usize;
    let frames_dir = staging.dir.join("frames");
    let (w, h) = (scene.output.width, scene.output.height);
    let log_path = staging.dir.join("log.csv");
    let run = simulate(
        scene,
        &scene.controller.kind,
        &|tick, _| want_frames && tick % frame_every == 0,
        &mut |ctx, list, _t| {
            let renderer = frames.get(w, h).map_err(render_err)?;
            let img = renderer.render(&list, ctx.camera()).map_err(render_err)?;
            renders::save_png_atomic(&img, &frames_dir.join(format!("{written:06}.png"))).map_err(render_err)?;
            written += 1;
            Ok(())
        },
        progress,
        Some(&log_path),
    )?;
    write_plots(&run.figures.controller, &run.log, &staging.dir.join("plots"), &name, &draw::title_of(&scene.name, &scene.title))?;
    let checks = checks(scene, &run.figures);
    let mut summary = SceneSummary {
        scene: name.clone(),
        duration: run.duration,
        physics_steps: run.physics_steps,
        control_ticks: run.ticks,
        frames: written,
        metrics: Default::default(),
        contact: Some(run.figures.clone()),
        adjustments: run.adjustments.clone(),
        model_notes: [scene.model_import()?.1, run.gain_notes.clone()].concat(),
        warnings: run.warnings.clone(),
        passed: checks.iter().all(|c| c.pass),
        checks,
        out_dir: PathBuf::new(),
    };
    summary.out_dir = staging.finish(&draw::title_of(&scene.name, &scene.title), &summary)?;
    Ok(summary)
}

/// The scene's contact `[checks]` against the run's figures (value ≤ threshold passes).
pub fn checks(scene: &Scene, f: &ContactFigures) -> Vec<CheckResult> {
    let c = &scene.checks;
    [
        ("max_force_error_rms", c.max_force_error_rms, f.force_rms_error),
        ("max_force_steady_error", c.max_force_steady_error, f.force_steady_error),
        ("max_force_overshoot", c.max_force_overshoot, f.force_overshoot),
        ("max_tangential_error", c.max_tangential_error, f.tangential_max),
        ("max_tangential_rms", c.max_tangential_rms, f.tangential_rms),
        ("max_impact_peak", c.max_impact_peak, f.impact_peak.unwrap_or(0.0)),
        ("max_time_out_of_contact", c.max_time_out_of_contact, f.time_out_of_contact),
    ]
    .into_iter()
    .filter_map(|(name, threshold, value)| CheckResult::if_set(name, value, threshold, true))
    .chain(crate::hardware::stop_check("max_abnormal_stops", scene.safety.is_some(), f.abnormal_stops, c.max_abnormal_stops))
    // Every contact task must touch its surface: never a silent pass.
    .chain(std::iter::once(
        CheckResult::new("max_time_to_contact", f.first_contact.unwrap_or(f64::INFINITY), scene.simulation.duration, true)
            .with_unit("s"),
    ))
    .collect()
}

/// The columns of a contact `log.csv` of an `n`-joint arm ([`LOG_COLUMNS`]).
pub fn log_columns(n: usize) -> Vec<String> {
    std::iter::once("t".to_string())
        .chain(["q", "qd", "tau"].into_iter().flat_map(|p| indexed(p, n)))
        .chain(
            ["hand_x", "hand_y", "hand_z", "f_x", "f_y", "f_z", "m_x", "m_y", "m_z", "f_n", "f_n_ref", "tangential_error", "drives_on", "energy", "torque_work", "contact_work"]
                .map(String::from),
        )
        .collect()
}

/// One `log.csv` record into `row` ([`log_columns`]): time, joint vectors
/// (q, q̇, τ), hand position, sensed wrench, (F_n, F_d, tangential error),
/// drivers on (1) or cut (0), (E, W_τ, W_c).
#[allow(clippy::too_many_arguments)]
fn log_row(
    row: &mut Vec<f64>,
    t: f64,
    joints: [&[f64]; 3],
    p: &Vector3<f64>,
    w: &Vector6<f64>,
    force: [f64; 3],
    stopped: bool,
    energy: [f64; 3],
) {
    row.clear();
    row.push(t);
    for v in joints {
        row.extend_from_slice(v);
    }
    row.extend_from_slice(p.as_slice());
    row.extend_from_slice(w.as_slice());
    row.extend_from_slice(&force);
    row.push(if stopped { 0.0 } else { 1.0 });
    row.extend_from_slice(&energy);
}

/// `plots/`: `force_vs_time` (F_n and its reference F_d, dashed) and
/// `tracking_error` (tangential error), PNG and SVG, the run named by its
/// controller made readable. Titles start with `title` (`scene` names the
/// scene in errors). `mechlab compare` overlays several runs from their
/// logs ([`crate::compare::overlays`]).
pub fn write_plots(controller: &str, l: &ContactLog, dir: &Path, scene: &str, title: &str) -> Result<(), SceneError> {
    use renders::plot::{LinePlot, Series as PlotSeries};
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let law = draw::humanise(controller);
    let force = LinePlot::new(format!("{title} — normal force"), ("time", "s"), ("F_n", "N"))
        .series(PlotSeries::new("F_d (reference)", l.t.clone(), l.fn_ref.clone()).color(Color::DARK_GREY).dashed())
        .series(PlotSeries::new(format!("F_n — {law} control"), l.t.clone(), l.fn_.clone()).color(RUN_COLORS[0]));
    let track = LinePlot::new(format!("{title} — tangential tracking error"), ("time", "s"), ("‖(I − nnᵀ)(p_d − p)‖", "m"))
        .series(PlotSeries::new(law, l.t.clone(), l.tangential.clone()).color(RUN_COLORS[0]));
    for (file, plot) in [("force_vs_time", &force), ("tracking_error", &track)] {
        for ext in ["png", "svg"] {
            let path = dir.join(format!("{file}.{ext}"));
            plot.save(&path).map_err(|source| SceneError::Plot { scene: scene.into(), plot: format!("{file}.{ext}"), source })?;
        }
    }
    Ok(())
}
