//! §8 redundancy scenes end to end (issue 9 items 2 and 4), no frames: the
//! catalog's `planar_rrr_redundancy` scene runs its four resolutions on the
//! rapier twin in closed loop, and the produced metrics show the issue's test
//! lines — joint-limit avoidance keeps every joint ≥ 5 % of its range from
//! its limit where the plain (none) resolution goes below it, the
//! manipulability objective raises the minimum manipulability, the obstacle
//! objective raises the clearance, the hand error stays bounded for all —
//! and two runs write byte-identical logs. The Panda scene shows the same on
//! the 6-D pose task. Bad input is refused by field.

use std::path::{Path, PathBuf};

use scenes::catalog::AnyScene;
use scenes::redundancy::{run_redundancy, RedundancyScene, RedundancySummary, VariantFigures, VariantLaw};
use scenes::runner::FrameRenderer;
use scenes::SceneFile;
use scenes::SceneError;

/// Counts this thread's heap allocations (tests run on several threads).
struct CountingAlloc;

thread_local! {
    static ALLOCATIONS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

unsafe impl std::alloc::GlobalAlloc for CountingAlloc {
    unsafe fn alloc(&self, layout: std::alloc::Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        unsafe { std::alloc::System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: std::alloc::Layout) {
        unsafe { std::alloc::System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: std::alloc::Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        unsafe { std::alloc::System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

fn allocations() -> usize {
    ALLOCATIONS.with(|c| c.get())
}

fn catalog_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/catalog").join(name)
}

fn run(scene: &RedundancyScene, out: &Path) -> RedundancySummary {
    run_redundancy(scene, out, false, &mut FrameRenderer::default(), &mut |_| {}).unwrap()
}

fn row<'a>(s: &'a RedundancySummary, variant: &str) -> &'a VariantFigures {
    s.table.rows.iter().find(|r| r.variant == variant).unwrap()
}

#[test]
fn planar_rrr_redundancy_scene_shows_each_objective_and_is_deterministic() {
    let AnyScene::Redundancy(scene) = AnyScene::load(&catalog_path("planar_rrr_redundancy.toml")).unwrap() else {
        panic!("the catalog scene must load as a redundancy scene");
    };
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let s = run(&scene, a.path());
    for r in &s.table.rows {
        eprintln!("{r:?}");
    }
    assert!(s.passed, "{:#?}", s.checks);
    let (none, limits, manip, obst) =
        (row(&s, "none"), row(&s, "joint_limits"), row(&s, "manipulability"), row(&s, "obstacle"));
    // Joint limits: none goes below 5 % of the range (here past the limit), the objective keeps ≥ 5 %.
    assert!(none.min_joint_margin < 0.05, "none: {}", none.min_joint_margin);
    assert!(limits.min_joint_margin >= 0.05, "joint_limits: {}", limits.min_joint_margin);
    // Manipulability: its minimum along the task is raised.
    assert!(manip.min_manipulability > 1.1 * none.min_manipulability, "{} vs {}", manip.min_manipulability, none.min_manipulability);
    // Obstacle: the clearance is raised.
    let (d_none, d_obst) = (none.min_obstacle_distance.unwrap(), obst.min_obstacle_distance.unwrap());
    assert!(d_obst > d_none + 0.02, "{d_obst} vs {d_none}");
    // The hand follows the task for every resolution.
    for r in &s.table.rows {
        assert!(r.max_hand_error <= 2e-3, "{}: {}", r.variant, r.max_hand_error);
    }
    // Outputs and determinism.
    let dir = a.path().join("planar_rrr_redundancy");
    for f in ["table.md", "table.csv", "table.json", "summary.json", "plots/joint_margin.svg", "plots/manipulability.png", "plots/hand_error.png", "plots/obstacle_distance.svg"] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    run(&scene, b.path());
    let read = |d: &Path, f: &str| std::fs::read(d.join("planar_rrr_redundancy").join(f)).unwrap();
    for v in ["none", "joint_limits", "manipulability", "obstacle"] {
        let f = format!("{v}/log.csv");
        assert_eq!(read(a.path(), &f), read(b.path(), &f), "{f} differs between runs");
    }
    assert_eq!(read(a.path(), "table.json"), read(b.path(), "table.json"));
}

#[test]
fn planar_rrr_redundancy_frames_and_strip_have_a_row_per_variant() {
    let scene = RedundancyScene::load(&catalog_path("planar_rrr_redundancy.toml")).unwrap();
    let out = tempfile::tempdir().unwrap();
    let s = run_redundancy(&scene, out.path(), true, &mut FrameRenderer::default(), &mut |_| {}).unwrap();
    let dir = out.path().join("planar_rrr_redundancy");
    // 2.5 s at 5 frames/s: t = 0, 0.2, …, 2.4 → 13 frames per variant.
    assert_eq!(s.frames, 4 * 13);
    for v in ["none", "joint_limits", "manipulability", "obstacle"] {
        assert_eq!(std::fs::read_dir(dir.join(v).join("frames")).unwrap().count(), 13, "{v}");
    }
    let strip = renders::image::open(dir.join("strip.png")).unwrap().to_rgba8();
    let (tw, th) = (scene.output.width / 2, scene.output.height / 2);
    assert_eq!(strip.dimensions(), (4 * tw, 4 * th));
    // Every panel shows something (the arm), not a blank tile.
    for r in 0..4 {
        for c in 0..4 {
            let inked = (0..th)
                .flat_map(|y| (0..tw).map(move |x| (x, y)))
                .filter(|&(x, y)| strip.get_pixel(c * tw + x, r * th + y).0[..3].iter().any(|&v| v < 200))
                .count();
            assert!(inked > 500, "panel ({r}, {c}) nearly blank: {inked} px");
        }
    }
}

#[test]
fn panda_redundancy_scene_keeps_q7_off_its_limit_on_the_6d_task() {
    let scene = RedundancyScene::load(&catalog_path("panda_redundancy.toml")).unwrap();
    let out = tempfile::tempdir().unwrap();
    let s = run(&scene, out.path());
    for r in &s.table.rows {
        eprintln!("{r:?}");
    }
    assert!(s.passed, "{:#?}", s.checks);
    let (none, limits, obst) = (row(&s, "none"), row(&s, "joint_limits"), row(&s, "obstacle"));
    assert!(none.min_joint_margin < 0.0 && none.min_margin_joint == 7, "none must overrun q7's limit: {none:?}");
    assert!(limits.min_joint_margin >= 0.05, "joint_limits: {}", limits.min_joint_margin);
    assert!(obst.min_obstacle_distance.unwrap() > none.min_obstacle_distance.unwrap() + 0.02);
    for r in &s.table.rows {
        assert!(r.max_hand_error <= 2e-3 && r.max_orientation_error.unwrap() <= 5e-3, "{r:?}");
    }
}

#[test]
fn control_and_log_stage_allocates_nothing_per_tick() {
    // The per-tick stage of every variant (law, figures, log rows) within its
    // reserved rows. (rapier's own step is outside this stage: measured at
    // about 8–16 small allocations per multibody step in rapier 0.36.1.)
    for file in ["planar_rrr_redundancy.toml", "panda_redundancy.toml"] {
        let scene = RedundancyScene::load(&catalog_path(file)).unwrap();
        let model = scene.model().unwrap();
        for v in scene.variants() {
            let ticks = 500;
            let used = if model.dof() == 3 {
                let mut lp = VariantLaw::<2, 3>::new(&scene, &model, [0, 1], v, ticks).unwrap();
                let mut q: [f64; 3] = scene.initial.q.clone().try_into().unwrap();
                let qd = [0.1; 3];
                let before = allocations();
                for k in 0..=ticks {
                    lp.tick(&model, k as f64 * 1e-3, &q, &qd).unwrap();
                    q.iter_mut().for_each(|x| *x += 1e-4);
                }
                allocations() - before
            } else {
                let mut lp = VariantLaw::<6, 7>::new(&scene, &model, [0, 1, 2, 3, 4, 5], v, ticks).unwrap();
                let mut q: [f64; 7] = scene.initial.q.clone().try_into().unwrap();
                let qd = [0.1; 7];
                let before = allocations();
                for k in 0..=ticks {
                    lp.tick(&model, k as f64 * 1e-3, &q, &qd).unwrap();
                    q.iter_mut().for_each(|x| *x += 1e-4);
                }
                allocations() - before
            };
            assert_eq!(used, 0, "{file} {v:?}: {used} allocations in {ticks} ticks");
        }
    }
}

#[test]
fn unknown_variant_is_refused_naming_the_field() {
    let text = std::fs::read_to_string(catalog_path("planar_rrr_redundancy.toml"))
        .unwrap()
        .replace("\"manipulability\", \"obstacle\"]", "\"manipulabilty\", \"obstacle\"]");
    let err = RedundancyScene::parse(&text, Path::new("bad.toml")).unwrap_err();
    match &err {
        SceneError::Invalid { field, value, .. } => {
            assert_eq!(field, "redundancy.variants[2]");
            assert!(value.contains("manipulabilty"));
        }
        e => panic!("expected Invalid, got {e}"),
    }
    assert!(err.to_string().contains("joint_limits"), "the message lists the known variants: {err}");
}

#[test]
fn joint_limit_variant_without_limits_is_refused() {
    let text: String = std::fs::read_to_string(catalog_path("planar_rrr_redundancy.toml"))
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with("limits ="))
        .map(|l| format!("{l}\n"))
        .collect();
    let err = RedundancyScene::parse(&text, Path::new("bad.toml")).unwrap_err();
    assert!(matches!(&err, SceneError::Invalid { field, .. } if field == "mechanism.limits"), "{err}");
}

/// A line's turn is one rotation about a fixed axis the short way
/// (`mechanics::trajectory::HandPath::line_to`): a rotation vector of π rad
/// or more is refused, naming the field.
#[test]
fn line_rotation_of_pi_or_more_is_refused_naming_the_field() {
    let text = std::fs::read_to_string(catalog_path("panda_redundancy.toml"))
        .unwrap()
        .replace("rotation = [0.0, 0.0, -2.2]", "rotation = [0.0, 0.0, -3.5]");
    let err = RedundancyScene::parse(&text, Path::new("bad.toml")).unwrap_err();
    match &err {
        SceneError::Invalid { field, .. } => assert_eq!(field, "task.rotation"),
        e => panic!("expected Invalid, got {e}"),
    }
    let ok = std::fs::read_to_string(catalog_path("panda_redundancy.toml")).unwrap();
    assert!(RedundancyScene::parse(&ok, Path::new("ok.toml")).is_ok());
}

/// The redundancy scene of an arm given as a published URDF, not a builtin:
/// the KUKA iiwa 14 of `scenes/robots/` (7 joints) on the 6-D hand pose.
fn iiwa_scene(variants: &str) -> String {
    format!(
        r#"name = "iiwa14_redundancy"
[mechanism]
kind = "serial"
file = "../robots/iiwa14/iiwa14_spheres_collision.urdf"
tip = "iiwa_link_ee"
package_path = ["../robots"]
link_radius = 0.04
# The URDF's limits, but the last joint's narrowed to ±0.8 rad.
limits = [[-2.967, 2.967], [-2.094, 2.094], [-2.967, 2.967], [-2.094, 2.094], [-2.967, 2.967], [-2.094, 2.094], [-0.8, 0.8]]

[initial]
q = [0.0, 0.5, 0.0, -1.2, 0.0, 0.8, 0.0]

[task]
kind = "line"
displacement = [0.0, 0.1, -0.05]
rotation = [0.0, 0.0, 1.5]
move_time = 1.0

[controller]
kind = "resolved_acceleration"

[redundancy]
variants = {variants}
null_damping = 10.0
joint_limit_gain = 1000.0

[simulation]
duration = 1.2
dt = 0.001
"#
    )
}

/// Any serial arm with more joints than task rows runs the §8 comparison:
/// the iiwa 14 from its URDF gets the 6-D pose task (rows [v; ω], found from
/// its joint axes, not its name), tracks the line with both resolutions
/// (default gains ω² and 2ω, ω = 20 rad/s), and with the last joint's range
/// narrowed by `mechanism.limits` the joint-limit objective keeps it inside
/// where the minimum-norm motion runs past it.
#[test]
fn a_urdf_arm_runs_the_redundancy_comparison_on_the_hand_pose() {
    let path = catalog_path("iiwa14_redundancy.toml");
    let scene = match AnyScene::parse(&iiwa_scene(r#"["none", "joint_limits"]"#), &path).unwrap() {
        AnyScene::Redundancy(s) => s,
        other => panic!("a serial arm with a hand-path task is a redundancy scene, got {:?}", other.name()),
    };
    assert_eq!(scene.gains(&[0, 1, 2, 3, 4, 5]).0[0], 400.0, "derived K_p = ω²");
    let out = tempfile::tempdir().unwrap();
    let s = run(&scene, out.path());
    assert_eq!(s.table.task_rows, vec![0, 1, 2, 3, 4, 5]);
    let (none, limits) = (row(&s, "none"), row(&s, "joint_limits"));
    for r in [none, limits] {
        assert!(r.max_hand_error < 2e-3, "{}: hand error {}", r.variant, r.max_hand_error);
        assert!(r.max_orientation_error.unwrap() < 5e-3, "{}: orientation error {:?}", r.variant, r.max_orientation_error);
    }
    // The turn about the vertical, left to the minimum-norm resolution, runs
    // the narrowed last joint past its limit (margin -0.35 of its range);
    // the barrier objective takes it with the other joints (margin +0.04).
    assert!(none.min_joint_margin < 0.0 && none.min_margin_joint == 7, "none: margin {} at joint {}", none.min_joint_margin, none.min_margin_joint);
    assert!(limits.min_joint_margin > 0.02, "joint_limits: margin {} at joint {}", limits.min_joint_margin, limits.min_margin_joint);
    println!("iiwa14: margin none {:.4} (joint {}) joint_limits {:.4} (joint {}); hand error {:.2e} / {:.2e}", none.min_joint_margin, none.min_margin_joint, limits.min_joint_margin, limits.min_margin_joint, none.max_hand_error, limits.max_hand_error);
}

/// A redundancy scene whose arm has no null space on its task, a law that
/// has no null-space term, or a `[redundancy]` table beside a contact task
/// is refused at load, naming the field and what is allowed.
#[test]
fn redundancy_without_a_null_space_or_a_hand_path_is_refused_naming_the_field() {
    let path = catalog_path("bad.toml");
    let expect = |text: String, field: &str, says: &str| match AnyScene::parse(&text, &path) {
        Err(e @ SceneError::Invalid { .. }) => {
            let SceneError::Invalid { field: f, .. } = &e else { unreachable!() };
            assert_eq!(f, field, "{e}");
            assert!(e.to_string().contains(says), "{e}");
        }
        Err(e) => panic!("expected Invalid on {field}, got {e}"),
        Ok(s) => panic!("accepted {}", s.name()),
    };
    let ok = iiwa_scene(r#"["none"]"#);
    expect(ok.replace("[-0.8, 0.8]]", "[0.8, -0.8]]"), "mechanism.limits[6]", "lower < upper");
    let bare: String = ok.lines().filter(|l| !l.starts_with("limits =")).map(|l| format!("{l}\n")).collect();
    expect(bare.replace("[initial]", "limits = [[-1.0, 1.0]]\n\n[initial]"), "mechanism.limits", "7 pairs");
    // The same scene on a builtin arm starting at q.
    let builtin = |name: &str, q: &str| {
        bare.replace("file = \"../robots/iiwa14/iiwa14_spheres_collision.urdf\"\ntip = \"iiwa_link_ee\"\npackage_path = [\"../robots\"]", &format!("builtin = \"{name}\""))
            .replace("q = [0.0, 0.5, 0.0, -1.2, 0.0, 0.8, 0.0]", &format!("q = {q}"))
    };
    // The Puma 560: 6 joints on the 6-row pose task.
    expect(builtin("puma560", "[0.0, 0.5, -0.5, 0.0, 0.3, 0.0]"), "mechanism", "more joints than task rows");
    expect(ok.replace("kind = \"resolved_acceleration\"", "kind = \"computed_torque\""), "controller.kind", "resolved_acceleration");
    expect(ok.replace("kind = \"line\"", "kind = \"press\""), "task.kind", "line, circle");
    // A planar arm with too few joints: planar_rr has 2 joints on 2 rows.
    expect(builtin("planar_rr", "[0.3, 0.5]"), "mechanism", "2 joints on a 2-row task");
    // Gains: one value or one per task row.
    expect(ok.replace("[redundancy]", "[controller.resolved_acceleration]\nkp = [1.0, 2.0]\n\n[redundancy]"), "controller.resolved_acceleration.kp", "one per row");
    // Every missing required key of the redundancy format at once.
    let err = AnyScene::parse(&ok.replace("[controller]\nkind = \"resolved_acceleration\"\n", "").replace("move_time = 1.0\n", ""), &path).unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("controller (line 1") && msg.contains("task.move_time (line"), "{msg}");
}

/// `[hardware]` in a §8 redundancy scene: 4096 × 4 encoders behind 100:1
/// gears (velocity by differencing) and a 12-bit D/A on ±20 N·m between the resolved-acceleration
/// law and the planar RRR's joints, through the one tick function
/// (`sim::Rig::tick`). The scene still passes its checks, its logs differ
/// from the ideal run's, and a bad chain is refused naming the field.
#[test]
fn hardware_section_puts_the_chain_between_the_redundancy_law_and_the_joints() {
    let path = catalog_path("planar_rrr_redundancy.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let chain = "\n[hardware.encoder]\npulses_per_rev = 4096\ngear_ratio = [100.0]\n\n[hardware.dac]\nbits = 12\nrange = [20.0]\n";
    let AnyScene::Redundancy(quantised) = AnyScene::parse(&(text.clone() + chain), &path).unwrap() else { panic!("a redundancy scene") };
    let AnyScene::Redundancy(ideal) = AnyScene::parse(&text, &path).unwrap() else { panic!("a redundancy scene") };
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let (sq, si) = (run(&quantised, a.path()), run(&ideal, b.path()));
    assert!(sq.passed, "{:#?}", sq.checks);
    let log = |d: &Path| std::fs::read(d.join("planar_rrr_redundancy/none/log.csv")).unwrap();
    assert_ne!(log(a.path()), log(b.path()), "the chain changed nothing");
    let (eq, ei) = (row(&sq, "none").max_hand_error, row(&si, "none").max_hand_error);
    eprintln!("planar RRR redundancy, none: max hand error {eq:.3e} m through the chain, {ei:.3e} m ideal");
    assert!(eq > ei, "quantised sensing should cost some accuracy: {eq:e} vs {ei:e}");
    let bad = text + "\n[hardware.encoder]\npulses_per_rev = 4096\ndecoding = 3\n";
    let Err(err) = AnyScene::parse(&bad, &path) else { panic!("a bad decoding factor must be refused") };
    assert!(err.to_string().contains("hardware.encoder"), "{err}");
}
