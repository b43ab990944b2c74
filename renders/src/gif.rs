//! Animated GIFs assembled from rendered frames (for slides that play).

use crate::png::write_atomic;
use crate::RenderError;
use image::codecs::gif::{GifEncoder, Repeat};
use image::{Delay, RgbaImage};
use std::path::Path;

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
    /// each frame gets its own 256-colour palette.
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
    encode_atomic(&mut frames.into_iter().step_by(step).map(|f| Ok(f.clone())), path, opts)
}

/// Like [`save_gif_atomic`], reading the frames from image files (e.g. a
/// scene's `frames/NNNNNN.png`, in the order given); only every
/// `opts.frame_step`-th file is read, and each is encoded as it is read, so
/// memory holds one frame whatever the count.
pub fn save_gif_from_files<P: AsRef<Path>>(files: &[P], path: &Path, opts: &GifOptions) -> Result<usize, RenderError> {
    let step = opts.frame_step.max(1);
    let mut frames = files.iter().step_by(step).map(|f| {
        let f = f.as_ref();
        image::open(f).map(|img| img.to_rgba8()).map_err(|e| RenderError::Animation(format!("reading {}: {e}", f.display())))
    });
    encode_atomic(&mut frames, path, opts)
}

/// Encodes the (already stepped) `frames` one at a time into `path` (see
/// [`save_gif_atomic`]); frame indices in errors count input frames.
fn encode_atomic(
    frames: &mut dyn Iterator<Item = Result<RgbaImage, RenderError>>,
    path: &Path,
    opts: &GifOptions,
) -> Result<usize, RenderError> {
    if !(opts.fps > 0.0 && opts.fps.is_finite()) {
        return Err(RenderError::Animation(format!("fps = {} (must be > 0)", opts.fps)));
    }
    let step = opts.frame_step.max(1);
    let delay = Delay::from_numer_denom_ms(opts.delay_cs() as u32 * 10, 1);
    let mut count = 0usize;
    write_atomic(path, |w| {
        let mut enc = GifEncoder::new_with_speed(w, opts.speed.clamp(1, 30));
        enc.set_repeat(if opts.repeat { Repeat::Infinite } else { Repeat::Finite(0) }).map_err(RenderError::Encode)?;
        let mut size = None;
        for f in frames {
            let f = f?;
            let first = *size.get_or_insert(f.dimensions());
            if f.dimensions() != first {
                return Err(RenderError::Animation(format!(
                    "frame {} is {}x{}, the first is {}x{}",
                    count * step,
                    f.width(),
                    f.height(),
                    first.0,
                    first.1
                )));
            }
            enc.encode_frame(image::Frame::from_parts(f, 0, 0, delay)).map_err(RenderError::Encode)?;
            count += 1;
        }
        if count == 0 {
            return Err(RenderError::Animation("no frames to animate".into()));
        }
        Ok::<(), RenderError>(())
    })?;
    Ok(count)
}
