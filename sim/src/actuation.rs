//! §8.3 actuation redundancy in the physics twins: the 3-RRR with actuated
//! elbows on its circle (minimum-norm actuation plus an internal-force term,
//! optionally a backlash band on one joint), and a small-push stiffness
//! measurement of the wire body at fixed commanded tensions.
//!
//! # Redundant 3-RRR loop ([`run_circle_redundant`])
//! Sense → control → actuate → step, one control tick per physics step:
//! 1. measured link-side joint angles θ, θ̇ (the joint coordinates of the
//!    twin); plate pose x̂ = FK(θ) (tracking mode), rate ẋ̂ = J θ̇ (J = A⁻¹B);
//! 2. task-space computed torque: a = ẍ_d + Kp (x_d − x̂) + Kd (ẋ_d − ẋ̂), the
//!    plate-space generalised force w = T_θᵀ τₐ with τₐ =
//!    `Parallel3Rrr::inverse_dynamics(x̂, ẋ̂, a)`, then τ = W⁺ w + N λ
//!    (`mechanics::actuation::RedundantActuation` at (θ, x̂)), λ from the
//!    [`InternalForce`] policy;
//! 3. the six torques go to the joints
//!    ([`crate::parallel::ParallelWorld::step_all_joints`]), except that the
//!    joint with a [`Backlash`] receives the torque its transmission passes on.
//!
//! Since W N = 0, the internal term changes no plate wrench: with the same
//! reference, the plate motion is the same up to the compliance of the
//! engine's loop closure.
//!
//! # Backlash model ([`Backlash`])
//! The afflicted joint is driven by a motor with its own coordinate θ_m
//! (rotor inertia J_m [kg·m²] reflected to the joint, integrated here by
//! semi-implicit Euler in `substeps` sub-steps per physics step, the link held
//! on a constant-rate path over the step) coupled to the link coordinate θ_l
//! through a dead band of half-width b \[rad\]: with e = θ_m − θ_l,
//!
//! τ_tr = k (e − b sign e) + c (θ̇_m − θ̇_l)  for |e| > b (teeth in contact),
//! τ_tr = 0  for |e| ≤ b (teeth apart; the link floats),
//!
//! clamped to the sign of e (the teeth push, never pull), with mesh stiffness
//! k [N·m/rad] and damping c [N·m·s/rad]. The motor obeys
//! J_m θ̈_m = τ_cmd − τ_tr; the link receives the mean τ_tr of the sub-steps as a
//! zero-order hold over the physics step. The controller commands τ_cmd to the
//! motor and senses the link (joint-side encoder). Whenever the commanded
//! torque changes sign the motor must cross the band 2b with the link
//! unloaded: the band shows in the tracking error. The preload policy keeps
//! that joint's torque of one sign, so the teeth never separate.
//!
//! # Stiffness measurement ([`measure_wire_stiffness`])
//! Body at rest at a pose where the held tensions t balance gravity, a known
//! small push ±δ along each coordinate applied with t unchanged, damped
//! settling (damping changes no equilibrium), and the compliance columns
//! (x₊ − x₋)/(2δ); K_meas is its inverse. With `hold_rotation` only the
//! translation block is measured (the rotation locked by the engine).

use mechanics::actuation::{plate_force_of_base_torques, RedundantActuation, Torques6};
use mechanics::parallel::{Branches, Parallel3Rrr, PlanarPose};
use mechanics::wire::WireMechanism;
use nalgebra::{Matrix2, Matrix3, Vector3};

use crate::error::SimError;
use crate::parallel::{CircleReference, ParallelOptions, ParallelWorld};
use crate::wire::WireWorld;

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

/// Backlash band on one actuated joint of the 3-RRR (module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Backlash {
    /// Joint index (0..6, order θ₀, α₀, θ₁, α₁, θ₂, α₂).
    pub joint: usize,
    /// Half-width b of the dead band \[rad\] (total play 2b).
    pub band: f64,
    /// Mesh stiffness k [N·m/rad].
    pub stiffness: f64,
    /// Mesh damping c [N·m·s/rad] (in contact only).
    pub damping: f64,
    /// Motor (rotor) inertia J_m reflected to the joint [kg·m²].
    pub motor_inertia: f64,
    /// Motor sub-steps per physics step (≥ 1).
    pub substeps: usize,
}

/// Task-space gains of the redundant 3-RRR controller (§8.3 + §9 c).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskGains {
    /// Kp [s⁻²] on (x, y, φ) errors.
    pub kp: f64,
    /// Kd [s⁻¹] on (ẋ, ẏ, φ̇) errors.
    pub kd: f64,
}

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
}

/// Summary of [`run_circle_redundant`].
#[derive(Debug, Clone, PartialEq)]
pub struct RedundantRun {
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

fn link_coord(w: &ParallelWorld, joint: usize) -> (f64, f64) {
    let i = joint / 2;
    if joint.is_multiple_of(2) {
        (w.active_angles()[i], w.active_rates()[i])
    } else {
        (w.elbow_angles()[i], w.elbow_rates()[i])
    }
}

/// Motor state and dead-band transmission of one joint (module doc).
#[derive(Debug, Clone, Copy)]
struct Transmission {
    p: Backlash,
    theta_m: f64,
    omega_m: f64,
}

impl Transmission {
    fn torque(&self, e: f64, de: f64) -> f64 {
        let b = self.p.band;
        if e.abs() <= b {
            return 0.0;
        }
        let s = e.signum();
        let t = self.p.stiffness * (e - b * s) + self.p.damping * de;
        if t * s < 0.0 {
            0.0
        } else {
            t
        }
    }

    /// Advances the motor over one step `dt` under commanded torque `cmd`, the
    /// link on θ_l + ω_l s; returns the mean transmitted torque.
    fn advance(&mut self, cmd: f64, theta_l: f64, omega_l: f64, dt: f64) -> f64 {
        let n = self.p.substeps.max(1);
        let h = dt / n as f64;
        let mut sum = 0.0;
        for s in 0..n {
            let tl = theta_l + omega_l * (s as f64 * h);
            let tr = self.torque(self.theta_m - tl, self.omega_m - omega_l);
            self.omega_m += h * (cmd - tr) / self.p.motor_inertia;
            self.theta_m += h * self.omega_m;
            sum += tr;
        }
        sum / n as f64
    }
}

/// Runs the redundant 3-RRR on `reference` for `duration` \[s\] (module doc):
/// task-space computed torque, τ = W⁺w + Nλ with λ from `internal`, and an
/// optional backlash band. Tracking figures and sign changes are counted after
/// `settle` \[s\]. Errors: invalid options, the model refusing (singular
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
    duration: f64,
    settle: f64,
) -> Result<RedundantRun, SimError> {
    let mut samples = Vec::new();
    let mut run = run_circle_redundant_observed(model, opts, reference, branches, gains, internal, backlash, duration, settle, &mut |s| {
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
    duration: f64,
    settle: f64,
    observe: &mut dyn FnMut(&RedundantSample) -> std::ops::ControlFlow<()>,
) -> Result<RedundantRun, SimError> {
    let model_err = |what: &'static str| move |e: String| SimError::Model { what, reason: e };
    if let Some(b) = backlash {
        if b.joint >= 6 || !(b.band >= 0.0 && b.stiffness > 0.0 && b.damping >= 0.0 && b.motor_inertia > 0.0) || b.substeps == 0 {
            return Err(SimError::InvalidOption {
                name: "backlash",
                value: b.band,
                rule: "joint < 6, band ≥ 0, stiffness > 0, damping ≥ 0, motor inertia > 0, substeps ≥ 1",
            });
        }
    }
    if let InternalForce::Preload { joint, .. } = internal {
        if joint >= 6 {
            return Err(SimError::InvalidOption { name: "preload joint", value: joint as f64, rule: "must be < 6" });
        }
    }
    let (p0, v0, _) = reference.at(0.0);
    let mut w = ParallelWorld::new(model, opts, &p0, &v0, branches)?;
    let n = (duration / opts.dt).round() as usize;
    let dt = opts.dt;
    let mut run = RedundantRun {
        samples: Vec::new(),
        max_tracking: 0.0,
        max_tracking_phi: 0.0,
        max_closure: 0.0,
        max_wrench_residual: 0.0,
        sign_changes: 0,
        ticks_apart: 0,
    };
    let mut trans: Option<Transmission> = None;
    let mut fk_prev = p0;
    let watch = backlash.map(|b| b.joint).unwrap_or(0);
    let mut last_sign = 0.0;
    for k in 0..n {
        let t = k as f64 * dt;
        let (pd, vd, ad) = reference.at(t);
        // Sense.
        let theta = w.active_angles();
        let thd = w.active_rates();
        // The FK of these angles was computed after the previous step.
        let xh = if k == 0 {
            model.fk_tracking(&theta, &fk_prev).map_err(|e| model_err("3-RRR FK of the measured angles")(e.to_string()))?
        } else {
            fk_prev
        };
        let jac = model.jacobian(&theta, &xh).map_err(|e| model_err("3-RRR Jacobian")(e.to_string()))?;
        let xdh = jac * Vector3::from(thd);
        // Control.
        let mut err = pd.to_vector() - xh.to_vector();
        err[2] = mechanics::parallel::wrap_angle(err[2]);
        let a = ad + gains.kp * err + gains.kd * (vd - xdh);
        let tau_a = model.inverse_dynamics(&xh, &xdh, &a, branches).map_err(|e| model_err("3-RRR inverse dynamics")(e.to_string()))?;
        let map = RedundantActuation::new(model, &theta, &xh).map_err(|e| model_err("3-RRR actuation map")(e.to_string()))?;
        let wrench = plate_force_of_base_torques(&map, &tau_a);
        let tau_mn = map.min_norm(&wrench);
        let lambda = match internal {
            InternalForce::None => Vector3::zeros(),
            InternalForce::Constant(l) => l,
            InternalForce::Preload { joint, sign, min_torque } => {
                map.preload(&tau_mn, joint, sign, min_torque).map_err(|e| model_err("3-RRR preload")(e.to_string()))?
            }
        };
        let tau: Torques6 = tau_mn + map.internal(&lambda);
        run.max_wrench_residual = run.max_wrench_residual.max((map.plate_wrench(&tau) - wrench).abs().max());
        let commanded: [f64; 6] = tau.into();
        // Actuate (through the transmission where there is backlash).
        let mut applied = commanded;
        let mut gap = 0.0;
        if let Some(b) = backlash {
            let (tl, wl) = link_coord(&w, b.joint);
            let tr = trans.get_or_insert_with(|| {
                // Start with the teeth in contact under the first command.
                let c = commanded[b.joint];
                let s = if c < 0.0 { -1.0 } else { 1.0 };
                Transmission { p: b, theta_m: tl + s * b.band + c / b.stiffness, omega_m: wl }
            });
            applied[b.joint] = tr.advance(commanded[b.joint], tl, wl, dt);
        }
        w.step_all_joints(&applied)?;
        if let (Some(b), Some(tr)) = (backlash, trans.as_ref()) {
            gap = tr.theta_m - link_coord(&w, b.joint).0;
            if t >= settle && gap.abs() <= b.band {
                run.ticks_apart += 1;
            }
        }
        // Log.
        let (pr, _, _) = reference.at(t + dt);
        let plate = w.plate_pose();
        let theta_after = w.active_angles();
        let fk_after = model.fk_tracking(&theta_after, &xh).map_err(|e| model_err("3-RRR FK of the measured angles")(e.to_string()))?;
        fk_prev = fk_after;
        run.max_closure = run.max_closure.max(w.closure_error());
        if t >= settle {
            run.max_tracking = run.max_tracking.max((plate.position() - pr.position()).norm());
            run.max_tracking_phi = run.max_tracking_phi.max(mechanics::parallel::wrap_angle(plate.phi - pr.phi).abs());
            let s = commanded[watch].signum();
            if last_sign != 0.0 && s != last_sign {
                run.sign_changes += 1;
            }
            last_sign = s;
        }
        if observe(&RedundantSample {
            t: t + dt,
            reference: pr,
            plate,
            theta: theta_after,
            fk: fk_after,
            commanded,
            applied,
            lambda: lambda.into(),
            backlash_gap: gap,
        }).is_break() {
            break;
        }
    }
    Ok(run)
}

/// Options of [`measure_wire_stiffness`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PushOptions {
    /// Push force δf along x and along y \[N\].
    pub force: f64,
    /// Push moment δn about z [N·m] (unused with `hold_rotation`).
    pub moment: f64,
    /// Physics step \[s\].
    pub dt: f64,
    /// Settling time per push \[s\].
    pub settle_time: f64,
    /// Linear damping rate [1/s] during settling.
    pub linear_damping: f64,
    /// Angular damping rate [1/s] during settling.
    pub angular_damping: f64,
    /// Lock the rotation and measure only the 2 × 2 translation block.
    pub hold_rotation: bool,
}

/// Result of [`measure_wire_stiffness`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StiffnessMeasurement {
    /// Measured stiffness [N/m, N/rad; N·m/m, N·m/rad]; with `hold_rotation`
    /// only the top-left 2 × 2 block is measured (the rest zero).
    pub k: Matrix3<f64>,
    /// Largest body speed at the end of a settling run [m/s, rad/s combined as |v| + |ω|].
    pub max_final_speed: f64,
    /// Largest displacement from the start pose over the pushes [m, rad: max(|Δp|, |Δφ|)].
    pub max_displacement: f64,
    /// Smallest tension applied by the engine over all runs \[N\] (never a push: ≥ 0).
    pub min_applied_tension: f64,
}

/// §8.3 small-push stiffness of the wire body in the engine (module doc): the
/// body starts at rest at `pose` with tensions `tensions` \[N\] held fixed
/// (they should balance gravity there, e.g. `WireMechanism::static_tensions`);
/// for each coordinate a push ±δ is applied until the damped body settles.
pub fn measure_wire_stiffness(model: &WireMechanism, pose: &PlanarPose, tensions: &[f64], opts: PushOptions) -> Result<StiffnessMeasurement, SimError> {
    if tensions.len() != model.num_wires() {
        return Err(SimError::WrongLength { what: "tensions", got: tensions.len(), expected: model.num_wires() });
    }
    if !(opts.force > 0.0 && (opts.hold_rotation || opts.moment > 0.0) && opts.dt > 0.0 && opts.settle_time > 0.0) {
        return Err(SimError::InvalidOption { name: "push options", value: opts.force, rule: "force, moment, dt and settle time must be > 0" });
    }
    let dofs = if opts.hold_rotation { 2 } else { 3 };
    let steps = (opts.settle_time / opts.dt).round() as usize;
    let mut compliance = Matrix3::zeros();
    let mut out = StiffnessMeasurement { k: Matrix3::zeros(), max_final_speed: 0.0, max_displacement: 0.0, min_applied_tension: f64::INFINITY };
    for j in 0..dofs {
        let delta = if j < 2 { opts.force } else { opts.moment };
        let mut ends = [Vector3::zeros(); 2];
        for (s, sign) in [1.0, -1.0].into_iter().enumerate() {
            let mut w = WireWorld::new(model, opts.dt, pose, &Vector3::zeros())?;
            w.set_damping(opts.linear_damping, opts.angular_damping);
            if opts.hold_rotation {
                w.hold_rotation(true);
            }
            let mut push = Vector3::zeros();
            push[j] = sign * delta;
            for _ in 0..steps {
                w.step_with_wrench(tensions, &push)?;
                out.min_applied_tension = w.applied_tensions().iter().copied().fold(out.min_applied_tension, f64::min);
            }
            let x = w.pose().to_vector();
            let v = w.velocity();
            out.max_final_speed = out.max_final_speed.max(v.fixed_rows::<2>(0).norm() + v[2].abs());
            let d = x - pose.to_vector();
            out.max_displacement = out.max_displacement.max(d.fixed_rows::<2>(0).norm().max(d[2].abs()));
            ends[s] = x;
        }
        compliance.set_column(j, &((ends[0] - ends[1]) / (2.0 * delta)));
    }
    if opts.hold_rotation {
        let c2: Matrix2<f64> = compliance.fixed_view::<2, 2>(0, 0).into_owned();
        let k2 = c2.try_inverse().ok_or(SimError::Model { what: "stiffness measurement", reason: "compliance is singular".into() })?;
        out.k.fixed_view_mut::<2, 2>(0, 0).copy_from(&k2);
    } else {
        out.k = compliance.try_inverse().ok_or(SimError::Model { what: "stiffness measurement", reason: "compliance is singular".into() })?;
    }
    Ok(out)
}
