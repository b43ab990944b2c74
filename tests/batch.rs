//! Batch runs for CI: results.json against its JSON Schema, JUnit XML, an
//! error in the middle of a batch, selection and the catalog's location,
//! `--jobs` determinism, sharding and merge. Scenes are the fast catalog
//! ones (about 0.1–0.2 s each without frames).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn catalog() -> PathBuf {
    Path::new(ROOT).join("scenes/catalog")
}

fn mechlab(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mechlab"))
        .args(args)
        .current_dir(cwd)
        .env_remove("MECHLAB_CATALOG")
        .env_remove("SLURM_ARRAY_TASK_ID")
        .env_remove("JOB_COMPLETION_INDEX")
        .env_remove("CI_NODE_INDEX")
        .output()
        .unwrap()
}

fn text(o: &Output) -> String {
    format!("stdout:\n{}\nstderr:\n{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

fn results(dir: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("results.json")).unwrap()).unwrap()
}

/// A copy of the catalog scene `from` named `name` in `dir`.
fn scene_copy(dir: &Path, from: &str, name: &str) -> PathBuf {
    let t = std::fs::read_to_string(catalog().join(format!("{from}.toml"))).unwrap();
    let t = t.replace(&format!("name = \"{from}\""), &format!("name = \"{name}\""));
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, t).unwrap();
    p
}

/// Every file under `dir`, relative path → bytes.
fn tree(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut m = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                m.insert(p.strip_prefix(dir).unwrap().to_path_buf(), std::fs::read(&p).unwrap());
            }
        }
    }
    m
}

const FAST: [&str; 3] = ["rr_press_wall", "rr_guarded_hold", "wire_planar_4_figure_eight"];

#[test]
fn results_json_matches_its_schema_and_junit_has_one_case_per_check() {
    let dir = tempfile::tempdir().unwrap();
    let tight = std::fs::read_to_string(catalog().join("rr_press_wall.toml"))
        .unwrap()
        .replace("name = \"rr_press_wall\"", "name = \"tight\"")
        .replace("max_force_error_rms = ", "max_force_error_rms = 1e-9 #");
    std::fs::write(dir.path().join("tight.toml"), tight).unwrap();
    let mut args = vec!["check", "--out", "o", "--junit", "o/junit.xml", "tight.toml"];
    args.extend(FAST);
    let out = mechlab(&args, dir.path());
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    let r = results(&dir.path().join("o"));

    let schema: Value =
        serde_json::from_str(&std::fs::read_to_string(Path::new(ROOT).join("schemas/results.schema.json")).unwrap()).unwrap();
    let validator = jsonschema::validator_for(&schema).unwrap();
    let errors: Vec<String> = validator.iter_errors(&r).map(|e| format!("{} at {}", e, e.instance_path())).collect();
    assert!(errors.is_empty(), "{errors:#?}");
    // The schema does reject what it should: a verdict outside pass/fail/error.
    let mut bad = r.clone();
    bad["scenes"][0]["verdict"] = "maybe".into();
    assert!(!validator.is_valid(&bad));

    let scenes = r["scenes"].as_array().unwrap();
    let names: Vec<&str> = scenes.iter().map(|s| s["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["tight", "rr_press_wall", "rr_guarded_hold", "wire_planar_4_figure_eight"]);
    // A file as given; a scene of the embedded catalog by the repository file it was built from
    // (not its extracted copy under the temp folder).
    assert_eq!(scenes[0]["file"], "tight.toml");
    for s in &scenes[1..] {
        let file = s["file"].as_str().unwrap();
        assert_eq!(file, format!("scenes/catalog/{}.toml", s["name"].as_str().unwrap()));
        assert!(Path::new(ROOT).join(file).is_file(), "{file}");
    }
    assert_eq!(scenes[0]["verdict"], "fail");
    assert_eq!(r["totals"]["failed"], 1);
    assert_eq!(r["totals"]["passed"], 3);
    // Each check in results.json is the one in the scene's summary.json.
    for s in scenes {
        let summary: Value = serde_json::from_str(
            &std::fs::read_to_string(dir.path().join("o").join(s["name"].as_str().unwrap()).join("summary.json")).unwrap(),
        )
        .unwrap();
        let a = s["checks"].as_array().unwrap();
        let b = summary["checks"].as_array().unwrap();
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(b) {
            assert_eq!((&x["name"], &x["value"], &x["unit"], &x["pass"]), (&y["name"], &y["value"], &y["unit"], &y["pass"]));
        }
    }
    assert_eq!(scenes[0]["checks"][0]["unit"], "N");
    // check writes only summaries (no logs, no frames).
    assert_eq!(std::fs::read_dir(dir.path().join("o/rr_press_wall")).unwrap().count(), 1);

    // JUnit: the fields CI servers read, one test case per check, grouped by scene.
    let xml = std::fs::read_to_string(dir.path().join("o/junit.xml")).unwrap();
    let doc = roxmltree::Document::parse(&xml).unwrap();
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "testsuites");
    let total_checks: usize = scenes.iter().map(|s| s["checks"].as_array().unwrap().len()).sum();
    assert_eq!(root.attribute("tests").unwrap().parse::<usize>().unwrap(), total_checks);
    assert_eq!(root.attribute("failures"), Some("1"));
    assert_eq!(root.attribute("errors"), Some("0"));
    let suites: Vec<_> = root.children().filter(|n| n.has_tag_name("testsuite")).collect();
    assert_eq!(suites.len(), 4);
    for (suite, s) in suites.iter().zip(scenes) {
        assert_eq!(suite.attribute("name"), s["name"].as_str());
        let cases: Vec<_> = suite.children().filter(|n| n.has_tag_name("testcase")).collect();
        assert_eq!(cases.len(), s["checks"].as_array().unwrap().len());
        assert_eq!(suite.attribute("tests").unwrap().parse::<usize>().unwrap(), cases.len());
        for (case, c) in cases.iter().zip(s["checks"].as_array().unwrap()) {
            assert_eq!(case.attribute("name"), c["name"].as_str());
            assert_eq!(case.attribute("classname"), s["name"].as_str());
            let failed = case.children().any(|n| n.has_tag_name("failure"));
            assert_eq!(failed, c["pass"] == false, "{xml}");
        }
    }
}

#[test]
fn an_error_in_the_middle_of_a_batch_is_recorded_and_later_scenes_run() {
    let dir = tempfile::tempdir().unwrap();
    let files: Vec<PathBuf> = ["a", "b", "c"].iter().map(|n| scene_copy(dir.path(), "rr_press_wall", n)).collect();
    let f: Vec<&str> = files.iter().map(|p| p.to_str().unwrap()).collect();
    // A plain file where scene b's folder goes: b runs, then cannot commit its outputs.
    std::fs::create_dir_all(dir.path().join("o")).unwrap();
    std::fs::write(dir.path().join("o/b"), "in the way").unwrap();
    let out = mechlab(&["run", "--no-frames", "--jobs", "1", "--out", "o", "--junit", "j.xml", f[0], f[1], f[2]], dir.path());
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    let r = results(&dir.path().join("o"));
    let verdicts: Vec<&str> = r["scenes"].as_array().unwrap().iter().map(|s| s["verdict"].as_str().unwrap()).collect();
    assert_eq!(verdicts, ["pass", "error", "pass"]);
    let err = r["scenes"][1]["error"].as_str().unwrap();
    assert!(err.contains("o/b"), "{err}");
    assert!(dir.path().join("o/c/log.csv").is_file());
    let report = std::fs::read_to_string(dir.path().join("o/report.md")).unwrap();
    assert!(report.contains("## Errors") && report.contains("| b |"), "{report}");
    let xml = std::fs::read_to_string(dir.path().join("j.xml")).unwrap();
    let doc = roxmltree::Document::parse(&xml).unwrap();
    assert_eq!(doc.root_element().attribute("errors"), Some("1"));

    // --fail-fast: c is not started.
    let out = mechlab(&["run", "--no-frames", "--jobs", "1", "--fail-fast", "--out", "o", f[0], f[1], f[2]], dir.path());
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    let names: Vec<String> =
        results(&dir.path().join("o"))["scenes"].as_array().unwrap().iter().map(|s| s["name"].to_string()).collect();
    assert_eq!(names, ["\"a\"", "\"b\""]);
}

#[test]
fn scenes_are_selected_by_name_glob_folder_and_tag_from_the_located_catalog() {
    let dir = tempfile::tempdir().unwrap();
    let list = |args: &[&str], env: Option<&Path>| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_mechlab"));
        c.arg("list").arg("--json").args(args).current_dir(dir.path()).env_remove("MECHLAB_CATALOG");
        if let Some(e) = env {
            c.env("MECHLAB_CATALOG", e);
        }
        let o = c.output().unwrap();
        assert!(o.status.success(), "{}", text(&o));
        let v: Value = serde_json::from_slice(&o.stdout).unwrap();
        v.as_array().unwrap().iter().map(|s| s["name"].as_str().unwrap().to_string()).collect::<Vec<_>>()
    };
    let n_catalog = std::fs::read_dir(catalog()).unwrap().count();
    // A ./scenes/catalog in the working directory is not the catalog.
    std::fs::create_dir_all(dir.path().join("scenes/catalog")).unwrap();
    scene_copy(&dir.path().join("scenes/catalog"), "rr_press_wall", "local_only");
    let embedded = list(&[], None);
    assert_eq!(embedded.len(), n_catalog);
    assert!(!embedded.contains(&"local_only".to_string()));
    // ... unless named by --catalog or MECHLAB_CATALOG, or as a folder.
    let local = dir.path().join("scenes/catalog");
    assert_eq!(list(&["--catalog", local.to_str().unwrap()], None), ["local_only"]);
    assert_eq!(list(&[], Some(&local)), ["local_only"]);
    assert_eq!(list(&["scenes/catalog/"], None), ["local_only"]);
    // Globs and names over the catalog, then a folder; each scene once.
    assert_eq!(
        list(&["rr_*", "wire_planar_4_figure_eight", "rr_press_wall", "scenes/catalog"], None),
        ["rr_computed_torque", "rr_guarded_hold", "rr_press_wall", "rr_slide_table", "wire_planar_4_figure_eight", "local_only"]
    );
    // Tags.
    let t = std::fs::read_to_string(local.join("local_only.toml")).unwrap();
    let tagged = t.replace("name = \"local_only\"", "name = \"tagged\"").replace("tags = [", "tags = [\"smoke\", ");
    std::fs::write(local.join("tagged.toml"), tagged).unwrap();
    assert_eq!(list(&["scenes/catalog", "--tag", "smoke"], None), ["tagged"]);
    assert_eq!(list(&["scenes/catalog", "--tag", "smoke", "--tag", "planar_rr"], None), ["local_only", "tagged"]);
    // The catalog's own tags.
    assert_eq!(list(&["--tag", "wire"], None), ["wire_planar_4_figure_eight"]);
    // A name that matches nothing: exit 2, naming it.
    let o = mechlab(&["list", "no_such_scene"], dir.path());
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no_such_scene"), "{}", text(&o));
}

#[test]
fn check_without_out_writes_nothing_and_reports_accumulate_across_runs() {
    let dir = tempfile::tempdir().unwrap();
    let out = mechlab(&["check", "rr_press_wall"], dir.path());
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0, "check wrote into the working directory");
    for scene in ["rr_press_wall", "rr_guarded_hold"] {
        let out = mechlab(&["run", "--no-frames", "--out", "o", scene], dir.path());
        assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    }
    let report = std::fs::read_to_string(dir.path().join("o/report.md")).unwrap();
    assert!(report.contains("| rr_press_wall |") && report.contains("| rr_guarded_hold |"), "{report}");
    // results.json is the last run's.
    assert_eq!(results(&dir.path().join("o"))["scenes"].as_array().unwrap().len(), 1);
}

#[test]
fn jobs_1_and_jobs_2_write_byte_identical_scene_folders_with_frames() {
    let dir = tempfile::tempdir().unwrap();
    for (jobs, out) in [("1", "o1"), ("2", "o2")] {
        let mut args = vec!["run", "--quiet", "--jobs", jobs, "--out", out];
        args.extend(FAST);
        let o = mechlab(&args, dir.path());
        assert_eq!(o.status.code(), Some(0), "{}", text(&o));
        assert!(o.stderr.is_empty() || !String::from_utf8_lossy(&o.stderr).contains("[1/3]"), "--quiet: {}", text(&o));
    }
    for scene in FAST {
        let (a, b) = (tree(&dir.path().join("o1").join(scene)), tree(&dir.path().join("o2").join(scene)));
        assert!(a.keys().any(|k| k.starts_with("frames")), "{scene}: no frames");
        assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>(), "{scene}");
        for (k, v) in &a {
            assert!(v == &b[k], "{scene}/{}: differs between --jobs 1 and 2", k.display());
        }
    }
}

#[test]
fn shards_partition_the_run_and_merge_refuses_mismatched_shards() {
    let dir = tempfile::tempdir().unwrap();
    let scenes = ["rr_press_wall", "rr_guarded_hold", "wire_planar_4_figure_eight", "rr_slide_table", "puma560_press_wall"];
    let run = |extra: &[&str], out: &str| {
        let mut args = vec!["check", "--quiet", "--out", out];
        args.extend(extra);
        args.extend(scenes);
        let o = mechlab(&args, dir.path());
        assert_eq!(o.status.code(), Some(0), "{}", text(&o));
        results(&dir.path().join(out))
    };
    let full = run(&[], "full");
    let mut seen = Vec::new();
    for k in 1..=3 {
        let r = run(&["--shard", &format!("{k}/3")], &format!("s{k}"));
        assert_eq!(r["shard"]["index"], k);
        assert_eq!(r["input_fingerprint"], full["input_fingerprint"]);
        seen.extend(r["scenes"].as_array().unwrap().iter().map(|s| s["name"].as_str().unwrap().to_string()));
    }
    let mut sorted = seen.clone();
    sorted.sort();
    sorted.dedup();
    assert_eq!(sorted.len(), seen.len(), "a scene in two shards: {seen:?}");
    assert_eq!(sorted.len(), scenes.len());

    let o = mechlab(&["merge", "s1", "s2", "s3", "--out", "merged", "--junit", "merged/junit.xml"], dir.path());
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let merged = results(&dir.path().join("merged"));
    let strip = |r: &Value| {
        r["scenes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| {
                let mut s = s.clone();
                s["wall_time_s"] = 0.into();
                s
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(strip(&merged), strip(&full), "merged shards differ from the unsharded run (wall times aside)");
    assert!(merged["shard"].is_null());
    for s in scenes {
        assert_eq!(
            std::fs::read(dir.path().join("merged").join(s).join("summary.json")).unwrap(),
            std::fs::read(dir.path().join("full").join(s).join("summary.json")).unwrap()
        );
    }
    // Balanced by the previous wall times: still a partition.
    let mut by_time = Vec::new();
    for k in 1..=2 {
        let r = run(&["--shard", &format!("{k}/2"), "--timings", "full/results.json"], &format!("t{k}"));
        by_time.extend(r["scenes"].as_array().unwrap().iter().map(|s| s["name"].as_str().unwrap().to_string()));
    }
    by_time.sort();
    let mut all: Vec<String> = scenes.iter().map(|s| s.to_string()).collect();
    all.sort();
    assert_eq!(by_time, all);

    // Refused: a shard twice, an incomplete set, and a shard of other inputs.
    let o = mechlab(&["merge", "s1", "s1", "s2", "s3", "--out", "m2"], dir.path());
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("two shards"), "{}", text(&o));
    let o = mechlab(&["merge", "s1", "s2", "--out", "m2"], dir.path());
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("missing"), "{}", text(&o));
    let o = mechlab(&["check", "--quiet", "--out", "other", "--shard", "3/3", "rr_press_wall", "rr_guarded_hold", "rr_slide_table"], dir.path());
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let o = mechlab(&["merge", "s1", "s2", "other", "--out", "m3"], dir.path());
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("different inputs"), "{}", text(&o));
}

#[test]
fn shard_comes_from_the_scheduler_environment() {
    let dir = tempfile::tempdir().unwrap();
    let run = |env: &[(&str, &str)], out: &str| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_mechlab"));
        c.args(["check", "--quiet", "--out", out, "rr_press_wall", "rr_guarded_hold"]).current_dir(dir.path());
        for (k, v) in env {
            c.env(k, v);
        }
        let o = c.output().unwrap();
        assert_eq!(o.status.code(), Some(0), "{}", text(&o));
        results(&dir.path().join(out))
    };
    let r = run(&[("SLURM_ARRAY_TASK_ID", "1"), ("SLURM_ARRAY_TASK_MIN", "0"), ("SLURM_ARRAY_TASK_MAX", "1"), ("SLURM_ARRAY_TASK_COUNT", "2")], "slurm");
    assert_eq!((r["shard"]["index"].as_u64(), r["shard"]["count"].as_u64()), (Some(2), Some(2)));
    assert_eq!(r["scenes"][0]["name"], "rr_guarded_hold");
    let r = run(&[("JOB_COMPLETION_INDEX", "0"), ("MECHLAB_SHARD_COUNT", "2")], "k8s");
    assert_eq!(r["scenes"][0]["name"], "rr_press_wall");
    assert_eq!(r["scenes"].as_array().unwrap().len(), 1);
    let r = run(&[("CI_NODE_INDEX", "2"), ("CI_NODE_TOTAL", "2")], "gitlab");
    assert_eq!(r["shard"]["index"], 2);
}

#[test]
fn a_3x3_sweep_writes_9_runs_and_a_table_whose_rows_match_each_summary() {
    let dir = tempfile::tempdir().unwrap();
    let o = mechlab(
        &[
            "sweep",
            "rr_press_wall",
            "--set",
            "task.force=8,10,12",
            "--set",
            "environment.wall.friction=0.2,0.5,0.8",
            "--metric",
            "contact.force_target",
            "--metric",
            "contact.force_rms_error",
            "--metric",
            "max_force_steady_error",
            "--no-frames",
            "--quiet",
            "--out",
            "o",
        ],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let sweep = dir.path().join("o/rr_press_wall-sweep");
    let csv = std::fs::read_to_string(sweep.join("table.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(
        lines[0],
        "point,task.force,environment.wall.friction,verdict,contact.force_target,contact.force_rms_error,max_force_steady_error"
    );
    assert_eq!(lines.len(), 10, "{csv}");
    let mut rms = Vec::new();
    for (i, line) in lines[1..].iter().enumerate() {
        let c: Vec<&str> = line.split(',').collect();
        let point = format!("p{i:03}");
        assert_eq!(c[0], point);
        // First axis slowest.
        assert_eq!(c[1], ["8", "10", "12"][i / 3]);
        assert_eq!(c[2], ["0.2", "0.5", "0.8"][i % 3]);
        let summary: Value = serde_json::from_str(&std::fs::read_to_string(sweep.join(&point).join("summary.json")).unwrap()).unwrap();
        assert!(sweep.join(&point).join("log.csv").is_file());
        // The edit reached the run: its force target is the point's value.
        assert_eq!(summary["contact"]["force_target"].as_f64(), Some(c[1].parse::<f64>().unwrap()));
        assert_eq!(c[3], if summary["passed"] == true { "pass" } else { "fail" });
        assert_eq!(c[5].parse::<f64>().unwrap(), summary["contact"]["force_rms_error"].as_f64().unwrap());
        let steady = summary["checks"].as_array().unwrap().iter().find(|x| x["name"] == "max_force_steady_error").unwrap();
        assert_eq!(c[6].parse::<f64>().unwrap(), steady["value"].as_f64().unwrap());
        rms.push(c[5].to_string());
    }
    rms.sort();
    rms.dedup();
    assert!(rms.len() > 1, "every point gave the same force error: the edits did nothing");
    let json: Value = serde_json::from_str(&std::fs::read_to_string(sweep.join("table.json")).unwrap()).unwrap();
    assert_eq!(json.as_array().unwrap().len(), 9);
    assert_eq!(json[4]["values"]["environment.wall.friction"], 0.5);
    for m in ["contact_force_target", "contact_force_rms_error", "max_force_steady_error"] {
        assert!(sweep.join("plots").join(format!("{m}.png")).is_file(), "{m}");
    }
    assert_eq!(results(&sweep)["scenes"].as_array().unwrap().len(), 9);

    // A path the scene does not have is rejected by the scene's own
    // validation, before anything runs.
    let o = mechlab(&["sweep", "rr_press_wall", "--set", "task.forse=1,2", "--no-frames", "--out", "bad"], dir.path());
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(String::from_utf8_lossy(&o.stderr).contains("forse"), "{}", text(&o));
    assert!(!dir.path().join("bad").exists());
}

/// report.md is one table with one row per scene of every kind (joint-space
/// arm, §9 contact, §7 mechanism, §8 redundancy), each row listing that
/// scene's checks; a failed check is marked ✗ and makes the row FAIL.
#[test]
fn report_has_one_row_per_scene_of_every_kind_with_its_checks() {
    let dir = tempfile::tempdir().unwrap();
    let tight = std::fs::read_to_string(catalog().join("rr_press_wall.toml")).unwrap().replace("max_force_steady_error = 0.2", "max_force_steady_error = 1e-9");
    std::fs::write(dir.path().join("tight.toml"), tight).unwrap();
    let scenes = ["rr_computed_torque", "parallel_3rrr_circle", "planar_rrr_redundancy", "tight.toml"];
    let out = mechlab(&[&["run", "--no-frames", "--out", "o"][..], &scenes[..]].concat(), dir.path());
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    let report = std::fs::read_to_string(dir.path().join("o/report.md")).unwrap();
    assert_eq!(report.matches("| scene | runs | verdict | checks | frames | wall [s] |").count(), 1, "{report}");
    assert!(report.contains("4 scenes in this folder: 3 pass, 1 fail."), "{report}");
    for (scene, kind, check) in [
        ("rr_computed_torque", "joint-space tracking", "max_tracking_error = "),
        ("parallel_3rrr_circle", "§7 mechanism", "max_closure_drift = "),
        ("planar_rrr_redundancy", "§8 redundancy: none, joint_limits", "max_hand_error[none] = "),
        ("rr_press_wall", "§9 press task, force", "✗ max_force_steady_error = "),
    ] {
        let rows: Vec<&str> = report.lines().filter(|l| l.starts_with(&format!("| {scene} |"))).collect();
        assert_eq!(rows.len(), 1, "{scene}: {report}");
        assert!(rows[0].contains(kind) && rows[0].contains(check), "{scene}: {}", rows[0]);
        assert_eq!(rows[0].contains("| FAIL |"), scene == "rr_press_wall", "{}", rows[0]);
    }
}

/// `compare` takes a catalog scene name like `run` and `sweep` (from the
/// embedded catalog, whatever the working folder), and an unknown name is
/// an error that lists the catalog's names.
#[test]
fn compare_takes_a_catalog_scene_name() {
    let dir = tempfile::tempdir().unwrap();
    let o = mechlab(&["compare", "rr_press_wall", "--controllers", "force,impedance", "--out", "o", "--no-frames"], dir.path());
    // Impedance control misses this scene's 0.2 N steady-force check: exit 1.
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let csv = std::fs::read_to_string(dir.path().join("o/rr_press_wall-compare/table.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "a header and one row per controller:\n{csv}");
    let o = mechlab(&["compare", "no_such_scene", "--controllers", "force", "--out", "o", "--no-frames"], dir.path());
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("rr_press_wall"), "the error lists the catalog's names: {}", text(&o));
}

/// Every `src="…"` and `href="…"` of an HTML page, unescaped.
fn links(html: &str) -> Vec<String> {
    let mut v = Vec::new();
    for key in ["src=\"", "href=\""] {
        for (i, _) in html.match_indices(key) {
            let rest = &html[i + key.len()..];
            v.push(rest[..rest.find('"').unwrap()].replace("&amp;", "&"));
        }
    }
    v
}

/// The HTML report: `index.html` lists every scene folder with its verdict
/// and links to a page per scene; each page shows the checks, the plots (SVG),
/// a filmstrip of evenly spaced frames (first and last included) and links
/// only to files that exist (relative paths: it works from the file system).
/// A second run into the same folder accumulates, as report.md does.
#[test]
fn run_writes_an_html_index_and_a_page_per_scene_whose_links_all_resolve() {
    let dir = tempfile::tempdir().unwrap();
    let o = mechlab(&["run", "rr_press_wall", "--out", "o", "--quiet"], dir.path());
    assert!(o.status.success(), "{}", text(&o));
    let o = mechlab(&["run", "planar_rrr_redundancy", "--out", "o", "--no-frames", "--quiet"], dir.path());
    assert!(o.status.success(), "{}", text(&o));
    let out = dir.path().join("o");
    let index = std::fs::read_to_string(out.join("index.html")).unwrap();
    for scene in ["rr_press_wall", "planar_rrr_redundancy"] {
        assert!(index.contains(&format!("href=\"{scene}/index.html\"")), "index links {scene}");
    }
    assert!(index.contains("2 scenes in this folder: 2 pass, 0 fail"), "{index}");
    for page in [out.join("index.html"), out.join("rr_press_wall/index.html"), out.join("planar_rrr_redundancy/index.html")] {
        let html = std::fs::read_to_string(&page).unwrap();
        let base = page.parent().unwrap();
        for l in links(&html) {
            assert!(!l.contains("://") && !l.starts_with('/'), "{}: link {l} is not relative", page.display());
            assert!(base.join(&l).is_file(), "{}: link {l} does not resolve", page.display());
        }
    }
    let press = std::fs::read_to_string(out.join("rr_press_wall/index.html")).unwrap();
    for plot in ["plots/force_vs_time.svg", "plots/tracking_error.svg"] {
        assert!(press.contains(&format!("src=\"{plot}\"")), "the page shows {plot}");
    }
    let n_frames = std::fs::read_dir(out.join("rr_press_wall/frames")).unwrap().count();
    let strip: Vec<String> = links(&press).into_iter().filter(|l| l.starts_with("frames/")).collect();
    assert!(strip.contains(&"frames/000000.png".to_string()) && strip.contains(&format!("frames/{:06}.png", n_frames - 1)), "filmstrip has the first and last of {n_frames} frames: {strip:?}");
    assert_eq!(strip.len(), 2 * scenes::html::FILMSTRIP_FRAMES, "each strip frame is an image in a link to itself");
    assert!(press.contains("max_force_steady_error"), "the checks are listed");
}

/// Issue 18 item 7: every `log.csv` of the catalog is plain CSV a tool can
/// read — unique `snake_case` headers with `_i` index suffixes (no `qrk41`,
/// no `t1` beside `t`), every field a number in its canonical shortest
/// round-trip form (never `-0`, no 20-digit fixed-point tails), rows as
/// wide as the header — and its last row is at the scene's simulated time
/// (`simulated_s`: the full duration, 1.5 s for the 1.5 s wall press).
#[test]
fn every_catalog_log_is_canonical_csv_with_unambiguous_headers_and_the_full_duration() {
    let dir = tempfile::tempdir().unwrap();
    let o = mechlab(&["run", "--no-frames", "--quiet", "--out", "o"], dir.path());
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let out = dir.path().join("o");
    let mut logs = 0;
    for s in results(&out)["scenes"].as_array().unwrap() {
        let scene = out.join(s["out_dir"].as_str().unwrap());
        let simulated = s["simulated_s"].as_f64().unwrap();
        let mut files: Vec<PathBuf> = vec![scene.join("log.csv")];
        for e in std::fs::read_dir(&scene).unwrap().flatten() {
            if e.path().join("log.csv").is_file() {
                files.push(e.path().join("log.csv"));
            }
        }
        for f in files.into_iter().filter(|f| f.is_file()) {
            logs += 1;
            let mut r = csv::Reader::from_path(&f).unwrap();
            let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
            assert_eq!(header[0], "t", "{}", f.display());
            let mut seen = std::collections::BTreeSet::new();
            for h in &header {
                assert!(seen.insert(h.clone()), "{}: column {h} twice", f.display());
                let ok = h.chars().all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
                    && h.starts_with(|c: char| c.is_ascii_lowercase());
                assert!(ok, "{}: column {h:?} is not snake_case", f.display());
                // A trailing number is an index after `_`: `q_rk4_1`, never `qrk41`, `t1` or `fn0`.
                let stem = h.trim_end_matches(|c: char| c.is_ascii_digit());
                assert!(stem.len() == h.len() || stem.ends_with('_'), "{}: column {h:?} ends in an index without `_`", f.display());
            }
            let mut buf = zmij::Buffer::new();
            let mut last_t = f64::NAN;
            let mut rows = 0;
            for rec in r.records() {
                let rec = rec.unwrap();
                assert_eq!(rec.len(), header.len(), "{} row {rows}", f.display());
                for (h, field) in header.iter().zip(rec.iter()) {
                    let x: f64 = field.parse().unwrap_or_else(|e| panic!("{} {h} = {field:?}: {e}", f.display()));
                    assert_eq!(scenes::output::log_number(&mut buf, x), field, "{} {h}: not the canonical form", f.display());
                    assert_ne!(field, "-0", "{} {h}", f.display());
                }
                last_t = rec[0].parse().unwrap();
                rows += 1;
            }
            assert!(rows > 100, "{}: {rows} rows", f.display());
            assert!((last_t - simulated).abs() < 1e-9, "{}: last row at t = {last_t} s, simulated {simulated} s", f.display());
        }
    }
    assert!(logs >= 23, "{logs} logs");
    let press = std::fs::read_to_string(out.join("rr_press_wall/log.csv")).unwrap();
    assert!(press.lines().last().unwrap().starts_with("1.5,"), "the 1.5 s wall press ends at t = 1.5 s");
}

#[test]
fn log_numbers_are_shortest_round_trip_and_never_negative_zero() {
    let mut buf = zmij::Buffer::new();
    for (x, s) in [(-0.0, "0"), (0.0, "0"), (3.0, "3"), (-2.5, "-2.5"), (8.6e-18, "8.6e-18"), (1e300, "1e+300"), (f64::NAN, "NaN"), (f64::NEG_INFINITY, "-inf")] {
        assert_eq!(scenes::output::log_number(&mut buf, x), s, "{x}");
    }
    // Round trip on a spread of magnitudes (a deterministic LCG).
    let mut state = 0x9e3779b97f4a7c15u64;
    for _ in 0..20_000 {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        let x = f64::from_bits(state);
        if !x.is_finite() {
            continue;
        }
        let s = scenes::output::log_number(&mut buf, x).to_string();
        assert_eq!(s.parse::<f64>().unwrap(), x, "{s}");
        assert!(s.len() <= 24, "{s}");
    }
}

/// Issue 18 item 4: `compare` is a sweep over controllers. A law may be
/// listed again with another gain set (`impedance{kd = [2000.0]}` merged
/// over `[controller.impedance]`); every point is a full run with its own
/// log and checks; the table's rows are the points' summaries; the exit
/// status is the worst verdict; plots overlay the logs; `--jobs 1` and
/// `--jobs 2` give the same files.
#[test]
fn compare_is_a_sweep_over_controllers_with_gain_sets_logs_checks_and_exit_status() {
    let dir = tempfile::tempdir().unwrap();
    let specs = "force,restoring_force,impedance,impedance{kd = [2000.0]},ik_joint_pd";
    let o = mechlab(&["compare", "rr_press_wall", "--controllers", specs, "--out", "a", "--no-frames", "--jobs", "2", "-q"], dir.path());
    let cmp = dir.path().join("a/rr_press_wall-compare");
    let results = results(&cmp);
    let verdicts: Vec<&str> = results["scenes"].as_array().unwrap().iter().map(|s| s["verdict"].as_str().unwrap()).collect();
    assert_eq!(verdicts.len(), 5);
    let worst = if verdicts.contains(&"error") { 2 } else if verdicts.contains(&"fail") { 1 } else { 0 };
    assert_eq!(o.status.code(), Some(worst), "{verdicts:?}: {}", text(&o));
    assert_eq!(verdicts[0], "pass", "Jᵀ force control with force feedback passes the wall press");
    let table: Value = serde_json::from_str(&std::fs::read_to_string(cmp.join("table.json")).unwrap()).unwrap();
    let rows = table.as_array().unwrap();
    assert_eq!(rows.len(), 5);
    let summary = |p: &str| -> Value { serde_json::from_str(&std::fs::read_to_string(cmp.join(p).join("summary.json")).unwrap()).unwrap() };
    for (i, r) in rows.iter().enumerate() {
        let p = format!("p{i:03}");
        assert_eq!(r["point"], p.as_str());
        assert_eq!(r["verdict"], verdicts[i]);
        let s = summary(&p);
        // The table's figures are the point's own summary.
        for m in ["force_rms_error", "force_steady_error", "effort"] {
            assert_eq!(r["metrics"][format!("contact.{m}")], s["contact"][m], "{p} {m}");
        }
        assert!(cmp.join(&p).join("log.csv").is_file(), "a log per controller");
    }
    let rms = |i: usize| rows[i]["metrics"]["contact.force_rms_error"].as_f64().unwrap();
    println!("force RMS error: force {:.4} N, restoring force {:.4} N, impedance {:.4} N, impedance kd 2000 {:.4} N, IK joint PD {:.4} N", rms(0), rms(1), rms(2), rms(3), rms(4));
    assert!(rms(0) < rms(1) && rms(0) < rms(2), "force feedback beats the position-type laws");
    // The gain set reached the controller: the second impedance point runs kd = 2000 N/m and differs.
    let kd = summary("p003")["contact"]["params"].as_array().unwrap().iter().find(|p| p["name"] == "kd").unwrap()["values"].clone();
    assert_eq!(kd, serde_json::json!([2000.0, 2000.0]));
    assert_ne!(rms(2), rms(3));
    let capable: Vec<f64> = rows.iter().map(|r| r["metrics"]["contact.force_capable"].as_f64().unwrap()).collect();
    assert_eq!(capable, vec![1.0, 1.0, 1.0, 1.0, 0.0], "IK joint PD is position-only");
    for f in ["plots/overlay_normal_force.png", "plots/overlay_normal_force.svg", "plots/overlay_tangential_error.svg", "plots/contact_force_rms_error.png", "table.md", "table.csv"] {
        assert!(cmp.join(f).is_file(), "{f} missing");
    }
    assert!(!cmp.join("plots/overlay_tracking_error.png").exists(), "a contact log has no joint reference");
    // --jobs 1: the same table and logs.
    let o = mechlab(&["compare", "rr_press_wall", "--controllers", specs, "--out", "b", "--no-frames", "--jobs", "1", "-q"], dir.path());
    assert_eq!(o.status.code(), Some(worst));
    let other = dir.path().join("b/rr_press_wall-compare");
    for f in ["table.json", "table.csv", "p000/log.csv", "p003/log.csv", "p004/summary.json"] {
        assert_eq!(std::fs::read(cmp.join(f)).unwrap(), std::fs::read(other.join(f)).unwrap(), "{f} differs between --jobs 2 and 1");
    }
}

/// `compare` runs any scene whose `[controller]` names a law (here the
/// joint-space RR: computed torque against PD + gravity compensation,
/// tracking error overlaid) and refuses bad specs with the field named.
#[test]
fn compare_runs_a_joint_space_scene_and_refuses_bad_controller_specs() {
    let dir = tempfile::tempdir().unwrap();
    let o = mechlab(&["compare", "rr_computed_torque", "--controllers", "computed_torque,pd", "--out", "o", "--no-frames", "-q"], dir.path());
    let cmp = dir.path().join("o/rr_computed_torque-compare");
    let r = results(&cmp);
    assert!(o.status.code() == Some(0) || o.status.code() == Some(1), "{}", text(&o));
    assert_eq!(r["scenes"].as_array().unwrap().len(), 2);
    assert!(cmp.join("plots/overlay_tracking_error.png").is_file() && !cmp.join("plots/overlay_normal_force.png").exists());
    let table = std::fs::read_to_string(cmp.join("table.md")).unwrap();
    assert!(table.contains("max_tracking_error") && table.contains("| pd |"), "{table}");
    for (specs, needle) in [
        ("impedance{kd = }", "--controllers"),
        ("force,force", "listed twice"),
        ("nosuch", "nosuch"),
        ("impedance{kd = [1.0]", "closed by"),
    ] {
        let o = mechlab(&["compare", "rr_press_wall", "--controllers", specs, "--out", "bad", "--no-frames", "-q"], dir.path());
        assert_eq!(o.status.code(), Some(2), "{specs}: {}", text(&o));
        assert!(text(&o).contains(needle), "{specs}: {}", text(&o));
    }
    let o = mechlab(&["compare", "parallel_3rrr_circle", "--controllers", "pd", "--out", "bad", "--no-frames"], dir.path());
    assert!(o.status.code() == Some(2) && text(&o).contains("controller.kind") && text(&o).contains("ik_joint_pd"), "a §7 scene lists the laws it takes: {}", text(&o));
    let o = mechlab(&["compare", "rr_press_wall", "--controllers", "force", "--set", "controller.kind=pd", "--out", "bad", "--no-frames"], dir.path());
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(!dir.path().join("bad").exists(), "nothing is written for a refused comparison");
}

/// Issue 18 item 4, "or a listed set of points": `[sweep] points` (edits made
/// together, not a grid) runs exactly those points, each with all its edits
/// applied; `--point` replaces them and `--set` multiplies them.
#[test]
fn a_sweep_runs_a_listed_set_of_points() {
    let dir = tempfile::tempdir().unwrap();
    let file = scene_copy(dir.path(), "rr_press_wall", "listed");
    let toml = std::fs::read_to_string(&file).unwrap()
        + "\n[sweep]\nmetrics = [\"contact.force_target\", \"contact.force_steady_mean\"]\npoints = [\n  { \"task.force\" = 8.0, \"environment.wall.friction\" = 0.2 },\n  { \"task.force\" = 12.0, \"environment.wall.friction\" = 0.8 },\n  { \"task.force\" = 6.0, \"environment.wall.friction\" = 0.5 },\n]\n";
    std::fs::write(&file, toml).unwrap();
    let o = mechlab(&["sweep", file.to_str().unwrap(), "--no-frames", "--out", "o", "-q"], dir.path());
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let sweep = dir.path().join("o/listed-sweep");
    let table: Value = serde_json::from_str(&std::fs::read_to_string(sweep.join("table.json")).unwrap()).unwrap();
    let rows = table.as_array().unwrap();
    assert_eq!(rows.len(), 3, "three listed points, not a 3 × 3 grid");
    for (r, (force, friction)) in rows.iter().zip([(8.0, 0.2), (12.0, 0.8), (6.0, 0.5)]) {
        assert_eq!(r["metrics"]["contact.force_target"].as_f64(), Some(force));
        let steady = r["metrics"]["contact.force_steady_mean"].as_f64().unwrap();
        assert!((steady - force).abs() < 0.2, "the point's force is held: {steady} N vs {force} N");
        assert_eq!(r["values"]["points"]["environment.wall.friction"].as_f64(), Some(friction));
    }
    let o = mechlab(&["sweep", file.to_str().unwrap(), "--point", "task.force=9", "--point", "task.force=11", "--set", "simulation.dt=0.001,0.0005", "--no-frames", "--out", "p", "-q"], dir.path());
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let csv = std::fs::read_to_string(dir.path().join("p/listed-sweep/table.csv")).unwrap();
    assert_eq!(csv.lines().count(), 5, "2 points × 2 time steps:\n{csv}");
    let o = mechlab(&["sweep", file.to_str().unwrap(), "--point", "task.force=9,10", "--no-frames", "--out", "bad"], dir.path());
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("one value per path"), "{}", text(&o));
}
