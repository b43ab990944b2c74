//! §7.2 + §9 d/e the two-finger gripper's grasp-and-lift loop on its twin
//! ([`sim::gripper::GripperWorld`]): close → squeeze → lift → hold.
//! See [`run_lift`]. The four finger joints are sensed and driven through
//! the `[hardware]` chain ([`crate::hardware::Chain`]): the law sees the
//! encoders' angles and rates and the fingertips by forward kinematics of
//! them; the object's pose and the fingertip contact forces are read as
//! they are (a camera and tip force sensors, outside the §1 joint chain).
//! The law is one of [`LAWS`] ([`GripperLaw`], `scenes/src/loops/laws/`):
//! `grasp_force`, fingertip PD to touch, then force control of the contact
//! forces for the object's commanded wrench. The per-tick loop allocates
//! nothing (except once, to keep the solver's error at the first infeasible
//! tick).

use mechanics::control::SensedState;
use mechanics::hand::{HandError, TwoFingerHand};
use mechanics::parallel::{Branch, PlanarPose};
use mechanics::trajectory::quintic_blend;
use nalgebra::{Matrix2, Vector2, Vector3, Vector4};
use sim::gripper::{nominal_grasp_round_tips, GripperOptions, GripperWorld};
use sim::{Rig, SimError, StopEvent};

use super::Laws;
use crate::hardware::Chain;

/// The grasp-and-lift plan of [`run_lift`] (§7.2): times \[s\], distances \[m\], forces \[N\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LiftPlan {
    /// Object centre resting on the pedestal at t = 0 \[m\].
    pub object_start: Vector2<f64>,
    /// Gap between each open fingertip and the object surface at t = 0 \[m\].
    pub open_gap: f64,
    /// Duration of the close phase (fingertips approach on a quintic, position control) \[s\].
    pub close_time: f64,
    /// Normal force with which the close phase ends pressing \[N\].
    pub touch_force: f64,
    /// Duration of the squeeze phase (force control; normal force ramps from
    /// `touch_force` to `squeeze_force` and the fingers take over the weight) \[s\].
    pub squeeze_time: f64,
    /// Regulated squeeze: the minimum normal force f_min of the grasp-force
    /// solver during lift and hold \[N\] (sets the internal force).
    pub squeeze_force: f64,
    /// Lift height along +y \[m\].
    pub lift_height: f64,
    /// Duration of the lift (quintic rest-to-rest) \[s\].
    pub lift_time: f64,
    /// Duration of the hold \[s\].
    pub hold_time: f64,
}

impl Default for LiftPlan {
    /// Object at (0, 0.07) m on the pedestal, tips 15 mm open, close 0.6 s
    /// ending at 0.3 N, squeeze 0.5 s to 1.5 N, lift 5 cm in 1.5 s, hold 5.5 s
    /// (a harder squeeze makes rapier's contacts creep more during the lift:
    /// sliding over lift + hold 0.79 mm at 1.5 N, 1.05 mm at 2 N, 1.6 mm at 3 N).
    fn default() -> Self {
        LiftPlan {
            object_start: Vector2::new(0.0, 0.07),
            open_gap: 0.015,
            close_time: 0.6,
            touch_force: 0.3,
            squeeze_time: 0.5,
            squeeze_force: 1.5,
            lift_height: 0.05,
            lift_time: 1.5,
            hold_time: 5.5,
        }
    }
}

impl LiftPlan {
    /// Start of the lift \[s\].
    pub fn lift_start(&self) -> f64 {
        self.close_time + self.squeeze_time
    }
    /// Start of the hold \[s\].
    pub fn hold_start(&self) -> f64 {
        self.lift_start() + self.lift_time
    }
    /// Total duration \[s\].
    pub fn duration(&self) -> f64 {
        self.hold_start() + self.hold_time
    }

    /// Checks the plan against `model` before a run: times and forces finite
    /// and > 0, touch ≤ squeeze ≤ the finger strength f_max (the grasp
    /// solver's normal-force interval [f_min, f_max] must not be empty).
    pub fn validate(&self, model: &TwoFingerHand) -> Result<(), SimError> {
        let positive = [
            ("plan.open_gap", self.open_gap),
            ("plan.close_time", self.close_time),
            ("plan.touch_force", self.touch_force),
            ("plan.squeeze_time", self.squeeze_time),
            ("plan.squeeze_force", self.squeeze_force),
            ("plan.lift_height", self.lift_height),
            ("plan.lift_time", self.lift_time),
            ("plan.hold_time", self.hold_time),
        ];
        for (name, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(SimError::InvalidOption { name, value, rule: "must be a finite number > 0" });
            }
        }
        if self.touch_force > self.squeeze_force {
            return Err(SimError::InvalidOption { name: "plan.touch_force", value: self.touch_force, rule: "must be <= plan.squeeze_force" });
        }
        if !(self.squeeze_force <= model.max_normal_force) {
            return Err(SimError::InvalidOption {
                name: "plan.squeeze_force",
                value: self.squeeze_force,
                rule: "must be <= the finger strength max_normal_force",
            });
        }
        Ok(())
    }
    /// Phase at time t \[s\].
    pub fn phase(&self, t: f64) -> GripperPhase {
        if t < self.close_time {
            GripperPhase::Close
        } else if t < self.lift_start() {
            GripperPhase::Squeeze
        } else if t < self.hold_start() {
            GripperPhase::Lift
        } else {
            GripperPhase::Hold
        }
    }
    /// Object reference (position \[m\], velocity [m/s], acceleration [m/s²]) at
    /// time t, lifting from `from` (the measured centre at the lift start).
    pub fn object_reference(&self, t: f64, from: &Vector2<f64>) -> (Vector2<f64>, Vector2<f64>, Vector2<f64>) {
        let tau = ((t - self.lift_start()) / self.lift_time).clamp(0.0, 1.0);
        let (s, ds, dds) = if t <= self.lift_start() { (0.0, 0.0, 0.0) } else { quintic_blend(tau) };
        let h = self.lift_height;
        (
            from + Vector2::new(0.0, h * s),
            Vector2::new(0.0, h * ds / self.lift_time),
            Vector2::new(0.0, h * dds / (self.lift_time * self.lift_time)),
        )
    }
}

/// Phase of the grasp-and-lift loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GripperPhase {
    /// Fingertips approach the object (Cartesian PD on the tips + g(q)).
    Close,
    /// Force control; the squeeze and the carried share of the weight ramp up.
    Squeeze,
    /// Force control with the object on its quintic lift reference.
    Lift,
    /// Force control holding the object at the top.
    Hold,
}

impl GripperPhase {
    /// Index for logs: close 0, squeeze 1, lift 2, hold 3.
    pub fn index(self) -> u8 {
        self as u8
    }
}

/// Gains of the grasp controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GripperGains {
    /// Close phase: fingertip position stiffness [N/m].
    pub tip_kp: f64,
    /// Close phase: fingertip damping [N·s/m].
    pub tip_kd: f64,
    /// Object position loop: commanded acceleration per metre of error [1/s²].
    pub object_kp: f64,
    /// Object velocity loop [1/s].
    pub object_kd: f64,
    /// Object orientation loop [1/s²].
    pub rotation_kp: f64,
    /// Object angular-rate loop [1/s].
    pub rotation_kd: f64,
    /// Damping of the fingertip velocity relative to the object's material
    /// point under it, B [N·s/m] (damps finger motion the object does not share).
    pub contact_damping: f64,
    /// Integral gain of the internal-force loop on the measured internal force [1/s].
    pub internal_ki: f64,
    /// The law, a name in [`LAWS`] (`grasp_force`, the only one so far).
    pub law: &'static str,
}

/// What a gripper law is built from: the hand, its gains, and the
/// fingertip set-points of the close phase (open and touching, Σ0 \[m\]),
/// the object's start \[m\] and the fingers' rigid-body models (their
/// link masses, for g(q), M(q), h).
pub struct GraspSetup {
    pub model: TwoFingerHand,
    pub gains: GripperGains,
    pub object_start: Vector2<f64>,
    pub open_tips: [Vector2<f64>; 2],
    pub touch_tips: [Vector2<f64>; 2],
    pub finger_dynamics: [mechanics::arms::PlanarRr; 2],
}

/// What a gripper law sees at one tick.
pub struct GraspTarget<'a> {
    /// The hand (geometry, friction, object) and the plan.
    pub model: &'a TwoFingerHand,
    pub plan: &'a LiftPlan,
    /// Time and control period \[s\], and the plan's phase at `t`.
    pub t: f64,
    pub dt: f64,
    pub phase: GripperPhase,
    /// Sensed finger joints (finger k's two) [rad, rad/s].
    pub q: [[f64; 2]; 2],
    pub qd: [[f64; 2]; 2],
    /// The object's pose [m, rad] and velocity (ẋ, ẏ, φ̇) from its tracker, Σ0.
    pub object: PlanarPose,
    pub object_velocity: Vector3<f64>,
    /// Contact forces the tip sensors measured after the last step \[N\], Σ0.
    pub measured: [Vector2<f64>; 2],
    /// The external load on the object the law knows of \[N\], Σ0.
    pub known_load: Vector2<f64>,
    /// Ask the solver why, if this tick's wrench is infeasible (one
    /// allocation; the loop asks at the first infeasible tick only).
    pub explain: bool,
}

/// What a gripper law decided at one tick, for the loop's record.
pub struct GraspCommand {
    /// Object reference position \[m\] and angle \[rad\]; where the lift started \[m\].
    pub o_ref: Vector2<f64>,
    pub phi_ref: f64,
    pub lift_from: Vector2<f64>,
    /// Predicted and commanded contact forces \[N\] (NaN / zero while closing).
    pub predicted: [Vector2<f64>; 2],
    pub commanded: [Vector2<f64>; 2],
    /// Internal force: the solver's λ* and the measured f · e \[N\].
    pub internal_desired: f64,
    pub internal_measured: f64,
    /// Whether the grasp-force problem was feasible, and the solver's error
    /// when it was not and `explain` was asked.
    pub feasible: bool,
    pub infeasible: Option<HandError>,
}

/// A §7.2 law of the two-finger gripper: the four finger torques [N·m]
/// (finger 1's two, then finger 2's) of one tick.
pub trait GripperLaw: Send {
    /// The torques of this tick into `tau` (4 entries).
    fn torques(&mut self, target: &GraspTarget<'_>, tau: &mut [f64]) -> Result<GraspCommand, SimError>;
}

/// The gripper's laws (`[controller] kind` of a `hand_two_finger` scene).
pub static LAWS: Laws<dyn GripperLaw, GraspSetup> = Laws::new(&[super::laws::grasp_force::ENTRY]);

impl Default for GripperGains {
    /// Tips 400 N/m, 4 N·s/m; object 400/s², 40/s; rotation 400/s², 40/s;
    /// contact damping 2 N·s/m; internal force ki 20/s.
    fn default() -> Self {
        GripperGains {
            tip_kp: 400.0,
            tip_kd: 4.0,
            object_kp: 400.0,
            object_kd: 40.0,
            rotation_kp: 400.0,
            rotation_kd: 40.0,
            contact_damping: 2.0,
            internal_ki: 20.0,
            law: "grasp_force",
        }
    }
}

/// An external force on the object's centre from time `start` \[s\] on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExternalLoad {
    /// Onset \[s\].
    pub start: f64,
    /// Force \[N\], Σ0.
    pub force: Vector2<f64>,
    /// Whether the controller knows it (adds it to the external wrench it asks the solver to resist).
    pub known: bool,
}

/// One logged tick of [`run_lift`]. Commands and predictions are those of the
/// tick (evaluated at the step start); measurements are read after the step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GripperSample {
    /// Time at the end of the step \[s\].
    pub t: f64,
    /// Phase of the tick.
    pub phase: GripperPhase,
    /// Object reference pose (x, y, φ).
    pub reference: PlanarPose,
    /// Measured object pose.
    pub object: PlanarPose,
    /// Measured finger joint angles [[q1, q2]; 2] \[rad\].
    pub q: [[f64; 2]; 2],
    /// Measured fingertip centres \[m\].
    pub tips: [Vector2<f64>; 2],
    /// Contact points cₖ on the rim (from the measured grasp) \[m\].
    pub contacts: [Vector2<f64>; 2],
    /// Contact normals nₖ (into the object).
    pub normals: [Vector2<f64>; 2],
    /// Measured contact forces on the object \[N\] (Σ0).
    pub measured: [Vector2<f64>; 2],
    /// Measured normal components \[N\].
    pub measured_normal: [f64; 2],
    /// Measured tangential components \[N\].
    pub measured_tangential: [f64; 2],
    /// Analytic grasp forces for the tick's grasp and wrench
    /// ([`TwoFingerHand::grasp_forces_exact`]); NaN when infeasible or not in force control \[N\].
    pub predicted: [Vector2<f64>; 2],
    /// Predicted normal components \[N\] (NaN as above).
    pub predicted_normal: [f64; 2],
    /// Predicted tangential components \[N\] (NaN as above).
    pub predicted_tangential: [f64; 2],
    /// Commanded contact forces (prediction + internal-force correction, or best effort) \[N\].
    pub commanded: [Vector2<f64>; 2],
    /// Desired internal force λ* (solver) \[N\].
    pub internal_desired: f64,
    /// Measured internal force f_meas · e \[N\].
    pub internal_measured: f64,
    /// Joint torques the law commanded [N·m] (finger 1's two, then finger 2's).
    pub tau: Vector4<f64>,
    /// Joint torques the drivers applied after the D/A [N·m] (= `tau` with ideal parts).
    pub applied: Vector4<f64>,
    /// Force of the pedestal on the object \[N\].
    pub pedestal: Vector2<f64>,
    /// Slip since the lift start \[m\]: max over k of the displacement of the
    /// object's material point that was at contact k, relative to fingertip k's centre
    /// (0 before the lift).
    pub slip: f64,
    /// Sliding since the lift start \[m\]: max over k of |∫ (v_finger(cₖ) − v_object(cₖ)) · tₖ dt|,
    /// the accumulated relative tangential velocity of the two material points
    /// at contact k — slip proper, without the rolling that [`Self::slip`] includes.
    pub sliding: f64,
    /// Whether the grasp-force problem of the tick was feasible.
    pub feasible: bool,
    /// Whether the drivers are on after the step (false from the step whose
    /// check fired an abnormal stop of `[safety]` on: the law's output is no
    /// longer applied).
    pub drives_on: bool,
}

/// Result of a grasp-and-lift run.
#[derive(Debug, Clone, PartialEq)]
pub struct GripperRun {
    /// The abnormal stops of `[safety]` (the run ends [`super::STOP_COAST`] after the first).
    pub stops: Vec<sim::StopEvent>,
    /// Every tick ([`run_lift`]; empty from [`run_lift_observed`]).
    pub samples: Vec<GripperSample>,
    /// Object rise at the end relative to its start \[m\].
    pub lift: f64,
    /// Max slip over lift and hold \[m\] (see [`GripperSample::slip`]).
    pub max_slip: f64,
    /// Slip accumulated during the hold alone \[m\] (max over the hold of the
    /// slip measure re-based at the hold start).
    pub max_slip_hold: f64,
    /// Max sliding over lift and hold \[m\] (see [`GripperSample::sliding`]).
    pub max_sliding: f64,
    /// Max sliding accumulated during the hold alone \[m\].
    pub max_sliding_hold: f64,
    /// Smallest cone margin μ f_n − |f_t| over the hold ticks and both contacts \[N\]
    /// (≥ 0: every measured force inside its cone).
    pub min_cone_margin: f64,
    /// Smallest measured normal force over the hold \[N\].
    pub min_normal_hold: f64,
    /// Max over hold ticks and contacts of |f_meas − f_pred| / |f_pred|.
    pub max_prediction_error: f64,
    /// Max |position − reference| over lift and hold \[m\].
    pub max_tracking: f64,
    /// Max out-of-plane deviation of the object: (|z| \[m\], tilt \[rad\]).
    pub max_out_of_plane: (f64, f64),
    /// Number of force-control ticks whose grasp-force problem was infeasible.
    pub infeasible_ticks: usize,
    /// The solver's error at the first infeasible tick, with its time \[s\].
    pub first_infeasible: Option<(f64, HandError)>,
    /// Wall-clock time of the run \[s\].
    pub wall_s: f64,
}

/// Runs the grasp-and-lift closed loop (module doc) with one control tick per
/// physics step:
/// 1. **close** ([`LiftPlan::close_time`]): fingertip targets move on a
///    quintic from `open_gap` outside the object to `touch_force / tip_kp` inside
///    its surface, τ = Jᵀ(Kp (p_d − p) + Kd (ṗ_d − ṗ)) + g(q);
/// 2. **squeeze**: force control (module doc) with f_min ramping from
///    `touch_force` to `squeeze_force` and the carried share s of the weight
///    ramping 0 → 1 (w = s m g), no object position loop (the pedestal holds it);
/// 3. **lift**: the object follows a quintic `lift_height` up from where it was
///    at the lift start, w = m g + load − M a_cmd;
/// 4. **hold** for `hold_time`.
///
/// When the wrench is infeasible the fingers apply
/// [`TwoFingerHand::grasp_forces_best_effort`] and the tick is counted; the first
/// solver error is kept. `load` is applied to the object in the engine (and
/// known to the controller if `load.known`). The finger joints (finger 1's
/// two, then finger 2's) go through `chain` (`Hardware::default().build(path, 4)`
/// for ideal parts).
pub fn run_lift(
    model: &TwoFingerHand,
    opts: GripperOptions,
    plan: &LiftPlan,
    gains: GripperGains,
    load: Option<ExternalLoad>,
    chain: &Chain,
) -> Result<GripperRun, SimError> {
    let mut samples = Vec::new();
    let mut run = run_lift_observed(model, opts, plan, gains, load, chain, &mut |s| {
        samples.push(*s);
        std::ops::ControlFlow::Continue(())
    })?;
    run.samples = samples;
    Ok(run)
}

/// [`run_lift`] without keeping the samples: each tick's sample goes to
/// `observe` as it is made (`run.samples` stays empty), so memory does not
/// grow with `duration`; `ControlFlow::Break` ends the run after that tick
/// (e.g. the caller found a divergence), returning the figures so far.
pub fn run_lift_observed(
    model: &TwoFingerHand,
    opts: GripperOptions,
    plan: &LiftPlan,
    gains: GripperGains,
    load: Option<ExternalLoad>,
    chain: &Chain,
    observe: &mut dyn FnMut(&GripperSample) -> std::ops::ControlFlow<()>,
) -> Result<GripperRun, SimError> {
    if chain.actuators.len() != 4 {
        return Err(SimError::InvalidOption { name: "hardware chain joints", value: chain.actuators.len() as f64, rule: "must be 4 (two per finger)" });
    }
    plan.validate(model)?;
    let rho = opts.tip_radius;
    let r = model.object.radius;
    let o0 = plan.object_start;
    let reach = r + rho;
    let open_tips = [o0 - Vector2::new(reach + plan.open_gap, 0.0), o0 + Vector2::new(reach + plan.open_gap, 0.0)];
    let preload = plan.touch_force / gains.tip_kp;
    let touch_tips = [o0 - Vector2::new(reach - preload, 0.0), o0 + Vector2::new(reach - preload, 0.0)];
    let elbows = [Branch::Plus, Branch::Minus];
    let mut q0 = [[0.0; 2]; 2];
    for k in 0..2 {
        q0[k] = model.fingers[k]
            .ik(&open_tips[k], elbows[k])
            .ok_or(HandError::Unreachable { finger: k, x: open_tips[k].x, y: open_tips[k].y })
            .map_err(model_err("open fingertip pose"))?;
    }
    // The top of the lift must be reachable too (checked before the run).
    nominal_grasp_round_tips(model, o0 + Vector2::new(0.0, plan.lift_height), rho).map_err(model_err("lift target"))?;
    let mut rig = chain.rig(GripperWorld::new(model, opts, o0, q0, true)?)?;
    let dt = opts.dt;
    let n = (plan.duration() / dt).round() as usize;
    let nan2 = Vector2::new(f64::NAN, f64::NAN);
    let setup = GraspSetup {
        model: model.clone(),
        gains,
        object_start: o0,
        open_tips,
        touch_tips,
        finger_dynamics: [opts.finger_dynamics(model, 0), opts.finger_dynamics(model, 1)],
    };
    let mut lp = LiftLoop {
        model,
        plan,
        law: LAWS.build(gains.law, &setup)?,
        load,
        dt,
        lift_from: o0,
        phi_ref: 0.0,
        last_measured: [Vector2::zeros(); 2],
        slip_ref: None,
        slip_hold_ref: None,
        sliding: [0.0; 2],
        sliding_hold: [0.0; 2],
        tick: LiftTick {
            phase: GripperPhase::Close,
            o_ref: o0,
            predicted: [nan2; 2],
            commanded: [Vector2::zeros(); 2],
            internal_desired: f64::NAN,
            internal_measured: f64::NAN,
            feasible: true,
            tau: Vector4::zeros(),
        },
        run: GripperRun {
            samples: Vec::new(),
            lift: 0.0,
            max_slip: 0.0,
            max_slip_hold: 0.0,
            max_sliding: 0.0,
            max_sliding_hold: 0.0,
            min_cone_margin: f64::INFINITY,
            min_normal_hold: f64::INFINITY,
            max_prediction_error: 0.0,
            max_tracking: 0.0,
            max_out_of_plane: (0.0, 0.0),
            infeasible_ticks: 0,
            first_infeasible: None,
            wall_s: 0.0,
            stops: Vec::new(),
        },
    };
    let start = std::time::Instant::now();
    super::run(&mut lp, &mut rig, &chain.adapter, n, &|e| e, observe)?;
    lp.run.lift = rig.world.object_pose().y - o0.y;
    lp.run.stops = rig.events().to_vec();
    lp.run.wall_s = start.elapsed().as_secs_f64();
    Ok(lp.run)
}

pub(crate) fn model_err(what: &'static str) -> impl Fn(HandError) -> SimError {
    move |e| SimError::Model { what, reason: e.to_string() }
}

/// What one tick's law decided, for its record.
struct LiftTick {
    phase: GripperPhase,
    o_ref: Vector2<f64>,
    predicted: [Vector2<f64>; 2],
    commanded: [Vector2<f64>; 2],
    internal_desired: f64,
    internal_measured: f64,
    feasible: bool,
    tau: Vector4<f64>,
}

/// The grasp-and-lift law and record (module doc) for [`super::run`].
struct LiftLoop<'a> {
    model: &'a TwoFingerHand,
    plan: &'a LiftPlan,
    law: Box<dyn GripperLaw>,
    load: Option<ExternalLoad>,
    dt: f64,
    /// Where the lift started and the object angle the law holds (from its last command).
    lift_from: Vector2<f64>,
    phi_ref: f64,
    last_measured: [Vector2<f64>; 2],
    // Slip bookkeeping: object-frame points at the contacts and tip centres at the lift (and hold) start.
    slip_ref: Option<SlipRef>,
    slip_hold_ref: Option<SlipRef>,
    // Signed sliding per contact since the lift start and since the hold start [m].
    sliding: [f64; 2],
    sliding_hold: [f64; 2],
    tick: LiftTick,
    run: GripperRun,
}

impl super::ClosedLoop for LiftLoop<'_> {
    type Plant = GripperWorld;
    type Sample = GripperSample;
    type Error = SimError;

    fn control(&mut self, t: f64, sensed: &SensedState, w: &mut GripperWorld, tau_out: &mut [f64]) -> Result<(), SimError> {
        let phase = self.plan.phase(t);
        // The object by its (ideal) tracker; the load the environment puts on it.
        let loaded = self.load.filter(|l| t >= l.start);
        let target = GraspTarget {
            model: self.model,
            plan: self.plan,
            t,
            dt: self.dt,
            phase,
            q: [[sensed.q[0], sensed.q[1]], [sensed.q[2], sensed.q[3]]],
            qd: [[sensed.qd[0], sensed.qd[1]], [sensed.qd[2], sensed.qd[3]]],
            object: w.object_pose(),
            object_velocity: w.object_velocity(),
            measured: self.last_measured,
            known_load: loaded.filter(|l| l.known).map_or(Vector2::zeros(), |l| l.force),
            explain: self.run.first_infeasible.is_none(),
        };
        let c = self.law.torques(&target, tau_out)?;
        if let Some(i) = tau_out.iter().position(|x| !x.is_finite()) {
            return Err(SimError::Diverged { time: t, what: format!("finger torque τ[{}] = {} is not finite", i + 1, tau_out[i]) });
        }
        if !c.feasible {
            self.run.infeasible_ticks += 1;
            if let (None, Some(err)) = (&self.run.first_infeasible, c.infeasible) {
                self.run.first_infeasible = Some((t, err));
            }
        }
        w.set_object_load(loaded.map_or(Vector2::zeros(), |l| l.force));
        (self.lift_from, self.phi_ref) = (c.lift_from, c.phi_ref);
        let tau = Vector4::new(tau_out[0], tau_out[1], tau_out[2], tau_out[3]);
        let (o_ref, predicted, commanded, feasible) = (c.o_ref, c.predicted, c.commanded, c.feasible);
        self.tick = LiftTick { phase, o_ref, predicted, commanded, internal_desired: c.internal_desired, internal_measured: c.internal_measured, feasible, tau };
        Ok(())
    }

    fn record(&mut self, t: f64, _: &SensedState, _: &[f64], rig: &Rig<GripperWorld>, _: Option<&StopEvent>) -> Result<GripperSample, SimError> {
        let w = &rig.world;
        let (model, plan, dt) = (self.model, self.plan, self.dt);
        let applied = *sim::Plant::applied_efforts(w).first_chunk::<4>().expect("four finger torques");
        // ---- log
        let readings = w.contact_forces();
        let pose = w.object_pose();
        let o = pose.position();
        let tips = w.tip_centres();
        let q = [w.finger_q(0), w.finger_q(1)];
        let g_after = model.grasp_from_tips(o, &tips, q);
        self.last_measured = [readings[0].force, readings[1].force];
        let rot = Matrix2::new(pose.phi.cos(), -pose.phi.sin(), pose.phi.sin(), pose.phi.cos());
        // Object-frame coordinates of the contact points and their offsets from the tip centres.
        let snapshot = || -> SlipRef {
            let inv = rot.transpose();
            let u = [0, 1].map(|f| inv * (g_after.contacts[f].point - o));
            ([0, 1].map(|f| u[f]), [0, 1].map(|f| g_after.contacts[f].point - tips[f]))
        };
        let mut slip = 0.0;
        let lifting = self.tick.phase == GripperPhase::Lift || self.tick.phase == GripperPhase::Hold;
        if lifting {
            let vel = w.object_velocity();
            for f in 0..2 {
                let qdf = w.finger_qd(f);
                let c = g_after.contacts[f].point;
                let rb = c - tips[f];
                let ro = c - o;
                let v_finger = model.fingers[f].jacobian(&q[f]) * Vector2::new(qdf[0], qdf[1]) + (qdf[0] + qdf[1]) * Vector2::new(-rb.y, rb.x);
                let v_object = vel.xy() + vel.z * Vector2::new(-ro.y, ro.x);
                let v_t = (v_finger - v_object).dot(&g_after.contacts[f].tangent()) * dt;
                self.sliding[f] += v_t;
                if self.tick.phase == GripperPhase::Hold {
                    self.sliding_hold[f] += v_t;
                }
            }
            self.run.max_sliding = self.run.max_sliding.max(self.sliding[0].abs().max(self.sliding[1].abs()));
            self.run.max_sliding_hold = self.run.max_sliding_hold.max(self.sliding_hold[0].abs().max(self.sliding_hold[1].abs()));
        }
        if lifting {
            if self.slip_ref.is_none() {
                self.slip_ref = Some(snapshot());
            }
            slip = slip_measure(self.slip_ref.as_ref().expect("set"), &o, &rot, &tips);
            self.run.max_slip = self.run.max_slip.max(slip);
            self.run.max_tracking = self.run.max_tracking.max((o - plan.object_reference(t + dt, &self.lift_from).0).norm());
        }
        if self.tick.phase == GripperPhase::Hold {
            if self.slip_hold_ref.is_none() {
                self.slip_hold_ref = Some(snapshot());
            }
            self.run.max_slip_hold = self.run.max_slip_hold.max(slip_measure(self.slip_hold_ref.as_ref().expect("set"), &o, &rot, &tips));
            for f in 0..2 {
                let rd = &readings[f];
                self.run.min_cone_margin = self.run.min_cone_margin.min(model.mu * rd.normal - rd.tangential.abs());
                self.run.min_normal_hold = self.run.min_normal_hold.min(rd.normal);
                if self.tick.feasible {
                    let pn = self.tick.predicted[f].norm();
                    self.run.max_prediction_error = self.run.max_prediction_error.max((rd.force - self.tick.predicted[f]).norm() / pn.max(1e-12));
                }
            }
        }
        let oop = w.object_out_of_plane();
        self.run.max_out_of_plane = (self.run.max_out_of_plane.0.max(oop.0), self.run.max_out_of_plane.1.max(oop.1));
        let decompose = |v: &Vector2<f64>, f: usize| (v.dot(&g_after.contacts[f].normal), v.dot(&g_after.contacts[f].tangent()));
        let pn = [0, 1].map(|f| if self.tick.feasible && self.tick.predicted[f].x.is_finite() { decompose(&self.tick.predicted[f], f) } else { (f64::NAN, f64::NAN) });
        Ok(GripperSample {
            t: t + dt,
            phase: self.tick.phase,
            reference: PlanarPose::new(self.tick.o_ref.x, self.tick.o_ref.y, self.phi_ref),
            object: pose,
            q,
            tips,
            contacts: [g_after.contacts[0].point, g_after.contacts[1].point],
            normals: [g_after.contacts[0].normal, g_after.contacts[1].normal],
            measured: self.last_measured,
            measured_normal: [readings[0].normal, readings[1].normal],
            measured_tangential: [readings[0].tangential, readings[1].tangential],
            predicted: self.tick.predicted,
            predicted_normal: [pn[0].0, pn[1].0],
            predicted_tangential: [pn[0].1, pn[1].1],
            commanded: self.tick.commanded,
            internal_desired: self.tick.internal_desired,
            internal_measured: self.tick.internal_measured,
            tau: self.tick.tau,
            applied: Vector4::from(applied),
            pedestal: w.pedestal_force(),
            slip,
            sliding: self.sliding[0].abs().max(self.sliding[1].abs()),
            feasible: self.tick.feasible,
            drives_on: rig.readings().drives_on,
        })
    }
}

/// Slip reference: object-frame contact points u_k and offsets d_k = P_k − b_k at the reference instant.
type SlipRef = ([Vector2<f64>; 2], [Vector2<f64>; 2]);

/// Slip measure \[m\]: max over k of |(P_k − b_k) − d_k|, P_k = o + R(φ) u_k the
/// object's material point that was at contact k at the reference instant, b_k
/// the tip centre now — relative sliding (or rolling) of object and fingertip.
fn slip_measure(r: &SlipRef, o: &Vector2<f64>, rot: &Matrix2<f64>, tips: &[Vector2<f64>; 2]) -> f64 {
    (0..2).map(|k| ((o + rot * r.0[k] - tips[k]) - r.1[k]).norm()).fold(0.0, f64::max)
}
