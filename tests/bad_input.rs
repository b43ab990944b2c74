//! Bad input and faults (issue 15), through the built binary: nothing outside
//! `--out` is touched, runs into one `--out` are exclusive, a kill at any
//! point of the commit leaves a complete folder, divergence and non-finite
//! figures are errors, and no input makes it panic.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn catalog(file: &str) -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/catalog").join(file)).unwrap()
}

fn mechlab(args: &[&str], cwd: &Path, env: &[(&str, &str)]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_mechlab"));
    c.args(args).current_dir(cwd);
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().unwrap()
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

/// A short (0.1 s) RR computed-torque scene named `name`.
fn quick_rr(name: &str) -> String {
    catalog("rr_computed_torque.toml")
        .replace("name = \"rr_computed_torque\"", &format!("name = \"{name}\""))
        .replace("duration = 4.0", "duration = 0.1")
}

/// Writes `body` as `<dir>/<file>` and returns its path as a string.
fn write(dir: &Path, file: &str, body: &str) -> String {
    let p = dir.join(file);
    std::fs::write(&p, body).unwrap();
    p.to_str().unwrap().to_string()
}

/// Every entry under `dir`, relative, sorted (to prove nothing else changed).
fn tree(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            out.push(p.strip_prefix(dir).unwrap().to_path_buf());
            if p.is_dir() {
                stack.push(p);
            }
        }
    }
    out.sort();
    out
}

/// The entries directly in `dir`.
fn top(dir: &Path) -> Vec<PathBuf> {
    tree(dir).into_iter().filter(|p| p.components().count() == 1).collect()
}

/// Unsafe names are refused in every scene kind, naming the field `name`,
/// before anything is written; a sentinel inside and beside `--out` survives.
#[test]
fn unsafe_scene_names_are_refused_in_every_kind() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    std::fs::create_dir_all(out.join("keep")).unwrap();
    std::fs::write(out.join("keep/sentinel"), "x").unwrap();
    std::fs::create_dir_all(dir.path().join("victim")).unwrap();
    std::fs::write(dir.path().join("victim/sentinel"), "x").unwrap();
    let before = tree(dir.path());
    let victim = dir.path().join("victim");
    let kinds = [
        ("rr_computed_torque.toml", "rr_computed_torque"),
        ("rr_press_wall.toml", "rr_press_wall"),
        ("parallel_3rrr_circle.toml", "parallel_3rrr_circle"),
        ("hand_two_finger_lift.toml", "hand_two_finger_lift"),
        ("planar_rrr_redundancy.toml", "planar_rrr_redundancy"),
    ];
    let long = "a".repeat(101);
    let bad = ["", ".", "..", victim.to_str().unwrap(), "a/../../victim", "../victim", "-rf", ".hidden", "a\\\\b", "x\\u0001y", &long];
    for (file, name) in kinds {
        let body = catalog(file);
        for b in bad {
            let scene = write(dir.path(), "s.toml", &body.replace(&format!("name = \"{name}\""), &format!("name = \"{b}\"")));
            let o = mechlab(&["run", &scene, "--no-frames", "--out", "o"], dir.path(), &[]);
            let t = text(&o);
            assert_eq!(o.status.code(), Some(2), "{file} name = {b:?}: {t}");
            assert!(t.contains("name = ") && t.contains("letters, digits"), "{file} {b:?}: {t}");
        }
    }
    std::fs::remove_file(dir.path().join("s.toml")).unwrap();
    assert_eq!(tree(dir.path()), before, "a refused scene changed the file system");
}

/// A second run of a scene whose lock is held is refused, naming the holder;
/// the first run completes untouched.
#[test]
fn concurrent_run_into_one_out_is_refused_naming_the_other_process() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write(dir.path(), "a.toml", &quick_rr("shared"));
    let first = Command::new(env!("CARGO_BIN_EXE_mechlab"))
        .args(["run", &scene, "--no-frames", "--out", "o"])
        .current_dir(dir.path())
        .env("MECHLAB_FAULT", "sleep_after_lock")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let lock = dir.path().join("o/.locks/shared.lock");
    let t0 = std::time::Instant::now();
    while !std::fs::read_to_string(&lock).is_ok_and(|s| s.trim() == first.id().to_string()) {
        assert!(t0.elapsed().as_secs() < 30, "the first run never took the lock");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let second = mechlab(&["run", &scene, "--no-frames", "--out", "o"], dir.path(), &[]);
    let t = text(&second);
    assert_eq!(second.status.code(), Some(2), "{t}");
    assert!(t.contains(&format!("process {}", first.id())) && t.contains("--out"), "{t}");
    let first = first.wait_with_output().unwrap();
    assert!(first.status.code().is_some_and(|c| c <= 1), "{}", text(&first));
    let summary = std::fs::read_to_string(dir.path().join("o/shared/summary.json")).unwrap();
    assert!(summary.contains("\"scene\": \"shared\""));
    let staged: Vec<_> = tree(&dir.path().join("o")).into_iter().filter(|p| p.to_string_lossy().contains(".partial")).collect();
    assert!(staged.is_empty(), "{staged:?}");
}

/// A kill between "old → aside" and "new → final" leaves the complete old
/// folder (as the aside); the next run names it, restores it and replaces it.
/// A kill before the swap leaves the old folder in place and a staging folder
/// the next run names and removes.
#[test]
fn kill_during_commit_leaves_a_complete_folder() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write(dir.path(), "k.toml", &quick_rr("killme"));
    let ok = mechlab(&["run", &scene, "--no-frames", "--out", "o"], dir.path(), &[]);
    assert!(ok.status.code().is_some_and(|c| c <= 1), "{}", text(&ok));
    let log0 = std::fs::read(dir.path().join("o/killme/log.csv")).unwrap();

    let killed = mechlab(&["run", &scene, "--no-frames", "--out", "o"], dir.path(), &[("MECHLAB_FAULT", "after_aside")]);
    assert_eq!(killed.status.code(), None, "the fault hook aborts: {}", text(&killed));
    let out = dir.path().join("o");
    assert!(!out.join("killme").exists());
    let aside: Vec<PathBuf> = top(&out).into_iter().filter(|p| p.to_string_lossy().starts_with("killme.old-")).collect();
    assert_eq!(aside.len(), 1, "{:?}", tree(&out));
    assert_eq!(std::fs::read(out.join(&aside[0]).join("log.csv")).unwrap(), log0, "the aside is the complete old folder");
    assert!(out.join(&aside[0]).join("summary.json").is_file());

    let killed = mechlab(&["run", &scene, "--no-frames", "--out", "o"], dir.path(), &[("MECHLAB_FAULT", "after_stage")]);
    assert_eq!(killed.status.code(), None);
    assert!(text(&killed).contains("restoring it"), "{}", text(&killed));
    assert_eq!(std::fs::read(out.join("killme/log.csv")).unwrap(), log0, "old folder restored, complete");

    let again = mechlab(&["run", &scene, "--no-frames", "--out", "o"], dir.path(), &[]);
    let t = text(&again);
    assert!(again.status.code().is_some_and(|c| c <= 1), "{t}");
    assert!(t.contains("removing") && t.contains("killme.partial-"), "{t}");
    assert_eq!(std::fs::read(out.join("killme/log.csv")).unwrap(), log0, "deterministic rerun");
    let left: Vec<_> = top(&out).into_iter().filter(|p| p.to_string_lossy().contains("killme.")).collect();
    assert!(left.is_empty(), "{left:?}");
}

/// Puma 560 at dt = 1 s diverges: exit 2, the message names the tick, the
/// quantity and the step as the likely cause; `.failed/` keeps the log.
#[test]
fn puma_at_one_second_steps_is_a_divergence_error() {
    let dir = tempfile::tempdir().unwrap();
    let body = catalog("puma560_computed_torque.toml").replace("dt = 0.001", "dt = 1.0").replace("control_rate = 1000.0", "control_rate = 1.0");
    let scene = write(dir.path(), "p.toml", &body);
    let o = mechlab(&["run", &scene, "--no-frames", "--out", "o"], dir.path(), &[]);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(2), "{t}");
    assert!(t.contains("diverged at tick") && t.contains("dt = 1 s") && t.contains("natural period"), "{t}");
    let failed = dir.path().join("o/puma560_computed_torque.failed");
    assert!(failed.join("log.csv").is_file(), "{t}");
    let summary = std::fs::read_to_string(failed.join("summary.json")).unwrap();
    assert!(summary.contains("diverged"), "{summary}");
    assert!(!dir.path().join("o/puma560_computed_torque").exists());
}

/// A 1e9 N press blows the energy up: a divergence error, not a failed check.
#[test]
fn huge_press_force_is_a_divergence_error() {
    let dir = tempfile::tempdir().unwrap();
    let body = catalog("rr_press_wall.toml").replace("force = 10.0", "force = 1e9").replace("range = 100.0", "range = 1e10");
    let scene = write(dir.path(), "f.toml", &body);
    let o = mechlab(&["run", &scene, "--no-frames", "--out", "o"], dir.path(), &[]);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(2), "{t}");
    assert!(t.contains("diverged at tick"), "{t}");
}

/// Non-finite or negative thresholds are refused at load in every kind.
#[test]
fn non_finite_thresholds_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    for (file, from, to, key) in [
        ("rr_computed_torque.toml", "max_tracking_error = 1e-3", "max_tracking_error = nan", "checks.max_tracking_error"),
        ("hand_two_finger_lift.toml", "max_slip = 1e-3", "max_slip = inf", "checks.max_slip"),
        ("parallel_3rrr_circle.toml", "max_fk_gap = 1e-4", "max_fk_gap = -1.0", "checks.max_fk_gap"),
        ("planar_rrr_redundancy.toml", "max_hand_error = 2e-3", "max_hand_error = -inf", "checks.max_hand_error"),
    ] {
        let body = catalog(file);
        assert!(body.contains(from), "{file}");
        let scene = write(dir.path(), "t.toml", &body.replacen(from, to, 1));
        let o = mechlab(&["run", &scene, "--no-frames", "--out", "o"], dir.path(), &[]);
        let t = text(&o);
        assert_eq!(o.status.code(), Some(2), "{file}: {t}");
        assert!(t.contains(key) && t.contains("finite"), "{file}: {t}");
    }
}

/// Inputs that crashed the engine or exhausted memory are refused at load,
/// naming the field (exit 2, no panic).
#[test]
fn crash_inputs_are_refused_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    for (file, from, to, field) in [
        ("rr_press_wall.toml", "size = [0.1, 0.6, 0.3]", "size = [1e308, 0.6, 0.3]", "environment.box[0].size"),
        ("hand_two_finger_lift.toml", "dt = 0.001", "dt = 1e-12", "simulation.dt"),
        ("hand_two_finger_lift.toml", "squeeze_force = 1.5", "squeeze_force = 1e6", "task.squeeze_force"),
        ("rr_press_wall.toml", "duration = 1.5", "duration = 1e6", "simulation.dt"),
        ("rr_computed_torque.toml", "width = 1920", "width = 4000000", "output.width"),
    ] {
        let body = catalog(file);
        assert!(body.contains(from), "{file}: {from}");
        let scene = write(dir.path(), "c.toml", &body.replacen(from, to, 1));
        let o = mechlab(&["run", &scene, "--no-frames", "--out", "o"], dir.path(), &[]);
        let t = text(&o);
        assert_eq!(o.status.code(), Some(2), "{file} {to}: {t}");
        assert!(t.contains(field) && !t.contains("panicked") && !t.contains("internal error"), "{file} {to}: {t}");
    }
}

/// Invalid UTF-8 names the byte offset; a missing file prints its cause once.
#[test]
fn messages_give_byte_offsets_and_causes_once() {
    let dir = tempfile::tempdir().unwrap();
    let mut bytes = quick_rr("u").into_bytes();
    bytes.insert(40, 0xff);
    std::fs::write(dir.path().join("u.toml"), &bytes).unwrap();
    let o = mechlab(&["run", "u.toml", "--no-frames", "--out", "o"], dir.path(), &[]);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(2), "{t}");
    assert!(t.contains("invalid UTF-8 at byte 40"), "{t}");
    let o = mechlab(&["run", "missing.toml", "--no-frames", "--out", "o"], dir.path(), &[]);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(2), "{t}");
    // The missing file is named once, with the cause once (no repeated chain).
    assert_eq!(t.matches("missing.toml").count(), 1, "{t}");
    assert_eq!(t.to_lowercase().matches("no such file").count(), 1, "{t}");
    let huge = quick_rr("h").replace("kind = \"computed_torque\"", &format!("kind = \"{}\"", "x".repeat(500_000)));
    let scene = write(dir.path(), "h.toml", &huge);
    let o = mechlab(&["run", &scene, "--no-frames", "--out", "o"], dir.path(), &[]);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(2));
    assert!(t.len() < 2000 && t.contains('…'), "{} bytes", t.len());
}

/// RSS of process `pid` \[kB\] (Linux).
#[cfg(target_os = "linux")]
fn rss_kb(pid: u32) -> u64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap_or_default();
    status.lines().find(|l| l.starts_with("VmRSS:")).and_then(|l| l.split_whitespace().nth(1)).and_then(|v| v.parse().ok()).expect("the run is still going")
}

/// Week-long runs of every scene kind (allowed by their `max_steps`
/// override) neither allocate for their whole duration up front nor grow as
/// they run — logs are streamed to `log.csv`, figures accumulate, plotted
/// series are decimated: each stays under 200 MB RSS over its first 10 s and
/// grows by less than 4 MB between 3 s and 10 s (a per-tick in-memory log of
/// ~200–300 B/tick would add tens of MB), while its log.csv grows. The five
/// run side by side, so the test takes 10 s.
#[cfg(target_os = "linux")]
#[test]
fn week_long_runs_of_every_kind_stay_small() {
    let dir = tempfile::tempdir().unwrap();
    let long = "max_steps = 2000000000";
    let cases = [
        ("rr_press_wall", catalog("rr_press_wall.toml").replace("duration = 1.5", &format!("duration = 1e6\n{long}"))),
        ("rr_computed_torque", catalog("rr_computed_torque.toml").replace("duration = 4.0", &format!("duration = 1e6\n{long}"))),
        ("parallel_3rrr_circle", catalog("parallel_3rrr_circle.toml").replace("duration = 4.0", &format!("duration = 1e6\n{long}"))),
        ("hand_two_finger_lift", catalog("hand_two_finger_lift.toml").replace("dt = 0.001", &format!("dt = 0.001\n{long}")).replace("duration = 8.1", "duration = 1e6")),
        ("planar_rrr_redundancy", catalog("planar_rrr_redundancy.toml").replace("duration = 2.5", &format!("duration = 1e6\n{long}"))),
    ];
    let mut children = Vec::new();
    for (name, body) in &cases {
        assert!(body.contains("1e6"), "{name}: the catalog text changed");
        // No frames (10⁶ s of frames is over the frame limit, refused at load).
        let body: String = body.lines().map(|l| if l.starts_with("frame_rate = ") { "frame_rate = 0.0".to_string() } else { l.to_string() } + "\n").collect();
        let scene = write(dir.path(), &format!("{name}.toml"), &body);
        let out = format!("o_{name}");
        let child = Command::new(env!("CARGO_BIN_EXE_mechlab"))
            .args(["run", &scene, "--no-frames", "--out", &out])
            .current_dir(dir.path())
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        children.push((name, out, child));
    }
    std::thread::sleep(std::time::Duration::from_secs(3));
    let early: Vec<u64> = children.iter().map(|(_, _, c)| rss_kb(c.id())).collect();
    std::thread::sleep(std::time::Duration::from_secs(7));
    let late: Vec<u64> = children.iter().map(|(_, _, c)| rss_kb(c.id())).collect();
    let mut report = Vec::new();
    for (((name, out, child), early), late) in children.iter_mut().zip(early).zip(late) {
        let root = dir.path().join(&*out);
        let files = if root.is_dir() { tree(&root) } else { Vec::new() };
        let log_bytes: u64 = files.iter().filter(|p| p.ends_with("log.csv")).filter_map(|p| std::fs::metadata(root.join(p)).ok()).map(|m| m.len()).sum();
        child.kill().unwrap();
        child.wait().unwrap();
        report.push(format!("{name}: RSS {early} kB at 3 s, {late} kB at 10 s, log.csv {log_bytes} B"));
        assert!(late < 200_000 && late < early + 4_000 && log_bytes > 100_000, "{}", report.join("\n"));
    }
    println!("{}", report.join("\n"));
}

/// An environment box that an arm link (not the hand) starts inside is a
/// summary warning naming the box and the link.
#[test]
fn box_intersecting_an_arm_link_at_start_is_a_summary_warning() {
    let dir = tempfile::tempdir().unwrap();
    // rr_press_wall's link 2 (l1 = 0.4, l2 = 0.3 m) runs from the elbow
    // (0.354, −0.185) m to the hand (0.447, 0.100) m, crossing y = −0.1 m at
    // x ≈ 0.382 m: a 2 cm post there holds the link; link 1 and the hand are
    // ≥ 0.17 m away.
    let post = "[[environment.box]]\nname = \"post\"\nposition = [0.382, -0.1, 0.0]\nsize = [0.02, 0.02, 0.3]\n\n[hand]";
    let body = catalog("rr_press_wall.toml").replacen("[hand]", post, 1).replace("duration = 1.5", "duration = 0.5");
    let scene = write(dir.path(), "p.toml", &body);
    let o = mechlab(&["run", &scene, "--no-frames", "--out", "o"], dir.path(), &[]);
    let summary = std::fs::read_to_string(dir.path().join("o/rr_press_wall/summary.json")).unwrap_or_else(|_| text(&o));
    assert!(summary.contains("environment.box[1] (\\\"post\\\") intersects arm link 2 at t = 0 (by "), "{summary}");
    assert!(!summary.contains("intersects the hand"), "{summary}");
}

/// A wall the hand starts inside is reported in summary.json's warnings.
#[test]
fn box_intersecting_the_hand_at_start_is_a_summary_warning() {
    let dir = tempfile::tempdir().unwrap();
    let body = catalog("rr_press_wall.toml").replace("position = [0.53, 0.1, 0.0]", "position = [0.52, 0.1, 0.0]").replace("duration = 1.5", "duration = 0.05");
    let scene = write(dir.path(), "w.toml", &body);
    let o = mechlab(&["run", &scene, "--no-frames", "--out", "o"], dir.path(), &[]);
    let summary = std::fs::read_to_string(dir.path().join("o/rr_press_wall/summary.json")).unwrap_or_else(|_| text(&o));
    assert!(summary.contains("environment.box[0] (\\\"wall\\\") intersects the hand at t = 0 (by "), "{summary}");
    // Long enough to touch the wall (a press that never touches is warned about too).
    let clean = catalog("rr_press_wall.toml").replace("duration = 1.5", "duration = 0.5");
    let scene = write(dir.path(), "c.toml", &clean);
    let o = mechlab(&["run", &scene, "--no-frames", "--out", "o"], dir.path(), &[]);
    let summary = std::fs::read_to_string(dir.path().join("o/rr_press_wall/summary.json")).unwrap_or_else(|_| text(&o));
    assert!(!summary.contains("warnings"), "{summary}");
}

/// A 3-RRR whose joint gain is 10⁷ times the catalog's blows up within two
/// ticks of a 100-s run: exit 2 at once (the physics stops at the failing
/// tick, it does not run the 100 s first), and `.failed/log.csv` holds the
/// rows written up to the failure (chapter-7 logs are streamed).
#[test]
fn diverging_parallel_link_stops_at_once_and_keeps_its_log() {
    let dir = tempfile::tempdir().unwrap();
    let body = catalog("parallel_3rrr_circle.toml").replace("kp = 150.0", "kp = 1e9").replace("duration = 4.0", "duration = 100.0");
    let scene = write(dir.path(), "p.toml", &body);
    let started = std::time::Instant::now();
    let o = mechlab(&["run", &scene, "--no-frames", "--out", "o"], dir.path(), &[]);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(2), "{t}");
    assert!(started.elapsed().as_secs_f64() < 5.0, "{t}");
    assert!(t.contains("no assembly mode") || t.contains("diverged at tick"), "{t}");
    let log = std::fs::read_to_string(dir.path().join("o/parallel_3rrr_circle.failed/log.csv")).unwrap_or_else(|e| panic!("{e}: {t}"));
    let rows = log.lines().count() - 1;
    assert!(log.starts_with("t,x_ref,y_ref") && (1..100).contains(&rows), "{rows} rows: {log}");
}

/// The gripper at dt = 1 s flings the disk away on its first tick: a
/// divergence error naming the tick and the quantity (its checks used to be
/// computed from the wild run and read ok).
#[test]
fn gripper_at_one_second_steps_is_a_divergence_error() {
    let dir = tempfile::tempdir().unwrap();
    let body = catalog("hand_two_finger_lift.toml").replace("dt = 0.001", "dt = 1.0");
    let scene = write(dir.path(), "h.toml", &body);
    let o = mechlab(&["run", &scene, "--no-frames", "--out", "o"], dir.path(), &[]);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(2), "{t}");
    assert!(t.contains("diverged at tick 1 (t = 1.000000 s): object distance from its reference"), "{t}");
    assert!(dir.path().join("o/hand_two_finger_lift.failed/log.csv").is_file(), "{t}");
}
