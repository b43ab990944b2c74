//! §6 dynamics: the joint-space equation of motion
//! M(q) q̈ + h(q, q̇) + g(q) = τ as the interface controllers, integrators and
//! the simulation's model-vs-physics checks use ([`Dynamics`], with forward
//! dynamics by Cholesky of M, [`forward_dynamics`]), and the chapter-6
//! algorithms of a serial chain, one file each:
//!
//! | file | book | what |
//! |---|---|---|
//! | [`data`] | §6 | the shared workspace [`data::DynamicsData`] (joint frames, buffers) and [`data::ExternalLoads`] |
//! | [`rnea`] | §6.2.2, §6.4 | recursive Newton–Euler τ = RNEA(q, q̇, q̈); h, g; M(q) by the unit-vector method (§6.4.2) |
//! | [`crba`] | §6.4.2 | M(q) by the composite-rigid-body algorithm |
//! | [`aba`] | §6 | forward dynamics by the articulated-body algorithm |
//! | [`coriolis`] | §6.3 | the Coriolis matrix C(q, q̇), Ṁ − 2C skew |
//! | `chain.rs` | §6 | `impl Dynamics` and `impl PotentialEnergy` for a chain `Model`, its teaching forms (`Model::rne`, …) |
//!
//! Dependencies point one way: the algorithm files use [`data`] (and this
//! file's trait), not each other; `chain.rs` alone ties them together.
//! Outside the folder, and using it (never used by it): the §6.3 energy
//! (`mechanics/src/energy.rs`, kinetic and potential energy of any
//! [`Dynamics`] model and of a chain), the §6 integrators
//! (`mechanics/src/integrate.rs`), joint friction
//! (`mechanics/src/friction.rs`) and the Lagrange closed forms of the
//! textbook arms (`mechanics/src/arms/`).

pub mod aba;
mod chain;
pub mod coriolis;
pub mod crba;
pub mod data;
pub mod rnea;

use nalgebra::{DMatrix, DVector};

use crate::error::ModelError;

/// A mechanism whose joint-space dynamics M(q) q̈ + h(q, q̇) + g(q) = τ can be
/// evaluated. The model is immutable; scratch space lives in `Data`, made once
/// by [`Dynamics::make_data`] and reused for every call (no allocation per call).
///
/// Slices are joint-space vectors of length [`Dynamics::dof`]: q [rad or m],
/// q̇ [rad/s or m/s]; outputs in N·m (revolute) or N (prismatic).
pub trait Dynamics {
    /// Per-call workspace.
    type Data;
    /// Number of joints n.
    fn dof(&self) -> usize;
    /// A fresh workspace for this model.
    fn make_data(&self) -> Self::Data;
    /// Writes the n×n inertia matrix M(q) into `m`.
    fn mass_matrix_into(&self, data: &mut Self::Data, q: &[f64], m: &mut DMatrix<f64>);
    /// Writes h(q, q̇) + g(q) (Coriolis, centrifugal and gravity torques) into `out`.
    fn bias_into(&self, data: &mut Self::Data, q: &[f64], qd: &[f64], out: &mut DVector<f64>);
    /// §6 inverse dynamics τ = M(q) q̈ + h(q, q̇) + g(q) into `out`. The default
    /// forms M (in the n×n scratch `m`) and the bias; serial chains override
    /// it with one recursive Newton–Euler pass (§6.4), which needs neither.
    fn inverse_dynamics_into(
        &self,
        data: &mut Self::Data,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        m: &mut DMatrix<f64>,
        out: &mut DVector<f64>,
    ) {
        self.mass_matrix_into(data, q, m);
        self.bias_into(data, q, qd, out);
        for i in 0..q.len() {
            let mut s = 0.0;
            for j in 0..q.len() {
                s += m[(i, j)] * qdd[j];
            }
            out[i] += s;
        }
    }
}

/// Reusable buffers for [`forward_dynamics`]: q̈ = M⁻¹(τ − h − g) by Cholesky.
#[derive(Debug, Clone)]
pub struct ForwardDynamicsWork {
    m: DMatrix<f64>,
    rhs: DVector<f64>,
}

impl ForwardDynamicsWork {
    /// Buffers for an n-joint model.
    pub fn new(n: usize) -> Self {
        ForwardDynamicsWork { m: DMatrix::zeros(n, n), rhs: DVector::zeros(n) }
    }
}

/// §6 forward dynamics q̈ = M(q)⁻¹ (τ − h(q, q̇) − g(q)) via an in-place
/// Cholesky factorisation of M; writes q̈ into `qdd`.
pub fn forward_dynamics<D: Dynamics>(
    model: &D,
    data: &mut D::Data,
    work: &mut ForwardDynamicsWork,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    qdd: &mut [f64],
) -> Result<(), ModelError> {
    let n = model.dof();
    model.mass_matrix_into(data, q, &mut work.m);
    model.bias_into(data, q, qd, &mut work.rhs);
    for i in 0..n {
        work.rhs[i] = tau[i] - work.rhs[i];
    }
    cholesky_solve_in_place(&mut work.m, &mut work.rhs).ok_or(ModelError::Singular("M(q)"))?;
    qdd.copy_from_slice(work.rhs.as_slice());
    Ok(())
}

/// Solves A x = b for symmetric positive definite A in place (A is overwritten
/// by its Cholesky factor, b by x). `None` when A is not positive definite.
pub fn cholesky_solve_in_place(a: &mut DMatrix<f64>, b: &mut DVector<f64>) -> Option<()> {
    let n = a.nrows();
    cholesky_factor_block(a, n)?;
    cholesky_solve_block(a, n, b);
    Some(())
}

/// In-place Cholesky factorisation A = L Lᵀ of the top-left m×m block of `a`
/// (lower triangle read and overwritten by L; the rest untouched). `None`
/// when that block is not positive definite. No allocation.
pub fn cholesky_factor_block(a: &mut DMatrix<f64>, m: usize) -> Option<()> {
    for j in 0..m {
        let mut d = a[(j, j)];
        for k in 0..j {
            d -= a[(j, k)] * a[(j, k)];
        }
        if !(d > 0.0) {
            return None;
        }
        let d = d.sqrt();
        a[(j, j)] = d;
        for i in j + 1..m {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= a[(i, k)] * a[(j, k)];
            }
            a[(i, j)] = s / d;
        }
    }
    Some(())
}

/// Solves L Lᵀ y = b in place (b's first m entries become y) with the factor
/// L from [`cholesky_factor_block`].
pub fn cholesky_solve_block(l: &DMatrix<f64>, m: usize, b: &mut DVector<f64>) {
    for i in 0..m {
        let mut s = b[i];
        for k in 0..i {
            s -= l[(i, k)] * b[k];
        }
        b[i] = s / l[(i, i)];
    }
    for i in (0..m).rev() {
        let mut s = b[i];
        for k in i + 1..m {
            s -= l[(k, i)] * b[k];
        }
        b[i] = s / l[(i, i)];
    }
}
