//! Joint-space reference trajectories (§9): quintic rest-to-rest segments
//! through a list of waypoints.

use crate::error::ModelError;

/// A reference sample: desired position, velocity and acceleration per joint.
#[derive(Debug, Clone, PartialEq)]
pub struct JointReference {
    /// q_d [rad or m].
    pub q: Vec<f64>,
    /// q̇_d [rad/s or m/s].
    pub qd: Vec<f64>,
    /// q̈_d [rad/s² or m/s²].
    pub qdd: Vec<f64>,
}

impl JointReference {
    /// A zero reference for n joints (the buffer a trajectory samples into).
    pub fn zeros(n: usize) -> Self {
        JointReference { q: vec![0.0; n], qd: vec![0.0; n], qdd: vec![0.0; n] }
    }
}

/// Rest-to-rest quintic blend s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ on τ ∈ [0, 1], with its
/// first and second derivatives with respect to τ: zero velocity and
/// acceleration at both ends.
pub fn quintic_blend(tau: f64) -> (f64, f64, f64) {
    let t = tau.clamp(0.0, 1.0);
    let (t2, t3) = (t * t, t * t * t);
    let s = t3 * (10.0 - 15.0 * t + 6.0 * t2);
    let ds = 30.0 * t2 * (1.0 - 2.0 * t + t2);
    let dds = 60.0 * t * (1.0 - 3.0 * t + 2.0 * t2);
    (s, ds, dds)
}

/// Joint trajectory through waypoints q⁰ → q¹ → … with one quintic rest-to-rest
/// segment of `segment_time` seconds between consecutive waypoints; it holds
/// the last waypoint afterwards (and the first one before t = 0).
#[derive(Debug, Clone, PartialEq)]
pub struct QuinticPath {
    waypoints: Vec<Vec<f64>>,
    segment_time: f64,
}

impl QuinticPath {
    /// Checks that there is at least one waypoint, that all have the same length,
    /// all entries are finite, and `segment_time` > 0 [s].
    pub fn new(waypoints: Vec<Vec<f64>>, segment_time: f64) -> Result<Self, ModelError> {
        let n = waypoints.first().map(Vec::len).ok_or(ModelError::WrongLength {
            what: "waypoints",
            got: 0,
            expected: 1,
        })?;
        for w in &waypoints {
            if w.len() != n {
                return Err(ModelError::WrongLength { what: "waypoint", got: w.len(), expected: n });
            }
            for &v in w {
                crate::error::finite("waypoint entry", v)?;
            }
        }
        crate::error::positive("segment_time", segment_time)?;
        Ok(QuinticPath { waypoints, segment_time })
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.waypoints[0].len()
    }

    /// Time at which the last waypoint is reached [s].
    pub fn duration(&self) -> f64 {
        self.segment_time * (self.waypoints.len() - 1) as f64
    }

    /// Samples the reference at time `t` [s] into `out` (no allocation).
    pub fn sample_into(&self, t: f64, out: &mut JointReference) {
        let segments = self.waypoints.len() - 1;
        let (k, tau) = if segments == 0 || t <= 0.0 {
            (0, 0.0)
        } else if t >= self.duration() {
            (segments - 1, 1.0)
        } else {
            let k = ((t / self.segment_time) as usize).min(segments - 1);
            (k, t / self.segment_time - k as f64)
        };
        let a = &self.waypoints[k];
        let b = &self.waypoints[(k + 1).min(segments)];
        let (s, ds, dds) = quintic_blend(tau);
        let tt = self.segment_time;
        for i in 0..a.len() {
            let d = b[i] - a[i];
            out.q[i] = a[i] + d * s;
            out.qd[i] = d * ds / tt;
            out.qdd[i] = d * dds / (tt * tt);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quintic_derivatives_match_finite_differences() {
        let path = QuinticPath::new(vec![vec![0.1, -0.4], vec![1.2, 0.7], vec![0.0, 0.0]], 0.8).unwrap();
        let (mut a, mut b, mut c) = (JointReference::zeros(2), JointReference::zeros(2), JointReference::zeros(2));
        let h = 1e-6;
        for &t in &[0.13, 0.4, 0.79, 1.1, 1.55] {
            path.sample_into(t - h, &mut a);
            path.sample_into(t, &mut b);
            path.sample_into(t + h, &mut c);
            for i in 0..2 {
                assert!(((c.q[i] - a.q[i]) / (2.0 * h) - b.qd[i]).abs() < 1e-6);
                assert!(((c.qd[i] - a.qd[i]) / (2.0 * h) - b.qdd[i]).abs() < 1e-4);
            }
        }
        path.sample_into(0.8, &mut b);
        assert!((b.q[0] - 1.2).abs() < 1e-15 && b.qd[0].abs() < 1e-12 && b.qdd[0].abs() < 1e-9);
        path.sample_into(5.0, &mut b);
        assert_eq!(b.q, vec![0.0, 0.0]);
    }
}
