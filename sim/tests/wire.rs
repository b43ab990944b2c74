//! §7.3 wire body twin: unilateral tensions, figure-eight tracking, refusal.

use mechanics::parallel::PlanarPose;
use mechanics::wire::{wire_planar_4, TensionObjective};
use nalgebra::{Vector2, Vector3};
use sim::wire::{check_reference, run_figure_eight, FigureEight, WireGains, WireWorld};

fn eight(centre: Vector2<f64>) -> FigureEight {
    FigureEight { centre, a: 0.10, b: 0.05, omega: 2.0 * std::f64::consts::PI / 4.0, phi: 0.0 }
}

#[test]
fn static_tensions_hold_the_body() {
    let model = wire_planar_4();
    let pose = PlanarPose::new(0.05, -0.03, 0.02);
    let mut w = WireWorld::new(&model, 1e-3, &pose, &Vector3::zeros()).unwrap();
    let t = model.static_tensions(&pose, TensionObjective::Pretension(20.0)).unwrap();
    for _ in 0..100 {
        w.step(&t.t).unwrap();
    }
    // Zero-order hold of exactly balancing forces: the body barely moves in 0.1 s.
    let p = w.pose();
    assert!((p.position() - pose.position()).norm() < 1e-6, "{p:?}");
    assert!((p.phi - pose.phi).abs() < 1e-5);
    // A pushing command is clamped to zero.
    w.step(&[-5.0, 10.0, 10.0, 10.0]).unwrap();
    assert_eq!(w.applied_tensions()[0], 0.0);
    let lengths = w.wire_lengths();
    let model_l = model.wire_lengths(&w.pose());
    for i in 0..4 {
        assert!((lengths[i] - model_l[i]).abs() < 1e-12);
    }
}

#[test]
fn figure_eight_closed_loop() {
    let model = wire_planar_4();
    let (t_min, _) = model.tension_bounds();
    let gains = WireGains { kp: 400.0, kd: 40.0, objective: TensionObjective::Pretension(20.0) };
    let start = std::time::Instant::now();
    let run = run_figure_eight(&model, &eight(Vector2::zeros()), gains, 1e-3, 8.0).unwrap();
    let wall = start.elapsed().as_secs_f64();
    println!(
        "wire figure-eight (dt 1 ms, 8 s): tracking max {:.3e} m / {:.3e} rad, min commanded tension {:.4} N (t_min {t_min} N), \
         min applied {:.4} N, out of plane {:.1e} m / {:.1e} rad, wall {wall:.3} s",
        run.max_tracking, run.max_tracking_phi, run.min_commanded, run.min_applied, run.max_out_of_plane.0, run.max_out_of_plane.1
    );
    assert_eq!(run.samples.len(), 8000);
    for s in &run.samples {
        for i in 0..4 {
            assert!(s.commanded[i] >= t_min, "t = {}: commanded {} < t_min", s.t, s.commanded[i]);
            assert!(s.applied[i] >= 0.0, "a wire pushed");
            assert!(s.lengths[i] > 0.0);
        }
    }
    assert!(run.max_tracking <= 1e-3, "tracking {}", run.max_tracking);
    assert!(run.max_out_of_plane.0 < 1e-12 && run.max_out_of_plane.1 < 1e-12);
}

#[test]
fn infeasible_reference_is_refused_before_the_run() {
    let model = wire_planar_4();
    let r = eight(Vector2::new(0.40, 0.38));
    // First infeasible tick, found independently.
    let dt = 1e-3;
    let first = (0..=8000)
        .map(|k| k as f64 * dt)
        .find(|&t| {
            let (p, _, a) = r.at(t);
            let w = model.gravity_wrench() - Vector3::new(model.mass() * a[0], model.mass() * a[1], model.inertia() * a[2]);
            !model.is_wrench_feasible(&p, &w)
        })
        .expect("this reference leaves the workspace");
    let err = check_reference(&model, &r, dt, 8.0).unwrap_err();
    let msg = err.to_string();
    println!("refused: {msg}");
    assert!(msg.contains(&r.at(first).0.to_string()), "{msg}");
    assert!(msg.contains("outside the wrench-feasible workspace"));
    let gains = WireGains { kp: 400.0, kd: 40.0, objective: TensionObjective::Pretension(20.0) };
    assert_eq!(run_figure_eight(&model, &r, gains, dt, 8.0).unwrap_err(), err);
}
