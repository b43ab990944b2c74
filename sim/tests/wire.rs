//! §7.3 wire body twin: balanced tensions hold the body, a pushing command is
//! clamped (the figure-eight loop on it: tests/chapter7_loops.rs).

use mechanics::parallel::PlanarPose;
use mechanics::wire::{wire_planar_4, TensionObjective};
use nalgebra::Vector3;
use sim::wire::WireWorld;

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
