//! §7.1 3-RRR twin: built at a pose, it matches the IK and closes its loops
//! (the circle loop on it: tests/chapter7_loops.rs).

use mechanics::parallel::{parallel_3rrr, PlanarPose};
use nalgebra::Vector3;
use sim::parallel::{ParallelOptions, ParallelWorld};


#[test]
fn builds_at_pose_and_matches_ik() {
    let model = parallel_3rrr();
    let pose = PlanarPose::new(0.01, -0.02, 0.05);
    let br = model.most_dexterous_branches(&pose).unwrap();
    let w = ParallelWorld::new(&model, ParallelOptions::default(), &pose, &Vector3::zeros(), br).unwrap();
    let th = model.ik(&pose, br).unwrap();
    let p = w.plate_pose();
    assert!((p.position() - pose.position()).norm() < 1e-12, "{p:?}");
    assert!((p.phi - pose.phi).abs() < 1e-12);
    for (a, b) in w.active_angles().iter().zip(th) {
        assert!((a - b).abs() < 1e-12);
    }
    assert!(w.closure_error() < 1e-12, "{}", w.closure_error());
    let d = w.draw_state();
    for i in 0..3 {
        assert!((d.distal_tips[i] - d.plate_joints[i]).norm() < 1e-12);
    }
}
