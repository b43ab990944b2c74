//! §9 (d) hand force control through the statics relation τ = Jᵀ F with
//! force-sensor feedback.

use nalgebra::Vector6;

use super::{
    check_joint_gains, check_out, check_task_gains, task_param, task_values, wrench_of, CommandKind, ControlError,
    ControlModel, Controller, Param, Reference, SensedState, TaskSpace, WrenchFilter,
};
use crate::chain::Model;
use crate::error::ModelError;

/// Gains of [`super::ForceControl`] (task diagonals, [`TaskSpace`] layout).
#[derive(Debug, Clone, PartialEq)]
pub struct ForceGains {
    /// Proportional force-error gain K_f [-].
    pub kf: Vector6<f64>,
    /// Integral force-error gain K_i [1/s].
    pub ki: Vector6<f64>,
    /// Hand damping D_x [N·s/m; N·m·s/rad].
    pub dx: Vector6<f64>,
    /// Joint damping K_v [N·m·s/rad], one per joint.
    pub kv: Vec<f64>,
    /// Anti-windup bound |∫(F_d − F) dt| ≤ limit per row [N·s].
    pub integral_limit: f64,
    /// Contact gate of the integral \[N\]: a row integrates only while the
    /// sensed force along it is at least this, so the integral does not wind
    /// up in free flight before contact (0 = always integrate).
    pub contact_threshold: f64,
    /// Low-pass cut-off of the force reading \[Hz\] (`None` = raw reading).
    pub filter_hz: Option<f64>,
}

impl ForceGains {
    /// PI gains `kf`, `ki` and hand damping `dx` equal on all rows, no joint
    /// damping, integral limit 10 N·s, contact gate 0.2 N, no filter.
    pub fn uniform(n: usize, kf: f64, ki: f64, dx: f64) -> Self {
        ForceGains {
            kf: Vector6::repeat(kf),
            ki: Vector6::repeat(ki),
            dx: Vector6::repeat(dx),
            kv: vec![0.0; n],
            integral_limit: 10.0,
            contact_threshold: DEFAULT_CONTACT_THRESHOLD,
            filter_hz: None,
        }
    }

    pub(crate) fn check(&self, n: usize) -> Result<(), ModelError> {
        check_task_gains("kf", &self.kf)?;
        check_task_gains("ki", &self.ki)?;
        check_task_gains("dx", &self.dx)?;
        check_joint_gains("kv", &self.kv, n)?;
        crate::error::non_negative("integral_limit", self.integral_limit)?;
        crate::error::non_negative("contact_threshold", self.contact_threshold)?;
        if let Some(f) = self.filter_hz {
            crate::error::positive("filter_hz", f)?;
        }
        Ok(())
    }
}

/// §9 (d) Jᵀ hand force control with force feedback (P/PI on the force error):
///
/// F_cmd = F_d + K_f (F_d − F) + K_i ∫(F_d − F) dt,
/// τ = Jᵀ(q) (F_cmd − D_x ẋ) − K_v q̇ + ĝ(q),
///
/// F the sensed wrench (hand on the environment, Σ0; optionally low-pass
/// filtered), F_d = `reference.force`, ẋ = J q̇. At rest in contact the
/// plant balance Jᵀ F = τ − g gives F = F_cmd, and the integral drives
/// F → F_d. Acts on the task rows only (others get no force and no damping).
/// Needs the force sensor; outputs torques.
#[derive(Debug, Clone)]
pub struct ForceControl {
    /// Gains.
    pub gains: ForceGains,
    /// Add ĝ(q).
    pub gravity_compensation: bool,
    task: TaskSpace,
    cm: ControlModel,
    integral: Vector6<f64>,
    filter: WrenchFilter,
}

impl ForceControl {
    /// Force control on the task rows with `gains`; gravity compensation on.
    pub fn new(model: Model, task: TaskSpace, gains: ForceGains) -> Result<Self, ModelError> {
        gains.check(model.dof())?;
        let filter = WrenchFilter::new(gains.filter_hz);
        Ok(ForceControl { gains, gravity_compensation: true, task, cm: ControlModel::new(model), integral: Vector6::zeros(), filter })
    }

    /// The force-error integral ∫(F_d − F) dt [N·s].
    pub fn integral(&self) -> &Vector6<f64> {
        &self.integral
    }
}

/// Default contact gate of the force integral \[N\] ([`ForceGains::contact_threshold`]).
pub const DEFAULT_CONTACT_THRESHOLD: f64 = 0.2;

/// F_cmd = F_d + K_f e + K_i ∫e over `rows`, with the anti-windup clamp
/// |∫e| ≤ `limit` and the contact gate: a row integrates only while
/// |F| ≥ `gate` (no windup before contact).
#[allow(clippy::too_many_arguments)]
pub(crate) fn pi_force(
    rows: impl Iterator<Item = usize>,
    dt: f64,
    fd: &Vector6<f64>,
    f: &Vector6<f64>,
    kf: &Vector6<f64>,
    ki: &Vector6<f64>,
    limit: f64,
    gate: f64,
    integral: &mut Vector6<f64>,
) -> Vector6<f64> {
    let mut cmd = Vector6::zeros();
    for r in rows {
        let e = fd[r] - f[r];
        if f[r].abs() >= gate {
            integral[r] = (integral[r] + e * dt).clamp(-limit, limit);
        }
        cmd[r] = fd[r] + kf[r] * e + ki[r] * integral[r];
    }
    cmd
}

impl Controller for ForceControl {
    fn name(&self) -> &'static str {
        "force"
    }

    fn params(&self) -> Vec<Param> {
        let g = &self.gains;
        vec![
            task_param(&self.task),
            Param { name: "kf", values: task_values(&self.task, &g.kf), unit: "-" },
            Param { name: "ki", values: task_values(&self.task, &g.ki), unit: "1/s" },
            Param { name: "dx", values: task_values(&self.task, &g.dx), unit: "N·s/m | N·m·s/rad" },
            Param::new("kv", &g.kv, "N·m·s/rad"),
            Param::new("integral_limit", &[g.integral_limit], "N·s"),
            Param::new("contact_threshold", &[g.contact_threshold], "N"),
            Param::new("filter_hz", &[g.filter_hz.unwrap_or(0.0)], "Hz (0 = off)"),
            Param::new("gravity_compensation", &[self.gravity_compensation as u8 as f64], "bool"),
        ]
    }

    fn command_kind(&self) -> CommandKind {
        CommandKind::Torque
    }

    fn dof(&self) -> usize {
        self.cm.dof()
    }

    fn needs_force_sensor(&self) -> bool {
        true
    }

    fn reset(&mut self) {
        self.integral = Vector6::zeros();
        self.filter.reset();
    }

    fn update(&mut self, dt: f64, s: &SensedState, r: &Reference, out: &mut [f64]) -> Result<(), ControlError> {
        let n = self.cm.dof();
        s.check(n)?;
        check_out(n, out)?;
        let raw = wrench_of(s, "force")?;
        let f = self.filter.apply(dt, &raw);
        self.cm.gravity_and_jacobian(&s.q)?;
        let xd = self.cm.hand_velocity(&s.qd);
        let g = &self.gains;
        let mut cmd = pi_force(self.task.selected().iter().copied(), dt, &r.force, &f, &g.kf, &g.ki, g.integral_limit, g.contact_threshold, &mut self.integral);
        cmd -= g.dx.component_mul(&xd);
        for i in 0..n {
            out[i] = -g.kv[i] * s.qd[i] + if self.gravity_compensation { self.cm.g[i] } else { 0.0 };
        }
        self.cm.add_jt(&self.task, &cmd, out);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The contact gate: in free flight (sensed force 0 < gate) the integral
    /// stays at zero however long the force reference is held, so there is
    /// no windup to overshoot at impact; in contact it integrates e·dt.
    #[test]
    fn force_integral_runs_only_in_contact() {
        let (kf, ki) = (Vector6::repeat(0.2), Vector6::repeat(15.0));
        let fd = Vector6::new(0.0, 0.0, 5.0, 0.0, 0.0, 0.0);
        let mut integral = Vector6::zeros();
        for _ in 0..1000 {
            let cmd = pi_force([2].into_iter(), 1e-3, &fd, &Vector6::zeros(), &kf, &ki, 10.0, 0.2, &mut integral);
            assert_eq!(cmd[2], 5.0 * 1.2);
        }
        assert_eq!(integral, Vector6::zeros());
        let f = Vector6::new(0.0, 0.0, 4.0, 0.0, 0.0, 0.0);
        for _ in 0..100 {
            pi_force([2].into_iter(), 1e-3, &fd, &f, &kf, &ki, 10.0, 0.2, &mut integral);
        }
        assert!((integral[2] - 0.1).abs() < 1e-12, "∫e dt = {}", integral[2]);
        // Gate 0: the classic PI winds up in free flight.
        let mut wound = Vector6::zeros();
        for _ in 0..1000 {
            pi_force([2].into_iter(), 1e-3, &fd, &Vector6::zeros(), &kf, &ki, 10.0, 0.0, &mut wound);
        }
        assert!((wound[2] - 5.0).abs() < 1e-9);
    }
}
