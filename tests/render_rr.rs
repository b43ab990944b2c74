//! Frames show the physics where the analytic model says it is: the projected
//! FK hand point lies within 3 px of the end of the rendered hand capsule, for
//! two poses; and a frame is not blank.

use mechanics::arms::PlanarRr;
use nalgebra::{Point3, Vector2};
use renders::{Camera, Renderer, RendererOptions};
use std::path::Path;

const W: u32 = 640;
const H: u32 = 480;

/// Pixels of link 2 (orange: red well above blue).
fn is_link2(p: &renders::image::Rgba<u8>) -> bool {
    let [r, g, b, _] = p.0;
    r as i32 - b as i32 > 80 && r > g
}

fn check_pose(renderer: &mut Renderer, arm: &PlanarRr, q: [f64; 2]) {
    let radius = 0.025;
    let f = arm.frames(&q);
    let list = scenes::draw::planar_arm(&[f.link1, f.link2], None, &[arm.l1, arm.l2], radius);
    let camera = Camera::planar_xy(Point3::origin(), 1.15 * (arm.l1 + arm.l2));
    let img = renderer.render(&list, &camera).unwrap();
    let non_white = img.pixels().filter(|p| p.0[0] < 250 || p.0[1] < 250 || p.0[2] < 250).count();
    assert!(non_white > 1000, "frame nearly blank: {non_white} px");

    let hand = arm.hand_position(&q);
    let (hx, hy) = camera.project(&Point3::new(hand.x, hand.y, 0.0), W, H);
    let elbow = f.link2.translation.vector;
    let (ex, ey) = camera.project(&Point3::new(elbow.x, elbow.y, 0.0), W, H);
    let dir = Vector2::new(hx - ex, hy - ey).normalize();
    let px_per_m = H as f64 / (2.0 * 1.15 * (arm.l1 + arm.l2));
    let r_px = radius * px_per_m;
    // The capsule's far end along the link, and the lateral centre of its cap.
    let mut far = f64::MIN;
    let pixels: Vec<(f64, f64)> = img
        .enumerate_pixels()
        .filter(|(_, _, p)| is_link2(p))
        .map(|(x, y, _)| {
            let d = Vector2::new(x as f64 + 0.5 - ex, y as f64 + 0.5 - ey);
            (d.dot(&dir), d.x * -dir.y + d.y * dir.x)
        })
        .inspect(|(along, _)| far = far.max(*along))
        .collect();
    assert!(pixels.len() > 200, "link 2 not visible");
    let cap: Vec<f64> = pixels.iter().filter(|(a, _)| *a > far - r_px).map(|(_, l)| *l).collect();
    let lateral = cap.iter().sum::<f64>() / cap.len() as f64;
    let hand_along = Vector2::new(hx - ex, hy - ey).norm();
    let end_along = far - r_px;
    let err = ((end_along - hand_along).powi(2) + lateral.powi(2)).sqrt();
    eprintln!("q = {q:?}: hand at ({hx:.1}, {hy:.1}) px, capsule end off by {err:.2} px");
    assert!(err <= 3.0, "capsule end {err:.2} px from the FK hand point");
}

#[test]
fn rendered_hand_matches_forward_kinematics() {
    let mut renderer = Renderer::new(RendererOptions { width: W, height: H, msaa: 4, background: renders::Color::WHITE })
        .expect("a wgpu adapter (see README: mesa-vulkan-drivers or Mesa EGL)");
    let arm = PlanarRr::default();
    check_pose(&mut renderer, &arm, [0.4, 0.9]);
    check_pose(&mut renderer, &arm, [-2.0, -1.3]);
}

/// Bounding box (x0, y0, x1, y1) of the pixels where `hit` holds, over all `imgs`.
fn union_box(imgs: &[renders::image::RgbaImage], hit: impl Fn(&renders::image::Rgba<u8>) -> bool) -> (u32, u32, u32, u32) {
    let mut b = (u32::MAX, u32::MAX, 0, 0);
    for img in imgs {
        for (x, y, _) in img.enumerate_pixels().filter(|(_, _, p)| hit(p)) {
            b = (b.0.min(x), b.1.min(y), b.2.max(x), b.3.max(y));
        }
    }
    b
}

/// Runs the catalog scene `name` with frames (its text edited by `edit`,
/// no GIF) and returns its frames in order.
fn catalog_frames(name: &str, edit: impl Fn(String) -> String) -> Vec<renders::image::RgbaImage> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("scenes/catalog/{name}.toml"));
    let text = edit(std::fs::read_to_string(&path).unwrap().replace("gif = true", "gif = false"));
    let scene = scenes::catalog::AnyScene::parse(&text, &path).unwrap();
    let out = tempfile::tempdir().unwrap();
    assert!(scene.run(out.path(), true, &mut scenes::runner::FrameRenderer::default()).unwrap());
    let dir = out.path().join(name).join("frames");
    let mut files: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().path()).collect();
    files.sort();
    files.iter().map(|f| renders::image::open(f).unwrap().to_rgba8()).collect()
}

/// The catalog's computed-torque RR scene, rendered as a lecturer gets it:
/// the camera centres the region the motion sweeps and the arm's links (blue
/// and orange) fill 50–85 % of the frame's height over the run; the title
/// is the scene's, in dark text at the top centre; the time stamps show the
/// digits of the frame period (15 frames/s: two decimals).
#[test]
fn catalog_rr_frames_fit_the_motion_and_carry_title_and_rounded_stamps() {
    // The main drawing's fit (the magnified-error inset is tested below).
    let imgs = catalog_frames("rr_computed_torque", |t| t.replace("frame_rate = 15.0", "frame_rate = 5.0").replace("error_inset = 50.0", ""));
    assert_eq!(imgs.len(), 21, "4 s at 5 frames/s");
    let (w, h) = imgs[0].dimensions();
    // Link pixels: saturated blue (link 1) or orange (link 2).
    let link = |p: &renders::image::Rgba<u8>| {
        let [r, g, b, _] = p.0.map(i32::from);
        (b - r > 60 && b > g) || (r - b > 80 && r > g)
    };
    let (x0, y0, x1, y1) = union_box(&imgs, link);
    let fill = (y1 - y0) as f64 / h as f64;
    assert!((0.5..=0.85).contains(&fill), "the swept links fill {:.0} % of the height (rows {y0}..{y1} of {h})", 100.0 * fill);
    let centre = ((x0 + x1) as f64 / 2.0 - w as f64 / 2.0).abs() / w as f64;
    assert!(centre < 0.1, "swept links centred within 10 % of the width: columns {x0}..{x1} of {w}");
    println!("swept links fill {:.1} % of the height, centre offset {:.1} % of the width", 100.0 * fill, 100.0 * centre);
    // The title (dark text) sits in the top 8 % of the frame, centred.
    let dark = |p: &renders::image::Rgba<u8>| p.0[0] < 80 && p.0[1] < 80 && p.0[2] < 80;
    let top: Vec<_> = imgs[..1].iter().map(|i| renders::image::imageops::crop_imm(i, w / 4, 0, w / 2, h * 8 / 100).to_image()).collect();
    let (tx0, _, tx1, _) = union_box(&top, dark);
    assert!(tx1 > tx0 + 100, "a title about 'Planar RR arm: computed torque' is drawn (dark columns {tx0}..{tx1})");
    // The stamps: "t = 0.20 s" at 5 frames/s is one decimal; the text itself is tested in renders.
    assert_eq!(renders::stamp_decimals(0.2), 1);
}

/// The catalog's RR wall press, rendered as a lecturer gets it: the camera
/// centres the region the drawing sweeps (arm, hand ball, the force arrow at
/// the task's 10 N), not the base, so the drawing is centred and fills most
/// of the frame's height; the contact force is a purple arrow of 1 cm/N
/// starting at the ball's rim, out of the wall (−x), in a colour no frame
/// axis has.
#[test]
fn catalog_rr_press_frames_centre_the_task_and_show_a_purple_force_arrow() {
    let imgs = catalog_frames("rr_press_wall", |t| t);
    let (w, h) = imgs[0].dimensions();
    let link = |p: &renders::image::Rgba<u8>| {
        let [r, g, b, _] = p.0.map(i32::from);
        (b - r > 60 && b > g) || (r - b > 80 && r > g && g > 60)
    };
    let (x0, y0, x1, y1) = union_box(&imgs, link);
    let fill = (y1 - y0) as f64 / h as f64;
    let centre_y = ((y0 + y1) as f64 / 2.0 - h as f64 / 2.0) / h as f64;
    println!("links: columns {x0}..{x1} of {w}, rows {y0}..{y1} of {h}: fill {:.1} % of the height, centre {:+.1} % of it", 100.0 * fill, 100.0 * centre_y);
    assert!(fill >= 0.35, "the arm fills only {:.0} % of the height", 100.0 * fill);
    assert!(centre_y.abs() < 0.15, "the arm sits {:+.0} % of the height off centre (rows {y0}..{y1} of {h})", 100.0 * centre_y);
    // Purple arrow pixels in the last frame (pressing at 10 N), left of the wall face.
    let purple = |p: &renders::image::Rgba<u8>| {
        let [r, g, b, _] = p.0.map(i32::from);
        r > 100 && b > 140 && g < 90 && b > r
    };
    let last = imgs.last().unwrap();
    let (ax0, ay0, ax1, ay1) = union_box(std::slice::from_ref(last), purple);
    assert!(ax1 > ax0, "no purple force arrow in the last frame");
    let arrow_w = (ax1 - ax0) as f64;
    println!("force arrow: columns {ax0}..{ax1}, rows {ay0}..{ay1}");
    assert!(arrow_w > 3.0 * (ay1 - ay0 + 1) as f64 / 4.0, "the arrow points along x (columns {ax0}..{ax1}, rows {ay0}..{ay1})");
    assert!(ax1 < x1, "the arrow points out of the wall, toward the arm (−x)");
}

/// The catalog's 3-RRR circle, rendered as a lecturer gets it: the camera
/// is fitted to what the mechanism sweeps over the run (bases, elbows, plate
/// at the IK of the reference), so the sub-arms (blue, orange, green) are
/// centred and fill ≥ 70 % of the frame's height over the run (the fixed
/// camera about the origin before gave 69 %).
#[test]
fn catalog_3rrr_frames_fit_what_the_mechanism_sweeps() {
    let imgs = catalog_frames("parallel_3rrr_circle", |t| t);
    let (w, h) = imgs[0].dimensions();
    let arm = |p: &renders::image::Rgba<u8>| {
        let [r, g, b, _] = p.0.map(i32::from);
        let (hi, lo) = (r.max(g).max(b), r.min(g).min(b));
        hi - lo > 70
    };
    let (x0, y0, x1, y1) = union_box(&imgs, arm);
    let fill = (y1 - y0) as f64 / h as f64;
    let cx = ((x0 + x1) as f64 / 2.0 - w as f64 / 2.0) / w as f64;
    let cy = ((y0 + y1) as f64 / 2.0 - h as f64 / 2.0) / h as f64;
    println!("3-RRR sub-arms: columns {x0}..{x1} of {w}, rows {y0}..{y1} of {h}: fill {:.1} % of the height, centre {:+.1} % / {:+.1} %", 100.0 * fill, 100.0 * cx, 100.0 * cy);
    assert!((0.70..=0.9).contains(&fill), "the sub-arms fill {:.0} % of the height", 100.0 * fill);
    assert!(cx.abs() < 0.05 && cy.abs() < 0.05, "off centre by {:+.0} % / {:+.0} %", 100.0 * cx, 100.0 * cy);
}

/// The catalog's gripper lift, rendered as a lecturer gets it: the camera is
/// fitted to what the run draws (finger bases, the fingers open at the start
/// and closed on the object before and after the lift, the object at both
/// heights, pedestal, friction cones), so nothing touches the frame's edges
/// (the fixed camera before cut the base blocks at the bottom edge), and the
/// drawing is centred and fills most of the height below the title.
#[test]
fn catalog_gripper_frames_fit_the_grasp_and_the_lift() {
    let imgs = catalog_frames("hand_two_finger_lift", |t| t.replace("frame_rate = 10.0", "frame_rate = 2.0"));
    let (w, h) = imgs[0].dimensions();
    // Everything drawn but the text: saturated or dark grey pixels below the title band.
    let title_band = h * 8 / 100;
    let drawn = |p: &renders::image::Rgba<u8>| {
        let [r, g, b, _] = p.0.map(i32::from);
        let (hi, lo) = (r.max(g).max(b), r.min(g).min(b));
        hi - lo > 60 || hi < 110
    };
    let body: Vec<_> = imgs.iter().map(|i| renders::image::imageops::crop_imm(i, 0, title_band, w, h - title_band).to_image()).collect();
    let (x0, y0, x1, y1) = union_box(&body, drawn);
    let (y0, y1) = (y0 + title_band, y1 + title_band);
    println!("gripper drawing: columns {x0}..{x1} of {w}, rows {y0}..{y1} of {h}");
    let margin = h / 50;
    assert!(x0 >= margin && x1 + margin < w && y1 + margin < h, "the drawing touches the frame's edge (columns {x0}..{x1}, rows {y0}..{y1} of {w}×{h})");
    let fill = (y1 - y0) as f64 / h as f64;
    assert!((0.55..=0.9).contains(&fill), "the drawing fills {:.0} % of the height", 100.0 * fill);
    let cx = ((x0 + x1) as f64 / 2.0 - w as f64 / 2.0) / w as f64;
    assert!(cx.abs() < 0.05, "off centre by {:+.0} % of the width", 100.0 * cx);
}

/// Rows of `img` in `rows` that hold text ink (black or dark grey, grey
/// antialiased edges included) in the columns `cols`: (first, last) row, or None.
fn ink_rows(img: &renders::image::RgbaImage, rows: std::ops::Range<u32>, cols: std::ops::Range<u32>) -> Option<(u32, u32)> {
    let ink = |p: &[u8]| p.iter().all(|&c| c < 170) && p.iter().max().unwrap() - p.iter().min().unwrap() < 30;
    let dark = |y: u32| cols.clone().any(|x| ink(&img.get_pixel(x, y).0[..3]));
    let hit: Vec<u32> = rows.filter(|&y| dark(y)).collect();
    Some((*hit.first()?, *hit.last()?))
}

/// Issue 16: catalog frames are 16:9 slides (1920×1080) whose text keeps
/// its share of the height at any size (`draw::TextSizes`): the legend, the
/// smallest text, has ink ≥ 2 % of the frame height (≥ 22 px at 1080), the
/// title more; rendered at 640×360 instead, the same texts shrink with the
/// height (within 15 %).
#[test]
fn catalog_frames_are_16_9_and_their_text_scales_with_the_height() {
    let sizes = |frames: &[renders::image::RgbaImage]| {
        let f = &frames[0];
        let (w, h) = f.dimensions();
        // Title: the top band, middle half of the width; legend: the bottom band, left third.
        let title = ink_rows(f, 0..h / 10, w / 4..3 * w / 4).expect("a title");
        let legend = ink_rows(f, h - h / 12..h, 0..w / 3).expect("a legend");
        (w, h, (title.1 - title.0 + 1) as f64, (legend.1 - legend.0 + 1) as f64)
    };
    let (w, h, title, legend) = sizes(&catalog_frames("rr_press_wall", |t| t));
    println!("1920×1080 frame: title ink {title} px ({:.1} %), legend ink {legend} px ({:.1} %)", 100.0 * title / h as f64, 100.0 * legend / h as f64);
    assert_eq!((w, h), (1920, 1080), "catalog frames are 16:9 slides");
    assert!(legend >= 0.02 * h as f64, "legend ink {legend} px < 2 % of {h}");
    assert!(title > legend);
    let small = catalog_frames("rr_press_wall", |t| t.replace("width = 1920", "width = 640").replace("height = 1080", "height = 360"));
    let (_, h2, title2, legend2) = sizes(&small);
    println!("640×360 frame: title ink {title2} px, legend ink {legend2} px");
    let k = h2 as f64 / h as f64;
    for (big, small, what) in [(title, title2, "title"), (legend, legend2, "legend")] {
        assert!((small / (k * big) - 1.0).abs() < 0.15, "{what}: {small} px at {h2} rows vs {big} px at {h} rows");
    }
}

/// Issue 16/17: the spatial camera fits the drawn links (their mesh and
/// capsule extents, `draw::LinkShape::corners`), not only the joint origins.
/// The UR5 pressing a wall, read from its published URDF with its meshes:
/// over the run the arm's coloured pixels stay below the title band and off
/// every edge, and fill at least 40 % of the height (the old camera cut the
/// shoulder at the top edge, under the title).
#[test]
fn spatial_frames_show_the_whole_urdf_arm_below_the_title() {
    let frames = catalog_frames("ur5_press_wall", |t| t);
    let (w, h) = frames[0].dimensions();
    // Link colours are saturated (blue, orange, green); the floor, wall, text and base are grey.
    let saturated = |p: &renders::image::Rgba<u8>| {
        let [r, g, b, _] = p.0;
        r.max(g).max(b) as i32 - r.min(g).min(b) as i32 > 70
    };
    let (x0, y0, x1, y1) = union_box(&frames, saturated);
    let fill = (y1 - y0) as f64 / h as f64;
    println!("UR5 links: columns {x0}..{x1} of {w}, rows {y0}..{y1} of {h}: fill {:.1} % of the height", 100.0 * fill);
    assert!(y0 > h / 12, "the arm reaches into the title band (row {y0})");
    assert!(x0 > w / 100 && x1 < w - w / 100 && y1 < h - h / 100, "the arm touches an edge");
    assert!(fill >= 0.4, "the arm fills only {:.0} % of the height", 100.0 * fill);
}

/// Issue 16: a scene sets its frames' camera with `[camera]` (the keys of
/// figure files: view, projection, azimuth, elevation, fill;
/// `draw::fit_camera`). The RR wall press seen in perspective from the
/// isometric view is a different picture that still frames the arm
/// (centred, off the edges); a view name the fit does not know is refused
/// at load, naming `camera.view`.
#[test]
fn a_scene_camera_sets_the_view_and_still_fits_the_arm() {
    let default = catalog_frames("rr_press_wall", |t| t);
    let iso = catalog_frames("rr_press_wall", |t| t.replace("[checks]", "[camera]\nview = \"iso\"\nprojection = \"perspective\"\nfill = 0.6\n\n[checks]"));
    assert_ne!(default[10], iso[10], "the camera changed nothing");
    let (w, h) = iso[0].dimensions();
    let (x0, y0, x1, y1) = union_box(&iso, |p| {
        let [r, g, b, _] = p.0;
        r.max(g).max(b) as i32 - r.min(g).min(b) as i32 > 70
    });
    println!("iso view: links in columns {x0}..{x1} of {w}, rows {y0}..{y1} of {h}");
    assert!(x0 > 0 && y0 > h / 12 && x1 < w - 1 && y1 < h - 1, "the arm leaves the frame");
    let cx = 0.5 * (x0 + x1) as f64 / w as f64 - 0.5;
    assert!(cx.abs() < 0.15, "off centre by {:+.0} % of the width", 100.0 * cx);
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/catalog/rr_press_wall.toml");
    let bad = std::fs::read_to_string(&path).unwrap().replace("[checks]", "[camera]\nview = \"diagonal\"\n\n[checks]");
    let Err(e) = scenes::catalog::AnyScene::parse(&bad, &path) else { panic!("an unknown view is accepted") };
    let e = e.to_string();
    assert!(e.contains("camera.view") && e.contains("iso"), "{e}");
}

/// Issue 16: the model-vs-physics difference of computed-torque frames is
/// below a pixel, so `[output] ghost_gain` magnifies it: the catalog RR scene
/// with a 0.3 % heavier link 2 in the engine (`[simulation.engine] m2`; without
/// a mismatch model and engine agree to round-off, since the replay runs the
/// engine's own midpoint scheme) draws the ghost at q + 100 (q_model − q),
/// which moves visibly off the body (thousands of pixels change against the
/// true ghost); the key is refused where no ghost is drawn, and outside [1, 1e6].
#[test]
fn ghost_gain_magnifies_the_model_vs_physics_difference() {
    // The mismatch raises the engine-exact residual, the replay error and the
    // model-side energy books past the catalog's round-off checks.
    let shorter = |t: String| {
        t.replace("duration = 4.0", "duration = 2.0")
            .replace("max_engine_residual = 1e-9", "")
            .replace("max_replay_error = 1e-6", "max_replay_error = 1e-2")
            .replace("max_energy_drift = 5e-3", "# max_energy_drift")
            .replace("max_tracking_error = 1e-3", "max_tracking_error = 1e-2")
            + "\n[simulation.engine]\nm2 = 1.5045\n"
    };
    let magnified = catalog_frames("rr_computed_torque", shorter);
    let truthful = catalog_frames("rr_computed_torque", |t| shorter(t).replace("ghost_gain = 100.0", "ghost_gain = 1.0"));
    let last = magnified.len() - 1;
    // Above the legend (whose text says ×100): the drawing only.
    let rows = magnified[last].height() * 9 / 10;
    let changed = magnified[last]
        .enumerate_pixels()
        .filter(|(_, y, _)| *y < rows)
        .filter(|(x, y, a)| a.0.iter().zip(truthful[last].get_pixel(*x, *y).0.iter()).any(|(p, q)| p.abs_diff(*q) > 24))
        .count();
    println!("ghost ×100 vs ×1 at t = 2 s: {changed} pixels of the drawing differ by more than 24 levels");
    assert!(changed > 1000, "the magnified ghost hardly moved: {changed} px");
    assert_refused(&[
        ("hand_two_finger_lift.toml", ("[output]", "[output]\nghost_gain = 10.0"), "output.ghost_gain"),
        ("rr_press_wall.toml", ("[output]", "[output]\nteach = 0.2"), "output.teach"),
        ("rr_computed_torque.toml", ("ghost_gain = 100.0", "ghost_gain = 0.5"), "output.ghost_gain"),
    ]);
}

/// Each catalog `file` with its first `edit.0` replaced by `edit.1` is
/// refused at load, the error naming `field`.
fn assert_refused(cases: &[(&str, (&str, &str), &str)]) {
    let dir = tempfile::tempdir().unwrap();
    for (file, edit, field) in cases {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/catalog").join(file);
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.contains(edit.0), "{file}");
        let copy = dir.path().join(file);
        std::fs::write(&copy, text.replacen(edit.0, edit.1, 1)).unwrap();
        let Err(e) = scenes::catalog::AnyScene::load(&copy) else { panic!("{file}: {} accepted", edit.1) };
        assert!(e.to_string().contains(field), "{file}: {e}");
    }
}

/// Issue 16: `[output] error_inset = 50` adds a bottom-right inset, a third
/// of the frame's width, framed, that shows the hand end of the last link 50
/// times larger with the model at its true place: the link's edge (orange
/// body, white background) runs through it, the rest of the frame is the
/// frame without the inset pixel for pixel, and the key is refused where no
/// model ghost is drawn and outside [2, 1000].
#[test]
fn error_inset_magnifies_the_hand_in_a_corner() {
    let shorter = |t: String| t.replace("duration = 4.0", "duration = 1.0").replace("frame_rate = 15.0", "frame_rate = 2.0");
    let with = catalog_frames("rr_computed_torque", shorter);
    let without = catalog_frames("rr_computed_torque", |t| shorter(t).replace("error_inset = 50.0", ""));
    assert_eq!(with.len(), without.len());
    let (w, h) = with[0].dimensions();
    // The inset: 640 px wide (a third of 1920), 360 px high (16:9), inside the corner.
    let border = renders::image::Rgba([90, 90, 96, 255]);
    let inset = scenes::draw::error_inset(50.0, 0.0, scenes::draw::TextSizes::for_height(h));
    let (x0, y0, iw, ih) = inset.rect(w, h, w, h);
    assert_eq!((iw, ih), (640, 360));
    let (x1, y1) = (x0 + iw, y0 + ih);
    for (k, (a, b)) in with.iter().zip(&without).enumerate() {
        assert_eq!(*a.get_pixel(x0 - 1, y0 + 180), border, "frame {k}: left border");
        assert_eq!(*a.get_pixel(x0 + 320, y1), border, "frame {k}: bottom border");
        let border_px = inset.border_px();
        let outside = a.enumerate_pixels().filter(|(x, y, _)| *x + border_px < x0 || *y + border_px < y0).filter(|(x, y, p)| *p != b.get_pixel(*x, *y)).count();
        assert_eq!(outside, 0, "frame {k}: {outside} px outside the inset changed");
        // The link's edge crosses the inset: orange body and white background both fill a good part.
        let (mut orange, mut white) = (0, 0);
        for y in y0 + 60..y1 {
            for x in x0..x1 {
                let [r, g, bl, _] = a.get_pixel(x, y).0.map(i32::from);
                orange += (r - bl > 50 && r > g) as usize;
                white += (r > 245 && g > 245 && bl > 245) as usize;
            }
        }
        let area = (640 * 300) as f64;
        println!("frame {k}: inset {:.0} % link, {:.0} % background", 100.0 * orange as f64 / area, 100.0 * white as f64 / area);
        assert!(orange as f64 > 0.15 * area && white as f64 > 0.15 * area, "frame {k}: the link's edge is not in the inset ({orange} orange, {white} white px)");
    }
    assert_refused(&[
        ("rr_press_wall.toml", ("[output]", "[output]\nerror_inset = 20.0"), "output.error_inset"),
        ("parallel_3rrr_circle.toml", ("[output]", "[output]\nerror_inset = 20.0"), "output.error_inset"),
        ("rr_computed_torque.toml", ("error_inset = 50.0", "error_inset = 1.0"), "output.error_inset"),
    ]);
}
