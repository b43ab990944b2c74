//! nalgebra ⇄ glam conversions at the rapier boundary (the only place glam is used).

use nalgebra::{Isometry3, Matrix3, Quaternion, Translation3, UnitQuaternion, Vector3};
use rapier3d_f64::math::{Matrix, Pose, Rotation, Vector};

pub(crate) fn vec_to_glam(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

pub(crate) fn vec_from_glam(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

pub(crate) fn rot_to_glam(r: &UnitQuaternion<f64>) -> Rotation {
    let q = r.quaternion();
    Rotation::from_xyzw(q.i, q.j, q.k, q.w)
}

pub(crate) fn rot_from_glam(r: Rotation) -> UnitQuaternion<f64> {
    UnitQuaternion::new_normalize(Quaternion::new(r.w, r.x, r.y, r.z))
}

pub(crate) fn pose_to_glam(p: &Isometry3<f64>) -> Pose {
    Pose::from_parts(vec_to_glam(&p.translation.vector), rot_to_glam(&p.rotation))
}

pub(crate) fn pose_from_glam(p: &Pose) -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::from(vec_from_glam(p.translation)), rot_from_glam(p.rotation))
}

pub(crate) fn mat_to_glam(m: &Matrix3<f64>) -> Matrix {
    Matrix::from_cols(
        Vector::new(m[(0, 0)], m[(1, 0)], m[(2, 0)]),
        Vector::new(m[(0, 1)], m[(1, 1)], m[(2, 1)]),
        Vector::new(m[(0, 2)], m[(1, 2)], m[(2, 2)]),
    )
}
