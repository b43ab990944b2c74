//! §6 forward dynamics q̈ = FD(q, q̇, τ) of any serial chain by the
//! articulated-body algorithm (Featherstone), O(n), in reference-frame
//! (world) coordinates — no 6×6 frame transforms of articulated inertias.
//!
//! Spatial vectors are `[linear; angular]` about the reference origin:
//! v_i = v_{i−1} + S_i q̇_i, bias acceleration c_i = v_i × S_i q̇_i (= Ṡ_i q̇_i).
//! Inward pass: U_i = I^A_i S_i, D_i = S_iᵀ U_i, u_i = τ_i − S_iᵀ p^A_i, and the
//! parent receives I^A_i − U_i U_iᵀ / D_i and p^A_i + I^a_i c_i + U_i u_i / D_i.
//! Outward pass: q̈_i = (u_i − U_iᵀ(a_{i−1} + c_i)) / D_i,
//! a_i = a_{i−1} + c_i + S_i q̈_i, starting from a_0 = `[a_base − g; α_base]`.
//! The other forward dynamics, q̈ = M⁻¹(τ − h − g) by Cholesky of the CRBA
//! matrix, is [`super::forward_dynamics`] on a [`Model`] (which
//! implements [`super::Dynamics`]).

use nalgebra::Vector3;

use super::data::{DynamicsData, ExternalLoads, SpatialInertia};
use crate::chain::Model;
use crate::error::ModelError;
use crate::transforms::skew;

/// Outer product a bᵀ.
#[inline(always)]
fn outer(a: &Vector3<f64>, b: &Vector3<f64>) -> nalgebra::Matrix3<f64> {
    a * b.transpose()
}

/// §6 forward dynamics by the articulated-body algorithm with the model's
/// gravity and a fixed base: writes q̈ [rad/s² or m/s²] for joint torques `tau`
/// [N·m or N] at (q, q̇) into `qdd`. Allocation-free; errors on wrong lengths.
pub fn aba(
    model: &Model,
    data: &mut DynamicsData,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    qdd: &mut [f64],
) -> Result<(), ModelError> {
    let loads = ExternalLoads { gravity: data.gravity, ..ExternalLoads::none() };
    aba_with(model, data, q, qd, tau, &loads, qdd)
}

/// §6 articulated-body forward dynamics with explicit [`ExternalLoads`]
/// (gravity, base acceleration, wrench applied to the hand — the same
/// conventions as [`super::rnea::rnea_with`], of which it is the inverse).
pub fn aba_with(
    model: &Model,
    data: &mut DynamicsData,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    loads: &ExternalLoads,
    qdd: &mut [f64],
) -> Result<(), ModelError> {
    data.check(model, &[("q", q.len()), ("qd", qd.len()), ("tau", tau.len()), ("qdd", qdd.len())])?;
    data.world_pass(q);
    let n = data.world.len();
    let hand_wrench = (loads.hand_wrench != nalgebra::Vector6::zeros()).then(|| {
        let p = data.hand_from_world().pos;
        let f = loads.hand_wrench.fixed_rows::<3>(0).into_owned();
        (f, loads.hand_wrench.fixed_rows::<3>(3) + p.cross(&f))
    });
    let (world, work) = (&data.world[..n], &mut data.aba[..n]);
    let (qd, tau, qdd) = (&qd[..n], &tau[..n], &mut qdd[..n]);

    // Outward pass: velocities, bias accelerations, rigid-body inertias and bias forces.
    let mut v_lin = Vector3::zeros();
    let mut v_ang = Vector3::zeros();
    for i in 0..n {
        let (wl, al) = (&world[i], &mut work[i]);
        let sq_lin = wl.s_lin * qd[i];
        let sq_ang = wl.s_ang * qd[i];
        al.c_lin = v_ang.cross(&sq_lin) + v_lin.cross(&sq_ang);
        al.c_ang = v_ang.cross(&sq_ang);
        v_lin += sq_lin;
        v_ang += sq_ang;
        // I v, then p = v ×* (I v) = [ω × f; ω × n + v × f].
        let f = v_lin * wl.mass - wl.h.cross(&v_ang);
        let nn = wl.io * v_ang + wl.h.cross(&v_lin);
        al.pa_lin = v_ang.cross(&f);
        al.pa_ang = v_ang.cross(&nn) + v_lin.cross(&f);
        let hx = skew(&wl.h);
        al.ia = SpatialInertia {
            a: nalgebra::Matrix3::from_diagonal_element(wl.mass),
            b: -hx,
            c: wl.io,
        };
    }
    if let Some((f, nn)) = hand_wrench {
        work[n - 1].pa_lin -= f;
        work[n - 1].pa_ang -= nn;
    }

    // Inward pass: articulated inertias and bias forces.
    for i in (0..n).rev() {
        let wl = &world[i];
        let (s_lin, s_ang) = (wl.s_lin, wl.s_ang);
        let (ia, pa_lin, pa_ang, c_lin, c_ang) = {
            let al = &work[i];
            (al.ia, al.pa_lin, al.pa_ang, al.c_lin, al.c_ang)
        };
        let u_lin = ia.a * s_lin + ia.b * s_ang;
        let u_ang = ia.b.tr_mul(&s_lin) + ia.c * s_ang;
        let d_inv = 1.0 / (s_lin.dot(&u_lin) + s_ang.dot(&u_ang));
        let u = tau[i] - s_lin.dot(&pa_lin) - s_ang.dot(&pa_ang);
        {
            let al = &mut work[i];
            al.u_lin = u_lin;
            al.u_ang = u_ang;
            al.d_inv = d_inv;
            al.u = u;
        }
        if i > 0 {
            let (ul_d, ua_d) = (u_lin * d_inv, u_ang * d_inv);
            let a = ia.a - outer(&ul_d, &u_lin);
            let b = ia.b - outer(&ul_d, &u_ang);
            let c = ia.c - outer(&ua_d, &u_ang);
            let ud = u * d_inv;
            let p_lin = pa_lin + a * c_lin + b * c_ang + u_lin * ud;
            let p_ang = pa_ang + b.tr_mul(&c_lin) + c * c_ang + u_ang * ud;
            let parent = &mut work[i - 1];
            parent.ia.a += a;
            parent.ia.b += b;
            parent.ia.c += c;
            parent.pa_lin += p_lin;
            parent.pa_ang += p_ang;
        }
    }

    // Outward pass: accelerations.
    let mut a_lin = loads.base_acceleration.fixed_rows::<3>(0) - loads.gravity;
    let mut a_ang = loads.base_acceleration.fixed_rows::<3>(3).into_owned();
    for i in 0..n {
        let (wl, al) = (&world[i], &work[i]);
        a_lin += al.c_lin;
        a_ang += al.c_ang;
        let x = (al.u - al.u_lin.dot(&a_lin) - al.u_ang.dot(&a_ang)) * al.d_inv;
        qdd[i] = x;
        a_lin += wl.s_lin * x;
        a_ang += wl.s_ang * x;
    }
    Ok(())
}
