//! Golden images: canonical scenes rendered and compared with the committed
//! references in `tests/golden/` with the tolerance of `renders::golden`
//! (per-pixel colour distance threshold + a maximum fraction of differing pixels), on
//! whichever backend runs (`WGPU_BACKEND=gl|vulkan`). A failing comparison
//! writes `<name>.actual.png` and `<name>.diff.png` under
//! `$CARGO_TARGET_TMPDIR/golden/` (or `$TMPDIR`) for review.
//! `MECHLAB_BLESS=1` rewrites the references instead.

use renders::*;
use std::path::PathBuf;

use renders::golden::{check_golden, MAX_DIFF_FRACTION, PIXEL_THRESHOLD};

fn golden_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden")
}

fn review_dir() -> PathBuf {
    let base = option_env!("CARGO_TARGET_TMPDIR").map(PathBuf::from).unwrap_or_else(std::env::temp_dir);
    base.join("golden")
}

fn check(name: &str, img: &image::RgbaImage) {
    if let Err(e) = check_golden(img, &golden_dir().join(format!("{name}.png")), &review_dir()) {
        panic!("{e}");
    }
}

#[test]
fn golden_scenes() {
    let (w, h) = (480, 270);
    let mut r = Renderer::new(RendererOptions::with_size(w, h)).expect("adapter (tests need one)");
    eprintln!("adapter: {}", r.adapter_summary());
    let (list, cam) = demo::rr_arm(w, h);
    check("rr_arm", &r.render(&list, &cam).unwrap());
    let (list, cam) = demo::puma560(1.0, w, h);
    check("puma560", &r.render(&list, &cam).unwrap());
    let (list, cam) = demo::puma560_with_shadow(1.0, w, h);
    check("puma560_shadow", &r.render(&list, &cam).unwrap());
}

#[test]
fn diff_detects_a_change() {
    // The comparison itself: a moved sphere exceeds the tolerance.
    let (w, h) = (120, 90);
    let mut r = Renderer::new(RendererOptions::with_size(w, h)).expect("adapter");
    let cam = Camera::planar_xy(Point3::origin(), 1.0);
    let mut a = DrawList::new();
    a.sphere(Point3::new(0.0, 0.0, 0.0), 0.3, Material::solid(Color::BLUE));
    let mut b = DrawList::new();
    b.sphere(Point3::new(0.1, 0.0, 0.0), 0.3, Material::solid(Color::BLUE));
    let (ia, ib) = (r.render(&a, &cam).unwrap(), r.render(&b, &cam).unwrap());
    let d = renders::golden::diff_images(&ia, &ib).unwrap();
    assert!(d.differing > 0 && d.fraction > MAX_DIFF_FRACTION && !d.matches(), "{} px, {}", d.differing, d.fraction);
    assert!(d.worst > PIXEL_THRESHOLD);
}

/// The anti-aliasing in use (4× MSAA, or the CPU edge pass with
/// `MECHLAB_AA=post`) really smooths edges: the frame is closer to a
/// true 4× MSAA reference (`rr_arm_msaa4.png`, rendered with 4× MSAA on
/// lavapipe) than a 1× frame is (mean colour error over the image).
#[test]
fn default_aa_close_to_msaa_reference() {
    let (w, h) = (480, 270);
    let (list, cam) = demo::rr_arm(w, h);
    let want = image::open(golden_dir().join("rr_arm_msaa4.png")).unwrap().to_rgba8();
    let err = |msaa: u32| {
        let mut r = Renderer::new(RendererOptions { msaa, ..RendererOptions::with_size(w, h) }).expect("adapter");
        let img = r.render(&list, &cam).unwrap();
        let s: f64 = img.pixels().zip(want.pixels()).map(|(a, b)| (0..3).map(|i| (a.0[i] as f64 - b.0[i] as f64).abs()).sum::<f64>()).sum();
        s / (w * h) as f64
    };
    let (aa, plain) = (err(4), err(1));
    eprintln!("mean error vs 4x MSAA reference: {aa:.3} anti-aliased, {plain:.3} at 1x");
    assert!(plain > 0.3, "scene has edges");
    assert!(aa < 0.9 * plain, "anti-aliasing error {aa:.3} not well below 1x error {plain:.3}");
}

/// The default anti-aliasing meets the quality bar against the 4× MSAA
/// goldens on every golden scene (issue 19 item 5): whole-image SSIM ≥ 0.98
/// and, over the pixels within 2 px of an edge of the reference
/// ([`renders::golden::similarity`]), a mean absolute error under 1 sRGB level
/// and under half of a 1× frame's (which is 2.9–4.2 levels on these scenes).
#[test]
fn default_aa_meets_the_quality_bar_on_every_golden() {
    let (w, h) = (480, 270);
    let gpu = Gpu::new().expect("adapter");
    let mut aa = Renderer::with_antialias(&gpu, RendererOptions::with_size(w, h), Antialias::DEFAULT).unwrap();
    let mut plain = Renderer::with_antialias(&gpu, RendererOptions::with_size(w, h), Antialias::None).unwrap();
    for (name, (list, cam)) in [("rr_arm", demo::rr_arm(w, h)), ("puma560", demo::puma560(1.0, w, h)), ("puma560_shadow", demo::puma560_with_shadow(1.0, w, h))] {
        let want = image::open(golden_dir().join(format!("{name}.png"))).unwrap().to_rgba8();
        let s = renders::golden::similarity(&aa.render(&list, &cam).unwrap(), &want).unwrap();
        let p = renders::golden::similarity(&plain.render(&list, &cam).unwrap(), &want).unwrap();
        eprintln!(
            "{name}: {:?} ssim {:.4}, edge ssim {:.4}, edge mae {:.2}; 1x: ssim {:.4}, edge ssim {:.4}, edge mae {:.2} ({} edge px)",
            Antialias::DEFAULT,
            s.ssim,
            s.edge_ssim,
            s.edge_mae,
            p.ssim,
            p.edge_ssim,
            p.edge_mae,
            s.edge_pixels
        );
        assert!(p.edge_mae > 2.0, "{name}: the scene has aliased edges at 1x");
        assert!(s.ssim >= 0.98, "{name}: whole-image SSIM {:.4} < 0.98", s.ssim);
        assert!(s.edge_mae < 1.0 && s.edge_mae < 0.5 * p.edge_mae, "{name}: edge error {:.2} (1x: {:.2})", s.edge_mae, p.edge_mae);
        assert!(s.edge_ssim > p.edge_ssim, "{name}: edge SSIM {:.4} not above 1x's {:.4}", s.edge_ssim, p.edge_ssim);
    }
}
