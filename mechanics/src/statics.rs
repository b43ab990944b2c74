//! §5 statics: principle of virtual work τ = Jᵀ F for a hand wrench, joint
//! torques for a wrench at any point of any link, wrench transfer on one rigid
//! body, gravity torques g(q), and the force ellipsoid.
//!
//! A wrench is F = [f; n] (force \[N\], moment [N·m]), ordered like the twist
//! [v; ω] it does work with: power = fᵀv + nᵀω.

use nalgebra::{DMatrix, DVector, Dim, Matrix, Matrix6xX, RawStorage, Vector3, Vector6};

use crate::chain::{Data, JointKind, Model};
use crate::error::ModelError;
use crate::kinematics::fk::fk_all;
use crate::kinematics::jacobian::{jacobian, point_jacobian};
use crate::kinematics::singularity::Ellipsoid;
use crate::transforms::Transform;

/// §5.2 τ = Jᵀ F: writes the joint torques [N·m or N] that balance the wrench
/// `wrench` = [f; n] the hand exerts on its environment (hand origin,
/// reference axes) into `tau`. Runs forward kinematics and the Jacobian.
pub fn hand_wrench_torques(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    wrench: &Vector6<f64>,
    tau: &mut [f64],
) -> Result<(), ModelError> {
    model.check_q("tau", tau)?;
    let j = jacobian(model, data, q)?;
    jacobian_transpose_mul(j, wrench, tau);
    Ok(())
}

/// §5.2 τ = Jᵀ F for any 6×n Jacobian (rows [v; ω]) and wrench [f; n].
pub fn jacobian_transpose_mul(j: &Matrix6xX<f64>, wrench: &Vector6<f64>, tau: &mut [f64]) {
    for (i, t) in tau.iter_mut().enumerate() {
        *t = j.column(i).dot(wrench);
    }
}

/// §5.2 joint torques that balance a wrench [f; n] exerted at a point fixed on
/// link `link` (0 = base … n; `point` in Σ_link \[m\]), reference axes:
/// τ = J_pointᵀ F. Runs forward kinematics; `jac` is a 6×n scratch buffer.
#[allow(clippy::too_many_arguments)]
pub fn point_wrench_torques(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    link: usize,
    point: &Vector3<f64>,
    wrench: &Vector6<f64>,
    jac: &mut Matrix6xX<f64>,
    tau: &mut [f64],
) -> Result<(), ModelError> {
    model.check_q("tau", tau)?;
    fk_all(model, data, q)?;
    point_jacobian(model, data, link, point, jac)?;
    jacobian_transpose_mul(jac, wrench, tau);
    Ok(())
}

/// §5.3 equivalent transformation of force on one rigid body. `wrench_b` =
/// [f_B; n_B] acting at the origin of Σ_B in Σ_B axes, `a_t_b` = pose of Σ_B
/// in Σ_A; returns the equivalent wrench at the origin of Σ_A in Σ_A axes:
/// f_A = R f_B, n_A = R n_B + p × f_A. Power is invariant: with
/// [`crate::kinematics::twist::transfer_twist`], F_Aᵀ V_A = F_Bᵀ V_B.
pub fn transfer_wrench(a_t_b: &Transform, wrench_b: &Vector6<f64>) -> Vector6<f64> {
    let f = a_t_b.rot * wrench_b.fixed_rows::<3>(0);
    let n = a_t_b.rot * wrench_b.fixed_rows::<3>(3) + a_t_b.pos.cross(&f);
    Vector6::new(f.x, f.y, f.z, n.x, n.y, n.z)
}

/// §5.3 the same force applied at another point, same axes: the moment about
/// the new point is n_Q = n_P + (p_P − p_Q) × f, `r_pq` = p_Q − p_P \[m\].
pub fn shift_wrench(wrench_p: &Vector6<f64>, r_pq: &Vector3<f64>) -> Vector6<f64> {
    let f = wrench_p.fixed_rows::<3>(0).into_owned();
    let n = wrench_p.fixed_rows::<3>(3) - r_pq.cross(&f);
    Vector6::new(f.x, f.y, f.z, n.x, n.y, n.z)
}

/// §5.3.1 gravity torques g(q) [N·m or N]: the joint torques that hold the arm
/// still against gravity, g(q) = −Σ_k J_{v,k}ᵀ m_k g with J_{v,k} the linear
/// Jacobian of link k's centre of mass. Computed by one backward pass over the
/// composite mass and first moment of links i…n (allocation-free); runs
/// forward kinematics. Also the gravity term of M q̈ + h + g = τ.
pub fn gravity_torques(model: &Model, data: &mut Data, q: &[f64], tau: &mut [f64]) -> Result<(), ModelError> {
    model.check_q("tau", tau)?;
    fk_all(model, data, q)?;
    let g = *model.gravity();
    let (mut mass, mut moment) = (0.0, Vector3::zeros()); // Σ m_k, Σ m_k c_k over links i…n
    for i in (0..model.dof()).rev() {
        let inertial = &model.joints()[i].inertial;
        mass += inertial.mass;
        moment += data.frames[i + 1].transform_point(&inertial.com) * inertial.mass;
        let z = data.joint_axes[i];
        tau[i] = match model.joints()[i].kind {
            // −Σ m_k (z × (c_k − p_i))·g = −z · ((Σ m_k c_k − M p_i) × g)
            JointKind::Revolute => -z.dot(&(moment - data.joint_points[i] * mass).cross(&g)),
            JointKind::Prismatic => -z.dot(&g) * mass,
        };
    }
    Ok(())
}

/// §5.2 force ellipsoid {F : ‖Jᵀ F‖ ≤ 1} (hand wrenches producible with unit
/// joint-torque norm): axes = left singular vectors u_i of J, radii = 1/σ_i
/// (∞ along a singular direction: such a force needs no torque).
pub fn force_ellipsoid<R: Dim, C: Dim, S: RawStorage<f64, R, C>>(j: &Matrix<f64, R, C, S>) -> Ellipsoid {
    let jd = DMatrix::from_fn(j.nrows(), j.ncols(), |r, c| j[(r, c)]);
    let svd = jd.svd(true, false);
    let radii = DVector::from_iterator(svd.singular_values.len(), svd.singular_values.iter().map(|&s| 1.0 / s));
    Ellipsoid { axes: svd.u.expect("u requested"), radii }
}
