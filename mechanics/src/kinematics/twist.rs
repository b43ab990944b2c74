//! §4.3.2 equivalent transformation of velocity on one rigid body: a twist
//! [v; ω] (velocity of a reference point and angular velocity) seen from
//! another point and other axes of the same body.

use nalgebra::{Vector3, Vector6};

use crate::transforms::Transform;

/// §4.3.2 twist transfer. `twist_b` = [v_B; ω] of a rigid body at the origin of
/// Σ_B in Σ_B axes; `a_t_b` = pose of Σ_B in Σ_A. Returns the same motion at
/// the origin of Σ_A in Σ_A axes: ω_A = R ω_B, v_A = R v_B + p × ω_A
/// (the adjoint map Ad(ᴬT_B)).
pub fn transfer_twist(a_t_b: &Transform, twist_b: &Vector6<f64>) -> Vector6<f64> {
    let v = a_t_b.rot * twist_b.fixed_rows::<3>(0);
    let w = a_t_b.rot * twist_b.fixed_rows::<3>(3);
    let v = v + a_t_b.pos.cross(&w);
    Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z)
}

/// §4.3.2 velocity of another point of the same body, same axes:
/// v_Q = v_P + ω × (p_Q − p_P), where `r_pq` = p_Q − p_P \[m\].
pub fn shift_twist(twist_p: &Vector6<f64>, r_pq: &Vector3<f64>) -> Vector6<f64> {
    let w = twist_p.fixed_rows::<3>(3).into_owned();
    let v = twist_p.fixed_rows::<3>(0) + w.cross(r_pq);
    Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z)
}
