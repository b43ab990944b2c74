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

    /// The mechlab palette (Tableau-10 order: blue, orange, green, red, purple,
    /// brown, pink, grey, olive, cyan), shared by frames and plots so that
    /// "controller 2" or "link 2" has the same colour everywhere.
    pub const PALETTE: [Color; 10] = [
        Color::rgb(0x1f as f32 / 255.0, 0x77 as f32 / 255.0, 0xb4 as f32 / 255.0),
        Color::rgb(0xff as f32 / 255.0, 0x7f as f32 / 255.0, 0x0e as f32 / 255.0),
        Color::rgb(0x2c as f32 / 255.0, 0xa0 as f32 / 255.0, 0x2c as f32 / 255.0),
        Color::rgb(0xd6 as f32 / 255.0, 0x27 as f32 / 255.0, 0x28 as f32 / 255.0),
        Color::rgb(0x94 as f32 / 255.0, 0x67 as f32 / 255.0, 0xbd as f32 / 255.0),
        Color::rgb(0x8c as f32 / 255.0, 0x56 as f32 / 255.0, 0x4b as f32 / 255.0),
        Color::rgb(0xe3 as f32 / 255.0, 0x77 as f32 / 255.0, 0xc2 as f32 / 255.0),
        Color::rgb(0x7f as f32 / 255.0, 0x7f as f32 / 255.0, 0x7f as f32 / 255.0),
        Color::rgb(0xbc as f32 / 255.0, 0xbd as f32 / 255.0, 0x22 as f32 / 255.0),
        Color::rgb(0x17 as f32 / 255.0, 0xbe as f32 / 255.0, 0xcf as f32 / 255.0),
    ];

    /// Colour `i` of [`Color::PALETTE`] (wrapping around).
    pub const fn palette(i: usize) -> Color {
        Color::PALETTE[i % Color::PALETTE.len()]
    }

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

    /// The same hue at half the sRGB brightness (a reference line over a
    /// curve of the colour itself stays visible).
    pub const fn darker(self) -> Color {
        Color { r: 0.5 * self.r, g: 0.5 * self.g, b: 0.5 * self.b, a: self.a }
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
    /// Annotation on top: lit and opaque like a solid, but drawn last and
    /// without depth test, so nothing of the drawing hides it (a force
    /// arrow inside a tool, a frame behind a link).
    Overlay,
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
    /// Solid, ghost or overlay.
    pub style: Style,
}

impl Material {
    /// An opaque solid of colour `color`.
    pub const fn solid(color: Color) -> Material {
        Material { color, style: Style::Solid }
    }

    /// An opaque annotation of colour `color` drawn over everything ([`Style::Overlay`]).
    pub const fn overlay(color: Color) -> Material {
        Material { color, style: Style::Overlay }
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
    /// Polyline with width (trails, wires): a smooth tube of `radius` through
    /// `points` (world frame, m) with round ends. Fewer than two distinct
    /// points draw nothing (one point: a ball). Points within a tenth of a
    /// pixel of the line through their neighbours are not tessellated (the
    /// tube follows the drawn curve to 0.1 px with far fewer triangles).
    Polyline {
        /// Vertices in order, m.
        points: Vec<Point3<f64>>,
        /// Tube radius (half the line width), m.
        radius: f64,
    },
    /// Triangle mesh in world coordinates (e.g. parry's `to_trimesh` output
    /// transformed to the world frame), flat-shaded. Triangles are
    /// double-sided, so the winding does not matter.
    TriMesh {
        /// Vertex positions, m.
        vertices: Vec<Point3<f64>>,
        /// Triangles as indices into `vertices` (out-of-range ones are skipped).
        indices: Vec<[u32; 3]>,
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
            Shape::Polyline { points, radius } => {
                let b = Bounds::of_points(points.iter());
                (b.center(), b.radius() + radius.abs())
            }
            Shape::TriMesh { vertices, .. } => {
                let b = Bounds::of_points(vertices.iter());
                (b.center(), b.radius())
            }
        }
    }
}

/// Axis-aligned bounding box in the world frame (m). An empty box has
/// `min > max` (see [`Bounds::EMPTY`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    /// Smallest x, y, z, m.
    pub min: Point3<f64>,
    /// Largest x, y, z, m.
    pub max: Point3<f64>,
}

impl Bounds {
    /// The empty box (grows from nothing under [`Bounds::include`]).
    pub const EMPTY: Bounds = Bounds {
        min: Point3::new(f64::INFINITY, f64::INFINITY, f64::INFINITY),
        max: Point3::new(f64::NEG_INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY),
    };

    /// Box with corners `min` and `max` (m).
    pub fn new(min: Point3<f64>, max: Point3<f64>) -> Bounds {
        Bounds { min, max }
    }

    /// Smallest box holding all finite `points` (empty if none).
    pub fn of_points<'a>(points: impl IntoIterator<Item = &'a Point3<f64>>) -> Bounds {
        let mut b = Bounds::EMPTY;
        for p in points {
            b.include(p);
        }
        b
    }

    /// Grows the box to hold point `p` (non-finite points are ignored).
    pub fn include(&mut self, p: &Point3<f64>) {
        if p.coords.iter().all(|v| v.is_finite()) {
            self.min = self.min.inf(p);
            self.max = self.max.sup(p);
        }
    }

    /// Grows the box to hold the ball of `radius` around `c`.
    pub fn include_ball(&mut self, c: &Point3<f64>, radius: f64) {
        if c.coords.iter().all(|v| v.is_finite()) && radius.is_finite() {
            let r = Vector3::repeat(radius.abs());
            self.min = self.min.inf(&(c - r));
            self.max = self.max.sup(&(c + r));
        }
    }

    /// Union of two boxes.
    pub fn union(&self, o: &Bounds) -> Bounds {
        Bounds { min: self.min.inf(&o.min), max: self.max.sup(&o.max) }
    }

    /// True when the box holds no point.
    pub fn is_empty(&self) -> bool {
        !(self.min.x <= self.max.x && self.min.y <= self.max.y && self.min.z <= self.max.z)
    }

    /// Centre, m (origin when empty).
    pub fn center(&self) -> Point3<f64> {
        if self.is_empty() { Point3::origin() } else { nalgebra::center(&self.min, &self.max) }
    }

    /// Half the diagonal, m (0 when empty).
    pub fn radius(&self) -> f64 {
        if self.is_empty() { 0.0 } else { (self.max - self.min).norm() * 0.5 }
    }

    /// The eight corners (min/max combinations).
    pub fn corners(&self) -> [Point3<f64>; 8] {
        let (a, b) = (self.min, self.max);
        std::array::from_fn(|i| {
            Point3::new(if i & 1 == 0 { a.x } else { b.x }, if i & 2 == 0 { a.y } else { b.y }, if i & 4 == 0 { a.z } else { b.z })
        })
    }
}

/// Where a [`Label`] is placed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LabelPos {
    /// Screen position in pixels (x right, y down, origin at the top-left
    /// image corner).
    Screen {
        /// x, px.
        x: f64,
        /// y, px.
        y: f64,
    },
    /// Position relative to the image size: `(fx * width, fy * height)` px
    /// plus `offset_px` (x right, y down) — e.g. `fx = 0.5, fy = 0` is the
    /// middle of the top edge whatever the image size.
    Relative {
        /// Fraction of the image width, `0..=1`.
        fx: f64,
        /// Fraction of the image height, `0..=1`.
        fy: f64,
        /// Extra offset, px.
        offset_px: (f64, f64),
    },
    /// World point (m), projected with the frame's camera; the label is then
    /// shifted by `offset_px` (x right, y down, px). Labels behind a
    /// perspective camera are not drawn.
    World {
        /// Anchor point, world frame, m.
        point: Point3<f64>,
        /// Screen offset from the projected point, px.
        offset_px: (f64, f64),
    },
}

/// Which point of the text's bounding box sits at the label position.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Anchor {
    /// Top-left corner.
    #[default]
    TopLeft,
    /// Middle of the top edge (titles).
    TopCenter,
    /// Top-right corner (time stamps).
    TopRight,
    /// Middle of the left edge (labels to the right of a point).
    CenterLeft,
    /// Centre.
    Center,
    /// Bottom-left corner.
    BottomLeft,
    /// Middle of the bottom edge.
    BottomCenter,
    /// Bottom-right corner.
    BottomRight,
}

impl Anchor {
    /// Fractions (fx, fy) of the box width/height from its top-left corner to the anchor.
    pub fn fractions(self) -> (f64, f64) {
        match self {
            Anchor::TopLeft => (0.0, 0.0),
            Anchor::TopCenter => (0.5, 0.0),
            Anchor::TopRight => (1.0, 0.0),
            Anchor::CenterLeft => (0.0, 0.5),
            Anchor::Center => (0.5, 0.5),
            Anchor::BottomLeft => (0.0, 1.0),
            Anchor::BottomCenter => (0.5, 1.0),
            Anchor::BottomRight => (1.0, 1.0),
        }
    }
}

/// Decimals of a time stamp for frames `period_s` seconds apart: the first
/// digit that the period changes, ⌈−log₁₀ period⌉, within 0..=3 (0.0667 s →
/// 2, 0.2 s → 1, 1 s → 0; a period that is not finite and > 0 gets 3).
pub fn stamp_decimals(period_s: f64) -> usize {
    if !(period_s.is_finite() && period_s > 0.0) {
        return 3;
    }
    // The 1e-9 keeps exact powers of ten (0.1 s → 1 decimal) from rounding up.
    (-period_s.log10() - 1e-9).ceil().clamp(0.0, 3.0) as usize
}

/// A text label drawn over the rendered frame (always on top, not depth
/// tested), with the bundled DejaVu Sans font.
#[derive(Clone, Debug, PartialEq)]
pub struct Label {
    /// The text (one line; `\n` starts a new line).
    pub text: String,
    /// Screen or world placement.
    pub pos: LabelPos,
    /// Which point of the text box sits at `pos`.
    pub anchor: Anchor,
    /// Font size (line height of the em box), px.
    pub size_px: f32,
    /// Text colour (sRGB, alpha = opacity).
    pub color: Color,
    /// Optional box behind the text (e.g. semi-transparent white for
    /// legibility over geometry), padded by `size_px / 5`.
    pub background: Option<Color>,
}

impl Label {
    /// Black label `text` of `size_px` at `pos`, top-left anchored, no box.
    pub fn new(text: impl Into<String>, pos: LabelPos, size_px: f32) -> Label {
        Label { text: text.into(), pos, anchor: Anchor::TopLeft, size_px, color: Color::BLACK, background: None }
    }

    /// The same label with anchor `anchor`.
    pub fn anchored(mut self, anchor: Anchor) -> Label {
        self.anchor = anchor;
        self
    }

    /// The same label in colour `color`.
    pub fn colored(mut self, color: Color) -> Label {
        self.color = color;
        self
    }

    /// The same label over a box of colour `bg`.
    pub fn with_background(mut self, bg: Color) -> Label {
        self.background = Some(bg);
        self
    }
}

/// The box behind frame time stamps: white at 85 % opacity, so the stamp
/// stays readable over whatever the camera puts in the corner.
pub const STAMP_BACKGROUND: Color = Color::rgba(1.0, 1.0, 1.0, 0.85);

/// One shape with its material.
#[derive(Clone, Debug)]
pub struct DrawItem {
    /// Geometry, world frame.
    pub shape: Shape,
    /// Colour and style.
    pub material: Material,
}

/// Soft ground shadow (issue 6 "Look"): every solid casts a soft blob onto
/// a plane, as under a large overhead light — the contact shadows that make
/// a robot stand on its floor. Capsules and cylinders cast a soft stadium
/// along their projected axis, spheres, cones and boxes a soft disc; the
/// blob widens and fades with the caster's height h above the plane
/// (half-width w = 1.5 r + h/2, opacity ∝ 1.5 r / w, flat over the inner
/// 25 % of w and smoothly falling to 0 at w). Polylines, triangle meshes,
/// ghosts and boxes whose top is at or below the blobs' lift (the floor
/// itself) cast none.
/// Casters thinner than a quarter of the thickest one cast none either.
/// Shadows darken what is drawn on the plane (multiplicatively, so
/// overlapping blobs deepen like real penumbrae) and never the casters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GroundShadow {
    /// The plane: its origin and z axis (the up normal), world frame.
    pub plane: Isometry3<f64>,
    /// Darkening under a caster touching the plane, `0..=1`.
    pub opacity: f32,
    /// Height above the plane the blobs are drawn at, m: above anything
    /// drawn on the plane ([`DrawList::floor_grid`] lines stand spacing/80 high).
    pub lift: f64,
}

impl GroundShadow {
    /// Half-width of the blob under a caster of radius r touching the plane, in r.
    const SPREAD: f64 = 1.5;
    /// Casters thinner than this fraction of the thickest one (triad axes,
    /// arrows, wires) cast no shadow: theirs would be invisible at this
    /// softness, and each blob is a blended fill of the floor.
    pub(crate) const THIN: f64 = 0.25;

    /// Where a caster point `p` of radius `r` lands: its projection on the
    /// plane (lifted by `lift`), the penumbra half-width and the opacity
    /// there; `None` when the point is so high its blob has faded out.
    pub(crate) fn footprint(&self, p: &Point3<f64>, r: f64) -> Option<(Point3<f64>, f64)> {
        self.blob(p, r).map(|(q, w, _)| (q, w))
    }

    /// [`GroundShadow::footprint`] with the blob's opacity.
    pub(crate) fn blob(&self, p: &Point3<f64>, r: f64) -> Option<(Point3<f64>, f64, f32)> {
        let n = self.plane.rotation * Vector3::z();
        let h = n.dot(&(p - Point3::from(self.plane.translation.vector))).max(0.0);
        let w = Self::SPREAD * r + 0.5 * h;
        let alpha = self.opacity * (Self::SPREAD * r / w.max(1e-12)) as f32;
        if !(alpha >= 0.01 && r > 0.0) {
            return None;
        }
        Some((p - n * (n.dot(&(p - Point3::from(self.plane.translation.vector))) - self.lift), w, alpha))
    }

    /// The blob a solid `shape` casts: the (projected) axis end points with
    /// their heights above the plane, and the caster's radius; `None` for
    /// shapes that cast no shadow.
    pub(crate) fn caster(&self, shape: &Shape) -> Option<(Point3<f64>, Point3<f64>, f64)> {
        let n = self.plane.rotation * Vector3::z();
        let height = |p: &Point3<f64>| n.dot(&(p - Point3::from(self.plane.translation.vector)));
        match shape {
            Shape::Capsule { a, b, radius } | Shape::Cylinder { a, b, radius } => Some((*a, *b, radius.abs())),
            Shape::Cone { base, apex, radius } => Some((*base, *apex, radius.abs() * 0.6)),
            Shape::Sphere { center, radius } => Some((*center, *center, radius.abs())),
            Shape::Cuboid { pose, half_extents } => {
                // Half-extent of the box along n; a box whose top is at or
                // below the shadow's lift is the floor (slab or grid line).
                let r = pose.rotation.to_rotation_matrix();
                let along_n = (0..3).map(|k| (r.matrix().column(k).dot(&n) * half_extents[k]).abs()).sum::<f64>();
                let c = Point3::from(pose.translation.vector);
                if height(&c) + along_n <= self.lift {
                    return None;
                }
                let across = (0..3).map(|k| half_extents[k].abs() * (1.0 - r.matrix().column(k).dot(&n).powi(2)).sqrt()).fold(0.0, f64::max);
                Some((c, c, across))
            }
            Shape::Polyline { .. } | Shape::TriMesh { .. } => None,
        }
    }
}

/// Everything to draw in one frame, in order (order only matters among ghosts,
/// which are blended in list order), plus text labels drawn on top.
#[derive(Clone, Debug, Default)]
pub struct DrawList {
    /// The items.
    pub items: Vec<DrawItem>,
    /// Text drawn over the image after rendering, in order.
    pub labels: Vec<Label>,
    /// Soft ground shadow of the solids, if any ([`DrawList::ground_shadow`]).
    pub shadow: Option<GroundShadow>,
    /// Colour scales drawn over the image before the labels ([`DrawList::color_bar`]).
    pub color_bars: Vec<ColorBar>,
}

/// The gradient of a colour scale drawn over a frame (its ticks and title
/// are ordinary [`Label`]s, added by [`DrawList::color_bar`]).
#[derive(Clone, Copy, Debug)]
pub struct ColorBar {
    /// The bar's box as fractions of the image size: left, top, right, bottom.
    pub rect: [f64; 4],
    /// Colour at s ∈ [0, 1] along the scale, s = 0 at the bottom.
    pub colormap: fn(f32) -> Color,
}

/// A sequential colour scale for values low → high, s ∈ [0, 1] (clamped):
/// dark blue, teal, orange, red — every step distinct on white and in
/// greyscale print (lightness rises to orange, then falls to red).
pub fn sequential_color(s: f32) -> Color {
    const STOPS: [(f32, f32, f32); 4] = [(0.13, 0.23, 0.60), (0.10, 0.60, 0.62), (0.97, 0.62, 0.12), (0.78, 0.10, 0.12)];
    let x = s.clamp(0.0, 1.0) * (STOPS.len() - 1) as f32;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - i as f32;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    Color::rgb(a.0 + f * (b.0 - a.0), a.1 + f * (b.1 - a.1), a.2 + f * (b.2 - a.2))
}

impl DrawList {
    /// An empty list.
    pub fn new() -> DrawList {
        DrawList::default()
    }

    /// Removes all items and labels and the shadow (keeps the allocations).
    pub fn clear(&mut self) {
        self.items.clear();
        self.labels.clear();
        self.shadow = None;
        self.color_bars.clear();
    }

    /// Number of items (labels not counted).
    pub fn len(&self) -> usize {
        self.items.len()
    }

    /// True when there are no items and no labels.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty() && self.labels.is_empty()
    }

    /// Appends a text label.
    pub fn label(&mut self, label: Label) -> &mut Self {
        self.labels.push(label);
        self
    }

    /// Appends a title: `text` at `size_px`, centred at the top of the image
    /// (`y = 0.6 * size_px` below the top edge).
    pub fn title(&mut self, text: impl Into<String>, size_px: f32) -> &mut Self {
        self.label(Label {
            text: text.into(),
            pos: LabelPos::Relative { fx: 0.5, fy: 0.0, offset_px: (0.0, 0.6 * size_px as f64) },
            anchor: Anchor::TopCenter,
            size_px,
            color: Color::BLACK,
            background: None,
        })
    }

    /// Appends a vertical colour bar at the right edge (middle half of the
    /// height) for values `min` (bottom) to `max` (top) in `colormap`, with a
    /// tick label `"{v} {unit}"` at each value of `ticks` within the range and
    /// `title` above it; text `size_px` high. The values are in the caller's
    /// units; nothing is drawn when `min < max` does not hold.
    #[allow(clippy::too_many_arguments)]
    pub fn color_bar(&mut self, title: &str, unit: &str, min: f64, max: f64, ticks: &[f64], colormap: fn(f32) -> Color, size_px: f32) -> &mut Self {
        if !(min < max && min.is_finite() && max.is_finite()) {
            return self;
        }
        let rect = [0.875, 0.28, 0.9, 0.72];
        self.color_bars.push(ColorBar { rect, colormap });
        let text = |text: String, fx: f64, fy: f64, dx: f64, dy: f64, anchor: Anchor| Label {
            text,
            pos: LabelPos::Relative { fx, fy, offset_px: (dx, dy) },
            anchor,
            size_px,
            color: Color::DARK_GREY,
            background: None,
        };
        self.label(text(title.to_string(), 0.5 * (rect[0] + rect[2]), rect[1], 0.0, -0.4 * size_px as f64, Anchor::BottomCenter));
        for &v in ticks.iter().filter(|v| (min..=max).contains(*v)) {
            let fy = rect[3] - (v - min) / (max - min) * (rect[3] - rect[1]);
            self.label(text(format!("{v} {unit}"), rect[2], fy, 0.3 * size_px as f64, 0.0, Anchor::CenterLeft));
        }
        self
    }

    /// Appends a time stamp `t = 1.234 s` (3 decimals) in the top-right
    /// corner, `size_px` high, in dark grey.
    pub fn time_stamp(&mut self, t_s: f64, size_px: f32) -> &mut Self {
        self.time_stamp_text(format!("t = {t_s:.3} s"), size_px)
    }

    /// Appends a time stamp of a frame taken every `period_s` seconds, rounded
    /// to the digits that period resolves ([`stamp_decimals`]: `t = 1.00 s`
    /// at 15 frames/s, where the physics tick of the frame is at 1.001 s).
    pub fn time_stamp_every(&mut self, t_s: f64, period_s: f64, size_px: f32) -> &mut Self {
        let d = stamp_decimals(period_s);
        self.time_stamp_text(format!("t = {t_s:.d$} s"), size_px)
    }

    fn time_stamp_text(&mut self, text: String, size_px: f32) -> &mut Self {
        let m = 0.6 * size_px as f64;
        self.label(Label {
            text,
            pos: LabelPos::Relative { fx: 1.0, fy: 0.0, offset_px: (-m, m) },
            anchor: Anchor::TopRight,
            size_px,
            color: Color::DARK_GREY,
            // Readable over a drawing that reaches the corner (a wall box).
            background: Some(STAMP_BACKGROUND),
        })
    }

    /// Appends a label `text` anchored at world point `point` (m), drawn to
    /// the right of and slightly above it (frame names such as "Σ0").
    pub fn label_at(&mut self, point: Point3<f64>, text: impl Into<String>, size_px: f32) -> &mut Self {
        let o = 0.3 * size_px as f64;
        self.label(Label {
            text: text.into(),
            pos: LabelPos::World { point, offset_px: (o, -o) },
            anchor: Anchor::BottomLeft,
            size_px,
            color: Color::BLACK,
            background: None,
        })
    }

    /// Appends a polyline tube through `points` of line `radius` (m) (trails, wires).
    pub fn polyline(&mut self, points: Vec<Point3<f64>>, radius: f64, material: Material) -> &mut Self {
        self.push(Shape::Polyline { points, radius }, material)
    }

    /// Appends a triangle mesh (world coordinates, m).
    pub fn trimesh(&mut self, vertices: Vec<Point3<f64>>, indices: Vec<[u32; 3]>, material: Material) -> &mut Self {
        self.push(Shape::TriMesh { vertices, indices }, material)
    }

    /// Appends a floor: a thin slab in the x-y plane of frame `pose` (its
    /// top face at the frame's origin, normal = the frame's +z), a square of
    /// half side `half_size` (m), with grid lines every `spacing` m of width
    /// `spacing / 40` in `line` colour, the slab in `fill` colour.
    /// `spacing <= 0` draws no grid.
    pub fn floor_grid(&mut self, pose: &Isometry3<f64>, half_size: f64, spacing: f64, fill: Color, line: Color) -> &mut Self {
        let h = half_size.abs();
        let t = (h * 0.005).max(1e-4);
        let slab = pose * Isometry3::translation(0.0, 0.0, -t);
        self.cuboid(slab, Vector3::new(h, h, t), Material::solid(fill));
        if spacing > 0.0 && spacing.is_finite() {
            let n = (h / spacing).floor() as i64;
            let w = spacing / 80.0;
            for i in -n..=n {
                let c = i as f64 * spacing;
                for (x, y, hx, hy) in [(c, 0.0, w, h), (0.0, c, h, w)] {
                    let p = pose * Isometry3::translation(x, y, w * 0.5);
                    self.cuboid(p, Vector3::new(hx, hy, w * 0.5), Material::solid(line));
                }
            }
        }
        self
    }

    /// Turns on the soft ground shadow ([`GroundShadow`]) on the plane
    /// `plane` (origin and up normal z) with darkening `opacity` (0..=1, e.g.
    /// 0.35), drawn `lift` m above it (≥ the height of anything drawn on the
    /// plane, e.g. spacing/80 of a [`DrawList::floor_grid`] on it).
    pub fn ground_shadow(&mut self, plane: &Isometry3<f64>, opacity: f32, lift: f64) -> &mut Self {
        self.shadow = Some(GroundShadow { plane: *plane, opacity: opacity.clamp(0.0, 1.0), lift: lift.max(0.0) });
        self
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
                Style::Overlay => Material::overlay(c),
            };
            self.arrow(o, o + axis * length, radius, material);
        }
        self
    }

    /// Appends all items and labels of `other`.
    pub fn extend_from(&mut self, other: &DrawList) -> &mut Self {
        self.items.extend_from_slice(&other.items);
        self.labels.extend_from_slice(&other.labels);
        self
    }

    /// Axis-aligned bounds of all items (from their bounding spheres; labels
    /// not included), world frame, m. Empty when there are no items.
    pub fn bounds(&self) -> Bounds {
        let mut b = Bounds::EMPTY;
        for it in &self.items {
            let (c, r) = it.shape.bounding_sphere();
            b.include_ball(&c, r);
        }
        b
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
        // The shadow blobs on the plane (so the depth range keeps them).
        if let Some(sh) = &self.shadow {
            for it in self.items.iter().filter(|it| it.material.style == Style::Solid) {
                let Some((a, b, r)) = sh.caster(&it.shape) else { continue };
                for (p, w) in sh.footprint(&a, r).into_iter().chain(sh.footprint(&b, r)) {
                    if p.coords.iter().all(|v| v.is_finite()) && w.is_finite() {
                        lo = lo.inf(&(p.coords - Vector3::repeat(w)));
                        hi = hi.sup(&(p.coords + Vector3::repeat(w)));
                    }
                }
            }
        }
        if lo.x > hi.x {
            return None;
        }
        let c = (lo + hi) * 0.5;
        Some((Point3::from(c), (hi - lo).norm() * 0.5))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A frame stamp shows the digits its frame period resolves, never a
    /// physics tick's rounding (1.001 s at 15 frames/s reads 1.00 s).
    #[test]
    fn time_stamps_are_rounded_to_the_frame_period() {
        for (period, decimals) in [(1.0 / 15.0, 2), (0.2, 1), (0.1, 1), (0.4, 1), (1.0, 0), (2.0, 0), (0.01, 2), (1e-3, 3), (1e-5, 3), (0.0, 3), (f64::NAN, 3)] {
            assert_eq!(stamp_decimals(period), decimals, "period {period}");
        }
        let mut list = DrawList::new();
        list.time_stamp_every(1.001, 1.0 / 15.0, 16.0).time_stamp_every(2.5, 0.2, 16.0).time_stamp(1.25, 16.0);
        let texts: Vec<&str> = list.labels.iter().map(|l| l.text.as_str()).collect();
        assert_eq!(texts, ["t = 1.00 s", "t = 2.5 s", "t = 1.250 s"]);
    }
}
