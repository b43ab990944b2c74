//! §6.2.2, §6.4 recursive Newton–Euler inverse dynamics of any serial chain
//! [`Model`] (revolute or prismatic joints; standard DH, modified DH or
//! origin + axis placement): τ = RNEA(q, q̇, q̈) with gravity, an optional base
//! acceleration and an optional hand wrench ([`ExternalLoads`]); h(q, q̇),
//! g(q) and the §6.4.2 unit-vector inertia matrix as special cases. The joint
//! frames F_i it works in, and the sign of the hand wrench, are described in
//! [`super::data`], whose [`DynamicsData`] holds the compiled constants and
//! the buffers.
//!
//! # The algorithm (§6.4, Luh–Walker–Paul form)
//! Outward pass, link by link (F_i axes): ω_i = Rᵀω_{i−1} + z q̇_i,
//! ω̇_i = Rᵀω̇_{i−1} + (Rᵀω_{i−1}) × z q̇_i + z q̈_i (revolute),
//! p̈_i = Rᵀ(p̈_{i−1} + ω̇_{i−1} × p + ω_{i−1} × (ω_{i−1} × p))
//! [+ 2 ω_i × z q̇_i + z q̈_i, prismatic], COM acceleration
//! p̈_ci = p̈_i + ω̇_i × c_i + ω_i × (ω_i × c_i), Newton F_i = m_i p̈_ci and
//! Euler N_i = I_i ω̇_i + ω_i × I_i ω_i (§6.1). Gravity enters as an upward
//! acceleration of the base, p̈_0 = a_base − g. Inward pass:
//! f_i = F_i + R f_{i+1}, n_i = N_i + c_i × F_i + R n_{i+1} + p × R f_{i+1},
//! τ_i = zᵀ n_i (revolute) or zᵀ f_i (prismatic).
//!

use nalgebra::{DMatrix, Matrix3, Vector3, Vector6};

use super::data::{DynamicsData, ExternalLoads};
use crate::chain::Model;
use crate::error::ModelError;

/// The RNEA itself, no checks. `a0` = base linear acceleration − g, `wd0` =
/// base angular acceleration (reference axes); `wrench` applied to the hand.
#[inline]
#[allow(clippy::too_many_arguments)]
fn rnea_core(
    data: &mut DynamicsData,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    a0: Vector3<f64>,
    wd0: Vector3<f64>,
    wrench: Option<&Vector6<f64>>,
    tau: &mut [f64],
) {
    let n = data.links.len();
    let (links, work) = (&data.links[..n], &mut data.rnea[..n]);
    let (q, qd, qdd, tau) = (&q[..n], &qd[..n], &qdd[..n], &mut tau[..n]);
    // Outward pass: ω, ω̇, p̈ of each F_i origin; inertial force and moment.
    let mut w = Vector3::zeros();
    let mut wd = wd0;
    let mut a = a0;
    for i in 0..n {
        let lc = &links[i];
        let (r, p) = lc.relative(q[i]);
        let ap = a + wd.cross(&p) + w.cross(&w.cross(&p));
        let mut wi = r.tr_mul(&w);
        let mut wdi = r.tr_mul(&wd);
        let mut ai = r.tr_mul(&ap);
        let (v, acc) = (qd[i], qdd[i]);
        if lc.prismatic {
            // + 2 ω × (z ḋ) + z d̈, with ω × z = (ω_y, −ω_x, 0).
            ai.x += 2.0 * wi.y * v;
            ai.y -= 2.0 * wi.x * v;
            ai.z += acc;
        } else {
            // ω̇ += ω × (z q̇) + z q̈, then ω += z q̇.
            wdi.x += wi.y * v;
            wdi.y -= wi.x * v;
            wdi.z += acc;
            wi.z += v;
        }
        let c = &lc.com;
        let ac = ai + wdi.cross(c) + wi.cross(&wi.cross(c));
        let f = ac * lc.mass;
        let nn = lc.inertia_com * wdi + wi.cross(&(lc.inertia_com * wi)) + c.cross(&f);
        let lw = &mut work[i];
        lw.r = r;
        lw.p = p;
        lw.f = f;
        lw.n = nn;
        w = wi;
        wd = wdi;
        a = ai;
    }
    // Inward pass: f, n that link i−1 exerts on link i, in F_i; child's carried in (f, nn).
    let (mut f, mut nn) = (Vector3::zeros(), Vector3::zeros());
    if let Some(wrench) = wrench {
        let mut rot = Matrix3::identity();
        for lw in work.iter() {
            rot *= lw.r;
        }
        let fe = rot.tr_mul(&wrench.fixed_rows::<3>(0).into_owned());
        let ne = rot.tr_mul(&wrench.fixed_rows::<3>(3).into_owned()) + data.hand_in_last.pos.cross(&fe);
        f = -fe;
        nn = -ne;
    }
    for i in (0..n).rev() {
        let lw = &work[i];
        let fi = lw.f + f;
        let ni = lw.n + nn;
        tau[i] = if links[i].prismatic { fi.z } else { ni.z };
        f = lw.r * fi;
        nn = lw.r * ni + lw.p.cross(&f);
    }
}

/// §6.4 inverse dynamics τ = M(q) q̈ + h(q, q̇) + g(q) [N·m or N] by the
/// recursive Newton–Euler algorithm, with the model's gravity and a fixed base;
/// writes τ into `tau`. q [rad or m], q̇ [rad/s or m/s], q̈ [rad/s² or m/s²].
/// Allocation-free; errors on wrong lengths.
pub fn rnea(
    model: &Model,
    data: &mut DynamicsData,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    tau: &mut [f64],
) -> Result<(), ModelError> {
    data.check(model, &[("q", q.len()), ("qd", qd.len()), ("qdd", qdd.len()), ("tau", tau.len())])?;
    let a0 = -data.gravity;
    rnea_core(data, q, qd, qdd, a0, Vector3::zeros(), None, tau);
    Ok(())
}

/// §6.4 inverse dynamics with explicit [`ExternalLoads`]: gravity, base
/// acceleration (the base at rest at this instant) and a wrench applied to the
/// hand: τ = M q̈ + h + g − Jᵀ `[f; n]` (+ the base-acceleration terms).
pub fn rnea_with(
    model: &Model,
    data: &mut DynamicsData,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    loads: &ExternalLoads,
    tau: &mut [f64],
) -> Result<(), ModelError> {
    data.check(model, &[("q", q.len()), ("qd", qd.len()), ("qdd", qdd.len()), ("tau", tau.len())])?;
    let a0 = loads.base_acceleration.fixed_rows::<3>(0) - loads.gravity;
    let wd0 = loads.base_acceleration.fixed_rows::<3>(3).into_owned();
    let wrench = (loads.hand_wrench != Vector6::zeros()).then_some(&loads.hand_wrench);
    rnea_core(data, q, qd, qdd, a0, wd0, wrench, tau);
    Ok(())
}

/// §6.4 bias torques h(q, q̇) + g(q) [N·m or N] (RNEA with q̈ = 0): the
/// torque that keeps the joints from accelerating.
pub fn bias_torques(
    model: &Model,
    data: &mut DynamicsData,
    q: &[f64],
    qd: &[f64],
    tau: &mut [f64],
) -> Result<(), ModelError> {
    data.check(model, &[("q", q.len()), ("qd", qd.len()), ("tau", tau.len())])?;
    let zeros = std::mem::take(&mut data.zeros);
    let a0 = -data.gravity;
    rnea_core(data, q, qd, &zeros, a0, Vector3::zeros(), None, tau);
    data.zeros = zeros;
    Ok(())
}

/// §6.3–§6.4 Coriolis and centrifugal torques h(q, q̇) = C(q, q̇) q̇ [N·m or N]
/// (RNEA with q̈ = 0 and no gravity).
pub fn coriolis_centrifugal_torques(
    model: &Model,
    data: &mut DynamicsData,
    q: &[f64],
    qd: &[f64],
    tau: &mut [f64],
) -> Result<(), ModelError> {
    data.check(model, &[("q", q.len()), ("qd", qd.len()), ("tau", tau.len())])?;
    let zeros = std::mem::take(&mut data.zeros);
    rnea_core(data, q, qd, &zeros, Vector3::zeros(), Vector3::zeros(), None, tau);
    data.zeros = zeros;
    Ok(())
}

/// §6.3–§6.4 gravity term g(q) = ∂V/∂q [N·m or N]: the torque that holds the
/// arm still (RNEA with q̇ = q̈ = 0).
pub fn gravity_term(model: &Model, data: &mut DynamicsData, q: &[f64], tau: &mut [f64]) -> Result<(), ModelError> {
    data.check(model, &[("q", q.len()), ("tau", tau.len())])?;
    let zeros = std::mem::take(&mut data.zeros);
    let a0 = -data.gravity;
    rnea_core(data, q, &zeros, &zeros, a0, Vector3::zeros(), None, tau);
    data.zeros = zeros;
    Ok(())
}

/// §6.4.2 inertia matrix M(q) by the unit-vector method: column i =
/// RNEA(q, 0, e_i) without gravity [kg·m², kg·m or kg]. n RNEA calls; see
/// [`super::crba::crba`] for the faster composite-rigid-body algorithm.
/// Writes the n×n matrix `m`; allocation-free.
pub fn mass_matrix_unit_vector(
    model: &Model,
    data: &mut DynamicsData,
    q: &[f64],
    m: &mut DMatrix<f64>,
) -> Result<(), ModelError> {
    data.check(model, &[("q", q.len()), ("mass matrix rows", m.nrows()), ("mass matrix columns", m.ncols())])?;
    let n = model.dof();
    let zeros = std::mem::take(&mut data.zeros);
    let mut unit = std::mem::take(&mut data.scratch);
    let mut col = std::mem::take(&mut data.scratch2);
    for i in 0..n {
        unit.fill(0.0);
        unit[i] = 1.0;
        rnea_core(data, q, &zeros, &unit, Vector3::zeros(), Vector3::zeros(), None, &mut col);
        m.column_mut(i).copy_from_slice(&col);
    }
    data.zeros = zeros;
    data.scratch = unit;
    data.scratch2 = col;
    Ok(())
}
