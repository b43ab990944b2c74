//! Environment objects (issue 5 item 4): static and dynamic objects declared
//! by shape + pose + material rest where their geometry says and slide by
//! Coulomb's law: objects dropped on a table settle at their half-heights,
//! a box on a 30° slope sticks for μ > tan 30°, slides at g sin α without
//! friction and with a = g (sin α − μ_eff cos α) otherwise, μ_eff within
//! 10 % of μ (rapier's sliding friction measures 6.4 % low).

use mechanics::chain::{builtins, Geometry};
use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use sim::{ArmSpec, ArmWorld, BuildOptions, Material, StepOptions};

/// A world with the Puma 560 (gravity −z) parked at its base; objects go 3 m away.
fn world() -> ArmWorld {
    let b = ArmSpec::from_model(&builtins::puma560(), &BuildOptions::default()).unwrap();
    ArmWorld::new(&b.spec, StepOptions { dt: 1e-3, substeps: 1 }, &[0.0; 6], &[0.0; 6]).unwrap()
}

fn hold_arm(w: &mut ArmWorld, steps: usize) {
    // Joint torques zero: the arm falls where it is, far from the objects.
    for _ in 0..steps {
        w.step(&[0.0; 6]).unwrap();
    }
}

#[test]
fn dropped_objects_rest_on_the_table_at_their_half_heights() {
    let mut w = world();
    let mat = Material { friction: 0.8, restitution: 0.0 };
    w.add_static(&Isometry3::translation(3.0, 0.0, -0.05), &Geometry::Box { size: Vector3::new(1.0, 1.0, 0.1) }, mat).unwrap();
    let shapes = [
        (Geometry::Sphere { radius: 0.05 }, 0.05),
        (Geometry::Cylinder { radius: 0.04, length: 0.12 }, 0.06),
        (Geometry::Box { size: Vector3::new(0.1, 0.08, 0.06) }, 0.03),
        (Geometry::Capsule { radius: 0.03, length: 0.1 }, 0.08),
    ];
    let ids: Vec<_> = shapes
        .iter()
        .enumerate()
        .map(|(k, (g, _))| w.add_dynamic(&Isometry3::translation(2.7 + 0.2 * k as f64, 0.0, 0.2), g, 0.3, mat).unwrap())
        .collect();
    hold_arm(&mut w, 1500);
    for ((g, half_height), id) in shapes.iter().zip(ids) {
        let z = w.object_pose(id).translation.vector.z;
        eprintln!("{g:?}: rests at z = {z:.5} m (half-height {half_height})");
        assert!((z - half_height).abs() < 1e-3, "{g:?} at {z}, expected {half_height}");
    }
}

/// Distance a box slides down a slope of `alpha` \[rad\] in `t` \[s\] (both surfaces μ).
fn slide(alpha: f64, mu: f64, t: f64) -> f64 {
    let mut w = world();
    let mat = Material { friction: mu, restitution: 0.0 };
    let tilt = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), alpha);
    let slope = Isometry3::from_parts(nalgebra::Translation3::new(3.0, 0.0, 0.0), tilt);
    w.add_static(&slope, &Geometry::Box { size: Vector3::new(4.0, 1.0, 0.1) }, mat).unwrap();
    // The box sits on the slope's top face (0.05 + 0.05 along the slope normal).
    let start = slope * Isometry3::translation(0.0, 0.0, 0.1 + 1e-4);
    let id = w.add_dynamic(&start, &Geometry::Box { size: Vector3::new(0.1, 0.1, 0.1) }, 1.0, mat).unwrap();
    let steps = (t / w.dt()).round() as usize;
    hold_arm(&mut w, steps);
    (w.object_pose(id).translation.vector - start.translation.vector).norm()
}

#[test]
fn a_box_on_a_slope_sticks_or_slides_by_coulombs_law() {
    let (alpha, t, g) = (30f64.to_radians(), 0.5, 9.81);
    // Semi-implicit Euler from rest covers ½ a t² (1 + dt/t).
    let accel = |s: f64| 2.0 * s / (t * t) / (1.0 + 1e-3 / t);
    let stuck = slide(alpha, 0.7, t);
    let frictionless = accel(slide(alpha, 0.0, t));
    eprintln!("30° slope: μ = 0.7 (> tan 30°) moved {stuck:.2e} m; μ = 0: a = {frictionless:.4} m/s² (g sin α = {:.4})", g * alpha.sin());
    assert!(stuck < 1e-3, "stuck box moved {stuck} m");
    assert!((frictionless - g * alpha.sin()).abs() < 1e-3 * g, "frictionless a = {frictionless}");
    // Sliding: a = g (sin α − μ_eff cos α). rapier's sliding friction comes out
    // 6.4 % below μ N (the same at 1, 2, 4 and 8 substeps and for μ = 0.1–0.5).
    for mu in [0.2, 0.4] {
        let a = accel(slide(alpha, mu, t));
        let mu_eff = (g * alpha.sin() - a) / (g * alpha.cos());
        eprintln!("  μ = {mu}: a = {a:.4} m/s² (Coulomb {:.4}), effective μ {mu_eff:.4} ({:+.1} %)", g * (alpha.sin() - mu * alpha.cos()), 100.0 * (mu_eff / mu - 1.0));
        assert!((mu_eff / mu - 1.0).abs() < 0.1, "effective μ {mu_eff} for μ = {mu}");
    }
}

#[test]
fn bad_objects_are_refused() {
    let mut w = world();
    let mat = Material { friction: 0.5, restitution: 0.0 };
    let id = Isometry3::identity();
    assert!(w.add_dynamic(&id, &Geometry::Sphere { radius: 0.1 }, -1.0, mat).unwrap_err().to_string().contains("mass"));
    assert!(w.add_static(&id, &Geometry::Sphere { radius: 0.0 }, mat).unwrap_err().to_string().contains("radius"));
    let mesh = Geometry::Mesh { vertices: vec![nalgebra::Point3::origin(); 3], triangles: vec![[0, 1, 2]] };
    assert!(w.add_dynamic(&id, &mesh, 1.0, mat).unwrap_err().to_string().contains("solid shape"));
}
