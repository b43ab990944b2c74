//! The CLI's contract: exit 0 on pass, 1 on a failed check, 2 on bad input,
//! and no half-written output.

use std::path::Path;
use std::process::Command;

fn catalog_text() -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/catalog/rr_computed_torque.toml")).unwrap()
}

fn mechlab(args: &[&str], cwd: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_mechlab")).args(args).current_dir(cwd).output().unwrap()
}

#[test]
fn check_exits_nonzero_when_a_check_is_impossibly_tight() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("tight.toml");
    std::fs::write(&scene, catalog_text().replace("max_tracking_error = 1e-3", "max_tracking_error = 1e-12")).unwrap();
    let out = mechlab(&["check", scene.to_str().unwrap(), "--out", "o"], dir.path());
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{stdout}");
    assert!(stdout.contains("FAIL max_tracking_error"), "{stdout}");
    // The outputs are complete even for a failing run, and nothing is left half-written.
    assert!(dir.path().join("o/rr_computed_torque/summary.json").is_file());
    assert!(!dir.path().join("o/rr_computed_torque.partial").exists());
}

#[test]
fn bad_scene_exits_2_naming_the_field_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("bad.toml");
    std::fs::write(&scene, catalog_text().replace("m2 = 1.5", "m2 = -1.0")).unwrap();
    let out = mechlab(&["run", scene.to_str().unwrap(), "--out", "o"], dir.path());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("bad.toml") && stderr.contains("mechanism.m2 = -1"), "{stderr}");
    assert!(!dir.path().join("o").exists());
}

#[test]
fn list_shows_the_catalog() {
    let out = mechlab(&["list"], Path::new(env!("CARGO_MANIFEST_DIR")));
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("rr_computed_torque"));
}

#[test]
fn no_gpu_adapter_exits_2_with_the_packages_to_install_and_writes_no_scene() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("rr.toml");
    std::fs::write(&scene, catalog_text()).unwrap();
    // A backend that does not exist on Linux leaves wgpu with no adapter at all.
    let out = Command::new(env!("CARGO_BIN_EXE_mechlab"))
        .args(["run", scene.to_str().unwrap(), "--out", "o"])
        .env("WGPU_BACKEND", "dx12")
        .current_dir(dir.path())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("mesa-vulkan-drivers"), "{stderr}");
    assert!(!dir.path().join("o/rr_computed_torque").exists());
    assert!(!dir.path().join("o/rr_computed_torque.partial").exists());
    // Without frames the same scene needs no adapter.
    let out = Command::new(env!("CARGO_BIN_EXE_mechlab"))
        .args(["check", scene.to_str().unwrap(), "--out", "o"])
        .env("WGPU_BACKEND", "dx12")
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
}
