//! Scene description: colours, materials, shapes and the draw list.

use nalgebra::{Isometry3, Point3, Vector3};

/// RGBA colour. `r`, `g`, `b` are **sRGB-encoded** components in `0..=1`
/// (what a colour picker shows); `a` is opacity in `0..=1` (used for the
/// background and for [`Style::Ghost`] items; solids are always opaque).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Color {
    /// Red, sRGB-encoded, `0..=1`.
    pub r: f32,
    /// Green, sRGB-encoded, `0..=1`.
    pub g: f32,
    /// Blue, sRGB-encoded, `0..=1`.
    pub b: f32,
    /// Opacity, `0..=1` (1 = opaque).
    pub a: f32,
}

impl Color {
    /// Opaque white.
    pub const WHITE: Color = Color::rgb(1.0, 1.0, 1.0);
    /// Opaque black.
    pub const BLACK: Color = Color::rgb(0.0, 0.0, 0.0);
    /// Fully transparent (black with alpha 0), e.g. for a transparent background.
    pub const TRANSPARENT: Color = Color::rgba(0.0, 0.0, 0.0, 0.0);
    /// Mid grey (sRGB 0.5).
    pub const GREY: Color = Color::rgb(0.5, 0.5, 0.5);
    /// Light grey, e.g. for a base block.
    pub const LIGHT_GREY: Color = Color::rgb(0.75, 0.75, 0.75);
    /// Dark grey, e.g. for joints.
    pub const DARK_GREY: Color = Color::rgb(0.25, 0.25, 0.25);
    /// Pure red (x axes of frame triads).
    pub const RED: Color = Color::rgb(0.85, 0.1, 0.1);
    /// Pure green (y axes of frame triads).
    pub const GREEN: Color = Color::rgb(0.1, 0.65, 0.1);
    /// Pure blue (z axes of frame triads).
    pub const BLUE: Color = Color::rgb(0.1, 0.25, 0.9);
    /// Orange.
    pub const ORANGE: Color = Color::rgb(1.0, 0.55, 0.1);

    /// Opaque colour from sRGB components in `0..=1`.
    pub const fn rgb(r: f32, g: f32, b: f32) -> Color {
        Color { r, g, b, a: 1.0 }
    }

    /// Colour from sRGB components and opacity, all in `0..=1`.
    pub const fn rgba(r: f32, g: f32, b: f32, a: f32) -> Color {
        Color { r, g, b, a }
    }

    /// Opaque colour from 8-bit sRGB components (e.g. `0x1f, 0x77, 0xb4`).
    pub fn rgb8(r: u8, g: u8, b: u8) -> Color {
        Color::rgb(r as f32 / 255.0, g as f32 / 255.0, b as f32 / 255.0)
    }

    /// The same colour with opacity `a`.
    pub const fn with_alpha(self, a: f32) -> Color {
        Color { a, ..self }
    }

    /// Linear-light RGB plus alpha (sRGB transfer function removed), as used by the shader.
    pub fn to_linear(self) -> [f32; 4] {
        [srgb_to_linear(self.r), srgb_to_linear(self.g), srgb_to_linear(self.b), self.a.clamp(0.0, 1.0)]
    }

    /// 8-bit sRGB RGBA (what a rendered pixel of exactly this colour reads as).
    pub fn to_rgba8(self) -> [u8; 4] {
        let q = |v: f32| (v.clamp(0.0, 1.0) * 255.0 + 0.5) as u8;
        [q(self.r), q(self.g), q(self.b), q(self.a)]
    }
}

impl Default for Color {
    /// Opaque white.
    fn default() -> Self {
        Color::WHITE
    }
}

/// sRGB-encoded component (0..=1) to linear light.
pub(crate) fn srgb_to_linear(c: f32) -> f32 {
    let c = c.clamp(0.0, 1.0);
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// How an item is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Style {
    /// Opaque, lit solid (colour alpha is ignored).
    Solid,
    /// Translucent overlay: drawn after all solids, depth-tested against them
    /// but not writing depth, alpha-blended, with a darker fresnel rim at the
    /// silhouette. Opacity is the colour's alpha, capped at
    /// [`Style::GHOST_MAX_ALPHA`] so a ghost never hides what lies behind it;
    /// a ghost coincident with a solid is nudged ~0.1 % of the view height
    /// towards the camera so it shows on top instead of z-fighting.
    Ghost,
}

impl Style {
    /// Largest base opacity a [`Style::Ghost`] item is drawn with (the rim may
    /// reach up to 0.8 at grazing angles).
    pub const GHOST_MAX_ALPHA: f32 = 0.6;
}

/// Colour plus style of one item.
#[derive(Clone, Copy, Debug)]
pub struct Material {
    /// Surface colour (sRGB, alpha used only by ghosts).
    pub color: Color,
    /// Solid or ghost.
    pub style: Style,
}

impl Material {
    /// An opaque solid of colour `color`.
    pub const fn solid(color: Color) -> Material {
        Material { color, style: Style::Solid }
    }

    /// A translucent ghost of colour `color`; if `color.a` is 1 (opaque) an
    /// opacity of 0.35 is used instead, otherwise `color.a` (capped at
    /// [`Style::GHOST_MAX_ALPHA`]).
    pub fn ghost(color: Color) -> Material {
        let a = if color.a >= 1.0 { 0.35 } else { color.a };
        Material { color: color.with_alpha(a), style: Style::Ghost }
    }
}

/// A primitive solid, in world coordinates (metres).
#[derive(Clone, Debug)]
pub enum Shape {
    /// Segment `a`→`b` swept by a ball of `radius`: a cylinder with hemispherical
    /// ends (links). `a == b` gives a sphere.
    Capsule {
        /// One end of the axis segment (centre of one hemisphere), m.
        a: Point3<f64>,
        /// Other end of the axis segment, m.
        b: Point3<f64>,
        /// Radius, m.
        radius: f64,
    },
    /// Cylinder with flat caps at `a` and `b` (joint discs: a short cylinder
    /// along the joint axis).
    Cylinder {
        /// Centre of one cap, m.
        a: Point3<f64>,
        /// Centre of the other cap, m.
        b: Point3<f64>,
        /// Radius, m.
        radius: f64,
    },
    /// Box with the given half extents along the local x, y, z axes of `pose`
    /// (pose = box frame in the world frame; its origin is the box centre).
    Cuboid {
        /// Box frame in the world frame.
        pose: Isometry3<f64>,
        /// Half side lengths along the box's own x, y, z axes, m.
        half_extents: Vector3<f64>,
    },
    /// Right circular cone with a flat base disc centred at `base` and its tip
    /// at `apex` (arrow heads).
    Cone {
        /// Centre of the base disc, m.
        base: Point3<f64>,
        /// Tip, m.
        apex: Point3<f64>,
        /// Base radius, m.
        radius: f64,
    },
    /// Ball.
    Sphere {
        /// Centre, m.
        center: Point3<f64>,
        /// Radius, m.
        radius: f64,
    },
}

impl Shape {
    /// Bounding sphere (centre, radius) in world coordinates, m.
    pub fn bounding_sphere(&self) -> (Point3<f64>, f64) {
        match self {
            Shape::Capsule { a, b, radius } | Shape::Cylinder { a, b, radius } => {
                (nalgebra::center(a, b), (b - a).norm() * 0.5 + radius.abs())
            }
            Shape::Cuboid { pose, half_extents } => {
                (Point3::from(pose.translation.vector), half_extents.abs().norm())
            }
            Shape::Cone { base, apex, radius } => {
                (nalgebra::center(base, apex), (apex - base).norm() * 0.5 + radius.abs())
            }
            Shape::Sphere { center, radius } => (*center, radius.abs()),
        }
    }
}

/// One shape with its material.
#[derive(Clone, Debug)]
pub struct DrawItem {
    /// Geometry, world frame.
    pub shape: Shape,
    /// Colour and style.
    pub material: Material,
}

/// Everything to draw in one frame, in order (order only matters among ghosts,
/// which are blended in list order).
#[derive(Clone, Debug, Default)]
pub struct DrawList {
    /// The items.
    pub items: Vec<DrawItem>,
}

impl DrawList {
    /// An empty list.
    pub fn new() -> DrawList {
        DrawList::default()
    }

    /// Removes all items (keeps the allocation).
    pub fn clear(&mut self) {
        self.items.clear();
    }

    /// Number of items.
    pub fn len(&self) -> usize {
        self.items.len()
    }

    /// True when there is nothing to draw.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    /// Appends `shape` drawn with `material`.
    pub fn push(&mut self, shape: Shape, material: Material) -> &mut Self {
        self.items.push(DrawItem { shape, material });
        self
    }

    /// Appends a capsule `a`→`b` of `radius` (m).
    pub fn capsule(&mut self, a: Point3<f64>, b: Point3<f64>, radius: f64, material: Material) -> &mut Self {
        self.push(Shape::Capsule { a, b, radius }, material)
    }

    /// Appends a flat-capped cylinder `a`→`b` of `radius` (m).
    pub fn cylinder(&mut self, a: Point3<f64>, b: Point3<f64>, radius: f64, material: Material) -> &mut Self {
        self.push(Shape::Cylinder { a, b, radius }, material)
    }

    /// Appends a box with frame `pose` and `half_extents` (m).
    pub fn cuboid(&mut self, pose: Isometry3<f64>, half_extents: Vector3<f64>, material: Material) -> &mut Self {
        self.push(Shape::Cuboid { pose, half_extents }, material)
    }

    /// Appends a sphere at `center` of `radius` (m).
    pub fn sphere(&mut self, center: Point3<f64>, radius: f64, material: Material) -> &mut Self {
        self.push(Shape::Sphere { center, radius }, material)
    }

    /// Appends a cone with base disc at `base`, tip at `apex`, base `radius` (m).
    pub fn cone(&mut self, base: Point3<f64>, apex: Point3<f64>, radius: f64, material: Material) -> &mut Self {
        self.push(Shape::Cone { base, apex, radius }, material)
    }

    /// Appends an arrow from `from` to `to` (tip at `to`): a cylinder shaft of
    /// `radius` and a cone head of radius `2.5 * radius` and length
    /// `min(7 * radius, 0.4 * |to - from|)` (m). Force arrows, frame axes.
    /// Zero-length arrows add nothing.
    pub fn arrow(&mut self, from: Point3<f64>, to: Point3<f64>, radius: f64, material: Material) -> &mut Self {
        let d = to - from;
        let len = d.norm();
        if !(len > 1e-12 && len.is_finite()) {
            return self;
        }
        let head = (7.0 * radius.abs()).min(0.4 * len);
        let neck = to - d * (head / len);
        self.cylinder(from, neck, radius, material);
        self.cone(neck, to, 2.5 * radius.abs(), material)
    }

    /// Appends a frame triad for frame `pose` (frame in world): arrows of
    /// `length` along its x (red), y (green) and z (blue) axes, shaft radius
    /// `radius` (m), drawn with `style`.
    pub fn triad(&mut self, pose: &Isometry3<f64>, length: f64, radius: f64, style: Style) -> &mut Self {
        let o = Point3::from(pose.translation.vector);
        let rot = pose.rotation.to_rotation_matrix();
        for (i, c) in [Color::RED, Color::GREEN, Color::BLUE].into_iter().enumerate() {
            let axis = rot.matrix().column(i).into_owned();
            let material = match style {
                Style::Solid => Material::solid(c),
                Style::Ghost => Material::ghost(c),
            };
            self.arrow(o, o + axis * length, radius, material);
        }
        self
    }

    /// Appends all items of `other`.
    pub fn extend_from(&mut self, other: &DrawList) -> &mut Self {
        self.items.extend_from_slice(&other.items);
        self
    }

    /// Bounding sphere (centre, radius) of all items, or `None` when empty.
    pub fn bounding_sphere(&self) -> Option<(Point3<f64>, f64)> {
        let mut lo = Vector3::repeat(f64::INFINITY);
        let mut hi = Vector3::repeat(f64::NEG_INFINITY);
        for it in &self.items {
            let (c, r) = it.shape.bounding_sphere();
            if !(c.coords.iter().all(|v| v.is_finite()) && r.is_finite()) {
                continue;
            }
            lo = lo.inf(&(c.coords - Vector3::repeat(r)));
            hi = hi.sup(&(c.coords + Vector3::repeat(r)));
        }
        if lo.x > hi.x {
            return None;
        }
        let c = (lo + hi) * 0.5;
        Some((Point3::from(c), (hi - lo).norm() * 0.5))
    }
}
