//! Error type of the crate.

use std::path::PathBuf;

/// Everything that can go wrong while setting up the GPU, rendering or saving.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// No wgpu adapter (GPU or software rasteriser) is available.
    #[error(
        "no wgpu adapter found (backends tried: {backends}; {detail}). On Debian/Ubuntu install a software \
         rasteriser: `apt-get install -y mesa-vulkan-drivers libvulkan1` (Vulkan/lavapipe) or \
         `apt-get install -y libegl-mesa0 libgl1-mesa-dri` (GL/llvmpipe), or set WGPU_BACKEND=gl"
    )]
    NoAdapter {
        /// The backends the instance was created with (after `WGPU_BACKEND`).
        backends: String,
        /// wgpu's own reason.
        detail: String,
    },
    /// The requested image is larger than the adapter allows.
    #[error("image size {width}x{height} exceeds the adapter limit ({limit})")]
    SizeTooLarge {
        /// Requested width, px.
        width: u32,
        /// Requested height, px.
        height: u32,
        /// Which limit and its value, e.g. `max_texture_dimension_2d = 8192`.
        limit: String,
    },
    /// Invalid [`RendererOptions`](crate::RendererOptions) (zero size, unsupported MSAA count).
    #[error("invalid renderer options: {0}")]
    InvalidOptions(String),
    /// Device creation failed or the device reported an error while rendering.
    #[error("wgpu device error: {0}")]
    Device(String),
    /// Mapping or reading the rendered image back from the GPU failed.
    #[error("reading the frame back from the GPU failed: {0}")]
    Readback(String),
    /// A file system operation failed.
    #[error("I/O error on {path}: {source}")]
    Io {
        /// The file concerned.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// Image (PNG or GIF) encoding failed.
    #[error("image encoding failed: {0}")]
    Encode(#[source] image::ImageError),
    /// An animation could not be assembled (no frames, mismatched frame
    /// sizes, bad fps, unreadable frame file).
    #[error("animation: {0}")]
    Animation(String),
    /// The frame-encoding worker thread of a [`FrameSink`](crate::FrameSink) panicked.
    #[error("frame encoding worker failed: {0}")]
    Worker(String),
}
