//! §7.3 + §9 the wire body's figure-eight loop on its twin
//! ([`sim::wire::WireWorld`]), per physics step: sense (the four winches'
//! wire lengths and rates through the `[hardware]` encoders,
//! [`crate::hardware::Chain`]; the body pose by the model's forward
//! kinematics of the sensed lengths, its velocity from the sensed rates) →
//! control → actuate (D/A and driver amplifiers: a winch's "torque" is its
//! wire tension \[N\], the drum radius folded into the driver gain) → step,
//! the last three the one tick function `sim::Rig::tick_observed` on the
//! [`sim::Plant`] of the wire body. The law is one of [`LAWS`]
//! ([`WireLaw`], `scenes/src/loops/laws/`): `tension_distribution`, the
//! commanded body acceleration a = ẍ_d + Kp (x_d − x) + Kd (ẋ_d − ẋ) and the
//! model's tension distribution at the sensed pose (every tension in
//! [t_min, t_max]). The reference is checked before the
//! run: every sampled pose with its feedforward wrench must be
//! wrench-feasible, else the run is refused with the model's message naming
//! the pose.

use mechanics::parallel::PlanarPose;
use mechanics::wire::{TensionObjective, WireMechanism};
use nalgebra::{Vector2, Vector3};
use mechanics::control::SensedState;
use sim::wire::WireWorld;
use sim::{Rig, SimError, StopEvent};

use super::Laws;
use crate::hardware::Chain;

/// Figure-eight (lemniscate of Gerono) reference of the body:
/// x = cₓ + a sin ωt, y = c_y + b sin 2ωt, φ = φ₀ [m, rad].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FigureEight {
    /// Centre \[m\].
    pub centre: Vector2<f64>,
    /// Half width a \[m\].
    pub a: f64,
    /// Half height b \[m\].
    pub b: f64,
    /// Angular rate ω [rad/s] (period 2π/ω).
    pub omega: f64,
    /// Body angle φ₀ \[rad\].
    pub phi: f64,
}

impl FigureEight {
    /// Pose, velocity and acceleration at time t \[s\].
    pub fn at(&self, t: f64) -> (PlanarPose, Vector3<f64>, Vector3<f64>) {
        let w = self.omega;
        let (s1, c1) = (w * t).sin_cos();
        let (s2, c2) = (2.0 * w * t).sin_cos();
        (
            PlanarPose::new(self.centre.x + self.a * s1, self.centre.y + self.b * s2, self.phi),
            Vector3::new(self.a * w * c1, 2.0 * self.b * w * c2, 0.0),
            Vector3::new(-self.a * w * w * s1, -4.0 * self.b * w * w * s2, 0.0),
        )
    }
}

/// The wire body's law, its pose PD gains and tension objective.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WireGains {
    /// Proportional gain on (x, y, φ) [s⁻²] (a commanded acceleration per unit error).
    pub kp: f64,
    /// Derivative gain [s⁻¹].
    pub kd: f64,
    /// Tension distribution objective.
    pub objective: TensionObjective,
    /// The law, a name in [`LAWS`] (`tension_distribution`, the only one so far).
    pub law: &'static str,
}

/// What a wire-body law sees at one tick: the reference and the body's
/// state as the law estimates it from the sensed wire lengths and rates.
pub struct BodyTarget<'a> {
    /// The mechanism.
    pub model: &'a WireMechanism,
    /// Reference pose x_d = (x, y, φ) [m, rad], velocity ẋ_d and acceleration ẍ_d, Σ0.
    pub pose: PlanarPose,
    pub velocity: Vector3<f64>,
    pub acceleration: Vector3<f64>,
    /// The estimated pose (forward kinematics of the sensed lengths) and velocity.
    pub estimate: PlanarPose,
    pub estimate_velocity: Vector3<f64>,
    /// Time \[s\] (for error messages).
    pub t: f64,
}

/// A §7.3 law of the wire body: the four wire tensions \[N\] of one tick.
pub trait WireLaw: Send {
    /// The tensions of this tick into `tensions` (4 entries).
    fn tensions(&mut self, target: &BodyTarget<'_>, tensions: &mut [f64]) -> Result<(), SimError>;
}

/// The wire body's laws (`[controller] kind` of a `wire_planar_4` scene).
pub static LAWS: Laws<dyn WireLaw, WireGains> = Laws::new(&[super::laws::tension_distribution::ENTRY]);

/// One logged tick of [`run_figure_eight`] (state at the end of the step).
#[derive(Debug, Clone, PartialEq)]
pub struct WireSample {
    /// Time \[s\].
    pub t: f64,
    /// Reference pose.
    pub reference: PlanarPose,
    /// Measured pose.
    pub pose: PlanarPose,
    /// The pose the controller saw: forward kinematics of the sensed wire lengths.
    pub sensed: PlanarPose,
    /// Commanded tensions \[N\].
    pub commanded: Vec<f64>,
    /// Applied tensions \[N\]: the drivers' output, max(·, 0) (a wire only pulls).
    pub applied: Vec<f64>,
    /// Simulated wire lengths \[m\].
    pub lengths: Vec<f64>,
    /// Whether the drivers are on after the step (false from the step whose
    /// check fired an abnormal stop of `[safety]` on: the law's output is no
    /// longer applied).
    pub drives_on: bool,
}

/// Summary of a wire closed-loop run.
#[derive(Debug, Clone, PartialEq)]
pub struct WireRun {
    /// The abnormal stops of `[safety]` (the run ends [`super::STOP_COAST`] after the first).
    pub stops: Vec<sim::StopEvent>,
    /// Every tick ([`run_figure_eight`]; empty from [`run_figure_eight_observed`]).
    pub samples: Vec<WireSample>,
    /// Smallest commanded tension over the run \[N\].
    pub min_commanded: f64,
    /// Smallest applied tension over the run \[N\].
    pub min_applied: f64,
    /// Max position tracking error \[m\].
    pub max_tracking: f64,
    /// Max angle tracking error \[rad\].
    pub max_tracking_phi: f64,
    /// Max out-of-plane deviation (|z| \[m\], tilt \[rad\]).
    pub max_out_of_plane: (f64, f64),
}

/// Refuses a reference that leaves the wrench-feasible workspace: every tick's
/// pose with its feedforward wrench w_g − M ẍ_d must admit tensions in
/// [t_min, t_max]. The error ([`SimError::Model`]) carries the model's message,
/// which names the pose, and the time of the first offending tick.
pub fn check_reference(model: &WireMechanism, reference: &FigureEight, dt: f64, duration: f64) -> Result<(), SimError> {
    let n = (duration / dt).round() as usize;
    for k in 0..=n {
        let t = k as f64 * dt;
        let (p, _, a) = reference.at(t);
        let w = feedforward_wrench(model, &a);
        if let Err(e) = model.tensions(&p, &w, TensionObjective::MinNorm) {
            return Err(SimError::Model { what: "wire reference refused before the run", reason: format!("at t = {t:.3} s: {e}") });
        }
    }
    Ok(())
}

pub(crate) fn feedforward_wrench(model: &WireMechanism, acc: &Vector3<f64>) -> Vector3<f64> {
    let m = Vector3::new(model.mass(), model.mass(), model.inertia());
    model.gravity_wrench() - m.component_mul(acc)
}

/// Runs the closed loop (module doc) for `duration` \[s\], one control tick per
/// physics step of `dt` \[s\], starting on the reference at t = 0, through the
/// hardware `chain` of the winches (one joint per wire, its variable the wire
/// length \[m\]; `Hardware::default().build(path, 4)` for ideal parts). The
/// reference is checked first ([`check_reference`]).
pub fn run_figure_eight(model: &WireMechanism, reference: &FigureEight, gains: WireGains, chain: &Chain, dt: f64, duration: f64) -> Result<WireRun, SimError> {
    let mut samples = Vec::new();
    let mut run = run_figure_eight_observed(model, reference, gains, chain, dt, duration, &mut |s| {
        samples.push(s.clone());
        std::ops::ControlFlow::Continue(())
    })?;
    run.samples = samples;
    Ok(run)
}

/// [`run_figure_eight`] without keeping the samples: each tick's sample goes to
/// `observe` as it is made (`run.samples` stays empty), so memory does not
/// grow with `duration`; `ControlFlow::Break` ends the run after that tick
/// (e.g. the caller found a divergence), returning the figures so far.
pub fn run_figure_eight_observed(model: &WireMechanism, reference: &FigureEight, gains: WireGains, chain: &Chain, dt: f64, duration: f64,
    observe: &mut dyn FnMut(&WireSample) -> std::ops::ControlFlow<()>,
) -> Result<WireRun, SimError> {
    let m = model.num_wires();
    if chain.actuators.len() != m {
        return Err(SimError::InvalidOption { name: "hardware chain joints", value: chain.actuators.len() as f64, rule: "must be one per wire (the winches)" });
    }
    check_reference(model, reference, dt, duration)?;
    let (p0, v0, _) = reference.at(0.0);
    let mut rig = chain.rig(WireWorld::new(model, dt, &p0, &v0)?)?;
    let n = (duration / dt).round() as usize;
    let mut lp = WireLoop {
        model,
        reference,
        law: LAWS.build(gains.law, &gains)?,
        dt,
        estimate: p0,
        run: WireRun {
            samples: Vec::new(),
            min_commanded: f64::INFINITY,
            min_applied: f64::INFINITY,
            max_tracking: 0.0,
            max_tracking_phi: 0.0,
            max_out_of_plane: (0.0, 0.0),
            stops: Vec::new(),
        },
    };
    super::run(&mut lp, &mut rig, &chain.adapter, n, &|e| e, observe)?;
    lp.run.stops = rig.events().to_vec();
    Ok(lp.run)
}

/// The figure-eight law and record (module doc) for [`super::run`].
struct WireLoop<'a> {
    model: &'a WireMechanism,
    reference: &'a FigureEight,
    law: Box<dyn WireLaw>,
    dt: f64,
    /// The pose the law sees: FK of the sensed lengths, seeded by the last one.
    estimate: PlanarPose,
    run: WireRun,
}

fn fk_err(t: f64) -> impl Fn(mechanics::wire::WireError) -> SimError {
    move |e| SimError::Model { what: "wire forward kinematics of the sensed lengths", reason: format!("at t = {t:.3} s: {e}") }
}

impl super::ClosedLoop for WireLoop<'_> {
    type Plant = WireWorld;
    type Sample = WireSample;
    type Error = SimError;

    fn control(&mut self, t: f64, sensed: &SensedState, _: &mut WireWorld, tau: &mut [f64]) -> Result<(), SimError> {
        let model = self.model;
        let (pd, vd, ad) = self.reference.at(t);
        // The pose and velocity the law sees come from the sensed winches.
        self.estimate = model.forward_kinematics(&sensed.q, &self.estimate).map_err(fk_err(t))?;
        let vel = model.pose_rates(&self.estimate, &sensed.qd).map_err(fk_err(t))?;
        let target = BodyTarget { model, pose: pd, velocity: vd, acceleration: ad, estimate: self.estimate, estimate_velocity: vel, t };
        self.law.tensions(&target, tau)
    }

    fn record(&mut self, t: f64, _: &SensedState, tau: &[f64], rig: &Rig<WireWorld>, _: Option<&StopEvent>) -> Result<WireSample, SimError> {
        let w = &rig.world;
        let (pr, _, _) = self.reference.at(t + self.dt);
        let pose = w.pose();
        let oop = w.out_of_plane();
        let run = &mut self.run;
        run.min_commanded = tau.iter().copied().fold(run.min_commanded, f64::min);
        run.min_applied = w.applied_tensions().iter().copied().fold(run.min_applied, f64::min);
        run.max_tracking = run.max_tracking.max((pose.position() - pr.position()).norm());
        run.max_tracking_phi = run.max_tracking_phi.max((pose.phi - pr.phi).abs());
        run.max_out_of_plane = (run.max_out_of_plane.0.max(oop.0), run.max_out_of_plane.1.max(oop.1));
        Ok(WireSample {
            t: t + self.dt,
            reference: pr,
            pose,
            sensed: self.estimate,
            commanded: tau.to_vec(),
            applied: w.applied_tensions().to_vec(),
            lengths: w.wire_lengths(),
            drives_on: rig.readings().drives_on,
        })
    }
}
