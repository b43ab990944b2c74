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
        assert_eq!(stops.len(), 1, "{file}: the stop latches: {stops:?}");
        let (time, text) = (stops[0]["time"].as_f64().unwrap(), stops[0]["cause"].as_str().unwrap());
        assert!(text.contains("abnormal stop") && text.contains(cause), "{file}: {text}");
        assert!(time > 0.2 && time < duration - STOP_COAST, "{file}: stop at {time} s");
        assert_eq!(s["metrics"]["abnormal_stops"], 1.0, "{file}");
        let c = check(&s, "max_abnormal_stops");
        assert!(c["value"] == 1.0 && c["threshold"] == 0.0 && c["pass"] == false && c["unit"] == "count", "{file}: {c}");
        // The run ends STOP_COAST after the stop, to the tick.
        let (header, rows) = log(&dir);
        let last = rows.last().unwrap()[0];
        assert!((last - (time + STOP_COAST)).abs() <= 1.5 * dt, "{file}: last row at {last} s, stop at {time} s");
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
            assert!(s["metrics"]["force_steady_error_n"].is_null(), "{file}: {}", s["metrics"]);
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
            assert!(cause.contains("velocity") && cause.contains("> 1"), "{cause}");
            assert!(c["pass"] == false && c["value"] == 1.0, "{c}");
            assert!((last - (time + STOP_COAST)).abs() <= 1.5e-3, "obstacle: log ends at {last} s, stop at {time} s");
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
    // The step settings live in [simulation] for every mechanism.
    refused("parallel_3rrr_circle.toml", edited("parallel_3rrr_circle.toml", &[("[simulation]\nduration = 4.0\n", "duration = 4.0\n[simulation]\n")]), "duration", "under [simulation]");
    refused("parallel_3rrr_circle.toml", edited("parallel_3rrr_circle.toml", &[("substeps = 2\n", ""), ("[controller.computed_torque]", "[gains]\nsubsteps = 2\n\n[controller.computed_torque]")]), "gains.substeps", "under [simulation]");
    refused("hand_two_finger_lift.toml", edited("hand_two_finger_lift.toml", &[("lift_time = 1.5\n", "lift_time = 1.5\nhold_time = 5.5\n")]), "task.hold_time", "[simulation] duration");
    let old_plan = edited("hand_two_finger_lift.toml", &[("[task]\nkind = \"grasp_and_lift\"\n", "[plan]\n")]);
    refused("hand_two_finger_lift.toml", old_plan, "plan", "the scene's [task] with kind = \"grasp_and_lift\"");
    let old_parts = edited("hand_two_finger_lift.toml", &[("[task]", "[gripper]\nmu = 0.5\n\n[task]")]);
    refused("hand_two_finger_lift.toml", old_parts, "gripper", "are [mechanism] keys");
    refused("hand_two_finger_lift.toml", edited("hand_two_finger_lift.toml", &[("kind = \"grasp_and_lift\"", "kind = \"press\"")]), "task.kind", "\"grasp_and_lift\"");
    refused("hand_two_finger_lift.toml", edited("hand_two_finger_lift.toml", &[("duration = 8.1", "duration = 2.6")]), "simulation.duration", "= 2.6 s (the rest of the run is the hold)");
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
