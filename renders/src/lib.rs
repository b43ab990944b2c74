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
//!   correct sRGB handling (colours in, pixels out, are sRGB).
//! * [`Style::Ghost`] items are drawn translucent over the solids (depth-tested,
//!   not depth-writing) with a darker fresnel rim, for "model over physics body".
//! * [`save_png_atomic`] writes PNGs via a temporary file and a rename.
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

mod camera;
mod error;
mod gpu;
mod mesh;
mod png;
mod scene;

pub use nalgebra::{Isometry3, Point3, Vector3};

pub use camera::{Camera, Projection};
pub use error::RenderError;
pub use gpu::{Renderer, RendererOptions};
pub use png::save_png_atomic;
pub use scene::{Color, DrawItem, DrawList, Material, Shape, Style};

/// Re-export of the `image` crate version used for [`Renderer::render`]'s output.
pub use image;
