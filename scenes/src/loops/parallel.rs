//! §7.1 + §9 the 3-RRR's circle loop on its twin ([`sim::parallel::ParallelWorld`]):
//! [`CircleReference`] gives the plate pose, velocity and acceleration; the
//! loop maps it to the base joints, θ_d = IK(pose_d) on fixed branches and
//! θ̇_d = J⁻¹ ẋ_d ([`PlateTarget`]), and a law of the registry [`LAWS`]
//! ([`PlateLaw`]) gives the torques: `ik_joint_pd`, τ = Kp (θ_d − θ) +
//! Kd (θ̇_d − θ̇), or `computed_torque`, the closed-chain inverse dynamics
//! `mechanics::parallel::inverse_dynamics` along the reference plus the same
//! PD (`scenes/src/loops/laws/`). One control tick
//! per physics step: sense (the three active joints through the `[hardware]`
//! encoders, [`crate::hardware::Chain`]) → control → actuate (D/A and driver
//! amplifiers of the chain) → step → observe; actuate, step and sense are the
//! one tick function `sim::Rig::tick_observed` on the [`sim::Plant`] of the 3-RRR.
//! [`run_press_observed`] is a §9 contact task of the plate's tool
//! ([`PressTask`]): the law sees the sensed angles, the plate estimate
//! (FK, J θ̇) and the tool's measured contact force ([`PlateContact`]).

use mechanics::control::SensedState;
use mechanics::parallel::{Branches, Parallel3Rrr, PlanarPose};
use nalgebra::{Isometry3, Matrix3, Vector2, Vector3};
use sim::parallel::{ParallelOptions, ParallelWorld};
use sim::{Material, Rig, SimError, StopEvent};

use super::Laws;
use crate::hardware::Chain;

/// Plate reference: a circle of radius `radius` \[m\] about `centre` (Σ0), at
/// angular rate `omega` [rad/s], starting at angle 0 (centre + (r, 0)), with the
/// plate angle held at `phi` \[rad\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CircleReference {
    /// Circle centre \[m\].
    pub centre: Vector2<f64>,
    /// Radius \[m\].
    pub radius: f64,
    /// Angular rate [rad/s].
    pub omega: f64,
    /// Plate angle \[rad\].
    pub phi: f64,
}

impl CircleReference {
    /// Pose, velocity and acceleration of the plate at time t \[s\].
    pub fn at(&self, t: f64) -> (PlanarPose, Vector3<f64>, Vector3<f64>) {
        let (s, c) = (self.omega * t).sin_cos();
        let (r, w) = (self.radius, self.omega);
        (
            PlanarPose::new(self.centre.x + r * c, self.centre.y + r * s, self.phi),
            Vector3::new(-r * w * s, r * w * c, 0.0),
            Vector3::new(-r * w * w * c, -r * w * w * s, 0.0),
        )
    }
}

/// The 3-RRR's law and its active-joint PD gains (§9 a/c).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParallelGains {
    /// Proportional gain [N·m/rad].
    pub kp: f64,
    /// Derivative gain [N·m·s/rad].
    pub kd: f64,
    /// The law, a name in [`LAWS`].
    pub law: &'static str,
    /// Contact tasks: gain K_f on the force error (1) and damping K_v of the
    /// plate's speed along the push direction [N·s/m] (`hybrid`).
    pub force_gain: f64,
    pub force_damping: f64,
}

/// What a 3-RRR law sees of its reference at one tick: the plate reference
/// and its image in the base joints.
pub struct PlateTarget<'a> {
    /// The mechanism and the branches the run keeps.
    pub model: &'a Parallel3Rrr,
    pub branches: Branches,
    /// Plate pose x_d [m, rad], velocity ẋ_d [m/s, rad/s] and acceleration
    /// ẍ_d [m/s², rad/s²], Σ0.
    pub pose: PlanarPose,
    pub velocity: Vector3<f64>,
    pub acceleration: Vector3<f64>,
    /// Base-joint reference θ_d = IK(x_d), unwrapped onto the measured turn
    /// \[rad\], and θ̇_d = B⁻¹ A ẋ_d [rad/s] (§7.1 velocity relation).
    pub theta: [f64; 3],
    pub theta_rate: Vector3<f64>,
    /// What a contact task adds (`None` on a free path).
    pub contact: Option<PlateContact>,
}

/// What a 3-RRR law sees of a §9 contact task of the plate's tool.
#[derive(Debug, Clone, Copy)]
pub struct PlateContact {
    /// Push direction n (unit, in the plane, into the surface), the force
    /// reference F_d ≥ 0 \[N\] along it, and the force the tool measured along
    /// it after the last step, F_n = n · f \[N\] (f: the tool on the environment).
    pub normal: Vector2<f64>,
    pub force: f64,
    pub measured: f64,
    /// The plate pose the loop estimates from the sensed angles (FK), its
    /// rate ẋ̂ = J θ̇ and that Jacobian J (ẋ = J θ̇, so τ = Jᵀ w for a plate
    /// wrench w by virtual work).
    pub estimate: PlanarPose,
    pub estimate_velocity: Vector3<f64>,
    pub jacobian: Matrix3<f64>,
    /// The tool's centre from the plate centre at the estimate, R(φ̂) r_tool \[m\], Σ0.
    pub tool: Vector2<f64>,
}

/// A §7.1 law of the 3-RRR: the three base-joint torques [N·m] from the
/// sensed base angles and rates (`sensed`) and the tick's [`PlateTarget`].
pub trait PlateLaw: Send {
    /// The torques of this tick into `tau` (3 entries).
    fn torques(&mut self, target: &PlateTarget<'_>, sensed: &SensedState, tau: &mut [f64]) -> Result<(), SimError>;
}

/// The 3-RRR's laws (`[controller] kind` of a `parallel_3rrr` scene).
pub static LAWS: Laws<dyn PlateLaw, ParallelGains> =
    Laws::new(&[super::laws::parallel_ik_joint_pd::ENTRY, super::laws::parallel_computed_torque::ENTRY, super::laws::parallel_hybrid::ENTRY]);

/// One logged tick of [`run_circle`] (all at the end of the step).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParallelSample {
    /// Time \[s\].
    pub t: f64,
    /// Reference plate pose.
    pub reference: PlanarPose,
    /// Measured plate pose.
    pub plate: PlanarPose,
    /// Analytic FK (tracking mode) of the measured active angles — the model's ghost.
    pub fk: PlanarPose,
    /// Measured active angles \[rad\].
    pub theta: [f64; 3],
    /// Commanded torques (the law's output) [N·m].
    pub tau: [f64; 3],
    /// Torques the drivers applied to the joints over the step [N·m] (= `tau`
    /// with an ideal chain).
    pub applied: [f64; 3],
    /// Active angles as the encoders read them at the tick's start \[rad\].
    pub sensed: [f64; 3],
    /// Loop-closure error \[m\].
    pub closure: f64,
    /// Whether the drivers are on after the step (false from the step whose
    /// check fired an abnormal stop of `[safety]` on: the law's output is no
    /// longer applied).
    pub drives_on: bool,
}

/// Summary of a closed-loop run.
#[derive(Debug, Clone, PartialEq)]
pub struct ParallelRun {
    /// The abnormal stops of `[safety]` (the run ends [`super::STOP_COAST`] after the first).
    pub stops: Vec<sim::StopEvent>,
    /// Every tick ([`run_circle`]; empty from [`run_circle_observed`]).
    pub samples: Vec<ParallelSample>,
    /// Max loop-closure error \[m\].
    pub max_closure: f64,
    /// Max plate position tracking error |p − p_d| \[m\].
    pub max_tracking: f64,
    /// Max plate angle tracking error \[rad\].
    pub max_tracking_phi: f64,
    /// Max |p_measured − p_FK(θ_measured)| \[m\].
    pub max_fk_gap: f64,
    /// Max out-of-plane deviation of the plate: (|z| \[m\], tilt \[rad\]).
    pub max_out_of_plane: (f64, f64),
    /// Wall-clock time of the run \[s\].
    pub wall_s: f64,
}

/// Runs the closed loop (module doc) for `duration` \[s\] at one control tick
/// per physics step, starting on the reference at t = 0 on `branches`, through
/// the hardware `chain` of the three active joints (built for 3 joints, e.g.
/// `Hardware::default().build(path, 3)` for ideal parts).
#[allow(clippy::too_many_arguments)]
pub fn run_circle(
    model: &Parallel3Rrr,
    opts: ParallelOptions,
    reference: &CircleReference,
    branches: Branches,
    gains: ParallelGains,
    chain: &Chain,
    duration: f64,
) -> Result<ParallelRun, SimError> {
    let mut samples = Vec::new();
    let mut run = run_circle_observed(model, opts, reference, branches, gains, chain, duration, &mut |s| {
        samples.push(*s);
        std::ops::ControlFlow::Continue(())
    })?;
    run.samples = samples;
    Ok(run)
}

/// [`run_circle`] without keeping the samples: each tick's sample goes to
/// `observe` as it is made (`run.samples` stays empty), so memory does not
/// grow with `duration`; `ControlFlow::Break` ends the run after that tick
/// (e.g. the caller found a divergence), returning the figures so far.
#[allow(clippy::too_many_arguments)]
pub fn run_circle_observed(
    model: &Parallel3Rrr,
    opts: ParallelOptions,
    reference: &CircleReference,
    branches: Branches,
    gains: ParallelGains,
    chain: &Chain,
    duration: f64,
    observe: &mut dyn FnMut(&ParallelSample) -> std::ops::ControlFlow<()>,
) -> Result<ParallelRun, SimError> {
    if chain.actuators.len() != 3 {
        return Err(SimError::InvalidOption { name: "hardware chain joints", value: chain.actuators.len() as f64, rule: "must be 3 (the active joints)" });
    }
    let (p0, v0, _) = reference.at(0.0);
    let mut rig = chain.rig(ParallelWorld::new(model, opts, &p0, &v0, branches)?)?;
    let n = (duration / opts.dt).round() as usize;
    let start = std::time::Instant::now();
    let mut lp = CircleLoop {
        model,
        reference,
        branches,
        law: LAWS.build(gains.law, &gains)?,
        dt: opts.dt,
        fk_prev: p0,
        theta_prev: model.ik(&p0, branches).map_err(model_err("3-RRR IK"))?,
        run: ParallelRun {
            samples: Vec::new(),
            max_closure: 0.0,
            max_tracking: 0.0,
            max_tracking_phi: 0.0,
            max_fk_gap: 0.0,
            max_out_of_plane: (0.0, 0.0),
            wall_s: 0.0,
            stops: Vec::new(),
        },
    };
    super::run(&mut lp, &mut rig, &chain.adapter, n, &|e| e, observe)?;
    lp.run.wall_s = start.elapsed().as_secs_f64();
    lp.run.stops = rig.events().to_vec();
    Ok(lp.run)
}

pub(crate) fn model_err(what: &'static str) -> impl Fn(mechanics::parallel::ParallelError) -> SimError {
    move |e| SimError::Model { what, reason: e.to_string() }
}

/// The circle law and record (module doc) for [`super::run`].
struct CircleLoop<'a> {
    model: &'a Parallel3Rrr,
    reference: &'a CircleReference,
    branches: Branches,
    law: Box<dyn PlateLaw>,
    dt: f64,
    /// FK of the last measured angles (the seed of the next).
    fk_prev: PlanarPose,
    /// The last IK angles, unwrapped onto the measured turn.
    theta_prev: [f64; 3],
    run: ParallelRun,
}

impl super::ClosedLoop for CircleLoop<'_> {
    type Plant = ParallelWorld;
    type Sample = ParallelSample;
    type Error = SimError;

    fn control(&mut self, t: f64, sensed: &SensedState, _: &mut ParallelWorld, tau: &mut [f64]) -> Result<(), SimError> {
        let model = self.model;
        let (pd, vd, ad) = self.reference.at(t);
        let mut theta_d = model.ik(&pd, self.branches).map_err(model_err("3-RRR IK"))?;
        for i in 0..3 {
            // Keep the IK angle on the same turn as the measured (unwrapped) angle.
            theta_d[i] = self.theta_prev[i] + mechanics::parallel::wrap_angle(theta_d[i] - self.theta_prev[i]);
        }
        self.theta_prev = theta_d;
        let vr = model.velocity_relation(&theta_d, &pd);
        let b_inv = Matrix3::from_diagonal(&vr.b.diagonal().map(|d| 1.0 / d));
        let thd_d = b_inv * vr.a * vd;
        let target = PlateTarget { model, branches: self.branches, pose: pd, velocity: vd, acceleration: ad, theta: theta_d, theta_rate: thd_d, contact: None };
        self.law.torques(&target, sensed, tau)
    }

    fn record(&mut self, t: f64, sensed: &SensedState, tau: &[f64], rig: &Rig<ParallelWorld>, _: Option<&StopEvent>) -> Result<ParallelSample, SimError> {
        let w = &rig.world;
        let applied = *sim::Plant::applied_efforts(w).first_chunk::<3>().expect("three base torques");
        let (pr, _, _) = self.reference.at(t + self.dt);
        let plate = w.plate_pose();
        let theta = w.active_angles();
        let fk = self.model.fk_tracking(&theta, &self.fk_prev).map_err(model_err("3-RRR FK of the measured angles"))?;
        self.fk_prev = fk;
        let closure = w.closure_error();
        let oop = w.plate_out_of_plane();
        let run = &mut self.run;
        run.max_closure = run.max_closure.max(closure);
        run.max_tracking = run.max_tracking.max((plate.position() - pr.position()).norm());
        run.max_tracking_phi = run.max_tracking_phi.max((plate.phi - pr.phi).abs());
        run.max_fk_gap = run.max_fk_gap.max((plate.position() - fk.position()).norm());
        run.max_out_of_plane = (run.max_out_of_plane.0.max(oop.0), run.max_out_of_plane.1.max(oop.1));
        let tau = [tau[0], tau[1], tau[2]];
        let sensed = [sensed.q[0], sensed.q[1], sensed.q[2]];
        Ok(ParallelSample { t: t + self.dt, reference: pr, plate, fk, theta, tau, applied, sensed, closure, drives_on: rig.readings().drives_on })
    }
}

/// A §9 press of the plate's tool on a fixed surface ([`run_press_observed`]).
#[derive(Debug, Clone)]
pub struct PressTask {
    /// The plate's start pose, held tangentially and in angle [m, rad], Σ0.
    pub start: PlanarPose,
    /// Push direction n (unit, in the plane, into the surface).
    pub normal: Vector2<f64>,
    /// Target force F \[N\] along n, reached linearly over `force_ramp` \[s\]:
    /// F_d = F min(t / force_ramp, 1).
    pub force: f64,
    pub force_ramp: f64,
    /// The tool ball's radius \[m\], its centre in the plate frame \[m\], and its material.
    pub tool_radius: f64,
    pub tool_offset: Vector2<f64>,
    pub tool: Material,
    /// The fixed boxes: pose (Σ0), half extents \[m\], material.
    pub boxes: Vec<(Isometry3<f64>, Vector3<f64>, Material)>,
    /// Window at the end of the run for the steady force figures \[s\].
    pub steady_window: f64,
    /// The force sensor of the tool (its A/D; `ForceSensor::ideal()` reads the contact wrench exactly).
    pub force_sensor: sim::ForceSensor,
}

/// One tick of a press run (at the end of the step).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PressSample {
    /// Time \[s\].
    pub t: f64,
    /// Measured plate pose.
    pub plate: PlanarPose,
    /// Measured active angles \[rad\] and the law's torques [N·m].
    pub theta: [f64; 3],
    pub tau: [f64; 3],
    /// The force reference F_d and the measured force F_n along n \[N\].
    pub force_ref: f64,
    pub force: f64,
    /// Contact wrench of the tool on the environment (f_x, f_y \[N\], m_z [N·m]), Σ0.
    pub wrench: Vector3<f64>,
    /// Loop-closure error \[m\].
    pub closure: f64,
    /// Whether the drivers are on after the step (false from the step whose
    /// check fired an abnormal stop of `[safety]` on: the law's output is no
    /// longer applied).
    pub drives_on: bool,
}

/// Figures of a press run.
#[derive(Debug, Clone, PartialEq)]
pub struct PressRun {
    /// The abnormal stops of `[safety]` (the run ends [`super::STOP_COAST`] after the first).
    pub stops: Vec<sim::StopEvent>,
    /// Max loop-closure error \[m\].
    pub max_closure: f64,
    /// First time the measured force along n exceeded 1 % of F \[s\] (`None`: never).
    pub first_contact: Option<f64>,
    /// Max |F_n − F| and the mean F_n over the last `steady_window` \[N\]
    /// (∞ and 0 when the run ended before the window: an abnormal stop).
    pub force_steady_error: f64,
    pub force_steady_mean: f64,
    /// Max distance of the plate from its start across n, ‖(I − n nᵀ)(p − p₀)‖ \[m\].
    pub max_tangential: f64,
    /// Wall-clock time of the run \[s\].
    pub wall_s: f64,
}

/// Runs a §9 press of the plate's tool (`task`) for `duration` \[s\] at one
/// control tick per physics step, the law of `gains.law` seeing the sensed
/// base angles (through `chain`) and the tool's measured contact force, each
/// tick's sample to `observe` (`ControlFlow::Break` ends the run).
#[allow(clippy::too_many_arguments)]
pub fn run_press_observed(
    model: &Parallel3Rrr,
    opts: ParallelOptions,
    task: &PressTask,
    branches: Branches,
    gains: ParallelGains,
    chain: &Chain,
    duration: f64,
    observe: &mut dyn FnMut(&PressSample) -> std::ops::ControlFlow<()>,
) -> Result<PressRun, SimError> {
    if chain.actuators.len() != 3 {
        return Err(SimError::InvalidOption { name: "hardware chain joints", value: chain.actuators.len() as f64, rule: "must be 3 (the active joints)" });
    }
    let mut world = ParallelWorld::new(model, opts, &task.start, &Vector3::zeros(), branches)?;
    world.set_plate_tool(task.tool_radius, task.tool_offset, task.tool)?;
    for (pose, half, mat) in &task.boxes {
        world.add_static_box(pose, half, *mat)?;
    }
    let mut rig = Rig::new(world, chain.actuators.clone(), chain.sensors.clone(), Some(task.force_sensor.clone()), chain.maintenance.clone(), 1)?;
    let n = (duration / opts.dt).round() as usize;
    let start = std::time::Instant::now();
    let mut lp = PressLoop {
        wrench_sensed: nalgebra::Vector6::zeros(),
        model,
        task,
        branches,
        law: LAWS.build(gains.law, &gains)?,
        dt: opts.dt,
        duration,
        theta_start: model.ik(&task.start, branches).map_err(model_err("3-RRR IK of the start pose"))?,
        fk_prev: task.start,
        force_ref: 0.0,
        steady_sum: (0.0, 0),
        run: PressRun { max_closure: 0.0, first_contact: None, force_steady_error: 0.0, force_steady_mean: 0.0, max_tangential: 0.0, wall_s: 0.0, stops: Vec::new() },
    };
    super::run(&mut lp, &mut rig, &chain.adapter, n, &|e| e, observe)?;
    let (sum, count) = lp.steady_sum;
    lp.run.force_steady_mean = if count > 0 { sum / count as f64 } else { 0.0 };
    if count == 0 {
        // The run ended before its steady window (an abnormal stop): no steady force to pass.
        lp.run.force_steady_error = f64::INFINITY;
    }
    lp.run.wall_s = start.elapsed().as_secs_f64();
    lp.run.stops = rig.events().to_vec();
    Ok(lp.run)
}

/// The press law call and record for [`super::run`].
struct PressLoop<'a> {
    model: &'a Parallel3Rrr,
    task: &'a PressTask,
    branches: Branches,
    law: Box<dyn PlateLaw>,
    dt: f64,
    duration: f64,
    /// IK of the start pose (the joint reference of position laws) \[rad\].
    theta_start: [f64; 3],
    /// FK of the last sensed angles (the seed of the next).
    fk_prev: PlanarPose,
    /// This tick's force reference \[N\], and the force sensor's reading
    /// after the last tick ([f; m] in plate axes).
    force_ref: f64,
    wrench_sensed: nalgebra::Vector6<f64>,
    /// Sum and count of F_n over the steady window.
    steady_sum: (f64, usize),
    run: PressRun,
}

impl super::ClosedLoop for PressLoop<'_> {
    type Plant = ParallelWorld;
    type Sample = PressSample;
    type Error = SimError;

    /// The encoders, and the tool's force sensor.
    fn sense(&mut self, rig: &Rig<ParallelWorld>, t: f64, sensed: &mut SensedState) -> Result<(), SimError> {
        Chain::sense(rig, t, sensed);
        self.wrench_sensed = rig.readings().wrench;
        Ok(())
    }

    fn control(&mut self, t: f64, sensed: &SensedState, _: &mut ParallelWorld, tau: &mut [f64]) -> Result<(), SimError> {
        let (model, task) = (self.model, self.task);
        let theta = [sensed.q[0], sensed.q[1], sensed.q[2]];
        let estimate = model.fk_tracking(&theta, &self.fk_prev).map_err(model_err("3-RRR FK of the sensed angles"))?;
        self.fk_prev = estimate;
        let jacobian = model.jacobian(&theta, &estimate).map_err(model_err("3-RRR Jacobian"))?;
        let estimate_velocity = jacobian * Vector3::new(sensed.qd[0], sensed.qd[1], sensed.qd[2]);
        // The sensed force and the tool point in Σ0, by the estimated plate angle.
        let rot = nalgebra::Rotation2::new(estimate.phi);
        let measured = task.normal.dot(&(rot * Vector2::new(self.wrench_sensed[0], self.wrench_sensed[1])));
        self.force_ref = task.force * (t / task.force_ramp).min(1.0);
        let tool = rot * task.tool_offset;
        let contact = PlateContact { normal: task.normal, force: self.force_ref, measured, estimate, estimate_velocity, jacobian, tool };
        let target = PlateTarget {
            model,
            branches: self.branches,
            pose: task.start,
            velocity: Vector3::zeros(),
            acceleration: Vector3::zeros(),
            theta: self.theta_start,
            theta_rate: Vector3::zeros(),
            contact: Some(contact),
        };
        self.law.torques(&target, sensed, tau)
    }

    fn record(&mut self, t: f64, _: &SensedState, tau: &[f64], rig: &Rig<ParallelWorld>, _: Option<&StopEvent>) -> Result<PressSample, SimError> {
        let (w, task) = (&rig.world, self.task);
        let (plate, wrench, closure) = (w.plate_pose(), w.plate_contact_wrench(), w.closure_error());
        let force = task.normal.dot(&wrench.xy());
        let t_end = t + self.dt;
        let run = &mut self.run;
        if run.first_contact.is_none() && force > 0.01 * task.force {
            run.first_contact = Some(t_end);
        }
        if t_end >= self.duration - task.steady_window - 0.5 * self.dt {
            run.force_steady_error = run.force_steady_error.max((force - task.force).abs());
            self.steady_sum = (self.steady_sum.0 + force, self.steady_sum.1 + 1);
        }
        let d = plate.position() - task.start.position();
        run.max_tangential = run.max_tangential.max((d - task.normal * task.normal.dot(&d)).norm());
        run.max_closure = run.max_closure.max(closure);
        Ok(PressSample { t: t_end, plate, theta: w.active_angles(), tau: [tau[0], tau[1], tau[2]], force_ref: self.force_ref, force, wrench, closure, drives_on: rig.readings().drives_on })
    }
}
