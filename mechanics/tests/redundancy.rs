//! §8.1–§8.2 kinematic redundancy on the analytic models: pseudo-inverse
//! identities (plain and weighted), the damped form through a singularity,
//! pure null-space motion, joint-limit / manipulability / obstacle
//! objectives against no objective, analytic gradients against finite
//! differences, resolved-acceleration tracking with the dynamics, and
//! allocation-free control ticks.

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use common::Rng;
use mechanics::chain::builtins::{self, PANDA_QR};
use mechanics::chain::{Data, Joint, Model, Placement};
use mechanics::control::{RedundantResolvedAcceleration, ResolvedAcceleration, Weighting};
use mechanics::dynamics::crba::crba;
use mechanics::dynamics::rnea::rnea;
use mechanics::dynamics::{forward_dynamics, Dynamics, ForwardDynamicsWork};
use mechanics::kinematics::{fk_hand, jacobian, jacobian_dot};
use mechanics::redundancy::{
    damped_pinv, joint_centering, joint_limit_barrier, manipulability_gradient, nearest_link_point, null_projector,
    obstacle_distance_gradient, pinv, select_rows, task_jacobian, weighted_pinv, JointLimitCriterion, PinvOptions,
    Pseudoinverse, ResolvedRate, Secondary, SecondaryState,
};
use mechanics::trajectory::HandReference;
use mechanics::transforms::{pose_error, rot_z, Transform};
use nalgebra::{DMatrix, SMatrix, SVector, Vector3, Vector6};

// ---------------------------------------------------------------------------
// A counting allocator (per thread) to prove the ticks allocate nothing.
// ---------------------------------------------------------------------------

struct Counting;

thread_local! {
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> usize {
    ALLOCS.with(|c| c.get())
}

// ---------------------------------------------------------------------------
// Helpers.
// ---------------------------------------------------------------------------

const PLANAR: [usize; 2] = [0, 1];
const POSE: [usize; 6] = [0, 1, 2, 3, 4, 5];

fn task_jac<const M: usize, const N: usize>(model: &Model, q: &[f64], rows: &[usize; M]) -> SMatrix<f64, M, N> {
    let mut data = Data::new(model);
    jacobian(model, &mut data, q).unwrap();
    let mut j = SMatrix::zeros();
    task_jacobian(&data, rows, &mut j);
    j
}

fn to_d<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> DMatrix<f64> {
    DMatrix::from_fn(R, C, |r, c| m[(r, c)])
}

fn max_abs<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> f64 {
    m.iter().fold(0.0f64, |a, &x| a.max(x.abs()))
}

fn spectral_norm<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> f64 {
    to_d(m).svd(false, false).singular_values.max()
}

/// Random q within ±`spread` of `centre` (clamped to the limits).
fn random_near(model: &Model, centre: &[f64], spread: f64, rng: &mut Rng) -> Vec<f64> {
    model
        .joints()
        .iter()
        .zip(centre)
        .map(|(j, &c)| (c + rng.range(-spread, spread)).clamp(j.limits.lower, j.limits.upper))
        .collect()
}

/// `planar_rrr` with joint limits (the builtin has none).
fn planar_rrr_limited(limits: [(f64, f64); 3]) -> Model {
    let lengths = [0.4, 0.3, 0.2];
    let mut b = Model::builder("planar_rrr_limited").gravity(*builtins::planar_rrr().gravity());
    for i in 0..3 {
        b = b.joint(
            Joint::revolute(format!("q{}", i + 1), Placement::standard_dh(lengths[i], 0.0, 0.0, 0.0))
                .with_position_limits(limits[i].0, limits[i].1)
                .with_inertial(builtins::planar_rrr().joints()[i].inertial),
        );
    }
    b.build().unwrap()
}

/// Quintic blend s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ and its rate ds/dτ.
fn quintic(tau: f64) -> (f64, f64) {
    let t = tau.clamp(0.0, 1.0);
    (t * t * t * (10.0 - 15.0 * t + 6.0 * t * t), 30.0 * t * t * (1.0 - t) * (1.0 - t))
}

/// Figures of one closed-loop resolved-rate run.
#[derive(Debug)]
struct RunStats {
    /// Smallest distance of any joint to its nearer limit, as a fraction of its range.
    min_margin: f64,
    /// Smallest task manipulability along the run.
    min_manip: f64,
    /// Largest task error norm [m / rad].
    max_error: f64,
    /// Smallest obstacle distance \[m\] (∞ without obstacle).
    min_obstacle: f64,
}

fn margin(model: &Model, q: &[f64]) -> f64 {
    model
        .joints()
        .iter()
        .zip(q)
        .filter(|(j, _)| j.limits.lower.is_finite() && j.limits.upper.is_finite())
        .map(|(j, &qi)| ((qi - j.limits.lower).min(j.limits.upper - qi)) / (j.limits.upper - j.limits.lower))
        .fold(f64::INFINITY, f64::min)
}

/// Drives the hand along a straight line from its start pose by `delta` \[m\]
/// (orientation held) in `t_end` s with resolved rate at 1 kHz (explicit
/// Euler on the analytic kinematics), recording [`RunStats`].
fn run_line<const M: usize, const N: usize>(
    model: &Model,
    q0: &[f64],
    rows: [usize; M],
    delta: Vector3<f64>,
    t_end: f64,
    secondary: Secondary,
) -> RunStats {
    let mut rr = ResolvedRate::<M, N>::new(model, rows, 20.0).unwrap().with_secondary(secondary);
    let start = fk_hand(model, q0).unwrap();
    let mut q = q0.to_vec();
    let dt = 1e-3;
    let steps = (t_end / dt).round() as usize;
    let mut stats =
        RunStats { min_margin: f64::INFINITY, min_manip: f64::INFINITY, max_error: 0.0, min_obstacle: f64::INFINITY };
    for k in 0..=steps {
        let t = k as f64 * dt;
        let (s, ds) = quintic(t / t_end);
        let desired = Transform::new(start.rot, start.pos + delta * s);
        let vel = delta * (ds / t_end);
        let xd = SVector::<f64, M>::from_fn(|r, _| if rows[r] < 3 { vel[rows[r]] } else { 0.0 });
        let out = rr.tick(model, &q, &desired, &xd).unwrap();
        stats.max_error = stats.max_error.max(out.task_error.norm());
        stats.min_margin = stats.min_margin.min(margin(model, &q));
        stats.min_manip = stats.min_manip.min(rr.secondary_state.manipulability);
        if let Some(p) = secondary.obstacle {
            stats.min_obstacle = stats.min_obstacle.min(nearest_link_point(model, &rr.data, &p.0).distance);
        }
        let qd = rr.output.qd;
        for i in 0..N {
            q[i] += qd[i] * dt;
        }
    }
    stats
}

// ---------------------------------------------------------------------------
// Pseudo-inverse identities.
// ---------------------------------------------------------------------------

fn check_identities<const M: usize, const N: usize>(
    model: &Model,
    rows: [usize; M],
    centre: &[f64],
    seed: u64,
) -> (usize, f64) {
    let mut rng = Rng(seed);
    let mut p = Pseudoinverse::<M, N>::default();
    let (mut checked, mut worst) = (0, 0.0f64);
    for _ in 0..200 {
        let q = random_near(model, centre, 1.0, &mut rng);
        let j = task_jac::<M, N>(model, &q, &rows);
        let rep = p.compute(&j);
        if rep.sigma_min < 0.05 {
            continue; // near a singularity: not this test's business
        }
        checked += 1;
        assert_eq!(rep.damping, 0.0);
        assert_eq!(rep.rank, M);
        let jjp = j * p.pinv - SMatrix::<f64, M, M>::identity();
        let jp_null = j * p.null_projector;
        let e1 = max_abs(&jjp);
        let e2 = max_abs(&jp_null);
        worst = worst.max(e1).max(e2);
        assert!(e1 <= 1e-12, "{}: |J J+ - I| = {e1:e} at {q:?}", model.name());
        assert!(e2 <= 1e-12, "{}: |J (I - J+J)| = {e2:e} at {q:?}", model.name());
        // Penrose conditions and agreement with nalgebra's SVD pseudo-inverse.
        assert!(max_abs(&(p.pinv * j * p.pinv - p.pinv)) <= 1e-11);
        assert!(max_abs(&(p.null_projector * p.null_projector - p.null_projector)) <= 1e-12);
        assert!(max_abs(&(p.null_projector - (SMatrix::<f64, N, N>::identity() - p.pinv * j))) <= 1e-12);
        let reference = to_d(&j).pseudo_inverse(1e-14).unwrap();
        assert!((to_d(&p.pinv) - reference).abs().max() <= 1e-10);
        let sv = to_d(&j).svd(false, false).singular_values;
        assert!((rep.sigma_max - sv.max()).abs() <= 1e-12 && (rep.sigma_min - sv.min()).abs() <= 1e-12);
        assert!((rep.condition - sv.max() / sv.min()).abs() <= 1e-9 * rep.condition);
        // Teaching forms agree with the workspace.
        assert!(max_abs(&(pinv(&j) - p.pinv)) <= 1e-14);
        assert!(max_abs(&(null_projector(&j) - p.null_projector)) <= 1e-14);
    }
    (checked, worst)
}

#[test]
fn pinv_identities_planar_rrr_2d_task() {
    let m = builtins::planar_rrr();
    let (n, worst) = check_identities::<2, 3>(&m, PLANAR, &[0.3, 1.0, 0.8], 11);
    eprintln!("planar_rrr: {n} configurations, worst |J J+ - I|, |J P| = {worst:.2e}");
    assert!(n >= 100);
}

#[test]
fn pinv_identities_panda_6d_task() {
    let m = builtins::panda();
    let (n, worst) = check_identities::<6, 7>(&m, POSE, &PANDA_QR, 12);
    eprintln!("panda: {n} configurations, worst |J J+ - I|, |J P| = {worst:.2e}");
    assert!(n >= 100);
}

#[test]
fn weighted_pinv_is_w_inverse_form_and_keeps_the_task_panda() {
    let m = builtins::panda();
    let mut rng = Rng(5);
    let mut p = Pseudoinverse::<6, 7>::new(PinvOptions::undamped());
    for _ in 0..20 {
        let q = random_near(&m, &PANDA_QR, 0.5, &mut rng);
        let j = task_jac::<6, 7>(&m, &q, &POSE);
        let md = m.inertia(&q).unwrap();
        let w = SMatrix::<f64, 7, 7>::from_fn(|r, c| md[(r, c)]);
        p.compute_weighted(&j, &w).unwrap();
        assert!(max_abs(&(j * p.pinv - SMatrix::<f64, 6, 6>::identity())) <= 1e-10);
        assert!(max_abs(&(j * p.null_projector)) <= 1e-10);
        // Closed form W⁻¹Jᵀ(JW⁻¹Jᵀ)⁻¹.
        let wi = w.try_inverse().unwrap();
        let reference = wi * j.transpose() * (j * wi * j.transpose()).try_inverse().unwrap();
        let scale = max_abs(&reference);
        assert!(max_abs(&(p.pinv - reference)) <= 1e-9 * scale);
        assert!(max_abs(&(p.null_projector - (SMatrix::<f64, 7, 7>::identity() - p.pinv * j))) <= 1e-9);
        // Minimum weighted norm: any other solution J⁺_W ẋ + P z has larger q̇ᵀWq̇.
        let xd = SVector::<f64, 6>::from_fn(|_, _| rng.range(-1.0, 1.0));
        let z = SVector::<f64, 7>::from_fn(|_, _| rng.range(-1.0, 1.0));
        let best = p.pinv * xd;
        let other = best + p.null_projector * z;
        assert!((best.transpose() * w * best)[0] <= (other.transpose() * w * other)[0] + 1e-12);
        assert!(max_abs(&(weighted_pinv(&j, &w).unwrap() - p.pinv)) <= 1e-12);
    }
    assert!(p.compute_weighted(&SMatrix::<f64, 6, 7>::zeros(), &(-SMatrix::<f64, 7, 7>::identity())).is_err());
}

// ---------------------------------------------------------------------------
// Damping through a singularity.
// ---------------------------------------------------------------------------

#[test]
fn damped_pinv_stays_bounded_through_singularity() {
    let opts = PinvOptions::damped(0.05, 0.05);
    let bound = (1.0 / opts.damping_threshold).max(1.0 / (2.0 * opts.max_damping));
    // planar_rrr through the stretched arm (q2 = q3 = 0: rank 1 on the 2-D task).
    let m = builtins::planar_rrr();
    let mut p = Pseudoinverse::<2, 3>::new(opts);
    let (mut worst_damped, mut worst_plain) = (0.0f64, 0.0f64);
    for k in -200..=200 {
        let t = k as f64 * 1e-3;
        let j = task_jac::<2, 3>(&m, &[0.2, t, t], &PLANAR);
        let rep = p.compute(&j);
        let nd = spectral_norm(&p.pinv);
        worst_damped = worst_damped.max(nd);
        if k != 0 {
            worst_plain = worst_plain.max(spectral_norm(&pinv(&j)));
        }
        assert!(nd <= bound * (1.0 + 1e-9), "t = {t}: |J+_λ| = {nd} > {bound}");
        if rep.sigma_min >= opts.damping_threshold {
            assert_eq!(rep.damping, 0.0);
        }
        assert!(max_abs(&(j * p.null_projector)) <= 1e-9);
    }
    eprintln!(
        "planar_rrr through stretch: max |J+_λ| = {worst_damped:.1}, max |J+| = {worst_plain:.3e} (bound {bound})"
    );
    assert!(worst_plain > 100.0 * worst_damped);
    // Panda through q2 = q4 = 0 (stretched elbow with the axes of joints 1
    // and 3 aligned: rank 5 on the 6-D task).
    let m = builtins::panda();
    let mut p = Pseudoinverse::<6, 7>::new(opts);
    let (mut worst_damped, mut worst_plain) = (0.0f64, 0.0f64);
    for k in -100..=100 {
        let t = k as f64 * 1e-3;
        let j = task_jac::<6, 7>(&m, &[0.0, t, 0.3, t, 0.0, 1.5, 0.7], &POSE);
        p.compute(&j);
        let nd = spectral_norm(&p.pinv);
        worst_damped = worst_damped.max(nd);
        if k != 0 {
            worst_plain = worst_plain.max(spectral_norm(&pinv(&j)));
        }
        assert!(nd <= bound * (1.0 + 1e-9), "panda t = {t}: |J+_λ| = {nd} > {bound}");
    }
    eprintln!("panda through q2 = q4 = 0: max |J+_λ| = {worst_damped:.1}, max |J+| = {worst_plain:.3e}");
    assert!(worst_plain > 100.0 * worst_damped);
    // Constant damping: the DLS closed form Jᵀ(JJᵀ + λ²I)⁻¹.
    let j = task_jac::<6, 7>(&m, &PANDA_QR, &POSE);
    let dls = j.transpose() * (j * j.transpose() + SMatrix::<f64, 6, 6>::identity() * 0.01).try_inverse().unwrap();
    assert!(max_abs(&(damped_pinv(&j, 0.1) - dls)) <= 1e-12);
}

#[test]
fn damped_resolved_rate_stays_bounded_reaching_past_the_workspace() {
    // Command the planar_rrr hand 0.3 m beyond its reach: the arm stretches
    // (singular) and the damped command stays bounded by |J+_λ| |ẋ_ref|.
    let m = builtins::planar_rrr();
    let opts = PinvOptions::damped(0.05, 0.1);
    let bound = (1.0 / opts.damping_threshold).max(1.0 / (2.0 * opts.max_damping));
    let kp = 2.0;
    let mut rr = ResolvedRate::<2, 3>::new(&m, PLANAR, kp).unwrap().with_pinv_options(opts);
    let mut q = vec![0.2, 0.6, 0.5];
    let target = Transform::translation(1.2, 0.3, 0.0);
    let (mut max_qd, mut min_sigma, mut max_ratio) = (0.0f64, f64::INFINITY, 0.0f64);
    for _ in 0..3000 {
        let out = rr.tick(&m, &q, &target, &SVector::zeros()).unwrap();
        max_qd = max_qd.max(out.qd.norm());
        min_sigma = min_sigma.min(out.report.sigma_min);
        max_ratio = max_ratio.max(out.qd.norm() / (kp * out.task_error.norm()));
        let qd = out.qd;
        for i in 0..3 {
            q[i] += qd[i] * 1e-3;
        }
    }
    eprintln!("reach past workspace: max |qd| = {max_qd:.2} rad/s, min sigma = {min_sigma:.2e}, max |qd|/|x_ref| = {max_ratio:.2} (bound {bound})");
    assert!(min_sigma < 0.01, "the arm did not reach the stretched singularity");
    assert!(q.iter().all(|x| x.is_finite()));
    assert!(max_ratio <= bound * (1.0 + 1e-9));
}

// ---------------------------------------------------------------------------
// Pure null-space motion.
// ---------------------------------------------------------------------------

/// Integrates q̇ = P(q) z / ‖P(q) z‖ (unit joint speed, pure self-motion) by
/// RK4 until some joint has moved ≥ `target` rad; returns (max |Δq_i|, hand drift).
fn null_space_run<const M: usize, const N: usize>(
    model: &Model,
    q0: &[f64],
    rows: [usize; M],
    z: SVector<f64, N>,
    target: f64,
) -> (f64, f64, SVector<f64, N>) {
    let mut p = Pseudoinverse::<M, N>::new(PinvOptions::undamped());
    let mut f = |q: &SVector<f64, N>| -> SVector<f64, N> {
        let j = task_jac::<M, N>(model, q.as_slice(), &rows);
        p.compute(&j);
        let v = p.null_projector * z;
        v / v.norm()
    };
    let start = fk_hand(model, q0).unwrap();
    let q_start = SVector::<f64, N>::from_column_slice(q0);
    let mut q = q_start;
    let h = 2e-3;
    let mut moved = 0.0;
    for _ in 0..5000 {
        let k1 = f(&q);
        let k2 = f(&(q + k1 * (h / 2.0)));
        let k3 = f(&(q + k2 * (h / 2.0)));
        let k4 = f(&(q + k3 * h));
        q += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
        moved = (q - q_start).amax();
        if moved >= target {
            break;
        }
    }
    let end = fk_hand(model, q.as_slice()).unwrap();
    let mut drift = 0.0f64;
    for &r in &rows {
        let d = if r < 3 {
            end.pos[r] - start.pos[r]
        } else {
            mechanics::transforms::rotation_vector(&(end.rot * start.rot.transpose()))[r - 3]
        };
        drift = drift.max(d.abs());
    }
    (moved, drift, q)
}

#[test]
fn null_space_motion_moves_joints_not_hand_planar_rrr() {
    let m = builtins::planar_rrr();
    let (moved, drift, _) = null_space_run::<2, 3>(&m, &[0.3, 1.0, 0.8], PLANAR, SVector::from([1.0, -1.0, 1.0]), 0.6);
    eprintln!("planar_rrr self-motion: max |dq| = {moved:.3} rad, hand drift = {drift:.2e} m");
    assert!(moved >= 0.5 && drift <= 1e-4);
}

#[test]
fn null_space_motion_moves_joints_not_hand_panda() {
    let m = builtins::panda();
    let (moved, drift, _) =
        null_space_run::<6, 7>(&m, &PANDA_QR, POSE, SVector::from([1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]), 0.6);
    eprintln!("panda self-motion: max |dq| = {moved:.3} rad, hand pose drift = {drift:.2e} (m, rad)");
    assert!(moved >= 0.5 && drift <= 1e-4);
}

#[test]
fn null_space_motion_with_the_control_tick_panda() {
    // Self-motion through ResolvedRate at 1 kHz (explicit Euler, task
    // feedback K_p = 20/s, hand held at its start pose): start 1 rad along the
    // self-motion from qr, then let joint centring pull the arm back.
    let m = builtins::panda();
    let (_, _, q_start) =
        null_space_run::<6, 7>(&m, &PANDA_QR, POSE, SVector::from([1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]), 1.0);
    let q0: Vec<f64> = q_start.iter().copied().collect();
    let mut rr = ResolvedRate::<6, 7>::new(&m, POSE, 20.0)
        .unwrap()
        .with_secondary(Secondary::none().with_joint_limits(200.0, JointLimitCriterion::Centering));
    let start = fk_hand(&m, &q0).unwrap();
    let mut q = q0.to_vec();
    let mut drift = 0.0f64;
    for _ in 0..3000 {
        let out = rr.tick(&m, &q, &start, &SVector::zeros()).unwrap();
        let qd = out.qd;
        for i in 0..7 {
            q[i] += qd[i] * 1e-3;
        }
        drift = drift.max((fk_hand(&m, &q).unwrap().pos - start.pos).norm());
    }
    let moved = q.iter().zip(&q0).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    eprintln!("panda centring via tick: max |dq| = {moved:.3} rad, max hand drift = {drift:.2e} m");
    assert!(moved >= 0.5 && drift <= 1e-4);
}

// ---------------------------------------------------------------------------
// Secondary objectives.
// ---------------------------------------------------------------------------

#[test]
fn objective_gradients_match_finite_differences() {
    let h = 1e-6;
    // Manipulability on both arms, obstacle distance on both.
    fn check<const M: usize, const N: usize>(model: &Model, q: &[f64], rows: [usize; M], obstacle: Vector3<f64>) {
        let h = 1e-6;
        let mut data = Data::new(model);
        let mut p = Pseudoinverse::<M, N>::new(PinvOptions::undamped());
        let mut eval = |q: &[f64], g: &mut SVector<f64, N>, og: &mut SVector<f64, N>| -> (f64, f64) {
            jacobian(model, &mut data, q).unwrap();
            let mut j = SMatrix::<f64, M, N>::zeros();
            task_jacobian(&data, &rows, &mut j);
            p.compute(&j);
            let w = manipulability_gradient(model, &data, &rows, &p, g);
            let d = obstacle_distance_gradient(model, &data, &obstacle, og).distance;
            (w, d)
        };
        let (mut g, mut og) = (SVector::zeros(), SVector::zeros());
        let (w0, _) = eval(q, &mut g, &mut og);
        let (ga, oga) = (g, og);
        let wd = mechanics::kinematics::singularity::manipulability(&to_d(&task_jac::<M, N>(model, q, &rows)));
        assert!((w0 - wd).abs() <= 1e-12 * wd.max(1.0));
        for k in 0..N {
            let (mut qp, mut qm) = (q.to_vec(), q.to_vec());
            qp[k] += h;
            qm[k] -= h;
            let (wp, dp) = eval(&qp, &mut g, &mut og);
            let (wm, dm) = eval(&qm, &mut g, &mut og);
            let (fw, fd) = ((wp - wm) / (2.0 * h), (dp - dm) / (2.0 * h));
            assert!((ga[k] - fw).abs() <= 1e-6 * (1.0 + fw.abs()), "{} dw/dq{k}: {} vs fd {fw}", model.name(), ga[k]);
            assert!((oga[k] - fd).abs() <= 1e-6, "{} dd/dq{k}: {} vs fd {fd}", model.name(), oga[k]);
        }
    }
    check::<2, 3>(&builtins::planar_rrr(), &[0.3, 1.0, 0.8], PLANAR, Vector3::new(0.2, 0.45, 0.0));
    check::<6, 7>(&builtins::panda(), &[0.1, -0.4, 0.2, -2.0, 0.3, 1.8, 0.5], POSE, Vector3::new(0.35, 0.1, 0.5));
    // Joint-limit criteria.
    let m = builtins::panda();
    let q = [0.1, -0.4, 0.2, -2.0, 0.3, 1.8, 0.5];
    for crit in [joint_centering as fn(&Model, &[f64], &mut [f64]) -> f64, joint_limit_barrier] {
        let mut g = [0.0; 7];
        crit(&m, &q, &mut g);
        for k in 0..7 {
            let (mut qp, mut qm) = (q, q);
            qp[k] += h;
            qm[k] -= h;
            let mut s = [0.0; 7];
            let fd = (crit(&m, &qp, &mut s) - crit(&m, &qm, &mut s)) / (2.0 * h);
            assert!((g[k] - fd).abs() <= 1e-6 * (1.0 + fd.abs()));
        }
    }
}

#[test]
fn joint_limit_avoidance_keeps_margin_where_pinv_hits_a_limit() {
    // planar_rrr with a tight elbow-3 range; the hand sweeps 0.35 m.
    let m = planar_rrr_limited([(-3.0, 3.0), (-2.5, 2.5), (-0.9, 0.9)]);
    let q0 = [0.2, 1.2, 0.6];
    let delta = Vector3::new(0.0, -0.4, 0.0);
    let plain = run_line::<2, 3>(&m, &q0, PLANAR, delta, 2.0, Secondary::none());
    let avoid = run_line::<2, 3>(
        &m,
        &q0,
        PLANAR,
        delta,
        2.0,
        Secondary::none().with_joint_limits(0.5, JointLimitCriterion::Barrier),
    );
    eprintln!("planar_rrr limits: plain {plain:?}\n                   avoid {avoid:?}");
    assert!(plain.min_margin <= 0.0, "the plain pseudo-inverse must hit a limit on this task");
    assert!(avoid.min_margin >= 0.05);
    assert!(avoid.max_error <= 1e-3);
}

#[test]
fn manipulability_objective_raises_minimum_manipulability() {
    // The hand moves 0.3 m down from a folded start; without an objective
    // the arm curls up (w falls by half).
    let m = builtins::planar_rrr();
    let q0 = [0.3, 0.5, 2.0];
    let delta = Vector3::new(0.0, -0.3, 0.0);
    let plain = run_line::<2, 3>(&m, &q0, PLANAR, delta, 2.0, Secondary::none());
    let manip = run_line::<2, 3>(&m, &q0, PLANAR, delta, 2.0, Secondary::none().with_manipulability(20.0));
    eprintln!("planar_rrr manipulability: plain {plain:?}\n                           manip {manip:?}");
    assert!(manip.min_manip > 1.5 * plain.min_manip);
    assert!(manip.max_error <= 1e-3);
}

#[test]
fn obstacle_objective_raises_minimum_clearance() {
    // Same task; the minimum-norm motion sweeps link 2 through the point.
    let m = builtins::planar_rrr();
    let q0 = [0.3, 0.5, 2.0];
    let delta = Vector3::new(0.0, -0.3, 0.0);
    let obstacle = Vector3::new(0.32, -0.06, 0.0);
    let mut watch = Secondary::none();
    watch.obstacle = Some((obstacle, 0.0));
    let plain = run_line::<2, 3>(&m, &q0, PLANAR, delta, 2.0, watch);
    let avoid = run_line::<2, 3>(&m, &q0, PLANAR, delta, 2.0, Secondary::none().with_obstacle(obstacle, 10.0));
    eprintln!("planar_rrr obstacle: plain {plain:?}\n                     avoid {avoid:?}");
    assert!(plain.min_obstacle < 0.01, "the plain run must pass through the obstacle point");
    assert!(avoid.min_obstacle >= 0.05);
    assert!(avoid.max_error <= 1e-3);
}

// ---------------------------------------------------------------------------
// Resolved acceleration with the dynamics.
// ---------------------------------------------------------------------------

#[test]
fn resolved_acceleration_tracks_panda_task_on_analytic_dynamics() {
    let m = builtins::panda();
    for weighting in [Weighting::Identity, Weighting::Inertia] {
        let mut ra = RedundantResolvedAcceleration::<6, 7>::redundant(m.clone(), POSE, 400.0, 40.0, 10.0)
            .unwrap()
            .with_weighting(weighting)
            .with_secondary(Secondary::none().with_joint_limits(20.0, JointLimitCriterion::Centering));
        let mut fd_data = m.make_data();
        let mut fd_work = ForwardDynamicsWork::new(7);
        let mut q = PANDA_QR.to_vec();
        let mut qd = vec![0.0; 7];
        let mut qdd = vec![0.0; 7];
        let start = fk_hand(&m, &q).unwrap();
        let (dt, t_end, r) = (1e-3, 2.0, 0.05);
        let w = std::f64::consts::TAU / t_end;
        let mut max_err = 0.0f64;
        for k in 0..(t_end / dt) as usize {
            let t = k as f64 * dt;
            // Circle of radius r in the y–z plane, orientation held; phase
            // φ = 2π s(t/T) (quintic: starts and ends at rest).
            let tau = t / t_end;
            let (s, ds) = quintic(tau);
            let dds = 60.0 * tau - 180.0 * tau * tau + 120.0 * tau * tau * tau;
            let (phi, dphi, ddphi) = (w * t_end * s, w * ds, w * dds / t_end);
            let (sn, cs) = phi.sin_cos();
            let off = Vector3::new(0.0, r * sn, r * (1.0 - cs));
            let vel = Vector3::new(0.0, r * dphi * cs, r * dphi * sn);
            let acc = Vector3::new(0.0, r * (ddphi * cs - dphi * dphi * sn), r * (ddphi * sn + dphi * dphi * cs));
            let reference = HandReference {
                position: start.pos + off,
                rotation: start.rot,
                velocity: Vector6::new(vel.x, vel.y, vel.z, 0.0, 0.0, 0.0),
                acceleration: Vector6::new(acc.x, acc.y, acc.z, 0.0, 0.0, 0.0),
            };
            let mut tau = vec![0.0; 7];
            ra.tick(&q, &qd, &reference, &mut tau).unwrap();
            if k > 0 {
                max_err = max_err.max(ra.task_error().fixed_rows::<3>(0).norm());
            }
            // τ realises q̈: M q̈ + h + g = τ, checked through forward dynamics.
            forward_dynamics(&m, &mut fd_data, &mut fd_work, &q, &qd, &tau, &mut qdd).unwrap();
            for (a, b) in qdd.iter().zip(ra.qdd()) {
                assert!((a - b).abs() <= 1e-7 * (1.0 + b.abs()));
            }
            // Semi-implicit Euler.
            for i in 0..7 {
                qd[i] += qdd[i] * dt;
                q[i] += qd[i] * dt;
            }
        }
        eprintln!("panda resolved acceleration ({weighting:?}): max position error {max_err:.2e} m");
        assert!(max_err <= 1e-3);
    }
}

/// The §8.2 law written out from the §8.1 primitives (pseudo-inverse,
/// projector, secondary objectives, RNEA), as `redundancy::ResolvedAcceleration`
/// computed it before the law became one: (q̈, τ) at (q, q̇).
#[allow(clippy::too_many_arguments)]
fn section_8_2_by_hand<const M: usize, const N: usize>(
    m: &Model,
    rows: [usize; M],
    (kp, kd, kv): (f64, f64, f64),
    secondary: Secondary,
    weighting: Weighting,
    q: &[f64],
    qd: &[f64],
    r: &HandReference,
) -> (SVector<f64, N>, Vec<f64>) {
    let mut data = Data::new(m);
    let jdqd = select_rows(&jacobian_dot(m, &mut data, q, qd).unwrap(), &rows);
    let mut tj = SMatrix::<f64, M, N>::zeros();
    task_jacobian(&data, &rows, &mut tj);
    let qd_v = SVector::<f64, N>::from_column_slice(qd);
    let e = select_rows(&pose_error(&r.pose(), &data.hand), &rows);
    let ed = select_rows(&r.velocity, &rows) - tj * qd_v;
    let mut p = Pseudoinverse::<M, N>::default();
    let mut plain = Pseudoinverse::<M, N>::default();
    let mut dd = m.make_data();
    match weighting {
        Weighting::Identity => {
            p.compute(&tj);
        }
        Weighting::Inertia => {
            let mut mass = DMatrix::zeros(N, N);
            crba(m, &mut dd, q, &mut mass).unwrap();
            p.compute_weighted(&tj, &SMatrix::<f64, N, N>::from_fn(|i, j| mass[(i, j)])).unwrap();
            plain.compute_pinv(&tj);
        }
    }
    let mut state = SecondaryState::<N>::default();
    let svd = if weighting == Weighting::Inertia { &plain } else { &p };
    secondary.evaluate(m, &data, q, &rows, svd, &mut state);
    let xref = select_rows(&r.acceleration, &rows) + ed * kd + e * kp - jdqd;
    let z = state.z - qd_v * kv;
    let qdd = p.pinv * xref + p.null_projector * z;
    let mut tau = vec![0.0; N];
    rnea(m, &mut dd, q, qd, qdd.as_slice(), &mut tau).unwrap();
    (qdd, tau)
}

/// The one resolved-acceleration law, configured with the SVD inverse and
/// secondary objectives, gives the §8.2 q̈ and τ of the primitives on sample
/// states of the Panda (6-D pose) and planar_rrr (2-D position), plain and
/// inertia-weighted, with every objective: equal to the last bit.
#[test]
fn unified_law_gives_the_section_8_2_acceleration_on_sample_states() {
    let panda = builtins::panda();
    let qd7 = [0.1, -0.2, 0.3, 0.05, -0.1, 0.2, 0.4];
    let start = fk_hand(&panda, &PANDA_QR).unwrap();
    let r7 = HandReference {
        position: start.pos + Vector3::new(0.01, -0.02, 0.005),
        rotation: start.rot * rot_z(0.05),
        velocity: Vector6::new(0.1, 0.05, -0.02, 0.1, -0.2, 0.3),
        acceleration: Vector6::new(-0.3, 0.2, 0.1, 0.5, 0.1, -0.2),
    };
    let all = Secondary::none()
        .with_joint_limits(20.0, JointLimitCriterion::Barrier)
        .with_manipulability(50.0)
        .with_obstacle(Vector3::new(0.4, 0.1, 0.5), 30.0);
    let gains = (400.0, 40.0, 10.0);
    let mut worst = 0.0f64;
    for weighting in [Weighting::Identity, Weighting::Inertia] {
        for secondary in [Secondary::none(), all] {
            let (qdd, tau) = section_8_2_by_hand::<6, 7>(&panda, POSE, gains, secondary, weighting, &PANDA_QR, &qd7, &r7);
            let mut law = RedundantResolvedAcceleration::<6, 7>::redundant(panda.clone(), POSE, gains.0, gains.1, gains.2)
                .unwrap()
                .with_weighting(weighting)
                .with_secondary(secondary);
            let mut t = vec![0.0; 7];
            law.tick(&PANDA_QR, &qd7, &r7, &mut t).unwrap();
            for i in 0..7 {
                worst = worst.max((law.qdd()[i] - qdd[i]).abs()).max((t[i] - tau[i]).abs());
            }
            assert!(qdd.norm() > 1.0, "a sample state with a real acceleration");
        }
    }
    let rrr = builtins::planar_rrr();
    let q3 = [0.3, 0.5, 2.0];
    let qd3 = [0.2, -0.4, 0.7];
    let s3 = fk_hand(&rrr, &q3).unwrap();
    let r3 = HandReference {
        position: s3.pos + Vector3::new(0.01, -0.02, 0.0),
        rotation: s3.rot,
        velocity: Vector6::new(0.1, 0.05, 0.0, 0.0, 0.0, 0.0),
        acceleration: Vector6::new(-0.3, 0.2, 0.0, 0.0, 0.0, 0.0),
    };
    let sec3 = Secondary::none().with_manipulability(20.0).with_obstacle(Vector3::new(0.32, -0.06, 0.0), 40.0);
    let (qdd, tau) = section_8_2_by_hand::<2, 3>(&rrr, PLANAR, gains, sec3, Weighting::Identity, &q3, &qd3, &r3);
    let mut law = RedundantResolvedAcceleration::<2, 3>::redundant(rrr.clone(), PLANAR, gains.0, gains.1, gains.2)
        .unwrap()
        .with_secondary(sec3);
    let mut t = vec![0.0; 3];
    law.tick(&q3, &qd3, &r3, &mut t).unwrap();
    for i in 0..3 {
        worst = worst.max((law.qdd()[i] - qdd[i]).abs()).max((t[i] - tau[i]).abs());
    }
    eprintln!("unified law vs §8.2 by hand: max |Δq̈|, |Δτ| = {worst:e}");
    assert_eq!(worst, 0.0, "the unified law must compute the same numbers");
}

/// One law, two inverses: on a redundant arm at a well-conditioned pose the
/// damped-least-squares inverse with λ = 0 and the undamped SVD inverse are
/// both J⁺ = Jᵀ(JJᵀ)⁻¹ with the projector I − J⁺J, so the same gains and
/// null-space damping give the same q̈ and τ (to round-off); a damped λ moves
/// q̈ by O(λ²/σ²).
#[test]
fn damped_least_squares_and_svd_inverses_agree_where_the_math_does() {
    use mechanics::control::{DampedLeastSquares, NullDamping, Objectives, SvdInverse, TaskSpace};
    let panda = builtins::panda();
    let qd7 = [0.1, -0.2, 0.3, 0.05, -0.1, 0.2, 0.4];
    let start = fk_hand(&panda, &PANDA_QR).unwrap();
    let r = HandReference {
        position: start.pos + Vector3::new(0.01, -0.02, 0.005),
        rotation: start.rot * rot_z(0.05),
        velocity: Vector6::new(0.1, 0.05, -0.02, 0.1, -0.2, 0.3),
        acceleration: Vector6::new(-0.3, 0.2, 0.1, 0.5, 0.1, -0.2),
    };
    let (kp, kv) = (Vector6::repeat(400.0), Vector6::repeat(40.0));
    let run = |lambda: f64| {
        let mut dls = ResolvedAcceleration::with_parts(panda.clone(), TaskSpace::pose(), kp, kv, DampedLeastSquares::new(lambda).unwrap(), NullDamping { k: 10.0 }).unwrap();
        let mut t = vec![0.0; 7];
        dls.tick(&PANDA_QR, &qd7, &r, &mut t).unwrap();
        (dls.qdd().to_vec(), t)
    };
    let mut svd = ResolvedAcceleration::with_parts(
        panda.clone(),
        TaskSpace::pose(),
        kp,
        kv,
        SvdInverse::<6, 7>::new(PinvOptions::undamped()),
        Objectives::<6, 7>::new(Secondary::none(), 10.0).unwrap(),
    )
    .unwrap();
    let mut t_svd = vec![0.0; 7];
    svd.tick(&PANDA_QR, &qd7, &r, &mut t_svd).unwrap();
    let (qdd0, t0) = run(0.0);
    let (qdd4, _) = run(1e-4);
    let scale = svd.qdd().iter().fold(0.0f64, |a, x| a.max(x.abs()));
    let d0 = qdd0.iter().zip(svd.qdd()).fold(0.0f64, |a, (x, y)| a.max((x - y).abs())) / scale;
    let dt = t0.iter().zip(&t_svd).fold(0.0f64, |a, (x, y)| a.max((x - y).abs())) / t_svd.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    let d4 = qdd4.iter().zip(svd.qdd()).fold(0.0f64, |a, (x, y)| a.max((x - y).abs())) / scale;
    let sigma_min = svd.inverse.pinv.report.sigma_min;
    eprintln!("DLS λ = 0 vs SVD: max rel |Δq̈| {d0:.2e}, |Δτ| {dt:.2e}; λ = 1e-4: {d4:.2e} (σ_min = {sigma_min:.3})");
    assert!(d0 < 1e-11 && dt < 1e-11, "λ = 0: {d0:e}, {dt:e}");
    assert!(d4 > d0 && d4 < 10.0 * 1e-8 / (sigma_min * sigma_min), "λ = 1e-4: {d4:e}");
}

// ---------------------------------------------------------------------------
// Allocation-free ticks and entry checks.
// ---------------------------------------------------------------------------

#[test]
fn control_ticks_allocate_nothing() {
    let m = builtins::panda();
    let sec = Secondary::none()
        .with_joint_limits(1.0, JointLimitCriterion::Barrier)
        .with_manipulability(1.0)
        .with_obstacle(Vector3::new(0.4, 0.0, 0.5), 1.0);
    let mut rr = ResolvedRate::<6, 7>::new(&m, POSE, 20.0).unwrap().with_secondary(sec);
    let mut ra = RedundantResolvedAcceleration::<6, 7>::redundant(m.clone(), POSE, 100.0, 20.0, 5.0).unwrap().with_secondary(sec);
    let mut ri = RedundantResolvedAcceleration::<6, 7>::redundant(m.clone(), POSE, 100.0, 20.0, 5.0)
        .unwrap()
        .with_weighting(Weighting::Inertia)
        .with_secondary(sec);
    let q = PANDA_QR;
    let qd = [0.1; 7];
    let target = fk_hand(&m, &q).unwrap();
    let hold = HandReference::hold(&target);
    let zero = SVector::<f64, 6>::zeros();
    let mut tau = [0.0; 7];
    let mut p = Pseudoinverse::<6, 7>::default();
    let j = task_jac::<6, 7>(&m, &q, &POSE);
    let before = allocations();
    for _ in 0..10 {
        rr.tick(&m, &q, &target, &zero).unwrap();
        ra.tick(&q, &qd, &hold, &mut tau).unwrap();
        ri.tick(&q, &qd, &hold, &mut tau).unwrap();
        p.compute(&j);
    }
    assert_eq!(allocations() - before, 0, "a redundancy tick allocated");
}

#[test]
fn workspaces_reject_mismatched_sizes() {
    let m = builtins::panda();
    assert!(ResolvedRate::<6, 6>::new(&m, [0, 1, 2, 3, 4, 5], 1.0).is_err());
    assert!(ResolvedRate::<2, 7>::new(&m, [0, 0], 1.0).is_err());
    assert!(ResolvedRate::<2, 7>::new(&m, [0, 6], 1.0).is_err());
    let mut rr = ResolvedRate::<6, 7>::new(&m, POSE, 1.0).unwrap();
    assert!(rr.tick(&m, &[0.0; 6], &Transform::identity(), &SVector::zeros()).is_err());
    assert!(RedundantResolvedAcceleration::<6, 6>::redundant(m.clone(), [0, 1, 2, 3, 4, 5], 1.0, 1.0, 1.0).is_err());
    assert!(RedundantResolvedAcceleration::<2, 7>::redundant(m.clone(), [1, 0], 1.0, 1.0, 1.0).is_err());
    assert!(RedundantResolvedAcceleration::<2, 7>::redundant(m.clone(), [0, 1], -1.0, 1.0, 1.0).is_err());
    let mut ra = RedundantResolvedAcceleration::<6, 7>::redundant(m.clone(), POSE, 1.0, 1.0, 1.0).unwrap();
    assert!(ra.tick(&[0.0; 6], &[0.0; 7], &HandReference::default(), &mut [0.0; 7]).is_err());
}
