//! # renders — headless frame renderer for mechlab
//!
//! `renders` turns a *description* of a scene — a [`DrawList`] of simple solids
//! (capsules, cylinders, boxes, spheres) with colours and a [`Style`] — plus a
//! [`Camera`] into an RGBA image, off-screen, with wgpu (no window, no surface).
//! It knows nothing about physics or robots: callers build the draw list from
//! whatever they simulate.
//!
//! * Works on any wgpu adapter, including CPU rasterisers (Mesa llvmpipe over
//!   GL, lavapipe over Vulkan). `WGPU_BACKEND=gl|vulkan` selects the backend.
//! * 4× MSAA, Lambert key + fill + ambient lighting with a small specular term,
//!   lighting in linear light, colours in and pixels out sRGB (ghost blending
//!   and the MSAA resolve average encoded values, see `gpu.rs`).
//! * [`Style::Ghost`] items are drawn translucent over the solids (depth-tested,
//!   not depth-writing) with a darker fresnel rim, for "model over physics body";
//!   [`Style::Overlay`] items (annotations such as force arrows) are drawn last, over everything.
//! * Optional soft ground shadow ([`DrawList::ground_shadow`], [`GroundShadow`]):
//!   soft blobs under the solids on a floor plane.
//! * [`save_png_atomic`] writes PNGs via a temporary file and a rename;
//!   [`FrameSink`] pipelines many frames (read-back of frame N overlaps
//!   rendering N+1; PNG encoding on a worker thread).
//! * Text [`Label`]s (titles, time stamps, frame names; screen-space or
//!   anchored at a 3-D point) are composited with the bundled DejaVu Sans
//!   font ([`font_bytes`]) — no system fonts.
//! * [`plot`]: time series, model-vs-physics overlays, log-scale errors,
//!   scatter plots, bar charts and heat maps with colour bars as PNG or SVG (plotters, same font and [`Color::PALETTE`]).
//! * [`save_gif_atomic`]: animated GIFs from frames.
//! * [`golden`]: the golden-image comparison every image test uses.
//! * [`work_stats`]: how many frames, PNGs, GIFs and plots this process made, and the time each took.
//! * [`Inset`]: a second view (e.g. a magnified detail) pasted into a corner of a frame.
//! * Cameras: [`View`] (front, top, side, iso) and auto-framing
//!   ([`Camera::fit_bounds`]).
//!
//! Units: metres and radians at the boundary (`f64` nalgebra types); the GPU
//! works in `f32`. All positions are in one world frame of the caller's choice.
//!
//! ```no_run
//! use renders::*;
//! let mut r = Renderer::new(RendererOptions::default())?;
//! let mut list = DrawList::default();
//! list.capsule(Point3::new(0.0, 0.0, 0.0), Point3::new(1.0, 0.0, 0.0), 0.05,
//!              Material::solid(Color::rgb(0.2, 0.4, 0.8)));
//! let img = r.render(&list, &Camera::planar_xy(Point3::new(0.5, 0.0, 0.0), 0.6))?;
//! save_png_atomic(&img, std::path::Path::new("frame.png"))?;
//! # Ok::<(), RenderError>(())
//! ```

#![warn(missing_docs)]

mod aa;
mod camera;
pub mod demo;
mod error;
mod gif;
pub mod golden;
mod gpu;
mod inset;
mod mesh;
pub mod plot;
mod png;
mod scene;
mod sink;
mod stats;
mod text;

pub use nalgebra::{Isometry3, Point3, Vector3};

pub use camera::{Camera, Projection, View};
pub use error::RenderError;
pub use gif::{save_gif_atomic, save_gif_from_files, GifOptions};
pub use gpu::{Antialias, Frame, Gpu, Renderer, RendererOptions};
pub use inset::Inset;
pub use png::{encode_png, save_png_atomic};
pub use scene::{sequential_color, stamp_decimals, Anchor, Bounds, Color, ColorBar, DrawItem, DrawList, GroundShadow, Label, LabelPos, Material, Shape, Style};
pub use sink::FrameSink;
pub use stats::{work_stats, WorkStats};
pub use text::{draw_label, draw_text, font_bytes, text_size, TextBox, FONT_FAMILY};

/// Re-export of the `image` crate version used for [`Renderer::render`]'s output.
pub use image;
