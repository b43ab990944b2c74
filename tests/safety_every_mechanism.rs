//! §1 abnormal stop and `[simulation]` in every scene kind: the §7 3-RRR
//! (circle and press), its §8.3 actuated-elbow variant, the §7.3 wire body,
//! the §7.2 gripper and the §8.1 redundancy variants take `[safety]` as a
//! serial arm's scene does. A limit the catalog run crosses cuts the drivers
//! (the wire tensions drop to zero), ends the run `STOP_COAST` later, names
//! its time and joint in `summary.json` and fails `max_abnormal_stops`;
//! limits the run never reaches leave `log.csv` byte-identical to the run
//! without `[safety]`. Keys a mechanism cannot have, and the step settings
//! and gripper sections written where they used to be, are refused naming
//! the field and its new place.

use std::path::{Path, PathBuf};

use scenes::catalog::AnyScene;
use scenes::loops::STOP_COAST;
use scenes::runner::FrameRenderer;

mod common;
use common::{catalog as catalog_path, edited_text as edited};


/// Runs scene text (as the file `file` of the catalog) without frames into
/// `out`: whether it passed, its `summary.json` and its folder.
fn run(text: &str, file: &str, out: &Path) -> (bool, serde_json::Value, PathBuf) {
    let scene = AnyScene::parse(text, &catalog_path(file)).unwrap_or_else(|e| panic!("{file}: {e}"));
    let passed = scene.run(out, false, &mut FrameRenderer::default()).unwrap();
    let dir = out.join(scene.name());
    let summary = serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    (passed, summary, dir)
}

/// `log.csv` of `dir` as its header and rows of numbers.
fn log(dir: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(dir.join("log.csv")).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    (header, lines.map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect())
}

fn check<'a>(summary: &'a serde_json::Value, name: &str) -> &'a serde_json::Value {
    summary["checks"].as_array().unwrap().iter().find(|c| c["name"] == name).unwrap_or_else(|| panic!("no check {name}: {summary}"))
}

/// Appends a `[safety]` table to the scene text.
fn with_safety(text: &str, safety: &str) -> String {
    format!("{text}\n[safety]\n{safety}\n")
}

#[test]
fn a_crossed_limit_stops_every_mechanism_names_the_joint_and_fails_the_run() {
    // (scene, [safety], words of the cause, simulated time [s], physics step [s])
    let cases = [
        // Base joints reach 0.61 rad/s on the circle (≤ 0.50 in the first 0.2 s).
        ("parallel_3rrr_circle.toml", "velocity = [0.55, 0.55, 0.55]", "(base of arm ", 4.0),
        ("parallel_3rrr_preload.toml", "velocity = [0.55, 0.55, 0.55, 10.0, 10.0, 10.0]", "(base of arm ", 4.0),
        // The impact peaks at 42 N, the press holds 5 N.
        ("parallel_3rrr_press_wall.toml", "hand_force = 20.0", "hand force", 1.5),
        // Wire 1 reaches 25.5 N on the figure eight (≤ 24.0 N in the first 0.2 s).
        ("wire_planar_4_figure_eight.toml", "effort = [25.0, 25.0, 25.0, 25.0]", "(winch ", 4.0),
        // The squeeze and lift ask up to 0.16 N·m of the finger bases (0.015 while closing).
        ("hand_two_finger_lift.toml", "effort = [0.1, 0.1, 0.1, 0.1]", "(finger ", 8.1),
    ];
    let dt = 1e-3;
    for (file, safety, cause, duration) in cases {
        let out = tempfile::tempdir().unwrap();
        let (passed, s, dir) = run(&with_safety(&edited(file, &[]), safety), file, out.path());
        assert!(!passed, "{file}: a stop must fail the run: {s}");
        let stops = s["stop_events"].as_array().unwrap_or_else(|| panic!("{file}: no stop_events: {s}"));
        // The stop latches: one per run (the preload scene also runs without its preload).
        let runs = if file.starts_with("parallel_3rrr_preload") { 2 } else { 1 };
        assert_eq!(stops.len(), runs, "{file}: {stops:?}");
        let (time, text) = (stops[0]["time"].as_f64().unwrap(), stops[0]["cause"].as_str().unwrap());
        assert!(text.contains("abnormal stop") && text.contains(cause), "{file}: {text}");
        assert!(time > 0.2 && time < duration - STOP_COAST, "{file}: stop at {time} s");
        assert_eq!(s["metrics"]["abnormal_stops"], runs as f64, "{file}");
        let c = check(&s, "max_abnormal_stops");
        assert!(c["value"] == runs as f64 && c["threshold"] == 0.0 && c["pass"] == false && c["unit"] == "count", "{file}: {c}");
        // The run ends STOP_COAST after the stop, to the tick.
        let (header, rows) = log(&dir);
        let last = rows.last().unwrap()[0];
        assert!((last - (time + STOP_COAST)).abs() <= 0.5 * dt, "{file}: last row at {last} s, stop at {time} s");
        assert!(s["ended_early"] == true && (s["duration"].as_f64().unwrap() - last).abs() <= 0.5 * dt, "{file}: {s}");
        // The drives_on column reads 1 up to the stop and 0 after it.
        let on = header.iter().position(|h| h == "drives_on").unwrap();
        assert!(rows.iter().all(|r| (r[on] == 1.0) == (r[0] < time - 0.5 * dt)), "{file}: drives_on against the stop at {time} s");
        eprintln!("{file}: {text}; log ends at {last} s of {duration} s");
        if file.starts_with("wire") {
            // The winches' drivers are cut: every applied tension is zero from the tick after the stop.
            let cols: Vec<usize> = (0..header.len()).filter(|&i| header[i].starts_with("tension_")).collect();
            assert_eq!(cols.len(), 4);
            let after: Vec<&Vec<f64>> = rows.iter().filter(|r| r[0] > time + 0.5 * dt).collect();
            assert!(after.len() >= 40, "{file}: {} rows after the stop", after.len());
            assert!(after.iter().all(|r| cols.iter().all(|&i| r[i] == 0.0)), "{file}: a tension after the cut");
            let before = rows.iter().rev().find(|r| r[0] < time - 0.5 * dt).unwrap();
            assert!(cols.iter().all(|&i| before[i] > 1.0), "{file}: slack before the stop: {before:?}");
        }
        if file.starts_with("parallel_3rrr_press") {
            // No steady window was reached: no steady force to pass.
            assert!(s["metrics"].get("force_steady_error_n").is_some_and(|v| v.is_null()), "{file}: {}", s["metrics"]);
        }
    }
}

#[test]
fn limits_the_run_never_reaches_change_nothing_but_the_stop_books() {
    let cases = [
        ("parallel_3rrr_circle.toml", "effort = [1.0, 1.0, 1.0]\nvelocity = [50.0]"),
        ("parallel_3rrr_press_wall.toml", "hand_force = 100.0"),
        ("wire_planar_4_figure_eight.toml", "effort = [100.0, 100.0, 100.0, 100.0]"),
        ("hand_two_finger_lift.toml", "effort = [1.0, 1.0, 1.0, 1.0]"),
    ];
    for (file, safety) in cases {
        let safety = safety.replace("[50.0]", if file.contains("circle") { "[50.0, 50.0, 50.0]" } else { "[50.0]" });
        let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
        let plain = edited(file, &[]);
        let (p0, s0, d0) = run(&plain, file, a.path());
        let (p1, s1, d1) = run(&with_safety(&plain, &safety), file, b.path());
        assert!(p0 && p1, "{file}: {s1}");
        assert_eq!(std::fs::read(d0.join("log.csv")).unwrap(), std::fs::read(d1.join("log.csv")).unwrap(), "{file}: log.csv changed");
        assert!(s1.get("stop_events").is_none() && s0.get("stop_events").is_none(), "{file}");
        assert_eq!(s1["metrics"]["abnormal_stops"], 0.0, "{file}");
        assert!(s0["metrics"].get("abnormal_stops").is_none(), "{file}");
        assert_eq!(check(&s1, "max_abnormal_stops")["pass"], true, "{file}");
    }
}

#[test]
fn each_redundancy_variant_has_its_own_abnormal_stop() {
    // planar_rrr_redundancy: only the obstacle variant swings joint 2 past
    // 1 rad/s (1.29 rad/s in the catalog run; the others stay ≤ 0.87).
    let file = "planar_rrr_redundancy.toml";
    let out = tempfile::tempdir().unwrap();
    let (passed, s, dir) = run(&with_safety(&edited(file, &[]), "velocity = [1.0, 1.0, 1.0]"), file, out.path());
    assert!(!passed);
    for row in s["table"]["rows"].as_array().unwrap() {
        let variant = row["variant"].as_str().unwrap();
        let c = check(&s, &format!("max_abnormal_stops[{variant}]"));
        let (_, rows) = log(&dir.join(variant));
        let last = rows.last().unwrap()[0];
        if variant == "obstacle" {
            let stops = row["stop_events"].as_array().unwrap();
            let (time, cause) = (stops[0]["time"].as_f64().unwrap(), stops[0]["cause"].as_str().unwrap());
            assert!(cause.contains("velocity") && cause.contains("outside ±1"), "{cause}");
            assert!(c["pass"] == false && c["value"] == 1.0, "{c}");
            assert!((last - (time + STOP_COAST)).abs() <= 0.5e-3, "obstacle: log ends at {last} s, stop at {time} s");
            // A variant that did not finish its task has no figures to rank it by.
            for key in ["min_joint_margin", "min_manipulability", "max_hand_error", "effort", "min_obstacle_distance"] {
                assert!(row.get(key).is_some_and(|v| v.is_null()), "obstacle: {key} = {}", row[key]);
            }
            assert_eq!(check(&s, "min_obstacle_distance[obstacle]")["pass"], false);
        } else {
            assert!(row.get("stop_events").is_none(), "{variant}: {row}");
            assert_eq!(c["pass"], true, "{variant}");
            assert!((last - 2.5).abs() < 1e-9, "{variant}: the run ended early at {last} s");
        }
    }
}

#[test]
fn safety_and_simulation_keys_a_mechanism_cannot_take_are_refused_naming_the_field() {
    let refused = |file: &str, text: String, field: &str, words: &str| {
        let e = AnyScene::parse(&text, &catalog_path(file)).map(|_| ()).unwrap_err().to_string();
        assert!(e.contains(field) && e.contains(words), "{file}: {field} / {words:?} not in: {e}");
    };
    let circle = || edited("parallel_3rrr_circle.toml", &[]);
    refused("parallel_3rrr_circle.toml", with_safety(&circle(), "joint_limit = true"), "safety.joint_limit", "no position limits");
    refused("parallel_3rrr_circle.toml", with_safety(&circle(), "hand_force = 5.0"), "safety.hand_force", "only in a contact task");
    refused("parallel_3rrr_circle.toml", with_safety(&circle(), "effort = [1.0]"), "safety.effort", "needs 3 entries");
    refused("parallel_3rrr_circle.toml", with_safety(&circle(), "velocity = [1.0, -1.0, 1.0]"), "safety.velocity", "must be > 0");
    refused("parallel_3rrr_preload.toml", with_safety(&edited("parallel_3rrr_preload.toml", &[]), "effort = [1.0, 1.0, 1.0]"), "safety.effort", "needs 6 entries");
    refused("wire_planar_4_figure_eight.toml", with_safety(&edited("wire_planar_4_figure_eight.toml", &[]), "hand_force = 5.0"), "safety.hand_force", "contact task");
    refused("hand_two_finger_lift.toml", with_safety(&edited("hand_two_finger_lift.toml", &[]), "hand_force = 5.0"), "safety.hand_force", "no wrist force sensor");
    refused("hand_two_finger_lift.toml", with_safety(&edited("hand_two_finger_lift.toml", &[]), "joint_limit = 0.1"), "safety.joint_limit", "no position limits");
    refused("parallel_3rrr_circle.toml", edited("parallel_3rrr_circle.toml", &[("[checks]\n", "[checks]\nmax_abnormal_stops = 0\n")]), "checks.max_abnormal_stops", "add a [safety] table");
    // A serial contact task too: without [safety] no stop can happen, so the check could never fail.
    refused("rr_press_wall.toml", edited("rr_press_wall.toml", &[("[checks]\n", "[checks]\nmax_abnormal_stops = 0\n")]), "checks.max_abnormal_stops", "add a [safety] table");
    // A check the mechanism does not compute, a gain its law does not read, and a force law without a surface.
    refused("parallel_3rrr_circle.toml", edited("parallel_3rrr_circle.toml", &[("[checks]\n", "[checks]\nmin_tension = 1.0\n")]), "checks.min_tension", "not computed by parallel_3rrr scene");
    refused("parallel_3rrr_press_wall.toml", edited("parallel_3rrr_press_wall.toml", &[("[checks]\n", "[checks]\nmax_tracking_error = 1.0\n")]), "checks.max_tracking_error", "a 3-RRR contact task");
    refused("parallel_3rrr_circle.toml", edited("parallel_3rrr_circle.toml", &[("[output]", "[controller.ik_joint_pd]\nforce_gain = 0.5\n\n[output]")]), "controller.ik_joint_pd.force_gain", "its keys: kp, kd");
    refused("parallel_3rrr_circle.toml", edited("parallel_3rrr_circle.toml", &[("kind = \"computed_torque\"", "kind = \"hybrid\"")]), "controller.kind", "needs a contact task");
    // The step settings live in [simulation] for every mechanism.
    refused("parallel_3rrr_circle.toml", edited("parallel_3rrr_circle.toml", &[("[simulation]\nduration = 4.0\n", "duration = 4.0\n[simulation]\n")]), "duration", "under [simulation]");
    refused("parallel_3rrr_circle.toml", edited("parallel_3rrr_circle.toml", &[("substeps = 2\n", ""), ("[controller.computed_torque]", "[gains]\nsubsteps = 2\n\n[controller.computed_torque]")]), "gains.substeps", "under [simulation]");
    refused("hand_two_finger_lift.toml", edited("hand_two_finger_lift.toml", &[("lift_time = 1.5\n", "lift_time = 1.5\nhold_time = 5.5\n")]), "task.hold_time", "[simulation] duration");
    let old_plan = edited("hand_two_finger_lift.toml", &[("[task]\nkind = \"grasp_and_lift\"\n", "[plan]\n")]);
    refused("hand_two_finger_lift.toml", old_plan, "plan", "the scene's [task] with kind = \"grasp_and_lift\"");
    let old_parts = edited("hand_two_finger_lift.toml", &[("[task]", "[gripper]\nmu = 0.5\n\n[task]")]);
    refused("hand_two_finger_lift.toml", old_parts, "gripper", "are [mechanism] keys");
    refused("hand_two_finger_lift.toml", edited("hand_two_finger_lift.toml", &[("kind = \"grasp_and_lift\"", "kind = \"press\"")]), "task.kind", "\"grasp_and_lift\"");
    refused("hand_two_finger_lift.toml", edited("hand_two_finger_lift.toml", &[("duration = 8.1", "duration = 2.6")]), "simulation.duration", "= 2.6 s by at least one step (the rest of the run is the hold)");
    refused("wire_planar_4_figure_eight.toml", edited("wire_planar_4_figure_eight.toml", &[("dt = 0.001\n", "dt = 0.001\nsubsteps = 2\n")]), "simulation.substeps", "one physics step per tick");
    refused("parallel_3rrr_circle.toml", edited("parallel_3rrr_circle.toml", &[("dt = 0.001\n", "dt = 0.001\ncontrol_rate = 500.0\n")]), "control_rate", "unknown field");
    // Every missing key of [simulation] at once, with its position.
    let text = edited("parallel_3rrr_circle.toml", &[("duration = 4.0\ndt = 0.001\n", "")]);
    let line = text.lines().position(|l| l == "[simulation]").unwrap() + 1;
    refused(
        "parallel_3rrr_circle.toml",
        text,
        &format!("simulation.duration (line {line}, column 1), simulation.dt (line {line}, column 1)"),
        "required keys missing",
    );
}

#[test]
fn the_gripper_holds_until_the_end_of_its_simulation() {
    // The hold is the rest of [simulation] duration: 1.05 s of hold instead of 5.5 s.
    let file = "hand_two_finger_lift.toml";
    let out = tempfile::tempdir().unwrap();
    let (passed, s, dir) = run(&edited(file, &[("duration = 8.1", "duration = 3.65")]), file, out.path());
    let (header, rows) = log(&dir);
    let phase = header.iter().position(|h| h == "phase").unwrap();
    let hold: Vec<&Vec<f64>> = rows.iter().filter(|r| r[phase] == 3.0).collect();
    assert!((rows.last().unwrap()[0] - 3.65).abs() < 1e-9 && s["duration"] == 3.65, "{s}");
    assert!((hold.len() as f64 * 1e-3 - 1.05).abs() <= 2e-3, "{} hold ticks", hold.len());
    assert!(passed, "{}", s["checks"]);
}

/// A scene may allow stops (`checks.max_abnormal_stops`), but the figures of
/// a window the run never reached are not made up: they are NaN (`null` in
/// `summary.json`) and their checks fail; the summary gives the time
/// actually simulated and says the run ended early.
#[test]
fn figures_of_a_window_the_stopped_run_never_reached_are_none_and_fail() {
    let cases = [
        // Stops at 0.271 s, before the 1 s settle window of the tracking and backlash figures.
        ("parallel_3rrr_preload.toml", "velocity = [0.55, 0.55, 0.55, 10.0, 10.0, 10.0]", &["max_tracking_error_m", "backlash_sign_changes"][..], "max_tracking_error"),
        // Stops at 1.005 s, before the hold (2.6 s) of the slip, cone and prediction figures.
        ("hand_two_finger_lift.toml", "effort = [0.1, 0.1, 0.1, 0.1]", &["max_slip_hold_m", "min_cone_margin_n", "max_prediction_error"][..], "max_slip"),
    ];
    for (file, safety, none, failing) in cases {
        // The preload scene also runs without its preload for comparison: that run stops too.
        let text = with_safety(&edited(file, &[("[checks]\n", "[checks]\nmax_abnormal_stops = 2\n")]), safety);
        let out = tempfile::tempdir().unwrap();
        let (passed, s, _) = run(&text, file, out.path());
        assert!(!passed, "{file}: {s}");
        assert_eq!(check(&s, "max_abnormal_stops")["pass"], true, "{file}: the stops are allowed");
        if file.starts_with("parallel_3rrr_preload") {
            let causes: Vec<&str> = s["stop_events"].as_array().unwrap().iter().map(|e| e["cause"].as_str().unwrap()).collect();
            assert!(causes.len() == 2 && causes[1].starts_with("run without preload: t = "), "{causes:?}");
            assert!(s["metrics"].get("max_tracking_error_no_preload_m").is_some_and(|v| v.is_null()), "{}", s["metrics"]);
        }
        for key in none {
            assert!(s["metrics"].get(*key).is_some_and(|v| v.is_null()), "{file}: {key} = {}", s["metrics"][key]);
        }
        assert_eq!(check(&s, failing)["pass"], false, "{file}: {failing}");
        assert!(s["ended_early"] == true && s["duration"].as_f64().unwrap() < 1.1, "{file}: {}", s["duration"]);
    }
}

/// The joint-space task of a serial arm stops the same way: `rr_computed_torque`
/// swings its joints past 0.3 rad/s; the stop fails the run (default
/// `max_abnormal_stops = 0` with `[safety]`) and the log coasts `STOP_COAST`.
#[test]
fn a_joint_space_run_stops_coasts_and_fails_like_every_other_kind() {
    let file = "rr_computed_torque.toml";
    let text = with_safety(&edited(file, &[]), "velocity = [0.3, 0.3]");
    let scene = AnyScene::parse(&text, &catalog_path(file)).unwrap();
    let out = tempfile::tempdir().unwrap();
    assert!(!scene.run(out.path(), false, &mut FrameRenderer::default()).unwrap());
    let dir = out.path().join(scene.name());
    let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let c = check(&s, "max_abnormal_stops");
    assert!(c["value"] == 1.0 && c["pass"] == false, "{c}");
    let stop = s["warnings"].as_array().unwrap().iter().filter_map(|w| w.as_str()).find(|w| w.contains("abnormal stop")).unwrap().to_string();
    let time: f64 = stop.trim_start_matches("t = ").split(' ').next().unwrap().parse().unwrap();
    let (_, rows) = log(&dir);
    let last = rows.last().unwrap()[0];
    assert!((last - (time + STOP_COAST)).abs() <= 0.5e-3, "{stop}: log ends at {last} s");
    let plain = AnyScene::parse(&edited(file, &[]), &catalog_path(file)).unwrap();
    let out2 = tempfile::tempdir().unwrap();
    assert!(plain.run(out2.path(), false, &mut FrameRenderer::default()).unwrap(), "without [safety] the catalog scene passes");
}
