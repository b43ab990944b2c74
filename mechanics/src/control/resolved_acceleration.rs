//! §9.1.3 dynamic control in task space and §8.2 its use on a redundant arm:
//! the resolved-acceleration law, once.
//!
//! ẍ* = ẍ_d + K_v (ẋ_d − J q̇) + K_p e − J̇ q̇,  e = [p_d − p; rotation_vector(R_d Rᵀ)]
//! ([`crate::transforms::pose_error`]), over the task rows;
//! q̈* = J⁺ ẍ* + (I − J⁺J) z;
//! τ = M̂(q) q̈* + ĥ(q, q̇) + ĝ(q) (+ τ̂_f(q̇)) by one RNEA pass on the
//! controller's own model.
//!
//! With an exact model every task row obeys ë + K_v ė + K_p e = 0; for m < n
//! the null-space term z moves the arm without moving the hand. Two parts
//! plug in:
//! - the inverse J⁺ and its projector ([`TaskInverse`]):
//!   [`DampedLeastSquares`] (J_sᵀ(J_s J_sᵀ + λ² I)⁻¹ by Cholesky, a constant
//!   λ) or [`SvdInverse`] (§8.1 [`Pseudoinverse`] by SVD: plain, damped near a
//!   singularity by [`PinvOptions`], or inertia-weighted by [`Weighting`],
//!   with the exact projector);
//! - the null-space term z ([`NullSpaceTerm`]): [`NullDamping`] (z = −k q̇;
//!   k = 0 for none) or [`Objectives`] (z = Σ k ∇H − k_v q̇, the §8.2
//!   secondary objectives of [`Secondary`], on the SVD of [`SvdInverse`]).
//!
//! [`ResolvedAcceleration::new`] (damped least squares λ = 1e-4, null-space
//! damping 10 /s) is the §9 (c) task-space controller of the contact scenes;
//! [`RedundantResolvedAcceleration`] (SVD inverse, secondary objectives) is the
//! same law as the redundancy scenes run it.

use nalgebra::{DMatrix, Matrix6xX, SMatrix, SVector, Vector6};

use super::{
    check_out, check_task_gains, task_param, task_values, CommandKind, ControlError, ControlModel, Controller,
    NullMotion, Param, Reference, SensedState, TaskSolver, TaskSpace,
};
use crate::chain::{Data, Model};
use crate::error::ModelError;
use crate::redundancy::{PinvOptions, Pseudoinverse, Secondary, SecondaryState};
use crate::trajectory::HandReference;
use crate::transforms::pose_error;

/// §8.1 the inverse J⁺ of the task Jacobian (and its null-space projector)
/// that [`ResolvedAcceleration`] uses: q̈ = J⁺ b + (I − J⁺J) z.
pub trait TaskInverse: std::fmt::Debug + Clone + Send {
    /// Its parameters, for reports.
    fn params(&self) -> Vec<Param>;

    /// Whether [`TaskInverse::compute`] reads M̂(q) (an inertia-weighted inverse).
    fn weighted(&self) -> bool {
        false
    }

    /// Checks that it fits a task of `task.dim()` rows on `n` joints.
    fn check_sizes(&self, _task: &TaskSpace, _n: usize) -> Result<(), ModelError> {
        Ok(())
    }

    /// J⁺ of the task rows of the 6×n hand Jacobian `j` (Σ0) at this tick;
    /// `mass` is M̂(q) when [`TaskInverse::weighted`] (else not evaluated).
    fn compute(&mut self, j: &Matrix6xX<f64>, task: &TaskSpace, mass: &DMatrix<f64>) -> Result<(), ModelError>;

    /// out = J⁺ b_s + (I − J⁺J) z for the task rows b_s of `b` and the null
    /// motion `null`, with the J⁺ of the last [`TaskInverse::compute`].
    fn resolve(&mut self, j: &Matrix6xX<f64>, task: &TaskSpace, b: &Vector6<f64>, null: NullMotion<'_>, out: &mut [f64]);
}

/// §8.2 the null-space term z of [`ResolvedAcceleration`], evaluated at each
/// tick after the inverse `I` (whose decomposition it may use).
pub trait NullSpaceTerm<I>: std::fmt::Debug + Clone + Send {
    /// Its parameters, for reports.
    fn params(&self) -> Vec<Param>;

    /// z at (q, q̇), from the kinematics `kin` (J, frames) of the tick and the
    /// inverse computed at it.
    fn evaluate<'a>(&'a mut self, model: &Model, kin: &Data, q: &[f64], qd: &'a [f64], inverse: &I) -> NullMotion<'a>;
}

/// §9 the damped least-squares inverse J⁺ = J_sᵀ (J_s J_sᵀ + λ² I)⁻¹ with a
/// constant λ \[m\] (exact J⁺ of a full-rank J_s for λ = 0), by Cholesky of
/// the m×m matrix; the projector is I − J⁺J with the same J⁺.
#[derive(Debug, Clone)]
pub struct DampedLeastSquares {
    /// Damping λ \[m\] (≥ 0).
    pub lambda: f64,
    solver: TaskSolver,
}

impl DampedLeastSquares {
    /// The inverse with damping `lambda` \[m\] (finite, ≥ 0).
    pub fn new(lambda: f64) -> Result<Self, ModelError> {
        crate::error::non_negative("lambda", lambda)?;
        Ok(DampedLeastSquares { lambda, solver: TaskSolver::new() })
    }
}

impl TaskInverse for DampedLeastSquares {
    fn params(&self) -> Vec<Param> {
        vec![Param::new("lambda", &[self.lambda], "m")]
    }

    fn compute(&mut self, j: &Matrix6xX<f64>, task: &TaskSpace, _mass: &DMatrix<f64>) -> Result<(), ModelError> {
        self.solver.factor(j, task, self.lambda)
    }

    fn resolve(&mut self, j: &Matrix6xX<f64>, task: &TaskSpace, b: &Vector6<f64>, null: NullMotion<'_>, out: &mut [f64]) {
        self.solver.solve(j, task, b, null, out);
    }
}

/// §8.2 how [`SvdInverse`] weights the joint accelerations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Weighting {
    /// Plain (damped) pseudo-inverse: minimum ‖q̈‖.
    #[default]
    Identity,
    /// Inertia-weighted J⁺_M = M⁻¹Jᵀ(JM⁻¹Jᵀ)⁻¹ (minimum q̈ᵀMq̈, dynamically
    /// consistent null space); M̂(q) by CRBA every tick.
    Inertia,
}

/// §8.1 the pseudo-inverse of an m = `M` row task on n = `N` joints by SVD
/// ([`Pseudoinverse`]): Moore–Penrose, damped near a singularity per its
/// [`PinvOptions`], or inertia-weighted ([`Weighting::Inertia`]); the
/// projector is exact (J P = 0), so null-space motion never moves the hand.
#[derive(Debug, Clone)]
pub struct SvdInverse<const M: usize, const N: usize> {
    /// SVD, J⁺, projector and report of the last tick.
    pub pinv: Pseudoinverse<M, N>,
    /// Weighting of the inverse.
    pub weighting: Weighting,
    /// Task Jacobian S J of the last tick (m×n).
    pub task_jacobian: SMatrix<f64, M, N>,
    /// Task rows of the last tick.
    pub rows: [usize; M],
    mass: SMatrix<f64, N, N>,
}

impl<const M: usize, const N: usize> SvdInverse<M, N> {
    /// Unweighted, with `options` (damping schedule, rank tolerance).
    pub fn new(options: PinvOptions) -> Self {
        SvdInverse {
            pinv: Pseudoinverse::new(options),
            weighting: Weighting::Identity,
            task_jacobian: SMatrix::zeros(),
            rows: [0; M],
            mass: SMatrix::zeros(),
        }
    }

    /// With the weighting `weighting`.
    pub fn with_weighting(mut self, weighting: Weighting) -> Self {
        self.weighting = weighting;
        self
    }
}

impl<const M: usize, const N: usize> TaskInverse for SvdInverse<M, N> {
    fn params(&self) -> Vec<Param> {
        let o = &self.pinv.options;
        vec![
            Param::new("damping_threshold", &[o.damping_threshold], "m/rad"),
            Param::new("max_damping", &[o.max_damping], "m/rad"),
            Param::new("inertia_weighting", &[(self.weighting == Weighting::Inertia) as u8 as f64], "bool"),
        ]
    }

    fn weighted(&self) -> bool {
        self.weighting == Weighting::Inertia
    }

    fn check_sizes(&self, task: &TaskSpace, n: usize) -> Result<(), ModelError> {
        if n != N {
            return Err(ModelError::WrongLength { what: "SVD inverse joints N", got: N, expected: n });
        }
        if task.dim() != M || M > N {
            return Err(ModelError::WrongLength { what: "SVD inverse task rows M (task rows, <= joints)", got: M, expected: task.dim() });
        }
        Ok(())
    }

    fn compute(&mut self, j: &Matrix6xX<f64>, task: &TaskSpace, mass: &DMatrix<f64>) -> Result<(), ModelError> {
        self.check_sizes(task, j.ncols())?;
        for (r, &row) in task.selected().iter().enumerate() {
            self.rows[r] = row;
            for c in 0..N {
                self.task_jacobian[(r, c)] = j[(row, c)];
            }
        }
        match self.weighting {
            Weighting::Identity => {
                self.pinv.compute(&self.task_jacobian);
            }
            Weighting::Inertia => {
                for r in 0..N {
                    for c in 0..N {
                        self.mass[(r, c)] = mass[(r, c)];
                    }
                }
                self.pinv.compute_weighted(&self.task_jacobian, &self.mass)?;
            }
        }
        Ok(())
    }

    fn resolve(&mut self, _j: &Matrix6xX<f64>, _task: &TaskSpace, b: &Vector6<f64>, null: NullMotion<'_>, out: &mut [f64]) {
        let rows = self.rows;
        let xref = SVector::<f64, M>::from_fn(|r, _| b[rows[r]]);
        let qdd = match null {
            NullMotion::None => self.pinv.pinv * xref,
            NullMotion::Damping { k, qd } => {
                let z = SVector::<f64, N>::zeros() - SVector::<f64, N>::from_column_slice(qd) * k;
                self.pinv.pinv * xref + self.pinv.null_projector * z
            }
            NullMotion::Vector(z) => self.pinv.pinv * xref + self.pinv.null_projector * SVector::<f64, N>::from_column_slice(z),
        };
        out.copy_from_slice(qdd.as_slice());
    }
}

/// §8.2 null-space damping z = −k q̇ [1/s] that keeps the self-motion from
/// drifting; k = 0: no null-space term.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NullDamping {
    /// k [1/s] (≥ 0).
    pub k: f64,
}

impl<I> NullSpaceTerm<I> for NullDamping {
    fn params(&self) -> Vec<Param> {
        vec![Param::new("k_null", &[self.k], "1/s")]
    }

    fn evaluate<'a>(&'a mut self, _: &Model, _: &Data, _: &[f64], qd: &'a [f64], _: &I) -> NullMotion<'a> {
        if self.k == 0.0 {
            NullMotion::None
        } else {
            NullMotion::Damping { k: self.k, qd }
        }
    }
}

/// §8.2 secondary objectives in the null space, z = Σ k ∇H − k_v q̇
/// ([`Secondary`]: joint limits, manipulability, an obstacle point; gains
/// giving rad/s²) with the null-space damping k_v [1/s]; on the SVD of an
/// [`SvdInverse`] (of the unweighted J when the inverse is inertia-weighted).
#[derive(Debug, Clone)]
pub struct Objectives<const M: usize, const N: usize> {
    /// The objectives and their gains.
    pub secondary: Secondary,
    /// Null-space joint-velocity damping k_v [1/s].
    pub damping: f64,
    /// Manipulability, nearest obstacle point and z of the last tick.
    pub state: SecondaryState<N>,
    plain: Pseudoinverse<M, N>,
    z: SVector<f64, N>,
}

impl<const M: usize, const N: usize> Objectives<M, N> {
    /// `secondary` with null-space damping `damping` [1/s] (≥ 0).
    pub fn new(secondary: Secondary, damping: f64) -> Result<Self, ModelError> {
        crate::error::non_negative("null_damping", damping)?;
        Ok(Objectives { secondary, damping, state: SecondaryState::default(), plain: Pseudoinverse::default(), z: SVector::zeros() })
    }
}

impl<const M: usize, const N: usize> NullSpaceTerm<SvdInverse<M, N>> for Objectives<M, N> {
    fn params(&self) -> Vec<Param> {
        let s = &self.secondary;
        let obstacle = s.obstacle.map_or(0.0, |(_, k)| k);
        vec![
            Param::new("null_damping", &[self.damping], "1/s"),
            Param::new("joint_limit_gain", &[s.joint_limit_gain], "rad/s² per unit ∇H"),
            Param::new("manipulability_gain", &[s.manipulability_gain], "rad/s² per unit ∇H"),
            Param::new("obstacle_gain", &[obstacle], "rad/s² per unit ∇H"),
        ]
    }

    fn evaluate<'a>(&'a mut self, model: &Model, kin: &Data, q: &[f64], qd: &'a [f64], inverse: &SvdInverse<M, N>) -> NullMotion<'a> {
        let svd = match inverse.weighting {
            Weighting::Identity => &inverse.pinv,
            Weighting::Inertia => {
                // The gradients need the SVD of the unweighted J.
                self.plain.options = inverse.pinv.options;
                self.plain.compute_pinv(&inverse.task_jacobian);
                &self.plain
            }
        };
        self.secondary.evaluate(model, kin, q, &inverse.rows, svd, &mut self.state);
        self.z = self.state.z - SVector::<f64, N>::from_column_slice(qd) * self.damping;
        NullMotion::Vector(self.z.as_slice())
    }
}

/// §9.1.3 / §8.2 resolved-acceleration control (see the file doc for the
/// law): task gains `Vector6` diagonals ([`TaskSpace`] layout), a pluggable
/// inverse `I` and null-space term `Z`. Reads `reference.hand`; outputs
/// torques. Every buffer is made at construction; a tick allocates nothing.
#[derive(Debug, Clone)]
pub struct ResolvedAcceleration<I = DampedLeastSquares, Z = NullDamping> {
    /// Task position gains K_p [1/s²].
    pub kp: Vector6<f64>,
    /// Task velocity gains K_v [1/s].
    pub kv: Vector6<f64>,
    /// Friction compensation τ̂_f at the sensed q̇.
    pub friction_compensation: bool,
    /// The inverse J⁺ and its projector.
    pub inverse: I,
    /// The null-space term z.
    pub null_space: Z,
    task: TaskSpace,
    cm: ControlModel,
    error: Vector6<f64>,
    velocity_error: Vector6<f64>,
}

/// §8.2 the resolved-acceleration law as the redundancy scenes run it: the
/// SVD pseudo-inverse and secondary objectives in the null space.
pub type RedundantResolvedAcceleration<const M: usize, const N: usize> = ResolvedAcceleration<SvdInverse<M, N>, Objectives<M, N>>;

impl ResolvedAcceleration {
    /// §9 (c) task-space computed torque with task gains (finite, ≥ 0) on the
    /// rows of `task`: damped least squares λ = 1e-4 m, null-space damping
    /// k_null = 10 /s (for m < n), no friction compensation.
    pub fn new(model: Model, task: TaskSpace, kp: Vector6<f64>, kv: Vector6<f64>) -> Result<Self, ModelError> {
        Self::with_parts(model, task, kp, kv, DampedLeastSquares::new(1e-4)?, NullDamping { k: 10.0 })
    }

    /// Critically damped task error dynamics of natural frequency ω [rad/s].
    pub fn critically_damped(model: Model, task: TaskSpace, omega: f64) -> Result<Self, ModelError> {
        crate::error::positive("omega", omega)?;
        Self::new(model, task, Vector6::repeat(omega * omega), Vector6::repeat(2.0 * omega))
    }
}

impl<const M: usize, const N: usize> ResolvedAcceleration<SvdInverse<M, N>, Objectives<M, N>> {
    /// §8.2 the law for an n = `N` joint `model` on the m = `M` task `rows`
    /// (strictly increasing indices into [v; ω]) with K_p = `kp` [1/s²] and
    /// K_v = `kd` [1/s] on every row, null-space damping `null_damping`
    /// [1/s]: unweighted SVD inverse with [`PinvOptions::default`], no
    /// secondary objective. Errors when n ≠ N, M > N, a row is invalid or a
    /// gain is negative.
    pub fn redundant(model: Model, rows: [usize; M], kp: f64, kd: f64, null_damping: f64) -> Result<Self, ModelError> {
        crate::error::non_negative("kp", kp)?;
        crate::error::non_negative("kd", kd)?;
        let task = TaskSpace::rows(&rows)?;
        let null_space = Objectives::new(Secondary::none(), null_damping)?;
        Self::with_parts(model, task, Vector6::repeat(kp), Vector6::repeat(kd), SvdInverse::new(PinvOptions::default()), null_space)
    }

    /// Sets the secondary objectives.
    pub fn with_secondary(mut self, secondary: Secondary) -> Self {
        self.null_space.secondary = secondary;
        self
    }

    /// Sets the weighting of the inverse.
    pub fn with_weighting(mut self, weighting: Weighting) -> Self {
        self.inverse.weighting = weighting;
        self
    }

    /// Sets the pseudo-inverse options (damping, rank tolerance).
    pub fn with_pinv_options(mut self, options: PinvOptions) -> Self {
        self.inverse.pinv.options = options;
        self
    }
}

impl<I: TaskInverse, Z: NullSpaceTerm<I>> ResolvedAcceleration<I, Z> {
    /// The law on `model` and the rows of `task` with task gains `kp`
    /// [1/s²], `kv` [1/s] (finite, ≥ 0), inverse `inverse` and null-space
    /// term `null_space`. Errors on a negative gain or an inverse that does
    /// not fit the task.
    pub fn with_parts(model: Model, task: TaskSpace, kp: Vector6<f64>, kv: Vector6<f64>, inverse: I, null_space: Z) -> Result<Self, ModelError> {
        check_task_gains("kp", &kp)?;
        check_task_gains("kv", &kv)?;
        inverse.check_sizes(&task, model.dof())?;
        Ok(ResolvedAcceleration {
            kp,
            kv,
            friction_compensation: false,
            inverse,
            null_space,
            task,
            cm: ControlModel::new(model),
            error: Vector6::zeros(),
            velocity_error: Vector6::zeros(),
        })
    }

    /// The task rows.
    pub fn task(&self) -> &TaskSpace {
        &self.task
    }

    /// The controller's model and its kinematics at the last tick (hand pose,
    /// J, J̇).
    pub fn control_model(&self) -> &ControlModel {
        &self.cm
    }

    /// q̈* of the last tick [rad/s² or m/s²].
    pub fn qdd(&self) -> &[f64] {
        &self.cm.qdd
    }

    /// Pose error e = [p_d − p; rotation_vector(R_d Rᵀ)] of the last tick
    /// [m; rad] (all six rows; the law uses the task rows).
    pub fn task_error(&self) -> &Vector6<f64> {
        &self.error
    }

    /// Velocity error ė = ẋ_d − J q̇ of the last tick [m/s; rad/s].
    pub fn task_velocity_error(&self) -> &Vector6<f64> {
        &self.velocity_error
    }

    /// One tick of the law at (q, q̇) towards `reference` (Σ0, rows [v; ω]):
    /// writes τ into `tau` (q̈* into [`ResolvedAcceleration::qdd`]).
    /// Allocation-free; errors on wrong lengths, a singular task Jacobian
    /// (damped least squares with λ = 0) or a non-positive-definite M̂
    /// (inertia weighting).
    pub fn tick(&mut self, q: &[f64], qd: &[f64], reference: &HandReference, tau: &mut [f64]) -> Result<(), ModelError> {
        let n = self.cm.dof();
        for (what, got) in [("q", q.len()), ("qd", qd.len()), ("tau", tau.len())] {
            if got != n {
                return Err(ModelError::WrongLength { what, got, expected: n });
            }
        }
        let jdqd = self.cm.jacobian_dot(q, qd)?;
        self.error = pose_error(&reference.pose(), &self.cm.kin.hand);
        let xd = self.cm.hand_velocity(qd);
        let mut b = Vector6::zeros();
        for k in 0..6 {
            self.velocity_error[k] = reference.velocity[k] - xd[k];
            b[k] = reference.acceleration[k] + self.kv[k] * self.velocity_error[k] + self.kp[k] * self.error[k] - jdqd[k];
        }
        if self.inverse.weighted() {
            self.cm.mass(q)?;
        }
        self.inverse.compute(&self.cm.kin.jacobian, &self.task, &self.cm.m)?;
        let null = self.null_space.evaluate(&self.cm.model, &self.cm.kin, q, qd, &self.inverse);
        self.inverse.resolve(&self.cm.kin.jacobian, &self.task, &b, null, &mut self.cm.qdd);
        self.cm.inverse_dynamics_of_qdd(q, qd)?;
        for (i, t) in tau.iter_mut().enumerate() {
            let mut x = self.cm.bias[i];
            if self.friction_compensation {
                x += self.cm.friction(i, qd[i]);
            }
            *t = x;
        }
        Ok(())
    }
}

impl<I: TaskInverse, Z: NullSpaceTerm<I>> Controller for ResolvedAcceleration<I, Z> {
    fn name(&self) -> &'static str {
        "resolved_acceleration"
    }

    fn params(&self) -> Vec<Param> {
        let mut p = vec![
            task_param(&self.task),
            Param { name: "kp", values: task_values(&self.task, &self.kp), unit: "1/s²" },
            Param { name: "kv", values: task_values(&self.task, &self.kv), unit: "1/s" },
        ];
        p.extend(self.null_space.params());
        p.extend(self.inverse.params());
        p.push(Param::new("friction_compensation", &[self.friction_compensation as u8 as f64], "bool"));
        p
    }

    fn command_kind(&self) -> CommandKind {
        CommandKind::Torque
    }

    fn dof(&self) -> usize {
        self.cm.dof()
    }

    fn reset(&mut self) {}

    fn update(&mut self, _dt: f64, s: &SensedState, r: &Reference, out: &mut [f64]) -> Result<(), ControlError> {
        let n = self.cm.dof();
        s.check(n)?;
        check_out(n, out)?;
        self.tick(&s.q, &s.qd, &r.hand, out)?;
        Ok(())
    }
}
