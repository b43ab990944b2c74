//! §8.3 + §9 the 3-RRR with actuated elbows on its circle
//! ([`run_circle_redundant`]): minimum-norm actuation plus an internal-force
//! term, optionally a backlash band ([`sim::actuation::Backlash`]) on one joint.
//! Sense → control → actuate → step, one control tick per physics step:
//! 1. measured link-side joint angles θ, θ̇ (the joint coordinates of the
//!    twin, read through the `[hardware]` encoders of the six joints,
//!    [`crate::hardware::Chain`]; the law uses the three base joints); plate pose x̂ = FK(θ) (tracking mode), rate ẋ̂ = J θ̇ (J = A⁻¹B);
//! 2. the law, one of [`LAWS`] ([`RedundantLaw`], `scenes/src/loops/laws/`):
//!    `redundant_computed_torque`, task-space computed torque with
//!    τ = W⁺ w + N λ, λ from the [`InternalForce`] policy;
//! 3. the six torques go through the chain's D/A and driver amplifiers to
//!    the joints ([`sim::parallel::ParallelWorld::step_all_joints`]), except
//!    that the joint with a backlash band receives the torque its
//!    transmission ([`sim::actuation::Transmission`]) passes on from its
//!    driver: the one tick function `sim::Rig::tick_observed` on
//!    [`sim::actuation::RedundantPlant`].
//!
//! Since W N = 0, the internal term changes no plate wrench: with the same
//! reference, the plate motion is the same up to the compliance of the
//! engine's loop closure. The preload policy keeps the backlash joint's torque
//! of one sign, so the teeth never separate.

use mechanics::control::SensedState;
use mechanics::parallel::{Branches, Parallel3Rrr, PlanarPose};
use nalgebra::Vector3;
use sim::actuation::{Backlash, RedundantPlant};
use sim::parallel::{ParallelOptions, ParallelWorld};
use sim::{Rig, SimError, StopEvent};

use super::parallel::CircleReference;
use super::Laws;
use crate::hardware::Chain;

/// Internal-force policy of the redundant 3-RRR controller (§8.3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum InternalForce {
    /// Minimum-norm actuation only (λ = 0).
    None,
    /// A constant internal-force coordinate λ [N·m] (τ = W⁺w + N λ, N of the current configuration).
    Constant(Vector3<f64>),
    /// Preload: at every tick the smallest λ (along N Nᵀ e_joint) that keeps
    /// joint `joint`'s torque (index in `Torques6`) of sign `sign` with
    /// magnitude ≥ `min_torque` [N·m] (`RedundantActuation::preload`).
    Preload {
        /// Joint index (0..6, order θ₀, α₀, θ₁, α₁, θ₂, α₂).
        joint: usize,
        /// +1 or −1.
        sign: f64,
        /// Minimum magnitude [N·m].
        min_torque: f64,
    },
}

/// The redundant 3-RRR's law and its task-space gains (§8.3 + §9 c).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskGains {
    /// Kp [s⁻²] on (x, y, φ) errors.
    pub kp: f64,
    /// Kd [s⁻¹] on (ẋ, ẏ, φ̇) errors.
    pub kd: f64,
    /// The law, a name in [`LAWS`] (`redundant_computed_torque`, the only one so far).
    pub law: &'static str,
}

/// What a law of the redundant 3-RRR sees at one tick: the plate reference
/// and the plate state the loop estimates from the sensed base joints.
pub struct RedundantTarget<'a> {
    /// The mechanism and the branches the run keeps.
    pub model: &'a Parallel3Rrr,
    pub branches: Branches,
    /// Reference pose x_d [m, rad], velocity ẋ_d and acceleration ẍ_d, Σ0.
    pub pose: PlanarPose,
    pub velocity: Vector3<f64>,
    pub acceleration: Vector3<f64>,
    /// Sensed base angles θ \[rad\]; plate pose x̂ = FK(θ) and rate ẋ̂ = J θ̇.
    pub theta: [f64; 3],
    pub estimate: PlanarPose,
    pub estimate_velocity: Vector3<f64>,
}

/// What a law of the redundant 3-RRR reports of its tick besides the torques.
pub struct RedundantCommand {
    /// The internal-force coordinate λ [N·m] of τ = W⁺w + N λ.
    pub lambda: Vector3<f64>,
    /// |W τ − w|∞, how well the six torques give the plate wrench asked for [N, N·m].
    pub wrench_residual: f64,
}

/// A §8.3 law of the 3-RRR with actuated elbows: the six joint torques [N·m]
/// (order θ₀, α₀, θ₁, α₁, θ₂, α₂) of one tick.
pub trait RedundantLaw: Send {
    /// The torques of this tick into `tau` (6 entries).
    fn torques(&mut self, target: &RedundantTarget<'_>, tau: &mut [f64]) -> Result<RedundantCommand, SimError>;
}

/// The redundant 3-RRR's laws (`[controller] kind` of a
/// `parallel_3rrr_redundant` scene), built from the task gains and the
/// internal-force policy.
pub static LAWS: Laws<dyn RedundantLaw, (TaskGains, InternalForce)> = Laws::new(&[super::laws::redundant_computed_torque::ENTRY]);

/// One tick of [`run_circle_redundant`] (state at the end of the step).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RedundantSample {
    /// Time \[s\].
    pub t: f64,
    /// Reference plate pose.
    pub reference: PlanarPose,
    /// Measured plate pose (engine body).
    pub plate: PlanarPose,
    /// Measured active (base) angles θᵢ \[rad\] after the step.
    pub theta: [f64; 3],
    /// Analytic FK (tracking mode) of `theta` — the model's ghost.
    pub fk: PlanarPose,
    /// Commanded torques τ = W⁺w + Nλ [N·m] (order of `Torques6`).
    pub commanded: [f64; 6],
    /// Torques the links received [N·m] (= commanded except at a backlash joint).
    pub applied: [f64; 6],
    /// Internal-force coordinates λ [N·m].
    pub lambda: [f64; 3],
    /// Motor minus link angle e = θ_m − θ_l at the backlash joint after the step
    /// \[rad\] (teeth apart while |e| ≤ b; 0 without backlash).
    pub backlash_gap: f64,
    /// Whether the drivers are on after the step (false from the step whose
    /// check fired an abnormal stop of `[safety]` on: the law's output is no
    /// longer applied).
    pub drives_on: bool,
}

/// Summary of [`run_circle_redundant`].
#[derive(Debug, Clone, PartialEq)]
pub struct RedundantRun {
    /// The abnormal stops of `[safety]` (the run ends [`super::STOP_COAST`] after the first).
    pub stops: Vec<sim::StopEvent>,
    /// Every tick ([`run_circle_redundant`]; empty from [`run_circle_redundant_observed`]).
    pub samples: Vec<RedundantSample>,
    /// Max plate position tracking error |p − p_d| \[m\] after `settle` s.
    pub max_tracking: f64,
    /// Max plate angle tracking error \[rad\] after `settle` s.
    pub max_tracking_phi: f64,
    /// Max loop-closure error \[m\].
    pub max_closure: f64,
    /// Max |W τ_commanded − w| [N, N·m] (internal term produces no wrench).
    pub max_wrench_residual: f64,
    /// Number of sign changes of the commanded torque at the backlash joint
    /// (or at joint 0 without backlash) after `settle` s.
    pub sign_changes: usize,
    /// Ticks after `settle` s with the backlash teeth apart (|e| ≤ b).
    pub ticks_apart: usize,
}

/// Runs the redundant 3-RRR on `reference` for `duration` \[s\] (module doc):
/// task-space computed torque, τ = W⁺w + Nλ with λ from `internal`, and an
/// optional backlash band. Tracking figures and sign changes are counted after
/// `settle` \[s\]. `chain` is the hardware of the six joints (order of
/// `Torques6`). Errors: invalid options, the model refusing (singular
/// configuration, no assembly), or divergence.
#[allow(clippy::too_many_arguments)]
pub fn run_circle_redundant(
    model: &Parallel3Rrr,
    opts: ParallelOptions,
    reference: &CircleReference,
    branches: Branches,
    gains: TaskGains,
    internal: InternalForce,
    backlash: Option<Backlash>,
    chain: &Chain,
    duration: f64,
    settle: f64,
) -> Result<RedundantRun, SimError> {
    let mut samples = Vec::new();
    let mut run = run_circle_redundant_observed(model, opts, reference, branches, gains, internal, backlash, chain, duration, settle, &mut |s| {
        samples.push(*s);
        std::ops::ControlFlow::Continue(())
    })?;
    run.samples = samples;
    Ok(run)
}

/// [`run_circle_redundant`] without keeping the samples: each tick's sample goes to
/// `observe` as it is made (`run.samples` stays empty), so memory does not
/// grow with `duration`; `ControlFlow::Break` ends the run after that tick
/// (e.g. the caller found a divergence), returning the figures so far.
#[allow(clippy::too_many_arguments)]
pub fn run_circle_redundant_observed(
    model: &Parallel3Rrr,
    opts: ParallelOptions,
    reference: &CircleReference,
    branches: Branches,
    gains: TaskGains,
    internal: InternalForce,
    backlash: Option<Backlash>,
    chain: &Chain,
    duration: f64,
    settle: f64,
    observe: &mut dyn FnMut(&RedundantSample) -> std::ops::ControlFlow<()>,
) -> Result<RedundantRun, SimError> {
    if chain.actuators.len() != 6 {
        return Err(SimError::InvalidOption { name: "hardware chain joints", value: chain.actuators.len() as f64, rule: "must be 6 (base and elbow joints)" });
    }
    if let InternalForce::Preload { joint, .. } = internal {
        if joint >= 6 {
            return Err(SimError::InvalidOption { name: "preload joint", value: joint as f64, rule: "must be < 6" });
        }
    }
    let (p0, v0, _) = reference.at(0.0);
    let mut rig = chain.rig(RedundantPlant::new(ParallelWorld::new(model, opts, &p0, &v0, branches)?, backlash)?)?;
    let n = (duration / opts.dt).round() as usize;
    let mut lp = RedundantLoop {
        model,
        reference,
        branches,
        law: LAWS.build(gains.law, &(gains, internal))?,
        backlash,
        settle,
        dt: opts.dt,
        fk_prev: p0,
        fk_prev_theta: [f64::NAN; 3],
        xh: p0,
        lambda: Vector3::zeros(),
        watch: backlash.map(|b| b.joint).unwrap_or(0),
        last_sign: 0.0,
        run: RedundantRun {
            samples: Vec::new(),
            max_tracking: 0.0,
            max_tracking_phi: 0.0,
            max_closure: 0.0,
            max_wrench_residual: 0.0,
            sign_changes: 0,
            ticks_apart: 0,
            stops: Vec::new(),
        },
    };
    super::run(&mut lp, &mut rig, &chain.adapter, n, &|e| e, observe)?;
    lp.run.stops = rig.events().to_vec();
    Ok(lp.run)
}

pub(crate) fn model_err(what: &'static str) -> impl Fn(String) -> SimError {
    move |reason| SimError::Model { what, reason }
}

/// The redundant 3-RRR law and record (module doc) for [`super::run`].
struct RedundantLoop<'a> {
    model: &'a Parallel3Rrr,
    reference: &'a CircleReference,
    branches: Branches,
    law: Box<dyn RedundantLaw>,
    backlash: Option<Backlash>,
    settle: f64,
    dt: f64,
    /// FK of the true angles after the last step, and those angles.
    fk_prev: PlanarPose,
    fk_prev_theta: [f64; 3],
    /// The plate pose the law estimated this tick.
    xh: PlanarPose,
    /// The internal-force parameter λ of this tick.
    lambda: Vector3<f64>,
    /// The joint whose torque sign is watched (the backlash joint, else 0).
    watch: usize,
    last_sign: f64,
    run: RedundantRun,
}

impl super::ClosedLoop for RedundantLoop<'_> {
    type Plant = RedundantPlant;
    type Sample = RedundantSample;
    type Error = SimError;

    fn control(&mut self, t: f64, sensed: &SensedState, _: &mut RedundantPlant, tau: &mut [f64]) -> Result<(), SimError> {
        let model = self.model;
        let (pd, vd, ad) = self.reference.at(t);
        let theta = [sensed.q[0], sensed.q[2], sensed.q[4]];
        let thd = [sensed.qd[0], sensed.qd[2], sensed.qd[4]];
        // The FK of the true angles was computed after the previous step: reused
        // when the encoders read them exactly, else tracked from it.
        let xh = if theta == self.fk_prev_theta {
            self.fk_prev
        } else {
            model.fk_tracking(&theta, &self.fk_prev).map_err(|e| model_err("3-RRR FK of the measured angles")(e.to_string()))?
        };
        self.xh = xh;
        let jac = model.jacobian(&theta, &xh).map_err(|e| model_err("3-RRR Jacobian")(e.to_string()))?;
        let xdh = jac * Vector3::from(thd);
        let target = RedundantTarget { model, branches: self.branches, pose: pd, velocity: vd, acceleration: ad, theta, estimate: xh, estimate_velocity: xdh };
        let command = self.law.torques(&target, tau)?;
        self.lambda = command.lambda;
        self.run.max_wrench_residual = self.run.max_wrench_residual.max(command.wrench_residual);
        Ok(())
    }

    fn record(&mut self, t: f64, _: &SensedState, tau: &[f64], rig: &Rig<RedundantPlant>, _: Option<&StopEvent>) -> Result<RedundantSample, SimError> {
        let plant = &rig.world;
        let commanded: [f64; 6] = *tau.first_chunk::<6>().expect("six joint torques");
        // The drivers' torques, the backlash joint's through its transmission.
        let applied = *sim::Plant::applied_efforts(plant).first_chunk::<6>().expect("six joint torques");
        let gap = plant.backlash_gap().unwrap_or(0.0);
        let run = &mut self.run;
        if let Some(b) = self.backlash {
            if t >= self.settle && gap.abs() <= b.band {
                run.ticks_apart += 1;
            }
        }
        let w = &plant.world;
        let (pr, _, _) = self.reference.at(t + self.dt);
        let plate = w.plate_pose();
        let theta_after = w.active_angles();
        let fk_after = self.model.fk_tracking(&theta_after, &self.xh).map_err(|e| model_err("3-RRR FK of the measured angles")(e.to_string()))?;
        self.fk_prev = fk_after;
        self.fk_prev_theta = theta_after;
        run.max_closure = run.max_closure.max(w.closure_error());
        if t >= self.settle {
            run.max_tracking = run.max_tracking.max((plate.position() - pr.position()).norm());
            run.max_tracking_phi = run.max_tracking_phi.max(mechanics::parallel::wrap_angle(plate.phi - pr.phi).abs());
            let s = commanded[self.watch].signum();
            if self.last_sign != 0.0 && s != self.last_sign {
                run.sign_changes += 1;
            }
            self.last_sign = s;
        }
        Ok(RedundantSample {
            t: t + self.dt,
            reference: pr,
            plate,
            theta: theta_after,
            fk: fk_after,
            commanded,
            applied,
            lambda: self.lambda.into(),
            backlash_gap: gap,
            drives_on: rig.readings().drives_on,
        })
    }
}

