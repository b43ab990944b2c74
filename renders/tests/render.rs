//! End-to-end tests: they need a wgpu adapter (a CPU one is fine) and FAIL
//! (never skip) when none is found. Run with `WGPU_BACKEND=gl` and
//! `WGPU_BACKEND=vulkan` to cover both backends.

use renders::*;

fn renderer(width: u32, height: u32) -> Renderer {
    match Renderer::new(RendererOptions::with_size(width, height)) {
        Ok(r) => {
            eprintln!("adapter: {}", r.adapter_summary());
            r
        }
        Err(e) => panic!("Renderer::new failed (tests need an adapter): {e}"),
    }
}

fn is_background(p: &image::Rgba<u8>) -> bool {
    p.0[0] == 255 && p.0[1] == 255 && p.0[2] == 255
}

fn dist(a: &image::Rgba<u8>, b: &image::Rgba<u8>) -> f64 {
    (0..3).map(|i| (a.0[i] as f64 - b.0[i] as f64).powi(2)).sum::<f64>().sqrt()
}

#[test]
fn capsule_frame_has_expected_area_and_colour() {
    let (w, h) = (320, 240);
    let mut r = renderer(w, h);
    let half_height = 1.0;
    let cam = Camera::planar_xy(Point3::origin(), half_height);
    let (len, rad) = (1.0, 0.1);
    let color = Color::rgb(0.2, 0.4, 0.8);
    let mut list = DrawList::new();
    list.capsule(Point3::new(-len / 2.0, 0.0, 0.0), Point3::new(len / 2.0, 0.0, 0.0), rad, Material::solid(color));
    let img = r.render(&list, &cam).unwrap();
    assert_eq!(img.dimensions(), (w, h));
    assert!(r.last_triangle_count() > 100);

    let ppm = h as f64 / (2.0 * half_height); // pixels per metre
    let area = (2.0 * rad * len + std::f64::consts::PI * rad * rad) * ppm * ppm;
    let perimeter = (2.0 * len + 2.0 * std::f64::consts::PI * rad) * ppm;
    let non_white = img.pixels().filter(|p| !is_background(p)).count() as f64;
    let half_covered = img.pixels().filter(|p| p.0[0] < 128).count() as f64;
    eprintln!("area {area:.0} px, non-white {non_white}, half-covered {half_covered}, perimeter {perimeter:.0} px");
    assert!(non_white >= 0.97 * area && non_white <= area + perimeter + 20.0, "non-white {non_white} vs area {area}");
    assert!((half_covered - area).abs() < 0.03 * area + 0.5 * perimeter * 0.2, "half-covered {half_covered} vs {area}");

    let c = img.get_pixel(w / 2, h / 2);
    let want = color.to_rgba8();
    eprintln!("centre pixel {:?}, colour {:?}", c.0, want);
    for i in 0..3 {
        assert!((c.0[i] as i32 - want[i] as i32).abs() <= 30, "centre {:?} vs {:?}", c.0, want);
    }
    assert_eq!(c.0[3], 255);
    // Outside the capsule: background.
    assert!(is_background(img.get_pixel(2, 2)));
}

/// Centroid (x, y) of pixels darker than mid grey in channel 0, in pixel coordinates (centres at +0.5).
fn dark_centroid(img: &image::RgbaImage) -> (f64, f64, usize) {
    let (mut sx, mut sy, mut n) = (0.0, 0.0, 0usize);
    for (x, y, p) in img.enumerate_pixels() {
        if p.0[0] < 128 {
            sx += x as f64 + 0.5;
            sy += y as f64 + 0.5;
            n += 1;
        }
    }
    (sx / n as f64, sy / n as f64, n)
}

#[test]
fn project_matches_rendered_sphere_centroid() {
    let (w, h) = (320, 200);
    let mut r = renderer(w, h);
    let cams = [
        ("ortho", Camera::planar_xy(Point3::new(0.1, -0.05, 0.0), 0.8)),
        (
            "ortho oblique",
            Camera {
                eye: Point3::new(3.0, 2.0, 2.5),
                target: Point3::new(0.0, 0.0, 0.2),
                up: Vector3::z(),
                projection: Projection::Orthographic { half_height: 1.0 },
            },
        ),
        ("perspective", Camera::perspective_z_up(Point3::new(2.0, -3.0, 1.5), Point3::new(0.0, 0.0, 0.3), 0.8)),
    ];
    let points = [Point3::new(0.0, 0.0, 0.0), Point3::new(0.45, 0.3, 0.0), Point3::new(-0.6, -0.25, 0.3), Point3::new(0.2, -0.4, -0.2)];
    for (name, cam) in &cams {
        for p in &points {
            let mut list = DrawList::new();
            list.sphere(*p, 0.04, Material::solid(Color::BLACK));
            let img = r.render(&list, cam).unwrap();
            let (cx, cy, n) = dark_centroid(&img);
            let (px, py) = cam.project(p, w, h);
            eprintln!("{name} {p:?}: centroid ({cx:.2}, {cy:.2}) from {n} px, project ({px:.2}, {py:.2})");
            assert!(n > 10, "{name}: sphere not visible");
            assert!((cx - px).abs() < 1.0 && (cy - py).abs() < 1.0, "{name} {p:?}: centroid ({cx}, {cy}) vs project ({px}, {py})");
        }
    }
}

#[test]
fn ghost_is_translucent_over_solid() {
    let (w, h) = (320, 240);
    let mut r = renderer(w, h);
    let cams = [
        Camera::planar_xy(Point3::origin(), 1.0),
        Camera::perspective_z_up(Point3::new(1.5, -2.0, 1.2), Point3::origin(), 0.9),
    ];
    let solid = Material::solid(Color::rgb(0.85, 0.2, 0.1));
    let ghost = Material::ghost(Color::rgb(0.1, 0.3, 0.9));
    let shapes = [
        Shape::Capsule { a: Point3::new(-0.5, 0.0, 0.0), b: Point3::new(0.5, 0.2, 0.0), radius: 0.1 },
        Shape::Cylinder { a: Point3::new(0.0, 0.0, -0.05), b: Point3::new(0.0, 0.0, 0.05), radius: 0.3 },
        Shape::Cuboid { pose: Isometry3::translation(0.0, -0.5, 0.0), half_extents: Vector3::new(0.4, 0.1, 0.2) },
    ];
    for cam in &cams {
        for shape in &shapes {
            let mut s = DrawList::new();
            s.push(shape.clone(), solid);
            let mut g = DrawList::new();
            g.push(shape.clone(), ghost);
            let mut both = s.clone();
            both.push(shape.clone(), ghost);
            let (si, gi, bi) = (r.render(&s, cam).unwrap(), r.render(&g, cam).unwrap(), r.render(&both, cam).unwrap());
            let mut covered = 0;
            let mut closer = 0.0;
            for ((sp, gp), bp) in si.pixels().zip(gi.pixels()).zip(bi.pixels()) {
                if is_background(sp) {
                    continue;
                }
                covered += 1;
                assert!(!is_background(bp), "solid pixel lost under the ghost");
                // Only judge pixels the solid clearly covers (not the faint anti-aliased fringe).
                if dist(sp, &image::Rgba([255, 255, 255, 255])) > 60.0 {
                    let (db, dg) = (dist(bp, sp), dist(gp, sp));
                    assert!(db + 5.0 < dg, "pixel s={:?} g={:?} both={:?}: not closer to the solid", sp.0, gp.0, bp.0);
                    closer += dg - db;
                }
            }
            assert!(covered > 100);
            eprintln!("{shape:?}: {covered} px, mean margin {:.1}", closer / covered as f64);
            // The ghost alone is translucent: its pixels are lighter than an opaque body would be and not background.
            let centre = cam.project(&Point3::from(shape.bounding_sphere().0.coords), w, h);
            let gp = gi.get_pixel(centre.0 as u32, centre.1 as u32);
            assert!(!is_background(gp) && gp.0[0] > 60, "ghost centre {:?} should be tinted but see-through", gp.0);
        }
    }
}

#[test]
fn oversized_image_is_rejected() {
    match Renderer::new(RendererOptions::with_size(100_000, 64)) {
        Err(e @ RenderError::SizeTooLarge { .. }) => {
            let msg = e.to_string();
            eprintln!("{msg}");
            assert!(msg.contains("100000x64") && msg.contains("max_texture_dimension_2d"), "{msg}");
        }
        Err(e) => panic!("expected SizeTooLarge, got {e}"),
        Ok(_) => panic!("expected SizeTooLarge, got a renderer"),
    }
    assert!(matches!(Renderer::new(RendererOptions::with_size(0, 64)), Err(RenderError::InvalidOptions(_))));
    let bad_msaa = RendererOptions { msaa: 3, ..RendererOptions::with_size(64, 64) };
    assert!(matches!(Renderer::new(bad_msaa), Err(RenderError::InvalidOptions(_))));
}

#[test]
fn reuse_grow_transparent_background_and_png() {
    let (w, h) = (200, 150);
    let mut r = Renderer::new(RendererOptions { background: Color::TRANSPARENT, msaa: 1, ..RendererOptions::with_size(w, h) })
        .expect("adapter");
    let cam = Camera::planar_xy(Point3::origin(), 1.0);
    let empty = r.render(&DrawList::new(), &cam).unwrap();
    assert!(empty.pixels().all(|p| p.0[3] == 0));
    // Growing geometry across frames, then shrinking again.
    for n in [1usize, 50, 400, 3] {
        let mut list = DrawList::new();
        for i in 0..n {
            let t = i as f64 / n as f64 * std::f64::consts::TAU;
            list.sphere(Point3::new(0.8 * t.cos(), 0.8 * t.sin(), 0.0), 0.05, Material::solid(Color::ORANGE));
        }
        list.cuboid(Isometry3::identity(), Vector3::new(0.1, 0.1, 0.1), Material::solid(Color::GREY));
        let img = r.render(&list, &cam).unwrap();
        assert_eq!(img.get_pixel(w / 2, h / 2).0[3], 255);
        assert_eq!(img.get_pixel(0, 0).0[3], 0);
    }
    let dir = std::env::temp_dir().join(format!("renders-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("frame.png");
    let img = r.render(&DrawList::new(), &cam).unwrap();
    save_png_atomic(&img, &path).unwrap();
    let back = image::open(&path).unwrap().to_rgba8();
    assert_eq!(back, img);
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1, "temporary file left behind");
    assert!(matches!(save_png_atomic(&img, &dir.join("missing/x.png")), Err(RenderError::Io { .. })));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn backend_follows_wgpu_backend_env_and_renderer_is_send() {
    fn assert_send<T: Send>() {}
    assert_send::<Renderer>();
    let r = renderer(16, 16);
    let summary = r.adapter_summary();
    match std::env::var("WGPU_BACKEND").map(|s| s.to_ascii_lowercase()) {
        Ok(b) if b == "gl" => assert!(summary.contains("(Gl,"), "{summary}"),
        Ok(b) if b == "vulkan" => assert!(summary.contains("(Vulkan,"), "{summary}"),
        _ => {}
    }
}

#[test]
fn arrows_and_triads_render() {
    let (w, h) = (240, 240);
    let mut r = renderer(w, h);
    let cam = Camera::perspective_z_up(Point3::new(2.0, 1.5, 1.2), Point3::origin(), 0.7);
    let mut list = DrawList::new();
    list.triad(&Isometry3::identity(), 0.5, 0.015, Style::Solid);
    list.arrow(Point3::origin(), Point3::origin(), 0.01, Material::solid(Color::BLACK)); // zero length: nothing
    assert_eq!(list.len(), 6);
    let img = r.render(&list, &cam).unwrap();
    // Each axis tip is coloured by its axis colour.
    for (tip, ch) in [(Vector3::x(), 0usize), (Vector3::y(), 1), (Vector3::z(), 2)] {
        let (px, py) = cam.project(&Point3::from(tip * 0.47), w, h);
        let p = img.get_pixel(px as u32, py as u32);
        let others: Vec<u8> = (0..3).filter(|&i| i != ch).map(|i| p.0[i]).collect();
        assert!(others.iter().all(|&o| p.0[ch] > o), "axis {ch} tip pixel {:?}", p.0);
    }
}

/// One device shared by renderers on two threads (as `--jobs 2` runs
/// scenes): every frame reads back, none fails with "buffer map did not
/// complete" (another thread's poll may run this thread's map callback), and
/// each thread's frames equal the same frames rendered alone.
#[test]
fn renderers_on_two_threads_share_one_device_and_every_readback_completes() {
    let gpu = Gpu::new().unwrap_or_else(|e| panic!("tests need an adapter: {e}"));
    let frame = |k: usize| {
        let mut list = DrawList::new();
        let x = -0.5 + 0.01 * k as f64;
        list.capsule(Point3::new(x, -0.2, 0.0), Point3::new(x + 0.6, 0.3, 0.0), 0.08, Material::solid(Color::rgb(0.2, 0.4, 0.8)));
        list
    };
    let cam = Camera::planar_xy(Point3::origin(), 1.0);
    let alone: Vec<image::RgbaImage> = {
        let mut r = Renderer::with_gpu(&gpu, RendererOptions::with_size(96, 64)).unwrap();
        (0..200).map(|k| r.render(&frame(k), &cam).unwrap()).collect()
    };
    std::thread::scope(|s| {
        let runs: Vec<_> = (0..2)
            .map(|_| {
                s.spawn(|| {
                    let mut r = Renderer::with_gpu(&gpu, RendererOptions::with_size(96, 64)).unwrap();
                    (0..200).map(|k| r.render(&frame(k), &cam).map_err(|e| format!("frame {k}: {e}"))).collect::<Result<Vec<_>, _>>()
                })
            })
            .collect();
        for run in runs {
            let images = run.join().unwrap().unwrap();
            assert!(images == alone, "a thread's frames differ from the same frames rendered alone");
        }
    });
}

/// `work_stats` counts what this process rendered, encoded and plotted, with
/// the time of each (other tests may run beside this one: lower bounds).
#[test]
fn work_stats_count_frames_pngs_and_plots() {
    let before = work_stats();
    let mut r = renderer(160, 90);
    let mut list = DrawList::new();
    list.sphere(Point3::origin(), 0.3, Material::solid(Color::BLUE));
    let img = r.render(&list, &Camera::planar_xy(Point3::origin(), 1.0)).unwrap();
    let dir = std::env::temp_dir().join(format!("renders-work-stats-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    save_png_atomic(&img, &dir.join("a.png")).unwrap();
    let plot = plot::LinePlot::new("t".to_string(), ("x", "m"), ("y", "m")).size(200, 150).series(plot::Series::new("s", vec![0.0, 1.0], vec![0.0, 1.0]));
    plot.save(&dir.join("p.png")).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    let d = work_stats().since(&before);
    assert!(d.frames >= 1 && d.render_s > 0.0, "{d:?}");
    assert!(d.pngs >= 1 && d.png_s > 0.0, "{d:?}");
    assert!(d.plots >= 1 && d.plot_s > 0.0, "{d:?}");
}

/// Only the screen rectangle around the geometry is rendered (the rest is
/// filled with the background on the CPU): a small off-centre sphere renders
/// the same as when two specks in opposite corners force the whole frame,
/// the background bytes included, with MSAA and without.
#[test]
fn partial_frame_renders_as_the_full_frame() {
    let (w, h) = (200, 150);
    let gpu = Gpu::new().expect("adapter");
    let cam = Camera::planar_xy(Point3::origin(), 1.0);
    let mut small = DrawList::new();
    small.sphere(Point3::new(0.35, 0.2, 0.0), 0.12, Material::solid(Color::BLUE));
    let mut full = small.clone();
    // Specks just inside the top-left and bottom-right corners.
    let (hw, hh) = (w as f64 / h as f64, 1.0);
    full.sphere(Point3::new(-0.99 * hw, 0.99 * hh, 0.0), 0.002, Material::solid(Color::BLACK));
    full.sphere(Point3::new(0.99 * hw, -0.99 * hh, 0.0), 0.002, Material::solid(Color::BLACK));
    for aa in [Antialias::Msaa4, Antialias::None] {
        let opts = RendererOptions { background: Color::rgba(0.3, 0.6, 0.9, 0.5), ..RendererOptions::with_size(w, h) };
        let mut r = Renderer::with_antialias(&gpu, opts, aa).unwrap();
        let (a, b) = (r.render(&small, &cam).unwrap(), r.render(&full, &cam).unwrap());
        let mut worst = 0u8;
        for (x, y, pa) in a.enumerate_pixels() {
            let corner = (x < 8 && y < 8) || (x + 8 >= w && y + 8 >= h);
            if !corner {
                let pb = b.get_pixel(x, y);
                worst = worst.max((0..4).map(|c| pa.0[c].abs_diff(pb.0[c])).max().unwrap());
            }
        }
        assert!(worst <= 1, "{aa:?}: partial and full frames differ by {worst} levels");
        assert_eq!(a.get_pixel(w / 2, 2).0, b.get_pixel(w / 2, 2).0, "{aa:?}: background bytes");
        assert_ne!(a.get_pixel(w / 2, 2).0, a.get_pixel((w as f64 * (0.5 + 0.35 / (2.0 * hw))) as u32, (h as f64 * (0.5 - 0.2 / 2.0)) as u32).0, "{aa:?}: sphere drawn");
    }
}
