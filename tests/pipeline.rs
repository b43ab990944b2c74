//! The serial-arm scene pipeline (scene-pipeline issue): every law of the
//! controller registry runs on planar_rr and puma560 through the one
//! hardware-chain loop, force-capable laws reach the target force, a
//! velocity-driver / D/A / encoder chain really is in the loop, derived
//! gains press a table with a Panda that has no presets, a law registered
//! only here runs a scene, and a surface out of reach fails a named check.


use mechanics::chain::Model;
use mechanics::control::{CommandKind, ControlError, Controller, Param, Reference, SensedState};
use mechanics::dynamics::Dynamics;
use scenes::contact::{simulate, ContactRun};
use scenes::controllers::{self, BuildContext, BuiltController, Entry};
use scenes::runner::FrameRenderer;
use scenes::{run_scene, RunOptions, Scene, SceneError, SceneFile, SceneSummary};

mod common;
use common::{catalog, edited_text};


fn parse(text: &str, file: &str) -> Scene {
    Scene::parse(text, &catalog(file)).unwrap_or_else(|e| panic!("{file}: {e}"))
}

fn run(scene: &Scene) -> (SceneSummary, tempfile::TempDir) {
    let out = tempfile::tempdir().unwrap();
    let opts = RunOptions { out: out.path().to_path_buf(), frames: false };
    let s = run_scene(scene, &opts, &mut FrameRenderer::default(), &mut |_| {}).unwrap_or_else(|e| panic!("{}: {e}", scene.name));
    (s, out)
}

fn contact(scene: &Scene, kind: &str) -> ContactRun {
    simulate(scene, kind, &|_, _| false, &mut |_, _, _| Ok(()), &mut |_| {}, None).unwrap_or_else(|e| panic!("{kind}: {e}"))
}

/// The joint-space catalog scenes of planar_rr and puma560, shortened to the
/// first quintic segment (planar_rr 1.6 rad in 1.2 s).
fn joint_space_scenes() -> Vec<(&'static str, String)> {
    vec![
        ("rr_computed_torque.toml", edited_text("rr_computed_torque.toml", &[("duration = 4.0", "duration = 1.2")])),
        ("puma560_computed_torque.toml", {
            let t = std::fs::read_to_string(catalog("puma560_computed_torque.toml")).unwrap();
            let d = t.lines().find(|l| l.starts_with("duration")).unwrap().to_string();
            t.replacen(&d, "duration = 1.0", 1)
        }),
    ]
}

#[test]
fn every_joint_space_law_of_the_registry_tracks_on_planar_rr_and_puma560() {
    // The shipped laws (another test of this binary registers one of its own).
    let laws: Vec<&str> = controllers::standard().into_iter().filter(|e| e.joint_space).map(|e| e.name).collect();
    assert!(laws.len() >= 7, "{laws:?}");
    for (file, text) in joint_space_scenes() {
        for law in &laws {
            let t = text.replacen("kind = \"computed_torque\"", &format!("kind = \"{law}\""), 1);
            let scene = parse(&t, file);
            let (s, _out) = run(&scene);
            let e = s.metrics.tracking_error_max;
            println!("{file} {law:>22}: max joint tracking error {e:.3e} rad, model notes {}", s.model_notes.len());
            assert!(e.is_finite(), "{file} {law}");
            // Inverse-dynamics laws track to the model's accuracy; PD-type laws lag (stiffness ~ M ω²).
            let bound = if ["computed_torque", "resolved_acceleration", "impedance"].contains(law) { 5e-3 } else { 0.3 };
            assert!(e <= bound, "{file} {law}: tracking error {e} > {bound}");
        }
    }
}

#[test]
fn force_capable_laws_reach_the_target_force_and_position_only_laws_are_marked() {
    for file in ["rr_press_wall.toml", "puma560_press_wall.toml"] {
        let scene = scenes::Scene::load(&catalog(file)).unwrap();
        for entry in controllers::standard().into_iter().filter(|e| e.contact) {
            let r = contact(&scene, entry.name);
            let f = &r.figures;
            println!(
                "{file} {:>22}: steady |F − 10| ≤ {:.4} N (mean {:.3} N), force-capable {}",
                entry.name, f.force_steady_error, f.force_steady_mean, entry.force_capable
            );
            assert_eq!(f.force_capable, entry.force_capable);
            if entry.force_capable {
                assert!(f.force_steady_error <= 0.2, "{file} {}: steady error {} N > 2 %", entry.name, f.force_steady_error);
            } else {
                // Position-only: it holds the touching point, so the force stays far from 10 N.
                assert!(f.force_steady_error > 0.2, "{file} {}: a position-only law reached the force?", entry.name);
            }
        }
    }
}

#[test]
fn stiffness_and_restoring_force_give_different_compare_rows() {
    let scene = scenes::Scene::load(&catalog("rr_press_wall.toml")).unwrap();
    let (a, b) = (contact(&scene, "stiffness").figures, contact(&scene, "restoring_force").figures);
    println!("stiffness depth {:.4} m, RMS {:.4} N; restoring depth {:.4} m, RMS {:.4} N", a.press_depth, a.force_rms_error, b.press_depth, b.force_rms_error);
    assert!((a.press_depth - 2.0 * b.press_depth).abs() < 1e-12, "{} vs {}", a.press_depth, b.press_depth);
    assert!((a.force_rms_error - b.force_rms_error).abs() > 1e-3 * b.force_rms_error.max(1e-9));
}

#[test]
fn computed_torque_on_the_puma_through_velocity_drivers_a_12_bit_dac_and_2000_pulse_encoders() {
    let (file, ideal_text) = joint_space_scenes().remove(1);
    let hw = "[hardware.driver]\ntype = \"velocity\"\nkv = [40.0, 40.0, 20.0, 0.02, 0.02, 0.01]\n\n\
              [hardware.dac]\nbits = 12\nrange = [4.0]\n\n\
              [hardware.encoder]\npulses_per_rev = 2000\ndecoding = 4\ngear_ratio = [50.0]\n\n[simulation]";
    let chain_text = ideal_text.replacen("[simulation]", hw, 1);
    let (ideal, out_a) = run(&parse(&ideal_text, file));
    let (chain, out_b) = run(&parse(&chain_text, file));
    println!(
        "Puma CT: ideal hardware max tracking error {:.3e} rad; velocity drivers + 12-bit D/A (±4 rad/s) + 2000-pulse ×4 encoders (50:1) {:.3e} rad",
        ideal.metrics.tracking_error_max, chain.metrics.tracking_error_max
    );
    let log = |d: &tempfile::TempDir| std::fs::read(d.path().join(&ideal.scene).join("log.csv")).unwrap();
    assert_ne!(log(&out_a), log(&out_b), "the hardware chain must change the run");
    // Quantisation of the angle (Δ = 2π/400000 rad) and of the command (LSB ≈ 2 mrad/s) shows…
    assert!(chain.metrics.tracking_error_max > ideal.metrics.tracking_error_max);
    // …but the loop still tracks (a few encoder counts of the command's LSB over a control period).
    assert!(chain.metrics.tracking_error_max < 2e-2, "{}", chain.metrics.tracking_error_max);
}

/// A Panda pressing a table 3 mm under its hand: no presets exist for it,
/// so every gain is derived from its model.
fn panda_press(gap: f64) -> Scene {
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};
    let q0 = [0.0, -FRAC_PI_4, 0.0, -3.0 * FRAC_PI_4, 0.0, FRAC_PI_2, FRAC_PI_4];
    let model = mechanics::chain::builtins::by_name("panda").unwrap();
    let p = model.fkine(&q0).unwrap().pos;
    let r = 0.03;
    let top = p.z - r - gap;
    let text = format!(
        r#"name = "panda_press_table"
[mechanism]
kind = "serial"
builtin = "panda"
link_radius = 0.03
[initial]
q = {q0:?}
[controller]
kind = "force"
[environment]
[[environment.box]]
name = "table"
position = [{x}, {y}, {z}]
size = [0.4, 0.4, 0.1]
friction = 0.5
[hand]
shape = "ball"
radius = {r}
friction = 0.5
[force_sensor]
bits = 16
range = 100.0
[task]
kind = "press"
surface = "table"
normal = [0.0, 0.0, 1.0]
force = 10.0
approach_time = 0.2
force_start = 0.2
force_ramp = 0.3
[simulation]
duration = 1.5
dt = 0.001
control_rate = 1000.0
[checks]
max_force_steady_error = 0.2
"#,
        x = p.x,
        y = p.y,
        z = top - 0.05,
    );
    Scene::parse(&text, &catalog("panda_press_table.toml")).unwrap()
}

#[test]
fn a_panda_presses_a_table_at_10n_with_derived_gains_and_an_unreachable_table_fails_a_named_check() {
    assert!(controllers::preset("panda", "force").is_none(), "the test needs a mechanism without presets");
    let (s, _out) = run(&panda_press(0.003));
    let f = s.contact.as_ref().unwrap();
    println!("Panda press, derived gains: steady |F − 10| ≤ {:.4} N, mean {:.3} N; notes {:?}", f.force_steady_error, f.force_steady_mean, s.model_notes);
    assert!(s.model_notes.iter().any(|n| n.contains("controller.force.dx") && n.contains("derived")), "{:?}", s.model_notes);
    assert!(f.force_steady_error <= 0.2, "steady error {} N", f.force_steady_error);
    assert!(s.passed, "{:?}", s.checks);

    // A table 1 m under the hand: never touched, the run fails the check named for it and says why.
    let (s, _out) = run(&panda_press(1.0));
    let reached = s.checks.iter().find(|c| c.name == "max_time_to_contact").unwrap();
    assert!(!reached.pass && !s.passed, "{:?}", s.checks);
    assert!(s.warnings.iter().any(|w| w.contains("never touched")), "{:?}", s.warnings);
}

/// A law written only in this test: joint PD on the sensed state plus the
/// model's gravity torque, τ = 50 (q_d − q) + 5 (q̇_d − q̇) + ĝ(q).
struct TestPd {
    model: Model,
    data: mechanics::dynamics::data::DynamicsData,
    g: nalgebra::DVector<f64>,
}

impl Controller for TestPd {
    fn name(&self) -> &'static str {
        "test_pd"
    }
    fn params(&self) -> Vec<Param> {
        Vec::new()
    }
    fn command_kind(&self) -> CommandKind {
        CommandKind::Torque
    }
    fn dof(&self) -> usize {
        self.model.dof()
    }
    fn reset(&mut self) {}
    fn update(&mut self, _dt: f64, s: &SensedState, r: &Reference, out: &mut [f64]) -> Result<(), ControlError> {
        let n = self.model.dof();
        let zero = vec![0.0; n];
        self.model.bias_into(&mut self.data, &s.q, &zero, &mut self.g);
        for i in 0..n {
            out[i] = 50.0 * (r.joint.q[i] - s.q[i]) + 5.0 * (r.joint.qd[i] - s.qd[i]) + self.g[i];
        }
        Ok(())
    }
}

fn build_test_pd(ctx: &BuildContext) -> Result<BuiltController, SceneError> {
    let model = ctx.model.clone();
    let data = model.make_data();
    let g = nalgebra::DVector::zeros(model.dof());
    Ok(BuiltController { controller: Box::new(TestPd { model, data, g }), normal_stiffness: None })
}

#[test]
fn a_law_registered_only_in_this_test_runs_a_scene_without_a_runner_change() {
    controllers::register(Entry {
        name: "test_pd",
        section: "test",
        summary: "joint PD + ĝ written in tests/pipeline.rs",
        joint_space: true,
        contact: false,
        force_capable: false,
        task_space: false,
        build: build_test_pd,
    });
    let (file, text) = joint_space_scenes().remove(0);
    let scene = parse(&text.replacen("kind = \"computed_torque\"", "kind = \"test_pd\"", 1), file);
    let (s, _out) = run(&scene);
    println!("test_pd on planar_rr: max tracking error {:.3e} rad", s.metrics.tracking_error_max);
    // A PD of 50 N·m/rad lags the 1.6 rad / 1.2 s quintic by a visible, bounded error.
    assert!(s.metrics.tracking_error_max > 1e-3 && s.metrics.tracking_error_max < 0.5, "{}", s.metrics.tracking_error_max);
    // An unregistered name is refused at load, naming the field and the laws there are.
    let bad = text.replacen("kind = \"computed_torque\"", "kind = \"no_such_law\"", 1);
    let e = Scene::parse(&bad, &catalog(file)).unwrap_err().to_string();
    assert!(e.contains("controller.kind") && e.contains("computed_torque") && e.contains("test_pd"), "{e}");
}

#[test]
fn a_run_teaches_waypoints_and_their_playback_follows_them() {
    let (file, text) = joint_space_scenes().remove(0);
    let (s, out) = run(&parse(&text.replacen("[output]", "[output]\nteach = 0.2", 1), file));
    let dir = out.path().join(&s.scene);
    let taught = scenes::teach::Taught::load(&dir.join("teach.toml")).unwrap();
    assert_eq!(taught.segment_time, 0.2);
    assert_eq!(taught.waypoints.len(), 7, "t = 0, 0.2, …, 1.2 s");
    // The taught waypoints are the angles the run measured (ideal sensors: the logged q).
    let log = std::fs::read_to_string(dir.join("log.csv")).unwrap();
    let rows: Vec<Vec<f64>> = log.lines().skip(1).map(|l| l.split(',').map(|x| x.parse().unwrap()).collect()).collect();
    for k in 0..6 {
        let row = &rows[200 * k];
        assert!((row[0] - k as f64 * 0.2).abs() < 1e-12, "row time {}", row[0]);
        assert_eq!(&row[1..3], &taught.waypoints[k][..], "waypoint {k}");
    }
    // Playback of the taught program: the reference passes through every waypoint and the arm follows.
    let (start, end) = (text.find("[reference]").unwrap(), text.find("[controller]").unwrap());
    let playback = format!("[reference]\nkind = \"playback\"\nfile = {:?}\n\n", dir.join("teach.toml").to_str().unwrap());
    let play_text = format!("{}{playback}{}", &text[..start], &text[end..]);
    let (p, out2) = run(&parse(&play_text, file));
    let log2 = std::fs::read_to_string(out2.path().join(&p.scene).join("log.csv")).unwrap();
    let rows2: Vec<Vec<f64>> = log2.lines().skip(1).map(|l| l.split(',').map(|x| x.parse().unwrap()).collect()).collect();
    for k in 0..6 {
        let qref = &rows2[200 * k][7..9]; // t, q1..2, qd1..2, tau1..2, qref1..2
        for j in 0..2 {
            assert!((qref[j] - taught.waypoints[k][j]).abs() < 1e-12, "q_ref at waypoint {k}: {qref:?} vs {:?}", taught.waypoints[k]);
        }
    }
    println!("playback of 7 taught waypoints: max tracking error {:.3e} rad", p.metrics.tracking_error_max);
    assert!(p.metrics.tracking_error_max < 1e-3);
    // A playback file that is not a taught program is refused, naming it.
    let bad = play_text.replace("teach.toml", "log.csv");
    let e = Scene::parse(&bad, &catalog(file)).unwrap_err().to_string();
    assert!(e.contains("log.csv"), "{e}");
}

#[test]
fn every_catalog_summary_has_the_schema_version_its_title_and_a_unit_for_every_figure() {
    let out = tempfile::tempdir().unwrap();
    let mut n = 0;
    for f in scenes::catalog::scene_files(&catalog("")).unwrap() {
        let scene = scenes::catalog::AnyScene::load(&f).unwrap();
        let run = scenes::batch::run_any(&scene, out.path(), false, &mut FrameRenderer::default(), &mut |_| {}).unwrap();
        let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(run.out_dir.join("summary.json")).unwrap()).unwrap();
        assert_eq!(summary["schema_version"], 3, "{}", f.display());
        // The scene's title, as its frames and plots show it (the HTML pages use it).
        let text = std::fs::read_to_string(&f).unwrap();
        let title = text.lines().find(|l| l.starts_with("title = ")).and_then(|l| l.split('"').nth(1));
        assert_eq!(summary["title"].as_str(), title, "{}", f.display());
        let units = summary["units"].as_object().unwrap();
        let unknown: Vec<&String> = units.iter().filter(|(_, u)| *u == "?").map(|(k, _)| k).collect();
        assert!(unknown.is_empty(), "{}: figures without a unit: {unknown:?}", f.display());
        assert!(units.len() >= 4, "{}: {units:?}", f.display());
        n += 1;
    }
    assert!(n >= 17, "{n}");
}
