//! The off-screen wgpu renderer.

use crate::camera::Camera;
use crate::mesh::{FrameMesh, Lod, Vertex};
use crate::scene::{Color, DrawList};
use crate::text::{draw_placed, PlacedLabel};
use crate::RenderError;
use image::RgbaImage;

/// The colour targets store sRGB-encoded bytes in a plain `Rgba8Unorm`
/// texture: lighting is computed in linear light and the fragment shaders
/// encode (`shader.wgsl`, `encode_srgb`). An `Rgba8UnormSrgb` target would
/// convert every sample on every write, blend and MSAA resolve, which costs
/// software rasterisers ~4 ms of a ~24 ms 1280×720 4× MSAA frame; the price
/// is that the ghosts' alpha blending and the MSAA resolve average encoded
/// values (as most real-time renderers' 8-bit targets do).
const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// Settings fixed for the lifetime of a [`Renderer`].
#[derive(Clone, Copy, Debug)]
pub struct RendererOptions {
    /// Image width, px.
    pub width: u32,
    /// Image height, px.
    pub height: u32,
    /// Anti-aliasing: 4 (default: anti-aliased, [`Antialias::DEFAULT`]; the
    /// environment variable `MECHLAB_AA` can pick another method, see
    /// [`Antialias::for_options`]) or 1 (none).
    pub msaa: u32,
    /// Background colour (sRGB; alpha 0 gives a transparent background).
    pub background: Color,
}

impl Default for RendererOptions {
    /// 1280×720, 4× MSAA, white background.
    fn default() -> Self {
        RendererOptions { width: 1280, height: 720, msaa: 4, background: Color::WHITE }
    }
}

impl RendererOptions {
    /// Default options (4× MSAA, white) at `width`×`height` px.
    pub fn with_size(width: u32, height: u32) -> Self {
        RendererOptions { width, height, ..Default::default() }
    }
}

/// How a [`Renderer`] anti-aliases its frames.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Antialias {
    /// None: one sample per pixel (`RendererOptions::msaa = 1`).
    None,
    /// 4× multisampling, resolved by the GPU: the reference quality (the
    /// golden images are rendered so).
    Msaa4,
    /// One sample per pixel, then an FXAA-style edge pass on the CPU after
    /// the read-back (in [`Frame::into_image`], i.e. on the encoding thread
    /// of a [`FrameSink`](crate::FrameSink)).
    CpuFxaa,
}

impl Antialias {
    /// What `msaa = 4` gives when `MECHLAB_AA` is unset.
    pub const DEFAULT: Antialias = Antialias::Msaa4;

    /// The method `opts` asks for: [`Antialias::None`] for `msaa = 1`; for
    /// `msaa = 4`, the environment variable `MECHLAB_AA`: `msaa` →
    /// [`Antialias::Msaa4`], `post` → [`Antialias::CpuFxaa`], unset or empty →
    /// [`Antialias::DEFAULT`]. Errors: [`RenderError::InvalidOptions`] for
    /// another `msaa` count or another `MECHLAB_AA` value.
    pub fn for_options(opts: &RendererOptions) -> Result<Antialias, RenderError> {
        match opts.msaa {
            1 => Ok(Antialias::None),
            4 => match std::env::var("MECHLAB_AA").as_deref().map(str::trim) {
                Err(_) | Ok("") => Ok(Antialias::DEFAULT),
                Ok("msaa") => Ok(Antialias::Msaa4),
                Ok("post") => Ok(Antialias::CpuFxaa),
                Ok(v) => Err(RenderError::InvalidOptions(format!(
                    "MECHLAB_AA = {:?}: valid values: msaa, post, or unset",
                    v.chars().take(40).collect::<String>()
                ))),
            },
            n => Err(RenderError::InvalidOptions(format!("msaa = {n} (supported: 1 or 4)"))),
        }
    }

    /// Samples per pixel of the scene's render target (4 for
    /// [`Antialias::Msaa4`], else 1).
    pub fn samples(self) -> u32 {
        if self == Antialias::Msaa4 {
            4
        } else {
            1
        }
    }
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Globals {
    view_proj: [[f32; 4]; 4],
    eye: [f32; 4],
    forward: [f32; 4],
    key: [f32; 4],
    fill: [f32; 4],
    params: [f32; 4],
}

/// A wgpu instance, adapter, device and queue: what [`Renderer`]s made by
/// [`Renderer::with_gpu`] share. Cloning is cheap (the handles are shared).
#[derive(Clone)]
pub struct Gpu {
    instance: wgpu::Instance,
    adapter: wgpu::Adapter,
    device: wgpu::Device,
    queue: wgpu::Queue,
}

impl Gpu {
    /// Opens the adapter and creates the device (with the adapter's limits).
    /// The instance honours `WGPU_BACKEND` and the other `WGPU_*` variables;
    /// CPU adapters (llvmpipe, lavapipe) are accepted. Errors:
    /// [`RenderError::NoAdapter`] (with install hints), [`RenderError::Device`].
    pub fn new() -> Result<Gpu, RenderError> {
        check_backend_env()?;
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle().with_env();
        if desc.backends.is_empty() {
            // e.g. `WGPU_BACKEND=` (set but empty, or unknown names): use the defaults.
            desc.backends = wgpu::Backends::default();
        }
        let backends = format!("{:?}", desc.backends);
        let instance = wgpu::Instance::new(desc);
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter: false,
            compatible_surface: None,
            ..Default::default()
        }))
        .map_err(|e| RenderError::NoAdapter { backends: backends.clone(), detail: e.to_string() })?;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("renders"),
            required_limits: adapter.limits(),
            ..Default::default()
        }))
        .map_err(|e| RenderError::Device(e.to_string()))?;
        Ok(Gpu { instance, adapter, device, queue })
    }
}

/// An off-screen renderer: one wgpu device, queue and set of pipelines and
/// targets of a fixed size, reused for many frames.
pub struct Renderer {
    _instance: wgpu::Instance,
    adapter: wgpu::Adapter,
    device: wgpu::Device,
    queue: wgpu::Queue,
    solid_pipeline: wgpu::RenderPipeline,
    shadow_pipeline: wgpu::RenderPipeline,
    ghost_pipeline: wgpu::RenderPipeline,
    overlay_pipeline: wgpu::RenderPipeline,
    bind_group: wgpu::BindGroup,
    uniforms: wgpu::Buffer,
    /// The render targets, sized to the current frame's [`ScreenRect`].
    targets: Targets,
    samples: u32,
    /// Two read-back buffers, so frame N can be mapped while N+1 renders.
    slots: [wgpu::Buffer; 2],
    in_flight: Option<InFlight>,
    next_index: u64,
    vertex_buf: Option<wgpu::Buffer>,
    index_buf: Option<wgpu::Buffer>,
    frame: FrameMesh,
    opts: RendererOptions,
    aa: Antialias,
    triangles: usize,
}

/// The part of a frame that is rendered: a `width`×`height` px rectangle at
/// (`x`, `y`) px from the top left, holding every pixel the frame's geometry
/// can touch; the rest of the frame is background (filled on the CPU). On
/// software rasterisers the clear and MSAA resolve cost grows with the
/// target's area, and most of a typical frame is background.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct ScreenRect {
    x: u32,
    y: u32,
    width: u32,
    height: u32,
}

/// Target sizes are rounded up to multiples of this (px), so that a moving
/// scene reallocates its targets rarely.
const RECT_QUANTUM: u32 = 32;

/// The screen rectangle ([`ScreenRect`]) of a `w`×`h` px frame that holds
/// every pixel a triangle of `mesh` drawn with `view_proj` can cover: the
/// bounding box of the projected vertices, grown by 2 px, its size rounded
/// up to [`RECT_QUANTUM`] (at most the frame) and moved to lie inside the
/// frame. The whole frame when a vertex is at or behind the eye plane
/// (its projection bounds nothing) or not finite.
fn screen_rect(mesh: &crate::mesh::Mesh, view_proj: &nalgebra::Matrix4<f64>, w: u32, h: u32) -> ScreenRect {
    let full = ScreenRect { x: 0, y: 0, width: w, height: h };
    let (mut x0, mut y0, mut x1, mut y1) = (f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
    for v in &mesh.vertices {
        let p = view_proj * nalgebra::Vector4::new(f64::from(v.pos[0]), f64::from(v.pos[1]), f64::from(v.pos[2]), 1.0);
        if !(p.w > 1e-9) || !p.x.is_finite() || !p.y.is_finite() {
            return full;
        }
        let (px, py) = ((p.x / p.w + 1.0) * 0.5 * w as f64, (1.0 - p.y / p.w) * 0.5 * h as f64);
        x0 = x0.min(px);
        x1 = x1.max(px);
        y0 = y0.min(py);
        y1 = y1.max(py);
    }
    if !(x1 >= x0) {
        // No vertices: a small rect of background.
        return ScreenRect { x: 0, y: 0, width: w.min(RECT_QUANTUM), height: h.min(RECT_QUANTUM) };
    }
    let span = |lo: f64, hi: f64, n: u32| -> (u32, u32) {
        let a = (lo.floor() - 2.0).clamp(0.0, n as f64) as u32;
        let b = (hi.ceil() + 2.0).clamp(0.0, n as f64) as u32;
        let size = (b.saturating_sub(a)).max(1).div_ceil(RECT_QUANTUM).saturating_mul(RECT_QUANTUM).min(n);
        (a.min(n - size), size)
    };
    let ((x, width), (y, height)) = (span(x0, x1, w), span(y0, y1, h));
    ScreenRect { x, y, width, height }
}

/// The clip-space transform that maps `rect` of a `w`×`h` px frame onto the
/// whole of a `rect.width`×`rect.height` target (pixel centres stay pixel
/// centres, so the rect renders exactly as that part of the full frame).
fn rect_transform(rect: &ScreenRect, w: u32, h: u32) -> nalgebra::Matrix4<f64> {
    let (sx, sy) = (w as f64 / rect.width as f64, h as f64 / rect.height as f64);
    // The rect's centre in NDC (y up).
    let cx = 2.0 * (rect.x as f64 + 0.5 * rect.width as f64) / w as f64 - 1.0;
    let cy = 1.0 - 2.0 * (rect.y as f64 + 0.5 * rect.height as f64) / h as f64;
    #[rustfmt::skip]
    let m = nalgebra::Matrix4::new(
        sx, 0.0, 0.0, -sx * cx,
        0.0, sy, 0.0, -sy * cy,
        0.0, 0.0, 1.0, 0.0,
        0.0, 0.0, 0.0, 1.0,
    );
    m
}

/// Render targets of one size: the multisampled colour (when MSAA), the
/// single-sample colour that is copied to the read-back buffer, and depth.
struct Targets {
    width: u32,
    height: u32,
    msaa_view: Option<wgpu::TextureView>,
    resolve_tex: wgpu::Texture,
    resolve_view: wgpu::TextureView,
    depth_view: wgpu::TextureView,
    /// Bytes per row of the read-back copy (padded to wgpu's alignment).
    padded_bpr: u32,
}

impl Targets {
    fn new(device: &wgpu::Device, width: u32, height: u32, samples: u32) -> Targets {
        let size = wgpu::Extent3d { width, height, depth_or_array_layers: 1 };
        let tex = |label: &str, format, samples, usage| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size,
                mip_level_count: 1,
                sample_count: samples,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let resolve_tex = tex("color", COLOR_FORMAT, 1, wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC);
        let resolve_view = resolve_tex.create_view(&Default::default());
        let msaa_view = (samples > 1).then(|| {
            tex("color msaa", COLOR_FORMAT, samples, wgpu::TextureUsages::RENDER_ATTACHMENT).create_view(&Default::default())
        });
        let depth_view = tex("depth", DEPTH_FORMAT, samples, wgpu::TextureUsages::RENDER_ATTACHMENT).create_view(&Default::default());
        let padded_bpr = (width * 4).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        Targets { width, height, msaa_view, resolve_tex, resolve_view, depth_view, padded_bpr }
    }
}

/// 98 % of the view depth of the nearest vertex (m) when every vertex is in
/// front of a perspective eye, else 0. The near plane there, rather than at
/// the bounding sphere's front (behind the eye when a floor reaches past
/// it), keeps a 32-bit float depth buffer's resolution at a fraction of a
/// millimetre at the drawing (it goes as depth² / near), so a ghost a few
/// millimetres over its body does not fight it for depth.
fn nearest_depth(mesh: &crate::mesh::Mesh, camera: &Camera) -> f64 {
    let b = camera.basis();
    let nearest = mesh.vertices.iter().map(|v| (nalgebra::Point3::new(f64::from(v.pos[0]), f64::from(v.pos[1]), f64::from(v.pos[2])) - camera.eye).dot(&b.forward)).fold(f64::INFINITY, f64::min);
    if nearest > 0.0 && nearest.is_finite() {
        0.98 * nearest
    } else {
        0.0
    }
}

fn make_buffer(device: &wgpu::Device, label: &str, size: u64, usage: wgpu::BufferUsages) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor { label: Some(label), size, usage, mapped_at_creation: false })
}

/// The names `WGPU_BACKEND` accepts (comma-separated, any case), as wgpu reads them.
pub const WGPU_BACKEND_NAMES: [&str; 10] = ["vulkan", "vk", "gl", "gles", "opengl", "metal", "mtl", "dx12", "d3d12", "webgpu"];

/// Refuses a `WGPU_BACKEND` naming a backend wgpu does not know (wgpu itself
/// only logs a warning and falls back, which hides the typo).
fn check_backend_env() -> Result<(), RenderError> {
    let Ok(value) = std::env::var("WGPU_BACKEND") else { return Ok(()) };
    for name in value.split(',').map(|b| b.trim().to_lowercase()).filter(|b| !b.is_empty()) {
        if !WGPU_BACKEND_NAMES.contains(&name.as_str()) {
            return Err(RenderError::InvalidOptions(format!(
                "WGPU_BACKEND = {:?}: unknown backend {name:?}; valid values: {} (comma-separated), or unset it",
                value.chars().take(80).collect::<String>(),
                WGPU_BACKEND_NAMES.join(", ")
            )));
        }
    }
    Ok(())
}

impl Renderer {
    /// Creates the device and all GPU resources for frames of
    /// `opts.width`×`opts.height` px.
    ///
    /// The wgpu instance honours `WGPU_BACKEND` (`gl`, `vulkan`, …) and the
    /// other `WGPU_*` variables; CPU adapters (llvmpipe, lavapipe) are accepted.
    /// Errors: [`RenderError::NoAdapter`] (with install hints),
    /// [`RenderError::SizeTooLarge`] past the adapter's texture/buffer limits,
    /// [`RenderError::InvalidOptions`] for a zero size, an MSAA count other
    /// than 1 or 4 or a bad `MECHLAB_AA` ([`Antialias::for_options`]),
    /// [`RenderError::Device`] if device creation fails.
    pub fn new(opts: RendererOptions) -> Result<Renderer, RenderError> {
        if opts.width == 0 || opts.height == 0 {
            return Err(RenderError::InvalidOptions(format!("image size {}x{} has a zero side", opts.width, opts.height)));
        }
        let aa = Antialias::for_options(&opts)?;
        Renderer::with_antialias(&Gpu::new()?, opts, aa)
    }

    /// [`Renderer::new`] on an existing device: the targets and pipelines
    /// are this renderer's own, the device and queue are shared with every
    /// other renderer made from `gpu` (one device per process, renderers per
    /// thread and image size). Same errors as [`Renderer::new`] except
    /// [`RenderError::NoAdapter`] and [`RenderError::Device`].
    pub fn with_gpu(gpu: &Gpu, opts: RendererOptions) -> Result<Renderer, RenderError> {
        Renderer::with_antialias(gpu, opts, Antialias::for_options(&opts)?)
    }

    /// [`Renderer::with_gpu`] with the anti-aliasing method `aa` given
    /// explicitly (`opts.msaa` and `MECHLAB_AA` are then ignored). Errors as
    /// [`Renderer::with_gpu`], and [`RenderError::InvalidOptions`] when the
    /// adapter lacks 4× MSAA for [`Antialias::Msaa4`].
    pub fn with_antialias(gpu: &Gpu, opts: RendererOptions, aa: Antialias) -> Result<Renderer, RenderError> {
        if opts.width == 0 || opts.height == 0 {
            return Err(RenderError::InvalidOptions(format!("image size {}x{} has a zero side", opts.width, opts.height)));
        }
        let Gpu { instance, adapter, device, queue } = gpu.clone();
        let limits = adapter.limits();
        let max_dim = limits.max_texture_dimension_2d;
        if opts.width > max_dim || opts.height > max_dim {
            return Err(RenderError::SizeTooLarge {
                width: opts.width,
                height: opts.height,
                limit: format!("max_texture_dimension_2d = {max_dim}"),
            });
        }
        let padded_bpr = (opts.width * 4).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let readback_size = padded_bpr as u64 * opts.height as u64;
        if readback_size > limits.max_buffer_size {
            return Err(RenderError::SizeTooLarge {
                width: opts.width,
                height: opts.height,
                limit: format!("max_buffer_size = {} bytes (read-back needs {readback_size})", limits.max_buffer_size),
            });
        }
        let samples = aa.samples();
        if samples > 1 {
            let f = adapter.get_texture_format_features(COLOR_FORMAT).flags;
            let d = adapter.get_texture_format_features(DEPTH_FORMAT).flags;
            if !f.sample_count_supported(samples) || !d.sample_count_supported(samples) {
                return Err(RenderError::InvalidOptions(format!("adapter does not support {samples}x MSAA")));
            }
        }

        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("renders shader"),
            source: wgpu::ShaderSource::Wgsl(include_str!("shader.wgsl").into()),
        });
        let uniforms = make_buffer(
            &device,
            "globals",
            std::mem::size_of::<Globals>() as u64,
            wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        );
        let bgl = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("globals"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("globals"),
            layout: &bgl,
            entries: &[wgpu::BindGroupEntry { binding: 0, resource: uniforms.as_entire_binding() }],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("renders"),
            bind_group_layouts: &[Some(&bgl)],
            immediate_size: 0,
        });
        let attrs = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x4];
        let vbl = [Some(wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<Vertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &attrs,
        })];
        // Shadows: dst·(1 − α) on colour, destination alpha kept.
        let darken = wgpu::BlendState {
            color: wgpu::BlendComponent {
                src_factor: wgpu::BlendFactor::Zero,
                dst_factor: wgpu::BlendFactor::OneMinusSrcAlpha,
                operation: wgpu::BlendOperation::Add,
            },
            alpha: wgpu::BlendComponent {
                src_factor: wgpu::BlendFactor::Zero,
                dst_factor: wgpu::BlendFactor::One,
                operation: wgpu::BlendOperation::Add,
            },
        };
        let make_pipeline = |label: &str, vs: &str, fs: &str, cull: Option<wgpu::Face>, depth_write: bool, compare: wgpu::CompareFunction, blend: wgpu::BlendState| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&layout),
                vertex: wgpu::VertexState {
                    module: &shader,
                    entry_point: Some(vs),
                    compilation_options: Default::default(),
                    buffers: &vbl,
                },
                primitive: wgpu::PrimitiveState {
                    topology: wgpu::PrimitiveTopology::TriangleList,
                    front_face: wgpu::FrontFace::Ccw,
                    cull_mode: cull,
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(depth_write),
                    depth_compare: Some(compare),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: wgpu::MultisampleState { count: samples, ..Default::default() },
                fragment: Some(wgpu::FragmentState {
                    module: &shader,
                    entry_point: Some(fs),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState { format: COLOR_FORMAT, blend: Some(blend), write_mask: wgpu::ColorWrites::ALL })],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let back = Some(wgpu::Face::Back);
        use wgpu::CompareFunction::{Always, Less, LessEqual};
        let solid_pipeline = make_pipeline("solid", "vs_solid", "fs_solid", back, true, Less, wgpu::BlendState::REPLACE);
        let shadow_pipeline = make_pipeline("shadow", "vs_shadow", "fs_shadow", None, false, LessEqual, darken);
        let ghost_pipeline = make_pipeline("ghost", "vs_ghost", "fs_ghost", back, false, LessEqual, wgpu::BlendState::ALPHA_BLENDING);
        let overlay_pipeline = make_pipeline("overlay", "vs_solid", "fs_solid", back, false, Always, wgpu::BlendState::REPLACE);

        let targets = Targets::new(&device, opts.width, opts.height, samples);
        let slots = [0, 1].map(|_| {
            make_buffer(&device, "readback", readback_size, wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST)
        });

        Ok(Renderer {
            _instance: instance,
            adapter,
            device,
            queue,
            solid_pipeline,
            shadow_pipeline,
            ghost_pipeline,
            overlay_pipeline,
            bind_group,
            uniforms,
            targets,
            samples,
            slots,
            in_flight: None,
            next_index: 0,
            vertex_buf: None,
            index_buf: None,
            frame: FrameMesh::default(),
            opts,
            aa,
            triangles: 0,
        })
    }

    /// Adapter name, backend and device type, e.g. `"llvmpipe (LLVM 15.0.6, 256 bits) (Vulkan, Cpu)"`.
    pub fn adapter_summary(&self) -> String {
        let i = self.adapter.get_info();
        format!("{} ({:?}, {:?})", i.name, i.backend, i.device_type)
    }

    /// The anti-aliasing method of this renderer's frames.
    pub fn antialias(&self) -> Antialias {
        self.aa
    }

    /// The options this renderer was created with.
    pub fn options(&self) -> &RendererOptions {
        &self.opts
    }

    /// Image size (width, height) in px.
    pub fn size(&self) -> (u32, u32) {
        (self.opts.width, self.opts.height)
    }

    /// Number of triangles tessellated for the last rendered frame.
    pub fn last_triangle_count(&self) -> usize {
        self.triangles
    }

    /// Renders `list` seen by `camera` and reads the frame back as an sRGB
    /// RGBA8 image (`width`×`height`, row 0 at the top), with the list's
    /// [`Label`](crate::Label)s composited on top. Solids are drawn first,
    /// then ghosts in list order. The depth range is fitted to the list's
    /// bounding sphere, so nothing in the list is clipped by near/far planes
    /// (except what lies behind a perspective camera). Blocks until the
    /// frame is read back; see [`Renderer::render_pipelined`] for overlap.
    /// A frame left in flight by `render_pipelined` stays in flight.
    pub fn render(&mut self, list: &DrawList, camera: &Camera) -> Result<RgbaImage, RenderError> {
        crate::stats::timed(crate::stats::Work::Render, || {
            let slot = self.free_slot();
            let f = self.submit(list, camera, slot, u64::MAX)?;
            Ok(self.read(f)?.into_image())
        })
    }

    /// Pipelined rendering: submits `list` seen by `camera` as frame number
    /// `self.frames_submitted()` and returns immediately with the *previous*
    /// pipelined frame (if any), read back once the GPU finished it — so the
    /// read-back (and, with [`FrameSink`](crate::FrameSink), encoding) of
    /// frame N overlaps with rendering frame N+1. At most one frame stays in
    /// flight between calls; [`Renderer::flush`] retrieves it.
    pub fn render_pipelined(&mut self, list: &DrawList, camera: &Camera) -> Result<Option<Frame>, RenderError> {
        crate::stats::timed(crate::stats::Work::Render, || {
            let slot = self.free_slot();
            let index = self.next_index;
            self.next_index += 1;
            let f = self.submit(list, camera, slot, index)?;
            let prev = self.in_flight.replace(f);
            prev.map(|p| self.read(p)).transpose()
        })
    }

    /// The frame still in flight from [`Renderer::render_pipelined`], read
    /// back (`None` when there is none).
    pub fn flush(&mut self) -> Result<Option<Frame>, RenderError> {
        self.in_flight.take().map(|p| self.read(p)).transpose()
    }

    /// Number of frames submitted through [`Renderer::render_pipelined`] so far.
    pub fn frames_submitted(&self) -> u64 {
        self.next_index
    }

    fn free_slot(&self) -> usize {
        match &self.in_flight {
            Some(f) => 1 - f.slot,
            None => 0,
        }
    }

    fn submit(&mut self, list: &DrawList, camera: &Camera, slot: usize, index: u64) -> Result<InFlight, RenderError> {
        let (w, h) = (self.opts.width, self.opts.height);
        self.frame.build(list, &Lod { camera, height_px: h });
        let mesh = &self.frame.mesh;
        self.triangles = mesh.indices.len() / 3;

        let scope_oom = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let scope_val = self.device.push_error_scope(wgpu::ErrorFilter::Validation);

        // Geometry upload (buffers grow to the next power of two and are reused).
        let vbytes: &[u8] = bytemuck::cast_slice(&mesh.vertices);
        let ibytes: &[u8] = bytemuck::cast_slice(&mesh.indices);
        for (buf, bytes, usage, label) in [
            (&mut self.vertex_buf, vbytes, wgpu::BufferUsages::VERTEX, "vertices"),
            (&mut self.index_buf, ibytes, wgpu::BufferUsages::INDEX, "indices"),
        ] {
            let need = (bytes.len() as u64).max(1024).next_power_of_two();
            if buf.as_ref().is_none_or(|b| b.size() < bytes.len() as u64) {
                *buf = Some(make_buffer(&self.device, label, need, usage | wgpu::BufferUsages::COPY_DST));
            }
            if !bytes.is_empty() {
                self.queue.write_buffer(buf.as_ref().unwrap(), 0, bytes);
            }
        }

        // Camera, depth range and lights.
        let basis = camera.basis();
        let (near, far, ghost_offset) = match list.bounding_sphere() {
            Some((c, r)) => {
                let dc = camera.to_view(&c).z;
                let hh = camera.half_height_at(dc);
                let margin = r * 0.01 + 1e-3 * hh + 1e-6;
                let far = dc + r + margin;
                let near = if camera.is_perspective() { (dc - r - margin).max(far * 1e-5).max(nearest_depth(mesh, camera)) } else { dc - r - margin };
                (near, far.max(near + 1e-6), 1e-3 * hh)
            }
            None => (0.1, 100.0, 0.0),
        };
        let vp_full = camera.view_proj(w, h, near, far);
        // Render only the part of the frame the geometry can touch.
        let rect = screen_rect(mesh, &vp_full, w, h);
        if (self.targets.width, self.targets.height) != (rect.width, rect.height) {
            self.targets = Targets::new(&self.device, rect.width, rect.height, self.samples);
        }
        let vp = (rect_transform(&rect, w, h) * vp_full).cast::<f32>();
        let back = -basis.forward;
        let dir = |x: f64, y: f64, z: f64| (basis.right * x + basis.up * y + back * z).normalize().cast::<f32>();
        let (key, fill) = (dir(-0.35, 0.55, 0.75), dir(0.6, -0.25, 0.5));
        let globals = Globals {
            view_proj: vp.into(),
            eye: [
                camera.eye.x as f32,
                camera.eye.y as f32,
                camera.eye.z as f32,
                if camera.is_perspective() { 1.0 } else { 0.0 },
            ],
            forward: [basis.forward.x as f32, basis.forward.y as f32, basis.forward.z as f32, ghost_offset as f32],
            key: [key.x, key.y, key.z, 0.70],
            fill: [fill.x, fill.y, fill.z, 0.25],
            params: [0.22, 0.18, 48.0, 0.0],
        };
        self.queue.write_buffer(&self.uniforms, 0, bytemuck::bytes_of(&globals));

        // The target holds sRGB-encoded values (see COLOR_FORMAT).
        let bg = self.opts.background;
        let clear = wgpu::Color { r: bg.r as f64, g: bg.g as f64, b: bg.b as f64, a: bg.a.clamp(0.0, 1.0) as f64 };
        let mut enc = self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("frame") });
        {
            let t = &self.targets;
            let (view, resolve_target) = match &t.msaa_view {
                Some(m) => (m, Some(&t.resolve_view)),
                None => (&t.resolve_view, None),
            };
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("frame"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view,
                    depth_slice: None,
                    resolve_target,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(clear),
                        store: if t.msaa_view.is_some() { wgpu::StoreOp::Discard } else { wgpu::StoreOp::Store },
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &t.depth_view,
                    depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Discard }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            let total = mesh.indices.len() as u32;
            let (solid, shadow_end, ghost_end) = (self.frame.solid_indices, self.frame.shadow_end, self.frame.ghost_end);
            if total > 0 {
                pass.set_bind_group(0, &self.bind_group, &[]);
                pass.set_vertex_buffer(0, self.vertex_buf.as_ref().unwrap().slice(..));
                pass.set_index_buffer(self.index_buf.as_ref().unwrap().slice(..), wgpu::IndexFormat::Uint32);
                for (pipeline, range) in
                    [(&self.solid_pipeline, 0..solid), (&self.shadow_pipeline, solid..shadow_end), (&self.ghost_pipeline, shadow_end..ghost_end), (&self.overlay_pipeline, ghost_end..total)]
                {
                    if !range.is_empty() {
                        pass.set_pipeline(pipeline);
                        pass.draw_indexed(range, 0, 0..1);
                    }
                }
            }
        }
        enc.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &self.targets.resolve_tex,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.slots[slot],
                layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(self.targets.padded_bpr), rows_per_image: Some(rect.height) },
            },
            wgpu::Extent3d { width: rect.width, height: rect.height, depth_or_array_layers: 1 },
        );
        let submission = self.queue.submit(Some(enc.finish()));
        let val_err = pollster::block_on(scope_val.pop());
        let oom_err = pollster::block_on(scope_oom.pop());
        if let Some(e) = val_err.or(oom_err) {
            return Err(RenderError::Device(e.to_string()));
        }
        let (tx, rx) = std::sync::mpsc::channel();
        self.slots[slot].slice(..).map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        Ok(InFlight {
            slot,
            rect,
            padded_bpr: self.targets.padded_bpr,
            submission,
            rx,
            labels: crate::text::place_labels(&list.labels, camera, w, h),
            bars: list.color_bars.clone(),
            index,
            post_aa: self.aa == Antialias::CpuFxaa,
        })

    }

    fn read(&mut self, f: InFlight) -> Result<Frame, RenderError> {
        let (w, h) = (self.opts.width, self.opts.height);
        self.device
            .poll(wgpu::PollType::Wait { submission_index: Some(f.submission), timeout: None })
            .map_err(|e| RenderError::Readback(e.to_string()))?;
        let buf = &self.slots[f.slot];
        // The device is shared by the renderers of every thread: another
        // thread's poll may have taken this map's completion and be about to
        // run its callback, so wait for the callback (polling again) rather
        // than expect it right after our own poll.
        let started = std::time::Instant::now();
        loop {
            match f.rx.recv_timeout(std::time::Duration::from_millis(2)) {
                Ok(Ok(())) => break,
                Ok(Err(e)) => return Err(RenderError::Readback(e.to_string())),
                Err(std::sync::mpsc::RecvTimeoutError::Timeout) if started.elapsed() < MAP_TIMEOUT => {
                    self.device.poll(wgpu::PollType::Poll).map_err(|e| RenderError::Readback(e.to_string()))?;
                }
                Err(_) => return Err(RenderError::Readback(format!("buffer map did not complete in {} s", MAP_TIMEOUT.as_secs()))),
            }
        }
        let row = (w * 4) as usize;
        let r = f.rect;
        let out = {
            let slice = buf.slice(..);
            let data = slice.get_mapped_range().map_err(|e| RenderError::Readback(e.to_string()))?;
            let bpr = f.padded_bpr as usize;
            if r.width == w && r.height == h && bpr == row {
                data[..row * h as usize].to_vec()
            } else {
                // The background around the rendered rect, as the clear
                // colour's bytes (see COLOR_FORMAT; f32 to unorm8 rounds to
                // nearest, ties to even, as the rasterisers' clear), then
                // the rect's rows.
                let bg = self.opts.background;
                let byte = |v: f32| (v.clamp(0.0, 1.0) * 255.0).round_ties_even() as u8;
                let px = [byte(bg.r), byte(bg.g), byte(bg.b), byte(bg.a)];
                let mut out = px.repeat((w * h) as usize);
                let rrow = (r.width * 4) as usize;
                for y in 0..r.height as usize {
                    let dst = ((r.y as usize + y) * w as usize + r.x as usize) * 4;
                    out[dst..dst + rrow].copy_from_slice(&data[y * bpr..y * bpr + rrow]);
                }
                out
            }
        };
        buf.unmap();
        let image = RgbaImage::from_raw(w, h, out).ok_or_else(|| RenderError::Readback("image buffer size mismatch".into()))?;
        Ok(Frame { image, labels: f.labels, bars: f.bars, index: f.index, post_aa: f.post_aa })
    }
}

/// The longest wait for a frame's read-back buffer to map after its
/// submission completed.
const MAP_TIMEOUT: std::time::Duration = std::time::Duration::from_secs(30);

/// A frame submitted to the GPU, not yet read back.
struct InFlight {
    slot: usize,
    /// The part of the frame rendered; the rest is background.
    rect: ScreenRect,
    padded_bpr: u32,
    submission: wgpu::SubmissionIndex,
    rx: std::sync::mpsc::Receiver<Result<(), wgpu::BufferAsyncError>>,
    labels: Vec<PlacedLabel>,
    bars: Vec<crate::scene::ColorBar>,
    index: u64,
    post_aa: bool,
}

/// A rendered, read-back frame whose text labels are not drawn yet (so that
/// the compositing can run on another thread); [`Frame::into_image`] draws them.
pub struct Frame {
    image: RgbaImage,
    labels: Vec<PlacedLabel>,
    bars: Vec<crate::scene::ColorBar>,
    index: u64,
    /// The CPU anti-aliasing pass is still to be applied (in `into_image`).
    post_aa: bool,
}

impl Frame {
    /// Frame number (0, 1, … in [`Renderer::render_pipelined`] order).
    pub fn index(&self) -> u64 {
        self.index
    }

    /// The rendered pixels without labels (and, on a software rasteriser,
    /// before the CPU anti-aliasing pass that [`Frame::into_image`] applies).
    pub fn raw_image(&self) -> &RgbaImage {
        &self.image
    }

    /// The final image: rendered pixels with the labels composited.
    pub fn into_image(self) -> RgbaImage {
        let mut img = self.image;
        if self.post_aa {
            crate::aa::fxaa(&mut img);
        }
        crate::text::draw_color_bars(&mut img, &self.bars);
        draw_placed(&mut img, &self.labels);
        img
    }
}
