//! §9 (g) stiffness control: the hand behaves as a spring of prescribed
//! stiffness matrix K about its reference pose (Salisbury's active stiffness).

use nalgebra::{Matrix3, Matrix6, Vector6};

use super::{
    check_joint_gains, check_out, task_param, CommandKind, ControlError, ControlModel, Controller, Param,
    Reference, SensedState, TaskSpace,
};
use crate::chain::Model;
use crate::error::ModelError;
use crate::transforms::pose_error;

/// §9 (g) stiffness control law
///
/// τ = Jᵀ(q) K (x_d − x) − D q̇ + ĝ(q),
///
/// K a symmetric positive semi-definite 6×6 hand stiffness [N/m, N/rad;
/// N·m/m, N·m/rad] over the task rows (rows/columns outside the task are
/// ignored), given in Σ0 axes or, with `hand_axes`, in the hand frame Σe
/// (then K₀ = diag(R, R) K diag(Rᵀ, Rᵀ) turns with the hand); D joint
/// damping [N·m·s/rad]; ĝ the model's gravity. At rest under an external
/// hand force F_ext, K (x_d − x) = −F_ext: the measured hand stiffness is K
/// (for a square, non-singular J and exact ĝ). Reads `reference.hand`;
/// outputs torques.
#[derive(Debug, Clone)]
pub struct StiffnessControl {
    /// Hand stiffness K (6×6, symmetric PSD).
    pub k: Matrix6<f64>,
    /// Joint damping D [N·m·s/rad or N·s/m].
    pub d: Vec<f64>,
    /// K is given in hand axes Σe (else Σ0).
    pub hand_axes: bool,
    /// Add ĝ(q).
    pub gravity_compensation: bool,
    task: TaskSpace,
    cm: ControlModel,
}

impl StiffnessControl {
    /// Stiffness `k` (symmetric within 1e-9 relative, finite), damping `d` ≥ 0
    /// per joint; Σ0 axes, gravity compensation on.
    pub fn new(model: Model, task: TaskSpace, k: Matrix6<f64>, d: Vec<f64>) -> Result<Self, ModelError> {
        check_joint_gains("d", &d, model.dof())?;
        for &v in k.iter() {
            crate::error::finite("stiffness K", v)?;
        }
        let asym = (k - k.transpose()).abs().max();
        if asym > 1e-9 * k.abs().max().max(1.0) {
            return Err(ModelError::InvalidParameter { name: "stiffness K".into(), value: asym, rule: "must be symmetric" });
        }
        Ok(StiffnessControl { k, d, hand_axes: false, gravity_compensation: true, task, cm: ControlModel::new(model) })
    }

    /// Diagonal stiffness `k` (≥ 0) [N/m; N·m/rad].
    pub fn diagonal(model: Model, task: TaskSpace, k: Vector6<f64>, d: Vec<f64>) -> Result<Self, ModelError> {
        super::check_task_gains("k", &k)?;
        Self::new(model, task, Matrix6::from_diagonal(&k), d)
    }

    /// K given in hand axes Σe.
    pub fn in_hand_axes(mut self) -> Self {
        self.hand_axes = true;
        self
    }
}

impl Controller for StiffnessControl {
    fn name(&self) -> &'static str {
        "stiffness"
    }

    fn params(&self) -> Vec<Param> {
        let rows = self.task.selected();
        let mut kv = Vec::with_capacity(rows.len() * rows.len());
        for &a in rows {
            for &b in rows {
                kv.push(self.k[(a, b)]);
            }
        }
        vec![
            task_param(&self.task),
            Param { name: "k (task rows × rows, row-major)", values: kv, unit: "N/m | N·m/rad" },
            Param::new("d", &self.d, "N·m·s/rad"),
            Param::new("hand_axes", &[self.hand_axes as u8 as f64], "bool"),
            Param::new("gravity_compensation", &[self.gravity_compensation as u8 as f64], "bool"),
        ]
    }

    fn command_kind(&self) -> CommandKind {
        CommandKind::Torque
    }

    fn dof(&self) -> usize {
        self.cm.dof()
    }

    fn reset(&mut self) {}

    fn update(&mut self, _dt: f64, s: &SensedState, r: &Reference, out: &mut [f64]) -> Result<(), ControlError> {
        let n = self.cm.dof();
        s.check(n)?;
        check_out(n, out)?;
        self.cm.gravity_and_jacobian(&s.q)?;
        let hand = self.cm.kinematics().hand;
        let mut e = pose_error(&r.hand.pose(), &hand);
        self.task.mask(&mut e);
        let mut f = if self.hand_axes {
            // K₀ e = R₆ K R₆ᵀ e.
            let rt: Matrix3<f64> = hand.rot.transpose();
            let el = rt * e.fixed_rows::<3>(0);
            let ea = rt * e.fixed_rows::<3>(3);
            let fe = self.k * Vector6::new(el.x, el.y, el.z, ea.x, ea.y, ea.z);
            let fl = hand.rot * fe.fixed_rows::<3>(0);
            let fa = hand.rot * fe.fixed_rows::<3>(3);
            Vector6::new(fl.x, fl.y, fl.z, fa.x, fa.y, fa.z)
        } else {
            self.k * e
        };
        self.task.mask(&mut f);
        for i in 0..n {
            out[i] = -self.d[i] * s.qd[i] + if self.gravity_compensation { self.cm.g[i] } else { 0.0 };
        }
        self.cm.add_jt(&self.task, &f, out);
        Ok(())
    }
}
