//! The slice end to end (without frames): the catalog's computed-torque scene
//! tracks its quintic within 1e-3 rad, model and physics agree (the one-step
//! residual is ≤ 1e-2 at 1 ms and shrinks linearly with dt), and a +1 % mass
//! error in the simulated arm leaves a floor that does not shrink.

use std::path::Path;

use scenes::runner::FrameRenderer;
use scenes::{run_scene, RunOptions, Scene, SceneSummary};

fn catalog_scene() -> Scene {
    Scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/catalog/rr_computed_torque.toml")).unwrap()
}

fn run(scene: &Scene) -> SceneSummary {
    let out = tempfile::tempdir().unwrap();
    let opts = RunOptions { out: out.path().to_path_buf(), frames: false };
    run_scene(scene, &opts, &mut FrameRenderer::default(), &mut |_| {}).unwrap()
}

#[test]
fn computed_torque_tracks_quintic_rr_within_1e_3() {
    let s = run(&catalog_scene());
    eprintln!("tracking max {:.3e} rad, residual RMS {:.3e}", s.metrics.tracking_error_max, s.metrics.residual_rms);
    assert!(s.metrics.tracking_error_max <= 1e-3, "{:?}", s.metrics);
    assert!(s.passed);
}

#[test]
fn residual_along_computed_torque_run_shrinks_linearly_with_dt() {
    let base = catalog_scene();
    let r: Vec<f64> = [1e-3, 5e-4, 2.5e-4].iter().map(|&dt| run(&base.with_dt(dt)).metrics.residual_rms).collect();
    eprintln!("RMS one-step residual (relative) at dt = 1, 0.5, 0.25 ms: {r:?}");
    assert!(r[0] <= 1e-2, "{r:?}");
    assert!(r[0] / r[1] >= 1.8 && r[1] / r[2] >= 1.8, "not linear in dt: {r:?}");
}

#[test]
fn residual_floor_reveals_one_percent_mass_error() {
    let mut base = catalog_scene();
    base.simulation.engine.m2 = Some(1.5 * 1.01);
    let r: Vec<f64> = [1e-3, 5e-4, 2.5e-4].iter().map(|&dt| run(&base.with_dt(dt)).metrics.residual_rms).collect();
    let exact = run(&catalog_scene().with_dt(2.5e-4)).metrics.residual_rms;
    eprintln!("with engine m2 +1 %: {r:?}; exact model at 0.25 ms: {exact:.3e}");
    assert!(r[1] / r[2] < 1.5, "perturbed residual kept shrinking: {r:?}");
    assert!(r[2] > 3.0 * exact, "floor {:.3e} not above exact {exact:.3e}", r[2]);
}

#[test]
fn same_scene_gives_byte_identical_log_and_summary() {
    let scene = catalog_scene();
    let read = |dir: &Path, f: &str| std::fs::read(dir.join("rr_computed_torque").join(f)).unwrap();
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    for d in [&a, &b] {
        let opts = RunOptions { out: d.path().to_path_buf(), frames: false };
        run_scene(&scene, &opts, &mut FrameRenderer::default(), &mut |_| {}).unwrap();
    }
    assert_eq!(read(a.path(), "log.csv"), read(b.path(), "log.csv"));
    assert_eq!(read(a.path(), "summary.json"), read(b.path(), "summary.json"));
}
