//! §9 motion and force control laws, engine-free: each controller sees only
//! what the sensors report ([`SensedState`]) and what it is asked to follow
//! ([`Reference`]), computes with **its own** model of the arm (a
//! [`ControlModel`], whose parameters may differ from the simulated
//! mechanism's) and writes one command per joint into a caller buffer.
//!
//! | SPEC §9 | type | law (see each type for the full equation) |
//! |---|---|---|
//! | (a) | [`IkJointPd`] | IK of the hand reference, then joint PD (or a position/velocity command) |
//! | (b) | [`RestoringForce`] | τ = Jᵀ Kp (x_d − x) − Kv q̇ + ĝ(q) |
//! | (c) | [`JointComputedTorque`], [`ResolvedAcceleration`] | τ = M̂ (q̈_d + Kv ė + Kp e) + ĥ + ĝ + τ̂_f; task space with q̈* = J⁺(ẍ* − J̇ q̇) + (I − J⁺J) z, J⁺ and z pluggable (§8.2) |
//! | (d) | [`ForceControl`] | τ = Jᵀ (F_d + Kf (F_d − F) + Ki ∫(F_d − F)) − Jᵀ Dx ẋ − Kv q̇ + ĝ(q) |
//! | (e) | [`HybridControl`] | selection S in a task frame: position rows by resolved acceleration, force rows by PI force feedback |
//! | (f) | [`ImpedanceControl`] | EoM + force sensor: Md (ẍ − ẍ_d) + Dd (ẋ − ẋ_d) + Kd (x − x_d) = −F |
//! | (g) | [`StiffnessControl`] | τ = Jᵀ K (x_d − x) − D q̇ + ĝ(q) |
//!
//! # Conventions (stated once here)
//! * **Task space.** Hand quantities use the SPEC twist layout: 6-vectors
//!   [v; ω] in Σ0 axes at the hand origin, pose error
//!   e = [p_d − p; rotation_vector(R_d Rᵀ)] ([`crate::transforms::pose_error`]). A [`TaskSpace`]
//!   selects which of the six rows a controller acts on (its task dimension
//!   m): planar arms `TaskSpace::planar()` = rows (x, y) (or `planar_with_angle`
//!   = (x, y, ω_z)); spatial arms `TaskSpace::position()` = (x, y, z) or
//!   `TaskSpace::pose()` = all six. Task gains are `Vector6` diagonals in
//!   the same layout; entries of unselected rows are ignored.
//! * **Force sensor sign.** [`SensedState::wrench`] = [f; n] [N; N·m] is the
//!   wrench the **hand exerts on the environment**, about the hand origin, in
//!   **Σ0 axes** (a six-axis sensor at Σe reads it in Σe axes: convert with
//!   [`SensedState::set_wrench_from_hand_axes`]). The desired force
//!   [`Reference::force`] has the same sign: pressing a wall whose outward
//!   normal is n with 10 N is F_d = −10 n. The plant then obeys
//!   M q̈ + h + g = τ − Jᵀ F.
//! * **Outputs.** [`Controller::update`] writes n numbers into `out`, of the
//!   kind [`Controller::command_kind`] says: joint torques [N·m or N] for a
//!   torque-type driver, or joint positions [rad or m] / velocities for a
//!   position- or velocity-type driver (SPEC §1). Only (a) offers the latter.
//! * **No allocation per tick**: every buffer is made at construction.
//!
//! # Wiring into a simulation loop (sense → control → actuate → step → log)
//! ```text
//! let mut ctrl: Box<dyn Controller> = Box::new(ForceControl::new(model, TaskSpace::planar(), gains)?);
//! let mut sensed = SensedState::new(n);
//! let mut reference = Reference::zeros(n);
//! let mut u = vec![0.0; n];
//! for tick in 0.. {
//!     sensed.t = t;
//!     sensed.q.copy_from_slice(joint_sensors.q());        // encoder-quantised q
//!     sensed.qd.copy_from_slice(joint_sensors.qd());      // q̇ estimate
//!     sensed.set_wrench_from_hand_axes(&hand_rot, force_sensor.reading()); // if fitted
//!     path.sample_into(t, &mut reference.hand);           // or a JointMove / GuardedMove
//!     ctrl.update(dt_control, &sensed, &reference, &mut u)?;
//!     actuators.latch(&u);                                // u is of kind ctrl.command_kind()
//!     ...
//! }
//! ```

// Index loops mirror the equations (i over joints, r over task rows);
// `!(x > 0)` also rejects NaN.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

mod computed_torque;
mod force;
mod hybrid;
mod impedance;
mod joint_pd;
pub mod metrics;
mod resolved_acceleration;
mod restoring_force;
mod stiffness;

pub use computed_torque::{FrictionCompensation, JointComputedTorque};
pub use force::{ForceControl, ForceGains, DEFAULT_CONTACT_THRESHOLD};
pub use hybrid::{HybridControl, HybridGains};
pub use impedance::{ImpedanceControl, ImpedanceGains};
pub use joint_pd::{IkJointPd, JointSource};
pub use resolved_acceleration::{
    DampedLeastSquares, NullDamping, NullSpaceTerm, Objectives, RedundantResolvedAcceleration, ResolvedAcceleration,
    SvdInverse, TaskInverse, Weighting,
};
pub use restoring_force::RestoringForce;
pub use stiffness::StiffnessControl;

pub use crate::trajectory::{HandReference, Reference};

use nalgebra::{DMatrix, DVector, Matrix3, Matrix6xX, Vector6};
use thiserror::Error;

use crate::chain::{Data, Model};
use crate::dynamics::data::DynamicsData;
use crate::dynamics::{cholesky_factor_block, cholesky_solve_block};
use crate::error::ModelError;
use crate::friction::JointFriction;

/// What the numbers a controller writes mean (SPEC §1 driver types).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CommandKind {
    /// Joint torques [N·m] (forces \[N\] for prismatic joints), for a
    /// torque-control-type driver.
    Torque,
    /// Joint position set-points [rad or m], for a position-control-type driver.
    Position,
    /// Joint velocity set-points [rad/s or m/s], for a velocity-control-type driver.
    Velocity,
}

/// A controller's failure in one tick.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ControlError {
    /// The law needs the force sensor but [`SensedState::wrench`] is `None`.
    #[error("controller {controller} needs a force sensor reading (SensedState::wrench is None)")]
    MissingForceSensor {
        /// The controller's [`Controller::name`].
        controller: &'static str,
    },
    /// A length, parameter or singular matrix (e.g. J Jᵀ at a singular pose).
    #[error(transparent)]
    Model(#[from] ModelError),
}

/// One named parameter of a controller for reports: a scalar or a vector of
/// values with its unit.
#[derive(Debug, Clone, PartialEq)]
pub struct Param {
    /// Name as in the controller's equation (e.g. `kp`).
    pub name: &'static str,
    /// Values (one for a scalar; per joint or per task row otherwise).
    pub values: Vec<f64>,
    /// Unit (e.g. `N/m`, `1/s²`; mixed rows say so).
    pub unit: &'static str,
}

impl Param {
    /// A parameter from a slice of values.
    pub fn new(name: &'static str, values: &[f64], unit: &'static str) -> Self {
        Param { name, values: values.to_vec(), unit }
    }
}

/// §9 a feedback controller: sensed state + reference → one command per joint.
///
/// Implementations own their model and every buffer; `update` allocates
/// nothing. `Send` so that runs can be spread over threads.
pub trait Controller: Send {
    /// Short identifier for reports and bench ids (e.g. `force`).
    fn name(&self) -> &'static str;
    /// The gains and options, for reports (allocates; call once per run).
    fn params(&self) -> Vec<Param>;
    /// What `out` holds after [`Controller::update`].
    fn command_kind(&self) -> CommandKind;
    /// Number of joints n.
    fn dof(&self) -> usize;
    /// Whether the law reads [`SensedState::wrench`] (then `None` is an error).
    fn needs_force_sensor(&self) -> bool {
        false
    }
    /// Clears the internal state (integrators, filters, IK seed) for a new run.
    fn reset(&mut self);
    /// One control tick of period `dt` \[s\] (used by integrators and filters):
    /// writes n commands of kind [`Controller::command_kind`] into `out`.
    /// Errors on wrong lengths, a missing force reading or a singular task
    /// Jacobian.
    fn update(&mut self, dt: f64, sensed: &SensedState, reference: &Reference, out: &mut [f64]) -> Result<(), ControlError>;
}

/// §9 what the sensors report at a control tick (the only view of the
/// plant a controller gets). Make it once with [`SensedState::new`] and
/// overwrite the fields every tick.
#[derive(Debug, Clone, PartialEq)]
pub struct SensedState {
    /// Time of the sample \[s\].
    pub t: f64,
    /// Joint positions as read (e.g. encoder-quantised) [rad or m], n entries.
    pub q: Vec<f64>,
    /// Joint velocity estimate (e.g. differenced encoder) [rad/s or m/s], n entries.
    pub qd: Vec<f64>,
    /// Force-sensor wrench [f; n] [N; N·m] that the **hand exerts on the
    /// environment**, about the hand origin, **Σ0 axes**; `None` when no
    /// sensor is fitted.
    pub wrench: Option<Vector6<f64>>,
}

impl SensedState {
    /// Zero state for n joints, no force sensor.
    pub fn new(n: usize) -> Self {
        SensedState { t: 0.0, q: vec![0.0; n], qd: vec![0.0; n], wrench: None }
    }

    /// Stores a sensor reading `w_e` given in hand axes Σe (about the hand
    /// origin; the sim's `ForceSensor` convention), rotated into Σ0 axes with
    /// `r_0e` = orientation of Σe in Σ0: w = diag(R, R) w_e.
    pub fn set_wrench_from_hand_axes(&mut self, r_0e: &Matrix3<f64>, w_e: &Vector6<f64>) {
        let f = r_0e * w_e.fixed_rows::<3>(0);
        let n = r_0e * w_e.fixed_rows::<3>(3);
        self.wrench = Some(Vector6::new(f.x, f.y, f.z, n.x, n.y, n.z));
    }

    fn check(&self, n: usize) -> Result<(), ModelError> {
        if self.q.len() != n {
            return Err(ModelError::WrongLength { what: "sensed.q", got: self.q.len(), expected: n });
        }
        if self.qd.len() != n {
            return Err(ModelError::WrongLength { what: "sensed.qd", got: self.qd.len(), expected: n });
        }
        Ok(())
    }
}

/// §9 the rows of the 6-row task space [v; ω] (Σ0 axes) a task-space
/// controller acts on; its task dimension m = number of rows (1…6). Rows:
/// 0 = x, 1 = y, 2 = z (hand position), 3, 4, 5 = rotation about x, y, z.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TaskSpace {
    rows: [usize; 6],
    m: usize,
}

impl TaskSpace {
    /// The given rows (each < 6, strictly increasing, at least one).
    pub fn rows(rows: &[usize]) -> Result<Self, ModelError> {
        if rows.is_empty() || rows.len() > 6 {
            return Err(ModelError::WrongLength { what: "task rows", got: rows.len(), expected: 6 });
        }
        let mut r = [0; 6];
        for (k, &row) in rows.iter().enumerate() {
            if row >= 6 || (k > 0 && row <= rows[k - 1]) {
                return Err(ModelError::InvalidParameter {
                    name: "task row".into(),
                    value: row as f64,
                    rule: "rows must be strictly increasing and < 6",
                });
            }
            r[k] = row;
        }
        Ok(TaskSpace { rows: r, m: rows.len() })
    }

    /// Planar arm in the x–y plane: hand position (x, y), m = 2.
    pub fn planar() -> Self {
        TaskSpace { rows: [0, 1, 0, 0, 0, 0], m: 2 }
    }

    /// Planar arm: (x, y) and the hand angle about z, m = 3.
    pub fn planar_with_angle() -> Self {
        TaskSpace { rows: [0, 1, 5, 0, 0, 0], m: 3 }
    }

    /// Spatial hand position (x, y, z), m = 3.
    pub fn position() -> Self {
        TaskSpace { rows: [0, 1, 2, 0, 0, 0], m: 3 }
    }

    /// Full spatial pose (x, y, z, rotation), m = 6.
    pub fn pose() -> Self {
        TaskSpace { rows: [0, 1, 2, 3, 4, 5], m: 6 }
    }

    /// Task dimension m.
    pub fn dim(&self) -> usize {
        self.m
    }

    /// The selected rows, increasing.
    pub fn selected(&self) -> &[usize] {
        &self.rows[..self.m]
    }

    /// Whether an orientation row (3, 4 or 5) is selected.
    pub fn has_orientation(&self) -> bool {
        self.selected().iter().any(|&r| r >= 3)
    }

    /// Whether row `r` is selected.
    pub fn contains(&self, r: usize) -> bool {
        self.selected().contains(&r)
    }

    /// Zeroes the unselected rows of `v`.
    pub fn mask(&self, v: &mut Vector6<f64>) {
        for r in 0..6 {
            if !self.contains(r) {
                v[r] = 0.0;
            }
        }
    }
}

/// A controller's own model of the arm (the "hat" quantities M̂, ĥ, ĝ, τ̂_f,
/// J of §9): a chain [`Model`] — possibly with parameters that differ from the
/// simulated mechanism — with its kinematic and dynamic workspaces and the
/// per-tick buffers, all made once.
#[derive(Debug, Clone)]
pub struct ControlModel {
    model: Model,
    kin: Data,
    dynd: DynamicsData,
    friction: Vec<JointFriction>,
    /// M̂(q) [kg·m²…].
    pub(crate) m: DMatrix<f64>,
    /// ĥ(q, q̇) + ĝ(q) [N·m or N].
    pub(crate) bias: DVector<f64>,
    /// ĝ(q) or scratch joint vector [N·m or N].
    pub(crate) g: Vec<f64>,
    /// Joint-space scratch (q̈*, …).
    pub(crate) qdd: Vec<f64>,
    /// Task-space solver buffers.
    solver: TaskSolver,
}

impl ControlModel {
    /// The controller's model; Coulomb friction of the model's joints is
    /// compensated with the smooth form tanh(q̇ / v_s), v_s = 0.01 rad/s.
    pub fn new(model: Model) -> Self {
        let n = model.dof();
        let friction = model
            .joints()
            .iter()
            .map(|j| JointFriction { viscous: j.friction.viscous, coulomb: j.friction.coulomb, smoothing_velocity: 0.01 })
            .collect();
        ControlModel {
            kin: Data::new(&model),
            dynd: DynamicsData::new(&model),
            friction,
            m: DMatrix::zeros(n, n),
            bias: DVector::zeros(n),
            g: vec![0.0; n],
            qdd: vec![0.0; n],
            solver: TaskSolver::new(),
            model,
        }
    }

    /// The chain model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// Number of joints n.
    pub fn dof(&self) -> usize {
        self.model.dof()
    }

    /// Kinematic workspace after the last call (hand pose `hand`, Jacobian
    /// `jacobian`, J̇ `jacobian_dot`).
    pub fn kinematics(&self) -> &Data {
        &self.kin
    }

    /// Forward kinematics and the hand Jacobian J (6×n, Σ0) at q.
    pub(crate) fn jacobian(&mut self, q: &[f64]) -> Result<(), ModelError> {
        crate::kinematics::jacobian(&self.model, &mut self.kin, q)?;
        Ok(())
    }

    /// ĝ(q) into `self.g`, plus forward kinematics and J at q (one FK pass).
    pub(crate) fn gravity_and_jacobian(&mut self, q: &[f64]) -> Result<(), ModelError> {
        crate::statics::gravity_torques(&self.model, &mut self.kin, q, &mut self.g)?;
        crate::kinematics::jacobian::jacobian_from_frames(&self.model, &mut self.kin);
        Ok(())
    }

    /// J and J̇ at (q, q̇); returns J̇ q̇ (Σ0, [m/s²; rad/s²]).
    pub(crate) fn jacobian_dot(&mut self, q: &[f64], qd: &[f64]) -> Result<Vector6<f64>, ModelError> {
        crate::kinematics::jacobian_dot(&self.model, &mut self.kin, q, qd)
    }

    /// M̂(q) into `self.m` (CRBA).
    pub(crate) fn mass(&mut self, q: &[f64]) -> Result<(), ModelError> {
        crate::dynamics::crba::crba(&self.model, &mut self.dynd, q, &mut self.m)
    }

    /// M̂(q) into `self.m` (CRBA) and ĥ + ĝ into `self.bias` (RNEA, q̈ = 0).
    pub(crate) fn mass_and_bias(&mut self, q: &[f64], qd: &[f64]) -> Result<(), ModelError> {
        crate::dynamics::crba::crba(&self.model, &mut self.dynd, q, &mut self.m)?;
        crate::dynamics::rnea::bias_torques(&self.model, &mut self.dynd, q, qd, self.bias.as_mut_slice())
    }

    /// §6.4 τ̂ = M̂(q) q̈ + ĥ(q, q̇) + ĝ(q) for the stored `qdd` (= q̈), by one
    /// RNEA pass, into `bias`.
    pub(crate) fn inverse_dynamics_of_qdd(&mut self, q: &[f64], qd: &[f64]) -> Result<(), ModelError> {
        crate::dynamics::rnea::rnea(&self.model, &mut self.dynd, q, qd, &self.qdd, self.bias.as_mut_slice())
    }

    /// Smooth friction torque τ̂_f,i = b q̇ + f_c tanh(q̇ / v_s) of joint i.
    #[inline]
    pub(crate) fn friction(&self, i: usize, qd: f64) -> f64 {
        self.friction[i].torque(qd)
    }

    /// Hand twist ẋ = J q̇ (Σ0) from the Jacobian of the last call.
    pub(crate) fn hand_velocity(&self, qd: &[f64]) -> Vector6<f64> {
        let mut v = Vector6::zeros();
        for (i, &w) in qd.iter().enumerate() {
            v += self.kin.jacobian.column(i) * w;
        }
        v
    }

    /// τ_i += Σ_rows J[r, i] f[r] (τ += J_sᵀ f over the task rows).
    pub(crate) fn add_jt(&self, task: &TaskSpace, f: &Vector6<f64>, tau: &mut [f64]) {
        add_jt(&self.kin.jacobian, task, f, tau);
    }

    /// §9 resolved acceleration: q̈* = J_sᵀ (J_s J_sᵀ + λ² I)⁻¹ b_s over the
    /// task rows (the damped pseudo-inverse J⁺; exact J⁻¹ b for a square,
    /// well-conditioned J and λ → 0), plus, when m < n, the null-space term
    /// (I − J⁺J)(−k_null q̇) that damps self-motion. Writes `self.qdd`.
    pub(crate) fn resolve(&mut self, task: &TaskSpace, b: &Vector6<f64>, lambda: f64, k_null: f64, qd: &[f64]) -> Result<(), ModelError> {
        self.solver.resolve(&self.kin.jacobian, task, b, lambda, k_null, qd, &mut self.qdd)
    }

    /// [`ControlModel::resolve`] with another 6×n Jacobian `j` (e.g. J in a task frame).
    pub(crate) fn resolve_with(
        &mut self,
        j: &Matrix6xX<f64>,
        task: &TaskSpace,
        b: &Vector6<f64>,
        lambda: f64,
        k_null: f64,
        qd: &[f64],
    ) -> Result<(), ModelError> {
        self.solver.resolve(j, task, b, lambda, k_null, qd, &mut self.qdd)
    }

    /// Damped least-squares step Δq = J⁺ e over the task rows (IK), into `out`.
    pub(crate) fn dls_step(&mut self, task: &TaskSpace, e: &Vector6<f64>, lambda: f64, out: &mut [f64]) -> Result<(), ModelError> {
        self.solver.resolve(&self.kin.jacobian, task, e, lambda, 0.0, &[], out)
    }
}

/// τ_i += Σ_rows J[r, i] f[r] for any 6×n Jacobian.
pub(crate) fn add_jt(j: &Matrix6xX<f64>, task: &TaskSpace, f: &Vector6<f64>, tau: &mut [f64]) {
    for (i, t) in tau.iter_mut().enumerate() {
        let mut s = 0.0;
        for &r in task.selected() {
            s += j[(r, i)] * f[r];
        }
        *t += s;
    }
}

/// §8.2 the null-space joint motion z that a task-space solve adds through
/// the projector, q̈ = J⁺ b + (I − J⁺J) z ([`ResolvedAcceleration`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NullMotion<'a> {
    /// No null-space term: q̈ = J⁺ b.
    None,
    /// z = −k q̇: damping k [1/s] of the self-motion, with the joint velocity q̇.
    Damping {
        /// Damping k [1/s].
        k: f64,
        /// Joint velocity q̇ [rad/s or m/s], n entries.
        qd: &'a [f64],
    },
    /// A given z (n entries) [rad/s² or m/s²].
    Vector(&'a [f64]),
}

/// §9 the damped least-squares inverse over a row selection,
/// J⁺ = J_sᵀ (J_s J_sᵀ + λ² I)⁻¹ by an in-place Cholesky factorisation of the
/// m×m matrix (buffers of the largest task, m = 6), with the projector
/// I − J⁺J built from the same factor. No allocation per call.
#[derive(Debug, Clone)]
pub(crate) struct TaskSolver {
    a: DMatrix<f64>,
    y: DVector<f64>,
    y2: DVector<f64>,
}

impl TaskSolver {
    pub(crate) fn new() -> Self {
        TaskSolver { a: DMatrix::zeros(6, 6), y: DVector::zeros(6), y2: DVector::zeros(6) }
    }

    /// Factors A = J_s J_sᵀ + λ² I (m×m, top-left block of the 6×6 buffer).
    /// Errors when A is not positive definite (J_s singular and λ = 0).
    pub(crate) fn factor(&mut self, j: &Matrix6xX<f64>, task: &TaskSpace, lambda: f64) -> Result<(), ModelError> {
        let rows = task.selected();
        let m = rows.len();
        let n = j.ncols();
        for (a, &ra) in rows.iter().enumerate() {
            for (c, &rc) in rows.iter().enumerate().take(a + 1) {
                let mut s = 0.0;
                for k in 0..n {
                    s += j[(ra, k)] * j[(rc, k)];
                }
                self.a[(a, c)] = s;
            }
            self.a[(a, a)] += lambda * lambda;
        }
        cholesky_factor_block(&mut self.a, m).ok_or(ModelError::Singular("task Jacobian J Jᵀ (singular pose)"))
    }

    /// out = J⁺ b_s + (I − J⁺J) z with the factor of the last
    /// [`TaskSolver::factor`] (same `j` and `task`); the null-space term only
    /// when m < n (for m = n, I − J⁺J vanishes up to the damping).
    pub(crate) fn solve(&mut self, j: &Matrix6xX<f64>, task: &TaskSpace, b: &Vector6<f64>, null: NullMotion<'_>, out: &mut [f64]) {
        let rows = task.selected();
        let m = rows.len();
        let n = j.ncols();
        for (a, &ra) in rows.iter().enumerate() {
            self.y[a] = b[ra];
        }
        cholesky_solve_block(&self.a, m, &mut self.y);
        let z = match null {
            NullMotion::Damping { k, qd } if k != 0.0 && m < n => Some(qd),
            NullMotion::Vector(z) if m < n => Some(z),
            _ => None,
        };
        if let Some(z) = z {
            // y2 = (J Jᵀ)⁻¹ J z for the projection J⁺ J z (z = q̇ for damping).
            for (a, &ra) in rows.iter().enumerate() {
                let mut s = 0.0;
                for k in 0..n {
                    s += j[(ra, k)] * z[k];
                }
                self.y2[a] = s;
            }
            cholesky_solve_block(&self.a, m, &mut self.y2);
        }
        for (k, o) in out.iter_mut().enumerate().take(n) {
            let mut s = 0.0;
            for (a, &ra) in rows.iter().enumerate() {
                s += j[(ra, k)] * self.y[a];
            }
            if let Some(z) = z {
                let mut p = 0.0;
                for (a, &ra) in rows.iter().enumerate() {
                    p += j[(ra, k)] * self.y2[a];
                }
                match null {
                    // (I − J⁺J)(−k q̇) = −k (q̇ − J⁺J q̇).
                    NullMotion::Damping { k: k_null, .. } => s -= k_null * (z[k] - p),
                    _ => s += z[k] - p,
                }
            }
            *o = s;
        }
    }

    /// [`TaskSolver::factor`] then [`TaskSolver::solve`] with z = −k_null q̇.
    #[allow(clippy::too_many_arguments)]
    fn resolve(
        &mut self,
        j: &Matrix6xX<f64>,
        task: &TaskSpace,
        b: &Vector6<f64>,
        lambda: f64,
        k_null: f64,
        qd: &[f64],
        out: &mut [f64],
    ) -> Result<(), ModelError> {
        self.factor(j, task, lambda)?;
        self.solve(j, task, b, NullMotion::Damping { k: k_null, qd }, out);
        Ok(())
    }
}

/// First-order low-pass filter of the force-sensor wrench,
/// F̄ₖ = F̄ₖ₋₁ + α (Fₖ − F̄ₖ₋₁), α = dt / (dt + 1/(2π f_c)); `None` cut-off =
/// pass-through. Stateful; the first sample after a reset initialises it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WrenchFilter {
    /// Cut-off frequency f_c \[Hz\] (`None`: no filtering).
    pub cutoff_hz: Option<f64>,
    state: Option<Vector6<f64>>,
}

impl WrenchFilter {
    /// A filter with cut-off `cutoff_hz` \[Hz\] or none.
    pub fn new(cutoff_hz: Option<f64>) -> Self {
        WrenchFilter { cutoff_hz, state: None }
    }

    /// Filters one sample taken `dt` \[s\] after the previous one.
    pub fn apply(&mut self, dt: f64, w: &Vector6<f64>) -> Vector6<f64> {
        match (self.cutoff_hz, self.state) {
            (Some(fc), Some(prev)) if fc > 0.0 => {
                let tau = 1.0 / (2.0 * std::f64::consts::PI * fc);
                let alpha = dt / (dt + tau);
                let next = prev + (w - prev) * alpha;
                self.state = Some(next);
                next
            }
            _ => {
                self.state = Some(*w);
                *w
            }
        }
    }

    /// Forgets the state.
    pub fn reset(&mut self) {
        self.state = None;
    }
}

/// Entry check of `out` and `reference.joint` lengths.
pub(crate) fn check_out(n: usize, out: &[f64]) -> Result<(), ModelError> {
    if out.len() == n {
        Ok(())
    } else {
        Err(ModelError::WrongLength { what: "out", got: out.len(), expected: n })
    }
}

/// Checks a per-joint gain vector (length n, finite, ≥ 0).
pub(crate) fn check_joint_gains(what: &'static str, g: &[f64], n: usize) -> Result<(), ModelError> {
    if g.len() != n {
        return Err(ModelError::WrongLength { what, got: g.len(), expected: n });
    }
    for &v in g {
        crate::error::non_negative(what, v)?;
    }
    Ok(())
}

/// Checks a task gain vector (finite, ≥ 0).
pub(crate) fn check_task_gains(what: &'static str, g: &Vector6<f64>) -> Result<(), ModelError> {
    for &v in g.iter() {
        crate::error::non_negative(what, v)?;
    }
    Ok(())
}

/// The force reading, or the error naming the controller.
pub(crate) fn wrench_of(s: &SensedState, controller: &'static str) -> Result<Vector6<f64>, ControlError> {
    s.wrench.ok_or(ControlError::MissingForceSensor { controller })
}

/// Task-row listing of the selected entries of a `Vector6` (for [`Param`]).
pub(crate) fn task_values(task: &TaskSpace, v: &Vector6<f64>) -> Vec<f64> {
    task.selected().iter().map(|&r| v[r]).collect()
}

/// The task rows as numbers (for [`Param`]).
pub(crate) fn task_param(task: &TaskSpace) -> Param {
    Param { name: "task_rows", values: task.selected().iter().map(|&r| r as f64).collect(), unit: "row index (0-2 x,y,z; 3-5 rot)" }
}
