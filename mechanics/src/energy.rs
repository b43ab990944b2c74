//! §6.3 energy of a mechanism in joint space: kinetic energy ½ q̇ᵀ M(q) q̇,
//! potential energy V(q), total energy T + V, and the power τᵀq̇ the joints
//! put in (along any motion d/dt (T + V) = τᵀq̇ when no friction acts); the
//! potential energy of a chain [`Model`] ([`potential_energy`], and
//! `impl PotentialEnergy for Model`). Generic over [`Dynamics`], like
//! `mechanics/src/integrate.rs`; it uses the chapter-6 folder
//! (`mechanics/src/dynamics/`), which does not use it.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use crate::chain::Model;
use crate::dynamics::data::DynamicsData;
use crate::dynamics::Dynamics;
use crate::error::ModelError;

/// A mechanism whose potential energy V(q) \[J\] can be evaluated (gravity;
/// springs, if a model has them). Its zero is the model's choice (the builtin
/// planar arms: height y = 0 of Σ0); only differences matter. Then
/// g(q) = ∂V/∂q, the gravity term of [`Dynamics::bias_into`].
pub trait PotentialEnergy: Dynamics {
    /// V(q) \[J\] for joint positions `q` (length [`Dynamics::dof`]), using the
    /// model's workspace for any kinematics it needs.
    fn potential_energy_at(&self, data: &mut Self::Data, q: &[f64]) -> f64;
}

/// Reusable buffers for [`kinetic_energy`] and [`total_energy`] (no allocation per call).
#[derive(Debug, Clone)]
pub struct EnergyWork {
    m: DMatrix<f64>,
    v: DVector<f64>,
}

impl EnergyWork {
    /// Buffers for an n-joint model.
    pub fn new(n: usize) -> Self {
        EnergyWork { m: DMatrix::zeros(n, n), v: DVector::zeros(n) }
    }
}

fn check_len(what: &'static str, got: usize, expected: usize) -> Result<(), ModelError> {
    if got == expected {
        Ok(())
    } else {
        Err(ModelError::WrongLength { what, got, expected })
    }
}

/// §6.3 kinetic energy T = ½ q̇ᵀ M(q) q̇ \[J\] of any [`Dynamics`] model.
/// Errors when q, q̇ or the workspace do not have the model's dof.
pub fn kinetic_energy<D: Dynamics>(
    model: &D,
    data: &mut D::Data,
    work: &mut EnergyWork,
    q: &[f64],
    qd: &[f64],
) -> Result<f64, ModelError> {
    let n = model.dof();
    check_len("q", q.len(), n)?;
    check_len("qd", qd.len(), n)?;
    check_len("energy work", work.v.len(), n)?;
    model.mass_matrix_into(data, q, &mut work.m);
    work.v.copy_from_slice(qd);
    let mut t = 0.0;
    for i in 0..n {
        let mut row = 0.0;
        for j in 0..n {
            row += work.m[(i, j)] * work.v[j];
        }
        t += work.v[i] * row;
    }
    Ok(0.5 * t)
}

/// §6.3 total mechanical energy E = T + V \[J\] of a model with a potential.
pub fn total_energy<D: PotentialEnergy>(
    model: &D,
    data: &mut D::Data,
    work: &mut EnergyWork,
    q: &[f64],
    qd: &[f64],
) -> Result<f64, ModelError> {
    let t = kinetic_energy(model, data, work, q, qd)?;
    Ok(t + model.potential_energy_at(data, q))
}

/// §6.3 mechanical power the joint torques put in, P = τᵀ q̇ \[W\]
/// (N·m · rad/s for revolute joints, N · m/s for prismatic ones).
/// Panics if the lengths differ.
pub fn power(tau: &[f64], qd: &[f64]) -> f64 {
    assert_eq!(tau.len(), qd.len(), "power: tau and qd lengths differ");
    tau.iter().zip(qd).map(|(t, v)| t * v).sum()
}

/// §6.3 potential energy of a chain V(q) = −Σ_i m_i gᵀ p_ci, in J (p_ci the
/// centre of mass of link i in the reference frame; zero at the reference
/// origin's height), so that g(q) = ∂V/∂q.
pub fn potential_energy(model: &Model, data: &mut DynamicsData, q: &[f64]) -> Result<f64, ModelError> {
    data.check(model, &[("q", q.len())])?;
    let mut first_moment = Vector3::zeros();
    let mut rot = Matrix3::identity();
    let mut pos = Vector3::zeros();
    for (lc, &qi) in data.links.iter().zip(q) {
        let (r, p) = lc.relative(qi);
        pos += rot * p;
        rot *= r;
        first_moment += (rot * lc.com + pos) * lc.mass;
    }
    Ok(-data.gravity.dot(&first_moment))
}

/// §6.3 V(q) of a chain ([`potential_energy`]); panics on a wrong length of q.
impl PotentialEnergy for Model {
    fn potential_energy_at(&self, data: &mut DynamicsData, q: &[f64]) -> f64 {
        match potential_energy(self, data, q) {
            Ok(v) => v,
            Err(e) => panic!("{}: potential_energy_at: {e}", self.name()),
        }
    }
}
