//! Environment objects (issue 5 item 4): static and dynamic objects declared
//! by shape + pose + material rest where their geometry says and slide by
//! Coulomb's law: objects dropped on a table settle at their half-heights,
//! a box on a 30° slope sticks for μ > tan 30°, slides at g sin α without
//! friction and with a = g (sin α − μ_eff cos α) otherwise, μ_eff within
//! 10 % of μ (rapier's sliding friction measures 6.4 % low). Speculative
//! contacts catch every approach up to `sim::MAX_APPROACH_SPEED` and give
//! rows to no pair farther apart than that speed allows in one step.

#[path = "common/puma.rs"]
#[allow(dead_code)]
mod puma;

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

/// Deepest penetration \[m\] of a ball (radius 5 cm) dropped from `height`
/// \[m\] (lowest point above the table top) onto a static table, over 1 s.
fn deepest_penetration(height: f64) -> f64 {
    let mut w = world();
    let mat = Material { friction: 0.5, restitution: 0.0 };
    w.add_static(&Isometry3::translation(3.0, 0.0, -0.05), &Geometry::Box { size: Vector3::new(1.0, 1.0, 0.1) }, mat).unwrap();
    let id = w.add_dynamic(&Isometry3::translation(3.0, 0.0, 0.05 + height), &Geometry::Sphere { radius: 0.05 }, 1.0, mat).unwrap();
    let mut deepest = 0.0f64;
    for _ in 0..1000 {
        w.step(&[0.0; 6]).unwrap();
        deepest = deepest.max(0.05 - w.object_pose(id).translation.vector.z);
    }
    deepest
}

#[test]
fn speculative_contacts_catch_approaches_up_to_the_bound() {
    // Impact speed √(2 g h); eight drop heights per speed spread the ball's
    // last contact-free step over one step's travel (v·dt).
    let g = 9.81;
    let deepest = |v: f64| -> f64 {
        (0..8).map(|k| deepest_penetration(v * v / (2.0 * g) + k as f64 * v * 1e-3 / 8.0)).fold(0.0, f64::max)
    };
    let (slow, fast) = (0.9 * sim::MAX_APPROACH_SPEED, 1.6 * sim::MAX_APPROACH_SPEED);
    let (d_slow, d_fast) = (deepest(slow), deepest(fast));
    eprintln!("ball onto a table at {slow} m/s: deepest penetration {d_slow:.2e} m; at {fast} m/s: {d_fast:.2e} m (one step's overshoot ≤ {:.1e} m)", (fast - sim::MAX_APPROACH_SPEED) * 1e-3);
    // Caught before touching: no deeper than a ball resting under its weight.
    let resting = deepest_penetration(0.0);
    assert!(d_slow <= resting + 1e-6, "{slow} m/s sank {d_slow} m (resting {resting} m)");
    // Beyond the bound the ball is caught a step late at some phase.
    assert!(d_fast > 1e-3, "{fast} m/s sank only {d_fast} m");
}

#[test]
fn links_farther_than_one_steps_approach_get_no_contact_rows() {
    // The Puma pushing a wall with its ball hand: three link capsules are 1 cm
    // from the wall, farther than MAX_APPROACH_SPEED · dt = 5 mm.
    let mut p = puma::puma_ct(true);
    for _ in 0..400 {
        p.tick();
    }
    let reach = sim::MAX_APPROACH_SPEED * p.rig.world.dt();
    let w = p.rig.world.physics();
    let (mut gaps, mut rows) = (Vec::new(), 0);
    for pair in w.narrow_phase.contact_pairs() {
        let (c1, c2) = (&w.colliders[pair.collider1], &w.colliders[pair.collider2]);
        gaps.push(rapier3d_f64::parry::query::distance(c1.position(), c1.shape(), c2.position(), c2.shape()).unwrap().distance);
        for m in pair.manifolds() {
            rows += m.data.solver_contacts.len();
            for c in &m.data.solver_contacts {
                assert!(c.dist < reach, "solver contact at {} m", c.dist);
            }
        }
    }
    gaps.sort_by(f64::total_cmp);
    eprintln!("wall push: {} contact pairs, gaps {gaps:.4?} m, {rows} solver contacts", gaps.len());
    // The hand touches; the three links the broad phase pairs with the wall are
    // between one step's approach and rapier's default 2 cm away.
    assert!(gaps.len() == 4 && gaps[0] == 0.0, "gaps {gaps:?}");
    assert!(gaps[1..].iter().all(|&d| d > reach && d < 0.02), "gaps {gaps:?}");
    assert_eq!(rows, 1, "only the hand touches the wall");
}
