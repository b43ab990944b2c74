//! §2 coordinate transformations: elementary rotations, homogeneous transforms
//! and their inverse, RPY and Z-Y-Z Euler angles ⇄ rotation (with explicit
//! gimbal-lock branches), angle-axis, frame-to-frame vector/point maps, and
//! the error between two poses as one 6-vector ([`pose_error`]).
//!
//! A [`Transform`] ᴬT_B is the pose of frame Σ_B in frame Σ_A: it maps B
//! coordinates of a point to A coordinates, p_A = R p_B + t.

use std::ops::Mul;

use nalgebra::{Matrix3, Matrix4, Rotation3, Unit, UnitQuaternion, Vector3, Vector6};

/// Below this value of cos(pitch) (RPY) or sin(θ) (Z-Y-Z) a rotation is treated
/// as gimbal-locked and the first angle of the coupled pair is set to 0.
pub const GIMBAL_LOCK_EPS: f64 = 1e-12;

/// §2.2 rotation by `angle` \[rad\] about the x axis, Rx(θ).
pub fn rot_x(angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// §2.2 rotation by `angle` \[rad\] about the y axis, Ry(θ).
pub fn rot_y(angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

/// §2.2 rotation by `angle` \[rad\] about the z axis, Rz(θ).
pub fn rot_z(angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// Skew-symmetric matrix \[v\]× with \[v\]× w = v × w.
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// §2.2.2 homogeneous transform ᴬT_B = [R t; 0 1]: rotation `rot` (columns are
/// Σ_B's axes in Σ_A) and translation `pos` (Σ_B's origin in Σ_A) \[m\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transform {
    /// Rotation ᴬR_B.
    pub rot: Matrix3<f64>,
    /// Translation ᴬp_B \[m\].
    pub pos: Vector3<f64>,
}

impl Default for Transform {
    fn default() -> Self {
        Transform::identity()
    }
}

impl Transform {
    /// The identity transform (Σ_B = Σ_A).
    pub fn identity() -> Self {
        Transform { rot: Matrix3::identity(), pos: Vector3::zeros() }
    }

    /// A transform from its rotation and translation \[m\].
    pub fn new(rot: Matrix3<f64>, pos: Vector3<f64>) -> Self {
        Transform { rot, pos }
    }

    /// Pure translation by (x, y, z) \[m\].
    pub fn translation(x: f64, y: f64, z: f64) -> Self {
        Transform { rot: Matrix3::identity(), pos: Vector3::new(x, y, z) }
    }

    /// Pure rotation.
    pub fn rotation(rot: Matrix3<f64>) -> Self {
        Transform { rot, pos: Vector3::zeros() }
    }

    /// Rx(θ) as a transform.
    pub fn rx(angle: f64) -> Self {
        Transform::rotation(rot_x(angle))
    }

    /// Ry(θ) as a transform.
    pub fn ry(angle: f64) -> Self {
        Transform::rotation(rot_y(angle))
    }

    /// Rz(θ) as a transform.
    pub fn rz(angle: f64) -> Self {
        Transform::rotation(rot_z(angle))
    }

    /// Translation along x by `a` \[m\] (the DH Tx(a)).
    pub fn tx(a: f64) -> Self {
        Transform::translation(a, 0.0, 0.0)
    }

    /// Translation along z by `d` \[m\] (the DH Tz(d)).
    pub fn tz(d: f64) -> Self {
        Transform::translation(0.0, 0.0, d)
    }

    /// URDF-style origin: translation `xyz` \[m\] then rotation from RPY angles
    /// (R = Rz(yaw) Ry(pitch) Rx(roll)) \[rad\].
    pub fn from_xyz_rpy(xyz: Vector3<f64>, rpy: Rpy) -> Self {
        Transform { rot: rot_from_rpy(rpy), pos: xyz }
    }

    /// §2.2.2 inverse ᴮT_A = [Rᵀ −Rᵀt; 0 1].
    pub fn inverse(&self) -> Self {
        let rt = self.rot.transpose();
        Transform { rot: rt, pos: -(rt * self.pos) }
    }

    /// §2.2.2 the 4×4 homogeneous matrix.
    pub fn to_homogeneous(&self) -> Matrix4<f64> {
        let mut m = Matrix4::identity();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.rot);
        m.fixed_view_mut::<3, 1>(0, 3).copy_from(&self.pos);
        m
    }

    /// From a 4×4 homogeneous matrix (the last row is ignored, the rotation
    /// block is taken as given).
    pub fn from_homogeneous(m: &Matrix4<f64>) -> Self {
        Transform { rot: m.fixed_view::<3, 3>(0, 0).into_owned(), pos: m.fixed_view::<3, 1>(0, 3).into_owned() }
    }

    /// §2.2.2 point transformation p_A = R p_B + t \[m\].
    pub fn transform_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rot * p + self.pos
    }

    /// §2.2 free-vector transformation v_A = R v_B (no translation).
    pub fn transform_vector(&self, v: &Vector3<f64>) -> Vector3<f64> {
        self.rot * v
    }

    /// The same pose as a nalgebra isometry (rotation re-orthonormalised into a quaternion).
    pub fn to_isometry(&self) -> nalgebra::Isometry3<f64> {
        let q = nalgebra::UnitQuaternion::from_matrix(&self.rot);
        nalgebra::Isometry3::from_parts(nalgebra::Translation3::from(self.pos), q)
    }

    /// From a nalgebra isometry.
    pub fn from_isometry(iso: &nalgebra::Isometry3<f64>) -> Self {
        Transform { rot: iso.rotation.to_rotation_matrix().into_inner(), pos: iso.translation.vector }
    }

    /// Largest absolute entry difference of the 3×4 blocks (a pose distance for tests) [m or 1].
    pub fn max_abs_diff(&self, other: &Transform) -> f64 {
        let dr = (self.rot - other.rot).abs().max();
        let dp = (self.pos - other.pos).abs().max();
        dr.max(dp)
    }
}

impl Mul for Transform {
    type Output = Transform;
    /// §2.2.2 composition ᴬT_C = ᴬT_B ᴮT_C.
    fn mul(self, rhs: Transform) -> Transform {
        Transform { rot: self.rot * rhs.rot, pos: self.rot * rhs.pos + self.pos }
    }
}

impl Mul<&Transform> for &Transform {
    type Output = Transform;
    fn mul(self, rhs: &Transform) -> Transform {
        *self * *rhs
    }
}

/// §2.4 roll-pitch-yaw angles \[rad\]: R = Rz(yaw) Ry(pitch) Rx(roll).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Rpy {
    /// Rotation about x (applied first, innermost) \[rad\].
    pub roll: f64,
    /// Rotation about y \[rad\], in [−π/2, π/2] when produced by [`rpy_from_rot`].
    pub pitch: f64,
    /// Rotation about z (outermost) \[rad\].
    pub yaw: f64,
}

impl Rpy {
    /// RPY angles (roll, pitch, yaw) \[rad\].
    pub fn new(roll: f64, pitch: f64, yaw: f64) -> Self {
        Rpy { roll, pitch, yaw }
    }
}

/// §2.4 rotation from RPY angles: R = Rz(yaw) Ry(pitch) Rx(roll).
pub fn rot_from_rpy(rpy: Rpy) -> Matrix3<f64> {
    let (sr, cr) = rpy.roll.sin_cos();
    let (sp, cp) = rpy.pitch.sin_cos();
    let (sy, cy) = rpy.yaw.sin_cos();
    Matrix3::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    )
}

/// §2.4 RPY angles of a rotation, pitch ∈ [−π/2, π/2] (the other solution is
/// (roll + π, π − pitch, yaw + π)). At gimbal lock (cos pitch <
/// [`GIMBAL_LOCK_EPS`]) only roll − yaw (pitch = +π/2) or roll + yaw
/// (pitch = −π/2) is defined: roll is set to 0 and yaw carries the rotation.
pub fn rpy_from_rot(r: &Matrix3<f64>) -> Rpy {
    let cp = r[(0, 0)].hypot(r[(1, 0)]);
    let pitch = (-r[(2, 0)]).atan2(cp);
    if cp < GIMBAL_LOCK_EPS {
        // R = [[0, −sin y, ±cos y]; [0, cos y, ∓sin y]; …] with roll = 0.
        return Rpy { roll: 0.0, pitch, yaw: (-r[(0, 1)]).atan2(r[(1, 1)]) };
    }
    Rpy { roll: r[(2, 1)].atan2(r[(2, 2)]), pitch, yaw: r[(1, 0)].atan2(r[(0, 0)]) }
}

/// §2.4 Z-Y-Z Euler angles \[rad\]: R = Rz(φ) Ry(θ) Rz(ψ).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EulerZyz {
    /// First rotation about z (outermost) \[rad\].
    pub phi: f64,
    /// Rotation about the new y \[rad\], in [0, π] when produced by [`zyz_from_rot`].
    pub theta: f64,
    /// Last rotation about z \[rad\].
    pub psi: f64,
}

impl EulerZyz {
    /// Z-Y-Z angles (φ, θ, ψ) \[rad\].
    pub fn new(phi: f64, theta: f64, psi: f64) -> Self {
        EulerZyz { phi, theta, psi }
    }
}

/// §2.4 rotation from Z-Y-Z Euler angles: R = Rz(φ) Ry(θ) Rz(ψ).
pub fn rot_from_zyz(e: EulerZyz) -> Matrix3<f64> {
    rot_z(e.phi) * rot_y(e.theta) * rot_z(e.psi)
}

/// §2.4 Z-Y-Z Euler angles of a rotation with θ ∈ [0, π] (the other solution
/// is (φ + π, −θ, ψ + π)). At gimbal lock (sin θ < [`GIMBAL_LOCK_EPS`]) only
/// φ + ψ (θ = 0) or φ − ψ (θ = π) is defined: ψ is set to 0 and φ carries it.
pub fn zyz_from_rot(r: &Matrix3<f64>) -> EulerZyz {
    let st = r[(0, 2)].hypot(r[(1, 2)]);
    let theta = st.atan2(r[(2, 2)]);
    if st < GIMBAL_LOCK_EPS {
        let phi = if r[(2, 2)] > 0.0 { r[(1, 0)].atan2(r[(0, 0)]) } else { (-r[(0, 1)]).atan2(r[(1, 1)]) };
        return EulerZyz { phi, theta, psi: 0.0 };
    }
    EulerZyz { phi: r[(1, 2)].atan2(r[(0, 2)]), theta, psi: r[(2, 1)].atan2(-r[(2, 0)]) }
}

/// §2.2 rotation by `angle` \[rad\] about the unit `axis` (Rodrigues' formula).
pub fn rot_from_angle_axis(axis: &Unit<Vector3<f64>>, angle: f64) -> Matrix3<f64> {
    let k = axis.as_ref();
    let (s, c) = angle.sin_cos();
    Matrix3::identity() * c + skew(k) * s + k * k.transpose() * (1.0 - c)
}

/// §2.2 unit axis and angle ∈ [0, π] \[rad\] of a rotation; `None` for the identity
/// (any axis). Robust near 0 and π (computed through a unit quaternion).
pub fn angle_axis_from_rot(r: &Matrix3<f64>) -> Option<(Unit<Vector3<f64>>, f64)> {
    let v = rotation_vector(r);
    let angle = v.norm();
    if angle == 0.0 {
        None
    } else {
        Some((Unit::new_unchecked(v / angle), angle))
    }
}

/// Rotation vector (axis · angle, angle ∈ [0, π]) of `r` \[rad\], zero for the
/// identity: the orientation error used by numerical IK. Accurate for small
/// and near-π angles (quaternion by Shepperd's method, angle = 2 atan2(|v|, w)).
pub fn rotation_vector(r: &Matrix3<f64>) -> Vector3<f64> {
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r));
    let (mut w, mut v) = (q.w, q.imag());
    if w < 0.0 {
        w = -w;
        v = -v;
    }
    let s = v.norm();
    if s < 1e-300 {
        return Vector3::zeros();
    }
    v * (2.0 * s.atan2(w) / s)
}

/// §2.2 the error of a pose `current` = T (p, R) against a pose `desired` =
/// T_d (p_d, R_d), both in the same reference frame, as one 6-vector in the
/// row order of the Jacobian [v; ω]: e = [p_d − p; rotation_vector(R_d Rᵀ)]
/// [m; rad], reference axes. For small errors the rotation part is the
/// rotation (about reference axes) that takes R to R_d. The one pose error of
/// the crate: numerical IK (§3.3), redundancy resolution (§8) and the
/// task-space controllers (§9) use it; a position-only task reads rows 0–2.
pub fn pose_error(desired: &Transform, current: &Transform) -> Vector6<f64> {
    let dp = desired.pos - current.pos;
    let dr = rotation_vector(&(desired.rot * current.rot.transpose()));
    Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z)
}

/// Wraps an angle into (−π, π] \[rad\].
pub fn wrap_angle(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let mut w = a.rem_euclid(two_pi);
    if w > std::f64::consts::PI {
        w -= two_pi;
    }
    w
}
