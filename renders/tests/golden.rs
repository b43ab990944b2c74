//! Golden images: canonical scenes rendered and compared with the committed
//! references in `tests/golden/` with a perceptual tolerance (per-pixel
//! colour distance threshold + a maximum fraction of differing pixels), on
//! whichever backend runs (`WGPU_BACKEND=gl|vulkan`). A failing comparison
//! writes `<name>.actual.png` and `<name>.diff.png` under
//! `$CARGO_TARGET_TMPDIR/golden/` (or `$TMPDIR`) for review.
//! `MECHLAB_BLESS=1` rewrites the references instead.

use renders::*;
use std::path::PathBuf;

/// A pixel "differs" when its sRGB distance (Euclidean over R, G, B in
/// 0..=255) exceeds this (≈ a just-visible ΔE on mid tones).
const PIXEL_THRESHOLD: f64 = 24.0;
/// At most this fraction of pixels may differ.
const MAX_DIFF_FRACTION: f64 = 0.004;

fn golden_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden")
}

fn review_dir() -> PathBuf {
    let base = option_env!("CARGO_TARGET_TMPDIR").map(PathBuf::from).unwrap_or_else(std::env::temp_dir);
    let d = base.join("golden");
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn check(name: &str, img: &image::RgbaImage) {
    let path = golden_dir().join(format!("{name}.png"));
    if std::env::var("MECHLAB_BLESS").is_ok_and(|v| v == "1") {
        std::fs::create_dir_all(golden_dir()).unwrap();
        save_png_atomic(img, &path).unwrap();
        eprintln!("blessed {}", path.display());
        return;
    }
    let want = image::open(&path)
        .unwrap_or_else(|e| panic!("reference {} missing ({e}); run with MECHLAB_BLESS=1 to create it", path.display()))
        .to_rgba8();
    assert_eq!(want.dimensions(), img.dimensions(), "{name}: size changed");
    let mut diff = image::RgbaImage::new(img.width(), img.height());
    let mut n = 0usize;
    let mut worst = 0.0f64;
    for ((a, b), d) in img.pixels().zip(want.pixels()).zip(diff.pixels_mut()) {
        let dist = (0..3).map(|i| (a.0[i] as f64 - b.0[i] as f64).powi(2)).sum::<f64>().sqrt();
        worst = worst.max(dist);
        if dist > PIXEL_THRESHOLD {
            n += 1;
            *d = image::Rgba([255, 0, 0, 255]);
        } else {
            let g = 255 - ((255 - a.0[0].min(a.0[1]).min(a.0[2])) / 4);
            *d = image::Rgba([g, g, g, 255]);
        }
    }
    let frac = n as f64 / (img.width() * img.height()) as f64;
    eprintln!("{name}: {n} px differ ({:.3} %), worst distance {worst:.0}", frac * 100.0);
    if frac > MAX_DIFF_FRACTION {
        let d = review_dir();
        save_png_atomic(img, &d.join(format!("{name}.actual.png"))).unwrap();
        save_png_atomic(&diff, &d.join(format!("{name}.diff.png"))).unwrap();
        panic!(
            "{name}: {:.3} % of pixels differ from {} (limit {:.3} %); actual and diff images in {}",
            frac * 100.0,
            path.display(),
            MAX_DIFF_FRACTION * 100.0,
            d.display()
        );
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
    let n = ia
        .pixels()
        .zip(ib.pixels())
        .filter(|(p, q)| (0..3).map(|i| (p.0[i] as f64 - q.0[i] as f64).powi(2)).sum::<f64>().sqrt() > PIXEL_THRESHOLD)
        .count();
    assert!(n as f64 / (w * h) as f64 > MAX_DIFF_FRACTION);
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
