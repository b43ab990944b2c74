//! §8.3 the wire body's measured stiffness at fixed tensions rises with
//! pretension and matches the analytic K = −∂(W t)/∂x (the redundant 3-RRR
//! loop: tests/chapter7_loops.rs).

use mechanics::parallel::PlanarPose;
use mechanics::wire::{wire_planar_4, TensionObjective, Wire, WireMechanism};
use nalgebra::{Matrix3, Vector2};
use sim::actuation::{measure_wire_stiffness, PushOptions};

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
