//! `computed_torque` of the 3-RRR (§7.1 + §9 (c)): the closed-chain inverse
//! dynamics along the plate reference (`Parallel3Rrr::inverse_dynamics`)
//! plus base-joint PD, τ = τ_ID(x_d, ẋ_d, ẍ_d) + Kp (θ_d − θ) + Kd (θ̇_d − θ̇).

use mechanics::control::SensedState;
use sim::SimError;

use crate::loops::parallel::{model_err, ParallelGains, PlateLaw, PlateTarget};
use crate::loops::LawEntry;

/// Registry line ([`crate::loops::parallel::LAWS`]).
pub const ENTRY: LawEntry<dyn PlateLaw, ParallelGains> = LawEntry {
    name: "computed_torque",
    section: "§7.1 + §9 (c)",
    summary: "τ = closed-chain inverse dynamics along x_d + Kp (θ_d − θ) + Kd (θ̇_d − θ̇)",
    build: |g| Box::new(ComputedTorque { kp: g.kp, kd: g.kd }),
};

/// The law, with its PD gains [N·m/rad, N·m·s/rad].
struct ComputedTorque {
    kp: f64,
    kd: f64,
}

impl PlateLaw for ComputedTorque {
    fn torques(&mut self, r: &PlateTarget<'_>, sensed: &SensedState, tau: &mut [f64]) -> Result<(), SimError> {
        let ff = r.model.inverse_dynamics(&r.pose, &r.velocity, &r.acceleration, r.branches).map_err(model_err("3-RRR inverse dynamics"))?;
        for i in 0..3 {
            tau[i] = ff[i] + self.kp * (r.theta[i] - sensed.q[i]) + self.kd * (r.theta_rate[i] - sensed.qd[i]);
        }
        Ok(())
    }
}
