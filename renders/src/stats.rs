//! Where a process's image work went: process-wide counters of the frames
//! rendered, PNG and GIF encodings and plots written, with the wall time
//! spent in each (summed over threads). A batch reads [`work_stats`] before
//! and after and reports the difference (`mechlab figures` prints its
//! render / encode / plot split this way).

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

/// What is counted.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Work {
    /// [`crate::Renderer::render`] / `render_pipelined`: GPU draw and read-back, labels composited.
    Render = 0,
    /// [`crate::encode_png`]: one PNG.
    Png = 1,
    /// One animated GIF (palette, mapping, LZW).
    Gif = 2,
    /// One plot saved (`.png` or `.svg`, drawn by plotters).
    Plot = 3,
}

static COUNT: [AtomicU64; 4] = [AtomicU64::new(0), AtomicU64::new(0), AtomicU64::new(0), AtomicU64::new(0)];
static NANOS: [AtomicU64; 4] = [AtomicU64::new(0), AtomicU64::new(0), AtomicU64::new(0), AtomicU64::new(0)];

/// Runs `f`, counting it as one item of `work` with its wall time.
pub(crate) fn timed<T>(work: Work, f: impl FnOnce() -> T) -> T {
    let t0 = Instant::now();
    let out = f();
    COUNT[work as usize].fetch_add(1, Ordering::Relaxed);
    NANOS[work as usize].fetch_add(t0.elapsed().as_nanos() as u64, Ordering::Relaxed);
    out
}

/// Counts and seconds of the image work done so far in this process.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct WorkStats {
    /// Frames rendered.
    pub frames: u64,
    /// Seconds rendering them (draw, read-back, labels).
    pub render_s: f64,
    /// PNG files encoded.
    pub pngs: u64,
    /// Seconds encoding PNGs (compression and writing).
    pub png_s: f64,
    /// GIFs encoded.
    pub gifs: u64,
    /// Seconds encoding GIFs.
    pub gif_s: f64,
    /// Plots saved (PNG or SVG each).
    pub plots: u64,
    /// Seconds drawing and writing plots.
    pub plot_s: f64,
}

impl WorkStats {
    /// The work done between `earlier` and `self` (both from [`work_stats`]).
    pub fn since(&self, earlier: &WorkStats) -> WorkStats {
        WorkStats {
            frames: self.frames - earlier.frames,
            render_s: self.render_s - earlier.render_s,
            pngs: self.pngs - earlier.pngs,
            png_s: self.png_s - earlier.png_s,
            gifs: self.gifs - earlier.gifs,
            gif_s: self.gif_s - earlier.gif_s,
            plots: self.plots - earlier.plots,
            plot_s: self.plot_s - earlier.plot_s,
        }
    }
}

/// The image work of this process so far.
pub fn work_stats() -> WorkStats {
    let c = |w: Work| COUNT[w as usize].load(Ordering::Relaxed);
    let s = |w: Work| NANOS[w as usize].load(Ordering::Relaxed) as f64 * 1e-9;
    WorkStats {
        frames: c(Work::Render),
        render_s: s(Work::Render),
        pngs: c(Work::Png),
        png_s: s(Work::Png),
        gifs: c(Work::Gif),
        gif_s: s(Work::Gif),
        plots: c(Work::Plot),
        plot_s: s(Work::Plot),
    }
}
