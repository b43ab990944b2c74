//! Atomic file output (PNG frames, and any bytes: SVG plots, GIFs).

use crate::RenderError;
use image::codecs::png::{CompressionType, FilterType, PngEncoder};
use image::{ImageEncoder, RgbaImage};
use std::io::Write;
use std::path::Path;

/// Writes a file atomically: `write` fills a buffered temporary file in the
/// same directory (`.<name>.tmp<pid>`), which is flushed (not fsynced: this
/// guards against crashes of the process, not of the OS) and renamed over
/// `path`, so readers never see a half-written file. On error the temporary
/// file is removed and `path` is untouched.
pub(crate) fn write_atomic<E: From<RenderError>>(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> Result<(), E>,
) -> Result<(), E> {
    let io = |source| RenderError::Io { path: path.to_path_buf(), source };
    let name = path
        .file_name()
        .ok_or_else(|| io(std::io::Error::new(std::io::ErrorKind::InvalidInput, "path has no file name")))?;
    let tmp = path.with_file_name(format!(".{}.tmp{}", name.to_string_lossy(), std::process::id()));
    let result = (|| {
        let file = std::fs::File::create(&tmp).map_err(io)?;
        let mut w = std::io::BufWriter::with_capacity(1 << 20, file);
        write(&mut w)?;
        w.flush().map_err(io)?;
        drop(w);
        std::fs::rename(&tmp, path).map_err(io)?;
        Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Encodes `img` as an RGBA PNG into `out` with fast compression and
/// adaptive filtering (the settings [`save_png_atomic`] uses).
pub fn encode_png(img: &RgbaImage, out: &mut dyn Write) -> Result<(), RenderError> {
    crate::stats::timed(crate::stats::Work::Png, || encode_uncounted(img, out))
}

fn encode_uncounted(img: &RgbaImage, out: &mut dyn Write) -> Result<(), RenderError> {
    PngEncoder::new_with_quality(out, CompressionType::Fast, FilterType::Adaptive)
        .write_image(img.as_raw(), img.width(), img.height(), image::ExtendedColorType::Rgba8)
        .map_err(RenderError::Encode)
}

/// [`save_png_atomic`] for a plot's bitmap, whose time [`crate::work_stats`]
/// counts as plotting, not as PNG encoding.
pub(crate) fn save_plot_png_atomic(img: &RgbaImage, path: &Path) -> Result<(), RenderError> {
    write_atomic(path, |w| encode_uncounted(img, w))
}

/// Writes `img` as an RGBA PNG to `path` atomically: the data go to a
/// temporary file in the same directory (`.<name>.tmp<pid>`), which is flushed
/// (not fsynced: this guards against crashes of the process, not of the OS)
/// and then renamed over `path`, so readers never see a half-written file.
/// The directory must exist. Uses fast compression (frames are many).
pub fn save_png_atomic(img: &RgbaImage, path: &Path) -> Result<(), RenderError> {
    write_atomic(path, |w| encode_png(img, w))
}
