//! Golden-image comparison: one law for every golden test of the workspace
//! (the renderer's canonical scenes in `renders/tests/golden.rs`, the figure
//! book's figures in `tests/figures.rs`), on whichever backend runs.
//!
//! A pixel *differs* when its sRGB distance (Euclidean over R, G, B in
//! 0..=255) exceeds [`PIXEL_THRESHOLD`]; an image matches its reference
//! when at most [`MAX_DIFF_FRACTION`] of its pixels differ. The tolerance
//! absorbs the rasterisers' sub-pixel differences (llvmpipe over GL vs
//! lavapipe over Vulkan) and nothing a reader would see.
//!
//! [`similarity`] grades an image against a reference beyond match /
//! mismatch: whole-image SSIM ([`ssim_map`]) and the SSIM and mean absolute
//! error over the pixels near the reference's edges ([`edge_mask`]), where
//! anti-aliasing methods differ.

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

/// Luma (Rec. 601 weights over the sRGB-encoded R, G, B; 0..=255) of every
/// pixel, row-major.
fn luma(img: &RgbaImage) -> Vec<f32> {
    img.pixels().map(|p| 0.299 * p.0[0] as f32 + 0.587 * p.0[1] as f32 + 0.114 * p.0[2] as f32).collect()
}

/// Blurs a row-major `w`×`h` plane with the separable 11-tap Gaussian
/// (σ = 1.5 px) of the SSIM paper, edges clamped.
fn gauss(src: &[f32], w: usize, h: usize) -> Vec<f32> {
    let k: Vec<f32> = {
        let raw: Vec<f32> = (-5i32..=5).map(|i| (-(i * i) as f32 / (2.0 * 1.5 * 1.5)).exp()).collect();
        let sum: f32 = raw.iter().sum();
        raw.iter().map(|v| v / sum).collect()
    };
    let clamp = |i: isize, n: usize| i.clamp(0, n as isize - 1) as usize;
    let mut tmp = vec![0f32; w * h];
    for y in 0..h {
        for x in 0..w {
            tmp[y * w + x] = (0..11).map(|j| k[j] * src[y * w + clamp(x as isize + j as isize - 5, w)]).sum();
        }
    }
    let mut out = vec![0f32; w * h];
    for y in 0..h {
        for x in 0..w {
            out[y * w + x] = (0..11).map(|j| k[j] * tmp[clamp(y as isize + j as isize - 5, h) * w + x]).sum();
        }
    }
    out
}

/// The SSIM map of two images of one size (`None` when sizes differ): the
/// structural similarity (Wang et al. 2004: luma, 11-tap Gaussian window of
/// σ = 1.5 px, K₁ = 0.01, K₂ = 0.03, L = 255) at every pixel, row-major,
/// 1 where the images agree.
pub fn ssim_map(actual: &RgbaImage, reference: &RgbaImage) -> Option<Vec<f32>> {
    if actual.dimensions() != reference.dimensions() {
        return None;
    }
    let (w, h) = (actual.width() as usize, actual.height() as usize);
    let (a, b) = (luma(actual), luma(reference));
    let prod = |p: &[f32], q: &[f32]| p.iter().zip(q).map(|(x, y)| x * y).collect::<Vec<f32>>();
    let (ma, mb) = (gauss(&a, w, h), gauss(&b, w, h));
    let (saa, sbb, sab) = (gauss(&prod(&a, &a), w, h), gauss(&prod(&b, &b), w, h), gauss(&prod(&a, &b), w, h));
    let (c1, c2) = ((0.01f32 * 255.0).powi(2), (0.03f32 * 255.0).powi(2));
    Some(
        (0..w * h)
            .map(|i| {
                let (mx, my) = (ma[i], mb[i]);
                let (vx, vy, cxy) = (saa[i] - mx * mx, sbb[i] - my * my, sab[i] - mx * my);
                ((2.0 * mx * my + c1) * (2.0 * cxy + c2)) / ((mx * mx + my * my + c1) * (vx + vy + c2))
            })
            .collect(),
    )
}

/// The pixels within [`EDGE_RADIUS`] px (8-connected, i.e. a square) of an
/// edge of `reference`: of a pixel whose luma differs from one of its
/// 8 neighbours' by more than [`EDGE_CONTRAST`]. Row-major, `true` = near an
/// edge. This is where anti-aliasing methods differ; the flat rest of a
/// frame (background, floor) agrees whatever the method.
pub fn edge_mask(reference: &RgbaImage) -> Vec<bool> {
    let (w, h) = (reference.width() as usize, reference.height() as usize);
    let l = luma(reference);
    let mut edge = vec![false; w * h];
    for y in 0..h {
        for x in 0..w {
            let c = l[y * w + x];
            'n: for dy in -1isize..=1 {
                for dx in -1isize..=1 {
                    let (nx, ny) = (x as isize + dx, y as isize + dy);
                    if nx >= 0 && ny >= 0 && (nx as usize) < w && (ny as usize) < h && (l[ny as usize * w + nx as usize] - c).abs() > EDGE_CONTRAST {
                        edge[y * w + x] = true;
                        break 'n;
                    }
                }
            }
        }
    }
    // Dilate by EDGE_RADIUS (separably: rows, then columns).
    let r = EDGE_RADIUS as isize;
    let dilate = |src: &[bool], horizontal: bool| -> Vec<bool> {
        (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as isize, (i / w) as isize);
                (-r..=r).any(|d| {
                    let (nx, ny) = if horizontal { (x + d, y) } else { (x, y + d) };
                    nx >= 0 && ny >= 0 && (nx as usize) < w && (ny as usize) < h && src[ny as usize * w + nx as usize]
                })
            })
            .collect()
    };
    dilate(&dilate(&edge, true), false)
}

/// Luma step (0..=255) between 8-neighbours that makes an edge in [`edge_mask`].
pub const EDGE_CONTRAST: f32 = 8.0;
/// Distance (px) from an edge within which [`edge_mask`] counts a pixel.
pub const EDGE_RADIUS: usize = 2;

/// How close an image is to a reference: over the whole image and over the
/// reference's edges only ([`edge_mask`]), where anti-aliasing shows.
#[derive(Debug, Clone, Copy)]
pub struct Similarity {
    /// Mean SSIM over the whole image ([`ssim_map`]; 1 = identical).
    pub ssim: f64,
    /// Mean SSIM over the edge pixels.
    pub edge_ssim: f64,
    /// Mean absolute error over the edge pixels, sRGB levels (0..=255, the
    /// mean over R, G, B).
    pub edge_mae: f64,
    /// Number of edge pixels.
    pub edge_pixels: usize,
}

/// [`Similarity`] of `actual` to `reference` (`None` when their sizes differ).
pub fn similarity(actual: &RgbaImage, reference: &RgbaImage) -> Option<Similarity> {
    let map = ssim_map(actual, reference)?;
    let mask = edge_mask(reference);
    let n = mask.iter().filter(|&&m| m).count();
    let (mut es, mut ee) = (0f64, 0f64);
    for (i, (a, b)) in actual.pixels().zip(reference.pixels()).enumerate() {
        if mask[i] {
            es += map[i] as f64;
            ee += (0..3).map(|c| (a.0[c] as f64 - b.0[c] as f64).abs()).sum::<f64>() / 3.0;
        }
    }
    let d = n.max(1) as f64;
    Some(Similarity {
        ssim: map.iter().map(|&v| v as f64).sum::<f64>() / map.len() as f64,
        edge_ssim: es / d,
        edge_mae: ee / d,
        edge_pixels: n,
    })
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

    #[test]
    fn similarity_is_one_for_equal_images_and_sees_a_blurred_edge() {
        let mut a = RgbaImage::from_pixel(64, 48, Rgba([255, 255, 255, 255]));
        for y in 0..48 {
            for x in 20..40 {
                a.put_pixel(x, y, Rgba([40, 80, 160, 255]));
            }
        }
        let s = similarity(&a, &a).unwrap();
        assert!((s.ssim - 1.0).abs() < 1e-6 && (s.edge_ssim - 1.0).abs() < 1e-6 && s.edge_mae == 0.0);
        // Two vertical edges, each 2 + 2·EDGE_RADIUS px wide, 48 rows.
        assert_eq!(s.edge_pixels, 2 * (2 + 2 * EDGE_RADIUS) * 48);
        let mut b = a.clone();
        for y in 0..48 {
            b.put_pixel(20, y, Rgba([147, 167, 207, 255]));
        }
        let t = similarity(&b, &a).unwrap();
        assert!(t.edge_ssim < t.ssim && t.ssim < 1.0, "{t:?}");
        assert!((t.edge_mae - (107.0 + 87.0 + 47.0) / 3.0 * 48.0 / s.edge_pixels as f64).abs() < 1e-9, "{t:?}");
    }
}
