//! CPU post-process anti-aliasing (FXAA 3.11 "quality"-style edge search with
//! sub-pixel blending, blended in linear light), an opt-in replacement of 4×
//! MSAA (`MECHLAB_AA=post`) for software rasterisers (llvmpipe / lavapipe),
//! where a 1280×720 4× MSAA frame of the demo Puma 560 costs about twice a
//! 1× one (8.1–8.6 vs 3.7–4.5 ms since frames render only their geometry's
//! screen rectangle; `examples/aa_compare.rs`; since the polyline
//! decimation and the `pow`-free shader, CPU time per frame 4× vs 1× 18.7 vs
//! 6.9 ms on GL, 19.4 vs 7.5 ms on Vulkan, one loaded-machine run), while
//! this pass costs about 3–6 ms on the CPU (and runs on the encoding thread with
//! [`FrameSink`](crate::FrameSink)). It stays opt-in: against the 4× goldens
//! it does not reach SSIM 0.98 on the Puma frames (0.966), whose sub-pixel
//! grid lines a 1× render cannot rebuild.

use image::RgbaImage;
use std::sync::OnceLock;

/// Minimum local contrast (luma, 0..1) to treat a pixel as an edge.
const EDGE_MIN: f32 = 1.0 / 24.0;
/// Relative local contrast to treat a pixel as an edge.
const EDGE_REL: f32 = 1.0 / 8.0;
/// Sub-pixel blending strength (FXAA's `fxaaQualitySubpix`).
const SUBPIX: f32 = 0.75;
/// Edge-search step sizes (px).
const STEPS: [usize; 10] = [1, 1, 1, 1, 2, 2, 2, 2, 4, 8];

struct Luts {
    to_lin: [f32; 256],
    to_srgb: Vec<u8>, // 4096 entries over linear 0..1
}

fn luts() -> &'static Luts {
    static L: OnceLock<Luts> = OnceLock::new();
    L.get_or_init(|| {
        let mut to_lin = [0f32; 256];
        for (i, v) in to_lin.iter_mut().enumerate() {
            let c = i as f32 / 255.0;
            *v = if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) };
        }
        let to_srgb = (0..4096)
            .map(|i| {
                let l = i as f32 / 4095.0;
                let c = if l <= 0.0031308 { l * 12.92 } else { 1.055 * l.powf(1.0 / 2.4) - 0.055 };
                (c * 255.0 + 0.5).clamp(0.0, 255.0) as u8
            })
            .collect();
        Luts { to_lin, to_srgb }
    })
}

/// Anti-aliases `img` in place.
pub(crate) fn fxaa(img: &mut RgbaImage) {
    let (w, h) = (img.width() as usize, img.height() as usize);
    if w < 3 || h < 3 {
        return;
    }
    let src = img.as_raw().clone();
    // Perceptual luma of the sRGB values (as FXAA), 0..1.
    let luma: Vec<f32> = src
        .chunks_exact(4)
        .map(|p| (0.299 * p[0] as f32 + 0.587 * p[1] as f32 + 0.114 * p[2] as f32) * (1.0 / 255.0))
        .collect();
    let out = img.as_mut();
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()).clamp(1, 4);
    let rows_per = h.div_ceil(threads);
    std::thread::scope(|s| {
        for (k, chunk) in out.chunks_mut(rows_per * w * 4).enumerate() {
            let (src, luma) = (&src, &luma);
            s.spawn(move || {
                let y0 = k * rows_per;
                for (dy, row) in chunk.chunks_exact_mut(w * 4).enumerate() {
                    fxaa_row(src, luma, w, h, y0 + dy, row);
                }
            });
        }
    });
}

#[inline]
fn fxaa_row(src: &[u8], luma: &[f32], w: usize, h: usize, y: usize, row: &mut [u8]) {
    if y == 0 || y + 1 >= h {
        return;
    }
    let l = |x: usize, y: usize| luma[y * w + x];
    let up = &luma[(y - 1) * w..y * w];
    let mid = &luma[y * w..(y + 1) * w];
    let down = &luma[(y + 1) * w..(y + 2) * w];
    for x in 1..w - 1 {
        // Fast rejection of flat areas (most pixels).
        let lm = mid[x];
        let (ln, ls, le, lw) = (up[x], down[x], mid[x + 1], mid[x - 1]);
        let hi = lm.max(ln).max(ls).max(le).max(lw);
        let lo = lm.min(ln).min(ls).min(le).min(lw);
        let range = hi - lo;
        if range < EDGE_MIN.max(hi * EDGE_REL) {
            continue;
        }
        let (lnw, lne, lsw, lse) = (l(x - 1, y - 1), l(x + 1, y - 1), l(x - 1, y + 1), l(x + 1, y + 1));
        // Sub-pixel aliasing estimate.
        let avg = ((ln + ls + le + lw) * 2.0 + (lnw + lne + lsw + lse)) / 12.0;
        let sa = ((avg - lm).abs() / range).clamp(0.0, 1.0);
        let sb = (-2.0 * sa + 3.0) * sa * sa;
        let subpix = sb * sb * SUBPIX;
        // Edge orientation.
        let edge_v = (lnw - 2.0 * ln + lne).abs() + 2.0 * (lw - 2.0 * lm + le).abs() + (lsw - 2.0 * ls + lse).abs();
        let edge_h = (lnw - 2.0 * lw + lsw).abs() + 2.0 * (ln - 2.0 * lm + ls).abs() + (lne - 2.0 * le + lse).abs();
        let horizontal = edge_h >= edge_v; // edge runs along x: blend across y
        let (l1, l2) = if horizontal { (ln, ls) } else { (lw, le) };
        let (g1, g2) = ((l1 - lm).abs(), (l2 - lm).abs());
        let neg = g1 >= g2;
        let (lside, grad) = if neg { (l1, g1) } else { (l2, g2) };
        let grad_scaled = 0.25 * grad;
        let local_avg = 0.5 * (lside + lm);
        // Luma on the edge (between this pixel and its `side` neighbour) at
        // offset `t` along the edge.
        let (sx, sy) = if horizontal {
            (x as isize, if neg { y as isize - 1 } else { y as isize + 1 })
        } else {
            (if neg { x as isize - 1 } else { x as isize + 1 }, y as isize)
        };
        let edge_luma = |t: isize| -> Option<f32> {
            let (ax, ay, bx, by) =
                if horizontal { (x as isize + t, y as isize, sx + t, sy) } else { (x as isize, y as isize + t, sx, sy + t) };
            if ax < 0 || ay < 0 || bx < 0 || by < 0 || ax >= w as isize || bx >= w as isize || ay >= h as isize || by >= h as isize {
                return None;
            }
            Some(0.5 * (l(ax as usize, ay as usize) + l(bx as usize, by as usize)) - local_avg)
        };
        let search = |dir: isize| -> (usize, f32) {
            let mut d = 0usize;
            let mut end = 0.0;
            for &s in STEPS.iter() {
                d += s;
                match edge_luma(dir * d as isize) {
                    Some(v) => {
                        end = v;
                        if v.abs() >= grad_scaled {
                            return (d, v);
                        }
                    }
                    None => return (d, end),
                }
            }
            (d, end)
        };
        let (dn, en) = search(-1);
        let (dp, ep) = search(1);
        let span = (dn + dp) as f32;
        let (dmin, eclose) = if dn < dp { (dn as f32, en) } else { (dp as f32, ep) };
        let m_below = lm - local_avg < 0.0;
        let good = (eclose < 0.0) != m_below;
        let px_off = if good { 0.5 - dmin / span } else { 0.0 };
        let f = px_off.max(subpix).clamp(0.0, 1.0);
        if f <= 0.0 {
            continue;
        }
        let (ox, oy) = (sx as usize, sy as usize);
        let lut = luts();
        let a = (y * w + x) * 4;
        let b = (oy * w + ox) * 4;
        let o = &mut row[x * 4..x * 4 + 4];
        for c in 0..3 {
            let v = lut.to_lin[src[a + c] as usize] * (1.0 - f) + lut.to_lin[src[b + c] as usize] * f;
            o[c] = lut.to_srgb[(v * 4095.0 + 0.5) as usize];
        }
        o[3] = (src[a + 3] as f32 * (1.0 - f) + src[b + 3] as f32 * f + 0.5) as u8;
    }
}
