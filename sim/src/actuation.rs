//! §8.3 actuation redundancy in the physics twins: the backlash band of a
//! drive train ([`Backlash`], [`Transmission`]) that the redundant 3-RRR loop
//! (`scenes/src/loops/actuation.rs`) puts on one joint, and a small-push
//! stiffness measurement of the wire body at fixed commanded tensions
//! ([`measure_wire_stiffness`]); [`RedundantPlant`] is the 3-RRR with all six
//! joints actuated, the band on one of them, as a [`Plant`] of the one tick
//! function ([`crate::rig::Rig::tick`]). Physics only: the control law is in `scenes`.
//!
//! # Backlash model ([`Backlash`], [`Transmission`])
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
//! unloaded: the band shows in the tracking error.
//!
//! # Stiffness measurement ([`measure_wire_stiffness`])
//! Body at rest at a pose where the held tensions t balance gravity, a known
//! small push ±δ along each coordinate applied with t unchanged, damped
//! settling (damping changes no equilibrium), and the compliance columns
//! (x₊ − x₋)/(2δ); K_meas is its inverse. With `hold_rotation` only the
//! translation block is measured (the rotation locked by the engine).

use mechanics::parallel::PlanarPose;
use mechanics::wire::WireMechanism;
use nalgebra::{Matrix2, Matrix3, Vector3};

use crate::error::SimError;
use crate::parallel::ParallelWorld;
use crate::rig::Plant;
use crate::wire::WireWorld;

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

impl Backlash {
    /// Checks the parameters: joint < 6, band ≥ 0, stiffness > 0, damping ≥ 0,
    /// motor inertia > 0, substeps ≥ 1 (error names `backlash`).
    pub fn validate(&self) -> Result<(), SimError> {
        let b = self;
        if b.joint >= 6 || !(b.band >= 0.0 && b.stiffness > 0.0 && b.damping >= 0.0 && b.motor_inertia > 0.0) || b.substeps == 0 {
            return Err(SimError::InvalidOption {
                name: "backlash",
                value: b.band,
                rule: "joint < 6, band ≥ 0, stiffness > 0, damping ≥ 0, motor inertia > 0, substeps ≥ 1",
            });
        }
        Ok(())
    }
}

/// Motor state and dead-band transmission of one joint (module doc): the
/// motor angle θ_m \[rad\] and rate ω_m [rad/s] beside the link's.
#[derive(Debug, Clone, Copy)]
pub struct Transmission {
    p: Backlash,
    theta_m: f64,
    omega_m: f64,
}

impl Transmission {
    /// A transmission whose teeth are in contact under the first command
    /// `cmd` [N·m], the link at angle `theta_l` \[rad\] and rate `omega_l` [rad/s]:
    /// θ_m = θ_l ± b + cmd / k (the sign of `cmd`, + for 0), ω_m = ω_l.
    pub fn engaged(p: Backlash, cmd: f64, theta_l: f64, omega_l: f64) -> Self {
        let s = if cmd < 0.0 { -1.0 } else { 1.0 };
        Transmission { p, theta_m: theta_l + s * p.band + cmd / p.stiffness, omega_m: omega_l }
    }

    /// Motor angle θ_m \[rad\].
    pub fn motor_angle(&self) -> f64 {
        self.theta_m
    }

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

    /// Advances the motor over one step `dt` \[s\] under commanded torque `cmd`
    /// [N·m], the link on θ_l + ω_l s; returns the mean transmitted torque [N·m].
    pub fn advance(&mut self, cmd: f64, theta_l: f64, omega_l: f64, dt: f64) -> f64 {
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

/// §8.3 the 3-RRR with all six joints actuated as the hardware chain sees
/// it: joint variables \[rad\] and torques \[N·m\] in the order (θ₀, α₀, θ₁, α₁,
/// θ₂, α₂) of `mechanics::actuation::Torques6`, the drivers' torque on the
/// `backlash` joint passed through its [`Transmission`] (engaged under the
/// first command, module doc) before it reaches the link.
pub struct RedundantPlant {
    /// The twin.
    pub world: ParallelWorld,
    backlash: Option<Backlash>,
    transmission: Option<Transmission>,
    applied: [f64; 6],
}

impl RedundantPlant {
    /// The plant of `world`, with an optional backlash band (validated).
    pub fn new(world: ParallelWorld, backlash: Option<Backlash>) -> Result<RedundantPlant, SimError> {
        if let Some(b) = backlash {
            b.validate()?;
        }
        Ok(RedundantPlant { world, backlash, transmission: None, applied: [0.0; 6] })
    }

    /// Motor angle minus link angle at the backlash joint \[rad\] (|·| ≤ band:
    /// teeth apart); `None` without backlash or before the first step.
    pub fn backlash_gap(&self) -> Option<f64> {
        let (b, tr) = (self.backlash?, self.transmission.as_ref()?);
        Some(tr.motor_angle() - self.world.joint_coordinate(b.joint).0)
    }
}

impl Plant for RedundantPlant {
    fn dof(&self) -> usize {
        6
    }
    fn dt(&self) -> f64 {
        self.world.dt()
    }
    fn time(&self) -> f64 {
        self.world.time()
    }
    fn joint_positions(&self, q: &mut [f64]) {
        for (j, v) in q.iter_mut().enumerate() {
            *v = self.world.joint_coordinate(j).0;
        }
    }
    fn joint_velocities(&self, qd: &mut [f64]) {
        for (j, v) in qd.iter_mut().enumerate() {
            *v = self.world.joint_coordinate(j).1;
        }
    }
    fn step(&mut self, effort: &[f64]) -> Result<(), SimError> {
        let mut tau: [f64; 6] = effort.try_into().map_err(|_| SimError::WrongLength { what: "3-RRR joint torques", got: effort.len(), expected: 6 })?;
        if let Some(b) = self.backlash {
            let (tl, wl) = self.world.joint_coordinate(b.joint);
            let tr = self.transmission.get_or_insert_with(|| Transmission::engaged(b, tau[b.joint], tl, wl));
            tau[b.joint] = tr.advance(tau[b.joint], tl, wl, self.world.dt());
        }
        self.applied = tau;
        self.world.step_all_joints(&tau)
    }
    fn applied_efforts(&self) -> &[f64] {
        &self.applied
    }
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
