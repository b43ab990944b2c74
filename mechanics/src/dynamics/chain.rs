//! §6 a chain [`Model`] as a [`Dynamics`] model, so that controllers,
//! integrators and the simulation can use any chain: M(q) by CRBA
//! ([`super::crba`]), h + g and τ by RNEA ([`super::rnea`]); and the teaching
//! forms `Model::rne`, `inertia`, `gravload`, `coriolis`, `accel` (each
//! allocates a workspace). The one file that ties the algorithms to the
//! interface of [`super`]; nothing else in the folder imports it. (Its
//! potential energy, `impl PotentialEnergy for Model`, is in
//! `mechanics/src/energy.rs`.)

use nalgebra::{DMatrix, DVector};

use super::aba::aba;
use super::coriolis::coriolis_matrix;
use super::crba::crba;
use super::data::DynamicsData;
use super::rnea::{bias_torques, gravity_term, rnea};
use super::Dynamics;
use crate::chain::Model;
use crate::error::ModelError;

/// §6 joint-space dynamics of any chain: M(q) by the composite-rigid-body
/// algorithm ([`crba`]), h + g by RNEA with q̈ = 0
/// ([`bias_torques`]). The trait has no error path: these methods **panic**
/// when a slice or the workspace does not have the model's n entries (the
/// checked functions return the error instead).
impl Dynamics for Model {
    type Data = DynamicsData;

    fn dof(&self) -> usize {
        Model::dof(self)
    }

    fn make_data(&self) -> DynamicsData {
        DynamicsData::new(self)
    }

    fn mass_matrix_into(&self, data: &mut DynamicsData, q: &[f64], m: &mut DMatrix<f64>) {
        if let Err(e) = crba(self, data, q, m) {
            panic!("{}: mass_matrix_into: {e}", self.name());
        }
    }

    fn bias_into(&self, data: &mut DynamicsData, q: &[f64], qd: &[f64], out: &mut DVector<f64>) {
        if let Err(e) = bias_torques(self, data, q, qd, out.as_mut_slice()) {
            panic!("{}: bias_into: {e}", self.name());
        }
    }

    /// One RNEA pass ([`rnea`]); `_m` is not used.
    fn inverse_dynamics_into(
        &self,
        data: &mut DynamicsData,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        _m: &mut DMatrix<f64>,
        out: &mut DVector<f64>,
    ) {
        if let Err(e) = rnea(self, data, q, qd, qdd, out.as_mut_slice()) {
            panic!("{}: inverse_dynamics_into: {e}", self.name());
        }
    }
}

impl Model {
    /// §6.4 inverse dynamics τ = RNEA(q, q̇, q̈) with the model's gravity
    /// (teaching form of [`rnea`]; allocates a workspace).
    pub fn rne(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> Result<DVector<f64>, ModelError> {
        let mut data = DynamicsData::new(self);
        let mut tau = DVector::zeros(Model::dof(self));
        rnea(self, &mut data, q, qd, qdd, tau.as_mut_slice())?;
        Ok(tau)
    }

    /// §6.4 inertia matrix M(q) (teaching form of [`crba`]).
    pub fn inertia(&self, q: &[f64]) -> Result<DMatrix<f64>, ModelError> {
        let n = Model::dof(self);
        let mut data = DynamicsData::new(self);
        let mut m = DMatrix::zeros(n, n);
        crba(self, &mut data, q, &mut m)?;
        Ok(m)
    }

    /// §6.3 gravity term g(q), the torque that holds the arm still (teaching
    /// form of [`gravity_term`]).
    pub fn gravload(&self, q: &[f64]) -> Result<DVector<f64>, ModelError> {
        let mut data = DynamicsData::new(self);
        let mut tau = DVector::zeros(Model::dof(self));
        gravity_term(self, &mut data, q, tau.as_mut_slice())?;
        Ok(tau)
    }

    /// §6.3 Coriolis matrix C(q, q̇) with C q̇ = h and Ṁ − 2C skew-symmetric
    /// (teaching form of [`coriolis_matrix`]).
    pub fn coriolis(&self, q: &[f64], qd: &[f64]) -> Result<DMatrix<f64>, ModelError> {
        let n = Model::dof(self);
        let mut data = DynamicsData::new(self);
        let mut c = DMatrix::zeros(n, n);
        coriolis_matrix(self, &mut data, q, qd, &mut c)?;
        Ok(c)
    }

    /// §6 forward dynamics q̈ for joint torques τ by the articulated-body
    /// algorithm (teaching form of [`aba`]).
    pub fn accel(&self, q: &[f64], qd: &[f64], tau: &[f64]) -> Result<DVector<f64>, ModelError> {
        let mut data = DynamicsData::new(self);
        let mut qdd = DVector::zeros(Model::dof(self));
        aba(self, &mut data, q, qd, tau, qdd.as_mut_slice())?;
        Ok(qdd)
    }
}
