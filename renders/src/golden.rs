//! Golden-image comparison: one law for every golden test of the workspace
//! (the renderer's canonical scenes in `renders/tests/golden.rs`, the figure
//! book's figures in `tests/figures.rs`), on whichever backend runs.
//!
//! A pixel *differs* when its sRGB distance (Euclidean over R, G, B in
//! 0..=255) exceeds [`PIXEL_THRESHOLD`]; an image matches its reference
//! when at most [`MAX_DIFF_FRACTION`] of its pixels differ. The tolerance
//! absorbs the rasterisers' sub-pixel differences (llvmpipe over GL vs
//! lavapipe over Vulkan) and nothing a reader would see.

use std::path::Path;

use image::{Rgba, RgbaImage};

use crate::png::save_png_atomic;

/// A pixel differs when its sRGB distance exceeds this (≈ a just-visible
/// colour difference on mid tones).
pub const PIXEL_THRESHOLD: f64 = 24.0;
/// An image matches when at most this fraction of its pixels differ.
pub const MAX_DIFF_FRACTION: f64 = 0.004;

/// The difference of two images of one size.
#[derive(Debug, Clone)]
pub struct ImageDiff {
    /// Pixels whose distance exceeds [`PIXEL_THRESHOLD`].
    pub differing: usize,
    /// `differing` over the pixel count.
    pub fraction: f64,
    /// Largest sRGB distance of any pixel (0..=441).
    pub worst: f64,
    /// Review image: differing pixels red, the rest a faded copy of `actual`.
    pub image: RgbaImage,
}

impl ImageDiff {
    /// True when the images match within [`MAX_DIFF_FRACTION`].
    pub fn matches(&self) -> bool {
        self.fraction <= MAX_DIFF_FRACTION
    }
}

/// Compares `actual` with `reference` pixel by pixel (`None` when their
/// sizes differ).
pub fn diff_images(actual: &RgbaImage, reference: &RgbaImage) -> Option<ImageDiff> {
    if actual.dimensions() != reference.dimensions() {
        return None;
    }
    let mut image = RgbaImage::new(actual.width(), actual.height());
    let (mut differing, mut worst) = (0usize, 0.0f64);
    for ((a, b), d) in actual.pixels().zip(reference.pixels()).zip(image.pixels_mut()) {
        let dist = (0..3).map(|i| (a.0[i] as f64 - b.0[i] as f64).powi(2)).sum::<f64>().sqrt();
        worst = worst.max(dist);
        *d = if dist > PIXEL_THRESHOLD {
            differing += 1;
            Rgba([255, 0, 0, 255])
        } else {
            let g = 255 - ((255 - a.0[0].min(a.0[1]).min(a.0[2])) / 4);
            Rgba([g, g, g, 255])
        };
    }
    let fraction = differing as f64 / (actual.width() as f64 * actual.height() as f64);
    Some(ImageDiff { differing, fraction, worst, image })
}

/// Checks `actual` against the reference PNG `reference`. With
/// `MECHLAB_BLESS=1` in the environment it (re)writes the reference instead.
/// On a mismatch it writes `<name>.actual.png` and `<name>.diff.png` into
/// `review_dir` (`name` = the reference's file stem) and returns a message
/// that names both; a missing reference or a size change is an error too.
pub fn check_golden(actual: &RgbaImage, reference: &Path, review_dir: &Path) -> Result<ImageDiff, String> {
    let name = reference.file_stem().and_then(|s| s.to_str()).unwrap_or("image").to_string();
    if std::env::var("MECHLAB_BLESS").is_ok_and(|v| v == "1") {
        if let Some(dir) = reference.parent() {
            std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        }
        save_png_atomic(actual, reference).map_err(|e| e.to_string())?;
        eprintln!("blessed {}", reference.display());
        // Nothing to compare against: the new reference matches itself.
        return Ok(ImageDiff { differing: 0, fraction: 0.0, worst: 0.0, image: RgbaImage::new(0, 0) });
    }
    let want = image::open(reference)
        .map_err(|e| format!("reference {} missing or unreadable ({e}); run with MECHLAB_BLESS=1 to create it", reference.display()))?
        .to_rgba8();
    let Some(diff) = diff_images(actual, &want) else {
        return Err(format!("{name}: size {:?} differs from the reference's {:?} ({})", actual.dimensions(), want.dimensions(), reference.display()));
    };
    eprintln!("{name}: {} px differ ({:.3} %), worst distance {:.0}", diff.differing, diff.fraction * 100.0, diff.worst);
    if !diff.matches() {
        let _ = std::fs::create_dir_all(review_dir);
        let (a, d) = (review_dir.join(format!("{name}.actual.png")), review_dir.join(format!("{name}.diff.png")));
        save_png_atomic(actual, &a).map_err(|e| e.to_string())?;
        save_png_atomic(&diff.image, &d).map_err(|e| e.to_string())?;
        return Err(format!(
            "{name}: {:.3} % of pixels differ from {} (limit {:.3} %); actual and diff images: {}, {}",
            diff.fraction * 100.0,
            reference.display(),
            MAX_DIFF_FRACTION * 100.0,
            a.display(),
            d.display()
        ));
    }
    Ok(diff)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_change_beyond_the_tolerance_is_caught_and_one_below_is_not() {
        let a = RgbaImage::from_pixel(100, 100, Rgba([200, 200, 200, 255]));
        let mut b = a.clone();
        // 40 px (0.4 %) off by a distance of 30: at the limit, matches.
        for x in 0..40 {
            b.put_pixel(x, 0, Rgba([230, 200, 200, 255]));
        }
        let d = diff_images(&b, &a).unwrap();
        assert_eq!(d.differing, 40);
        assert!((d.worst - 30.0).abs() < 1e-12);
        assert!(d.matches());
        // One more pixel tips it over.
        b.put_pixel(0, 1, Rgba([230, 200, 200, 255]));
        assert!(!diff_images(&b, &a).unwrap().matches());
        // A distance under the threshold never counts.
        let c = RgbaImage::from_pixel(100, 100, Rgba([220, 210, 200, 255]));
        assert_eq!(diff_images(&c, &a).unwrap().differing, 0);
        assert!(diff_images(&RgbaImage::new(10, 10), &a).is_none());
    }
}
