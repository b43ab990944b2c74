//! Animated GIFs assembled from rendered frames (for slides that play).
//!
//! One 256-colour palette serves the whole animation: NeuQuant (the
//! `color_quant` crate) learns it from up to [`PALETTE_FRAMES`] frames spread
//! over the run, a 64³ lookup table maps each colour to its nearest palette
//! entry, and the `gif` crate writes the indexed frames. A shared palette
//! does not flicker from frame to frame, and mapping by table is faster
//! than quantising each frame (the gripper's 81 frames of 640×480: 0.34 s,
//! against 1.9 s for a NeuQuant palette per frame; 2026-12-23, 2 cores).
//! `renders/tests/features.rs` checks the colours and the single palette.

use crate::png::write_atomic;
use crate::RenderError;
use image::RgbaImage;
use std::path::Path;

/// Frames (evenly spread, first and last included) that the palette is learnt from.
pub const PALETTE_FRAMES: usize = 16;

/// Pixels (at most, subsampled evenly) that the palette is learnt from.
const PALETTE_PIXELS: usize = 1 << 20;

/// How frames become an animation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GifOptions {
    /// Playback rate of the GIF, frames per second (> 0). GIF delays are whole
    /// centiseconds, so the delay per frame is `round(100 / fps)` cs, at
    /// least 2 cs (browsers slow anything faster down to 10 cs): 25, 20, 10
    /// fps and 50 fps play exactly. To play in real time frames rendered at
    /// `F` fps and taken with `frame_step` `k`, use `fps = F / k`.
    pub fps: f64,
    /// Use every `frame_step`-th input frame (1 = all; 0 is treated as 1).
    pub frame_step: usize,
    /// Loop forever (true) or play once.
    pub repeat: bool,
    /// Palette quantiser speed, 1 (best colours, slowest) ..= 30 (fastest);
    /// one 256-colour palette serves every frame (see the module doc).
    pub speed: i32,
}

impl Default for GifOptions {
    /// 25 fps, every frame, looping, quantiser speed 10.
    fn default() -> Self {
        GifOptions { fps: 25.0, frame_step: 1, repeat: true, speed: 10 }
    }
}

impl GifOptions {
    /// Delay per GIF frame in centiseconds (see [`GifOptions::fps`]).
    pub fn delay_cs(&self) -> u16 {
        (100.0 / self.fps).round().clamp(2.0, 65535.0) as u16
    }
}

/// Writes an animated GIF of `frames` (all the same size; every
/// `opts.frame_step`-th is used) to `path`, atomically (temporary file +
/// rename). Returns the number of frames written. Errors:
/// [`RenderError::Animation`] for no frames, mismatched sizes or a bad fps;
/// [`RenderError::Io`] / encoding failures otherwise (no file is left).
pub fn save_gif_atomic<'a>(
    frames: impl IntoIterator<Item = &'a RgbaImage>,
    path: &Path,
    opts: &GifOptions,
) -> Result<usize, RenderError> {
    let step = opts.frame_step.max(1);
    let frames: Vec<&RgbaImage> = frames.into_iter().step_by(step).collect();
    encode_atomic(frames.len(), &|i| Ok(frames[i].clone()), path, opts)
}

/// Like [`save_gif_atomic`], reading the frames from image files (e.g. a
/// scene's `frames/NNNNNN.png`, in the order given); only every
/// `opts.frame_step`-th file is read (the palette's frames twice), and each
/// is encoded as it is read, so memory holds one frame whatever the count.
pub fn save_gif_from_files<P: AsRef<Path>>(files: &[P], path: &Path, opts: &GifOptions) -> Result<usize, RenderError> {
    let step = opts.frame_step.max(1);
    let files: Vec<&Path> = files.iter().step_by(step).map(AsRef::as_ref).collect();
    let read = |i: usize| {
        let f = files[i];
        image::open(f).map(|img| img.to_rgba8()).map_err(|e| RenderError::Animation(format!("reading {}: {e}", f.display())))
    };
    encode_atomic(files.len(), &read, path, opts)
}

/// The palette of frames `0..count` of `frame` (see the module doc) and the
/// 64³ table from a colour's top 6 bits per channel to its palette index.
fn palette(count: usize, frame: &dyn Fn(usize) -> Result<RgbaImage, RenderError>, speed: i32) -> Result<(Vec<u8>, Vec<u8>), RenderError> {
    let picks: Vec<usize> = if count <= PALETTE_FRAMES { (0..count).collect() } else { (0..PALETTE_FRAMES).map(|k| k * (count - 1) / (PALETTE_FRAMES - 1)).collect() };
    let mut sample = Vec::new();
    for &i in &picks {
        let f = frame(i)?;
        let pixels = f.as_raw().len() / 4;
        let stride = (pixels * picks.len()).div_ceil(PALETTE_PIXELS).max(1);
        sample.extend(f.as_raw().chunks_exact(4).step_by(stride).flat_map(|p| [p[0], p[1], p[2], 255]));
    }
    let nq = color_quant::NeuQuant::new(speed, 256, &sample);
    let mut table = vec![0u8; 1 << 18];
    for (cell, entry) in table.iter_mut().enumerate() {
        // The centre of the cell: 6 bits per channel, the low two bits set to 2.
        let c = |shift: usize| (((cell >> shift) & 63) << 2 | 2) as u8;
        *entry = nq.index_of(&[c(12), c(6), c(0), 255]) as u8;
    }
    Ok((nq.color_map_rgb(), table))
}

/// Encodes frames `0..count` of `frame` into `path` (see [`save_gif_atomic`]);
/// frame indices in errors count input frames.
fn encode_atomic(count: usize, frame: &dyn Fn(usize) -> Result<RgbaImage, RenderError>, path: &Path, opts: &GifOptions) -> Result<usize, RenderError> {
    crate::stats::timed(crate::stats::Work::Gif, || encode_atomic_uncounted(count, frame, path, opts))
}

fn encode_atomic_uncounted(count: usize, frame: &dyn Fn(usize) -> Result<RgbaImage, RenderError>, path: &Path, opts: &GifOptions) -> Result<usize, RenderError> {
    if !(opts.fps > 0.0 && opts.fps.is_finite()) {
        return Err(RenderError::Animation(format!("fps = {} (must be > 0)", opts.fps)));
    }
    if count == 0 {
        return Err(RenderError::Animation("no frames to animate".into()));
    }
    let step = opts.frame_step.max(1);
    let first = frame(0)?;
    let (w, h) = first.dimensions();
    let (Ok(w16), Ok(h16)) = (u16::try_from(w), u16::try_from(h)) else {
        return Err(RenderError::Animation(format!("frames are {w}x{h}; a GIF is at most 65535 px a side")));
    };
    let (colors, table) = palette(count, frame, opts.speed.clamp(1, 30))?;
    let mut first = Some(first);
    let gif_err = |e: gif::EncodingError| RenderError::Animation(format!("encoding {}: {e}", path.display()));
    write_atomic(path, |out| {
        let mut enc = gif::Encoder::new(out, w16, h16, &colors).map_err(gif_err)?;
        enc.set_repeat(if opts.repeat { gif::Repeat::Infinite } else { gif::Repeat::Finite(0) }).map_err(gif_err)?;
        let mut indices = vec![0u8; w as usize * h as usize];
        for i in 0..count {
            let f = match first.take() {
                Some(f) => f,
                None => frame(i)?,
            };
            if f.dimensions() != (w, h) {
                return Err(RenderError::Animation(format!("frame {} is {}x{}, the first is {w}x{h}", i * step, f.width(), f.height())));
            }
            for (k, p) in indices.iter_mut().zip(f.as_raw().chunks_exact(4)) {
                *k = table[(p[0] as usize >> 2) << 12 | (p[1] as usize >> 2) << 6 | p[2] as usize >> 2];
            }
            let mut g = gif::Frame::from_indexed_pixels(w16, h16, indices.as_slice(), None);
            g.delay = opts.delay_cs();
            enc.write_frame(&g).map_err(gif_err)?;
        }
        Ok::<(), RenderError>(())
    })?;
    Ok(count)
}
