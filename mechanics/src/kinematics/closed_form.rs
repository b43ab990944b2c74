//! §4.1 closed-form Jacobians of the textbook arms (hand position rows only),
//! the equations of the book next to the general geometric Jacobian.

use nalgebra::{Matrix2, Matrix3};

/// §4.1 PP arm (x = q1, y = q2): J = I₂ [m/m].
pub fn planar_pp_jacobian() -> Matrix2<f64> {
    Matrix2::identity()
}

/// §4.1 RP arm (x = q2 c1, y = q2 s1): J = [[−q2 s1, c1], [q2 c1, s1]];
/// det J = −q2 (singular at the axis, q2 = 0).
pub fn planar_rp_jacobian(q: &[f64; 2]) -> Matrix2<f64> {
    let (s1, c1) = q[0].sin_cos();
    Matrix2::new(-q[1] * s1, c1, q[1] * c1, s1)
}

/// §4.1 RR arm: J = [[−L1s1 − L2s12, −L2s12], [L1c1 + L2c12, L2c12]],
/// det J = L1 L2 sin q2 (same as [`crate::arms::PlanarRr::jacobian`]).
pub fn planar_rr_jacobian(l1: f64, l2: f64, q: &[f64; 2]) -> Matrix2<f64> {
    let (s1, c1) = q[0].sin_cos();
    let (s12, c12) = (q[0] + q[1]).sin_cos();
    Matrix2::new(-l1 * s1 - l2 * s12, -l2 * s12, l1 * c1 + l2 * c12, l2 * c12)
}

/// §4.1 spatial RRR arm, x = c1(L2c2 + L3c23), y = s1(L2c2 + L3c23),
/// z = L1 + L2s2 + L3s23: the 3×3 position Jacobian ∂(x, y, z)/∂q;
/// det J = −L2 L3 s3 (L2c2 + L3c23) (elbow stretched/folded, or the hand on the q1 axis).
pub fn spatial_rrr_jacobian(l2: f64, l3: f64, q: &[f64; 3]) -> Matrix3<f64> {
    let (s1, c1) = q[0].sin_cos();
    let (s2, c2) = q[1].sin_cos();
    let (s23, c23) = (q[1] + q[2]).sin_cos();
    let r = l2 * c2 + l3 * c23;
    let dr2 = -l2 * s2 - l3 * s23;
    let dr3 = -l3 * s23;
    Matrix3::new(-s1 * r, c1 * dr2, c1 * dr3, c1 * r, s1 * dr2, s1 * dr3, 0.0, l2 * c2 + l3 * c23, l3 * c23)
}
