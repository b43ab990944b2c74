//! `grasp_force` of the two-finger gripper (§7.2 + §9 (d)): close the
//! fingertips on a quintic with fingertip PD, τ = Jᵀ(Kp (p_d − p) +
//! Kd (ṗ_d − ṗ)) + g(q); then, in contact, force control,
//! τₖ = Jₖ(cₖ)ᵀ f_cmd,ₖ + g(qₖ) + M(qₖ) Jₖ⁻¹ a_cmd + h(qₖ, q̇ₖ) − Jₖᵀ B (ṗₖ − v_obj(pₖ)),
//! with f_cmd = f_p + λ_cmd e from `TwoFingerHand::internal_force_interval`
//! for the measured grasp and the external wrench w = s m g + f_known − M a_cmd
//! (a_cmd = a_ref + Kp (x_ref − x) + Kd (ẋ_ref − ẋ); s ramps 0 → 1 over the
//! squeeze, 1 after); λ_cmd is the solver's internal force plus an integral
//! correction on the measured internal force, clamped to the cone interval.
//! An infeasible wrench gets `grasp_forces_best_effort`.

use mechanics::arms::PlanarRr;
use mechanics::hand::TwoFingerHand;
use mechanics::trajectory::quintic_blend;
use nalgebra::{Matrix2, Vector2, Vector3, Vector4};
use sim::SimError;

use crate::loops::gripper::{model_err, GraspCommand, GraspSetup, GraspTarget, GripperGains, GripperLaw, GripperPhase};
use crate::loops::LawEntry;

/// Registry line ([`crate::loops::gripper::LAWS`]).
pub const ENTRY: LawEntry<dyn GripperLaw, GraspSetup> = LawEntry {
    name: "grasp_force",
    section: "§7.2 + §9 (d)",
    summary: "fingertip PD to touch, then contact forces f = f_p + λ e for the object's commanded wrench, τ = Jᵀ f + g + M q̈_ff + h",
    build: |s| {
        Box::new(GraspForce {
            gains: s.gains,
            o0: s.object_start,
            open_tips: s.open_tips,
            touch_tips: s.touch_tips,
            dyn_k: s.finger_dynamics,
            ctl: s.model.clone(),
            lift_from: s.object_start,
            phi_ref: 0.0,
            lambda_i: 0.0,
            squeezing: false,
        })
    },
};

/// The law and its state.
struct GraspForce {
    gains: GripperGains,
    o0: Vector2<f64>,
    open_tips: [Vector2<f64>; 2],
    touch_tips: [Vector2<f64>; 2],
    dyn_k: [PlanarRr; 2],
    /// The law's grasp model (its minimum normal force ramps with the squeeze).
    ctl: TwoFingerHand,
    /// Where the object was held at the squeeze start, and its angle then.
    lift_from: Vector2<f64>,
    phi_ref: f64,
    /// Integral of the internal-force error \[N\].
    lambda_i: f64,
    squeezing: bool,
}

impl GripperLaw for GraspForce {
    fn torques(&mut self, r: &GraspTarget<'_>, tau_out: &mut [f64]) -> Result<GraspCommand, SimError> {
        let (model, plan, gains, dt, t, phase) = (r.model, r.plan, self.gains, r.dt, r.t, r.phase);
        let (m, inertia) = (model.object.mass, model.object.inertia);
        let nan2 = Vector2::new(f64::NAN, f64::NAN);
        let (pose, vel, q, qd) = (r.object, r.object_velocity, r.q, r.qd);
        let o = pose.position();
        // Fingertips by FK of the sensed joints.
        let tips = [model.fingers[0].fk(&q[0]), model.fingers[1].fk(&q[1])];
        let grasp = model.grasp_from_tips(o, &tips, q);
        if phase == GripperPhase::Squeeze && !self.squeezing {
            // The object is held where the fingers found it; the lift starts from there.
            self.squeezing = true;
            self.lift_from = o;
            self.phi_ref = pose.phi;
        }
        let (o_ref, v_ref, a_ref) = match phase {
            GripperPhase::Close => (self.o0, Vector2::zeros(), Vector2::zeros()),
            _ => plan.object_reference(t, &self.lift_from),
        };
        let f_known = r.known_load;
        let mut tau = Vector4::zeros();
        let mut predicted = [nan2; 2];
        let mut commanded = [Vector2::zeros(); 2];
        let mut internal_desired = f64::NAN;
        let (mut feasible, mut infeasible) = (true, None);
        let e_int = model.internal_force(&grasp);
        let internal_measured = Vector4::new(r.measured[0].x, r.measured[0].y, r.measured[1].x, r.measured[1].y).dot(&e_int);
        match phase {
            GripperPhase::Close => {
                let s = quintic_blend(t / plan.close_time);
                for f in 0..2 {
                    let pd = self.open_tips[f] + (self.touch_tips[f] - self.open_tips[f]) * s.0;
                    let vd = (self.touch_tips[f] - self.open_tips[f]) * (s.1 / plan.close_time);
                    let j = model.fingers[f].jacobian(&q[f]);
                    let v = j * Vector2::new(qd[f][0], qd[f][1]);
                    let force = gains.tip_kp * (pd - tips[f]) + gains.tip_kd * (vd - v);
                    let tf = j.transpose() * force + self.dyn_k[f].gravity_torque(&q[f]);
                    tau[2 * f] = tf.x;
                    tau[2 * f + 1] = tf.y;
                }
            }
            _ => {
                // External wrench on the object the fingers must balance (G f + w = 0).
                // Squeeze: f_min and the carried share s of the weight ramp up (the
                // pedestal carries the rest); lift and hold: s = 1. The object pose
                // loop runs in both (the force-controlled fingers alone leave the
                // object's pose neutral).
                let s = if phase == GripperPhase::Squeeze { quintic_blend((t - plan.close_time) / plan.squeeze_time).0 } else { 1.0 };
                self.ctl.min_normal_force = plan.touch_force + s * (plan.squeeze_force - plan.touch_force);
                let a_cmd = a_ref + gains.object_kp * (o_ref - o) + gains.object_kd * (v_ref - vel.xy());
                let alpha_cmd = gains.rotation_kp * (self.phi_ref - pose.phi) - gains.rotation_kd * vel.z;
                let g = model.gravity_wrench() * s;
                let w_ext = Vector3::new(g.x + f_known.x - m * a_cmd.x, g.y + f_known.y - m * a_cmd.y, -inertia * alpha_cmd);
                let (fp, e, lo, hi) = self.ctl.internal_force_interval(&grasp, &w_ext).map_err(model_err("grasp forces"))?;
                let f_cmd = if lo <= hi + 1e-9 * (1.0 + lo.abs().min(hi.abs())) {
                    let lambda_star = 0.0f64.max(lo).min(hi.max(lo));
                    let f_pred = fp + lambda_star * e;
                    predicted = [Vector2::new(f_pred[0], f_pred[1]), Vector2::new(f_pred[2], f_pred[3])];
                    internal_desired = lambda_star;
                    self.lambda_i = (self.lambda_i + gains.internal_ki * (lambda_star - internal_measured) * dt).clamp(-plan.squeeze_force, plan.squeeze_force);
                    let lambda_cmd = (lambda_star + self.lambda_i).max(lo).min(hi.max(lo));
                    fp + lambda_cmd * e
                } else {
                    feasible = false;
                    if r.explain {
                        // One allocation, when asked: the solver's verdict.
                        infeasible = self.ctl.grasp_forces_exact(&grasp, &w_ext).err();
                    }
                    self.ctl.grasp_forces_best_effort(&grasp, &w_ext).map_err(model_err("best-effort grasp forces"))?.forces
                };
                commanded = [Vector2::new(f_cmd[0], f_cmd[1]), Vector2::new(f_cmd[2], f_cmd[3])];
                let tc = model.contact_torques(&grasp, &f_cmd);
                for f in 0..2 {
                    let j = model.fingers[f].jacobian(&q[f]);
                    let qdv = Vector2::new(qd[f][0], qd[f][1]);
                    let v_tip = j * qdv;
                    let rel = tips[f] - o;
                    let v_obj = vel.xy() + vel.z * Vector2::new(-rel.y, rel.x);
                    let damping = j.transpose() * (-gains.contact_damping * (v_tip - v_obj));
                    // Fingertip acceleration if it moved with the object's commanded motion.
                    let a_tip = a_cmd + alpha_cmd * Vector2::new(-rel.y, rel.x) - vel.z * vel.z * rel;
                    let qdd_ff = solve2(&j, &a_tip).unwrap_or_else(Vector2::zeros);
                    let tf = Vector2::new(tc[2 * f], tc[2 * f + 1])
                        + self.dyn_k[f].gravity_torque(&q[f])
                        + self.dyn_k[f].mass_matrix(&q[f]) * qdd_ff
                        + self.dyn_k[f].coriolis_centrifugal(&q[f], &qd[f])
                        + damping;
                    tau[2 * f] = tf.x;
                    tau[2 * f + 1] = tf.y;
                }
            }
        }
        tau_out.copy_from_slice(tau.as_slice());
        Ok(GraspCommand {
            o_ref,
            phi_ref: self.phi_ref,
            lift_from: self.lift_from,
            predicted,
            commanded,
            internal_desired,
            internal_measured,
            feasible,
            infeasible,
        })
    }
}

/// Solves the 2 × 2 system J x = b; None when J is singular.
fn solve2(j: &Matrix2<f64>, b: &Vector2<f64>) -> Option<Vector2<f64>> {
    let det = j[(0, 0)] * j[(1, 1)] - j[(0, 1)] * j[(1, 0)];
    if det.abs() < 1e-12 {
        return None;
    }
    Some(Vector2::new((j[(1, 1)] * b.x - j[(0, 1)] * b.y) / det, (-j[(1, 0)] * b.x + j[(0, 0)] * b.y) / det))
}
