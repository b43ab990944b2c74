//! The runner drives any chain: the Puma 560 catalog scene (computed torque
//! from the RNEA/CRBA model, rapier multibody with the logged realisability
//! adjustments on both sides) tracks its quintic and agrees with the model.

use std::path::Path;

use scenes::runner::FrameRenderer;
use scenes::{run_scene, RunOptions, Scene, SceneFile, SceneSummary};

fn run(scene: &Scene) -> SceneSummary {
    let out = tempfile::tempdir().unwrap();
    let opts = RunOptions { out: out.path().to_path_buf(), frames: false };
    run_scene(scene, &opts, &mut FrameRenderer::default(), &mut |_| {}).unwrap()
}

#[test]
fn puma560_computed_torque_tracks_and_matches_the_model() {
    let scene =
        Scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/catalog/puma560_computed_torque.toml")).unwrap();
    let s = run(&scene);
    eprintln!("puma560: {:?}", s.metrics);
    assert!(s.passed);
    assert!(s.metrics.tracking_error_max <= 1e-3);
    // Links 1 and 3 were made realisable, and the summary says so.
    assert!(s.adjustments.iter().any(|a| a.starts_with("link 1: mass")), "{:?}", s.adjustments);
    assert!(s.adjustments.iter().any(|a| a.starts_with("link 3:")), "{:?}", s.adjustments);
    // The residual halves with dt (same system on both sides).
    let r: Vec<f64> = [1e-3, 5e-4].iter().map(|&dt| run(&scene.with_dt(dt)).metrics.residual_rms).collect();
    eprintln!("puma560 residual RMS at 1, 0.5 ms: {r:?}");
    assert!(r[0] / r[1] >= 1.8, "{r:?}");
}
