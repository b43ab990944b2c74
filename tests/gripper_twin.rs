//! §7.2 two-finger hand, physics twin in closed loop (issue 8, hand part):
//! the object is closed on, squeezed, lifted 5 cm and held for 5 s with slip
//! ≤ 1 mm; every measured contact force lies in its friction cone; the
//! analytic grasp forces predict the measured ones within 10 %; a wrench
//! beyond the cones is infeasible for the solver and makes the object slip in
//! the sim; runs are deterministic.
//!
//! Metrics (see `scenes::loops::gripper::GripperRun`): slip = max over the contacts of the
//! displacement of the object's material point at the contact relative to the
//! fingertip centre; cone margin = μ f_n − |f_t| of the measured force (impulses /
//! dt); prediction error = |f_meas − f_pred| / |f_pred| per contact and tick,
//! f_pred the exact grasp-force solution for the tick's measured grasp and
//! wrench (equal to `clarabel`'s to 5e-8 N, mechanics/tests/hand_control.rs).

use mechanics::hand::{two_finger_hand, HandError};
use nalgebra::Vector2;
use scenes::loops::gripper::{run_lift, ExternalLoad, GripperGains, GripperPhase, GripperRun, LiftPlan};
use sim::gripper::GripperOptions;

fn lift(load: Option<ExternalLoad>, plan: &LiftPlan) -> GripperRun {
    let ideal = scenes::hardware::Hardware::default().build(std::path::Path::new("test"), 4).unwrap();
    run_lift(&two_finger_hand(), GripperOptions::default(), plan, GripperGains::default(), load, &ideal).unwrap()
}

fn hold_samples(run: &GripperRun) -> impl Iterator<Item = &scenes::loops::gripper::GripperSample> {
    run.samples.iter().filter(|s| s.phase == GripperPhase::Hold)
}

#[test]
fn object_lifted_and_held_5s_with_slip_below_1mm_hand() {
    let plan = LiftPlan::default();
    let run = lift(None, &plan);
    let held = hold_samples(&run).count() as f64 * GripperOptions::default().dt;
    let top: Vec<f64> = hold_samples(&run).map(|s| s.object.y).collect();
    let drift = top.iter().fold(0.0f64, |a, y| a.max((y - top[0]).abs()));
    eprintln!(
        "lift {:.2} mm, hold {held:.2} s: slip during hold {:.3e} m (lift + hold {:.3e} m), sliding during hold {:.3e} m (lift + hold {:.3e} m), height drift {drift:.2e} m, tracking {:.2e} m, out of plane {:?}",
        run.lift * 1e3,
        run.max_slip_hold,
        run.max_slip,
        run.max_sliding_hold,
        run.max_sliding,
        run.max_tracking,
        run.max_out_of_plane
    );
    assert!(run.lift > 0.049 && run.lift < 0.051, "lift {} m", run.lift);
    assert!(held >= 5.0, "held {held} s");
    assert!(run.max_slip_hold <= 1e-3, "slip during the hold {} m", run.max_slip_hold);
    assert!(run.max_sliding_hold <= 1e-3, "sliding during the hold {} m", run.max_sliding_hold);
    // Sliding at the contacts over the whole lift and hold (rolling excluded).
    assert!(run.max_sliding <= 1e-3, "sliding during lift + hold {} m", run.max_sliding);
    assert!(drift <= 1e-3, "object height drift {drift} m");
    assert!(run.max_out_of_plane.0 < 1e-9);
    assert_eq!(run.infeasible_ticks, 0);
}

#[test]
fn measured_contact_forces_inside_friction_cones_hand() {
    let run = lift(None, &LiftPlan::default());
    let mu = two_finger_hand().mu;
    // Tolerance: 1e-9 N (round-off of impulse / dt); every hold tick, both contacts.
    let mut n = 0;
    for s in hold_samples(&run) {
        for k in 0..2 {
            let (fnk, ftk) = (s.measured_normal[k], s.measured_tangential[k]);
            assert!(fnk > 0.0 && ftk.abs() <= mu * fnk + 1e-9, "t = {}: contact {k} f_n {fnk} f_t {ftk}", s.t);
            n += 1;
        }
    }
    eprintln!("{n} hold readings in the cones; smallest margin μ f_n − |f_t| = {:.4} N, smallest f_n {:.4} N", run.min_cone_margin, run.min_normal_hold);
    assert!(run.min_cone_margin > 0.0);
}

#[test]
fn grasp_forces_predict_measured_within_10_percent_hand() {
    let plan = LiftPlan::default();
    let run = lift(None, &plan);
    eprintln!("max |f_meas − f_pred| / |f_pred| over the hold: {:.3e}", run.max_prediction_error);
    assert!(run.max_prediction_error <= 0.10, "{}", run.max_prediction_error);
    // The clarabel solver on the last measured grasp predicts the last measured forces too.
    let mut model = two_finger_hand();
    model.min_normal_force = plan.squeeze_force;
    let s = run.samples.last().unwrap();
    let g = model.grasp_from_tips(s.object.position(), &s.tips, s.q);
    let pred = model.grasp_forces(&g, &model.gravity_wrench()).unwrap();
    for k in 0..2 {
        let p = Vector2::new(pred.forces[2 * k], pred.forces[2 * k + 1]);
        let err = (s.measured[k] - p).norm() / p.norm();
        eprintln!("contact {k}: measured {:?} N, clarabel {:?} N, error {err:.3e}", s.measured[k].as_slice(), p.as_slice());
        assert!(err <= 0.10);
    }
}

#[test]
fn wrench_beyond_cones_is_infeasible_and_object_slips_hand() {
    // A 40 N downward pull from 1 s into the hold: beyond 2 μ f_max = 32 N. The
    // controller knows it, the solver refuses it, the fingers apply best-effort
    // forces (f_n ≤ f_max, in the cones) and the object slips out.
    let mut plan = LiftPlan::default();
    let onset = plan.hold_start() + 1.0;
    plan.hold_time = 1.05;
    let load = ExternalLoad { start: onset, force: Vector2::new(0.0, -40.0), known: true };
    let run = lift(Some(load), &plan);
    let (t, err) = run.first_infeasible.clone().expect("the solver refuses the pulled wrench");
    assert!(matches!(err, HandError::Infeasible { .. }), "{err}");
    assert!((t - onset).abs() < 1e-9, "first infeasible at {t} s, load at {onset} s");
    // clarabel agrees on the grasp of that tick.
    let mut model = two_finger_hand();
    model.min_normal_force = plan.squeeze_force;
    let before = run.samples.iter().rev().find(|s| s.t <= t + 1e-9).unwrap();
    let g = model.grasp_from_tips(before.object.position(), &before.tips, before.q);
    let HandError::Infeasible { wrench, .. } = err else { unreachable!() };
    let w = nalgebra::Vector3::from(wrench);
    assert!(matches!(model.grasp_forces(&g, &w), Err(HandError::Infeasible { .. })));
    let at_onset = run.samples.iter().rev().find(|s| s.t <= onset + 1e-9).unwrap();
    let end = run.samples.last().unwrap();
    let (slip_before, slip_end) = (at_onset.slip, end.slip);
    // Sliding at the contacts after the onset, and the object's drop relative to the fingertips.
    let sliding_after = end.sliding - at_onset.sliding;
    let mid = |s: &scenes::loops::gripper::GripperSample| s.object.position() - 0.5 * (s.tips[0] + s.tips[1]);
    let drop = (mid(at_onset) - mid(end)).y;
    let cones_ok = run.samples.iter().filter(|s| !s.feasible).all(|s| {
        (0..2).all(|k| s.measured_tangential[k].abs() <= 0.8 * s.measured_normal[k] + 1e-6)
    });
    eprintln!(
        "infeasible: {err}\n  {} ticks; in the 50 ms after the pull: sliding {sliding_after:.3e} m, object drop relative to the fingertips {drop:.3e} m (slip measure {slip_before:.2e} → {slip_end:.2e} m); measured forces stay in the cones: {cones_ok}",
        run.infeasible_ticks
    );
    assert!(run.infeasible_ticks >= 45);
    // Slipping out: over 5 mm of sliding, and the object's drop against the
    // fingertips four times the 1 mm slip bound of a held grasp (the drop is
    // 4.7 mm by the default Euler step, 5.3 mm by rapier's implicit-Coriolis one).
    assert!(sliding_after > 5e-3 && drop > 4e-3, "sliding {sliding_after} m, drop {drop} m");
    assert!(cones_ok);
}

#[test]
fn hand_run_is_deterministic_hand() {
    let plan = LiftPlan { hold_time: 0.5, ..LiftPlan::default() };
    let (a, b) = (lift(None, &plan), lift(None, &plan));
    // Bit-identical logs (Debug text compares NaN entries too, which == would not).
    assert_eq!(format!("{:?}", a.samples), format!("{:?}", b.samples));
    assert_eq!(a.samples.len(), 3100);
}

#[test]
fn hand_catalog_scene_passes_its_checks_and_is_deterministic_hand() {
    use scenes::catalog::AnyScene;
    use scenes::runner::FrameRenderer;
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/catalog/hand_two_finger_lift.toml");
    let AnyScene::Gripper(scene) = AnyScene::load(&path).unwrap() else { panic!("not a hand scene") };
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let s = scenes::gripper::run_gripper(&scene, a.path(), false, &mut FrameRenderer::default(), &mut |_| {}).unwrap();
    eprintln!("hand scene: {:?}", s.metrics);
    assert!(s.passed, "{:?}", s.checks);
    assert_eq!(s.checks.len(), 4);
    scenes::gripper::run_gripper(&scene, b.path(), false, &mut FrameRenderer::default(), &mut |_| {}).unwrap();
    let read = |d: &std::path::Path, f: &str| std::fs::read(d.join("hand_two_finger_lift").join(f)).unwrap();
    assert_eq!(read(a.path(), "summary.json"), read(b.path(), "summary.json"));
    assert_eq!(read(a.path(), "log.csv"), read(b.path(), "log.csv"));
    for p in ["contact_forces.png", "contact_forces.svg", "slip.png", "slip.svg"] {
        assert!(a.path().join("hand_two_finger_lift/plots").join(p).is_file(), "{p}");
    }
}

#[test]
fn hand_scene_with_a_bad_field_is_refused_naming_it_hand() {
    let dir = tempfile::tempdir().unwrap();
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/catalog/hand_two_finger_lift.toml");
    let text = std::fs::read_to_string(&path).unwrap().replace("lift_time = 1.5", "lift_time = -1.5");
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, text).unwrap();
    let err = scenes::catalog::AnyScene::load(&bad).unwrap_err().to_string();
    assert!(err.contains("task.lift_time"), "{err}");
}

/// The finger joints' chain is in the loop: ideal parts apply the law's
/// torques unchanged; 4096 × 4 encoders and a 12-bit D/A on ±0.2 N·m put every
/// applied torque on the D/A grid, change the run, and the object is still
/// lifted and held with slip below 1 mm.
#[test]
fn hardware_chain_on_the_finger_joints_quantises_what_the_gripper_law_applies_hand() {
    use scenes::hardware::{DacSpec, EncoderSpec, Hardware};
    let plan = LiftPlan::default();
    let ideal = lift(None, &plan);
    assert!(ideal.samples.iter().all(|s| s.applied == s.tau), "ideal drivers apply the law's torques");
    let coarse = Hardware {
        driver: None,
        dac: Some(DacSpec { bits: 12, range: vec![0.2] }),
        encoder: Some(EncoderSpec { pulses_per_rev: 4096, decoding: 4, gear_ratio: None, velocity: "difference".into() }),
    };
    let chain = coarse.build(std::path::Path::new("test"), 4).unwrap();
    let run = run_lift(&two_finger_hand(), GripperOptions::default(), &plan, GripperGains::default(), None, &chain).unwrap();
    let lsb = 0.2 / 2048.0;
    let off_grid = run.samples.iter().flat_map(|s| s.applied.iter().map(move |t| ((t / lsb) - (t / lsb).round()).abs())).fold(0.0, f64::max);
    let changed = run.samples.iter().filter(|s| s.applied != s.tau).count();
    println!(
        "gripper, 4096×4 encoders + 12-bit D/A: lift {:.4} m (ideal {:.4} m), slip in hold {:.2e} m (ideal {:.2e} m), {changed} of {} ticks' torques changed by the D/A, off the grid ≤ {off_grid:.1e} steps",
        run.lift, ideal.lift, run.max_slip_hold, ideal.max_slip_hold, run.samples.len()
    );
    assert!(off_grid < 1e-9 && changed > run.samples.len() / 2);
    assert_ne!(run.lift, ideal.lift, "the chain changed nothing");
    assert!(run.lift > 0.049 && run.max_slip_hold < 1e-3, "lift {} slip {}", run.lift, run.max_slip_hold);
    // The wrong number of joints is refused by name.
    let three = Hardware::default().build(std::path::Path::new("test"), 3).unwrap();
    let e = run_lift(&two_finger_hand(), GripperOptions::default(), &plan, GripperGains::default(), None, &three).unwrap_err();
    assert!(e.to_string().contains("two per finger"), "{e}");
}
