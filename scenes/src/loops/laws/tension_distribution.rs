//! `tension_distribution` of the wire body (§7.3 + §9 (c)): the commanded
//! body acceleration a = ẍ_d + Kp (x_d − x) + Kd (ẋ_d − ẋ) (x = (x, y, φ)),
//! the wrench the wires must supply M a − w_g (M = diag(m, m, I)), and the
//! tensions of the model's tension distribution at the estimated pose,
//! every one in [t_min, t_max] (`WireMechanism::tensions`).

use mechanics::wire::TensionObjective;
use sim::SimError;

use crate::loops::wire::{feedforward_wrench, BodyTarget, WireGains, WireLaw};
use crate::loops::LawEntry;

/// Registry line ([`crate::loops::wire::LAWS`]).
pub const ENTRY: LawEntry<dyn WireLaw, WireGains> = LawEntry {
    name: "tension_distribution",
    section: "§7.3 + §9 (c)",
    summary: "a = ẍ_d + Kp e + Kd ė, tensions t(M a − w_g) in [t_min, t_max]",
    build: |g| Box::new(TensionDistribution { kp: g.kp, kd: g.kd, objective: g.objective }),
};

/// The law: pose PD gains [s⁻², s⁻¹] and the tension objective.
struct TensionDistribution {
    kp: f64,
    kd: f64,
    objective: TensionObjective,
}

impl WireLaw for TensionDistribution {
    fn tensions(&mut self, r: &BodyTarget<'_>, tensions: &mut [f64]) -> Result<(), SimError> {
        let acc = r.acceleration + self.kp * (r.pose.to_vector() - r.estimate.to_vector()) + self.kd * (r.velocity - r.estimate_velocity);
        let t = r.t;
        let tens = r
            .model
            .tensions(&r.estimate, &feedforward_wrench(r.model, &acc), self.objective)
            .map_err(|e| SimError::Model { what: "wire tension distribution during the run", reason: format!("at t = {t:.3} s: {e}") })?;
        tensions.copy_from_slice(&tens.t);
        Ok(())
    }
}
