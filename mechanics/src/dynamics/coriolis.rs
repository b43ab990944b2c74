//! §6.3 Coriolis matrix C(q, q̇) of any serial chain: h(q, q̇) = C(q, q̇) q̇ and
//! Ṁ − 2C skew-symmetric — the factorisation whose entries are the
//! Christoffel sums C_ij = Σ_k ½(∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i) q̇_k,
//! computed exactly in O(n²) without differentiating M (Echeandia & Wensing,
//! 2021).
//!
//! With M = Σ_i J_iᵀ I_i J_i (J_i the spatial Jacobian of link i: columns S_j,
//! j ≤ i, reference axes about the reference origin), the link's own
//! factorisation v ×* I v = B_i v with
//! B_i = ½ (v_i×* I_i − I_i v_i× + (I_i v_i)×̄*) gives
//! C = Σ_i J_iᵀ (I_i J̇_i + B_i J_i), J̇_i's columns Ṡ_j = v_j × S_j. Because
//! İ_i − 2B_i = −(I_i v_i)×̄* is skew, Ṁ − 2C is skew-symmetric. Summed from
//! the tip: C_kj = S_kᵀ (Ic_m Ṡ_j + Bc_m S_j), m = max(k, j), with the
//! composites Ic_m = Σ_{i≥m} I_i and Bc_m = Σ_{i≥m} B_i.

use nalgebra::{DMatrix, Matrix3, Matrix6, Vector6};

use super::data::{DynamicsData, WorldLink};
use crate::chain::Model;
use crate::error::ModelError;
use crate::transforms::skew;

/// 6×6 matrix from 3×3 blocks [[a, b], [c, d]].
fn blocks(a: &Matrix3<f64>, b: &Matrix3<f64>, c: &Matrix3<f64>, d: &Matrix3<f64>) -> Matrix6<f64> {
    let mut m = Matrix6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(a);
    m.fixed_view_mut::<3, 3>(0, 3).copy_from(b);
    m.fixed_view_mut::<3, 3>(3, 0).copy_from(c);
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(d);
    m
}

/// Motion cross product v× (`[lin; ang]`): x ↦ `[ω × x_l + v_l × x_a; ω × x_a]`.
fn motion_cross(v: &Vector6<f64>) -> Matrix6<f64> {
    let w = skew(&v.fixed_rows::<3>(3).into_owned());
    let l = skew(&v.fixed_rows::<3>(0).into_owned());
    blocks(&w, &l, &Matrix3::zeros(), &w)
}

/// Force cross product v×* = −(v×)ᵀ: f ↦ `[ω × f_l; ω × f_a + v_l × f_l]`.
fn force_cross(v: &Vector6<f64>) -> Matrix6<f64> {
    let w = skew(&v.fixed_rows::<3>(3).into_owned());
    let l = skew(&v.fixed_rows::<3>(0).into_owned());
    blocks(&w, &Matrix3::zeros(), &l, &w)
}

/// The map x ↦ x ×* f (skew-symmetric).
fn force_cross_bar(f: &Vector6<f64>) -> Matrix6<f64> {
    let fl = -skew(&f.fixed_rows::<3>(0).into_owned());
    let fa = -skew(&f.fixed_rows::<3>(3).into_owned());
    blocks(&Matrix3::zeros(), &fl, &fl, &fa)
}

/// Spatial inertia of a link about the reference origin, `[lin; ang]` order.
fn spatial_inertia(w: &WorldLink) -> Matrix6<f64> {
    let hx = skew(&w.h);
    blocks(&Matrix3::from_diagonal_element(w.mass), &(-hx), &hx, &w.io)
}

fn s_of(w: &WorldLink) -> Vector6<f64> {
    Vector6::new(w.s_lin.x, w.s_lin.y, w.s_lin.z, w.s_ang.x, w.s_ang.y, w.s_ang.z)
}

/// §6.3 Coriolis matrix C(q, q̇) [N·m·s/rad, …] with C q̇ = h(q, q̇) and Ṁ − 2C
/// skew-symmetric (the Christoffel-symbol factorisation), written into the
/// n×n matrix `c`. O(n²) fixed-size 6×6 operations, allocation-free; errors on
/// wrong lengths.
pub fn coriolis_matrix(
    model: &Model,
    data: &mut DynamicsData,
    q: &[f64],
    qd: &[f64],
    c: &mut DMatrix<f64>,
) -> Result<(), ModelError> {
    data.check(model, &[("q", q.len()), ("qd", qd.len()), ("coriolis rows", c.nrows()), ("coriolis columns", c.ncols())])?;
    data.world_pass(q);
    let n = data.world.len();
    // Spatial velocities v_i and Ṡ_i = v_i × S_i.
    let mut v = Vector6::zeros();
    for (((wl, &qdi), vel), sdot) in data.world.iter().zip(qd).zip(data.vel.iter_mut()).zip(data.sdot.iter_mut()) {
        let s = s_of(wl);
        v += s * qdi;
        *vel = v;
        *sdot = motion_cross(&v) * s;
    }
    let mut ic = Matrix6::zeros();
    let mut bc = Matrix6::zeros();
    for m in (0..n).rev() {
        let inertia = spatial_inertia(&data.world[m]);
        let vm = data.vel[m];
        let b = (force_cross(&vm) * inertia - inertia * motion_cross(&vm) + force_cross_bar(&(inertia * vm))) * 0.5;
        ic += inertia;
        bc += b;
        let sm = s_of(&data.world[m]);
        // Row m, columns j ≤ m.
        for j in 0..=m {
            let w = ic * data.sdot[j] + bc * s_of(&data.world[j]);
            c[(m, j)] = sm.dot(&w);
        }
        // Column m, rows k < m.
        let w = ic * data.sdot[m] + bc * sm;
        for k in 0..m {
            c[(k, m)] = s_of(&data.world[k]).dot(&w);
        }
    }
    Ok(())
}
