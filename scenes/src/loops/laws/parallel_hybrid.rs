//! `hybrid` of the 3-RRR (§7.1 + §9 (e)): hybrid position/force control of
//! the plate in a contact task. Along the push direction n the tool is
//! force-controlled: the force f = F_d + K_f (F_d − F_n) − K_v n·v_tool
//! acts along n at the tool point r (from the plate centre), the plate
//! wrench w = (f n, r × f n), applied as base torques τ_f = Jᵀ w (virtual
//! work, ẋ = J θ̇); the other plate directions (tangential position, angle)
//! hold the reference by base-joint PD on θ_d = IK(x_s), x_s the reference
//! with its n component replaced by the estimate's, so that
//! τ = Kp (θ_d − θ) − Kd θ̇ + τ_f. With no other force along n at rest,
//! F_n = F_d. On a stiff
//! surface F_n after a step is about the f of the step before, so the force
//! error goes as (−K_f)ᵏ: K_f < 1 settles it (K_f = 1 rings). On a free
//! path (no contact task) the law refuses to run.

use mechanics::control::SensedState;
use mechanics::parallel::{wrap_angle, PlanarPose};
use nalgebra::{Vector2, Vector3};
use sim::SimError;

use crate::loops::parallel::{model_err, ParallelGains, PlateLaw, PlateTarget};
use crate::loops::LawEntry;

/// Registry line ([`crate::loops::parallel::LAWS`]).
pub const ENTRY: LawEntry<dyn PlateLaw, ParallelGains> = LawEntry {
    name: "hybrid",
    section: "§7.1 + §9 (e)",
    summary: "force along the push direction, τ_f = Jᵀ n (F_d + K_f (F_d − F_n) − K_v ẋ_n); joint PD on IK of the other directions",
    build: |g| Box::new(Hybrid { kp: g.kp, kd: g.kd, kf: g.force_gain, kv: g.force_damping }),
};

/// The law: base-joint PD gains [N·m/rad, N·m·s/rad], force gain K_f (1) and
/// damping along n K_v [N·s/m].
struct Hybrid {
    kp: f64,
    kd: f64,
    kf: f64,
    kv: f64,
}

impl PlateLaw for Hybrid {
    fn torques(&mut self, r: &PlateTarget<'_>, sensed: &SensedState, tau: &mut [f64]) -> Result<(), SimError> {
        let Some(c) = &r.contact else {
            return Err(SimError::Model { what: "3-RRR hybrid law", reason: "it needs a contact task ([task] with the surface to press)".into() });
        };
        let n = c.normal;
        let (p_ref, p_est) = (r.pose.position(), c.estimate.position());
        // The position-controlled part: the reference, its n component at the estimate.
        let p_s = p_ref - n * n.dot(&(p_ref - p_est));
        let mut theta_s = r.model.ik(&PlanarPose::new(p_s.x, p_s.y, r.pose.phi), r.branches).map_err(model_err("3-RRR IK of the hybrid set-point"))?;
        for (i, th) in theta_s.iter_mut().enumerate() {
            *th = sensed.q[i] + wrap_angle(*th - sensed.q[i]);
        }
        let (v, omega, r_t) = (c.estimate_velocity.xy(), c.estimate_velocity.z, c.tool);
        let v_n = n.dot(&(v + omega * Vector2::new(-r_t.y, r_t.x)));
        let f = c.force + self.kf * (c.force - c.measured) - self.kv * v_n;
        let tau_f = c.jacobian.transpose() * Vector3::new(f * n.x, f * n.y, f * (r_t.x * n.y - r_t.y * n.x));
        for i in 0..3 {
            tau[i] = self.kp * (theta_s[i] - sensed.q[i]) - self.kd * sensed.qd[i] + tau_f[i];
        }
        Ok(())
    }
}
