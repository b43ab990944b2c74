//! §7 catalog scenes run end to end (no frames): the 3-RRR plate tracks its
//! circle with closure drift < 1e-5 m and the measured plate at the analytic
//! FK of the measured angles; the wire body tracks its figure-eight with every
//! tension ≥ t_min; summaries are deterministic; infeasible input is refused.

use std::path::Path;

use scenes::chapter7::{run_chapter7, Chapter7Scene};
use scenes::runner::FrameRenderer;

fn catalog(name: &str) -> Chapter7Scene {
    Chapter7Scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/catalog").join(name)).unwrap()
}

fn run(scene: &Chapter7Scene, out: &Path) -> scenes::chapter7::Chapter7Summary {
    run_chapter7(scene, out, false, &mut FrameRenderer::default()).unwrap()
}

#[test]
fn parallel_3rrr_circle_scene_passes_and_is_deterministic() {
    let scene = catalog("parallel_3rrr_circle.toml");
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let s = run(&scene, a.path());
    eprintln!("3-RRR: {:?}", s.metrics);
    assert!(s.passed, "{:?}", s.checks);
    assert!(s.metrics["max_closure_drift_m"] <= 1e-5);
    assert!(s.metrics["max_fk_gap_m"] <= 1e-4);
    run(&scene, b.path());
    let read = |d: &Path, f: &str| std::fs::read(d.join("parallel_3rrr_circle").join(f)).unwrap();
    assert_eq!(read(a.path(), "summary.json"), read(b.path(), "summary.json"));
    assert_eq!(read(a.path(), "log.csv"), read(b.path(), "log.csv"));
}

#[test]
fn wire_figure_eight_scene_keeps_tensions_above_t_min() {
    let scene = catalog("wire_planar_4_figure_eight.toml");
    let out = tempfile::tempdir().unwrap();
    let s = run(&scene, out.path());
    eprintln!("wire: {:?}", s.metrics);
    assert!(s.passed, "{:?}", s.checks);
    assert!(s.metrics["min_commanded_tension_n"] >= 5.0);
    assert!(s.metrics["min_applied_tension_n"] >= 0.0);
}

#[test]
fn wire_scene_outside_the_workspace_is_refused_naming_the_pose() {
    let mut scene = catalog("wire_planar_4_figure_eight.toml");
    scene.reference.centre = [0.40, 0.38];
    let out = tempfile::tempdir().unwrap();
    let err = run_chapter7(&scene, out.path(), false, &mut FrameRenderer::default()).unwrap_err().to_string();
    assert!(err.contains("pose") && err.contains("outside"), "{err}");
    assert!(!out.path().join("wire_planar_4_figure_eight").exists());
}

#[test]
fn parallel_3rrr_preload_scene_removes_the_backlash_band() {
    // §8.2: the preloaded run keeps the backlash joint's torque of one sign
    // (checks pass) and tracks better than the same run without preload.
    let scene = catalog("parallel_3rrr_preload.toml");
    let out = tempfile::tempdir().unwrap();
    let start = std::time::Instant::now();
    let s = run(&scene, out.path());
    eprintln!("3-RRR preload ({:.2} s wall): {:?}", start.elapsed().as_secs_f64(), s.metrics);
    assert!(s.passed, "{:?}", s.checks);
    assert_eq!(s.metrics["backlash_ticks_teeth_apart"], 0.0);
    assert!(s.metrics["backlash_sign_changes_no_preload"] > 0.0);
    assert!(s.metrics["max_tracking_error_no_preload_m"] > 2.0 * s.metrics["max_tracking_error_m"]);
    assert!(s.metrics["max_internal_wrench_residual"] < 1e-12);
}
