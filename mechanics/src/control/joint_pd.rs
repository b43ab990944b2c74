//! §9 (a) hand position control by inverse kinematics plus joint position
//! control: the hand reference is converted to joint set-points (q_d, q̇_d),
//! which a joint PD servo (or the driver's own position/velocity loop) follows.

use nalgebra::Vector6;

use super::{
    check_joint_gains, check_out, task_param, CommandKind, ControlError, ControlModel, Controller, Param,
    Reference, SensedState, TaskSpace,
};
use crate::chain::Model;
use crate::error::ModelError;
use crate::transforms::pose_error;

/// Where [`IkJointPd`] takes its joint set-points from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum JointSource {
    /// `reference.joint` directly (a joint trajectory; no IK).
    Joint,
    /// IK of `reference.hand` on the given task rows: `iterations` damped
    /// least-squares (Newton) steps q ← q + J⁺(q)(x_d − x(q)) per tick, seeded
    /// with the previous tick's solution (the sensed q after a reset);
    /// q̇_d = J⁺(q_d) ẋ_d. Damping λ \[m\] of J⁺.
    HandIk {
        /// Task rows solved for.
        task: TaskSpace,
        /// Newton steps per tick (≥ 1).
        iterations: usize,
        /// Pseudo-inverse damping λ \[m\].
        lambda: f64,
    },
}

/// §9 (a) IK + joint position control. With joint set-points (q_d, q̇_d)
/// from [`JointSource`], the output depends on the driver type:
///
/// * [`CommandKind::Torque`]: joint PD, τ = K_p (q_d − q) + K_d (q̇_d − q̇) [+ ĝ(q)];
/// * [`CommandKind::Position`]: u = q_d (a position-type driver closes the loop);
/// * [`CommandKind::Velocity`]: u = q̇_d + k_pos (q_d − q) (a velocity-type
///   driver; k_pos [1/s] from `velocity_gain`).
#[derive(Debug, Clone)]
pub struct IkJointPd {
    /// Joint stiffness K_p [N·m/rad or N/m] (torque output).
    pub kp: Vec<f64>,
    /// Joint damping K_d [N·m·s/rad or N·s/m] (torque output).
    pub kd: Vec<f64>,
    /// Position-error gain k_pos of the velocity output [1/s].
    pub velocity_gain: f64,
    /// Add the model's gravity torque ĝ(q) (torque output).
    pub gravity_compensation: bool,
    source: JointSource,
    kind: CommandKind,
    cm: ControlModel,
    q_ik: Vec<f64>,
    qd_ik: Vec<f64>,
    seeded: bool,
}

impl IkJointPd {
    /// Joint PD with gains K_p, K_d (one per joint, ≥ 0), gravity compensation
    /// on, torque output.
    pub fn new(model: Model, source: JointSource, kp: Vec<f64>, kd: Vec<f64>) -> Result<Self, ModelError> {
        let n = model.dof();
        check_joint_gains("kp", &kp, n)?;
        check_joint_gains("kd", &kd, n)?;
        if let JointSource::HandIk { iterations, lambda, .. } = source {
            if iterations == 0 {
                return Err(ModelError::InvalidParameter { name: "iterations".into(), value: 0.0, rule: "must be >= 1" });
            }
            crate::error::non_negative("lambda", lambda)?;
        }
        Ok(IkJointPd {
            kp,
            kd,
            velocity_gain: 20.0,
            gravity_compensation: true,
            source,
            kind: CommandKind::Torque,
            cm: ControlModel::new(model),
            q_ik: vec![0.0; n],
            qd_ik: vec![0.0; n],
            seeded: false,
        })
    }

    /// Output kind (torque, or a set-point for a position/velocity-type driver).
    pub fn with_output(mut self, kind: CommandKind) -> Self {
        self.kind = kind;
        self
    }

    /// The joint set-points (q_d, q̇_d) of the last tick.
    pub fn setpoints(&self) -> (&[f64], &[f64]) {
        (&self.q_ik, &self.qd_ik)
    }

    fn setpoints_from(&mut self, s: &SensedState, r: &Reference) -> Result<(), ControlError> {
        let n = self.cm.dof();
        match self.source {
            JointSource::Joint => {
                if r.joint.q.len() != n || r.joint.qd.len() != n {
                    return Err(ModelError::WrongLength { what: "reference.joint", got: r.joint.q.len(), expected: n }.into());
                }
                self.q_ik.copy_from_slice(&r.joint.q);
                self.qd_ik.copy_from_slice(&r.joint.qd);
            }
            JointSource::HandIk { task, iterations, lambda } => {
                if !self.seeded {
                    self.q_ik.copy_from_slice(&s.q);
                    self.seeded = true;
                }
                for _ in 0..iterations {
                    self.cm.jacobian(&self.q_ik)?;
                    let e = pose_error(&r.hand.pose(), &self.cm.kinematics().hand);
                    self.cm.dls_step(&task, &e, lambda, &mut self.qd_ik)?;
                    for i in 0..n {
                        self.q_ik[i] += self.qd_ik[i];
                    }
                }
                self.cm.jacobian(&self.q_ik)?;
                let v: Vector6<f64> = r.hand.velocity;
                self.cm.dls_step(&task, &v, lambda, &mut self.qd_ik)?;
            }
        }
        Ok(())
    }
}

impl Controller for IkJointPd {
    fn name(&self) -> &'static str {
        "ik_joint_pd"
    }

    fn params(&self) -> Vec<Param> {
        let mut p = vec![
            Param::new("kp", &self.kp, "N·m/rad"),
            Param::new("kd", &self.kd, "N·m·s/rad"),
            Param::new("velocity_gain", &[self.velocity_gain], "1/s"),
            Param::new("gravity_compensation", &[self.gravity_compensation as u8 as f64], "bool"),
            Param::new(
                "output (0 torque, 1 position, 2 velocity)",
                &[match self.kind {
                    CommandKind::Torque => 0.0,
                    CommandKind::Position => 1.0,
                    CommandKind::Velocity => 2.0,
                }],
                "-",
            ),
        ];
        if let JointSource::HandIk { task, iterations, lambda } = self.source {
            p.push(task_param(&task));
            p.push(Param::new("ik_iterations", &[iterations as f64], "-"));
            p.push(Param::new("ik_lambda", &[lambda], "m"));
        }
        p
    }

    fn command_kind(&self) -> CommandKind {
        self.kind
    }

    fn dof(&self) -> usize {
        self.cm.dof()
    }

    fn reset(&mut self) {
        self.seeded = false;
    }

    fn update(&mut self, _dt: f64, s: &SensedState, r: &Reference, out: &mut [f64]) -> Result<(), ControlError> {
        let n = self.cm.dof();
        s.check(n)?;
        check_out(n, out)?;
        self.setpoints_from(s, r)?;
        match self.kind {
            CommandKind::Position => out.copy_from_slice(&self.q_ik),
            CommandKind::Velocity => {
                for i in 0..n {
                    out[i] = self.qd_ik[i] + self.velocity_gain * (self.q_ik[i] - s.q[i]);
                }
            }
            CommandKind::Torque => {
                if self.gravity_compensation {
                    self.cm.gravity_and_jacobian(&s.q)?;
                }
                for i in 0..n {
                    let g = if self.gravity_compensation { self.cm.g[i] } else { 0.0 };
                    out[i] = self.kp[i] * (self.q_ik[i] - s.q[i]) + self.kd[i] * (self.qd_ik[i] - s.qd[i]) + g;
                }
            }
        }
        Ok(())
    }
}
