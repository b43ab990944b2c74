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

#[test]
fn eval_urdf_tree_needs_tip_prints_pure_json_and_warnings_on_stderr() {
    let dir = std::env::temp_dir().join(format!("mechlab-cli-urdf-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("ws/my_arm")).unwrap();
    std::fs::write(dir.join("ws/my_arm/package.xml"), "<package><name>arm_pkg</name></package>").unwrap();
    std::fs::write(dir.join("ws/my_arm/box.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let inertial = r#"<inertial><origin xyz="0.2 0 0"/><mass value="2"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>"#;
    let urdf = format!(
        r#"<robot name="t"><link name="base"/><link name="l1">{inertial}<collision><geometry><mesh filename="package://arm_pkg/box.obj"/></geometry></collision><collision><geometry><mesh filename="package://gone/x.stl"/></geometry></collision></link><link name="tool0"/><link name="cam"/>
        <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
        <joint name="t" type="fixed"><parent link="l1"/><child link="tool0"/><origin xyz="0.5 0 0"/></joint>
        <joint name="c" type="fixed"><parent link="l1"/><child link="cam"/></joint></robot>"#
    );
    std::fs::write(dir.join("t.urdf"), urdf).unwrap();
    let out = mechlab(&["eval", "t.urdf", "--q", "0", "--what", "fk"], &dir);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("candidate tips: tool0 (1 joints), cam (1 joints)"), "{err}");
    let out = Command::new(env!("CARGO_BIN_EXE_mechlab"))
        .args(["eval", "t.urdf", "--tip", "tool0", "--q", "0", "--what", "fk,gravity"])
        .env("ROS_PACKAGE_PATH", dir.join("ws"))
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("stdout is pure JSON");
    assert!((v["fk"][0][3].as_f64().unwrap() - 0.5).abs() < 1e-15, "hand = tool0: {v}");
    // |g| = m g x_c about y (gravity 9.81 m/s² along −z, COM at x = 0.2 m).
    assert!((v["gravity"][0].as_f64().unwrap().abs() - 2.0 * 9.81 * 0.2).abs() < 1e-12, "{v}");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("warning") && err.contains("package `gone` not found") && !err.contains("arm_pkg"), "{err}");
    let out = mechlab(&["eval", "puma560", "--tip", "x", "--q", "0,0,0,0,0,0"], &dir);
    assert_eq!(out.status.code(), Some(2));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `[output] gif = true` animates the frames: `animation.gif` beside
/// `frames/`, one GIF frame per PNG frame, each shown 1 / frame_rate s (real
/// time), all the frames' size.
#[test]
fn gif_output_animates_the_frames_in_real_time() {
    use image::AnimationDecoder;
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("anim.toml");
    let body = catalog_text()
        .replace("duration = 4.0", "duration = 0.5")
        .replace("frame_rate = 15.0", "frame_rate = 10.0")
        .replace("width = 1920", "width = 160")
        .replace("height = 1080", "height = 90");
    assert!(body.contains("gif = true"), "the catalog scene animates its frames");
    std::fs::write(&scene, body).unwrap();
    let out = mechlab(&["run", scene.to_str().unwrap(), "--out", "o"], dir.path());
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let folder = dir.path().join("o/rr_computed_torque");
    let pngs = std::fs::read_dir(folder.join("frames")).unwrap().count();
    assert_eq!(pngs, 6, "frames at t = 0, 0.1, …, 0.5 s");
    let file = std::io::BufReader::new(std::fs::File::open(folder.join("animation.gif")).unwrap());
    let frames = image::codecs::gif::GifDecoder::new(file).unwrap().into_frames().collect_frames().unwrap();
    assert_eq!(frames.len(), pngs);
    for f in &frames {
        let (num, den) = f.delay().numer_denom_ms();
        assert_eq!(num as f64 / den as f64, 100.0, "10 fps plays at 100 ms a frame");
        assert_eq!(f.buffer().dimensions(), (160, 90));
    }
}
