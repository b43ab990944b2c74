//! §8.3 actuation redundancy in the physics twins: internal force leaves the
//! plate motion unchanged, preload removes a backlash band from the tracking
//! error, and the wire body's measured stiffness rises with pretension and
//! matches the analytic K = −∂(W t)/∂x.

use mechanics::parallel::{parallel_3rrr, Branches, Parallel3Rrr, PlanarPose};
use mechanics::wire::{wire_planar_4, TensionObjective, Wire, WireMechanism};
use nalgebra::{Matrix3, Vector2, Vector3};
use sim::actuation::{measure_wire_stiffness, run_circle_redundant, Backlash, InternalForce, PushOptions, RedundantRun, TaskGains};
use sim::parallel::{CircleReference, ParallelOptions};

fn best_branches(model: &Parallel3Rrr, pose: &PlanarPose) -> Branches {
    *Branches::ALL
        .iter()
        .max_by(|a, b| {
            let m = |br: &&Branches| {
                let th = model.ik(pose, **br).unwrap();
                let s = model.singularity(&th, pose);
                s.type1.min(s.type2)
            };
            m(a).partial_cmp(&m(b)).unwrap()
        })
        .unwrap()
}

fn reference() -> CircleReference {
    CircleReference { centre: Vector2::new(0.0, 0.0), radius: 0.03, omega: std::f64::consts::PI, phi: 0.0 }
}

const GAINS: TaskGains = TaskGains { kp: 400.0, kd: 40.0 };
const OPTS: ParallelOptions = ParallelOptions { dt: 1e-3, substeps: 2 };

fn max_plate_difference(a: &RedundantRun, b: &RedundantRun) -> (f64, f64) {
    a.samples.iter().zip(&b.samples).fold((0.0f64, 0.0f64), |(dp, dphi), (x, y)| {
        (dp.max((x.plate.position() - y.plate.position()).norm()), dphi.max((x.plate.phi - y.plate.phi).abs()))
    })
}

fn torque_range(run: &RedundantRun, joint: usize) -> (f64, f64) {
    run.samples.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), s| (lo.min(s.commanded[joint]), hi.max(s.commanded[joint])))
}

#[test]
fn internal_force_leaves_plate_motion_unchanged() {
    let model = parallel_3rrr();
    let r = reference();
    let br = best_branches(&model, &r.at(0.0).0);
    let start = std::time::Instant::now();
    let base = run_circle_redundant(&model, OPTS, &r, br, GAINS, InternalForce::None, None, 4.0, 0.0).unwrap();
    let lam = Vector3::new(0.8, -0.5, 0.6);
    let inner = run_circle_redundant(&model, OPTS, &r, br, GAINS, InternalForce::Constant(lam), None, 4.0, 0.0).unwrap();
    let pre = run_circle_redundant(&model, OPTS, &r, br, GAINS, InternalForce::Preload { joint: 0, sign: 1.0, min_torque: 0.2 }, None, 4.0, 0.0).unwrap();
    let wall = start.elapsed().as_secs_f64();
    let (dp, dphi) = max_plate_difference(&base, &inner);
    let (dp2, dphi2) = max_plate_difference(&base, &pre);
    let norm_int = inner.samples.iter().zip(&base.samples).fold(0.0f64, |m, (a, b)| {
        m.max(a.commanded.iter().zip(&b.commanded).map(|(x, y)| (x - y) * (x - y)).sum::<f64>().sqrt())
    });
    let (lo0, hi0) = torque_range(&base, 0);
    let (lo1, hi1) = torque_range(&pre, 0);
    println!(
        "3-RRR 6 actuators, circle 4 s (3 runs, wall {wall:.2} s): min-norm tracking max {:.3e} m, closure max {:.2e} m; \
         |W(τ_mn + Nλ) − w| max {:.1e}; |Nλ| up to {norm_int:.3} N·m; plate difference with constant λ {dp:.3e} m / {dphi:.3e} rad, \
         with preload {dp2:.3e} m / {dphi2:.3e} rad; τ_θ0 min-norm ∈ [{lo0:.4}, {hi0:.4}] N·m, preloaded ∈ [{lo1:.4}, {hi1:.4}] N·m",
        base.max_tracking, base.max_closure, inner.max_wrench_residual.max(pre.max_wrench_residual)
    );
    assert!(inner.max_wrench_residual < 1e-12 && pre.max_wrench_residual < 1e-12);
    assert!(norm_int > 0.5, "internal term too small to prove anything");
    assert!(dp <= 1e-4 && dp2 <= 1e-4, "plate moved differently: {dp} / {dp2} m");
    assert!(dphi * model.char_length() <= 1e-4 && dphi2 * model.char_length() <= 1e-4);
    assert!(lo0 < 0.0 && hi0 > 0.0, "min-norm torque at θ0 should change sign on this task");
    assert!(lo1 >= 0.2 - 1e-12, "preload kept θ0 torque ≥ 0.2 N·m");
    assert!(base.max_tracking <= 1e-3);
}

#[test]
fn preload_removes_the_backlash_band_from_tracking() {
    let model = parallel_3rrr();
    let r = reference();
    let br = best_branches(&model, &r.at(0.0).0);
    let band = 0.01;
    let bl = Backlash { joint: 0, band, stiffness: 200.0, damping: 0.45, motor_inertia: 1e-3, substeps: 10 };
    let rigid = Backlash { band: 0.0, ..bl };
    let settle = 1.0;
    let dur = 5.0;
    let pre = InternalForce::Preload { joint: 0, sign: 1.0, min_torque: 0.2 };
    let ideal = run_circle_redundant(&model, OPTS, &r, br, GAINS, InternalForce::None, Some(rigid), dur, settle).unwrap();
    let loose = run_circle_redundant(&model, OPTS, &r, br, GAINS, InternalForce::None, Some(bl), dur, settle).unwrap();
    let loaded = run_circle_redundant(&model, OPTS, &r, br, GAINS, pre, Some(bl), dur, settle).unwrap();
    for (name, run) in [("no backlash", &ideal), ("backlash ±b, min-norm", &loose), ("backlash ±b, preload", &loaded)] {
        println!(
            "{name}: tracking max {:.3e} m / {:.3e} rad, sign changes of τ_θ0 {}, ticks teeth apart {}, closure {:.2e} m",
            run.max_tracking, run.max_tracking_phi, run.sign_changes, run.ticks_apart, run.max_closure
        );
    }
    let (dp_loose, _) = max_plate_difference(&ideal, &loose);
    let (dp_loaded, _) = max_plate_difference(&ideal, &loaded);
    println!("band b = {band} rad (L1·b = {:.1e} m): |p − p_rigid| max {dp_loose:.3e} m without preload, {dp_loaded:.3e} m with", 0.2 * band);
    // Without preload the torque at θ0 reverses, the teeth separate and the
    // band shows: tracking error ×3 the rigid transmission's.
    assert!(loose.sign_changes >= 4 && loose.ticks_apart > 100);
    let band_excess = loose.max_tracking - ideal.max_tracking;
    assert!(band_excess > 1.0e-5 && loose.max_tracking > 2.0 * ideal.max_tracking, "band does not show: {band_excess}");
    // With preload the teeth never separate and the band is gone.
    assert_eq!(loaded.sign_changes, 0);
    assert_eq!(loaded.ticks_apart, 0);
    assert!(loaded.samples.iter().all(|s| s.commanded[0] >= 0.2 - 1e-12 && s.applied[0] > 0.0));
    assert!(loaded.max_tracking - ideal.max_tracking <= 0.05 * band_excess, "preloaded excess {}", loaded.max_tracking - ideal.max_tracking);
    assert!(dp_loaded <= 0.1 * dp_loose);
}

/// Wires to the side midpoints of the body (top pair, bottom pair): every
/// attachment in front of its wire (rᵢ·uᵢ > 0), so the fixed-tension stiffness
/// is positive definite in all three directions (the crossed builtin is
/// rotationally unstable at fixed tensions: K_φφ < 0).
fn side_midpoint_body() -> WireMechanism {
    let (a, h) = (0.5, 0.05);
    let wires = vec![
        Wire { anchor: Vector2::new(-a, a), attachment: Vector2::new(0.0, h) },
        Wire { anchor: Vector2::new(a, a), attachment: Vector2::new(0.0, h) },
        Wire { anchor: Vector2::new(a, -a), attachment: Vector2::new(0.0, -h) },
        Wire { anchor: Vector2::new(-a, -a), attachment: Vector2::new(0.0, -h) },
    ];
    WireMechanism::new(wires, 1.0, 1.667e-3, Vector2::new(0.0, -9.81), 5.0, 100.0).unwrap()
}

fn stiffness_study(name: &str, model: &WireMechanism, pose: &PlanarPose, hold_rotation: bool) {
    let (t_min, _) = model.tension_bounds();
    let dofs = if hold_rotation { 2 } else { 3 };
    let mut prev: Option<Matrix3<f64>> = None;
    for t0 in [10.0, 20.0, 40.0] {
        let t = model.static_tensions(pose, TensionObjective::Pretension(t0)).unwrap().t;
        assert!(t.iter().all(|&x| x >= t_min), "commanded tension below t_min: {t:?}");
        let k = model.stiffness(pose, &t).unwrap();
        // Damping critical for the softest translation / the rotation (shapes
        // the settling only; the equilibrium does not depend on it).
        let kt = k.fixed_view::<2, 2>(0, 0).symmetric_eigenvalues().min();
        let opts = PushOptions {
            force: 0.2,
            moment: 2e-3,
            dt: 1e-3,
            settle_time: 3.0,
            linear_damping: 2.0 * (kt / model.mass()).sqrt(),
            angular_damping: if hold_rotation { 0.0 } else { 2.0 * (k[(2, 2)].abs() / model.inertia()).sqrt() },
            hold_rotation,
        };
        let m = measure_wire_stiffness(model, pose, &t, opts).unwrap();
        let ka = k.view((0, 0), (dofs, dofs)).into_owned();
        let km = m.k.view((0, 0), (dofs, dofs)).into_owned();
        let rel = (&km - &ka).norm() / ka.norm();
        let diag_rel = (0..dofs).map(|i| ((km[(i, i)] - ka[(i, i)]) / ka[(i, i)]).abs()).fold(0.0, f64::max);
        println!(
            "{name} t0 = {t0} N (tensions {:.2?} N): K_analytic diag {:.4?}, K_measured diag {:.4?}, |ΔK|/|K| = {rel:.2e}, max diag rel {diag_rel:.2e}; push displacement ≤ {:.2e}, final speed {:.1e}, min applied tension {:.2} N",
            t,
            (0..dofs).map(|i| ka[(i, i)]).collect::<Vec<_>>(),
            (0..dofs).map(|i| km[(i, i)]).collect::<Vec<_>>(),
            m.max_displacement,
            m.max_final_speed,
            m.min_applied_tension
        );
        assert!(rel <= 0.10 && diag_rel <= 0.10, "{name}: measured vs analytic {rel} / {diag_rel}");
        assert!(m.min_applied_tension >= t_min, "no wire pushes, none slack");
        assert!(m.max_final_speed < 1e-6, "not settled: {}", m.max_final_speed);
        if let Some(p) = prev {
            let dk = &km - p.view((0, 0), (dofs, dofs));
            let rise = dk.symmetric_eigenvalues().min();
            assert!(rise > 0.0, "{name}: measured stiffness did not rise with pretension (min eigenvalue of ΔK {rise})");
        }
        prev = Some(m.k);
    }
}

#[test]
fn measured_wire_stiffness_rises_with_pretension_and_matches_analytic() {
    let pose = PlanarPose::new(0.04, -0.02, 0.03);
    // Builtin crossed wires: translation block (rotation held by the engine).
    stiffness_study("wire_planar_4, rotation held", &wire_planar_4(), &pose, true);
    // Side-midpoint wires: the full 3 × 3 stiffness.
    stiffness_study("side-midpoint body, full", &side_midpoint_body(), &pose, false);
}

#[test]
fn wire_pretension_leaves_body_motion_unchanged() {
    // The wire body's internal force is the pretension λ n (W n = 0): the
    // figure-eight closed loop at two pretension levels moves the body the same.
    use sim::wire::{run_figure_eight, FigureEight, WireGains};
    let model = wire_planar_4();
    let (t_min, _) = model.tension_bounds();
    let r = FigureEight { centre: Vector2::zeros(), a: 0.10, b: 0.05, omega: 2.0 * std::f64::consts::PI / 4.0, phi: 0.0 };
    let run = |t0: f64| run_figure_eight(&model, &r, WireGains { kp: 400.0, kd: 40.0, objective: TensionObjective::Pretension(t0) }, 1e-3, 8.0).unwrap();
    let (lo, hi) = (run(10.0), run(40.0));
    let mut dp: f64 = 0.0;
    let mut dphi: f64 = 0.0;
    let mut dt_min = f64::INFINITY;
    for (a, b) in lo.samples.iter().zip(&hi.samples) {
        dp = dp.max((a.pose.position() - b.pose.position()).norm());
        dphi = dphi.max((a.pose.phi - b.pose.phi).abs());
        let mean = |t: &[f64]| t.iter().sum::<f64>() / t.len() as f64;
        dt_min = dt_min.min(mean(&b.commanded) - mean(&a.commanded));
        for s in [a, b] {
            assert!(s.commanded.iter().all(|&t| t >= t_min), "commanded below t_min at {}", s.t);
            assert!(s.applied.iter().all(|&t| t >= 0.0), "a wire pushed");
        }
    }
    println!(
        "wire figure-eight 8 s, pretension 10 N vs 40 N: mean tension higher by ≥ {dt_min:.2} N, body difference {dp:.3e} m / {dphi:.3e} rad; \
         tracking {:.3e} / {:.3e} m; min commanded {:.3} / {:.3} N",
        lo.max_tracking, hi.max_tracking, lo.min_commanded, hi.min_commanded
    );
    assert!(dt_min > 10.0, "the two runs do not differ in pretension");
    assert!(dp <= 1e-4 && dphi * 0.05 <= 1e-4, "body moved differently: {dp} m / {dphi} rad");
}
