//! §6.4.2 inertia matrix M(q) of any serial chain by the composite-rigid-body
//! algorithm (Walker–Orin method 3, Featherstone's CRBA), in reference-frame
//! (world) coordinates.
//!
//! The kinetic energy is T = ½ Σ_i v_iᵀ I_i v_i with the spatial velocity of
//! link i v_i = Σ_{j≤i} S_j q̇_j (S_j the motion subspace of joint j in
//! reference axes, about the reference origin), so
//! M_jk = S_jᵀ Ic_k S_k for j ≤ k, where Ic_k = Σ_{i≥k} I_i is the composite
//! inertia of links k…n — in world coordinates a plain sum, no transforms.
//! One outward pass (poses, S_j, link inertias about the reference origin),
//! one inward pass (composite inertias, F_k = Ic_k S_k, M_jk = S_j · F_k).
//! The unit-vector method of §6.4.2 is
//! [`super::rnea::mass_matrix_unit_vector`]; both agree to rounding.

use nalgebra::{DMatrix, Vector3};

use super::data::DynamicsData;
use crate::chain::Model;
use crate::error::ModelError;

/// §6.4.2 inertia matrix M(q) [kg·m² (revolute–revolute), kg·m, kg] by the
/// composite-rigid-body algorithm, written into the n×n matrix `m` (symmetric
/// positive definite for a valid chain). Allocation-free; errors on wrong
/// lengths of `q`, `m` or the workspace.
pub fn crba(model: &Model, data: &mut DynamicsData, q: &[f64], m: &mut DMatrix<f64>) -> Result<(), ModelError> {
    data.check(model, &[("q", q.len()), ("mass matrix rows", m.nrows()), ("mass matrix columns", m.ncols())])?;
    data.world_pass(q);
    let n = data.world.len();
    let world = &data.world[..n];
    let out = m.as_mut_slice();
    let mut mass = 0.0;
    let mut h = Vector3::zeros();
    // Composite rotational inertia about the reference origin, symmetric:
    // [xx, yy, zz, xy, xz, yz].
    let mut io = [0.0; 6];
    for k in (0..n).rev() {
        let wk = &world[k];
        // Composite inertia of links k…n about the reference origin.
        mass += wk.mass;
        h += wk.h;
        let wi = &wk.io;
        io[0] += wi[(0, 0)];
        io[1] += wi[(1, 1)];
        io[2] += wi[(2, 2)];
        io[3] += wi[(0, 1)];
        io[4] += wi[(0, 2)];
        io[5] += wi[(1, 2)];
        // F_k = Ic_k S_k = [m s_lin − h × s_ang; I_O s_ang + h × s_lin].
        let (sl, sa) = (&wk.s_lin, &wk.s_ang);
        let f_lin = sl * mass - h.cross(sa);
        let f_ang = Vector3::new(
            io[0] * sa.x + io[3] * sa.y + io[4] * sa.z,
            io[3] * sa.x + io[1] * sa.y + io[5] * sa.z,
            io[4] * sa.x + io[5] * sa.y + io[2] * sa.z,
        ) + h.cross(sl);
        let column = &mut out[k * n..k * n + k + 1];
        for (mjk, wj) in column.iter_mut().zip(world) {
            *mjk = wj.s_lin.dot(&f_lin) + wj.s_ang.dot(&f_ang);
        }
    }
    // Lower triangle from the upper one.
    for k in 0..n {
        for j in 0..k {
            out[k + j * n] = out[j + k * n];
        }
    }
    Ok(())
}
