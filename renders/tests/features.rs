//! Text, plots, GIFs, views/framing, polylines, meshes and the pipelined
//! sink. GPU tests need an adapter (a CPU one is fine) and FAIL when none.

use renders::plot::{BarChart, LinePlot, PlotError, Series};
use renders::*;
use std::path::PathBuf;

fn renderer(width: u32, height: u32) -> Renderer {
    Renderer::new(RendererOptions::with_size(width, height)).unwrap_or_else(|e| panic!("Renderer::new failed: {e}"))
}

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("renders-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn non_white_in(img: &image::RgbaImage, b: &TextBox) -> usize {
    let mut n = 0;
    for y in b.y0.max(0.0) as u32..(b.y1.ceil() as u32).min(img.height()) {
        for x in b.x0.max(0.0) as u32..(b.x1.ceil() as u32).min(img.width()) {
            let p = img.get_pixel(x, y).0;
            if p[0] < 200 || p[1] < 200 || p[2] < 200 {
                n += 1;
            }
        }
    }
    n
}

#[test]
fn text_draws_inside_its_box_only() {
    let mut img = image::RgbaImage::from_pixel(200, 80, image::Rgba([255, 255, 255, 255]));
    let b = draw_text(&mut img, "Σe t=1.0 s", 100.0, 40.0, Anchor::Center, 20.0, Color::BLACK, None);
    let (w, h) = text_size("Σe t=1.0 s", 20.0);
    assert!((b.width() - w).abs() < 1e-9 && (b.height() - h).abs() < 1e-9);
    assert!(w > 60.0 && w < 160.0 && h > 15.0 && h < 30.0, "{w}x{h}");
    assert!((b.x0 + b.x1) / 2.0 - 100.0 < 1.0 && (b.y0 + b.y1) / 2.0 - 40.0 < 1.0);
    let inside = non_white_in(&img, &b);
    let total = img.pixels().filter(|p| p.0[0] < 200).count();
    assert!(inside > 60, "only {inside} dark pixels in the label box");
    assert_eq!(inside, total, "text drawn outside its box");
    // Clipping at the border does not panic.
    draw_text(&mut img, "edge", -10.0, -5.0, Anchor::TopLeft, 30.0, Color::RED, Some(Color::WHITE));
}

#[test]
fn labels_render_in_screen_and_world_space() {
    let (w, h) = (320, 200);
    let mut r = renderer(w, h);
    let cam = Camera::planar_xy(Point3::origin(), 1.0);
    let mut list = DrawList::new();
    list.sphere(Point3::new(0.5, 0.0, 0.0), 0.03, Material::solid(Color::BLUE));
    list.label_at(Point3::new(0.5, 0.0, 0.0), "Σ1", 18.0);
    list.title("Title", 20.0);
    list.time_stamp(0.5, 14.0);
    list.label(Label::new("screen", LabelPos::Screen { x: 5.0, y: 180.0 }, 14.0).anchored(Anchor::BottomLeft));
    let img = r.render(&list, &cam).unwrap();
    let plain = { let mut l = list.clone(); l.labels.clear(); r.render(&l, &cam).unwrap() };
    // Each label's box has dark pixels that the label-free render lacks.
    for l in &list.labels {
        let mut probe = image::RgbaImage::from_pixel(w, h, image::Rgba([255, 255, 255, 255]));
        let b = draw_label(&mut probe, l, &cam).expect("label in front of camera");
        let with = non_white_in(&img, &b);
        let without = non_white_in(&plain, &b);
        assert!(with > without + 10, "label {:?}: {with} vs {without} dark px in {b:?}", l.text);
    }
    // The world label sits up-right of the projected anchor.
    let (px, py) = cam.project(&Point3::new(0.5, 0.0, 0.0), w, h);
    let mut probe = image::RgbaImage::from_pixel(w, h, image::Rgba([255, 255, 255, 255]));
    let b = draw_label(&mut probe, &list.labels[0], &cam).unwrap();
    assert!(b.x0 > px && b.y1 < py, "{b:?} vs ({px}, {py})");
    // Title centred at the top, time stamp at the right.
    let t = draw_label(&mut probe, &list.labels[1], &cam).unwrap();
    assert!(((t.x0 + t.x1) / 2.0 - w as f64 / 2.0).abs() <= 1.0 && t.y0 < 20.0);
    let s = draw_label(&mut probe, &list.labels[2], &cam).unwrap();
    assert!(s.x1 <= w as f64 && s.x1 > w as f64 - 20.0);
    // Behind a perspective camera: not drawn.
    let pc = Camera::perspective_z_up(Point3::new(0.0, -2.0, 0.0), Point3::origin(), 0.8);
    let behind = Label::new("x", LabelPos::World { point: Point3::new(0.0, -5.0, 0.0), offset_px: (0.0, 0.0) }, 12.0);
    assert!(draw_label(&mut probe, &behind, &pc).is_none());
}

fn xml_well_formed(s: &str) -> bool {
    // Tiny checker: tags balance, ignoring <?...?>, <!...> and self-closing tags.
    let mut stack: Vec<String> = Vec::new();
    let mut rest = s;
    while let Some(i) = rest.find('<') {
        rest = &rest[i + 1..];
        let Some(j) = rest.find('>') else { return false };
        let tag = &rest[..j];
        rest = &rest[j + 1..];
        if tag.starts_with('?') || tag.starts_with('!') || tag.ends_with('/') {
            continue;
        }
        let name: String = tag.trim_start_matches('/').chars().take_while(|c| !c.is_whitespace()).collect();
        if tag.starts_with('/') {
            if stack.pop().as_deref() != Some(name.as_str()) {
                return false;
            }
        } else {
            stack.push(name);
        }
    }
    stack.is_empty()
}

fn demo_series() -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let t: Vec<f64> = (0..200).map(|i| i as f64 * 0.01).collect();
    let phys: Vec<f64> = t.iter().map(|t| (2.0 * t).sin()).collect();
    let model: Vec<f64> = t.iter().map(|t| (2.0 * t).sin() * 0.97 + 0.01).collect();
    (t, phys, model)
}

#[test]
fn plots_png_and_svg() {
    let dir = tmpdir("plots");
    let (t, phys, model) = demo_series();
    let err: Vec<f64> = phys.iter().zip(&model).map(|(a, b)| a - b).collect();
    let overlay = LinePlot::new("Joint 1: model vs physics", ("time", "s"), ("q1", "rad")).overlay("q1", &t, &phys, &model, 0);
    let errp = LinePlot::new("Tracking error", ("time", "s"), ("|e|", "rad")).error("e1", &t, &err, true);
    let bars = BarChart::new("RMS error by controller", ("RMS error", "mrad"), &["joint 1", "joint 2"])
        .group("PD", vec![12.0, 8.0])
        .group("computed torque", vec![1.5, 0.9]);
    for (name, svg, legend) in [
        ("overlay", overlay.to_svg().unwrap(), vec!["q1 physics", "q1 model", "time [s]", "q1 [rad]"]),
        ("error", errp.to_svg().unwrap(), vec!["e1"]),
        ("bars", bars.to_svg().unwrap(), vec!["PD", "computed torque", "joint 2"]),
    ] {
        assert!(svg.contains("<svg"), "{name}");
        assert!(svg.contains("DejaVu Sans"), "{name}: font family missing");
        for l in legend {
            assert!(svg.contains(l), "{name}: {l:?} missing from SVG");
        }
        assert!(xml_well_formed(&svg), "{name}: SVG not well-formed");
    }
    for (name, res) in [
        ("overlay", overlay.save(&dir.join("overlay.png"))),
        ("overlay", overlay.save(&dir.join("overlay.svg"))),
        ("error", errp.save(&dir.join("error.png"))),
        ("bars", bars.save(&dir.join("bars.png"))),
        ("bars", bars.log_y(true).save(&dir.join("bars_log.png"))),
    ] {
        res.unwrap_or_else(|e| panic!("{name}: {e}"));
    }
    for f in ["overlay.png", "error.png", "bars.png", "bars_log.png"] {
        let img = image::open(dir.join(f)).unwrap().to_rgb8();
        let dark = img.pixels().filter(|p| p.0.iter().any(|&c| c < 128)).count();
        let coloured = img.pixels().filter(|p| p.0.iter().max().unwrap() - p.0.iter().min().unwrap() > 80).count();
        assert!(dark > 2000 && coloured > 500, "{f}: looks blank (dark {dark}, coloured {coloured})");
    }
    if let Ok(d) = std::env::var("RENDERS_KEEP") {
        for f in std::fs::read_dir(&dir).unwrap() {
            let f = f.unwrap().path();
            std::fs::copy(&f, PathBuf::from(&d).join(f.file_name().unwrap())).unwrap();
        }
    }
    let n = std::fs::read_dir(&dir).unwrap().count();
    assert_eq!(n, 5, "temporary files left behind");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_plot_data_is_a_typed_error_and_writes_nothing() {
    let dir = tmpdir("badplots");
    let (t, phys, _) = demo_series();
    let mut nan = phys.clone();
    nan[17] = f64::NAN;
    type Case = (LinePlot, fn(&PlotError) -> bool);
    let cases: Vec<Case> = vec![
        (LinePlot::new("empty", ("t", "s"), ("y", "")), |e| matches!(e, PlotError::NoData { .. })),
        (LinePlot::new("e", ("t", "s"), ("y", "")).series(Series::new("s", vec![], vec![])), |e| {
            matches!(e, PlotError::EmptySeries { .. })
        }),
        (LinePlot::new("n", ("t", "s"), ("y", "")).series(Series::new("s", t.clone(), nan)), |e| {
            matches!(e, PlotError::NonFinite { index: 17, .. })
        }),
        (LinePlot::new("l", ("t", "s"), ("y", "")).series(Series::new("s", t.clone(), vec![1.0])), |e| {
            matches!(e, PlotError::LengthMismatch { .. })
        }),
        (LinePlot::new("z", ("t", "s"), ("y", "")).log_y(true).series(Series::new("s", t.clone(), vec![0.0; 200])), |e| {
            matches!(e, PlotError::NoPositiveValues { .. })
        }),
    ];
    for (p, want) in cases {
        for ext in ["png", "svg"] {
            let path = dir.join(format!("x.{ext}"));
            let e = p.save(&path).expect_err("bad data must fail");
            assert!(want(&e), "{}: unexpected {e}", p.title);
            assert!(e.to_string().contains(&p.title), "{e}");
        }
    }
    let b = BarChart::new("b", ("y", ""), &["a"]).group("g", vec![f64::INFINITY]);
    assert!(matches!(b.save(&dir.join("b.png")), Err(PlotError::NonFinite { .. })));
    let ok = LinePlot::new("ok", ("t", "s"), ("y", "")).series(Series::new("s", t, phys));
    assert!(matches!(ok.save(&dir.join("x.pdf")), Err(PlotError::UnsupportedFormat(_))));
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0, "a file was written");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn gif_round_trip() {
    use image::AnimationDecoder;
    let dir = tmpdir("gif");
    let frames: Vec<image::RgbaImage> = (0..9)
        .map(|i| image::RgbaImage::from_fn(40, 30, |x, _| if x as usize / 4 == i { image::Rgba([200, 30, 30, 255]) } else { image::Rgba([255, 255, 255, 255]) }))
        .collect();
    let path = dir.join("a.gif");
    let opts = GifOptions { fps: 20.0, frame_step: 2, ..Default::default() };
    assert_eq!(save_gif_atomic(&frames, &path, &opts).unwrap(), 5);
    let dec = image::codecs::gif::GifDecoder::new(std::io::BufReader::new(std::fs::File::open(&path).unwrap())).unwrap();
    let back = dec.into_frames().collect_frames().unwrap();
    assert_eq!(back.len(), 5);
    for f in &back {
        let (n, d) = f.delay().numer_denom_ms();
        assert_eq!(n as f64 / d as f64, 50.0, "delay");
        assert_eq!(f.buffer().dimensions(), (40, 30));
    }
    // Frame 2 of the GIF is input frame 4: red stripe at x = 16..20.
    let p = back[2].buffer().get_pixel(17, 10).0;
    assert!(p[0] > 150 && p[1] < 90, "{p:?}");
    assert!(matches!(save_gif_atomic(&[], &dir.join("b.gif"), &opts), Err(RenderError::Animation(_))));
    let odd = [frames[0].clone(), image::RgbaImage::new(10, 10)];
    assert!(matches!(save_gif_atomic(&odd, &dir.join("c.gif"), &GifOptions::default()), Err(RenderError::Animation(_))));
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn named_views_and_auto_framing() {
    let (w, h) = (320, 200);
    let b = Bounds::new(Point3::new(-0.2, 0.1, 0.0), Point3::new(0.8, 0.5, 1.2));
    for view in [View::Front, View::Top, View::Side, View::Iso] {
        for cam in [Camera::ortho_view(view, &b, w, h), Camera::perspective_view(view, &b, w, h, 0.7)] {
            let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
            for c in b.corners() {
                let (x, y) = cam.project(&c, w, h);
                x0 = x0.min(x);
                x1 = x1.max(x);
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
            assert!(x0 >= 0.0 && y0 >= 0.0 && x1 <= w as f64 && y1 <= h as f64, "{view:?} {cam:?}: ({x0},{y0})-({x1},{y1})");
            if matches!(cam.projection, Projection::Orthographic { .. }) {
                // Tight in one dimension (10 % margin), centred in both.
                let fill = ((x1 - x0) / w as f64).max((y1 - y0) / h as f64);
                assert!((fill - 1.0 / 1.1).abs() < 1e-6, "{view:?}: fill {fill}");
                assert!(((x0 + x1) / 2.0 - w as f64 / 2.0).abs() < 1e-6 && ((y0 + y1) / 2.0 - h as f64 / 2.0).abs() < 1e-6);
            }
        }
    }
    // Directions: front shows +x right and +z up; top shows +y up; side shows +y right.
    let c = Point3::origin();
    let front = Camera::ortho_view(View::Front, &b, w, h);
    let (ox, oy) = front.project(&c, w, h);
    let (xx, _) = front.project(&Point3::new(1.0, 0.0, 0.0), w, h);
    let (_, zy) = front.project(&Point3::new(0.0, 0.0, 1.0), w, h);
    assert!(xx > ox && zy < oy);
    let top = Camera::ortho_view(View::Top, &b, w, h);
    assert!(top.project(&Point3::new(0.0, 1.0, 0.0), w, h).1 < top.project(&c, w, h).1);
    let side = Camera::ortho_view(View::Side, &b, w, h);
    assert!(side.project(&Point3::new(0.0, 1.0, 0.0), w, h).0 > side.project(&c, w, h).0);
}

#[test]
fn polyline_trimesh_and_floor_render() {
    let (w, h) = (240, 240);
    let mut r = renderer(w, h);
    let cam = Camera::planar_xy(Point3::origin(), 1.0);
    let pts: Vec<Point3<f64>> = (0..50).map(|i| { let a = i as f64 / 49.0 * 3.0; Point3::new(0.7 * a.cos(), 0.7 * a.sin(), 0.0) }).collect();
    let mut list = DrawList::new();
    list.polyline(pts.clone(), 0.03, Material::solid(Color::BLACK));
    // A zig-zag with sharp corners, and a triangle mesh (both windings visible).
    list.polyline(vec![Point3::new(-0.8, -0.8, 0.0), Point3::new(-0.5, -0.3, 0.0), Point3::new(-0.2, -0.8, 0.0)], 0.02, Material::solid(Color::BLACK));
    list.trimesh(vec![Point3::new(0.2, -0.9, 0.0), Point3::new(0.8, -0.9, 0.0), Point3::new(0.5, -0.4, 0.0)], vec![[0, 2, 1]], Material::solid(Color::BLACK));
    let img = r.render(&list, &cam).unwrap();
    for p in pts.iter().step_by(7).chain([Point3::new(-0.5, -0.3, 0.0), Point3::new(0.5, -0.7, 0.0)].iter()) {
        let (x, y) = cam.project(p, w, h);
        assert!(img.get_pixel(x as u32, y as u32).0[0] < 100, "no ink at {p:?}");
    }
    // The tube is about 2 * radius wide: count dark pixels across it where it runs horizontally, at (0, 0.7).
    let (x, y) = cam.project(&Point3::new(0.0, 0.7, 0.0), w, h);
    let dark = (0..h).filter(|&yy| (yy as f64 - y).abs() < 15.0 && img.get_pixel(x as u32, yy).0[0] < 128).count();
    let want = 0.06 * h as f64 / 2.0;
    assert!((dark as f64 - want).abs() <= 2.0, "tube width {dark} px vs {want}");
    // Floor grid seen from above: lines darker than the slab.
    let mut floor = DrawList::new();
    floor.floor_grid(&Isometry3::identity(), 1.0, 0.5, Color::rgb(0.9, 0.9, 0.9), Color::rgb(0.3, 0.3, 0.3));
    let img = r.render(&floor, &Camera::planar_xy(Point3::origin(), 1.2)).unwrap();
    let line = img.get_pixel(w / 2, w / 2 + 17).0; // on the x = 0 line
    let slab = img.get_pixel(w / 2 + 25, w / 2 + 17).0;
    assert!(line[0] + 40 < slab[0], "line {line:?} vs slab {slab:?}");
}

#[test]
fn frame_sink_writes_all_frames_in_order() {
    let (w, h) = (160, 120);
    let dir = tmpdir("sink");
    let mut sink = FrameSink::new(renderer(w, h));
    let cam = Camera::planar_xy(Point3::origin(), 1.0);
    let n = 7;
    let mut expect = Vec::new();
    for i in 0..n {
        let mut list = DrawList::new();
        let x = -0.8 + 0.25 * i as f64;
        list.sphere(Point3::new(x, 0.0, 0.0), 0.1, Material::solid(Color::BLACK));
        list.time_stamp(i as f64, 12.0);
        expect.push(cam.project(&Point3::new(x, 0.0, 0.0), w, h));
        sink.render_to_file(&list, &cam, dir.join(format!("{i:06}.png"))).unwrap();
        if i == 3 {
            // A synchronous render in between does not disturb the pipeline.
            let img = sink.renderer().render(&DrawList::new(), &cam).unwrap();
            assert!(img.pixels().all(|p| p.0[0] == 255));
        }
    }
    let (mut r, written) = sink.finish().unwrap();
    assert_eq!(written, n);
    for (i, (x, y)) in expect.iter().enumerate() {
        let img = image::open(dir.join(format!("{i:06}.png"))).unwrap().to_rgba8();
        assert!(img.get_pixel(*x as u32, *y as u32).0[0] < 80, "frame {i}: sphere not at its place");
        assert!(img.get_pixel(w - 10, 6).0[0] < 250 || img.get_pixel(w - 20, 8).0[0] < 250 || (0..40).any(|x| (0..20).any(|y| img.get_pixel(w - 1 - x, y).0[0] < 128)), "frame {i}: no time stamp");
    }
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), n);
    // The renderer is usable after the sink.
    assert!(r.render(&DrawList::new(), &cam).is_ok());
    // Errors surface: a missing directory.
    let mut sink = FrameSink::new(r);
    sink.render_to_file(&DrawList::new(), &cam, dir.join("missing/a.png")).unwrap();
    assert!(matches!(sink.finish(), Err(RenderError::Io { .. })));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Top view of a sphere (r = 0.1 m) at `height` over a light floor, with or
/// without the soft ground shadow (opacity 0.5).
fn sphere_over_floor(r: &mut Renderer, height: f64, shadow: bool) -> image::RgbaImage {
    let floor = Color::rgb(0.9, 0.9, 0.9);
    let mut list = DrawList::new();
    list.floor_grid(&Isometry3::identity(), 1.0, 0.0, floor, floor);
    list.sphere(Point3::new(0.0, 0.0, height), 0.1, Material::solid(Color::palette(0)));
    if shadow {
        list.ground_shadow(&Isometry3::identity(), 0.5, 1e-3);
    }
    r.render(&list, &Camera::planar_xy(Point3::origin(), 1.0)).unwrap()
}

#[test]
fn ground_shadow_darkens_the_floor_around_a_caster_softly_and_fades_with_height() {
    let (w, h) = (240, 240);
    let mut r = renderer(w, h);
    let cam = Camera::planar_xy(Point3::origin(), 1.0);
    let at = |img: &image::RgbaImage, d: f64| {
        let (x, y) = cam.project(&Point3::new(d, 0.0, 0.0), w, h);
        img.get_pixel(x.round() as u32, y.round() as u32).0[0] as i32
    };
    let plain = sphere_over_floor(&mut r, 0.3, false);
    let low = sphere_over_floor(&mut r, 0.3, true);
    let high = sphere_over_floor(&mut r, 0.6, true);
    let floor = at(&plain, 0.8);
    // Without a shadow the floor next to the sphere is plain floor.
    assert!((at(&plain, 0.13) - floor).abs() <= 1, "{} vs {floor}", at(&plain, 0.13));
    // With it: dark near the caster, lighter further out, none beyond the
    // penumbra (half-width 1.5 r + h/2 = 0.3 m at h = 0.3 m).
    let (near, mid, out) = (at(&low, 0.13), at(&low, 0.25), at(&low, 0.4));
    eprintln!("floor {floor}, shadow at 0.13 / 0.25 / 0.4 m: {near} / {mid} / {out}; caster at 0.6 m: {}", at(&high, 0.13));
    assert!(near + 30 < floor && near < mid && mid + 3 <= floor, "profile {near} {mid} vs {floor}");
    assert!((out - floor).abs() <= 1, "shadow beyond its penumbra: {out} vs {floor}");
    // A higher caster throws a fainter shadow.
    assert!(at(&high, 0.13) > near + 5, "high {} vs low {near}", at(&high, 0.13));
    // The caster itself is never darkened.
    let (cx, cy) = cam.project(&Point3::new(0.0, 0.0, 0.3), w, h);
    assert_eq!(plain.get_pixel(cx as u32, cy as u32), low.get_pixel(cx as u32, cy as u32));
}

/// A time stamp over a dark drawing that fills the frame's corner (a wall
/// box in a contact scene) sits on a light box, so it stays readable: the
/// pixels around its glyphs are light, and the glyphs are dark.
#[test]
fn a_time_stamp_over_a_drawing_keeps_a_light_box() {
    let (w, h) = (320, 200);
    let mut r = renderer(w, h);
    let cam = Camera::planar_xy(Point3::origin(), 1.0);
    let mut list = DrawList::new();
    list.cuboid(Isometry3::translation(0.0, 0.0, 0.0), Vector3::new(5.0, 5.0, 0.1), Material::solid(Color::rgb(0.2, 0.2, 0.6)));
    list.time_stamp_every(1.0, 0.1, 14.0);
    let img = r.render(&list, &cam).unwrap();
    // The stamp's box: the top-right corner, about 14 px tall and 80 px wide.
    let (mut light, mut dark, mut n) = (0, 0, 0);
    for y in 6..22 {
        for x in w - 70..w - 12 {
            let p = img.get_pixel(x, y).0;
            let lum = (p[0] as u32 + p[1] as u32 + p[2] as u32) / 3;
            n += 1;
            light += usize::from(lum > 200);
            dark += usize::from(lum < 110);
        }
    }
    assert!(light > n / 2, "the stamp's box is not light: {light} of {n} pixels");
    assert!(dark > 20, "no dark glyphs in the stamp: {dark} of {n} pixels");
    // Outside the box the drawing is untouched (dark blue).
    let p = img.get_pixel(w / 2, h / 2).0;
    assert!(p[2] > p[0] + 40, "the drawing under the frame centre is {p:?}");
}

/// The GIF's one palette (learnt from frames spread over the run, mapped by
/// a 64³ table) keeps rendered colours: shaded capsules, a purple arrow that
/// appears only in the later frames, text. Every frame uses the global
/// palette (no per-frame palette to flicker); the mean error is under 2
/// levels per channel and 99 % of pixels are within 16.
#[test]
fn gif_frames_share_one_palette_and_keep_rendered_colours() {
    let dir = tmpdir("gif_colours");
    let mut r = renderer(320, 240);
    let cam = Camera::planar_xy(Point3::origin(), 1.0);
    let frames: Vec<image::RgbaImage> = (0..24)
        .map(|k| {
            let mut list = DrawList::new();
            let a = 0.1 * k as f64;
            list.capsule(Point3::new(-0.6, -0.3, 0.0), Point3::new(0.6 * a.cos(), 0.6 * a.sin(), 0.0), 0.08, Material::solid(Color::rgb(0.16, 0.40, 0.72)));
            list.capsule(Point3::new(0.0, -0.6, 0.0), Point3::new(0.5, -0.2, 0.0), 0.06, Material::solid(Color::rgb(0.90, 0.50, 0.12)));
            if k > 16 {
                list.capsule(Point3::new(-0.8, 0.6, 0.0), Point3::new(-0.2, 0.6, 0.0), 0.03, Material::solid(Color::rgb(0.58, 0.20, 0.75)));
            }
            list.label(Label::new(format!("t = {k}"), LabelPos::Screen { x: 10.0, y: 10.0 }, 16.0));
            r.render(&list, &cam).unwrap()
        })
        .collect();
    let path = dir.join("a.gif");
    assert_eq!(save_gif_atomic(&frames, &path, &GifOptions::default()).unwrap(), 24);
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::RGBA);
    let mut dec = opts.read_info(std::fs::File::open(&path).unwrap()).unwrap();
    assert!(dec.global_palette().is_some_and(|p| p.len() == 256 * 3), "one global palette of 256 colours");
    let (mut k, mut sum, mut n, mut far) = (0usize, 0u64, 0u64, 0u64);
    while let Some(f) = dec.read_next_frame().unwrap() {
        assert!(f.palette.is_none(), "frame {k} carries its own palette");
        for (a, b) in f.buffer.chunks_exact(4).zip(frames[k].as_raw().chunks_exact(4)) {
            let e = (0..3).map(|c| (a[c] as i32 - b[c] as i32).unsigned_abs()).max().unwrap();
            sum += e as u64;
            n += 1;
            far += u64::from(e > 16);
        }
        k += 1;
    }
    assert_eq!(k, 24);
    let mean = sum as f64 / n as f64;
    println!("GIF colour error: mean {mean:.2} levels, {:.3} % of pixels over 16", 100.0 * far as f64 / n as f64);
    assert!(mean < 2.0 && (far as f64) < 0.01 * n as f64, "mean {mean}, far {far} of {n}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `Style::Overlay`: an arrow behind a solid sphere is hidden as a solid
/// and shows in full as an overlay (drawn last, no depth test), in its own
/// colour over the sphere's.
#[test]
fn overlay_items_show_through_solids() {
    let (w, h) = (160, 120);
    let mut r = renderer(w, h);
    let cam = Camera::planar_xy(Point3::origin(), 1.0); // looks down -z
    let purple = Color::rgb(0.58, 0.2, 0.74);
    let draw = |style: Style| {
        let mut list = DrawList::new();
        list.sphere(Point3::new(0.0, 0.0, 0.5), 0.6, Material::solid(Color::rgb(0.5, 0.5, 0.5)));
        // The arrow lies below the sphere (z = -0.2), across the middle.
        list.arrow(Point3::new(-0.4, 0.0, -0.2), Point3::new(0.4, 0.0, -0.2), 0.06, Material { color: purple, style });
        list
    };
    let is_purple = |p: &image::Rgba<u8>| p.0[2] as i32 - p.0[1] as i32 > 60 && p.0[0] as i32 - p.0[1] as i32 > 30;
    let count = |img: &image::RgbaImage| img.pixels().filter(|p| is_purple(p)).count();
    let (hidden, shown) = (count(&r.render(&draw(Style::Solid), &cam).unwrap()), count(&r.render(&draw(Style::Overlay), &cam).unwrap()));
    println!("purple arrow pixels: {hidden} as a solid behind the sphere, {shown} as an overlay");
    assert_eq!(hidden, 0);
    assert!(shown > 300, "{shown}");
}

/// `FieldMap`: a field on a grid saves as PNG and SVG; negative cells take
/// the "negative" colour, the largest value the top of the scale (red end);
/// a value count that does not match the grid is an error naming the plot.
#[test]
fn field_map_colours_cells_and_checks_its_grid() {
    let d = tmpdir("fieldmap");
    let xs = vec![0.0, 1.0, 2.0];
    let ys = vec![0.0, 1.0];
    let map = plot::FieldMap {
        title: "field".into(),
        x_label: ("x".into(), "m".into()),
        y_label: ("y".into(), "m".into()),
        xs: xs.clone(),
        ys: ys.clone(),
        values: vec![-1.0, 0.5, 1.0, 0.0, 0.25, f64::NAN],
        value_label: ("margin".into(), "N".into()),
        negative: "below zero".into(),
        curves: vec![("path".into(), vec![0.0, 2.0], vec![0.0, 1.0])],
        width: 640,
        height: 360,
    };
    map.save(&d.join("f.png")).unwrap();
    map.save(&d.join("f.svg")).unwrap();
    let img = image::open(d.join("f.png")).unwrap().to_rgba8();
    assert_eq!(img.dimensions(), (640, 360));
    let pink = img.pixels().filter(|p| p.0 == [245, 190, 190, 255]).count();
    let top = sequential_color(1.0);
    let red = img.pixels().filter(|p| (p.0[0] as f32 - 255.0 * top.r).abs() < 8.0 && (p.0[1] as f32 - 255.0 * top.g).abs() < 8.0 && (p.0[2] as f32 - 255.0 * top.b).abs() < 8.0).count();
    assert!(pink > 500 && red > 500, "negative cell {pink} px, top-of-scale {red} px");
    let bad = plot::FieldMap { values: vec![1.0; 5], ..map };
    let e = bad.save(&d.join("bad.png")).unwrap_err().to_string();
    assert!(e.contains("field") && !d.join("bad.png").exists(), "{e}");
}

/// A translucent ghost 4 mm over a solid, 3 m from a perspective eye, with a
/// floor whose bounding sphere holds the eye: the ghost tints every pixel of
/// the solid's middle (the near plane sits at the nearest vertex, not at
/// far · 1e-5, so the 32-bit depth buffer resolves the 4 mm; before, the
/// ghost vanished in patches: least tint 0).
#[test]
fn a_ghost_millimetres_over_its_solid_tints_it_evenly_in_perspective() {
    let (w, h) = (320, 240);
    let mut r = renderer(w, h);
    let centre = Point3::new(0.0, 0.0, 0.3);
    let cam = Camera::perspective_z_up(Point3::new(3.0, 0.0, 1.0), centre, 40f64.to_radians());
    let mut draw = |ghost: bool| {
        let mut list = DrawList::new();
        let floor = Color::rgb(0.9, 0.9, 0.9);
        list.floor_grid(&Isometry3::identity(), 3.0, 0.0, floor, floor);
        list.sphere(centre, 0.3, Material::solid(Color::rgb(0.3, 0.3, 0.32)));
        if ghost {
            list.sphere(centre, 0.304, Material { color: Color::rgba(0.62, 0.66, 0.72, 0.28), style: Style::Ghost });
        }
        r.render(&list, &cam).unwrap()
    };
    let (plain, tinted) = (draw(false), draw(true));
    let mut least = i32::MAX;
    for y in h / 2 - 12..h / 2 + 12 {
        for x in w / 2 - 12..w / 2 + 12 {
            let (a, b) = (plain.get_pixel(x, y).0, tinted.get_pixel(x, y).0);
            least = least.min((0..3).map(|k| (b[k] as i32 - a[k] as i32).abs()).max().unwrap());
        }
    }
    println!("least ghost tint over the sphere's middle: {least} levels");
    assert!(least >= 10, "the ghost vanishes in places (depth fighting): least tint {least}");
}
