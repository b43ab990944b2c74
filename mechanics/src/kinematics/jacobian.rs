//! §4.1 geometric Jacobian (base and hand frames, rows [v; ω]), Jacobian of
//! any point of any link, §4.3.1 J̇ and ẍ = J q̈ + J̇ q̇, and the analytic
//! Jacobian for RPY rates (§4.2).

use nalgebra::{Matrix3, Matrix6xX, Vector3, Vector6};

use super::fk::fk_all;
use crate::chain::{Data, JointKind, Model};
use crate::error::ModelError;
use crate::transforms::Rpy;

/// §4.1 fills `data.jacobian` from the frames already in `data` (call
/// [`fk_all`] first): column i = [z_i × (p_e − p_i); z_i] (revolute) or
/// [z_i; 0] (prismatic), reference axes, hand origin p_e.
#[inline]
pub fn jacobian_from_frames(model: &Model, data: &mut Data) {
    let pe = data.hand.pos;
    for (i, joint) in model.joints().iter().enumerate() {
        let z = data.joint_axes[i];
        let mut col = data.jacobian.column_mut(i);
        match joint.kind {
            JointKind::Revolute => {
                let v = z.cross(&(pe - data.joint_points[i]));
                col.fixed_rows_mut::<3>(0).copy_from(&v);
                col.fixed_rows_mut::<3>(3).copy_from(&z);
            }
            JointKind::Prismatic => {
                col.fixed_rows_mut::<3>(0).copy_from(&z);
                col.fixed_rows_mut::<3>(3).fill(0.0);
            }
        }
    }
}

/// §4.1 geometric Jacobian of the hand origin, ẋ = [v; ω] = J q̇, rows [v; ω],
/// reference-frame axes (6×n) [m/rad, 1 …]. Runs [`fk_all`] and writes
/// `data.jacobian`; allocates nothing.
#[inline]
pub fn jacobian<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> Result<&'d Matrix6xX<f64>, ModelError> {
    fk_all(model, data, q)?;
    jacobian_from_frames(model, data);
    Ok(&data.jacobian)
}

/// §4.1 the hand Jacobian expressed in hand-frame axes Σe:
/// ᵉJ = diag(Rᵀ, Rᵀ) J (same velocity, different axes), written into `out` (6×n).
pub fn jacobian_hand(model: &Model, data: &mut Data, q: &[f64], out: &mut Matrix6xX<f64>) -> Result<(), ModelError> {
    jacobian(model, data, q)?;
    check_cols("out", out, model.dof())?;
    let rt = data.hand.rot.transpose();
    rotate_rows(&rt, &data.jacobian, out);
    Ok(())
}

/// Writes diag(R, R) J into `out`.
pub fn rotate_rows(r: &Matrix3<f64>, j: &Matrix6xX<f64>, out: &mut Matrix6xX<f64>) {
    for c in 0..j.ncols() {
        let v = r * j.fixed_view::<3, 1>(0, c);
        let w = r * j.fixed_view::<3, 1>(3, c);
        out.fixed_view_mut::<3, 1>(0, c).copy_from(&v);
        out.fixed_view_mut::<3, 1>(3, c).copy_from(&w);
    }
}

fn check_cols(what: &'static str, m: &Matrix6xX<f64>, n: usize) -> Result<(), ModelError> {
    if m.ncols() == n {
        Ok(())
    } else {
        Err(ModelError::WrongLength { what, got: m.ncols(), expected: n })
    }
}

fn check_link(model: &Model, link: usize) -> Result<(), ModelError> {
    if link <= model.dof() {
        Ok(())
    } else {
        Err(ModelError::InvalidParameter { name: "link".into(), value: link as f64, rule: "must be 0 (base) … n" })
    }
}

/// §4.1 Jacobian of a point fixed on link `link` (0 = base, 1…n), given by its
/// coordinates `point` in Σ_link \[m\]: [v; ω] of that point = J q̇, reference
/// axes; columns of joints beyond `link` are zero. Uses the frames in `data`
/// (call [`fk_all`] first); writes `out` (6×n).
pub fn point_jacobian(
    model: &Model,
    data: &Data,
    link: usize,
    point: &Vector3<f64>,
    out: &mut Matrix6xX<f64>,
) -> Result<(), ModelError> {
    check_link(model, link)?;
    check_cols("out", out, model.dof())?;
    let x = data.frames[link].transform_point(point);
    out.fill(0.0);
    for (i, joint) in model.joints().iter().enumerate().take(link) {
        let z = data.joint_axes[i];
        let mut col = out.column_mut(i);
        match joint.kind {
            JointKind::Revolute => {
                col.fixed_rows_mut::<3>(0).copy_from(&z.cross(&(x - data.joint_points[i])));
                col.fixed_rows_mut::<3>(3).copy_from(&z);
            }
            JointKind::Prismatic => col.fixed_rows_mut::<3>(0).copy_from(&z),
        }
    }
    Ok(())
}

/// §4.1 velocity of a point fixed on link `link` (0 = base, 1…n; `point` in
/// Σ_link \[m\]) at (q, q̇): [v; ω] in reference axes [m/s; rad/s]. Runs [`fk_all`].
pub fn point_velocity(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    link: usize,
    point: &Vector3<f64>,
) -> Result<Vector6<f64>, ModelError> {
    model.check_q("qd", qd)?;
    check_link(model, link)?;
    fk_all(model, data, q)?;
    let x = data.frames[link].transform_point(point);
    let (mut v, mut w) = (Vector3::zeros(), Vector3::zeros());
    for (i, joint) in model.joints().iter().enumerate().take(link) {
        let z = data.joint_axes[i];
        match joint.kind {
            JointKind::Revolute => {
                v += z.cross(&(x - data.joint_points[i])) * qd[i];
                w += z * qd[i];
            }
            JointKind::Prismatic => v += z * qd[i],
        }
    }
    Ok(Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z))
}

/// §4.3.1 time derivative of the hand Jacobian at (q, q̇): writes `data.jacobian`
/// and `data.jacobian_dot` and returns J̇ q̇ (so that the hand acceleration is
/// [a; ω̇] = J q̈ + J̇ q̇, reference axes). O(n): the axis of joint i turns with
/// the angular velocity ω_{i−1} of link i−1 (ż_i = ω_{i−1} × z_i) and its
/// point p_i moves with link i−1.
pub fn jacobian_dot(model: &Model, data: &mut Data, q: &[f64], qd: &[f64]) -> Result<Vector6<f64>, ModelError> {
    model.check_q("qd", qd)?;
    jacobian(model, data, q)?;
    let n = model.dof();
    // Forward pass: ω of link i−1 and velocity of p_i (fixed on link i−1).
    let mut omega = Vector3::zeros();
    let mut v_point = Vector3::zeros(); // velocity of the current p_i
    let pe = data.hand.pos;
    // Store per-joint ż_i in the ω rows of jacobian_dot, v(p_i) temporarily in its v rows.
    #[allow(clippy::needless_range_loop)] // i indexes axes, points, kinds and q̇ together
    for i in 0..n {
        let z = data.joint_axes[i];
        let p = data.joint_points[i];
        let zdot = omega.cross(&z);
        data.jacobian_dot.fixed_view_mut::<3, 1>(0, i).copy_from(&v_point);
        data.jacobian_dot.fixed_view_mut::<3, 1>(3, i).copy_from(&zdot);
        let mut v_link = v_point;
        match model.joints()[i].kind {
            JointKind::Revolute => omega += z * qd[i],
            JointKind::Prismatic => v_link += z * qd[i],
        }
        let next = if i + 1 < n { data.joint_points[i + 1] } else { pe };
        v_point = v_link + omega.cross(&(next - p));
    }
    let v_e = v_point;
    for i in 0..n {
        let z = data.joint_axes[i];
        let v_pi = data.jacobian_dot.fixed_view::<3, 1>(0, i).into_owned();
        let zdot = data.jacobian_dot.fixed_view::<3, 1>(3, i).into_owned();
        match model.joints()[i].kind {
            JointKind::Revolute => {
                let vd = zdot.cross(&(pe - data.joint_points[i])) + z.cross(&(v_e - v_pi));
                data.jacobian_dot.fixed_view_mut::<3, 1>(0, i).copy_from(&vd);
            }
            JointKind::Prismatic => {
                data.jacobian_dot.fixed_view_mut::<3, 1>(0, i).copy_from(&zdot);
                data.jacobian_dot.fixed_view_mut::<3, 1>(3, i).fill(0.0);
            }
        }
    }
    let mut jdqd = Vector6::zeros();
    for (i, &qdi) in qd.iter().enumerate() {
        jdqd += data.jacobian_dot.column(i) * qdi;
    }
    Ok(jdqd)
}

/// §4.3.1 hand acceleration ẍ = J q̈ + J̇ q̇ = [a; ω̇] of the hand origin,
/// reference axes [m/s²; rad/s²].
pub fn hand_acceleration(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) -> Result<Vector6<f64>, ModelError> {
    model.check_q("qdd", qdd)?;
    let mut a = jacobian_dot(model, data, q, qd)?;
    for (i, &qddi) in qdd.iter().enumerate() {
        a += data.jacobian.column(i) * qddi;
    }
    Ok(a)
}

/// §4.2 matrix E(φ) with ω = E ṙ for RPY rates ṙ = (roll̇, pitcḣ, yaẇ) and
/// R = Rz(yaw) Ry(pitch) Rx(roll); det E = cos(pitch).
pub fn rpy_rate_matrix(rpy: Rpy) -> Matrix3<f64> {
    let (sp, cp) = rpy.pitch.sin_cos();
    let (sy, cy) = rpy.yaw.sin_cos();
    Matrix3::new(cy * cp, -sy, 0.0, sy * cp, cy, 0.0, -sp, 0.0, 1.0)
}

/// §4.2 analytic Jacobian for position + RPY rates: J_a = diag(I, E⁻¹) J, so
/// that (ṗ, ṙ) = J_a q̇. Fails with `Singular` at pitch = ±π/2 (|cos pitch| < 1e-9).
pub fn analytic_jacobian_rpy(j: &Matrix6xX<f64>, rpy: Rpy) -> Result<Matrix6xX<f64>, ModelError> {
    let e = rpy_rate_matrix(rpy);
    if rpy.pitch.cos().abs() < 1e-9 {
        return Err(ModelError::Singular("RPY rate matrix E (pitch = ±π/2)"));
    }
    let e_inv = e.try_inverse().ok_or(ModelError::Singular("RPY rate matrix E (pitch = ±π/2)"))?;
    let mut ja = j.clone();
    for c in 0..j.ncols() {
        let w = e_inv * j.fixed_view::<3, 1>(3, c);
        ja.fixed_view_mut::<3, 1>(3, c).copy_from(&w);
    }
    Ok(ja)
}

impl Model {
    /// §4.1 geometric hand Jacobian in reference axes, rows [v; ω] (teaching
    /// form of [`jacobian`]; allocates a workspace).
    pub fn jacob0(&self, q: &[f64]) -> Result<Matrix6xX<f64>, ModelError> {
        let mut data = Data::new(self);
        jacobian(self, &mut data, q)?;
        Ok(data.jacobian)
    }

    /// §4.1 hand Jacobian in hand-frame axes Σe (teaching form of [`jacobian_hand`]).
    pub fn jacobe(&self, q: &[f64]) -> Result<Matrix6xX<f64>, ModelError> {
        let mut data = Data::new(self);
        let mut out = Matrix6xX::zeros(self.dof());
        jacobian_hand(self, &mut data, q, &mut out)?;
        Ok(out)
    }
}
