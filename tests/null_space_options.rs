//! §8.1 redundancy resolutions as options of the registry's one
//! resolved-acceleration law (`[controller.resolved_acceleration] null_space`),
//! in a joint-space scene and in a contact scene (scene-pipeline issue, item 3).
//!
//! Joint-space: planar_rrr (3 joints, 2 task rows) follows the hand path of
//! a quintic joint motion. With `null_space = "manipulability"` the task
//! manipulability w = √det(J Jᵀ) stays higher along the run than with
//! `"minimum_norm"`, with `"joint_limits"` the smallest joint margin is
//! larger, and the hand follows its reference in all three (the objective
//! acts in the null space only). Contact: the Panda press-table scene runs
//! the law with a joint-limit objective on its 6 × 7 pose task. Bad options
//! are refused naming the field.

use std::path::{Path, PathBuf};

use mechanics::chain::builtins::by_name;
use mechanics::chain::{Data, Model};
use mechanics::kinematics::{fk_all, jacobian};
use scenes::runner::FrameRenderer;
use scenes::{run_scene, RunOptions, Scene, SceneError, SceneFile};

fn catalog(file: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/catalog").join(file)
}

/// The planar RRR joint-space scene with `table` as its
/// `[controller.resolved_acceleration]` keys.
fn rrr_scene(table: &str) -> String {
    format!(
        r#"name = "rrr_null_space"
[mechanism]
kind = "serial"
builtin = "planar_rrr"
limits = [[-3.0, 3.0], [-2.5, 2.5], [-0.6, 2.5]]
[initial]
q = [0.3, 0.5, 2.0]
[reference]
kind = "quintic"
waypoints = [[0.3, 0.5, 2.0], [-0.4, 1.2, 1.9]]
segment_time = 2.0
[controller]
kind = "resolved_acceleration"
[controller.resolved_acceleration]
kp = [400.0]
kv = [40.0]
{table}
[simulation]
duration = 2.0
dt = 0.001
control_rate = 1000.0
integrator = "midpoint"
"#
    )
}

fn parse(text: &str) -> Result<Scene, SceneError> {
    Scene::parse(text, &catalog("rr_computed_torque.toml"))
}

/// The `q_<i>` (or `q_ref_<i>`) columns of a run's log, one row per tick.
fn columns(log: &Path, prefix: &str, n: usize) -> Vec<Vec<f64>> {
    let mut r = csv::Reader::from_path(log).unwrap();
    let head: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    let idx: Vec<usize> = (1..=n).map(|i| head.iter().position(|h| *h == format!("{prefix}_{i}")).unwrap()).collect();
    r.records().map(|rec| {
        let rec = rec.unwrap();
        idx.iter().map(|&k| rec[k].parse::<f64>().unwrap()).collect()
    }).collect()
}

/// (min manipulability, min joint margin as a share of the range, max hand error [m]) of a run.
fn figures(table: &str) -> (f64, f64, f64) {
    let scene = parse(&rrr_scene(table)).unwrap();
    let out = tempfile::tempdir().unwrap();
    run_scene(&scene, &RunOptions { out: out.path().to_path_buf(), frames: false }, &mut FrameRenderer::default(), &mut |_| {}).unwrap();
    let log = out.path().join("rrr_null_space/log.csv");
    let (q, q_ref) = (columns(&log, "q", 3), columns(&log, "q_ref", 3));
    let model: Model = by_name("planar_rrr").unwrap();
    let limits = [[-3.0, 3.0], [-2.5, 2.5], [-0.6, 2.5]];
    let (mut data, mut data_ref) = (Data::new(&model), Data::new(&model));
    let (mut w_min, mut margin, mut hand) = (f64::INFINITY, f64::INFINITY, 0.0f64);
    for (qk, rk) in q.iter().zip(&q_ref) {
        fk_all(&model, &mut data_ref, rk).unwrap();
        let jp = jacobian(&model, &mut data, qk).unwrap().rows(0, 2).into_owned();
        w_min = w_min.min((&jp * jp.transpose()).determinant().sqrt());
        for i in 0..3 {
            let [lo, hi] = limits[i];
            margin = margin.min((qk[i] - lo).min(hi - qk[i]) / (hi - lo));
        }
        let (p, p_ref) = (data.hand.pos, data_ref.hand.pos);
        hand = hand.max((p - p_ref).fixed_rows::<2>(0).norm());
    }
    (w_min, margin, hand)
}

#[test]
fn null_space_objectives_act_in_a_joint_space_scene_and_keep_the_hand_on_its_path() {
    let (w0, m0, e0) = figures("null_space = \"minimum_norm\"");
    let (w1, _, e1) = figures("null_space = \"manipulability\"\nnull_space_gain = 200.0");
    let (_, m2, e2) = figures("null_space = \"joint_limits\"\nnull_space_gain = 5.0");
    eprintln!("planar RRR, 2 s quintic hand path: minimum_norm w_min {w0:.4} margin {m0:.3} hand {e0:.2e} m; manipulability w_min {w1:.4} hand {e1:.2e} m; joint_limits margin {m2:.3} hand {e2:.2e} m");
    for (name, e) in [("minimum_norm", e0), ("manipulability", e1), ("joint_limits", e2)] {
        assert!(e < 1e-4, "{name}: hand error {e:e} m");
    }
    assert!(w1 > 1.05 * w0, "manipulability objective: w_min {w1} vs {w0}");
    assert!(m2 > m0 + 0.01, "joint-limit objective: margin {m2} vs {m0}");
}

#[test]
fn a_contact_scene_runs_the_law_with_a_null_space_objective() {
    let text = std::fs::read_to_string(catalog("panda_press_table.toml")).unwrap();
    let start = text.find("[controller]").unwrap();
    let end = text[start + 1..].find("\n[").map(|k| start + 1 + k).unwrap();
    let with = |table: &str| format!("{}[controller]\nkind = \"resolved_acceleration\"\n\n[controller.resolved_acceleration]\n{table}\n{}", &text[..start], &text[end..]);
    let strip_gains = |s: String| {
        // The press table's own [controller.<law>] tables belong to its law.
        let mut out = String::new();
        let mut skip = false;
        for line in s.lines() {
            if line.starts_with("[controller.") && !line.starts_with("[controller.resolved_acceleration]") {
                skip = true;
            } else if line.starts_with('[') {
                skip = false;
            }
            if !skip {
                out.push_str(line);
                out.push('\n');
            }
        }
        out
    };
    let path = catalog("panda_press_table.toml");
    let run = |table: &str| {
        let scene = Scene::parse(&strip_gains(with(table)), &path).unwrap_or_else(|e| panic!("{e}"));
        let out = tempfile::tempdir().unwrap();
        let s = run_scene(&scene, &RunOptions { out: out.path().to_path_buf(), frames: false }, &mut FrameRenderer::default(), &mut |_| {}).unwrap();
        let log = std::fs::read(out.path().join("panda_press_table/log.csv")).unwrap();
        (s, log)
    };
    let (plain, log_plain) = run("null_space = \"minimum_norm\"");
    let (limits, log_limits) = run("null_space = \"joint_limits\"\nnull_space_gain = 100.0");
    let contact = |s: &scenes::SceneSummary| s.contact.as_ref().and_then(|c| c.first_contact);
    assert!(contact(&plain).is_some() && contact(&limits).is_some(), "both reach the table");
    assert_ne!(log_plain, log_limits, "the joint-limit objective changed nothing");
}

#[test]
fn bad_null_space_options_are_refused_naming_the_field() {
    let err = |table: &str| parse(&rrr_scene(table)).map(|_| ()).unwrap_err().to_string();
    let e = err("null_space = \"sideways\"");
    assert!(e.contains("controller.resolved_acceleration.null_space") && e.contains("manipulability"), "{e}");
    let e = err("null_space = \"manipulability\"");
    assert!(e.contains("null_space_gain"), "{e}");
    let e = err("null_space = \"obstacle\"\nnull_space_gain = 1.0");
    assert!(e.contains("controller.resolved_acceleration.obstacle"), "{e}");
    // No redundancy: planar_rr has as many joints as task rows.
    let rr = std::fs::read_to_string(catalog("rr_computed_torque.toml")).unwrap();
    let rr = rr.replace("kind = \"computed_torque\"", "kind = \"resolved_acceleration\"").replace("[controller.computed_torque]\nkp = [400.0, 400.0]\nkv = [40.0, 40.0]", "[controller.resolved_acceleration]\nnull_space = \"minimum_norm\"");
    let e = parse(&rr).map(|_| ()).unwrap_err().to_string();
    assert!(e.contains("more joints than task rows"), "{e}");
}
