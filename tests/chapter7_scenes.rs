//! §7 catalog scenes run end to end (no frames): the 3-RRR plate tracks its
//! circle with closure drift < 1e-5 m and the measured plate at the analytic
//! FK of the measured angles; the wire body tracks its figure-eight with every
//! tension ≥ t_min; summaries are deterministic; infeasible input is refused.

use std::path::Path;

use scenes::chapter7::{run_chapter7, Chapter7Scene};
use scenes::SceneFile;
use scenes::runner::FrameRenderer;

fn catalog(name: &str) -> Chapter7Scene {
    Chapter7Scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/catalog").join(name)).unwrap()
}

fn run(scene: &Chapter7Scene, out: &Path) -> scenes::chapter7::Chapter7Summary {
    run_chapter7(scene, out, false, &mut FrameRenderer::default(), &mut |_| {}).unwrap()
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
fn wire_scene_exports_the_wrench_feasible_workspace_as_data_and_image() {
    // §7.3: the grid of tension margins (φ = 0, gravity) as CSV and PNG; the
    // figure-eight the scene tracks lies inside it, the frame's edge does not.
    let scene = catalog("wire_planar_4_figure_eight.toml");
    let out = tempfile::tempdir().unwrap();
    let s = run(&scene, out.path());
    let dir = out.path().join("wire_planar_4_figure_eight");
    let csv = std::fs::read_to_string(dir.join("workspace.csv")).unwrap();
    let rows: Vec<Vec<f64>> = csv.lines().skip(1).map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect();
    assert_eq!(rows.len(), 91 * 91);
    let cell = |x: f64, y: f64| rows.iter().min_by(|a, b| ((a[0] - x).hypot(a[1] - y)).total_cmp(&(b[0] - x).hypot(b[1] - y))).unwrap();
    let r = scene.reference.as_ref().unwrap();
    let (c, a, b) = (r.centre, r.a.unwrap(), r.b.unwrap());
    for k in 0..16 {
        let u = k as f64 / 16.0 * std::f64::consts::TAU;
        let (x, y) = (c[0] + a * u.sin(), c[1] + b * (2.0 * u).sin());
        assert!(cell(x, y)[4] == 1.0, "reference point ({x}, {y}) outside the exported workspace");
    }
    let infeasible = rows.iter().filter(|r| r[4] == 0.0).count();
    assert!(infeasible > 0 && infeasible < rows.len() / 2, "{infeasible} infeasible cells");
    assert!((s.metrics["workspace_feasible_fraction"] - (1.0 - infeasible as f64 / rows.len() as f64)).abs() < 1e-12);
    // The map is a slide plot (the scene's frame size) with its SVG twin: the
    // path in black, infeasible cells light red (also the legend swatch),
    // feasible ones on the colour scale, whose bar runs up the right edge.
    let img = renders::image::open(dir.join("workspace.png")).unwrap().to_rgba8();
    assert_eq!(img.dimensions(), (scene.output.width, scene.output.height));
    assert!(dir.join("workspace.svg").is_file());
    let black = img.pixels().filter(|p| p.0[..3].iter().all(|&c| c < 30)).count();
    let red = img.pixels().filter(|p| p.0 == [245, 190, 190, 255]).count();
    let coloured = |x: u32, y: u32| {
        let [r, g, b, _] = img.get_pixel(x, y).0;
        r.max(g).max(b) - r.min(g).min(b) > 60
    };
    let w = img.width();
    let band = img.height() * 7 / 20..img.height() * 3 / 4;
    let bar_column = (w * 4 / 5..w).find(|&x| band.clone().filter(|&y| coloured(x, y)).count() as u32 > (band.end - band.start) * 9 / 10);
    println!("workspace map: {black} dark px (path, text), {red} infeasible px, colour bar at column {bar_column:?}");
    assert!(black > 1000 && red > 1000, "path/text pixels {black}, infeasible pixels {red}");
    assert!(bar_column.is_some(), "no colour bar on the right");
}

#[test]
fn wire_scene_outside_the_workspace_is_refused_naming_the_pose() {
    let mut scene = catalog("wire_planar_4_figure_eight.toml");
    scene.reference.as_mut().unwrap().centre = [0.40, 0.38];
    let out = tempfile::tempdir().unwrap();
    let err = run_chapter7(&scene, out.path(), false, &mut FrameRenderer::default(), &mut |_| {}).unwrap_err().to_string();
    assert!(err.contains("pose") && err.contains("outside"), "{err}");
    assert!(!out.path().join("wire_planar_4_figure_eight").exists());
}

#[test]
fn parallel_3rrr_preload_scene_removes_the_backlash_band() {
    // §8.3: the preloaded run keeps the backlash joint's torque of one sign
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

/// `[hardware]` in a §7 scene: on the 3-RRR its encoders and D/A sit between
/// the law and the active joints (the run passes its checks, its log differs
/// from the ideal chain's); the redundant 3-RRR takes it on its six joints,
/// the wire body on its four winches (0.1 mm length encoders and a D/A on
/// the tensions: it passes its checks and its log differs); a bad encoder
/// field is refused by name.
#[test]
fn hardware_section_drives_the_3rrr_and_the_winches() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/catalog");
    let read = |f: &str| std::fs::read_to_string(dir.join(f)).unwrap();
    let chain = "\n[hardware.encoder]\npulses_per_rev = 4096\n\n[hardware.dac]\nbits = 12\nrange = [2.0]\n";
    let path = dir.join("parallel_3rrr_circle.toml");
    let quantised = scenes::catalog::AnyScene::parse(&(read("parallel_3rrr_circle.toml") + chain), &path).unwrap();
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    assert!(quantised.run(a.path(), false, &mut FrameRenderer::default()).unwrap(), "the quantised 3-RRR passes its checks");
    let ideal = scenes::catalog::AnyScene::parse(&read("parallel_3rrr_circle.toml"), &path).unwrap();
    assert!(ideal.run(b.path(), false, &mut FrameRenderer::default()).unwrap());
    let log = |d: &Path| std::fs::read(d.join("parallel_3rrr_circle/log.csv")).unwrap();
    assert_ne!(log(a.path()), log(b.path()), "the chain changed nothing");
    let preload = dir.join("parallel_3rrr_preload.toml");
    assert!(scenes::catalog::AnyScene::parse(&(read("parallel_3rrr_preload.toml") + chain), &preload).is_ok(), "the redundant 3-RRR takes a chain on its six joints");
    let wire = dir.join("wire_planar_4_figure_eight.toml");
    let winches = "\n[hardware.encoder]\npulses_per_rev = 157\ngear_ratio = [100.0]\n\n[hardware.dac]\nbits = 10\nrange = [100.0]\n";
    let quantised = scenes::catalog::AnyScene::parse(&(read("wire_planar_4_figure_eight.toml") + winches), &wire).unwrap();
    let (c, d) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    assert!(quantised.run(c.path(), false, &mut FrameRenderer::default()).unwrap(), "the wire body through its winches' chain passes its checks");
    let ideal = scenes::catalog::AnyScene::parse(&read("wire_planar_4_figure_eight.toml"), &wire).unwrap();
    assert!(ideal.run(d.path(), false, &mut FrameRenderer::default()).unwrap());
    let log = |d: &Path| std::fs::read(d.join("wire_planar_4_figure_eight/log.csv")).unwrap();
    assert_ne!(log(c.path()), log(d.path()), "the winches' chain changed nothing");
    let bad = read("parallel_3rrr_circle.toml") + "\n[hardware.encoder]\npulses_per_rev = 4096\ndecoding = 3\n";
    let Err(err) = scenes::catalog::AnyScene::parse(&bad, &path) else { panic!("refused") };
    let err = err.to_string();
    assert!(err.contains("hardware.encoder"), "{err}");
}

/// The wire body's `min_tension` checks the tensions the winches apply, not the ones the law
/// commands: through a 6-bit D/A (±100 N, LSB 3.125 N) the applied tensions are whole LSBs,
/// the lowest one 12.5 N while the law never commands less than 13.9 N, so a 13 N bound fails
/// on the applied tension alone.
#[test]
fn min_tension_checks_the_tension_the_winches_apply() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/catalog/wire_planar_4_figure_eight.toml"))
        .unwrap()
        .replace("max_tracking_error = 1e-3", "max_tracking_error = 0.1")
        .replace("min_tension = 5.0", "min_tension = 13.0")
        + "\n[hardware.dac]\nbits = 6\nrange = [100.0]\n";
    let file = dir.path().join("wire_dac.toml");
    std::fs::write(&file, text).unwrap();
    let s = run(&Chapter7Scene::load(&file).unwrap(), dir.path());
    let (applied, commanded) = (s.metrics["min_applied_tension_n"], s.metrics["min_commanded_tension_n"]);
    eprintln!("6-bit D/A: min applied {applied} N, min commanded {commanded} N");
    let lsb = 100.0 / 32.0;
    assert_eq!((applied / lsb).fract(), 0.0, "applied tensions are whole D/A steps: {applied}");
    assert!(applied < 13.0 && commanded > 13.0, "applied {applied}, commanded {commanded}");
    let check = s.checks.iter().find(|c| c.name == "min_tension").expect("min_tension is checked");
    assert_eq!(check.value, applied);
    assert!(!check.pass && !s.passed, "{:?}", s.checks);
    assert!(s.checks.iter().filter(|c| c.name != "min_tension").all(|c| c.pass), "{:?}", s.checks);
}

/// The §7 laws have names (`scenes::chapter7::laws`), so `[controller] kind`
/// picks one and `mechlab compare` compares them on the 3-RRR: computed
/// torque (closed-chain inverse dynamics + PD) tracks the circle far better
/// than IK + joint PD with the same gains; `[controller.<law>]` gains override
/// the presets; a law of another mechanism is refused naming the field and the
/// laws the scene takes (on the 3-RRR and on the gripper).
#[test]
fn the_3rrr_laws_are_named_and_compare_compares_them() {
    let out = tempfile::tempdir().unwrap();
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_mechlab"))
        .args(["compare", "parallel_3rrr_circle", "--controllers", "ik_joint_pd,computed_torque,ik_joint_pd{kp = 600.0}", "--no-frames", "--out"])
        .arg(out.path())
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let table: serde_json::Value = serde_json::from_slice(&std::fs::read(out.path().join("parallel_3rrr_circle-compare/table.json")).unwrap()).unwrap();
    let rows = table.as_array().expect("one row per point");
    let tracking = |i: usize| rows[i]["metrics"]["max_tracking_error"].as_f64().unwrap_or_else(|| panic!("row {i}: {}", rows[i]));
    let (pd, ct, stiff) = (tracking(0), tracking(1), tracking(2));
    eprintln!("3-RRR circle: ik_joint_pd {pd:.3e} m, computed_torque {ct:.3e} m, ik_joint_pd kp = 600 {stiff:.3e} m");
    assert!(ct < 0.1 * pd, "computed torque {ct:e} vs IK + PD {pd:e}");
    assert!(stiff < pd, "a stiffer PD tracks better: {stiff:e} vs {pd:e}");
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/catalog");
    let text = std::fs::read_to_string(dir.join("parallel_3rrr_circle.toml")).unwrap().replace("kind = \"computed_torque\"", "kind = \"tension_distribution\"");
    let Err(e) = scenes::catalog::AnyScene::parse(&text, &dir.join("parallel_3rrr_circle.toml")) else { panic!("a wire law on the 3-RRR is refused") };
    let e = e.to_string();
    assert!(e.contains("controller.kind") && e.contains("ik_joint_pd") && e.contains("computed_torque"), "{e}");
    // A gain put under [controller] itself, or a table for no law of the 3-RRR, is refused naming it.
    let circle = std::fs::read_to_string(dir.join("parallel_3rrr_circle.toml")).unwrap();
    for (extra, field) in [("kp = 600.0", "controller.kp"), ("[controller.grasp_force]\nkp = 1.0", "controller.grasp_force"), ("[controller.ik_joint_pd]\nkq = 1.0", "controller.ik_joint_pd")] {
        let text = circle.replace("kind = \"computed_torque\"", &format!("kind = \"computed_torque\"\n{extra}"));
        let Err(e) = scenes::catalog::AnyScene::parse(&text, &dir.join("parallel_3rrr_circle.toml")) else { panic!("{extra:?} is refused") };
        assert!(e.to_string().contains(field), "{extra:?}: {e}");
    }
    // The gripper names its law too; a serial-arm law is refused there.
    let gripper = dir.join("hand_two_finger_lift.toml");
    let text = std::fs::read_to_string(&gripper).unwrap();
    assert!(text.contains("kind = \"grasp_force\""));
    let Err(e) = scenes::catalog::AnyScene::parse(&text.replace("kind = \"grasp_force\"", "kind = \"force\""), &gripper) else { panic!("a serial-arm law on the gripper is refused") };
    let e = e.to_string();
    assert!(e.contains("controller.kind") && e.contains("grasp_force"), "{e}");
}

/// A §7 law is one file plus one registry line: a law registered only here
/// (joint PD on the IK angles without the θ̇_d feedforward, τ = Kp (θ_d − θ)
/// − Kd θ̇) runs the catalog's 3-RRR circle scene by name, through the one
/// loop, with no runner change; it is called once per tick, its
/// `[controller.<law>]` gains apply, and without the velocity feedforward it
/// lags the moving reference: it tracks worse than `ik_joint_pd` with the
/// same gains, which in turn is worse than `computed_torque`.
#[test]
fn a_3rrr_law_registered_in_a_test_runs_in_a_scene() {
    use std::sync::atomic::{AtomicUsize, Ordering};
    use mechanics::control::SensedState;
    use scenes::loops::parallel::{ParallelGains, PlateLaw, PlateTarget, LAWS};
    use scenes::loops::LawEntry;
    static CALLS: AtomicUsize = AtomicUsize::new(0);
    struct LaggingPd {
        kp: f64,
        kd: f64,
    }
    impl PlateLaw for LaggingPd {
        fn torques(&mut self, r: &PlateTarget<'_>, s: &SensedState, tau: &mut [f64]) -> Result<(), sim::SimError> {
            CALLS.fetch_add(1, Ordering::Relaxed);
            for i in 0..3 {
                tau[i] = self.kp * (r.theta[i] - s.q[i]) - self.kd * s.qd[i];
            }
            Ok(())
        }
    }
    LAWS.register(LawEntry::<dyn PlateLaw, ParallelGains> {
        name: "lagging_pd",
        section: "§7.1 (test)",
        summary: "τ = Kp (θ_d − θ) − Kd θ̇",
        build: |g| Box::new(LaggingPd { kp: g.kp, kd: g.kd }),
    });
    assert!(scenes::chapter7::laws_of("parallel_3rrr").contains(&"lagging_pd"));
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/catalog");
    let path = dir.join("parallel_3rrr_circle.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let tracking = |law: &str, extra: &str| {
        let out = tempfile::tempdir().unwrap();
        let scene = text.replace("kind = \"computed_torque\"", &format!("kind = \"{law}\"\n{extra}")).replace("max_tracking_error = 1e-3", "max_tracking_error = 1.0");
        let scene = scenes::catalog::AnyScene::parse(&scene, &path).unwrap();
        assert!(scene.run(out.path(), false, &mut FrameRenderer::default()).unwrap(), "{law}");
        let summary: serde_json::Value = serde_json::from_slice(&std::fs::read(out.path().join("parallel_3rrr_circle/summary.json")).unwrap()).unwrap();
        summary["metrics"]["max_tracking_error_m"].as_f64().unwrap()
    };
    let before = CALLS.load(Ordering::Relaxed);
    let lagging = tracking("lagging_pd", "");
    let ticks = CALLS.load(Ordering::Relaxed) - before;
    let (pd, ct) = (tracking("ik_joint_pd", ""), tracking("computed_torque", ""));
    let stiff = tracking("lagging_pd", "[controller.lagging_pd]\nkp = 600.0");
    eprintln!("3-RRR circle: lagging_pd {lagging:.3e} m ({ticks} calls), kp = 600 {stiff:.3e} m; ik_joint_pd {pd:.3e} m; computed_torque {ct:.3e} m");
    assert_eq!(ticks, 4000, "one call per 1 ms tick over 4 s");
    assert!(lagging > pd && pd > ct, "lagging {lagging:e}, ik_joint_pd {pd:e}, computed torque {ct:e}");
    assert!(stiff < lagging, "its [controller.lagging_pd] kp applies: {stiff:e} vs {lagging:e}");
}

/// A contact task for the 3-RRR plate (§7.1 + §9 (e)): the catalog's press
/// reaches 5 N within 2 % steady error under the `hybrid` law; at rest the
/// base torques are the statics of the closed chain, τ = Jᵀ w (virtual work,
/// ẋ = J θ̇) with w the measured contact wrench of the tool on the wall; a
/// position-only law never touches and fails `max_time_to_contact` (never a
/// silent pass); combinations that do not make sense are refused naming the
/// field.
#[test]
fn the_3rrr_plate_presses_a_wall_with_the_statics_of_the_closed_chain() {
    let scene = catalog("parallel_3rrr_press_wall.toml");
    let out = tempfile::tempdir().unwrap();
    let s = run(&scene, out.path());
    eprintln!("3-RRR press: {:?}", s.metrics);
    assert!(s.passed, "{:?}", s.checks);
    assert!(s.metrics["force_steady_error_n"] <= 0.02 * 5.0, "{:?}", s.metrics);
    assert!((s.metrics["force_steady_mean_n"] - 5.0).abs() <= 0.02 * 5.0);
    // The last row of log.csv: τ against Jᵀ w at the measured state.
    let log = std::fs::read_to_string(out.path().join("parallel_3rrr_press_wall/log.csv")).unwrap();
    let header: Vec<&str> = log.lines().next().unwrap().split(',').collect();
    let last: Vec<f64> = log.lines().last().unwrap().split(',').map(|v| v.parse().unwrap()).collect();
    let col = |name: &str| last[header.iter().position(|h| *h == name).unwrap_or_else(|| panic!("column {name}"))];
    let model = mechanics::parallel::parallel_3rrr();
    let theta = [col("theta_1"), col("theta_2"), col("theta_3")];
    let pose = mechanics::parallel::PlanarPose::new(col("x"), col("y"), col("phi"));
    let j = model.jacobian(&theta, &pose).unwrap();
    let statics = j.transpose() * nalgebra::Vector3::new(col("f_x"), col("f_y"), col("m_z"));
    let tau = nalgebra::Vector3::new(col("tau_1"), col("tau_2"), col("tau_3"));
    eprintln!("τ = {tau:?}, Jᵀw = {statics:?}");
    assert!((tau - statics).norm() <= 2e-3 * statics.norm(), "τ {tau:?} vs Jᵀ w {statics:?}");
    // A position-only law holds the start pose and never touches: the run fails its contact check.
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/catalog/parallel_3rrr_press_wall.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let pd = scenes::catalog::AnyScene::parse(&text.replace("kind = \"hybrid\"", "kind = \"ik_joint_pd\""), &path).unwrap();
    let out2 = tempfile::tempdir().unwrap();
    assert!(!pd.run(out2.path(), false, &mut FrameRenderer::default()).unwrap(), "a press that never touches fails");
    let summary: serde_json::Value = serde_json::from_slice(&std::fs::read(out2.path().join("parallel_3rrr_press_wall/summary.json")).unwrap()).unwrap();
    let contact = summary["checks"].as_array().unwrap().iter().find(|c| c["name"] == "max_time_to_contact").unwrap().clone();
    assert_eq!(contact["pass"], false, "{contact}");
    // A 12-bit force sensor with noise is in the loop: the log changes, the force still settles.
    let noisy = text.replace("[hand]", "[force_sensor]\nbits = 12\nrange = 20.0\nnoise_std = 0.02\nseed = 7\n\n[hand]");
    let noisy = scenes::catalog::AnyScene::parse(&noisy, &path).unwrap();
    let out3 = tempfile::tempdir().unwrap();
    assert!(noisy.run(out3.path(), false, &mut FrameRenderer::default()).unwrap(), "the press passes through a 12-bit sensor");
    let read = |d: &Path, f: &str| std::fs::read(d.join("parallel_3rrr_press_wall").join(f)).unwrap();
    assert_ne!(read(out.path(), "log.csv"), read(out3.path(), "log.csv"), "the force sensor changed nothing");
    let m: serde_json::Value = serde_json::from_slice(&read(out3.path(), "summary.json")).unwrap();
    let steady = m["metrics"]["force_steady_error_n"].as_f64().unwrap();
    eprintln!("3-RRR press through a 12-bit sensor with 0.02 N noise: steady error {steady:.3e} N");
    assert!(steady <= 0.02 * 5.0, "{steady}");
    // Refused at load, naming the field.
    let circle = std::fs::read_to_string(path.with_file_name("parallel_3rrr_circle.toml")).unwrap();
    let wire = std::fs::read_to_string(path.with_file_name("wire_planar_4_figure_eight.toml")).unwrap();
    let task = text.split("[task]").nth(1).unwrap().split("[controller]").next().unwrap();
    for (bad, field) in [
        (text.replace("surface = \"wall\"", "surface = \"door\""), "task.surface"),
        (text.replace("tool = [0.0, -0.08]", "tool = [0.0, -0.095]"), "task.start"),
        (text.replace("kind = \"press\"", "kind = \"slide\""), "task.kind"),
        (text.replace("[hand]\nradius = 0.01", "[spare]\nradius = 0.01"), "spare"),
        (format!("{circle}\n[task]{task}"), "reference"),
        (wire.replace("[reference]", &format!("[task]{task}\n[reference]")), "task"),
        (format!("{circle}\n[force_sensor]\nbits = 12\nrange = 20.0\n"), "force_sensor"),
    ] {
        let Err(e) = scenes::catalog::AnyScene::parse(&bad, &path) else { panic!("refused: {field}") };
        assert!(e.to_string().contains(field), "{field}: {e}");
    }
}

/// A §7 law's gains are the keys of its `[controller.<law>]` table, over the
/// mechanism's presets (`scenes/presets/<mechanism>.toml`) key by key: the
/// circle without any `[controller]` runs the 3-RRR's own law, `ik_joint_pd`,
/// on its presets, and logs byte for byte what the same law with the same
/// gains written out logs; a changed key changes the run; a gain of another
/// mechanism's law and the old `[gains]` table are refused naming the field.
/// The gripper's law takes its gains the same way.
#[test]
fn gains_are_controller_tables_over_the_mechanism_presets() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/catalog");
    let path = dir.join("parallel_3rrr_circle.toml");
    let text = std::fs::read_to_string(&path).unwrap().replace("max_tracking_error = 1e-3", "max_tracking_error = 1.0");
    let start = text.find("[controller]").unwrap();
    let end = text.find("[output]").unwrap();
    let log_of = |controller: &str| {
        let scene = format!("{}{controller}{}", &text[..start], &text[end..]);
        let scene = scenes::catalog::AnyScene::parse(&scene, &path).unwrap_or_else(|e| panic!("{controller}: {e}"));
        let out = tempfile::tempdir().unwrap();
        assert!(scene.run(out.path(), false, &mut FrameRenderer::default()).unwrap(), "{controller}");
        std::fs::read(out.path().join("parallel_3rrr_circle/log.csv")).unwrap()
    };
    let own = log_of("");
    let written = log_of("[controller]\nkind = \"ik_joint_pd\"\n\n[controller.ik_joint_pd]\nkp = 150.0\nkd = 3.0\n\n");
    let half = log_of("[controller]\nkind = \"ik_joint_pd\"\n\n[controller.ik_joint_pd]\nkd = 1.5\n\n");
    assert_eq!(own, written, "presets = the gains written out");
    assert_ne!(own, half, "a key of the table applies");
    let refused = |file: &str, from: &str, to: &str, field: &str, words: &str| {
        let path = dir.join(file);
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.contains(from), "{file}: {from}");
        let Err(e) = scenes::catalog::AnyScene::parse(&text.replacen(from, to, 1), &path) else { panic!("{file}: {to:?} is refused") };
        let e = e.to_string();
        assert!(e.contains(field) && e.contains(words), "{file}: {field} / {words}: {e}");
    };
    refused("parallel_3rrr_circle.toml", "kd = 3.0", "kd = 3.0\npretension = 5.0", "controller.computed_torque.pretension", "not a gain of the parallel_3rrr law computed_torque");
    refused("wire_planar_4_figure_eight.toml", "pretension = 20.0", "pretension = 20.0\nforce_gain = 0.5", "controller.tension_distribution.force_gain", "(its keys: kp, kd, pretension)");
    refused("parallel_3rrr_circle.toml", "[controller.computed_torque]", "[gains]", "gains", "keys of [controller.<law>]");
    refused("hand_two_finger_lift.toml", "[output]", "[gains]\ntip_kp = 100.0\n\n[output]", "gains", "keys of [controller.<law>]");
    refused("hand_two_finger_lift.toml", "[output]", "[controller.grasp_force]\ntip_kp = 0.0\n\n[output]", "controller.grasp_force.tip_kp", "must be > 0");
    refused("hand_two_finger_lift.toml", "[output]", "[controller.computed_torque]\nkp = 1.0\n\n[output]", "controller.computed_torque", "not a law of a hand_two_finger scene");
    // The gripper's table applies: no integral action on the internal force changes the run.
    let gripper = dir.join("hand_two_finger_lift.toml");
    let text = std::fs::read_to_string(&gripper).unwrap();
    let run_log = |text: &str| {
        let scene = scenes::catalog::AnyScene::parse(text, &gripper).unwrap();
        let out = tempfile::tempdir().unwrap();
        scene.run(out.path(), false, &mut FrameRenderer::default()).unwrap();
        std::fs::read(out.path().join("hand_two_finger_lift/log.csv")).unwrap()
    };
    let base = run_log(&text);
    assert_eq!(base, run_log(&text.replace("[output]", "[controller.grasp_force]\n\n[output]")), "an empty table is the defaults");
    assert_ne!(base, run_log(&text.replace("[output]", "[controller.grasp_force]\ninternal_ki = 0.0\n\n[output]")), "internal_ki applies");
}

/// `mechlab compare` on the 3-RRR press compares the press's own checks
/// (its summary has no serial-arm contact figures): the hybrid law reaches
/// the force, the position-only law never touches.
#[test]
fn compare_on_the_3rrr_press_tabulates_its_checks() {
    let out = tempfile::tempdir().unwrap();
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_mechlab"))
        .args(["compare", "parallel_3rrr_press_wall", "--controllers", "hybrid,ik_joint_pd", "--no-frames", "--out"])
        .arg(out.path())
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(1), "a point fails: {}", String::from_utf8_lossy(&run.stderr));
    let table: serde_json::Value = serde_json::from_slice(&std::fs::read(out.path().join("parallel_3rrr_press_wall-compare/table.json")).unwrap()).unwrap();
    let rows = table.as_array().unwrap();
    let figure = |i: usize, m: &str| rows[i]["metrics"][m].as_f64().unwrap_or_else(|| panic!("row {i} {m}: {}", rows[i]));
    assert!(figure(0, "max_force_steady_error") < 0.1, "{}", rows[0]);
    assert!(figure(0, "max_time_to_contact") < 1.0, "{}", rows[0]);
    // Never touched: no contact time (∞, null in JSON), and the full 5 N error.
    assert!(rows[1]["metrics"]["max_time_to_contact"].is_null() && figure(1, "max_force_steady_error") == 5.0, "{}", rows[1]);
}
