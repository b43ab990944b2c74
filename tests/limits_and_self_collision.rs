//! Issue 17 item 4 on a real arm description (the published UR5 URDF):
//! the model's position limits enforced in the twin (`joint_limits`), the
//! abnormal stop at a joint limit (`[safety] joint_limit`) and contacts
//! between non-adjacent links (`self_collision`), with its step cost printed
//! (`--nocapture`; no timed assertion).

use std::path::{Path, PathBuf};
use std::time::Instant;

use mechanics::chain::Model;
use mechanics::package::PackagePaths;
use mechanics::urdf::{load_urdf, UrdfOptions};
use scenes::SceneFile;
use sim::builder::BuildOptions;
use sim::{ArmSpec, ArmWorld, StepOptions};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).to_path_buf()
}

fn ur5() -> Model {
    let opts = UrdfOptions {
        tip: Some("tool0".into()),
        packages: PackagePaths::explicit(vec![root().join("scenes/robots")]),
        ..Default::default()
    };
    load_urdf(root().join("scenes/robots/example-robot-data/robots/ur_description/urdf/ur5_robot.urdf"), &opts).unwrap().model
}

/// The UR5 twin without gravity (the motions below are driven by the test's
/// torques alone), at q0 at rest.
fn world(model: &Model, opts: &BuildOptions, q0: &[f64]) -> ArmWorld {
    let mut spec: ArmSpec = ArmSpec::from_model(model, opts).unwrap().spec;
    spec.gravity = nalgebra::Vector3::zeros();
    ArmWorld::new(&spec, StepOptions { dt: 1e-3, substeps: 1 }, q0, &[0.0; 6]).unwrap()
}

/// Smallest signed distance over the non-adjacent link pairs (i, j ≥ i + 2), with the pair.
fn min_self_distance(w: &ArmWorld) -> (f64, usize, usize) {
    let mut best = (f64::INFINITY, 0, 0);
    for i in 0..6 {
        for j in i + 2..6 {
            if let Some(d) = w.link_distance(i, j) {
                if d < best.0 {
                    best = (d, i + 1, j + 1);
                }
            }
        }
    }
    best
}

#[test]
fn a_constant_torque_stops_at_the_joint_limit_only_when_limits_are_enforced() {
    // Joint 1 (vertical base axis) of the UR5 limited to [-0.5, 0.5] rad.
    let m = ur5();
    let joints = m.joints().iter().enumerate().map(|(i, j)| if i == 0 { j.clone().with_position_limits(-0.5, 0.5) } else { j.clone() }).collect();
    let model = m.to_builder().with_joints(joints).build().unwrap();
    let run = |limits: bool| {
        let mut w = world(&model, &BuildOptions { joint_limits: limits, ..BuildOptions::default() }, &[0.0; 6]);
        let (mut q, mut peak) = ([0.0; 6], f64::NEG_INFINITY);
        for _ in 0..2000 {
            w.step(&[20.0, 0.0, 0.0, 0.0, 0.0, 0.0]).unwrap();
            w.joint_positions(&mut q);
            peak = peak.max(q[0]);
        }
        (peak, q[0])
    };
    let (peak_on, end_on) = run(true);
    let (peak_off, _) = run(false);
    eprintln!("joint limit 0.5 rad, 20 N·m: peak q1 with limits {peak_on:.6} (overshoot {:.2e} rad), end {end_on:.6}; without {peak_off:.3}", peak_on - 0.5);
    assert!(peak_on <= 0.5 + 5e-3, "limits on: q1 peaked at {peak_on}");
    assert!((end_on - 0.5).abs() < 5e-3, "limits on: q1 ends at {end_on}, not at the limit");
    assert!(peak_off > 1.0, "limits off: q1 should pass the limit, peaked at {peak_off}");
}

/// PD set-point on every joint towards `target`, from `q0`; returns the
/// smallest non-adjacent link distance seen and the step cost [µs].
fn fold(self_collision: bool, q0: &[f64; 6], target: &[f64; 6], steps: usize) -> ((f64, usize, usize), f64) {
    let model = ur5();
    let opts = BuildOptions { self_collision, link_radius: 0.04, ..BuildOptions::default() };
    let mut w = world(&model, &opts, q0);
    let (kp, kd) = ([300.0, 300.0, 150.0, 30.0, 30.0, 30.0], [30.0, 30.0, 15.0, 3.0, 3.0, 3.0]);
    let (mut q, mut qd, mut tau) = ([0.0; 6], [0.0; 6], [0.0; 6]);
    let mut worst = min_self_distance(&w);
    let mut spent = 0.0;
    for k in 0..steps {
        w.joint_positions(&mut q);
        w.joint_velocities(&mut qd);
        for i in 0..6 {
            tau[i] = kp[i] * (target[i] - q[i]) - kd[i] * qd[i];
        }
        let t = Instant::now();
        w.step(&tau).unwrap();
        spent += t.elapsed().as_secs_f64();
        if k % 10 == 0 {
            let d = min_self_distance(&w);
            if d.0 < worst.0 {
                worst = d;
            }
        }
    }
    (worst, spent / steps as f64 * 1e6)
}

#[test]
fn self_collision_stops_the_folding_wrist_at_the_shoulder() {
    // Elbow folded towards +π: the wrist comes down onto the shoulder / upper arm.
    let h = std::f64::consts::FRAC_PI_2;
    let q0 = [0.0, -h, h, 0.0, h, 0.0];
    let target = [0.0, -h, 3.1, 0.0, h, 0.0];
    let (off, cost_off) = fold(false, &q0, &target, 2000);
    let (on, cost_on) = fold(true, &q0, &target, 2000);
    eprintln!(
        "fold: min non-adjacent distance without self-collision {:.4} m (links {}-{}), with {:.4} m (links {}-{}); step {cost_off:.1} µs vs {cost_on:.1} µs ({:+.1} %)",
        off.0,
        off.1,
        off.2,
        on.0,
        on.1,
        on.2,
        100.0 * (cost_on / cost_off - 1.0)
    );
    assert!(off.0 < -0.02, "without self-collision the links should interpenetrate: {off:?}");
    assert!(on.0 > -5e-3, "with self-collision the links should stop at contact: {on:?}");
}

fn catalog(file: &str) -> PathBuf {
    root().join("scenes/catalog").join(file)
}

/// The UR5 catalog scene with `extra_mechanism` keys in `[mechanism]` and `tail` appended.
fn ur5_scene(extra_mechanism: &str, tail: &str) -> Result<scenes::Scene, String> {
    let text = std::fs::read_to_string(catalog("ur5_computed_torque.toml")).unwrap();
    let text = text.replace("link_radius = 0.04\n", &format!("link_radius = 0.04\n{extra_mechanism}\n")).replace("duration = 3.5", "duration = 1.5") + tail;
    scenes::Scene::parse(&text, &catalog("ur5_computed_torque.toml")).map_err(|e| e.to_string())
}

#[test]
fn the_abnormal_stop_fires_at_a_joint_limit_naming_the_joint() {
    use scenes::runner::{run_scene, FrameRenderer, RunOptions};
    // Joint 1 limited to [-0.3, 0.5]: the first segment heads for 0.8 rad.
    let limits = "limits = [[-0.3, 0.5], [-6.3, 6.3], [-3.2, 3.2], [-6.3, 6.3], [-6.3, 6.3], [-6.3, 6.3]]\njoint_limits = true";
    let scene = ur5_scene(limits, "\n[safety]\njoint_limit = 0.02\n").unwrap();
    let out = tempfile::tempdir().unwrap();
    let opts = RunOptions { out: out.path().to_path_buf(), frames: false };
    let s = run_scene(&scene, &opts, &mut FrameRenderer::default(), &mut |_| {}).unwrap();
    let stop: Vec<&String> = s.warnings.iter().filter(|w| w.contains("abnormal stop")).collect();
    eprintln!("{stop:?}");
    assert_eq!(stop.len(), 1, "{:?}", s.warnings);
    assert!(stop[0].contains("joint 1 (shoulder_pan_joint) position") && stop[0].contains("0.48000"), "{}", stop[0]);
}

#[test]
fn a_start_pose_with_overlapping_links_is_a_warning_naming_them_when_self_collision_is_on() {
    let model = ur5();
    let h = std::f64::consts::FRAC_PI_2;
    let folded = [0.0, -h, 3.1, 0.0, h, 0.0]; // the wrist inside the shoulder (see the fold test)
    let warnings = |self_collision: bool, q0: &[f64; 6]| {
        let opts = BuildOptions { self_collision, link_radius: 0.04, ..BuildOptions::default() };
        let spec = ArmSpec::from_model(&model, &opts).unwrap().spec;
        let w = ArmWorld::new(&spec, StepOptions { dt: 1e-3, substeps: 1 }, q0, &[0.0; 6]).unwrap();
        scenes::runner::start_overlap_warnings(&w, &spec, &model)
    };
    let folded_on = warnings(true, &folded);
    eprintln!("{folded_on:?}");
    assert!(!folded_on.is_empty());
    for w in &folded_on {
        assert!(w.contains("overlap by") && w.contains("at the start pose") && w.contains("_joint)"), "{w}");
    }
    // The catalog's start pose is clear; without self-collision nothing is pushed, so nothing is said.
    assert!(warnings(true, &[0.0, -h, h, 0.0, h, 0.0]).is_empty());
    assert!(warnings(false, &folded).is_empty());
}

#[test]
fn twin_options_are_refused_where_they_cannot_apply() {
    // A 2-joint arm has no non-adjacent links.
    let rr = std::fs::read_to_string(catalog("rr_computed_torque.toml")).unwrap().replace("kind = \"serial\"\n", "kind = \"serial\"\nself_collision = true\n");
    let e = scenes::Scene::parse(&rr, &catalog("rr_computed_torque.toml")).unwrap_err().to_string();
    assert!(e.contains("mechanism.self_collision"), "{e}");
    // Bad margins name safety.joint_limit.
    for bad in ["-0.1", "4.0"] {
        let e = ur5_scene("", &format!("\n[safety]\njoint_limit = {bad}\n")).unwrap_err();
        assert!(e.contains("safety.joint_limit"), "{e}");
    }
    assert!(ur5_scene("joint_limits = true\nself_collision = true", "\n[safety]\njoint_limit = true\n").is_ok());
}

/// `[mechanism] joint_damping = true` applies the file's `<dynamics
/// damping>` in the twin: the iiwa 14 (damping 0.5 N·m·s/rad per joint)
/// then drifts from the frictionless model it is replayed against — far
/// more than without the key — while both runs pass their tracking checks;
/// the UR5 file has damping 0 on every joint, so there the key is refused.
#[test]
fn file_damping_reaches_the_twin_when_asked_for() {
    use scenes::runner::{run_scene, FrameRenderer, RunOptions};
    let path = catalog("iiwa14_computed_torque.toml");
    let text = std::fs::read_to_string(&path).unwrap().replace("duration = 3.5", "duration = 1.0");
    let run = |extra: &str| {
        let scene = scenes::Scene::parse(&text.replacen("kind = \"serial\"\n", &format!("kind = \"serial\"\n{extra}"), 1), &path).unwrap();
        let out = tempfile::tempdir().unwrap();
        let opts = RunOptions { out: out.path().to_path_buf(), frames: false };
        run_scene(&scene, &opts, &mut FrameRenderer::default(), &mut |_| {}).unwrap()
    };
    let (plain, damped) = (run(""), run("joint_damping = true\n"));
    let (a, b) = (plain.metrics.replay_error_max, damped.metrics.replay_error_max);
    eprintln!("iiwa 14, 1 s: replay error {a:.3e} rad undamped twin, {b:.3e} rad with the file's damping; tracking {:.3e} / {:.3e} rad", plain.metrics.tracking_error_max, damped.metrics.tracking_error_max);
    assert!(b > 10.0 * a, "damping changed nothing: {a} vs {b}");
    let e = ur5_scene("joint_damping = true", "").unwrap_err();
    assert!(e.contains("mechanism.joint_damping") && e.contains("viscous"), "{e}");
    // None of the shipped arms gives Coulomb friction (sim/tests/builder.rs tests the engine's friction motor).
    let e = ur5_scene("joint_friction = true", "").unwrap_err();
    assert!(e.contains("mechanism.joint_friction") && e.contains("Coulomb"), "{e}");
}
