//! `redundant_computed_torque` of the 3-RRR with actuated elbows (§8.3 +
//! §9 (c)): task-space computed torque a = ẍ_d + Kp (x_d − x̂) + Kd (ẋ_d − ẋ̂),
//! the plate-space generalised force w = T_θᵀ τₐ with τₐ =
//! `Parallel3Rrr::inverse_dynamics(x̂, ẋ̂, a)`, then the six torques
//! τ = W⁺ w + N λ (`mechanics::actuation::RedundantActuation` at (θ, x̂)),
//! λ from the run's [`InternalForce`] policy.

use mechanics::actuation::{plate_force_of_base_torques, RedundantActuation, Torques6};
use nalgebra::Vector3;
use sim::SimError;

use crate::loops::actuation::{model_err, InternalForce, RedundantCommand, RedundantLaw, RedundantTarget, TaskGains};
use crate::loops::LawEntry;

/// Registry line ([`crate::loops::actuation::LAWS`]).
pub const ENTRY: LawEntry<dyn RedundantLaw, (TaskGains, InternalForce)> = LawEntry {
    name: "redundant_computed_torque",
    section: "§8.3 + §9 (c)",
    summary: "task-space computed torque, τ = W⁺ w + N λ",
    build: |(g, internal)| Box::new(RedundantComputedTorque { kp: g.kp, kd: g.kd, internal: *internal }),
};

/// The law: task gains [s⁻², s⁻¹] and the internal-force policy.
struct RedundantComputedTorque {
    kp: f64,
    kd: f64,
    internal: InternalForce,
}

impl RedundantLaw for RedundantComputedTorque {
    fn torques(&mut self, r: &RedundantTarget<'_>, tau: &mut [f64]) -> Result<RedundantCommand, SimError> {
        let (model, xh, xdh) = (r.model, r.estimate, r.estimate_velocity);
        let mut err = r.pose.to_vector() - xh.to_vector();
        err[2] = mechanics::parallel::wrap_angle(err[2]);
        let a = r.acceleration + self.kp * err + self.kd * (r.velocity - xdh);
        let tau_a = model.inverse_dynamics(&xh, &xdh, &a, r.branches).map_err(|e| model_err("3-RRR inverse dynamics")(e.to_string()))?;
        let map = RedundantActuation::new(model, &r.theta, &xh).map_err(|e| model_err("3-RRR actuation map")(e.to_string()))?;
        let wrench = plate_force_of_base_torques(&map, &tau_a);
        let tau_mn = map.min_norm(&wrench);
        let lambda = match self.internal {
            InternalForce::None => Vector3::zeros(),
            InternalForce::Constant(l) => l,
            InternalForce::Preload { joint, sign, min_torque } => {
                map.preload(&tau_mn, joint, sign, min_torque).map_err(|e| model_err("3-RRR preload")(e.to_string()))?
            }
        };
        let total: Torques6 = tau_mn + map.internal(&lambda);
        let wrench_residual = (map.plate_wrench(&total) - wrench).abs().max();
        let commanded: [f64; 6] = total.into();
        tau.copy_from_slice(&commanded);
        Ok(RedundantCommand { lambda, wrench_residual })
    }
}
