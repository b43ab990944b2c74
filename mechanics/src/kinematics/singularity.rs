//! §4.3 singular configurations (rank, smallest singular value) and the
//! manipulability measure w = σ1⋯σm and velocity ellipsoid (Yoshikawa).

use nalgebra::{DMatrix, DVector, Dim, Matrix, RawStorage};

use crate::chain::{Data, JointKind, Model};

fn to_dmatrix<R: Dim, C: Dim, S: RawStorage<f64, R, C>>(j: &Matrix<f64, R, C, S>) -> DMatrix<f64> {
    DMatrix::from_fn(j.nrows(), j.ncols(), |r, c| j[(r, c)])
}

/// §4.3 singular-value summary of a Jacobian (or any task rows of it).
#[derive(Debug, Clone, PartialEq)]
pub struct SingularityInfo {
    /// Singular values σ1 ≥ σ2 ≥ … (min(m, n) of them).
    pub singular_values: Vec<f64>,
    /// Smallest singular value σ_min (distance to singularity).
    pub sigma_min: f64,
    /// Number of singular values above the tolerance.
    pub rank: usize,
    /// Whether rank < min(m, n) (a singular configuration).
    pub singular: bool,
}

/// §4.3 rank and smallest singular value of `j`; singular values ≤ `tol` count
/// as zero (use e.g. 1e-9 for a unit-scale arm).
pub fn singularity<R: Dim, C: Dim, S: RawStorage<f64, R, C>>(j: &Matrix<f64, R, C, S>, tol: f64) -> SingularityInfo {
    let svd = to_dmatrix(j).svd(false, false);
    let mut s: Vec<f64> = svd.singular_values.iter().copied().collect();
    s.sort_by(|a, b| b.total_cmp(a));
    let rank = s.iter().filter(|&&x| x > tol).count();
    SingularityInfo { sigma_min: s.last().copied().unwrap_or(0.0), rank, singular: rank < s.len(), singular_values: s }
}

/// §4.3 manipulability measure w = σ1 σ2 ⋯ σ_k, k = min(m, n): equals
/// √det(J Jᵀ) when m ≤ n (Yoshikawa) and √det(Jᵀ J) otherwise; zero exactly
/// at a singular configuration. For the RR arm's 2×2 position Jacobian,
/// w = L1 L2 |sin q2|.
pub fn manipulability<R: Dim, C: Dim, S: RawStorage<f64, R, C>>(j: &Matrix<f64, R, C, S>) -> f64 {
    to_dmatrix(j).svd(false, false).singular_values.iter().product()
}

/// §4.3 an ellipsoid in task space: principal directions (unit columns) and radii.
#[derive(Debug, Clone, PartialEq)]
pub struct Ellipsoid {
    /// Principal axes as unit column vectors (m × k).
    pub axes: DMatrix<f64>,
    /// Radius along each axis (∞ allowed for the force ellipsoid at a singularity).
    pub radii: DVector<f64>,
}

/// §4.3 manipulability (velocity) ellipsoid {J q̇ : ‖q̇‖ ≤ 1}: axes = left
/// singular vectors u_i, radii = σ_i; its volume is proportional to w.
pub fn velocity_ellipsoid<R: Dim, C: Dim, S: RawStorage<f64, R, C>>(j: &Matrix<f64, R, C, S>) -> Ellipsoid {
    let svd = to_dmatrix(j).svd(true, false);
    Ellipsoid { axes: svd.u.expect("u requested"), radii: svd.singular_values }
}

/// The task rows that make the manipulability of `model` meaningful at the
/// current frames in `data`: (v_x, v_y) for a planar arm (every revolute axis
/// along ±z, every prismatic axis in the x–y plane), (v_x, v_y, v_z) for a
/// spatial arm with fewer than 6 joints, all six rows otherwise.
pub fn task_rows(model: &Model, data: &Data) -> &'static [usize] {
    let planar = model.joints().iter().zip(&data.joint_axes).all(|(j, a)| match j.kind {
        JointKind::Revolute => a.x.abs() < 1e-12 && a.y.abs() < 1e-12,
        JointKind::Prismatic => a.z.abs() < 1e-12,
    }) && (data.hand.pos.z - data.frames[0].pos.z).abs() < 1e-12;
    if planar {
        &[0, 1]
    } else if model.dof() < 6 {
        &[0, 1, 2]
    } else {
        &[0, 1, 2, 3, 4, 5]
    }
}

/// §4.3 manipulability w of `model` at `q` over its [`task_rows`] (planar:
/// (v_x, v_y); spatial with n < 6: linear velocity; otherwise all six rows).
/// Runs the Jacobian into `data`.
pub fn manipulability_at(model: &Model, data: &mut Data, q: &[f64]) -> Result<f64, crate::error::ModelError> {
    crate::kinematics::jacobian::jacobian(model, data, q)?;
    let rows = task_rows(model, data);
    let j = DMatrix::from_fn(rows.len(), model.dof(), |r, c| data.jacobian[(rows[r], c)]);
    Ok(manipulability(&j))
}
