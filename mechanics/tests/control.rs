//! §9 controllers in closed loop on the ANALYTIC model (no physics engine):
//! the plant is a chain model integrated by RK4 at 1 ms with the controller's
//! torque held over each step; contact is a stiff spring wall k = 1e4 N/m
//! whose force is fed back as the force-sensor reading.
#![allow(clippy::needless_range_loop)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use mechanics::chain::builtins::{planar_rr, puma560, PUMA560_QN};
use mechanics::chain::{Data, Model};
use mechanics::control::metrics;
use mechanics::control::*;
use mechanics::dynamics::data::DynamicsData;
use mechanics::dynamics::Dynamics;
use mechanics::integrate::{rk4_step, IntegratorWork};
use mechanics::kinematics::{fk_hand, jacobian};
use mechanics::trajectory::{HandPath, JointReference, QuinticPath, Timing};
use mechanics::transforms::Transform;
use nalgebra::{DMatrix, DVector, Matrix2, Matrix3, Vector2, Vector3, Vector6};

// ---------------------------------------------------------------------------
// Allocation counter (per thread), to prove that `update` allocates nothing.
// ---------------------------------------------------------------------------

struct Counting;
thread_local! { static ALLOCS: Cell<usize> = const { Cell::new(0) }; }
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
}
#[global_allocator]
static GLOBAL: Counting = Counting;
fn allocs() -> usize {
    ALLOCS.with(|c| c.get())
}

// ---------------------------------------------------------------------------
// The analytic plant: chain dynamics + an environment force on the hand.
// ---------------------------------------------------------------------------

#[derive(Clone, Copy)]
enum Env {
    Free,
    /// Spring wall: surface point, outward unit normal (into free space), stiffness [N/m].
    Wall { point: Vector3<f64>, normal: Vector3<f64>, k: f64 },
    /// Constant force the environment applies to the hand \[N\].
    Push(Vector3<f64>),
}

struct Plant {
    model: Model,
    env: Env,
}

struct PlantData {
    d: DynamicsData,
    k: Data,
}

impl Plant {
    /// Force the environment applies to the hand at (q, q̇) \[N\], Σ0.
    fn env_force(&self, k: &mut Data, q: &[f64]) -> Vector3<f64> {
        match self.env {
            Env::Free => Vector3::zeros(),
            Env::Push(f) => f,
            Env::Wall { point, normal, k: stiff } => {
                let p = fk_hand(&self.model, q).unwrap().pos;
                let _ = k;
                let depth = (point - p).dot(&normal);
                if depth > 0.0 {
                    normal * (stiff * depth)
                } else {
                    Vector3::zeros()
                }
            }
        }
    }

    /// The force-sensor reading: wrench the hand exerts on the environment, Σ0.
    fn sensor(&self, data: &mut PlantData, q: &[f64]) -> Vector6<f64> {
        let f = -self.env_force(&mut data.k, q);
        Vector6::new(f.x, f.y, f.z, 0.0, 0.0, 0.0)
    }
}

impl Dynamics for Plant {
    type Data = PlantData;
    fn dof(&self) -> usize {
        self.model.dof()
    }
    fn make_data(&self) -> PlantData {
        PlantData { d: DynamicsData::new(&self.model), k: Data::new(&self.model) }
    }
    fn mass_matrix_into(&self, data: &mut PlantData, q: &[f64], m: &mut DMatrix<f64>) {
        self.model.mass_matrix_into(&mut data.d, q, m);
    }
    /// h + g − Jᵀ F_env: M q̈ + h + g = τ + Jᵀ F_env.
    fn bias_into(&self, data: &mut PlantData, q: &[f64], qd: &[f64], out: &mut DVector<f64>) {
        self.model.bias_into(&mut data.d, q, qd, out);
        let f = self.env_force(&mut data.k, q);
        if f != Vector3::zeros() {
            let j = jacobian(&self.model, &mut data.k, q).unwrap();
            for i in 0..q.len() {
                out[i] -= j.fixed_view::<3, 1>(0, i).dot(&f);
            }
        }
    }
}

/// One closed-loop run: returns nothing; `each` sees (t, q, q̇, sensor, reference, τ) at every tick start.
#[allow(clippy::too_many_arguments)]
fn run(
    plant: &Plant,
    ctrl: &mut dyn Controller,
    q0: &[f64],
    duration: f64,
    mut reference: impl FnMut(f64, &SensedState, &mut Reference),
    mut each: impl FnMut(f64, &[f64], &[f64], &Vector6<f64>, &Reference, &[f64]),
) -> (Vec<f64>, Vec<f64>) {
    let n = q0.len();
    let dt = 1e-3;
    let mut data = plant.make_data();
    let mut work = IntegratorWork::new(n);
    let (mut q, mut qd) = (q0.to_vec(), vec![0.0; n]);
    let mut sensed = SensedState::new(n);
    let mut r = Reference::zeros(n);
    let mut tau = vec![0.0; n];
    let ticks = (duration / dt).round() as usize;
    ctrl.reset();
    for k in 0..ticks {
        let t = k as f64 * dt;
        sensed.t = t;
        sensed.q.copy_from_slice(&q);
        sensed.qd.copy_from_slice(&qd);
        let w = plant.sensor(&mut data, &q);
        sensed.wrench = Some(w);
        reference(t, &sensed, &mut r);
        ctrl.update(dt, &sensed, &r, &mut tau).unwrap();
        each(t, &q, &qd, &w, &r, &tau);
        rk4_step(plant, &mut data, &mut work, dt, &mut q, &mut qd, &tau).unwrap();
        assert!(q.iter().all(|v| v.is_finite()), "{}: diverged at t = {t}", ctrl.name());
    }
    (q, qd)
}

fn scaled_masses(model: &Model, factor: f64) -> Model {
    let mut b = Model::builder(model.name()).base(*model.base()).tool(*model.tool()).gravity(*model.gravity());
    for j in model.joints() {
        let mut j = j.clone();
        j.inertial.mass *= factor;
        j.inertial.inertia *= factor;
        b = b.joint(j);
    }
    b.build().unwrap()
}

/// planar_rr joint angles (elbow branch 0) for a hand position.
fn rr_ik(x: f64, y: f64) -> Vec<f64> {
    let arm = mechanics::arms::PlanarRr::default();
    let sols = mechanics::ik::closed_form::planar_rr(arm.l1, arm.l2, &Vector2::new(x, y)).unwrap();
    sols[0].to_vec()
}

fn hand_pos(model: &Model, q: &[f64]) -> Vector3<f64> {
    fk_hand(model, q).unwrap().pos
}

// ---------------------------------------------------------------------------
// (c) computed torque.
// ---------------------------------------------------------------------------

#[test]
fn computed_torque_exact_model_tracks_quintic_within_1e4_puma560() {
    let model = puma560();
    let q0 = PUMA560_QN.to_vec();
    let q1: Vec<f64> = q0.iter().zip([0.5, -0.4, 0.3, 0.6, -0.5, 0.8]).map(|(a, d)| a + d).collect();
    let path = QuinticPath::new(vec![q0.clone(), q1], 1.5).unwrap();
    let plant = Plant { model: model.clone(), env: Env::Free };
    let mut ctrl = JointComputedTorque::critically_damped(model.clone(), 20.0).unwrap();
    // The legacy generic ComputedTorque must give the same torque.
    let mut legacy = ComputedTorque::critically_damped(6, 20.0).unwrap();
    let mut ld = model.make_data();
    let mut lt = vec![0.0; 6];
    let mut worst = 0.0f64;
    let mut legacy_diff = 0.0f64;
    run(
        &plant,
        &mut ctrl,
        &q0,
        2.0,
        |t, _, r| path.sample_into(t, &mut r.joint),
        |_, q, qd, _, r, tau| {
            for i in 0..6 {
                worst = worst.max((q[i] - r.joint.q[i]).abs());
            }
            legacy.torque(&model, &mut ld, q, qd, &r.joint, &mut lt);
            for i in 0..6 {
                legacy_diff = legacy_diff.max((lt[i] - tau[i]).abs());
            }
        },
    );
    println!("computed torque, exact model: max |q − q_d| = {worst:.3e} rad");
    assert!(worst < 1e-4, "tracking error {worst}");
    assert!(legacy_diff < 1e-9, "legacy ComputedTorque differs by {legacy_diff}");

    // 20 % mass (and inertia) error in the plant: stable, error reported.
    let plant = Plant { model: scaled_masses(&model, 1.2), env: Env::Free };
    let mut worst_err = 0.0f64;
    let (q, qd) = run(
        &plant,
        &mut ctrl,
        &q0,
        2.5,
        |t, _, r| path.sample_into(t, &mut r.joint),
        |_, q, _, _, r, _| {
            for i in 0..6 {
                worst_err = worst_err.max((q[i] - r.joint.q[i]).abs());
            }
        },
    );
    let mut rf = JointReference::zeros(6);
    path.sample_into(2.5, &mut rf);
    let final_err = q.iter().zip(&rf.q).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    println!("computed torque, plant masses +20 %: max |q − q_d| = {worst_err:.3e} rad, final {final_err:.3e} rad, |q̇| {:.3e}", qd.iter().fold(0.0f64, |m, v| m.max(v.abs())));
    assert!(worst_err > worst, "model error must show in the tracking error");
    assert!(worst_err < 0.05, "unstable or far off: {worst_err}");
    assert!(final_err < 0.02 && qd.iter().all(|v| v.abs() < 0.05), "does not settle: {final_err}");
}

#[test]
fn resolved_acceleration_tracks_hand_line_puma560() {
    let model = puma560();
    let q0 = PUMA560_QN.to_vec();
    let start = fk_hand(&model, &q0).unwrap();
    let target = Transform::new(start.rot * mechanics::transforms::rot_z(0.3), start.pos + Vector3::new(0.1, -0.1, 0.05));
    let path = HandPath::starting_at(&start).line_to(&target, Timing::Quintic(1.5)).unwrap().hold(0.5).unwrap();
    let plant = Plant { model: model.clone(), env: Env::Free };
    let mut ctrl = ResolvedAcceleration::critically_damped(model.clone(), TaskSpace::pose(), 20.0).unwrap();
    let mut worst = 0.0f64;
    run(&plant, &mut ctrl, &q0, 2.0, |t, _, r| path.sample_into(t, &mut r.hand), |_, q, _, _, r, _| {
        worst = worst.max((hand_pos(&model, q) - r.hand.position).norm());
    });
    println!("resolved acceleration, exact model: max hand error {worst:.3e} m");
    assert!(worst < 1e-4, "hand tracking error {worst}");
}

/// The §9 (c) task-space controller (the resolved-acceleration law with its
/// defaults: damped least squares λ = 1e-4, null-space damping 10 /s) is the
/// textbook law written out with dense matrices on sample states:
/// q̈* = J_sᵀ(J_sJ_sᵀ + λ²I)⁻¹ b_s + (I − J⁺J)(−k q̇) (m < n),
/// b = ẍ_d + K_v(ẋ_d − Jq̇) + K_p e − J̇q̇, τ = M q̈* + h + g — for a redundant
/// planar_rrr on (x, y) and the Puma 560 on the full pose.
#[test]
fn resolved_acceleration_is_the_damped_least_squares_law() {
    use mechanics::chain::builtins::planar_rrr;
    use mechanics::kinematics::jacobian_dot;
    use mechanics::transforms::{pose_error, rot_z};
    let (omega, lambda, k_null) = (20.0, 1e-4, 10.0);
    for (model, task, q, qd) in [
        (planar_rrr(), TaskSpace::planar(), vec![0.3, 0.5, 2.0], vec![0.2, -0.4, 0.7]),
        (puma560(), TaskSpace::pose(), vec![0.1, 0.7, -0.9, 0.2, 0.5, -0.3], vec![0.3, -0.1, 0.2, 0.5, -0.4, 0.1]),
    ] {
        let n = model.dof();
        let start = fk_hand(&model, &q).unwrap();
        let mut s = SensedState::new(n);
        s.q.copy_from_slice(&q);
        s.qd.copy_from_slice(&qd);
        let mut r = Reference::zeros(n);
        r.hand.position = start.pos + Vector3::new(0.01, -0.02, 0.005);
        r.hand.rotation = start.rot * rot_z(0.05);
        r.hand.velocity = Vector6::new(0.1, 0.05, -0.02, 0.1, -0.2, 0.3);
        r.hand.acceleration = Vector6::new(-0.3, 0.2, 0.1, 0.5, 0.1, -0.2);
        let mut ctrl = ResolvedAcceleration::critically_damped(model.clone(), task, omega).unwrap();
        let mut tau = vec![0.0; n];
        ctrl.update(1e-3, &s, &r, &mut tau).unwrap();

        let mut data = Data::new(&model);
        let jdqd = jacobian_dot(&model, &mut data, &q, &qd).unwrap();
        let e = pose_error(&r.hand.pose(), &data.hand);
        let rows = task.selected();
        let m = rows.len();
        let js = DMatrix::from_fn(m, n, |a, k| data.jacobian[(rows[a], k)]);
        let qdv = DVector::from_column_slice(&qd);
        let xd = &data.jacobian * &qdv;
        let b = DVector::from_fn(m, |a, _| {
            let k = rows[a];
            r.hand.acceleration[k] + 2.0 * omega * (r.hand.velocity[k] - xd[k]) + omega * omega * e[k] - jdqd[k]
        });
        let a = &js * js.transpose() + DMatrix::identity(m, m) * (lambda * lambda);
        let jp = js.transpose() * a.try_inverse().unwrap();
        let mut qdd = &jp * &b;
        if m < n {
            qdd += (DMatrix::identity(n, n) - &jp * &js) * (&qdv * -k_null);
        }
        let bias = model.rne(&q, &qd, &vec![0.0; n]).unwrap();
        let tau_hand = model.inertia(&q).unwrap() * &qdd + bias;
        let rel = |x: &[f64], y: &[f64]| {
            let d = x.iter().zip(y).fold(0.0f64, |a, (u, v)| a.max((u - v).abs()));
            d / y.iter().fold(0.0f64, |a, v| a.max(v.abs()))
        };
        let (dq, dt) = (rel(ctrl.qdd(), qdd.as_slice()), rel(&tau, tau_hand.as_slice()));
        println!("{}: resolved acceleration vs dense DLS law: rel |Δq̈| {dq:.1e}, |Δτ| {dt:.1e}", model.name());
        assert!(dq < 1e-12 && dt < 1e-12, "{}: {dq:e} {dt:e}", model.name());
    }
}

#[test]
fn computed_torque_friction_compensation_cancels_plant_friction() {
    // Plant with joint friction; the controller's model knows it.
    let mut b = Model::builder("rr_friction").gravity(*planar_rr().gravity());
    for j in planar_rr().joints() {
        b = b.joint(j.clone().with_friction(mechanics::chain::Friction { viscous: 0.5, coulomb: 0.3 }));
    }
    let model = b.build().unwrap();
    let plant_model = mechanics::friction::with_joint_friction(&model, 0.01).unwrap();
    let q0 = vec![0.2, 0.8];
    let path = QuinticPath::new(vec![q0.clone(), vec![1.0, 0.2]], 1.0).unwrap();
    let errs: Vec<f64> = [FrictionCompensation::Off, FrictionCompensation::Sensed]
        .iter()
        .map(|&fc| {
            let mut ctrl = JointComputedTorque::critically_damped(model.clone(), 15.0).unwrap().with_friction(fc);
            let mut data = plant_model.make_data();
            let mut work = IntegratorWork::new(2);
            let (mut q, mut qd) = (q0.clone(), vec![0.0; 2]);
            let mut s = SensedState::new(2);
            let mut r = Reference::zeros(2);
            let mut tau = vec![0.0; 2];
            let mut worst = 0.0f64;
            for k in 0..1200 {
                let t = k as f64 * 1e-3;
                s.q.copy_from_slice(&q);
                s.qd.copy_from_slice(&qd);
                path.sample_into(t, &mut r.joint);
                ctrl.update(1e-3, &s, &r, &mut tau).unwrap();
                worst = worst.max((q[0] - r.joint.q[0]).abs().max((q[1] - r.joint.q[1]).abs()));
                rk4_step(&plant_model, &mut data, &mut work, 1e-3, &mut q, &mut qd, &tau).unwrap();
            }
            worst
        })
        .collect();
    println!("friction: max error without compensation {:.3e}, with {:.3e} rad", errs[0], errs[1]);
    assert!(errs[1] < 0.1 * errs[0], "{errs:?}");
}

// ---------------------------------------------------------------------------
// (b) restoring force and (g) stiffness.
// ---------------------------------------------------------------------------

#[test]
fn restoring_force_without_gravity_compensation_settles_at_static_balance_planar_rr() {
    let model = planar_rr();
    let q0 = rr_ik(0.35, 0.2);
    let xd = Vector3::new(0.4, 0.25, 0.0);
    let kp = 400.0;
    let mut ctrl = RestoringForce::new(model.clone(), TaskSpace::planar(), Vector6::repeat(kp), vec![3.0, 1.5])
        .unwrap()
        .with_gravity_compensation(false);
    let plant = Plant { model: model.clone(), env: Env::Free };
    let (q, qd) = run(&plant, &mut ctrl, &q0, 6.0, |_, _, r| r.hand = HandReference::hold(&Transform::new(Matrix3::identity(), xd)), |_, _, _, _, _, _| {});
    assert!(qd.iter().all(|v| v.abs() < 1e-6), "not at rest: {qd:?}");
    let x = hand_pos(&model, &q);
    let lhs = Vector2::new(kp * (xd.x - x.x), kp * (xd.y - x.y));
    let j = model.jacob0(&q).unwrap();
    let j2 = Matrix2::new(j[(0, 0)], j[(0, 1)], j[(1, 0)], j[(1, 1)]);
    let g = model.gravload(&q).unwrap();
    let rhs = j2.transpose().try_inverse().unwrap() * Vector2::new(g[0], g[1]);
    let rel = (lhs - rhs).norm() / rhs.norm();
    println!("restoring force: Kp(xd − x) = {lhs:?}, J⁻ᵀ g = {rhs:?}, rel. diff {rel:.2e}, sag {:.4} m", (xd - x).norm());
    assert!(rel < 0.02, "static balance off by {rel}");
    assert!((xd - x).norm() > 0.01, "test needs a visible sag");
}

/// Hand displacement under a constant push, from rest at the reference.
fn push_displacement(model: &Model, ctrl: &mut dyn Controller, q0: &[f64], push: Vector3<f64>, duration: f64) -> Vector3<f64> {
    let x0 = fk_hand(model, q0).unwrap();
    let plant = Plant { model: model.clone(), env: Env::Push(push) };
    let (q, _) = run(&plant, ctrl, q0, duration, |_, _, r| r.hand = HandReference::hold(&x0), |_, _, _, _, _, _| {});
    hand_pos(model, &q) - x0.pos
}

#[test]
fn stiffness_control_measured_hand_stiffness_matches_k_puma560() {
    let model = puma560();
    let q0 = PUMA560_QN.to_vec();
    // Wrist gains respect the 1 kHz ZOH limit of the tiny Puma wrist
    // inertias (I6 ≈ 4e-5 kg·m²: D·dt/I < 2 and √(K/I)·dt ≪ 1).
    let k = Vector6::new(2000.0, 3000.0, 1500.0, 2.0, 2.0, 2.0);
    let d = vec![20.0, 20.0, 8.0, 0.02, 0.01, 0.002];
    let mut ctrl = StiffnessControl::diagonal(model.clone(), TaskSpace::pose(), k, d).unwrap();
    for axis in 0..3 {
        let mut push = Vector3::zeros();
        push[axis] = 5.0; // N, environment on the hand
        let dx = push_displacement(&model, &mut ctrl, &q0, push, 4.0);
        let k_meas = push[axis] / dx[axis];
        let rel = (k_meas - k[axis]).abs() / k[axis];
        println!("stiffness: axis {axis} K = {} N/m, measured {k_meas:.1} N/m ({:.2} %)", k[axis], 100.0 * rel);
        assert!(rel < 0.05, "axis {axis}: measured {k_meas}, K {}", k[axis]);
        for other in 0..3 {
            if other != axis {
                assert!(dx[other].abs() < 0.05 * dx[axis].abs(), "cross-coupling {dx:?}");
            }
        }
    }
}

#[test]
fn stiffness_control_full_matrix_planar_rr() {
    let model = planar_rr();
    let q0 = rr_ik(0.4, 0.1);
    let mut km = nalgebra::Matrix6::zeros();
    km[(0, 0)] = 800.0;
    km[(1, 1)] = 400.0;
    km[(0, 1)] = 200.0;
    km[(1, 0)] = 200.0;
    let mut ctrl = StiffnessControl::new(model.clone(), TaskSpace::planar(), km, vec![3.0, 1.5]).unwrap();
    let push = Vector3::new(2.0, -1.0, 0.0);
    let dx = push_displacement(&model, &mut ctrl, &q0, push, 5.0);
    // K (x_d − x) = −F_ext ⇒ x − x_d = K⁻¹ F_ext.
    let k2 = Matrix2::new(800.0, 200.0, 200.0, 400.0);
    let expect = k2.try_inverse().unwrap() * Vector2::new(push.x, push.y);
    let rel = (Vector2::new(dx.x, dx.y) - expect).norm() / expect.norm();
    assert!(rel < 0.05, "dx {dx:?}, expected {expect:?}");
}

// ---------------------------------------------------------------------------
// (d) force, (e) hybrid, (f) impedance on a spring wall.
// ---------------------------------------------------------------------------

const K_WALL: f64 = 1e4;

#[test]
fn force_control_reaches_10n_on_spring_wall_planar_rr() {
    let model = planar_rr();
    let q0 = rr_ik(0.45, 0.1);
    let p0 = hand_pos(&model, &q0);
    // Wall x = p0.x, outward normal −x: the hand presses along +x.
    let plant = Plant { model: model.clone(), env: Env::Wall { point: p0, normal: -Vector3::x(), k: K_WALL } };
    let mut gains = ForceGains::uniform(2, 1.0, 20.0, 150.0);
    gains.kv = vec![0.5, 0.2];
    let mut ctrl = ForceControl::new(model.clone(), TaskSpace::planar(), gains).unwrap();
    let (mut t_log, mut f_log) = (vec![], vec![]);
    run(&plant, &mut ctrl, &q0, 2.0, |_, _, r| r.force = Vector6::new(10.0, 0.0, 0.0, 0.0, 0.0, 0.0), |t, _, _, w, _, _| {
        t_log.push(t);
        f_log.push(w[0]);
    });
    let tail = &f_log[f_log.len() - 200..];
    let worst = tail.iter().fold(0.0f64, |m, f| m.max((f - 10.0).abs()));
    let (over, _) = metrics::peak_overshoot(&f_log, 10.0);
    let ts = metrics::settling_time(&t_log, &f_log, 10.0, 0.02);
    println!("force control: steady |F − 10| ≤ {worst:.3e} N, overshoot {over:.3} N, 2 % settling {ts:?} s");
    assert!(worst < 0.2, "steady force error {worst} N");
}

#[test]
fn hybrid_control_keeps_5n_while_tracking_line_along_table_planar_rr() {
    let model = planar_rr();
    let (x0, y_table) = (0.35, -0.3);
    let q0 = rr_ik(x0, y_table);
    let p0 = hand_pos(&model, &q0);
    // Table top y = y_table, outward normal +y: the hand presses down, F_d = (0, −5).
    let plant = Plant { model: model.clone(), env: Env::Wall { point: p0, normal: Vector3::y(), k: K_WALL } };
    let start = Transform::new(Matrix3::identity(), p0);
    let end = Transform::new(Matrix3::identity(), p0 + Vector3::new(0.1, 0.0, 0.0));
    let path = HandPath::starting_at(&start).hold(0.5).unwrap().line_to(&end, Timing::Quintic(2.0)).unwrap().hold(0.5).unwrap();
    let gains = HybridGains::new(30.0, 1.0, 30.0, 100.0);
    let mut ctrl = HybridControl::new(model.clone(), TaskSpace::planar(), Matrix3::identity(), [true, false, false, false, false, false], gains).unwrap();
    let (mut f_worst, mut x_worst) = (0.0f64, 0.0f64);
    run(
        &plant,
        &mut ctrl,
        &q0,
        3.0,
        |t, _, r| {
            path.sample_into(t, &mut r.hand);
            r.force = Vector6::new(0.0, -5.0, 0.0, 0.0, 0.0, 0.0);
        },
        |t, q, _, w, r, _| {
            if t >= 0.4 {
                f_worst = f_worst.max((-w[1] - 5.0).abs());
                x_worst = x_worst.max((hand_pos(&model, q).x - r.hand.position.x).abs());
            }
        },
    );
    println!("hybrid: |F_n − 5| ≤ {f_worst:.3e} N, |x − x_d| ≤ {x_worst:.3e} m while sliding 0.1 m");
    assert!(f_worst < 0.25, "normal force error {f_worst} N");
    assert!(x_worst < 2e-3, "tangential error {x_worst} m");
}

#[test]
fn impedance_steady_force_is_kd_times_reference_penetration_planar_rr() {
    let model = planar_rr();
    let q0 = rr_ik(0.45, 0.1);
    let p0 = hand_pos(&model, &q0);
    let plant = Plant { model: model.clone(), env: Env::Wall { point: p0, normal: -Vector3::x(), k: K_WALL } };
    let (kd, delta_ref) = (500.0, 0.02);
    let xd = p0 + Vector3::new(delta_ref, 0.0, 0.0);
    let mut ctrl = ImpedanceControl::new(model.clone(), TaskSpace::planar(), ImpedanceGains::uniform(2.0, 200.0, kd)).unwrap();
    let (q, _) = run(&plant, &mut ctrl, &q0, 2.0, |_, _, r| r.hand = HandReference::hold(&Transform::new(Matrix3::identity(), xd)), |_, _, _, _, _, _| {});
    let x = hand_pos(&model, &q);
    let f = K_WALL * (x.x - p0.x); // force the hand exerts on the wall
    let series = kd * K_WALL / (kd + K_WALL) * delta_ref;
    let deformed = kd * (xd.x - x.x);
    println!("impedance: F = {f:.4} N, Kd·k/(Kd+k)·δ_ref = {series:.4} N, Kd·(x_d − x) = {deformed:.4} N, naive Kd·δ_ref = {:.1} N", kd * delta_ref);
    assert!((f - series).abs() < 0.03 * series, "series-spring prediction off");
    assert!((f - deformed).abs() < 0.03 * deformed, "Kd × penetration from the deformed surface off");
}

// ---------------------------------------------------------------------------
// (a) IK + joint PD.
// ---------------------------------------------------------------------------

#[test]
fn ik_joint_pd_reaches_hand_target_planar_rr() {
    let model = planar_rr();
    let q0 = rr_ik(0.4, 0.1);
    let target = Vector3::new(0.3, 0.3, 0.0);
    let source = JointSource::HandIk { task: TaskSpace::planar(), iterations: 3, lambda: 1e-3 };
    let mut ctrl = IkJointPd::new(model.clone(), source, vec![200.0, 100.0], vec![20.0, 8.0]).unwrap();
    let plant = Plant { model: model.clone(), env: Env::Free };
    let (q, _) = run(&plant, &mut ctrl, &q0, 3.0, |_, _, r| r.hand = HandReference::hold(&Transform::new(Matrix3::identity(), target)), |_, _, _, _, _, _| {});
    let err = (hand_pos(&model, &q) - target).norm();
    assert!(err < 1e-4, "hand error {err}");
    // Position-type output: the command is the IK solution itself.
    let mut pos = IkJointPd::new(model.clone(), source, vec![0.0; 2], vec![0.0; 2]).unwrap().with_output(CommandKind::Position);
    let mut s = SensedState::new(2);
    s.q.copy_from_slice(&q0);
    let mut r = Reference::zeros(2);
    r.hand = HandReference::hold(&Transform::new(Matrix3::identity(), target));
    let mut u = vec![0.0; 2];
    for _ in 0..5 {
        pos.update(1e-3, &s, &r, &mut u).unwrap();
    }
    assert_eq!(pos.command_kind(), CommandKind::Position);
    assert!((hand_pos(&model, &u) - target).norm() < 1e-9);
}

// ---------------------------------------------------------------------------
// Interface: names, parameters, sensor requirement, reset, no allocation.
// ---------------------------------------------------------------------------

fn all_puma_controllers() -> Vec<Box<dyn Controller>> {
    let m = puma560();
    let t = TaskSpace::pose();
    let n = 6;
    vec![
        Box::new(IkJointPd::new(m.clone(), JointSource::HandIk { task: t, iterations: 1, lambda: 1e-3 }, vec![100.0; n], vec![10.0; n]).unwrap()),
        Box::new(RestoringForce::new(m.clone(), t, Vector6::repeat(500.0), vec![5.0; n]).unwrap()),
        Box::new(JointComputedTorque::critically_damped(m.clone(), 20.0).unwrap()),
        Box::new(ResolvedAcceleration::critically_damped(m.clone(), t, 20.0).unwrap()),
        Box::new(ForceControl::new(m.clone(), t, ForceGains::uniform(n, 1.0, 10.0, 50.0)).unwrap()),
        Box::new(HybridControl::new(m.clone(), t, Matrix3::identity(), [true, true, false, true, true, true], HybridGains::new(20.0, 1.0, 10.0, 50.0)).unwrap()),
        Box::new(ImpedanceControl::new(m.clone(), t, ImpedanceGains::uniform(2.0, 100.0, 500.0)).unwrap()),
        Box::new(StiffnessControl::diagonal(m, t, Vector6::repeat(500.0), vec![5.0; n]).unwrap()),
    ]
}

#[test]
fn controllers_report_name_params_and_allocate_nothing_per_tick() {
    let model = puma560();
    let q = PUMA560_QN.to_vec();
    let mut s = SensedState::new(6);
    s.q.copy_from_slice(&q);
    s.qd.copy_from_slice(&[0.1, -0.2, 0.1, 0.3, -0.1, 0.2]);
    let mut r = Reference::zeros(6);
    r.joint.q.copy_from_slice(&q);
    r.hand = HandReference::hold(&fk_hand(&model, &q).unwrap());
    r.force = Vector6::new(0.0, 0.0, -5.0, 0.0, 0.0, 0.0);
    let mut names = vec![];
    for mut c in all_puma_controllers() {
        assert_eq!(c.dof(), 6);
        assert!(!c.params().is_empty());
        names.push(c.name());
        let mut u = vec![0.0; 6];
        s.wrench = None;
        if c.needs_force_sensor() {
            assert!(matches!(c.update(1e-3, &s, &r, &mut u), Err(ControlError::MissingForceSensor { .. })));
        }
        s.wrench = Some(Vector6::new(0.0, 0.0, -4.0, 0.0, 0.0, 0.0));
        c.update(1e-3, &s, &r, &mut u).unwrap(); // warm-up
        let before = allocs();
        for _ in 0..10 {
            c.update(1e-3, &s, &r, &mut u).unwrap();
        }
        assert_eq!(allocs() - before, 0, "{} allocates per tick", c.name());
        assert!(u.iter().all(|v| v.is_finite()));
        c.reset();
        let mut bad = vec![0.0; 5];
        assert!(c.update(1e-3, &s, &r, &mut bad).is_err());
    }
    assert_eq!(
        names,
        ["ik_joint_pd", "restoring_force", "computed_torque", "resolved_acceleration", "force", "hybrid", "impedance", "stiffness"]
    );
}

#[test]
fn force_integral_resets() {
    let model = planar_rr();
    // No contact gate: the integral runs on the zero reading.
    let gains = ForceGains { contact_threshold: 0.0, ..ForceGains::uniform(2, 0.0, 10.0, 0.0) };
    let mut c = ForceControl::new(model, TaskSpace::planar(), gains).unwrap();
    let mut s = SensedState::new(2);
    s.q.copy_from_slice(&[0.3, 0.9]);
    s.wrench = Some(Vector6::zeros());
    let mut r = Reference::zeros(2);
    r.force = Vector6::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    let (mut a, mut b) = (vec![0.0; 2], vec![0.0; 2]);
    c.update(0.1, &s, &r, &mut a).unwrap();
    c.update(0.1, &s, &r, &mut b).unwrap();
    assert!((c.integral()[0] - 0.2).abs() < 1e-12);
    c.reset();
    let mut a2 = vec![0.0; 2];
    c.update(0.1, &s, &r, &mut a2).unwrap();
    assert_eq!(a, a2, "reset must restore the initial state");
}

#[test]
fn sensor_wrench_from_hand_axes_rotates_into_base() {
    let mut s = SensedState::new(1);
    let r = mechanics::transforms::rot_z(std::f64::consts::FRAC_PI_2);
    s.set_wrench_from_hand_axes(&r, &Vector6::new(1.0, 0.0, 0.0, 0.0, 0.0, 2.0));
    let w = s.wrench.unwrap();
    assert!((w - Vector6::new(0.0, 1.0, 0.0, 0.0, 0.0, 2.0)).norm() < 1e-12);
}

// ---------------------------------------------------------------------------
// Metrics against hand-computed series.
// ---------------------------------------------------------------------------

#[test]
fn metrics_match_hand_computed_series() {
    use metrics::*;
    let t = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6];
    let f = [0.0, 0.0, 12.0, 0.2, 10.5, 10.1, 10.0];
    let fr = [10.0; 7];
    assert_eq!(first_at_or_above(&f, 0.5), Some(2));
    assert!((rms(&[3.0, 4.0]) - (12.5f64).sqrt()).abs() < 1e-15);
    assert_eq!(max_abs(&[1.0, -3.0, 2.0]), 3.0);
    // From first contact: errors 2, −9.8, 0.5, 0.1, 0.
    let e2: f64 = 4.0 + 96.04 + 0.25 + 0.01;
    assert!((rms_error(&f, &fr, 2) - (e2 / 5.0).sqrt()).abs() < 1e-12);
    let (over, frac) = peak_overshoot(&f, 10.0);
    assert!((over - 2.0).abs() < 1e-12 && (frac - 0.2).abs() < 1e-12);
    assert_eq!(peak_overshoot(&[1.0, 5.0], 10.0), (0.0, 0.0));
    assert!((peak_overshoot(&[-1.0, -6.0, -5.0], -5.0).0 - 1.0).abs() < 1e-12);
    // Within ±2 % (0.2 N) from index 5 on (10.5 is outside).
    assert!((settling_time(&t, &f, 10.0, 0.02).unwrap() - 0.5).abs() < 1e-12);
    assert_eq!(settling_time(&t, &[0.0; 7], 10.0, 0.02), None);
    assert_eq!(impact_peak(&t, &f, 0.5, 0.15), Some(12.0));
    assert_eq!(impact_peak(&t, &[0.0; 7], 0.5, 0.15), None);
    // After first contact, sample 3 (0.2 N) is out of contact for 0.1 s.
    assert!((time_out_of_contact(&t, &f, 0.5) - 0.1).abs() < 1e-12);
    // ∫ τᵀτ: τ = (1, 1) then (2, 0): trapezoid 0.5 (2 + 4) · 0.1.
    assert!((effort(&[0.0, 0.1], &[1.0, 1.0, 2.0, 0.0], 2) - 0.3).abs() < 1e-12);
    assert_eq!(count_events(&[false, true, true, false, true]), 2);
    assert_eq!(count_events(&[true, true]), 1);
    let tangential = [0.0, 0.001, -0.002, 0.0, 0.0, 0.0, 0.001];
    let tau = [1.0; 14];
    let stopped = [false; 7];
    let m = contact_metrics(
        &ContactSeries { t: &t, normal_force: &f, normal_force_ref: &fr, tangential_error: &tangential, tau: &tau, n: 2, stopped: &stopped },
        &ContactThresholds { contact: 0.5, impact_window: 0.15, settling_band: 0.02 },
    );
    assert_eq!(m.first_contact, Some(0.2));
    assert!((m.force_overshoot - 2.0).abs() < 1e-12);
    assert!((m.settling_time.unwrap() - 0.3).abs() < 1e-12, "{:?}", m.settling_time);
    assert!((m.tangential_max - 0.002).abs() < 1e-15);
    assert!((m.effort - 1.2).abs() < 1e-12);
    assert_eq!(m.abnormal_stops, 0);
}
