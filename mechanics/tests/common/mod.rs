//! Shared helpers of the mechanics integration tests: a seeded generator,
//! random configurations within limits, finite differences of FK.
#![allow(dead_code)]

use mechanics::chain::Model;
use mechanics::transforms::Transform;
use nalgebra::{Matrix3, Matrix6xX, Vector3};

/// SplitMix64, seeded: reproducible random numbers without a dependency.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.f64()
    }
}

/// Random q within the model's limits (±π where a joint has none; prismatic ±0.5 m).
pub fn random_q(model: &Model, rng: &mut Rng) -> Vec<f64> {
    model
        .joints()
        .iter()
        .map(|j| {
            let (lo, hi) = if j.limits.lower.is_finite() && j.limits.upper.is_finite() {
                (j.limits.lower, j.limits.upper)
            } else if j.kind == mechanics::chain::JointKind::Prismatic {
                (-0.5, 0.5)
            } else {
                (-std::f64::consts::PI, std::f64::consts::PI)
            };
            rng.range(lo, hi)
        })
        .collect()
}

/// Vee of a skew-symmetric matrix.
pub fn vee(m: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(m[(2, 1)] - m[(1, 2)], m[(0, 2)] - m[(2, 0)], m[(1, 0)] - m[(0, 1)]) * 0.5
}

/// Central finite-difference hand Jacobian of FK, rows [v; ω], reference axes.
pub fn fd_jacobian(model: &Model, q: &[f64], h: f64) -> Matrix6xX<f64> {
    let n = model.dof();
    let mut j = Matrix6xX::zeros(n);
    for i in 0..n {
        let (mut qp, mut qm) = (q.to_vec(), q.to_vec());
        qp[i] += h;
        qm[i] -= h;
        let (tp, tm): (Transform, Transform) = (model.fkine(&qp).unwrap(), model.fkine(&qm).unwrap());
        let t = model.fkine(q).unwrap();
        let v = (tp.pos - tm.pos) / (2.0 * h);
        let w = vee(&((tp.rot - tm.rot) / (2.0 * h) * t.rot.transpose()));
        j.fixed_view_mut::<3, 1>(0, i).copy_from(&v);
        j.fixed_view_mut::<3, 1>(3, i).copy_from(&w);
    }
    j
}

/// All builtins.
pub fn builtins() -> Vec<Model> {
    mechanics::chain::builtins::BUILTIN_NAMES.iter().map(|n| mechanics::chain::builtins::by_name(n).unwrap()).collect()
}
