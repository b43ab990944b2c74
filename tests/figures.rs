//! The figure book (`scenes/figures/`): every section of the book has a
//! figure; figures render on the headless adapter with their checks
//! passing; a wrong figure fails its check; the drawing fills the frame;
//! the CLI writes the book's index.

use std::path::{Path, PathBuf};
use std::process::Command;

use scenes::figures::{book, default_dir, figure_files, run_figure, FigureScene};
use scenes::runner::FrameRenderer;

fn all_figures() -> Vec<FigureScene> {
    figure_files(&default_dir()).unwrap().iter().map(|f| FigureScene::load(f).unwrap()).collect()
}

fn figure(name: &str) -> FigureScene {
    FigureScene::load(&default_dir().join(format!("{name}.toml"))).unwrap()
}

#[test]
fn every_section_of_the_book_has_a_figure() {
    let figures = all_figures();
    let sections = book::sections();
    assert!(sections.len() >= 70, "SECTIONS.txt lists {} sections", sections.len());
    let missing: Vec<String> = sections
        .iter()
        .filter(|s| !figures.iter().any(|f| f.sections.contains(&s.number)))
        .map(|s| format!("{} {}", s.number, s.title))
        .collect();
    assert!(missing.is_empty(), "sections without a figure: {missing:?}");
    // Every figure has a check (a figure that cannot fail is no figure).
    for f in &figures {
        assert!(!f.checks.is_empty(), "{} has no [checks]", f.name);
    }
}

#[test]
fn the_section_list_is_the_books_table_of_contents() {
    // The project's shared TOC sits beside the repository when it is there.
    let toc = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/TOC.md");
    let Ok(text) = std::fs::read_to_string(&toc) else { return };
    let numbers: Vec<String> = text.lines().filter_map(|l| l.split("**").nth(1).map(str::to_string)).collect();
    let ours: Vec<String> = book::sections().into_iter().map(|s| s.number).collect();
    assert_eq!(ours, numbers, "scenes/figures/SECTIONS.txt differs from {}", toc.display());
}

/// Bounding box (x0, y0, x1, y1) of the saturated (coloured) pixels — links,
/// frame axes, ellipses; not text, white or grey.
fn coloured_bbox(img: &renders::image::RgbaImage) -> (u32, u32, u32, u32) {
    let (mut x0, mut y0, mut x1, mut y1) = (u32::MAX, u32::MAX, 0, 0);
    for (x, y, p) in img.enumerate_pixels() {
        let [r, g, b, _] = p.0;
        let (hi, lo) = (r.max(g).max(b) as i32, r.min(g).min(b) as i32);
        if hi - lo > 60 {
            (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
        }
    }
    (x0, y0, x1, y1)
}

#[test]
fn book_figures_render_with_passing_checks_and_fill_the_frame() {
    let out = tempfile::tempdir().unwrap();
    let mut renderer = FrameRenderer::default();
    for name in ["c1_rr_frames", "c3_puma_dh", "c3_puma_ik", "c4_rr_velocity_ellipses", "c2_rpy", "c6_rr_torque_split", "c6_puma_mass_matrix", "c7_3rrr_assembly", "c7_delta"] {
        let f = figure(name);
        let s = run_figure(&f, out.path(), &mut renderer).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(s.passed, "{name}: {:?}", s.checks);
        let png = s.out_dir.join("figure.png");
        let img = renders::image::open(&png).unwrap().to_rgba8();
        assert_eq!((img.width(), img.height()), (1920, 1080), "{name}: slides are 16:9 at 1920×1080");
        if ["arm_pose", "ik_branches", "ellipses", "delta"].contains(&f.figure.kind()) {
            let (x0, y0, x1, y1) = coloured_bbox(&img);
            let fill = ((x1 - x0) as f64 / 1920.0).max((y1 - y0) as f64 / 1080.0);
            assert!((0.5..=0.85).contains(&fill), "{name}: the mechanism fills {:.0} % of the frame", 100.0 * fill);
        }
        // Plots come as SVG too.
        if f.figure.kind() == "torque_split" || f.figure.kind() == "mass_matrix" {
            assert!(s.out_dir.join("figure.svg").is_file(), "{name}: no SVG");
        }
    }
    // Every IK branch of the Puma reproduces the hand pose; 8 distinct ones.
    let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.path().join("c3_puma_ik/summary.json")).unwrap()).unwrap();
    let check = |n: &str| s["checks"].as_array().unwrap().iter().find(|c| c["name"] == n).unwrap()["value"].as_f64().unwrap();
    assert_eq!(check("min_branches"), 8.0);
    assert!(check("max_fk_error") < 1e-9);
}

#[test]
fn a_figure_whose_content_is_wrong_fails_its_check() {
    let out = tempfile::tempdir().unwrap();
    let mut renderer = FrameRenderer::default();
    let path: PathBuf = default_dir().join("c3_rr_ik.toml");
    // Expect 3 IK branches of a 2-DOF arm: the figure draws 2, the check fails.
    let text = std::fs::read_to_string(&path).unwrap().replace("min_branches = 2", "min_branches = 3");
    let f = FigureScene::parse(&text, &path).unwrap();
    let s = run_figure(&f, out.path(), &mut renderer).unwrap();
    assert!(!s.passed);
    // A check the kind does not compute is an error naming what it does compute.
    let text = std::fs::read_to_string(&path).unwrap().replace("min_branches = 2", "max_torque = 1.0");
    let f = FigureScene::parse(&text, &path).unwrap();
    let e = run_figure(&f, out.path(), &mut renderer).unwrap_err().to_string();
    assert!(e.contains("checks.max_torque") && e.contains("min_branches"), "{e}");
    // Bad thresholds and unknown sections are refused at load, naming the key.
    let bad = std::fs::read_to_string(&path).unwrap().replace("max_fk_error = 1e-9", "max_fk_error = nan");
    assert!(FigureScene::parse(&bad, &path).unwrap_err().to_string().contains("checks.max_fk_error"));
    let bad = std::fs::read_to_string(&path).unwrap().replace("sections = [\"3.3\"]", "sections = [\"3.9\"]");
    assert!(FigureScene::parse(&bad, &path).unwrap_err().to_string().contains("sections"));
    let bad = std::fs::read_to_string(&path).unwrap().replace("name = \"c3_rr_ik\"", "name = \"../escape\"");
    assert!(FigureScene::parse(&bad, &path).unwrap_err().to_string().contains("name"));
}

#[test]
fn figures_command_writes_the_chapter_and_its_index() {
    let out = tempfile::tempdir().unwrap();
    let dir = out.path().join("book");
    let o = Command::new(env!("CARGO_BIN_EXE_mechlab")).args(["figures", "--chapter", "2", "--out"]).arg(&dir).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let index = std::fs::read_to_string(dir.join("index.html")).unwrap();
    for f in all_figures().iter().filter(|f| f.sections.iter().any(|s| s.starts_with("2."))) {
        assert!(index.contains(&format!("{}/figure.png", f.name)), "index lacks {}", f.name);
        assert!(dir.join(&f.name).join("figure.png").is_file());
    }
    assert!(index.contains("2.2.3 RPY angles"));
    // The last line splits the time: render (with frames/s), encode, plots, the rest.
    let stdout = String::from_utf8_lossy(&o.stdout);
    let split = stdout.lines().last().unwrap_or("");
    let number_after = |key: &str| -> f64 {
        let rest = &split[split.find(key).unwrap_or_else(|| panic!("no {key:?} in {split:?}")) + key.len()..];
        rest.split_whitespace().next().unwrap().trim_start_matches('(').parse().unwrap_or_else(|e| panic!("{key:?} in {split:?}: {e}"))
    };
    let chapter2 = all_figures().iter().filter(|f| f.sections.iter().any(|s| s.starts_with("2."))).count() as f64;
    assert!(number_after("render ") > 0.0 && number_after("s (") >= chapter2, "{split}");
    let pngs: f64 = split[split.find("encode ").unwrap()..].split('(').nth(1).and_then(|t| t.split_whitespace().next()).and_then(|n| n.parse().ok()).unwrap_or(0.0);
    assert!(split.contains("frames/s") && number_after("encode ") >= 0.0 && pngs >= chapter2 && split.contains("models and simulation"), "{split}");
}

/// A handful of book figures, one per family of drawing (frames, DH frames,
/// ellipses, ellipsoids, statics, the 3-RRR), rendered at 960×540 and
/// compared with the references in `tests/golden/figures/` by the one
/// golden law (`renders::golden`). CI runs this on Vulkan (lavapipe) and
/// again on GL (llvmpipe): both must match the same references.
/// `MECHLAB_BLESS=1` rewrites them.
#[test]
fn book_figures_match_their_golden_images() {
    let out = tempfile::tempdir().unwrap();
    let golden = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/figures");
    let review = Path::new(env!("CARGO_TARGET_TMPDIR")).join("golden-figures");
    let mut renderer = FrameRenderer::default();
    let mut failures = Vec::new();
    for name in ["c1_rr_frames", "c2_rpy", "c3_puma_dh", "c4_puma_ellipsoids", "c5_rr_statics", "c7_3rrr_assembly", "c7_delta"] {
        let mut f = figure(name);
        f.output = scenes::figures::FigureOutput { width: 960, height: 540 };
        let s = run_figure(&f, out.path(), &mut renderer).unwrap_or_else(|e| panic!("{name}: {e}"));
        let img = renders::image::open(s.out_dir.join("figure.png")).unwrap().to_rgba8();
        if let Err(e) = renders::golden::check_golden(&img, &golden.join(format!("{name}.png")), &review) {
            failures.push(e);
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// §9 comparison figures: the RR wall press run with each of the seven
/// contact-capable laws; every law runs, the force-capable ones hold 10 N
/// within 1 % (largest: impedance, 0.064 N), and the check fails when the
/// bound is below what the laws reach; the main figure is the overlay of
/// their normal forces (with its SVG), the bars and the table come along.
#[test]
fn the_controller_comparison_figure_runs_every_law() {
    let out = tempfile::tempdir().unwrap();
    let mut renderer = FrameRenderer::default();
    let f = figure("c9_press_by_controller");
    let s = run_figure(&f, out.path(), &mut renderer).unwrap();
    assert!(s.passed, "{:?}", s.checks);
    let value = |n: &str| s.checks.iter().find(|c| c.name == n).unwrap().value;
    assert_eq!(value("min_laws_run"), 7.0);
    let steady = value("max_force_capable_steady_error");
    assert!(steady > 1e-3 && steady < 0.1, "{steady}");
    for file in ["figure.png", "figure.svg", "plots_contact_force_steady_error.png", "table.md"] {
        assert!(s.out_dir.join(file).is_file(), "{file}");
    }
    let table = std::fs::read_to_string(s.out_dir.join("table.md")).unwrap();
    assert_eq!(table.lines().filter(|l| l.starts_with("| p0")).count(), 7, "{table}");
    let path = default_dir().join("c9_press_by_controller.toml");
    let strict = std::fs::read_to_string(&path).unwrap().replace("max_force_capable_steady_error = 0.1", "max_force_capable_steady_error = 0.001");
    let s = run_figure(&FigureScene::parse(&strict, &path).unwrap(), out.path(), &mut renderer).unwrap();
    assert!(!s.passed);
}

/// §8 self-motion: six poses of the planar 3R on one hand point (spread
/// round-off); moving one joint of one pose breaks it and fails the check.
#[test]
fn the_self_motion_figure_keeps_the_hand_on_one_point() {
    let out = tempfile::tempdir().unwrap();
    let mut renderer = FrameRenderer::default();
    let s = run_figure(&figure("c8_self_motion"), out.path(), &mut renderer).unwrap();
    assert!(s.passed, "{:?}", s.checks);
    let spread = s.checks.iter().find(|c| c.name == "max_hand_spread").unwrap().value;
    assert!(spread < 1e-12, "{spread}");
    let path = default_dir().join("c8_self_motion.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let first = text.find("    [").unwrap() + 5;
    // Add 0.01 rad to the first joint of the first pose: the hand moves ~6 mm.
    let end = first + text[first..].find(',').unwrap();
    let q1: f64 = text[first..end].trim().parse().unwrap();
    let broken = format!("{}{}{}", &text[..first], q1 + 0.01, &text[end..]);
    let s = run_figure(&FigureScene::parse(&broken, &path).unwrap(), out.path(), &mut renderer).unwrap();
    assert!(!s.passed);
}
