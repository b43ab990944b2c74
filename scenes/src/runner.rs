//! Runs one scene: the closed loop sense → control → actuate → step → log,
//! with the model-vs-physics figures of SPEC, frames and checks.
//!
//! The run is a [`crate::loops::ClosedLoop`] (`JointSpaceLoop`) driven by
//! the one loop [`crate::loops::run`]. Per control tick: read q, q̇ from the
//! engine's joints (guards, figures, a frame when due); sample the
//! reference; the registry law on the encoder readings; its command through
//! the hardware chain for `steps_per_tick` physics steps, taking the
//! one-step and engine-exact residuals of each; step the analytic replays;
//! log one CSV row.
//!
//! The replay (SPEC "Model vs physics" (2)) is the analytic model run through
//! the same closed loop — same controller, same reference, same initial state,
//! at the same dt — twice: integrated by the engine's own scheme
//! (`qmodel` columns: semi-implicit Euler, or the explicit midpoint rule
//! with `[simulation] integrator = "midpoint"`) and by RK4 (`qrk4` columns). (Feeding the physics
//! run's torques to the model open-loop would measure the open-loop
//! instability of an arm under gravity, not model fidelity.)
//!
//! Energy bookkeeping (§6.3): each tick logs E = T + V of the simulated state,
//! the work W = Σ τ·Δq the joint torques did, and the drift E − E0 − W, which
//! is the engine's integration error (no contacts in a joint-space scene).

use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

use mechanics::chain::{Data, Model};
use mechanics::ModelError;
use mechanics::control::{CommandKind, Controller, Reference, SensedState};
use mechanics::dynamics::Dynamics;
use mechanics::energy::PotentialEnergy;
use mechanics::integrate::{Integrator, IntegratorWork};
use mechanics::kinematics::{fk_all, jacobian_dot};
use mechanics::trajectory::{HandReference, JointReference, QuinticPath};
use nalgebra::{Isometry3, Point3, Vector3, Vector6};
use renders::{Camera, Renderer, RendererOptions};
use serde::Serialize;
use sim::builder::{realisable_model, BuildOptions};
use mechanics::dynamics::data::DynamicsData;
use sim::{Actuator, ActuatorBank, ArmSpec, ArmWorld, EnergyLedger, EngineStepResidual, OneStepResidual, PhysicsStep, Rig, StepOptions};

use crate::draw;
use crate::error::SceneError;
use crate::guard::Guard;
use crate::hardware::CommandAdapter;
use crate::output::{indexed, io_err, LogFile, Staging};
use crate::scene::Scene;

/// How to run a scene.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Root output folder; the scene writes `<out>/<scene name>/`.
    pub out: PathBuf,
    /// Render PNG frames (needs a wgpu adapter).
    pub frames: bool,
}

/// One check of the summary: the figure, its threshold and the verdict.
#[derive(Debug, Clone, Serialize)]
pub struct CheckResult {
    /// Check name as in the scene's `[checks]` table.
    pub name: String,
    /// Measured figure.
    pub value: f64,
    /// Threshold (the check passes when value ≤ threshold for an upper
    /// bound, `max_*`, and value ≥ threshold for a lower bound, `min_*`).
    pub threshold: f64,
    /// Unit of `value` and `threshold` (SI symbol, `1` for a ratio, `count`
    /// for a count), from [`crate::units::of`].
    pub unit: &'static str,
    /// Verdict.
    pub pass: bool,
}

impl CheckResult {
    /// The check `name` of `value` against `threshold`: an upper bound
    /// (pass when value ≤ threshold) when `upper`, else a lower bound. A
    /// figure or threshold that is NaN or ±∞ fails (a diverged run must not
    /// read `ok`).
    pub fn new(name: impl Into<String>, value: f64, threshold: f64, upper: bool) -> CheckResult {
        let pass = value.is_finite() && threshold.is_finite() && if upper { value <= threshold } else { value >= threshold };
        let name = name.into();
        CheckResult { unit: crate::units::of(&name), name, value, threshold, pass }
    }

    /// The same check with `unit` in place of the table's, for a name whose
    /// unit depends on the scene kind (a chapter-7 `max_tracking_error` is in m).
    pub fn with_unit(mut self, unit: &'static str) -> CheckResult {
        self.unit = unit;
        self
    }

    /// [`CheckResult::new`] when the scene sets the threshold, `None` otherwise.
    pub fn if_set(name: &str, value: f64, threshold: Option<f64>, upper: bool) -> Option<CheckResult> {
        threshold.map(|threshold| CheckResult::new(name, value, threshold, upper))
    }
}

/// Figures of one run (`summary.json` → `metrics`).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Metrics {
    /// RMS of the relative one-step residual over all physics steps.
    pub residual_rms: f64,
    /// Largest relative one-step residual.
    pub residual_max: f64,
    /// Largest engine-exact residual (`sim::EngineStepResidual`: against a
    /// model of the engine's step; round-off when `integrator` is `"euler"`
    /// or `"midpoint"`).
    pub engine_residual_max: f64,
    /// RMS over ticks of max over joints |q_ref − q| \[rad\].
    pub tracking_error_rms: f64,
    /// Max over ticks of max over joints |q_ref − q| \[rad\].
    pub tracking_error_max: f64,
    /// RMS over ticks of max over joints |q_sim − q_model| of the closed-loop replay \[rad\].
    pub replay_error_rms: f64,
    /// Max over ticks of max over joints |q_sim − q_model| \[rad\].
    pub replay_error_max: f64,
    /// Max over ticks of the hand-position distance sim vs replay \[m\].
    pub replay_hand_error_max: f64,
    /// Max over ticks of max over joints |q_sim − q_model| of the same
    /// closed-loop replay integrated by RK4 \[rad\].
    pub replay_rk4_error_max: f64,
    /// Max over ticks of the hand-position distance sim vs RK4 replay \[m\].
    pub replay_rk4_hand_error_max: f64,
    /// §6.3 largest |E − E0 − W| over ticks \[J\]: total energy of the
    /// simulated arm against the work its joint torques did.
    pub energy_drift_max: f64,
    /// Largest kinetic energy over ticks \[J\] (the scale of `energy_drift_max`).
    pub kinetic_energy_max: f64,
}

impl Metrics {
    /// True for the all-zero value a contact run carries (not serialised).
    pub fn is_unset(&self) -> bool {
        *self == Metrics::default()
    }
}

/// `summary.json` of one scene.
#[derive(Debug, Clone, Serialize)]
pub struct SceneSummary {
    /// Scene name.
    pub scene: String,
    /// Simulated time \[s\].
    pub duration: f64,
    /// Physics steps taken.
    pub physics_steps: usize,
    /// Control ticks taken.
    pub control_ticks: usize,
    /// PNG frames written.
    pub frames: usize,
    /// The figures of a joint-space run (all zero and not serialised for
    /// contact tasks, whose figures are in `contact`).
    #[serde(skip_serializing_if = "Metrics::is_unset")]
    pub metrics: Metrics,
    /// The §9 figures of a contact task (absent for joint-space runs).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub contact: Option<crate::contact::ContactFigures>,
    /// Changes made to the model so the engine can represent it (applied to
    /// the analytic side too), e.g. Puma 560 link 1's zero mass.
    pub adjustments: Vec<String>,
    /// Notes on the model's import (URDF: skipped meshes, joints without
    /// limits, locked off-chain joints); absent when there are none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub model_notes: Vec<String>,
    /// Warnings about the scene (e.g. an environment box intersecting the
    /// hand at t = 0); absent when there are none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
    /// Every check of the scene.
    pub checks: Vec<CheckResult>,
    /// True when every check passed.
    pub passed: bool,
    /// Where the outputs are (not serialised: the summary is deterministic).
    #[serde(skip)]
    pub out_dir: PathBuf,
}

/// One GPU device for the whole process, opened on first use and shared by
/// every [`FrameRenderer`] made with [`FrameRenderer::sharing`] (clones share it).
#[derive(Clone, Default)]
pub struct SharedGpu(std::sync::Arc<std::sync::Mutex<Option<renders::Gpu>>>);

impl SharedGpu {
    /// The device, opened now if no renderer has needed it yet.
    pub fn get(&self) -> Result<renders::Gpu, renders::RenderError> {
        let mut slot = self.0.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        if slot.is_none() {
            *slot = Some(renders::Gpu::new()?);
        }
        Ok(slot.clone().expect("just opened"))
    }
}

/// A renderer reused across scenes, re-created only when the image size
/// changes; its device comes from a [`SharedGpu`] (one per process when the
/// batch's workers share one, each worker with its own targets).
#[derive(Default)]
pub struct FrameRenderer {
    gpu: SharedGpu,
    renderer: Option<(Renderer, (u32, u32))>,
}

impl FrameRenderer {
    /// A renderer on the device `gpu` (for a worker of a parallel batch).
    pub fn sharing(gpu: &SharedGpu) -> FrameRenderer {
        FrameRenderer { gpu: gpu.clone(), renderer: None }
    }

    /// The renderer for a `width`×`height` image.
    pub fn get(&mut self, width: u32, height: u32) -> Result<&mut Renderer, renders::RenderError> {
        let fits = self.renderer.as_ref().is_some_and(|(_, size)| *size == (width, height));
        if !fits {
            let opts = RendererOptions { width, height, msaa: 4, background: renders::Color::WHITE };
            self.renderer = Some((Renderer::with_gpu(&self.gpu.get()?, opts)?, (width, height)));
        }
        Ok(&mut self.renderer.as_mut().expect("just created").0)
    }
}

/// Runs `scene`, writes `<out>/<name>/{log.csv, summary.json, frames/}` and
/// returns the summary. `progress` is called with the fraction done (0..=1).
/// A scene with a `[task]` is a §9 contact task, run by
/// [`crate::contact::run_contact_scene`]; the others are joint-space runs.
///
/// A run that stops with an error or a panic keeps what it wrote in
/// `<out>/<scene>.failed/` (see [`crate::output`]).
pub fn run_scene(scene: &Scene, opts: &RunOptions, frames: &mut FrameRenderer, progress: &mut dyn FnMut(f64)) -> Result<SceneSummary, SceneError> {
    crate::output::start_run(&scene.path);
    crate::output::keep_failure(run_scene_staged(scene, opts, frames, progress))
}

/// The body of [`run_scene`].
fn run_scene_staged(
    scene: &Scene,
    opts: &RunOptions,
    frames: &mut FrameRenderer,
    progress: &mut dyn FnMut(f64),
) -> Result<SceneSummary, SceneError> {
    if scene.task.is_some() {
        return crate::contact::run_contact_scene(scene, opts, frames, progress);
    }
    let name = scene.name.clone();
    let sim_err = |source| SceneError::Sim { scene: name.clone(), source };

    let model_err = |source| SceneError::Model { scene: name.clone(), source };
    let radius = scene.mechanism.link_radius;
    let build = BuildOptions { link_radius: radius, ..scene.mechanism.build_options(None) };
    // Engine side: the (possibly mismatched) simulated arm, made realisable.
    let built = ArmSpec::from_model(&scene.engine_model()?, &build).map_err(sim_err)?;
    let spec = built.spec;
    // Analytic side: the scene's model with the same realisability changes.
    let (scene_model, model_notes) = scene.model_import()?;
    let (model, adjustments) = realisable_model(&scene_model, &build).map_err(sim_err)?;
    let n = model.dof();
    let q0 = scene.initial.q.clone();
    let qd0 = scene.initial.qd.clone().unwrap_or_else(|| vec![0.0; n]);
    let dt = scene.simulation.dt;
    let mut world =
        ArmWorld::new(&spec, StepOptions { dt, substeps: scene.simulation.substeps }, &q0, &qd0).map_err(sim_err)?;
    world.set_integrator(scene.simulation.integrator.into());
    let overlaps = start_overlap_warnings(&world, &spec, &model);
    let (waypoints, segment_time) = scene.joint_path()?;
    let path = QuinticPath::new(waypoints, segment_time).map_err(model_err)?;
    // The hardware chain (ideal parts where the scene gives none) and the law from the registry.
    let steps_per_tick = scene.steps_per_tick();
    let ranges = crate::hardware::joint_ranges(&model);
    let joints = crate::hardware::ActuatedJoints { ranges: &ranges, no_ranges: crate::scene::NO_JOINT_LIMITS, no_hand_force: None };
    let chain = scene.hardware.chain(&scene.path, scene.safety.as_ref(), &joints)?;
    let adapter = chain.adapter.clone();
    // The replays drive the model through the same driver inner loops, without D/A or encoders.
    let replay_drivers = ActuatorBank::new(chain.actuators.actuators.iter().map(|a| Actuator { dac: None, driver: a.driver }).collect());
    let mut rig = Rig::new(world, chain.actuators, chain.sensors, None, chain.maintenance, steps_per_tick).map_err(sim_err)?;
    let planar = crate::controllers::is_planar(&model, &q0).map_err(model_err)?;
    let build = || crate::controllers::build(scene, &scene.controller.kind, &model, planar, None, adapter.driver_kind());
    let (built, gain_notes) = build()?;
    let controller = built.controller;
    let command_kind = controller.command_kind();

    fs_create(&opts.out)?;
    let want_frames = opts.frames && scene.output.frame_rate > 0.0;
    let staging = Staging::new(&opts.out, &name, want_frames)?.animated(&scene.output);
    let log_path = staging.dir.join("log.csv");
    let columns: Vec<String> = std::iter::once("t".to_string())
        .chain(["q", "qd", "tau", "q_ref", "q_model", "q_rk4"].into_iter().flat_map(|p| indexed(p, n)))
        .chain(["residual", "residual_abs", "energy", "work", "energy_drift", "engine_residual"].map(String::from))
        .collect();
    let log = LogFile::create(&log_path, &columns)?;

    let shapes = draw::ArmShapes::of(&spec, &model);
    let mut view = FrameView::new(&spec, &shapes, &model, &path, scene.mechanism.link_radius, scene.output.width, scene.output.height).map_err(model_err)?;
    if let Some(c) = &scene.camera {
        if c.fits_reach() {
            view.extent = draw::reach_extent(&spec.base, &shapes.links, scene.mechanism.link_radius, view.planar);
        }
        view.camera = draw::fit_camera(c, &view.extent, view.planar, scene.output.width, scene.output.height)
            .map_err(|(field, value, rule)| scene.error(&field, value, rule))?;
        view.toward_viewer = if c.is_planar_top(view.planar) { Vector3::z() } else { Vector3::zeros() };
    }
    let ticks = (scene.simulation.duration * scene.simulation.control_rate).round() as usize;
    let frame_every = want_frames.then(|| ((scene.simulation.control_rate / scene.output.frame_rate).round() as usize).max(1));

    let replay_at = |scheme: Integrator| -> Result<Replay, SceneError> {
        let mut sensed = SensedState::new(n);
        sensed.wrench = Some(Vector6::zeros());
        Ok(Replay { controller: build()?.0.controller, drivers: replay_drivers.clone(), scheme, q: q0.clone(), qd: qd0.clone(), u: vec![0.0; n], tau: vec![0.0; n], sensed })
    };
    // The engine's own scheme, then RK4.
    let replays = [replay_at(scene.simulation.integrator.model_scheme())?, replay_at(Integrator::Rk4)?];
    let energy = EnergyLedger::new(&model, &q0, &qd0).map_err(sim_err)?;
    let ghost_gain = scene.output.ghost_gain.unwrap_or(1.0);
    let ghost_legend = if ghost_gain == 1.0 {
        draw::ARM_LEGEND.to_string()
    } else {
        format!("solid: physics (rapier)   ghost: analytic model, its difference magnified ×{ghost_gain}")
    };
    // Plotted series keep every `stride`-th tick (log.csv has them all).
    let stride = crate::guard::plot_stride(ticks);
    let period = rig.tick_period();
    let guard = Guard::new(&name, period, dt)
        .with_natural_period(scene.natural_period())
        .with_speed_scale(scene.reference_peak_speed(), "the reference's peak joint speed [rad/s]");
    let mut lp = JointSpaceLoop {
        scene,
        model: &model,
        path: &path,
        guard,
        frame_out: FrameOut {
            frames,
            view: &view,
            shapes: &shapes,
            spec: &spec,
            dir: staging.dir.join("frames"),
            every: frame_every,
            written: 0,
            ghost_gain,
            legend: ghost_legend,
            q_ghost: vec![0.0; n],
        },
        progress,
        log,
        row: Vec::with_capacity(1 + 6 * n + 6),
        series: Series::with_capacity(n, ticks.div_ceil(stride) + 1),
        stride,
        teach: scene.output.teach.map(|dt_teach| crate::teach::Recorder::new(dt_teach, period, ticks)),
        ticks,
        period,
        dt,
        steps_per_tick,
        // Joint-space laws never read the hand reference: skip its FK + J̇q̇.
        task_space: crate::controllers::find(&scene.controller.kind).is_none_or(|e| e.task_space),
        adapter: &adapter,
        command_kind,
        controller,
        replays,
        tick: 0,
        ticks_taken: 0,
        data: model.make_data(),
        kin: Data::new(&model),
        ref_kin: Data::new(&model),
        replay_work: IntegratorWork::new(n),
        residual: OneStepResidual::new(&model),
        engine_residual: EngineStepResidual::new(&model, scene.simulation.integrator.into()),
        energy_work: mechanics::energy::EnergyWork::new(n),
        energy_now: energy.initial_energy(),
        energy,
        reference: Reference::zeros(n),
        q: vec![0.0; n],
        qd: vec![0.0; n],
        q_next: vec![0.0; n],
        qd_next: vec![0.0; n],
        command_scratch: vec![0.0; n],
        tick_residual: (0.0, 0.0),
        tick_engine: 0.0,
        books: Books::default(),
    };
    crate::loops::run(&mut lp, &mut rig, &adapter, ticks, &sim_err, &mut |_| ControlFlow::Continue(()))?;
    lp.log.finish()?;
    (lp.progress)(1.0);

    write_plots(&lp.series, &staging.dir.join("plots"), &name, &draw::title_of(&scene.name, &scene.title))?;
    if let Some(rec) = &lp.teach {
        rec.write(&staging.dir, &name)?;
    }

    let b = &lp.books;
    let samples = (ticks + 1) as f64;
    let metrics = Metrics {
        residual_rms: (b.res_sum2 / b.res_count.max(1) as f64).sqrt(),
        residual_max: b.res_max,
        engine_residual_max: b.engine_res_max,
        tracking_error_rms: (b.track_sum2 / samples).sqrt(),
        tracking_error_max: b.track_max,
        replay_error_rms: (b.replay_sum2 / samples).sqrt(),
        replay_error_max: b.replay_max,
        replay_hand_error_max: b.hand_max,
        replay_rk4_error_max: b.rk4_max,
        replay_rk4_hand_error_max: b.rk4_hand_max,
        energy_drift_max: b.drift_max,
        kinetic_energy_max: b.kinetic_max,
    };
    let (ticks_taken, physics_steps, frames_written) = (lp.ticks_taken, b.res_count, lp.frame_out.written);
    let c = &scene.checks;
    let checks: Vec<CheckResult> = [
        ("max_residual_rms", c.max_residual_rms, metrics.residual_rms),
        ("max_residual", c.max_residual, metrics.residual_max),
        ("max_engine_residual", c.max_engine_residual, metrics.engine_residual_max),
        ("max_tracking_error", c.max_tracking_error, metrics.tracking_error_max),
        ("max_replay_error", c.max_replay_error, metrics.replay_error_max),
        ("max_energy_drift", c.max_energy_drift, metrics.energy_drift_max),
    ]
    .into_iter()
    .filter_map(|(name, threshold, value)| CheckResult::if_set(name, value, threshold, true))
    .chain(crate::hardware::stop_check("max_abnormal_stops", scene.safety.is_some(), rig.events().len(), c.max_abnormal_stops))
    .collect();
    let mut summary = SceneSummary {
        scene: name.clone(),
        duration: ticks_taken as f64 * period,
        physics_steps,
        control_ticks: ticks_taken,
        frames: frames_written,
        passed: checks.iter().all(|c| c.pass),
        metrics,
        contact: None,
        adjustments: adjustments.iter().map(ToString::to_string).collect(),
        model_notes: [model_notes, gain_notes].concat(),
        warnings: {
            let names: Vec<String> = model.joints().iter().map(|j| j.name.clone()).collect();
            overlaps.into_iter().chain(rig.events().iter().map(|e| e.describe(&names))).collect()
        },
        checks,
        out_dir: PathBuf::new(),
    };
    summary.out_dir = staging.finish(&draw::title_of(&scene.name, &scene.title), &summary)?;
    Ok(summary)
}

/// One analytic replay of the closed loop (SPEC "Model vs physics" (2)):
/// the model under its own copy of the law and of the drivers' inner loops
/// (no D/A, no encoders), integrated by `scheme`, from the run's initial
/// state at the run's dt.
struct Replay {
    controller: Box<dyn Controller>,
    drivers: ActuatorBank,
    scheme: Integrator,
    /// Joint state [rad, rad/s], the law's last output (its command kind)
    /// and the drivers' torques of the last step [N·m].
    q: Vec<f64>,
    qd: Vec<f64>,
    u: Vec<f64>,
    tau: Vec<f64>,
    /// What the replay's law sees: its own state, exactly.
    sensed: SensedState,
}

/// The running figures of a joint-space run (the sums and maxima of
/// [`Metrics`]).
#[derive(Default)]
struct Books {
    res_sum2: f64,
    res_max: f64,
    res_count: usize,
    engine_res_max: f64,
    track_sum2: f64,
    track_max: f64,
    replay_sum2: f64,
    replay_max: f64,
    hand_max: f64,
    rk4_max: f64,
    rk4_hand_max: f64,
    drift_max: f64,
    kinetic_max: f64,
}

/// Where and how a joint-space run's frames are drawn.
struct FrameOut<'a> {
    frames: &'a mut FrameRenderer,
    view: &'a FrameView,
    shapes: &'a draw::ArmShapes,
    spec: &'a ArmSpec,
    /// `<scene>/frames/` in the staging folder.
    dir: PathBuf,
    /// A frame every `every` ticks (`None`: no frames).
    every: Option<usize>,
    written: usize,
    ghost_gain: f64,
    legend: String,
    q_ghost: Vec<f64>,
}

/// The joint-space scene's closed loop for [`crate::loops::run`] (module
/// doc): the registry law on the sensed state through the hardware chain,
/// the per-step one-step and engine-exact residuals and energy books, the
/// two replays, `log.csv`, the plotted series and the frames.
struct JointSpaceLoop<'a> {
    scene: &'a Scene,
    model: &'a Model,
    path: &'a QuinticPath,
    guard: Guard,
    frame_out: FrameOut<'a>,
    progress: &'a mut dyn FnMut(f64),
    log: LogFile,
    row: Vec<f64>,
    series: Series,
    stride: usize,
    teach: Option<crate::teach::Recorder>,
    ticks: usize,
    period: f64,
    dt: f64,
    steps_per_tick: usize,
    task_space: bool,
    adapter: &'a CommandAdapter,
    command_kind: CommandKind,
    controller: Box<dyn Controller>,
    replays: [Replay; 2],
    /// The tick under way and the ticks stepped.
    tick: usize,
    ticks_taken: usize,
    data: DynamicsData,
    kin: Data,
    ref_kin: Data,
    replay_work: IntegratorWork,
    residual: OneStepResidual<Model>,
    engine_residual: EngineStepResidual,
    energy: EnergyLedger<Model>,
    energy_work: mechanics::energy::EnergyWork,
    energy_now: f64,
    reference: Reference,
    /// True joint state at the start of the tick [rad, rad/s].
    q: Vec<f64>,
    qd: Vec<f64>,
    /// Scratch: the state after a physics step; a replay's driver input.
    q_next: Vec<f64>,
    qd_next: Vec<f64>,
    command_scratch: Vec<f64>,
    /// This tick's largest (relative, absolute) one-step residual and engine-exact residual.
    tick_residual: (f64, f64),
    tick_engine: f64,
    books: Books,
}

impl JointSpaceLoop<'_> {
    fn model_err(&self, source: ModelError) -> SceneError {
        SceneError::Model { scene: self.scene.name.clone(), source }
    }
    fn sim_err(&self, source: sim::SimError) -> SceneError {
        SceneError::Sim { scene: self.scene.name.clone(), source }
    }

    /// The frame of the state at the start of the tick (`world` at time `t`),
    /// when one is due.
    fn frame(&mut self, t: f64, world: &ArmWorld, hand_error: f64) -> Result<(), SceneError> {
        let scene = self.scene;
        let model = self.model;
        let radius = scene.mechanism.link_radius;
        let q_model = &self.replays[0].q;
        let f = &mut self.frame_out;
        // The ghost: the model's angles, its difference from the physics magnified `ghost_gain` times.
        for i in 0..self.q.len() {
            f.q_ghost[i] = self.q[i] + f.ghost_gain * (q_model[i] - self.q[i]);
        }
        // Closures, not the methods: the frame's buffers are borrowed from `self`.
        let name = &scene.name;
        let model_err = |source| SceneError::Model { scene: name.clone(), source };
        let render_err = |source| SceneError::Render { scene: name.clone(), source };
        fk_all(model, &mut self.kin, &f.q_ghost).map_err(model_err)?;
        let ghost: Vec<Isometry3<f64>> = self.kin.frames[1..].iter().map(|f| f.to_isometry()).collect();
        let body: Vec<Isometry3<f64>> = world.link_poses();
        let list = draw::arm_frame_with_legend(
            &f.spec.base,
            &body,
            &ghost,
            f.shapes,
            &world.hand_pose(),
            radius,
            f.view.toward_viewer,
            &draw::title_of(&scene.name, &scene.title),
            draw::FrameTime { t, period: 1.0 / scene.output.frame_rate },
            &f.legend,
            draw::TextSizes::for_height(scene.output.height),
        );
        let camera = &f.view.camera;
        let renderer = f.frames.get(scene.output.width, scene.output.height).map_err(render_err)?;
        let mut img = renderer.render(&list, camera).map_err(render_err)?;
        if let Some(magnification) = scene.output.error_inset {
            // The hand magnified, the model at its true place.
            fk_all(model, &mut self.kin, q_model).map_err(model_err)?;
            let truth: Vec<Isometry3<f64>> = self.kin.frames[1..].iter().map(|f| f.to_isometry()).collect();
            let hand = world.hand_pose();
            let zoomed = draw::inset_list(&f.spec.base, &body, &truth, f.shapes, radius, f.view.toward_viewer);
            // Centred on the edge of the hand end of the last link, where
            // the body's and the model's outlines run side by side.
            let hand_at = Point3::from(hand.translation.vector);
            let at = match (body.last(), f.shapes.links.last()) {
                (Some(pose), Some(s)) => {
                    let (a, b) = (pose * s.a, pose * s.b);
                    b + (b - a).try_normalize(1e-12).unwrap_or_else(Vector3::zeros) * radius
                }
                _ => hand_at,
            };
            let detail = renderer.render(&zoomed, &draw::inset_camera(camera, &at, magnification)).map_err(render_err)?;
            draw::error_inset(magnification, hand_error, draw::TextSizes::for_height(scene.output.height)).paste(&mut img, &detail);
        }
        let p = f.dir.join(format!("{:06}.png", f.written));
        renders::save_png_atomic(&img, &p).map_err(render_err)?;
        f.written += 1;
        Ok(())
    }

    /// Writes this tick's `log.csv` row: the start state, the torques
    /// applied over the tick, the replays, `residual` and the energy books.
    fn log_row(&mut self, t: f64, applied: &[f64], residual: [f64; 3]) -> Result<(), SceneError> {
        let joints = [&self.q[..], &self.qd, applied, &self.reference.joint.q, &self.replays[0].q, &self.replays[1].q];
        let books = [self.energy_now, self.energy.work(), self.energy.initial_energy()];
        log_record(&mut self.row, t, joints, residual, books);
        self.log.row(&self.row)
    }
}

impl crate::loops::ClosedLoop for JointSpaceLoop<'_> {
    type Plant = ArmWorld;
    type Sample = ();
    type Error = SceneError;

    fn command_kind(&self) -> CommandKind {
        self.command_kind
    }

    fn sense(&mut self, rig: &Rig, t: f64, sensed: &mut SensedState) -> Result<(), SceneError> {
        crate::hardware::Chain::sense(rig, t, sensed);
        sensed.wrench = Some(Vector6::zeros());
        Ok(())
    }

    /// Guards, reference, the figures and frames of the start state; the
    /// end state closes `log.csv`.
    fn begin(&mut self, tick: usize, t: f64, _: &SensedState, rig: &Rig) -> Result<ControlFlow<()>, SceneError> {
        self.tick = tick;
        let (model, guard) = (self.model, &self.guard);
        rig.world.joint_positions(&mut self.q);
        rig.world.joint_velocities(&mut self.qd);
        guard.finite(tick, "joint angles q", &self.q)?;
        guard.speeds(tick, &self.qd)?;
        guard.energy(tick, self.energy_now, self.energy.initial_energy(), self.energy.work())?;
        self.path.sample_into(t, &mut self.reference.joint);
        if self.task_space {
            hand_reference(model, &mut self.ref_kin, &self.reference.joint, &mut self.reference.hand).map_err(|e| self.model_err(e))?;
        }

        // Figures of the state at the start of the tick (sim, reference, replays).
        let (q, [model_replay, rk4_replay]) = (&self.q, &self.replays);
        let (mut track, mut replay, mut rk4) = (0.0f64, 0.0f64, 0.0f64);
        for i in 0..q.len() {
            track = track.max((self.reference.joint.q[i] - q[i]).abs());
            replay = replay.max((model_replay.q[i] - q[i]).abs());
            rk4 = rk4.max((rk4_replay.q[i] - q[i]).abs());
        }
        let fk = |q: &[f64]| model.fkine(q).map(|p| p.pos).map_err(|e| self.model_err(e));
        let (hand_sim, hand_model, hand_rk4) = (fk(q)?, fk(&model_replay.q)?, fk(&rk4_replay.q)?);
        let b = &mut self.books;
        b.track_sum2 += track * track;
        b.track_max = b.track_max.max(track);
        b.replay_sum2 += replay * replay;
        b.replay_max = b.replay_max.max(replay);
        b.rk4_max = b.rk4_max.max(rk4);
        b.hand_max = b.hand_max.max((hand_sim - hand_model).norm());
        b.rk4_hand_max = b.rk4_hand_max.max((hand_sim - hand_rk4).norm());
        b.kinetic_max = b.kinetic_max.max(self.energy_now - model.potential_energy_at(&mut self.data, q));

        if tick.is_multiple_of(self.stride) {
            self.series.push(t, q, &model_replay.q, &self.reference.joint.q, track);
            let e_model = mechanics::energy::total_energy(model, &mut self.data, &mut self.energy_work, &rk4_replay.q, &rk4_replay.qd)
                .map_err(|e| self.model_err(e))?;
            let e0 = self.energy.initial_energy();
            self.series.push_energy(self.energy_now - e0, e_model - e0, self.energy.work());
        }
        if self.frame_out.every.is_some_and(|every| tick.is_multiple_of(every)) {
            self.frame(t, &rig.world, (hand_sim - hand_model).norm())?;
        }
        if let Some(rec) = self.teach.as_mut() {
            rec.record(tick, &rig.readings().q);
        }
        if tick == self.ticks || crate::loops::coast_over(rig, t) {
            // The end state at t = T closes log.csv: torques held at the last
            // command (as the drivers do), no step follows (residuals NaN).
            self.log_row(t, rig.world.applied_torques(), [f64::NAN; 3])?;
            return Ok(ControlFlow::Break(()));
        }
        Ok(ControlFlow::Continue(()))
    }

    /// The law on the sensed state, and the two replays' laws on theirs.
    fn control(&mut self, t: f64, sensed: &SensedState, _: &mut ArmWorld, u: &mut [f64]) -> Result<(), SceneError> {
        let scene = self.scene;
        let law_err = |e: mechanics::control::ControlError| {
            scene.error(&format!("controller.{}", scene.controller.kind), format!("t = {t:.4} s"), e.to_string())
        };
        self.controller.update(self.period, sensed, &self.reference, u).map_err(law_err)?;
        self.guard.finite(self.tick, "controller output u", u)?;
        for r in &mut self.replays {
            r.sensed.t = t;
            r.sensed.q.copy_from_slice(&r.q);
            r.sensed.qd.copy_from_slice(&r.qd);
            r.controller.update(self.period, &r.sensed, &self.reference, &mut r.u).map_err(law_err)?;
            self.adapter.adapt(self.command_kind, &r.u, &r.sensed, &mut self.command_scratch);
            r.drivers.latch(&self.command_scratch);
        }
        (self.tick_residual, self.tick_engine) = ((0.0, 0.0), 0.0);
        Ok(())
    }

    fn reference(&self) -> Option<&[f64]> {
        Some(&self.reference.joint.q)
    }

    /// The one-step and engine-exact residuals and the energy books of one physics step.
    fn step(&mut self, step: &PhysicsStep<'_, ArmWorld>) -> Result<(), SceneError> {
        let (model, dt) = (self.model, self.dt);
        step.world.joint_velocities(&mut self.qd_next);
        step.world.joint_positions(&mut self.q_next);
        let r = self.residual.sample(model, step.q, step.qd, step.tau, &self.qd_next, dt).map_err(|e| self.model_err(e))?;
        let b = &mut self.books;
        b.res_sum2 += r.relative * r.relative;
        b.res_max = b.res_max.max(r.relative);
        b.res_count += 1;
        if r.relative >= self.tick_residual.0 {
            self.tick_residual = (r.relative, r.absolute);
        }
        let engine = self
            .engine_residual
            .sample_after(&self.residual, model, step.q, step.qd, step.tau, &self.q_next, &self.qd_next, dt)
            .map_err(|e| self.model_err(e))?;
        self.tick_engine = self.tick_engine.max(engine.relative);
        let drift = self.energy.record(model, step.tau, &self.q_next, &self.qd_next).map_err(|e| self.sim_err(e))?;
        self.books.drift_max = self.books.drift_max.max(drift.abs());
        self.energy_now = drift + self.energy.initial_energy() + self.energy.work();
        Ok(())
    }

    /// The replays' steps over the tick and its `log.csv` row.
    fn record(&mut self, t: f64, _: &SensedState, _: &[f64], rig: &Rig, _: Option<&sim::StopEvent>) -> Result<(), SceneError> {
        let tick = self.tick;
        self.guard.finite(tick, "applied torques τ", rig.world.applied_torques())?;
        // Replays: the engine's scheme, and RK4, through the same drivers.
        let (model, dt) = (self.model, self.dt);
        for _ in 0..self.steps_per_tick {
            for r in &mut self.replays {
                r.drivers.drive(&r.q, &r.qd, dt, &mut r.tau);
                r.scheme
                    .step(model, &mut self.data, &mut self.replay_work, dt, &mut r.q, &mut r.qd, &r.tau)
                    .map_err(|source| SceneError::Model { scene: self.scene.name.clone(), source })?;
            }
        }
        self.ticks_taken += 1;
        let residual = [self.tick_residual.0, self.tick_residual.1, self.tick_engine];
        self.log_row(t, rig.world.applied_torques(), residual)?;
        self.books.engine_res_max = self.books.engine_res_max.max(self.tick_engine);
        if tick.is_multiple_of(self.stride) {
            self.series.residual.push(self.tick_residual.0);
        }
        if tick.is_multiple_of(50) {
            (self.progress)(tick as f64 / self.ticks as f64);
        }
        Ok(())
    }
}

/// One `log.csv` record into `row` (the columns of [`run_scene`]'s header):
/// time, the six joint vectors (q, q̇, τ, q_ref, q_model, q_rk4), then the
/// residuals `[relative, absolute, engine]` and the energy books from
/// `[E, W, E0]` (E, W, E − E0 − W) in the header's order.
fn log_record(row: &mut Vec<f64>, t: f64, joints: [&[f64]; 6], residual: [f64; 3], [e, w, e0]: [f64; 3]) {
    row.clear();
    row.push(t);
    for v in joints {
        row.extend_from_slice(v);
    }
    row.extend([residual[0], residual[1], e, w, e - e0 - w, residual[2]]);
}

/// The camera of a scene's frames: an orthographic textbook view of the x–y
/// plane for planar arms (every joint axis along z), centred on the region
/// the drawing sweeps (links, hand triad, base block) so that it fills
/// [`draw::PLANAR_FILL`] of the frame's shorter side ([`draw::planar_camera`]); an
/// isometric perspective view fitted to the motion otherwise.
struct FrameView {
    camera: Camera,
    toward_viewer: Vector3<f64>,
    /// What the frames draw over the motion (link drawings' corners, hands).
    extent: draw::Extent,
    /// Every joint axis along world z and the arm in z = 0.
    planar: bool,
}

impl FrameView {
    /// `path` is sampled to frame every link origin the motion visits;
    /// `shapes` are the links' drawings, `radius` the link capsules' \[m\].
    fn new(spec: &ArmSpec, shapes: &draw::ArmShapes, model: &Model, path: &QuinticPath, radius: f64, width: u32, height: u32) -> Result<FrameView, ModelError> {
        let mut pose = spec.base;
        let mut planar = true;
        for l in &spec.links {
            pose *= l.placement;
            let axis = pose.rotation * *l.axis;
            planar &= axis.x.abs() < 1e-9 && axis.y.abs() < 1e-9 && (pose * l.anchor).z.abs() < 1e-9;
        }
        let mut data = Data::new(model);
        let mut r = JointReference::zeros(model.dof());
        let (mut points, mut hands, mut drawn) = (Vec::new(), Vec::new(), Vec::new());
        for k in 0..=50 {
            path.sample_into(path.duration() * k as f64 / 50.0, &mut r);
            fk_all(model, &mut data, &r.q)?;
            points.extend(data.frames.iter().map(|f| Point3::from(f.pos)));
            for (shape, f) in shapes.links.iter().zip(&data.frames[1..]) {
                drawn.extend(shape.corners(&f.to_isometry(), radius));
            }
            hands.push(Point3::from(data.hand.pos));
        }
        points.extend(&hands);
        drawn.extend(&points);
        drawn.extend(shapes.base_corners(&spec.base));
        drawn.extend(draw::frame_decor_points(&spec.base, &hands, radius));
        let extent = draw::Extent::of_points(&drawn);
        let o = spec.base * Point3::origin();
        if planar {
            let camera = draw::planar_camera(&points, &hands, &[], &o, radius, width, height);
            return Ok(FrameView { camera, toward_viewer: Vector3::z(), extent, planar });
        }
        Ok(FrameView { camera: draw::spatial_camera(&drawn, width, height), toward_viewer: Vector3::zeros(), extent, planar })
    }
}

/// With `[mechanism] self_collision` on, one warning per pair of
/// non-adjacent links whose collision shapes overlap (by more than 0.1 mm)
/// at the start pose: the engine pushes them apart at the first step, so the
/// run does not start where the scene says (§3.1 twin; the fix is another
/// start pose, or self-collision off for that model).
pub fn start_overlap_warnings(world: &ArmWorld, spec: &ArmSpec, model: &Model) -> Vec<String> {
    if !spec.self_collision {
        return Vec::new();
    }
    let link = |i: usize| format!("link {} ({})", i + 1, model.joints().get(i).map_or("?", |j| j.name.as_str()));
    world
        .self_overlaps(1e-4)
        .into_iter()
        .map(|(i, j, depth)| {
            format!(
                "{} and {} overlap by {:.1} mm at the start pose: self_collision pushes them apart at the first step; start from a pose where they are clear",
                link(i),
                link(j),
                depth * 1e3
            )
        })
        .collect()
}

/// Time series kept for the plots (capacity reserved up front: no allocation per tick).
/// The plotted series of a joint-space run: one entry every
/// [`crate::guard::plot_stride`] ticks.
struct Series {
    t: Vec<f64>,
    q: Vec<Vec<f64>>,
    q_model: Vec<Vec<f64>>,
    q_ref: Vec<Vec<f64>>,
    tracking: Vec<f64>,
    residual: Vec<f64>,
    /// Physics energy E − E₀, the RK4 model replay's E − E₀, the joint torques' work on the physics \[J\].
    energy: [Vec<f64>; 3],
}

impl Series {
    fn with_capacity(n: usize, len: usize) -> Series {
        let per_joint = || (0..n).map(|_| Vec::with_capacity(len)).collect();
        Series {
            t: Vec::with_capacity(len),
            q: per_joint(),
            q_model: per_joint(),
            q_ref: per_joint(),
            tracking: Vec::with_capacity(len),
            residual: Vec::with_capacity(len),
            energy: [Vec::with_capacity(len), Vec::with_capacity(len), Vec::with_capacity(len)],
        }
    }

    fn push(&mut self, t: f64, q: &[f64], q_model: &[f64], q_ref: &[f64], tracking: f64) {
        self.t.push(t);
        for i in 0..q.len() {
            self.q[i].push(q[i]);
            self.q_model[i].push(q_model[i]);
            self.q_ref[i].push(q_ref[i]);
        }
        self.tracking.push(tracking);
    }

    /// The energy books at the last pushed instant \[J\].
    fn push_energy(&mut self, physics: f64, model: f64, work: f64) {
        for (v, x) in self.energy.iter_mut().zip([physics, model, work]) {
            v.push(x);
        }
    }
}

/// `plots/`: joints (physics solid and model dashed in the joint's
/// colour, reference dotted in a darker shade of it, drawn last so it stays
/// visible), the one-step
/// residual, the tracking error and the energy books (§6.3: physics and
/// RK4-replayed model E − E₀ beside the torques' work W, so E − E₀ = W is the balance),
/// each as PNG and SVG, titled `title`
/// (`scene` names the scene in errors).
fn write_plots(s: &Series, dir: &Path, scene: &str, title: &str) -> Result<(), SceneError> {
    use renders::plot::{LinePlot, Series as PlotSeries};
    fs_create(dir)?;
    let floor = |v: &[f64]| v.iter().map(|x| x.abs().max(1e-16)).collect::<Vec<f64>>();
    let mut joints = LinePlot::new(format!("{title} — joint angles"), ("time", "s"), ("q", "rad"));
    for i in 0..s.q.len() {
        joints = joints.overlay(&format!("q_{}", i + 1), &s.t, &s.q[i], &s.q_model[i], i);
    }
    for i in 0..s.q.len() {
        joints = joints.series(
            PlotSeries::new(format!("q_{} reference", i + 1), s.t.clone(), s.q_ref[i].clone()).color(renders::Color::palette(i).darker()).dotted(),
        );
    }
    let steps = &s.t[..s.residual.len()];
    let residual = LinePlot::new(format!("{title} — one-step residual, model vs physics"), ("time", "s"), ("relative residual", "1"))
        .error("‖q̈_sim − q̈_model‖ / (‖q̈_model‖ + ‖M⁻¹g‖)", steps, &floor(&s.residual), true);
    let tracking = LinePlot::new(format!("{title} — tracking error"), ("time", "s"), ("max |q_ref − q|", "rad"))
        .error("max over joints |q_ref − q|", &s.t, &floor(&s.tracking), true);
    let energy = LinePlot::new(format!("{title} — energy books"), ("time", "s"), ("energy", "J"))
        .series(PlotSeries::new("physics E − E₀", s.t.clone(), s.energy[0].clone()))
        .series(PlotSeries::new("model E − E₀ (RK4 replay)", s.t.clone(), s.energy[1].clone()).dashed())
        .series(PlotSeries::new("work W of the joint torques (physics)", s.t.clone(), s.energy[2].clone()).dotted());
    for (file, plot) in [("joints", &joints), ("residual", &residual), ("tracking_error", &tracking), ("energy", &energy)] {
        for ext in ["png", "svg"] {
            let path = dir.join(format!("{file}.{ext}"));
            plot.save(&path).map_err(|source| SceneError::Plot {
                scene: scene.into(),
                plot: format!("{file}.{ext}"),
                source,
            })?;
        }
    }
    Ok(())
}

fn fs_create(dir: &Path) -> Result<(), SceneError> {
    std::fs::create_dir_all(dir).map_err(io_err(dir))
}

/// The hand reference of a joint reference (§4): pose x_d = FK(q_d), twist
/// ẋ_d = J(q_d) q̇_d and acceleration ẍ_d = J q̈_d + J̇ q̇_d, Σ0, so a
/// task-space law can follow a joint-space task.
pub fn hand_reference(model: &Model, kin: &mut Data, joint: &JointReference, hand: &mut HandReference) -> Result<(), ModelError> {
    let jdqd = jacobian_dot(model, kin, &joint.q, &joint.qd)?;
    hand.position = kin.hand.pos;
    hand.rotation = kin.hand.rot;
    let (mut v, mut a) = (Vector6::zeros(), jdqd);
    for i in 0..model.dof() {
        v += kin.jacobian.column(i) * joint.qd[i];
        a += kin.jacobian.column(i) * joint.qdd[i];
    }
    hand.velocity = v;
    hand.acceleration = a;
    Ok(())
}

/// Load-time check of a joint-space scene's controller: the law of
/// `controller.kind` and every `[controller.<law>]` table build for this
/// arm and its drivers (errors name the key).
pub fn check_controllers(scene: &Scene) -> Result<(), SceneError> {
    let build = BuildOptions { link_radius: scene.mechanism.link_radius, ..BuildOptions::default() };
    let sim_err = |source| SceneError::Sim { scene: scene.name.clone(), source };
    let (model, _) = realisable_model(&scene.model()?, &build).map_err(sim_err)?;
    let planar = crate::controllers::is_planar(&model, &scene.initial.q)
        .map_err(|e| scene.error("initial.q", format!("{:?}", scene.initial.q), e.to_string()))?;
    let driver = scene.hardware.build(&scene.path, model.dof())?.adapter.driver_kind();
    crate::controllers::check_all(scene, &model, planar, None, driver)
}
