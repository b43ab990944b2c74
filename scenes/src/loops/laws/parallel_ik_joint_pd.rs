//! `ik_joint_pd` of the 3-RRR (§7.1 + §9 (a)): the plate reference through
//! the mechanism's IK, then base-joint PD, τ = Kp (θ_d − θ) + Kd (θ̇_d − θ̇).

use mechanics::control::SensedState;
use sim::SimError;

use crate::loops::parallel::{ParallelGains, PlateLaw, PlateTarget};
use crate::loops::LawEntry;

/// Registry line ([`crate::loops::parallel::LAWS`]).
pub const ENTRY: LawEntry<dyn PlateLaw, ParallelGains> = LawEntry {
    name: "ik_joint_pd",
    section: "§7.1 + §9 (a)",
    summary: "θ_d = IK(x_d), τ = Kp (θ_d − θ) + Kd (θ̇_d − θ̇)",
    build: |g| Box::new(IkJointPd { kp: g.kp, kd: g.kd }),
};

/// The law, with its gains [N·m/rad, N·m·s/rad].
struct IkJointPd {
    kp: f64,
    kd: f64,
}

impl PlateLaw for IkJointPd {
    fn torques(&mut self, r: &PlateTarget<'_>, sensed: &SensedState, tau: &mut [f64]) -> Result<(), SimError> {
        for i in 0..3 {
            tau[i] = self.kp * (r.theta[i] - sensed.q[i]) + self.kd * (r.theta_rate[i] - sensed.qd[i]);
        }
        Ok(())
    }
}
