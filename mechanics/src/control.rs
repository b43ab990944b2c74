//! §9 motion control laws. Controllers see sensed joint state and a reference
//! and return joint torques; they never see the simulation.

use nalgebra::{DMatrix, DVector};

use crate::dynamics::Dynamics;
use crate::error::ModelError;
use crate::trajectory::JointReference;

/// §9 (c) computed-torque control in joint space: linearisation compensator
/// plus servo compensator,
/// τ = M̂(q) (q̈_d + K_v (q̇_d − q̇) + K_p (q_d − q)) + ĥ(q, q̇) + ĝ(q),
/// where M̂, ĥ, ĝ come from the controller's own model (which may differ from
/// the simulated mechanism). With an exact model the closed loop is
/// ë + K_v ė + K_p e = 0 for e = q_d − q.
#[derive(Debug, Clone)]
pub struct ComputedTorque {
    /// Position gains K_p per joint [1/s²].
    pub kp: Vec<f64>,
    /// Velocity gains K_v per joint [1/s].
    pub kv: Vec<f64>,
    m: DMatrix<f64>,
    bias: DVector<f64>,
}

impl ComputedTorque {
    /// Gains per joint; all must be finite and ≥ 0, one per joint.
    pub fn new(kp: Vec<f64>, kv: Vec<f64>) -> Result<Self, ModelError> {
        if kv.len() != kp.len() {
            return Err(ModelError::WrongLength { what: "kv", got: kv.len(), expected: kp.len() });
        }
        for &k in kp.iter().chain(&kv) {
            crate::error::non_negative("gain", k)?;
        }
        let n = kp.len();
        Ok(ComputedTorque { kp, kv, m: DMatrix::zeros(n, n), bias: DVector::zeros(n) })
    }

    /// Gains for a critically damped error response with natural frequency
    /// ω [rad/s] on every one of n joints: K_p = ω², K_v = 2ω.
    pub fn critically_damped(n: usize, omega: f64) -> Result<Self, ModelError> {
        crate::error::positive("omega", omega)?;
        Self::new(vec![omega * omega; n], vec![2.0 * omega; n])
    }

    /// Writes τ for the sensed state (q, q̇) and reference `r` into `tau`
    /// (no allocation). Panics if lengths differ from the model's dof.
    pub fn torque<D: Dynamics>(
        &mut self,
        model: &D,
        data: &mut D::Data,
        q: &[f64],
        qd: &[f64],
        r: &JointReference,
        tau: &mut [f64],
    ) {
        let n = model.dof();
        assert!(q.len() == n && qd.len() == n && tau.len() == n && self.kp.len() == n, "length mismatch");
        model.mass_matrix_into(data, q, &mut self.m);
        model.bias_into(data, q, qd, &mut self.bias);
        for i in 0..n {
            let mut s = self.bias[i];
            for j in 0..n {
                let a = r.qdd[j] + self.kv[j] * (r.qd[j] - qd[j]) + self.kp[j] * (r.q[j] - q[j]);
                s += self.m[(i, j)] * a;
            }
            tau[i] = s;
        }
    }
}
