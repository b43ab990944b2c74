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

use mechanics::control::SensedState;
use mechanics::parallel::{Branches, Parallel3Rrr, PlanarPose};
use nalgebra::{Matrix3, Vector2, Vector3};
use sim::parallel::{ParallelOptions, ParallelWorld};
use sim::{Rig, SimError, StopEvent};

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
}

/// A §7.1 law of the 3-RRR: the three base-joint torques [N·m] from the
/// sensed base angles and rates (`sensed`) and the tick's [`PlateTarget`].
pub trait PlateLaw: Send {
    /// The torques of this tick into `tau` (3 entries).
    fn torques(&mut self, target: &PlateTarget<'_>, sensed: &SensedState, tau: &mut [f64]) -> Result<(), SimError>;
}

/// The 3-RRR's laws (`[controller] kind` of a `parallel_3rrr` scene).
pub static LAWS: Laws<dyn PlateLaw, ParallelGains> = Laws::new(&[super::laws::parallel_ik_joint_pd::ENTRY, super::laws::parallel_computed_torque::ENTRY]);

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
}

/// Summary of a closed-loop run.
#[derive(Debug, Clone, PartialEq)]
pub struct ParallelRun {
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
        },
    };
    super::run(&mut lp, &mut rig, &chain.adapter, n, &|e| e, observe)?;
    lp.run.wall_s = start.elapsed().as_secs_f64();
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
        let target = PlateTarget { model, branches: self.branches, pose: pd, velocity: vd, acceleration: ad, theta: theta_d, theta_rate: thd_d };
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
        Ok(ParallelSample { t: t + self.dt, reference: pr, plate, fk, theta, tau, applied, sensed, closure })
    }
}
