//! §9 (e) hybrid position/force control (Raibert–Craig) with a selection
//! matrix S in a task frame: position-controlled directions follow the hand
//! reference, force-controlled directions the desired force.

use nalgebra::{DMatrix, DVector, Matrix3, Matrix6xX, Vector3, Vector6};

use super::computed_torque::apply_inverse_dynamics;
use super::force::{pi_force, DEFAULT_CONTACT_THRESHOLD};
use super::{
    check_out, check_task_gains, task_param, task_values, wrench_of, CommandKind, ControlError,
    ControlModel, Controller, Param, Reference, SensedState, TaskSpace, WrenchFilter,
};
use crate::chain::Model;
use crate::dynamics::cholesky_solve_in_place;

use crate::error::ModelError;
use crate::kinematics::jacobian::rotate_rows;
use crate::transforms::pose_error;

/// Gains of [`HybridControl`], task-frame diagonals ([`TaskSpace`] layout).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HybridGains {
    /// Position gains K_p [1/s²] (position rows).
    pub kp: Vector6<f64>,
    /// Velocity gains K_v [1/s] (position rows).
    pub kv: Vector6<f64>,
    /// Proportional force gains K_f [-] (force rows).
    pub kf: Vector6<f64>,
    /// Integral force gains K_i [1/s] (force rows).
    pub ki: Vector6<f64>,
    /// Velocity damping of the force rows D_f [1/s] (an acceleration −D_f ẋ).
    pub df: Vector6<f64>,
    /// Anti-windup bound of the force integral [N·s].
    pub integral_limit: f64,
    /// Contact gate of the force integral \[N\]: a force row integrates only
    /// while the sensed force along it is at least this (no windup before
    /// contact; 0 = always).
    pub contact_threshold: f64,
    /// Low-pass cut-off of the force reading \[Hz\] (`None` = raw).
    pub filter_hz: Option<f64>,
}

impl HybridGains {
    /// Critically damped position rows of natural frequency `omega` [rad/s];
    /// force rows with P gain `kf`, I gain `ki` and damping `df`.
    pub fn new(omega: f64, kf: f64, ki: f64, df: f64) -> Self {
        HybridGains {
            kp: Vector6::repeat(omega * omega),
            kv: Vector6::repeat(2.0 * omega),
            kf: Vector6::repeat(kf),
            ki: Vector6::repeat(ki),
            df: Vector6::repeat(df),
            integral_limit: 10.0,
            contact_threshold: DEFAULT_CONTACT_THRESHOLD,
            filter_hz: None,
        }
    }
}

/// §9 (e) hybrid position/force control. In the task frame Σt (rotation
/// R_t in Σ0, applied to both the linear and the angular rows; quantities in
/// Σt written ·ᵗ) the selection S = diag(s_k), s_k = 1 for a
/// position-controlled and 0 for a force-controlled direction, splits the law:
///
/// bᵗ = S (ẍ_dᵗ + K_v (ẋ_dᵗ − ẋᵗ) + K_p eᵗ) − (I − S) D_f ẋᵗ − (J̇ q̇)ᵗ,
/// F_cmdᵗ = (I − S) (F_dᵗ + K_f (F_dᵗ − Fᵗ) + K_i ∫(F_dᵗ − Fᵗ) dt),
/// τ = M̂ J_t⁺ bᵗ + ĥ + ĝ + J_tᵀ F_cmdᵗ,  J_t = diag(R_tᵀ, R_tᵀ) J,
///
/// i.e. resolved-acceleration (computed-torque) control in the position
/// directions and PI force feedback through Jᵀ in the force directions,
/// on the controller's own model. With the plant M q̈ + h + g = τ − Jᵀ F the
/// hand obeys ẍ = b + Λ⁻¹ (F_cmd − F): in contact with a stiff surface the
/// force rows settle at F = F_d. The [`TaskSpace`] rows are rows of Σt
/// (planar arms: R_t a rotation about z and rows (x, y)). Needs the force
/// sensor; outputs torques.
#[derive(Debug, Clone)]
pub struct HybridControl {
    /// Gains.
    pub gains: HybridGains,
    /// Task frame R_t (its columns are the task axes in Σ0).
    pub frame: Matrix3<f64>,
    /// s_k = true: task-frame row k is position-controlled (S_kk = 1); false: force.
    pub position_rows: [bool; 6],
    /// Pseudo-inverse damping λ \[m\].
    pub lambda: f64,
    /// Null-space velocity damping [1/s] (m < n).
    pub k_null: f64,
    /// Cancel the measured contact force along the position-controlled
    /// directions **while the reference moves along them** (sliding
    /// friction): F_cmdᵗ += S Fᵗ on rows with v_dᵗ ≠ 0, so that a tangential
    /// force does not leak into the force directions through the arm's
    /// task-space inertia coupling. Rows at rest are not compensated: there
    /// static friction holds the hand, and cancelling it would act as an
    /// integrator that drives the contact to the slip limit. Default on.
    pub compensate_contact_forces: bool,
    task: TaskSpace,
    cm: ControlModel,
    jt: Matrix6xX<f64>,
    integral: Vector6<f64>,
    filter: WrenchFilter,
    /// Scratch for the decoupling solve M̂ u = Jᵀ (F_cmd − F).
    m_work: DMatrix<f64>,
    u: DVector<f64>,
}

fn rot6(r: &Matrix3<f64>, v: &Vector6<f64>) -> Vector6<f64> {
    let a: Vector3<f64> = r * v.fixed_rows::<3>(0);
    let b: Vector3<f64> = r * v.fixed_rows::<3>(3);
    Vector6::new(a.x, a.y, a.z, b.x, b.y, b.z)
}

impl HybridControl {
    /// Hybrid control on the task rows in the task frame `frame` (orthonormal),
    /// `position_rows[k]` = true for position control of task-frame row k.
    pub fn new(
        model: Model,
        task: TaskSpace,
        frame: Matrix3<f64>,
        position_rows: [bool; 6],
        gains: HybridGains,
    ) -> Result<Self, ModelError> {
        for (name, g) in [("kp", &gains.kp), ("kv", &gains.kv), ("kf", &gains.kf), ("ki", &gains.ki), ("df", &gains.df)] {
            check_task_gains(name, g)?;
        }
        crate::error::non_negative("integral_limit", gains.integral_limit)?;
        crate::error::non_negative("contact_threshold", gains.contact_threshold)?;
        let err = (frame.transpose() * frame - Matrix3::identity()).abs().max();
        if !(err < 1e-9) || frame.determinant() < 0.0 {
            return Err(ModelError::InvalidParameter { name: "task frame".into(), value: err, rule: "must be a rotation matrix" });
        }
        let n = model.dof();
        Ok(HybridControl {
            filter: WrenchFilter::new(gains.filter_hz),
            gains,
            frame,
            position_rows,
            lambda: 1e-4,
            k_null: 10.0,
            compensate_contact_forces: true,
            task,
            cm: ControlModel::new(model),
            jt: Matrix6xX::zeros(n),
            integral: Vector6::zeros(),
            m_work: DMatrix::zeros(n, n),
            u: DVector::zeros(n),
        })
    }
}

impl Controller for HybridControl {
    fn name(&self) -> &'static str {
        "hybrid"
    }

    fn params(&self) -> Vec<Param> {
        let g = &self.gains;
        let t = &self.task;
        vec![
            task_param(t),
            Param { name: "selection (1 position, 0 force)", values: t.selected().iter().map(|&r| self.position_rows[r] as u8 as f64).collect(), unit: "-" },
            Param::new("task_frame (column-major)", self.frame.as_slice(), "-"),
            Param { name: "kp", values: task_values(t, &g.kp), unit: "1/s²" },
            Param { name: "kv", values: task_values(t, &g.kv), unit: "1/s" },
            Param { name: "kf", values: task_values(t, &g.kf), unit: "-" },
            Param { name: "ki", values: task_values(t, &g.ki), unit: "1/s" },
            Param { name: "df", values: task_values(t, &g.df), unit: "1/s" },
            Param::new("integral_limit", &[g.integral_limit], "N·s"),
            Param::new("contact_threshold", &[g.contact_threshold], "N"),
            Param::new("filter_hz", &[g.filter_hz.unwrap_or(0.0)], "Hz (0 = off)"),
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
        let raw = wrench_of(s, "hybrid")?;
        let f0 = self.filter.apply(dt, &raw);
        let rt = self.frame.transpose();
        let jdqd = self.cm.jacobian_dot(&s.q, &s.qd)?;
        let e0 = pose_error(&r.hand.pose(), &self.cm.kinematics().hand);
        let xd0 = self.cm.hand_velocity(&s.qd);
        rotate_rows(&rt, &self.cm.kinematics().jacobian, &mut self.jt);
        // Task-frame quantities.
        let (e, xd, jdqd) = (rot6(&rt, &e0), rot6(&rt, &xd0), rot6(&rt, &jdqd));
        let (vd, ad) = (rot6(&rt, &r.hand.velocity), rot6(&rt, &r.hand.acceleration));
        let (fd, f) = (rot6(&rt, &r.force), rot6(&rt, &f0));
        let g = &self.gains;
        let mut b = Vector6::zeros();
        for k in 0..6 {
            b[k] = if self.position_rows[k] {
                ad[k] + g.kv[k] * (vd[k] - xd[k]) + g.kp[k] * e[k]
            } else {
                -g.df[k] * xd[k]
            } - jdqd[k];
        }
        let pos = self.position_rows;
        let force_rows = self.task.selected().iter().copied().filter(|&k| !pos[k]);
        let mut cmd = pi_force(force_rows, dt, &fd, &f, &g.kf, &g.ki, g.integral_limit, g.contact_threshold, &mut self.integral);
        if self.compensate_contact_forces {
            for &k in self.task.selected() {
                if pos[k] {
                    cmd[k] += f[k];
                }
            }
            // Rows outside the task (e.g. the moment of the friction force
            // about the hand origin for a planar arm) are cancelled too.
            for k in (0..6).filter(|k| !self.task.contains(*k)) {
                cmd[k] = f[k];
            }
        }
        // Decoupling (operational-space form): the net force along the force
        // rows, command minus sensed contact, accelerates the hand by
        // Λ⁻¹ (F_cmd − F) = J M̂⁻¹ Jᵀ (F_cmd − F), which the task-space
        // inertia couples into the position rows; taken off their
        // acceleration they track exactly b — in free flight (F = 0) the
        // force command would otherwise drag them off their line. The
        // position rows' contact forces are left out: the compensation above
        // already cancels them.
        self.cm.mass_and_bias(&s.q, &s.qd)?;
        let mut net = Vector6::zeros();
        for &k in self.task.selected() {
            if !pos[k] {
                net[k] = cmd[k] - f[k];
            }
        }
        for (i, u) in self.u.iter_mut().enumerate() {
            *u = self.jt.column(i).dot(&net);
        }
        self.m_work.copy_from(&self.cm.m);
        cholesky_solve_in_place(&mut self.m_work, &mut self.u).ok_or(ModelError::Singular("M̂(q)"))?;
        let drag = &self.jt * &self.u;
        for &k in self.task.selected() {
            if pos[k] {
                b[k] -= drag[k];
            }
        }
        self.cm.resolve_with(&self.jt, &self.task, &b, self.lambda, self.k_null, &s.qd)?;
        apply_inverse_dynamics(&self.cm, false, &s.qd, out);
        for (i, t) in out.iter_mut().enumerate() {
            *t += self.jt.column(i).dot(&cmd);
        }
        Ok(())
    }
}
