//! §7.1 3-RRR twin: loop closure, circle tracking, FK agreement, speed.

use mechanics::parallel::{parallel_3rrr, Branches, PlanarPose};
use nalgebra::{Vector2, Vector3};
use sim::parallel::{run_circle, CircleReference, Feedforward, ParallelGains, ParallelOptions, ParallelWorld};

fn best_branches(model: &mechanics::parallel::Parallel3Rrr, pose: &PlanarPose) -> Branches {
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

#[test]
fn builds_at_pose_and_matches_ik() {
    let model = parallel_3rrr();
    let pose = PlanarPose::new(0.01, -0.02, 0.05);
    let br = best_branches(&model, &pose);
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

#[test]
fn circle_tracking_closed_loop() {
    let model = parallel_3rrr();
    let r = reference();
    let br = best_branches(&model, &r.at(0.0).0);
    let opts = ParallelOptions { dt: 1e-3, substeps: 2 };
    for (ff, name) in [(Feedforward::InverseDynamics, "computed torque"), (Feedforward::None, "IK + PD")] {
        let gains = ParallelGains { kp: 150.0, kd: 3.0, feedforward: ff };
        let run = run_circle(&model, opts, &r, br, gains, 10.0).unwrap();
        println!(
            "3-RRR {name} (dt {} s, {} substeps, 10 s): closure max {:.3e} m, tracking max {:.3e} m / {:.3e} rad, \
             |p − FK(θ_meas)| max {:.3e} m, out of plane {:.1e} m / {:.1e} rad, wall {:.3} s → {:.1}× real time",
            opts.dt,
            opts.substeps,
            run.max_closure,
            run.max_tracking,
            run.max_tracking_phi,
            run.max_fk_gap,
            run.max_out_of_plane.0,
            run.max_out_of_plane.1,
            run.wall_s,
            10.0 / run.wall_s
        );
        assert_eq!(run.samples.len(), 10_000);
        assert!(run.max_closure <= 1e-5, "closure drift {}", run.max_closure);
        assert!(run.max_fk_gap <= 1e-4, "FK gap {}", run.max_fk_gap);
        assert!(run.max_out_of_plane.0 < 1e-9 && run.max_out_of_plane.1 < 1e-9);
        if ff == Feedforward::InverseDynamics {
            assert!(run.max_tracking <= 1e-3, "tracking {}", run.max_tracking);
        }
    }
}

#[test]
fn substep_study() {
    // Reported, not asserted: closure drift vs substeps at 1 ms.
    let model = parallel_3rrr();
    let r = reference();
    let br = best_branches(&model, &r.at(0.0).0);
    for substeps in [1, 2, 4] {
        let gains = ParallelGains { kp: 150.0, kd: 3.0, feedforward: Feedforward::InverseDynamics };
        let run = run_circle(&model, ParallelOptions { dt: 1e-3, substeps }, &r, br, gains, 2.0).unwrap();
        println!("substeps {substeps}: closure max {:.3e} m, tracking {:.3e} m, wall {:.3} s / 2 s", run.max_closure, run.max_tracking, run.wall_s);
    }
}

#[test]
fn vertical_plane_computed_torque() {
    // Same mechanism in a vertical plane (gravity −y): the closed-chain inverse
    // dynamics carries the gravity load, PD only corrects.
    let model = mechanics::parallel::Parallel3RrrBuilder::new().gravity(Vector2::new(0.0, -9.81)).build().unwrap();
    let r = reference();
    let br = best_branches(&model, &r.at(0.0).0);
    let gains = ParallelGains { kp: 150.0, kd: 3.0, feedforward: Feedforward::InverseDynamics };
    let run = run_circle(&model, ParallelOptions::default(), &r, br, gains, 4.0).unwrap();
    println!(
        "3-RRR vertical plane, computed torque (4 s): closure {:.3e} m, tracking {:.3e} m, FK gap {:.3e} m",
        run.max_closure, run.max_tracking, run.max_fk_gap
    );
    assert!(run.max_closure <= 1e-5 && run.max_tracking <= 1e-3 && run.max_fk_gap <= 1e-4);
}
