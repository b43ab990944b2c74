//! What a frame shows, as a `renders` draw list: base block, link capsules and
//! joint discs of the physics body, and the analytic model as a ghost; and
//! the frame's title ([`title_of`], never a snake_case id).

use mechanics::chain::{Geometry, LinkGeometry, Model, Visual};
use nalgebra::{Isometry3, Point3, Rotation3, Vector3};
use renders::{Bounds, Camera, Color, DrawItem, DrawList, Material, Projection, Shape, Style, View};

/// Colours of the physics body's links (link 1, link 2, …, cycling).
const LINK_COLORS: [Color; 3] = [
    Color { r: 0.16, g: 0.40, b: 0.72, a: 1.0 },
    Color { r: 0.90, g: 0.50, b: 0.12, a: 1.0 },
    Color { r: 0.20, g: 0.60, b: 0.35, a: 1.0 },
];
const JOINT_COLOR: Color = Color { r: 0.22, g: 0.22, b: 0.25, a: 1.0 };
const BASE_COLOR: Color = Color { r: 0.55, g: 0.55, b: 0.58, a: 1.0 };
/// The analytic model's ghost: translucent light grey with a darker rim.
pub const GHOST_COLOR: Color = Color { r: 0.62, g: 0.66, b: 0.72, a: 0.28 };

/// Words of scene and variant names written the way the book writes them.
const NAME_WORDS: [(&str, &str); 16] = [
    ("rr", "RR"),
    ("rrr", "RRR"),
    ("pp", "PP"),
    ("rp", "RP"),
    ("3rrr", "3-RRR"),
    ("puma560", "Puma 560"),
    ("panda", "Panda"),
    ("ur5", "UR5"),
    ("iiwa14", "iiwa 14"),
    ("urdf", "URDF"),
    ("ik", "IK"),
    ("pd", "PD"),
    ("dh", "DH"),
    ("mdh", "MDH"),
    ("rpy", "RPY"),
    ("gif", "GIF"),
];

/// Share of a planar arm's frame (its shorter side) that the swept region
/// fills: room for the title above, the legend below and the frame labels.
pub const PLANAR_FILL: f64 = 0.7;

/// The orthographic x–y camera of a planar arm's frames (every joint axis
/// along z; SPEC conventions: Σ0 drawn as the textbook's plane): centred on
/// the region the drawing sweeps so that it fills [`PLANAR_FILL`] of the
/// frame's shorter side. The region: every point of `links` (link origins over
/// the motion, in Σ0 \[m\]) as a ball of the link radius `radius`, every point
/// of `hands` (hand positions, and whatever else is drawn there) as a ball of
/// 3 radii (the hand triad Σe of [`arm_frame`]), `extra` balls (centre,
/// radius \[m\]: a hand collider, the tip of a force arrow) and the base block with Σ0 at `base`
/// (4.8 radii). `width` × `height` is the frame in pixels.
pub fn planar_camera(links: &[Point3<f64>], hands: &[Point3<f64>], extra: &[(Point3<f64>, f64)], base: &Point3<f64>, radius: f64, width: u32, height: u32) -> Camera {
    let mut swept = Bounds::EMPTY;
    for p in links {
        swept.include_ball(p, radius);
    }
    for p in hands {
        swept.include_ball(p, 3.0 * radius);
    }
    for (p, r) in extra {
        swept.include_ball(p, *r);
    }
    swept.include_ball(base, 4.8 * radius);
    fit_planar(&swept, width, height)
}

/// The orthographic x–y camera centred on `swept` (Σ0 \[m\]) so that it
/// fills [`PLANAR_FILL`] of a `width` × `height` frame's shorter side.
pub fn fit_planar(swept: &Bounds, width: u32, height: u32) -> Camera {
    let margin = (1.0 / PLANAR_FILL - 1.0) / 2.0;
    Camera::planar_xy(swept.center(), 1.0).fit_bounds(swept, width, height, margin)
}

/// A scene or variant id made readable for a title: words split at `_`,
/// arm and method abbreviations as the book writes them ([`NAME_WORDS`]),
/// the first letter capital unless the book writes that word in lower case
/// (`rr_press_wall` → "RR press wall",
/// `parallel_3rrr_circle` → "Parallel 3-RRR circle", `joint_limits` →
/// "Joint limits").
pub fn humanise(id: &str) -> String {
    let book = |w: &str| NAME_WORDS.iter().find(|(k, _)| k.eq_ignore_ascii_case(w)).map(|(_, v)| *v);
    let words: Vec<String> = id.split(['_', '-', ' ']).filter(|w| !w.is_empty()).map(|w| book(w).map_or_else(|| w.to_string(), String::from)).collect();
    let mut out = words.join(" ");
    // A capital first letter, unless the book writes the word so ("iiwa 14").
    let first_is_book_word = id.split(['_', '-', ' ']).find(|w| !w.is_empty()).is_some_and(|w| book(w).is_some());
    if let Some(first) = out.chars().next().filter(|c| c.is_ascii_lowercase() && !first_is_book_word) {
        out.replace_range(..1, &first.to_ascii_uppercase().to_string());
    }
    out
}

/// The title of a scene's frames and report row: its `title`, else its
/// `name` made readable ([`humanise`]).
pub fn title_of(name: &str, title: &Option<String>) -> String {
    title.clone().unwrap_or_else(|| humanise(name))
}

/// Colour of link `i` (0-based) of the physics body.
pub fn link_color(i: usize) -> Color {
    LINK_COLORS[i % LINK_COLORS.len()]
}

fn solid(color: Color) -> Material {
    Material { color, style: Style::Solid }
}

/// One drawn link: its capsule (end points in the link frame \[m\]) or, when
/// the model gives them, its visual shapes in their colours, else its
/// collision shapes; and its joint (anchor point and unit axis, link frame).
#[derive(Debug, Clone)]
pub struct LinkShape {
    /// Capsule start point, link frame \[m\].
    pub a: Point3<f64>,
    /// Capsule end point, link frame \[m\].
    pub b: Point3<f64>,
    /// Joint anchor, link frame \[m\].
    pub joint_anchor: Point3<f64>,
    /// Joint axis (unit), link frame.
    pub joint_axis: Vector3<f64>,
    /// The model's collision shapes in the link frame (drawn instead of the
    /// capsule when there are no visuals).
    pub geometry: Vec<LinkGeometry>,
    /// The model's visual shapes in the link frame, with colours (drawn
    /// instead of everything else when there are any).
    pub visuals: Vec<Visual>,
}

/// The drawing of a whole serial arm: what is fixed to the base (the
/// model's base visuals, else its base collision shapes, else a block) and
/// each link's [`LinkShape`].
#[derive(Debug, Clone, Default)]
pub struct ArmShapes {
    /// Shapes fixed to Σ0, with colours (`None`: the base colour); empty: the base block.
    pub base: Vec<(LinkGeometry, Option<[f64; 4]>)>,
    /// One per link, base to tip.
    pub links: Vec<LinkShape>,
    /// Per link, per drawn shape ([`LinkShape::drawn`]), a mesh's vertex
    /// normals (empty for other shapes): computed once for the ghosts, which
    /// grow meshes along them every frame.
    ghost_normals: Vec<Vec<Vec<Vector3<f64>>>>,
}

impl ArmShapes {
    /// The drawing of the engine arm `spec` built from `model` (links one
    /// to one with the model's joints): capsules, collision shapes and the
    /// model's visuals.
    pub fn of(spec: &sim::ArmSpec, model: &Model) -> ArmShapes {
        let links = spec.links.iter().zip(model.joints()).map(|(l, j)| LinkShape::of(l, &j.visuals)).collect();
        let base = if model.base_visuals().is_empty() {
            model.base_geometry().iter().map(|g| (g.clone(), None)).collect()
        } else {
            model.base_visuals().iter().map(|v| (v.shape.clone(), v.rgba)).collect()
        };
        ArmShapes { base, links, ghost_normals: Vec::new() }.with_normals()
    }

    /// Links only, base block (planar arms of the book's figures).
    pub fn links(links: Vec<LinkShape>) -> ArmShapes {
        ArmShapes { base: Vec::new(), links, ghost_normals: Vec::new() }.with_normals()
    }

    /// These shapes with their meshes' vertex normals computed.
    fn with_normals(mut self) -> ArmShapes {
        self.ghost_normals = self
            .links
            .iter()
            .map(|s| {
                s.drawn()
                    .map(|(g, _)| match &g.geometry {
                        Geometry::Mesh { vertices, triangles } => vertex_normals(vertices, triangles),
                        _ => Vec::new(),
                    })
                    .collect()
            })
            .collect();
        self
    }

    /// The vertex normals of drawn shape `k` of link `i`, when computed for
    /// a mesh of `n` vertices.
    fn normals(&self, i: usize, k: usize, n: usize) -> Option<&[Vector3<f64>]> {
        self.ghost_normals.get(i)?.get(k).map(Vec::as_slice).filter(|v| v.len() == n && n > 0)
    }

    /// Corners of the boxes of the base's shapes for Σ0 at `base` \[m\]
    /// (empty for the block, whose corners [`frame_decor_points`] gives).
    pub fn base_corners(&self, base: &Isometry3<f64>) -> Vec<Point3<f64>> {
        self.base.iter().flat_map(|(g, _)| shape_corners(base, g)).collect()
    }
}

impl LinkShape {
    /// The drawing of an engine link: its capsule or collision geometry, its
    /// joint, and the model's `visuals` of the link.
    pub fn of(l: &sim::LinkSpec, visuals: &[Visual]) -> LinkShape {
        LinkShape { a: l.capsule.0, b: l.capsule.1, joint_anchor: l.anchor, joint_axis: *l.axis, geometry: l.geometry.clone(), visuals: visuals.to_vec() }
    }

    /// What is drawn of the link besides its joint disc, each shape with its
    /// colour (`None`: the link's colour): the visuals, else the collision
    /// shapes; none ([`LinkShape::draws_capsule`]): the capsule. No allocation
    /// (it runs per link per frame).
    pub fn drawn(&self) -> impl Iterator<Item = (&LinkGeometry, Option<[f64; 4]>)> + '_ {
        let collision = if self.visuals.is_empty() { &self.geometry[..] } else { &[] };
        self.visuals.iter().map(|v| (&v.shape, v.rgba)).chain(collision.iter().map(|g| (g, None)))
    }

    /// Whether the link is drawn as its capsule (no visuals, no collision shapes).
    pub fn draws_capsule(&self) -> bool {
        self.visuals.is_empty() && self.geometry.is_empty()
    }

    /// The corners of the link's drawing's bounding boxes, for the link
    /// frame at `pose` \[m\]: the capsule of `radius`, or each piece of
    /// geometry's box in its own frame (mesh vertices, box, cylinder or
    /// capsule with its radius, sphere). A camera that fits these sees the link.
    pub fn corners(&self, pose: &Isometry3<f64>, radius: f64) -> Vec<Point3<f64>> {
        if self.draws_capsule() {
            let r = Vector3::repeat(radius);
            let (lo, hi) = (self.a.coords.inf(&self.b.coords) - r, self.a.coords.sup(&self.b.coords) + r);
            return box_corners(pose, lo, hi).collect();
        }
        self.drawn().flat_map(|(g, _)| shape_corners(pose, g)).collect()
    }
}

/// The eight corners of the box `lo`–`hi` (a frame at `pose`).
fn box_corners(pose: &Isometry3<f64>, lo: Vector3<f64>, hi: Vector3<f64>) -> impl Iterator<Item = Point3<f64>> {
    let p = *pose;
    (0..8).map(move |k| p * Point3::new(if k & 1 == 0 { lo.x } else { hi.x }, if k & 2 == 0 { lo.y } else { hi.y }, if k & 4 == 0 { lo.z } else { hi.z }))
}

/// The corners of the box of one shape in its own frame, for its link
/// frame at `pose` (mesh vertices, box, cylinder or capsule with its radius,
/// sphere; an empty mesh has none).
fn shape_corners(pose: &Isometry3<f64>, g: &LinkGeometry) -> Vec<Point3<f64>> {
    let p = pose * g.origin.to_isometry();
    let (lo, hi) = match &g.geometry {
        Geometry::Box { size } => (-size * 0.5, size * 0.5),
        Geometry::Cylinder { radius, length } => (Vector3::new(-radius, -radius, -0.5 * length), Vector3::new(*radius, *radius, 0.5 * length)),
        Geometry::Capsule { radius, length } => {
            let h = 0.5 * length + radius;
            (Vector3::new(-radius, -radius, -h), Vector3::new(*radius, *radius, h))
        }
        Geometry::Sphere { radius } => (Vector3::repeat(-radius), Vector3::repeat(*radius)),
        Geometry::Mesh { vertices, .. } if !vertices.is_empty() => {
            let lo = vertices.iter().fold(Vector3::repeat(f64::INFINITY), |m, v| m.inf(&v.coords));
            let hi = vertices.iter().fold(Vector3::repeat(f64::NEG_INFINITY), |m, v| m.sup(&v.coords));
            (lo, hi)
        }
        Geometry::Mesh { .. } => return Vec::new(),
    };
    box_corners(&p, lo, hi).collect()
}

/// Unit outward normals of a mesh's vertices: the area-weighted sum of the
/// normals of the triangles at each position (vertices at the same position
/// share it), zero where the triangles cancel.
fn vertex_normals(vertices: &[Point3<f64>], triangles: &[[u32; 3]]) -> Vec<Vector3<f64>> {
    let key = |p: &Point3<f64>| p.coords.map(f64::to_bits);
    let mut at: std::collections::HashMap<Vector3<u64>, Vector3<f64>> = std::collections::HashMap::with_capacity(vertices.len());
    for t in triangles {
        let [a, b, c] = t.map(|i| vertices[i as usize]);
        let n = (b - a).cross(&(c - a)); // |n| = twice the area
        for v in [a, b, c] {
            *at.entry(key(&v)).or_insert_with(Vector3::zeros) += n;
        }
    }
    vertices.iter().map(|v| at.get(&key(v)).and_then(|n| n.try_normalize(1e-300)).unwrap_or_else(Vector3::zeros)).collect()
}

/// A description's RGBA colour as a drawn solid colour (opaque: slides do
/// not show see-through robot parts; alpha is ignored).
fn description_color(rgba: [f64; 4]) -> Color {
    Color::rgb(rgba[0] as f32, rgba[1] as f32, rgba[2] as f32)
}

/// The camera of spatial frames: [`fit_camera`] with the default spec
/// (isometric, perspective, the drawing filling 70 % of the frame, which
/// leaves the title its band) of the points \[m\] of what the run draws (the
/// corners of the links' drawings, [`LinkShape::corners`], hand positions
/// and radii, the force arrow), with a point 15 % of the height above the
/// drawing so the title's band stays clear.
pub fn spatial_camera(points: &[Point3<f64>], width: u32, height: u32) -> Camera {
    let b = Bounds::of_points(points);
    let mut pts = points.to_vec();
    if !b.is_empty() {
        let c = b.center();
        pts.push(Point3::new(c.x, c.y, b.max.z + 0.15 * (b.max.z - b.min.z).max(1e-3)));
    }
    fit_camera(&CameraSpec::default(), &Extent::of_points(&pts), false, width, height).expect("the default camera spec is valid")
}

/// The points a camera must see of what a serial-arm frame draws besides
/// the links ([`arm_frame`]): the base block and the Σ0 triad at `base`,
/// and a Σe triad at each of `hands` (any orientation: a box of its length),
/// for link radius `radius` \[m\].
pub fn frame_decor_points(base: &Isometry3<f64>, hands: &[Point3<f64>], radius: f64) -> Vec<Point3<f64>> {
    let triad = 3.0 * radius;
    let mut pts: Vec<Point3<f64>> = (0..3).map(|k| base * Point3::from(Vector3::ith(k, 1.6 * triad))).collect();
    for k in 0..8 {
        let c = Vector3::new(if k & 1 == 0 { -2.4 } else { 2.4 }, if k & 2 == 0 { -2.4 } else { 2.4 }, if k & 4 == 0 { -4.0 } else { -2.0 }) * radius;
        pts.push(base * Point3::from(c));
    }
    for h in hands {
        let d = Vector3::repeat(triad);
        pts.extend([h - d, h + d]);
    }
    pts
}

/// Length of an arm drawn as `shapes` \[m\]: the sum of its link capsules,
/// at least 10 link radii (the floor's size and the reach of [`reach_extent`]).
pub fn arm_length(shapes: &[LinkShape], radius: f64) -> f64 {
    shapes.iter().map(|s| (s.b - s.a).norm()).sum::<f64>().max(10.0 * radius)
}

/// Everything a serial arm of `shapes` (link radius `radius` \[m\]) can
/// reach about its base `base`: balls on the circle (planar: in the base's
/// x–y plane) or sphere of radius Σ link lengths, for `[camera] fit = "reach"`.
pub fn reach_extent(base: &Isometry3<f64>, shapes: &[LinkShape], radius: f64, planar: bool) -> Extent {
    let reach = arm_length(shapes, radius);
    let mut e = Extent::default();
    let mut add = |v: Vector3<f64>| {
        let p = base * Point3::from(v * reach);
        e.bounds.include_ball(&p, 3.0 * radius);
        e.balls.push((p, 3.0 * radius));
    };
    for k in 0..24 {
        let a = std::f64::consts::TAU * k as f64 / 24.0;
        add(Vector3::new(a.cos(), a.sin(), 0.0));
    }
    if !planar {
        add(Vector3::z());
        add(-Vector3::z());
    }
    e
}

/// The draw shape of one piece of link geometry for a link frame at `pose`.
fn geometry_shape(pose: &Isometry3<f64>, g: &LinkGeometry) -> Shape {
    grown_shape(pose, g, 0.0, None)
}

/// [`geometry_shape`] grown by `margin` \[m\] on every side (a ghost over
/// its body: coinciding surfaces would fight for depth): radii and half
/// extents plus `margin`, a mesh's vertices moved by `margin` along their
/// normals (area-weighted over the triangles at that position, so split
/// vertices of a seam move together; `normals`: those normals when known,
/// else computed here).
fn grown_shape(pose: &Isometry3<f64>, g: &LinkGeometry, margin: f64, normals: Option<&[Vector3<f64>]>) -> Shape {
    let p = pose * g.origin.to_isometry();
    let along_z = |half: f64| (p * Point3::new(0.0, 0.0, -half), p * Point3::new(0.0, 0.0, half));
    match &g.geometry {
        Geometry::Box { size } => Shape::Cuboid { pose: p, half_extents: size * 0.5 + Vector3::repeat(margin) },
        Geometry::Cylinder { radius, length } => {
            let (a, b) = along_z(0.5 * length + margin);
            Shape::Cylinder { a, b, radius: radius + margin }
        }
        Geometry::Capsule { radius, length } => {
            let (a, b) = along_z(0.5 * length);
            Shape::Capsule { a, b, radius: radius + margin }
        }
        Geometry::Sphere { radius } => Shape::Sphere { center: p * Point3::origin(), radius: radius + margin },
        Geometry::Mesh { vertices, triangles } if margin > 0.0 => {
            let computed;
            let normals = match normals {
                Some(n) => n,
                None => {
                    computed = vertex_normals(vertices, triangles);
                    &computed
                }
            };
            Shape::TriMesh { vertices: vertices.iter().zip(normals).map(|(v, n)| p * (v + n * margin)).collect(), indices: triangles.clone() }
        }
        Geometry::Mesh { vertices, triangles } => {
            Shape::TriMesh { vertices: vertices.iter().map(|v| p * v).collect(), indices: triangles.clone() }
        }
    }
}

/// Draw list of a planar arm whose link frames are `links` (x along the link,
/// joint axis z) with lengths `lengths` and capsule radius `radius`, plus the
/// analytic model's link frames `ghost` drawn translucent over it.
pub fn planar_arm(links: &[Isometry3<f64>], ghost: Option<&[Isometry3<f64>]>, lengths: &[f64], radius: f64) -> DrawList {
    let shapes: Vec<LinkShape> = lengths
        .iter()
        .map(|&l| LinkShape {
            a: Point3::origin(),
            b: Point3::new(l, 0.0, 0.0),
            joint_anchor: Point3::origin(),
            joint_axis: Vector3::z(),
            geometry: Vec::new(),
            visuals: Vec::new(),
        })
        .collect();
    let mut list = DrawList::default();
    arm_bodies(&mut list, &Isometry3::identity(), links, ghost, &ArmShapes::links(shapes), radius, Vector3::z(), GHOST_INFLATE);
    list
}

/// A full frame of any serial arm: base block, link capsules and joint discs
/// of the physics body (`links`: engine link poses), the analytic model's
/// link poses `ghost` translucent over it, the Σ0 (`base`) and Σe (`hand`)
/// triads (x red, y green, z blue), the title and the simulated time \[s\].
/// `toward_viewer` lifts the ghost and triads off the body by 2 radii (the
/// unit direction to the camera in planar views; zero for spatial views,
/// which also get a floor grid with soft ground shadows, see [`floor`]).
/// Text is set in `text` sizes.
#[allow(clippy::too_many_arguments)]
pub fn arm_frame(
    base: &Isometry3<f64>,
    links: &[Isometry3<f64>],
    ghost: &[Isometry3<f64>],
    shapes: &ArmShapes,
    hand: &Isometry3<f64>,
    radius: f64,
    toward_viewer: Vector3<f64>,
    title: &str,
    time: FrameTime,
    text: TextSizes,
) -> DrawList {
    arm_frame_with_legend(base, links, ghost, shapes, hand, radius, toward_viewer, title, time, ARM_LEGEND, text)
}

/// The legend of [`arm_frame`].
pub const ARM_LEGEND: &str = "solid: physics (rapier)   ghost: analytic model";

/// Text sizes \[px\] of a frame or figure `height` px tall: each text keeps
/// its share of the height at any image size (title 4.5 %, labels and the
/// time stamp 3 %, legends and colour-bar ticks 2.7 %: 29 px at 1080, whose
/// ink is the slide rule's 2 % of the height, `tests/render_rr.rs`). The one
/// text-size law of catalog frames and book figures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TextSizes {
    /// Title \[px\].
    pub title: f32,
    /// Frame names (Σ0, Σe), labels, the time stamp \[px\].
    pub label: f32,
    /// Legends, colour-bar ticks, notes \[px\].
    pub small: f32,
}

impl TextSizes {
    /// The sizes for an image `height` px tall.
    pub fn for_height(height: u32) -> TextSizes {
        let h = height as f32;
        TextSizes { title: 0.045 * h, label: 0.03 * h, small: 0.027 * h }
    }

    /// Every size times `k` (tiles of a strip, read at a smaller scale).
    pub fn scaled(self, k: f32) -> TextSizes {
        TextSizes { title: k * self.title, label: k * self.label, small: k * self.small }
    }
}

/// When a frame was taken: the simulated time `t` \[s\] of its tick and the
/// frame period \[s\] (1 / frame rate), whose digits the stamp shows
/// ([`renders::stamp_decimals`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameTime {
    /// Simulated time of the frame's tick \[s\].
    pub t: f64,
    /// Time between frames \[s\].
    pub period: f64,
}

/// [`arm_frame`] with another legend line (bottom left), e.g. for frames
/// without a ghost.
#[allow(clippy::too_many_arguments)]
pub fn arm_frame_with_legend(
    base: &Isometry3<f64>,
    links: &[Isometry3<f64>],
    ghost: &[Isometry3<f64>],
    shapes: &ArmShapes,
    hand: &Isometry3<f64>,
    radius: f64,
    toward_viewer: Vector3<f64>,
    title: &str,
    time: FrameTime,
    legend: &str,
    text: TextSizes,
) -> DrawList {
    let mut list = DrawList::default();
    arm_bodies(&mut list, base, links, Some(ghost), shapes, radius, toward_viewer, GHOST_INFLATE);
    if toward_viewer == Vector3::zeros() {
        floor(&mut list, base, shapes, radius);
    }
    let triad = 3.0 * radius;
    let v = toward_viewer * 2.0 * radius;
    let lift = Isometry3::translation(v.x, v.y, v.z);
    let sigma0 = lift * base;
    list.triad(&sigma0, 1.6 * triad, 0.12 * triad, Style::Solid);
    list.label_at(sigma0 * Point3::new(0.9 * triad, -1.4 * triad, 0.0), "Σ0", text.label);
    let sigma_e = lift * hand;
    list.triad(&sigma_e, triad, 0.12 * triad, Style::Solid);
    list.label_at(sigma_e * Point3::new(0.4 * triad, 0.9 * triad, 0.0), "Σe", text.label);
    list.title(title, text.title);
    list.time_stamp_every(time.t, time.period, text.label);
    let margin = 0.7 * text.small as f64;
    list.label(renders::Label {
        text: legend.into(),
        pos: renders::LabelPos::Relative { fx: 0.0, fy: 1.0, offset_px: (margin, -margin) },
        anchor: renders::Anchor::BottomLeft,
        size_px: text.small,
        color: Color::DARK_GREY,
        background: None,
    });
    list
}

/// The model ghost's capsules are this much thicker than the body's, so
/// the ghost shows as a rim around a body it coincides with.
const GHOST_INFLATE: f64 = 1.15;

/// Width of the magnified-error inset as a fraction of the frame's width.
pub const INSET_FRACTION: f64 = 1.0 / 3.0;

/// The magnified-error inset of a joint-space frame (`[output] error_inset
/// = magnification`): the frame's camera `main` turned to look at the hand
/// point `at` (world frame \[m\]) from the same direction and zoomed so that, once the
/// inset is shrunk to [`INSET_FRACTION`] of the frame's width, the hand is
/// drawn `magnification` times larger than in the frame.
pub fn inset_camera(main: &Camera, at: &Point3<f64>, magnification: f64) -> Camera {
    let zoom = magnification / INSET_FRACTION;
    let mut cam = *main;
    let back = main.eye - main.target;
    cam.target = *at;
    cam.projection = match main.projection {
        Projection::Orthographic { half_height } => {
            cam.eye = at + back;
            Projection::Orthographic { half_height: half_height / zoom }
        }
        p @ Projection::Perspective { .. } => {
            cam.eye = at + back / zoom;
            p
        }
    };
    cam
}

/// What the magnified-error inset draws: the physics body (`links`), the
/// analytic model at its true place and at the body's own size (`model`,
/// not magnified: the inset magnifies the picture instead); no frame triads
/// (seen end-on they would hide the hand), no text.
pub fn inset_list(base: &Isometry3<f64>, links: &[Isometry3<f64>], model: &[Isometry3<f64>], shapes: &ArmShapes, radius: f64, toward_viewer: Vector3<f64>) -> DrawList {
    let mut list = DrawList::default();
    // The ghost at the body's own radius: any offset between the two is the difference.
    arm_bodies(&mut list, base, links, Some(model), shapes, radius, toward_viewer, 1.0);
    list
}

/// The inset's frame and caption for `magnification` and the hand's
/// model-vs-physics distance `offset` \[m\] (bottom-right corner).
pub fn error_inset(magnification: f64, offset: f64, text: TextSizes) -> renders::Inset {
    renders::Inset {
        fraction: INSET_FRACTION,
        corner: renders::Anchor::BottomRight,
        caption: format!("hand ×{magnification}: the model (ghost) is {:.2} mm off", 1e3 * offset),
        caption_px: text.small,
        margin_px: (0.7 * text.small) as u32,
    }
}

/// Floor of a spatial view: a grid on the horizontal plane (world z up) at
/// the bottom of the base block, reaching the arm's length (the sum of
/// its link capsules, so the floor is the same in every frame of a scene)
/// with a 1-2-5 spacing of about a quarter of that, and the soft ground
/// shadow of the solids on it.
pub fn floor(list: &mut DrawList, base: &Isometry3<f64>, shapes: &ArmShapes, radius: f64) {
    let length = arm_length(&shapes.links, radius);
    let spacing = nice_step(0.3 * length);
    let half = (length / spacing).ceil() * spacing;
    // Under the base's own shapes when it has them, else under the block.
    let bottom = shapes.base_corners(&Isometry3::identity()).iter().map(|p| p.z).fold(f64::INFINITY, f64::min);
    let o = base * Point3::new(0.0, 0.0, if bottom.is_finite() { bottom.min(0.0) } else { -4.0 * radius });
    let plane = Isometry3::translation(o.x, o.y, o.z);
    list.floor_grid(&plane, half, spacing, Color::rgb(0.95, 0.95, 0.95), Color::rgb(0.85, 0.85, 0.86));
    // Lifted above the grid lines (spacing / 80 high).
    list.ground_shadow(&plane, 0.25, spacing / 80.0 * 1.5);
}

/// The 1-2-5 series value (…, 0.1, 0.2, 0.5, 1, 2, …) nearest below `x` > 0.
/// The largest 1-2-5 step (…, 0.1, 0.2, 0.5, 1, 2, 5, …) not above `x` > 0.
pub(crate) fn nice_step(x: f64) -> f64 {
    let p = 10f64.powf(x.log10().floor());
    [5.0, 2.0, 1.0].into_iter().map(|m| m * p).find(|&v| v <= x).unwrap_or(p)
}

#[allow(clippy::too_many_arguments)]
fn arm_bodies(
    list: &mut DrawList,
    base: &Isometry3<f64>,
    links: &[Isometry3<f64>],
    ghost: Option<&[Isometry3<f64>]>,
    shapes: &ArmShapes,
    radius: f64,
    toward_viewer: Vector3<f64>,
    ghost_inflate: f64,
) {
    if shapes.base.is_empty() {
        list.items.push(DrawItem {
            shape: Shape::Cuboid {
                pose: base * Isometry3::translation(0.0, 0.0, -3.0 * radius),
                half_extents: Vector3::new(2.4 * radius, 2.4 * radius, radius),
            },
            material: solid(BASE_COLOR),
        });
    }
    for (g, rgba) in &shapes.base {
        list.items.push(DrawItem { shape: geometry_shape(base, g), material: solid(rgba.map_or(BASE_COLOR, description_color)) });
    }
    for (i, (pose, s)) in links.iter().zip(&shapes.links).enumerate() {
        if s.draws_capsule() {
            list.items.push(DrawItem { shape: Shape::Capsule { a: pose * s.a, b: pose * s.b, radius }, material: solid(link_color(i)) });
        }
        for (g, rgba) in s.drawn() {
            list.items.push(DrawItem { shape: geometry_shape(pose, g), material: solid(rgba.map_or(link_color(i), description_color)) });
        }
        let c = pose * s.joint_anchor;
        let axis = pose * s.joint_axis;
        list.items.push(DrawItem {
            shape: Shape::Cylinder { a: c - axis * 0.8 * radius, b: c + axis * 0.8 * radius, radius: 1.25 * radius },
            material: solid(JOINT_COLOR),
        });
    }
    if let Some(ghost) = ghost {
        let lift = toward_viewer * 2.0 * radius; // in front of the body in planar views
        let material = Material { color: GHOST_COLOR, style: Style::Ghost };
        for (i, (pose, s)) in ghost.iter().zip(&shapes.links).enumerate() {
            if s.draws_capsule() {
                list.items.push(DrawItem { shape: Shape::Capsule { a: pose * s.a + lift, b: pose * s.b + lift, radius: ghost_inflate * radius }, material });
            }
            let lifted = Isometry3::translation(lift.x, lift.y, lift.z) * pose;
            for (k, (g, _)) in s.drawn().enumerate() {
                let n = match &g.geometry {
                    Geometry::Mesh { vertices, .. } => shapes.normals(i, k, vertices.len()),
                    _ => None,
                };
                list.items.push(DrawItem { shape: grown_shape(&lifted, g, (ghost_inflate - 1.0) * radius, n), material });
            }
        }
    }
}

/// `[camera]`: view direction, projection and framing. Every key is optional.
#[derive(Debug, Clone, Default, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CameraSpec {
    /// `"top"` (planar default), `"front"`, `"side"` or `"iso"` (spatial default).
    #[serde(default)]
    pub view: Option<String>,
    /// `"orthographic"` (planar default) or `"perspective"` (spatial default).
    #[serde(default)]
    pub projection: Option<String>,
    /// Azimuth of the eye about world z from the view's direction \[deg\].
    #[serde(default)]
    pub azimuth: Option<f64>,
    /// Elevation of the eye above the view's direction \[deg\].
    #[serde(default)]
    pub elevation: Option<f64>,
    /// Fraction of the frame the drawing fills (default 0.7).
    #[serde(default)]
    pub fill: Option<f64>,
    /// The point the camera looks at, in the world frame (Σ0) \[m\]
    /// (default: the centre of the drawing). It stays at the image centre;
    /// the view is still scaled so the drawing fills `fill`.
    #[serde(default)]
    pub target: Option<[f64; 3]>,
    /// Distance of the eye from the target \[m\], perspective only (default:
    /// the distance at which the drawing fills `fill`; give one of the two).
    #[serde(default)]
    pub distance: Option<f64>,
    /// Scenes: what the automatic fit frames — `"motion"` (default: the
    /// links over the reference motion, the task's hand positions) or
    /// `"reach"` (the whole disc or ball the arm can reach about its base,
    /// for motions the reference does not describe, e.g. a free swing).
    #[serde(default)]
    pub fit: Option<String>,
}

impl CameraSpec {
    /// Checks the keys a fit reads: view and projection names, finite
    /// angles with |elevation| < 86°, `fill` in (0.1, 1], a finite
    /// `target`, a positive finite `distance` (perspective only, not with
    /// `fill`). Errors: (field, value, rule).
    pub fn validate(&self) -> Result<(), (String, String, String)> {
        self.view_for(false)?;
        self.perspective_for(false)?;
        if let Some(f) = self.fit.as_deref().filter(|f| !["motion", "reach"].contains(f)) {
            return Err(("camera.fit".into(), format!("{f:?}"), "\"motion\" (the reference motion) or \"reach\" (all the arm can reach)".into()));
        }
        if let Some(t) = self.target.filter(|t| !t.iter().all(|v| v.is_finite())) {
            return Err(("camera.target".into(), format!("{t:?}"), "a finite point [x, y, z] in metres (world frame)".into()));
        }
        if let Some(d) = self.distance {
            if !(d.is_finite() && d > 0.0) {
                return Err(("camera.distance".into(), format!("{d:?}"), "a positive distance in metres".into()));
            }
            if self.projection.as_deref() == Some("orthographic") {
                return Err(("camera.distance".into(), format!("{d:?}"), "applies to a perspective camera only: an orthographic view is sized by `fill`".into()));
            }
            if self.fill.is_some() {
                return Err(("camera.distance".into(), format!("{d:?}"), "give `distance` or `fill`, not both (the distance fixes the size)".into()));
            }
        }
        let bad = |field: &str, value: String, rule: &str| Err((field.to_string(), value, rule.to_string()));
        for (field, a) in [("camera.azimuth", self.azimuth), ("camera.elevation", self.elevation)] {
            if a.is_some_and(|a| !a.is_finite()) {
                return bad(field, format!("{a:?}"), "a finite angle in degrees");
            }
        }
        if self.elevation.is_some_and(|e| e.abs() >= 86.0) {
            return bad("camera.elevation", format!("{:?}", self.elevation), "|elevation| < 86°");
        }
        if let Some(fill) = self.fill.filter(|f| !(*f > 0.1 && *f <= 1.0)) {
            return bad("camera.fill", fill.to_string(), "a fraction in (0.1, 1]");
        }
        Ok(())
    }

    /// The view direction: `view`, else top for a planar drawing, iso otherwise.
    fn view_for(&self, planar: bool) -> Result<View, (String, String, String)> {
        Ok(match self.view.as_deref() {
            None if planar => View::Top,
            None => View::Iso,
            Some("top") => View::Top,
            Some("front") => View::Front,
            Some("side") => View::Side,
            Some("iso") => View::Iso,
            Some(other) => return Err(("camera.view".into(), format!("{other:?}"), "one of \"top\", \"front\", \"side\", \"iso\"".into())),
        })
    }

    /// Perspective (true) or orthographic: `projection`, else orthographic
    /// for a planar drawing, perspective otherwise.
    fn perspective_for(&self, planar: bool) -> Result<bool, (String, String, String)> {
        Ok(match self.projection.as_deref() {
            None => !planar,
            Some("orthographic") => false,
            Some("perspective") => true,
            Some(other) => return Err(("camera.projection".into(), format!("{other:?}"), "\"orthographic\" or \"perspective\"".into())),
        })
    }

    /// Whether the fit frames the arm's whole reach (`fit = "reach"`).
    pub fn fits_reach(&self) -> bool {
        self.fit.as_deref() == Some("reach")
    }

    /// Whether frames seen through this camera show a planar arm from the
    /// top, orthographic (ghost and triads are then lifted toward the viewer).
    pub fn is_planar_top(&self, planar: bool) -> bool {
        planar && matches!(self.view_for(planar), Ok(View::Top)) && matches!(self.perspective_for(planar), Ok(false))
    }
}

impl Extent {
    /// The extent of `points` (balls of radius 0).
    pub fn of_points(points: &[Point3<f64>]) -> Extent {
        Extent { bounds: Bounds::of_points(points), balls: points.iter().map(|p| (*p, 0.0)).collect() }
    }
}

/// What a drawing covers: balls (centre, radius \[m\]) around the points
/// that must be in the frame, and their bounding box.
#[derive(Debug, Clone)]
pub struct Extent {
    /// Axis-aligned box of the balls.
    pub bounds: Bounds,
    /// The balls themselves (the camera fit projects these, not the box's
    /// corners, which in oblique views lie far outside the drawing).
    pub balls: Vec<(Point3<f64>, f64)>,
}

impl Default for Extent {
    fn default() -> Self {
        Extent { bounds: Bounds::of_points(std::iter::empty::<&Point3<f64>>()), balls: Vec::new() }
    }
}

/// The camera law of figures and of scenes with a `[camera]`: the spec's
/// overrides on top of the default view (planar: top view, orthographic;
/// spatial: isometric, perspective), fitted so the drawing's `extent` fills
/// `fill` (default 0.7) of a `w`×`h` frame. Errors: (field, value, rule).
pub fn fit_camera(spec: &CameraSpec, extent: &Extent, planar: bool, w: u32, h: u32) -> Result<Camera, (String, String, String)> {
    spec.validate()?;
    let bounds = &extent.bounds;
    let (view, perspective) = (spec.view_for(planar)?, spec.perspective_for(planar)?);
    let (mut back, up) = view.directions();
    let az = spec.azimuth.unwrap_or(0.0).to_radians();
    let el = spec.elevation.unwrap_or(0.0).to_radians();
    back = Rotation3::from_axis_angle(&Vector3::z_axis(), az) * back;
    let side = back.cross(&Vector3::z());
    if side.norm() > 1e-9 {
        // A positive rotation about back × z turns the eye toward +z (up).
        back = Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(side), el) * back;
    }
    let projection = if perspective { Projection::Perspective { fovy_rad: 35f64.to_radians() } } else { Projection::Orthographic { half_height: 1.0 } };
    let cam = Camera { eye: Point3::from(back * 10.0), target: Point3::origin(), up, projection };
    let fill = spec.fill.unwrap_or(0.7);
    let mut cam = cam.fit_bounds(bounds, w, h, 1.0 / fill - 1.0);
    let target = spec.target.map(|t| Point3::new(t[0], t[1], t[2]));
    if let Some(t) = target {
        // Look at the given point from the fitted direction and distance.
        let shift = t - cam.target;
        cam.eye += shift;
        cam.target = t;
    }
    if let (false, Some(d)) = (perspective, spec.distance) {
        return Err(("camera.distance".into(), format!("{d:?}"), "applies to a perspective camera only (this view is orthographic): size it by `fill`, or set projection = \"perspective\"".into()));
    }
    // A perspective camera at the distance the scene fixes is not scaled.
    if spec.distance.is_none() && !extent.balls.is_empty() {
        // Fit the drawing itself, not its box (whose corners in an oblique
        // view lie far outside it): a few fixed-point steps that scale the
        // view until the projected balls fill `fill` of the tighter image
        // dimension, re-centring the view on them (unless the
        // scene fixes the target: then the extent is measured from the
        // image centre, so the drawing fits around the target).
        for _ in 0..5 {
            let (mut x0, mut y0, mut x1, mut y1) = (f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
            for (c, r) in &extent.balls {
                for k in 0..6 {
                    let mut d = Vector3::zeros();
                    d[k / 2] = if k % 2 == 0 { *r } else { -*r };
                    let (x, y) = cam.project(&(c + d), w, h);
                    (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
                }
            }
            if target.is_some() {
                let (cx, cy) = (0.5 * w as f64, 0.5 * h as f64);
                let (hx, hy) = ((x0 - cx).abs().max((x1 - cx).abs()), (y0 - cy).abs().max((y1 - cy).abs()));
                (x0, x1, y0, y1) = (cx - hx, cx + hx, cy - hy, cy + hy);
            }
            let extent = ((x1 - x0) / w as f64).max((y1 - y0) / h as f64);
            if !(extent.is_finite() && extent > 1e-6) {
                break;
            }
            let factor = (extent / fill).clamp(0.5, 2.0);
            // Metres per pixel at the target's depth, for re-centring.
            let m_per_px = match cam.projection {
                Projection::Orthographic { half_height } => 2.0 * half_height / h as f64,
                Projection::Perspective { fovy_rad } => 2.0 * (cam.eye - cam.target).norm() * (0.5 * fovy_rad).tan() / h as f64,
            };
            if target.is_none() {
                // Shift by the projected centre's offset from the image centre.
                let (dx, dy) = (0.5 * (x0 + x1) - 0.5 * w as f64, 0.5 * (y0 + y1) - 0.5 * h as f64);
                let f = (cam.target - cam.eye).normalize();
                let right = f.cross(&cam.up).normalize();
                let up = right.cross(&f);
                let shift = (right * dx - up * dy) * m_per_px;
                cam.eye += shift;
                cam.target += shift;
            }
            match cam.projection {
                Projection::Orthographic { half_height } => cam.projection = Projection::Orthographic { half_height: half_height * factor },
                Projection::Perspective { .. } => {
                    let d = cam.eye - cam.target;
                    cam.eye = cam.target + d * factor;
                }
            }
        }
    }
    if let Some(distance) = spec.distance {
        let back = (cam.eye - cam.target).normalize();
        cam.eye = cam.target + back * distance;
    }
    Ok(cam)
}


#[cfg(test)]
mod tests {
    use super::*;
    use mechanics::transforms::Transform;
    use nalgebra::UnitQuaternion;

    #[test]
    fn a_camera_target_stays_centred_and_a_distance_is_kept() {
        // An arm-sized drawing: balls along a 1 m link from the origin.
        let mut extent = Extent::default();
        for k in 0..=10 {
            let p = Point3::new(0.1 * k as f64, 0.0, 0.05 * k as f64);
            extent.bounds.include_ball(&p, 0.05);
            extent.balls.push((p, 0.05));
        }
        let (w, h) = (1920, 1080);
        let spread = |cam: &Camera| {
            let (mut x0, mut y0, mut x1, mut y1) = (f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
            for (c, _) in &extent.balls {
                let (x, y) = cam.project(c, w, h);
                (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
            }
            (x0, y0, x1, y1)
        };
        for projection in ["perspective", "orthographic"] {
            let spec = CameraSpec { target: Some([0.0, 0.0, 0.0]), projection: Some(projection.into()), ..CameraSpec::default() };
            let cam = fit_camera(&spec, &extent, false, w, h).unwrap();
            // The target (an end of the drawing) projects to the image centre…
            let (x, y) = cam.project(&Point3::origin(), w, h);
            assert!((x - 960.0).abs() < 1e-6 && (y - 540.0).abs() < 1e-6, "{projection}: target at ({x}, {y})");
            // …and the drawing still fits around it, inside the frame.
            let (x0, y0, x1, y1) = spread(&cam);
            assert!(x0 > 0.0 && y0 > 0.0 && x1 < w as f64 && y1 < h as f64, "{projection}: {:?}", (x0, y0, x1, y1));
            let reach = ((x1 - 960.0).abs().max((x0 - 960.0).abs()) / 960.0).max((y1 - 540.0).abs().max((y0 - 540.0).abs()) / 540.0);
            assert!(reach > 0.5 && reach < 0.8, "{projection}: drawing reaches {reach:.2} of the half frame");
        }
        // A fixed distance is kept exactly, and moving closer enlarges the drawing.
        let at = |d: f64| fit_camera(&CameraSpec { distance: Some(d), ..CameraSpec::default() }, &extent, false, w, h).unwrap();
        let (near, far) = (at(2.0), at(4.0));
        assert!(((near.eye - near.target).norm() - 2.0).abs() < 1e-12 && ((far.eye - far.target).norm() - 4.0).abs() < 1e-12);
        let size = |c: &Camera| {
            let (x0, _, x1, _) = spread(c);
            x1 - x0
        };
        assert!(size(&near) > 1.8 * size(&far), "{} vs {}", size(&near), size(&far));
        // A positive elevation lifts the eye above the view's direction (front view: horizontal).
        for (el, above) in [(30.0f64, true), (-30.0, false)] {
            let cam = fit_camera(&CameraSpec { view: Some("front".into()), elevation: Some(el), ..CameraSpec::default() }, &extent, false, w, h).unwrap();
            let d = (cam.eye - cam.target).normalize();
            assert!((d.z - el.to_radians().sin()).abs() < 1e-9 && (d.z > 0.0) == above, "elevation {el}: eye direction {d:?}");
        }
        // Refused: a distance with an orthographic view or with fill, a bad target.
        let err = |spec: CameraSpec, planar: bool| fit_camera(&spec, &extent, planar, w, h).unwrap_err();
        assert_eq!(err(CameraSpec { distance: Some(2.0), projection: Some("orthographic".into()), ..CameraSpec::default() }, false).0, "camera.distance");
        assert!(err(CameraSpec { distance: Some(2.0), ..CameraSpec::default() }, true).2.contains("perspective"));
        assert!(err(CameraSpec { distance: Some(2.0), fill: Some(0.5), ..CameraSpec::default() }, false).2.contains("not both"));
        assert_eq!(err(CameraSpec { distance: Some(-1.0), ..CameraSpec::default() }, false).0, "camera.distance");
        assert_eq!(err(CameraSpec { target: Some([0.0, f64::NAN, 0.0]), ..CameraSpec::default() }, false).0, "camera.target");
    }

    #[test]
    fn links_with_model_geometry_are_drawn_as_their_shapes() {
        let boxed = LinkGeometry { origin: Transform::from_xyz_rpy(Vector3::new(0.2, 0.0, 0.0), mechanics::transforms::Rpy::new(0.0, 0.0, 0.0)), geometry: Geometry::Box { size: Vector3::new(0.4, 0.04, 0.1) } };
        let cylinder = LinkGeometry { origin: Transform::identity(), geometry: Geometry::Cylinder { radius: 0.03, length: 0.08 } };
        let shape = LinkShape {
            a: Point3::origin(),
            b: Point3::new(0.4, 0.0, 0.0),
            joint_anchor: Point3::origin(),
            joint_axis: Vector3::y(),
            geometry: vec![boxed, cylinder],
            visuals: Vec::new(),
        };
        let pose = Isometry3::from_parts(nalgebra::Translation3::new(1.0, 0.0, 0.5), UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.5));
        let list = arm_frame(&Isometry3::identity(), &[pose], &[pose], &ArmShapes::links(vec![shape]), &pose, 0.02, Vector3::zeros(), "t", FrameTime { t: 0.0, period: 0.1 }, TextSizes::for_height(480));
        let of = |style: Style| list.items.iter().filter(move |it| it.material.style == style).map(|it| &it.shape);
        // The body: the box at pose · (0.2, 0, 0) with half extents, the cylinder along the link's z; no capsule.
        let boxes: Vec<_> = of(Style::Solid).filter_map(|s| if let Shape::Cuboid { pose: p, half_extents } = s { Some((p, half_extents)) } else { None }).collect();
        let want = pose * Point3::new(0.2, 0.0, 0.0);
        assert!(boxes.iter().any(|(p, h)| (p.translation.vector - want.coords).norm() < 1e-12 && (*h - Vector3::new(0.2, 0.02, 0.05)).norm() < 1e-12), "{boxes:?}");
        let cyl = of(Style::Solid).find_map(|s| if let Shape::Cylinder { a, b, radius } = s { (*radius == 0.03).then_some((*a, *b)) } else { None }).expect("cylinder");
        assert!(((cyl.1 - cyl.0) - pose.rotation * Vector3::new(0.0, 0.0, 0.08)).norm() < 1e-12);
        assert!(!of(Style::Solid).any(|s| matches!(s, Shape::Capsule { .. })), "capsule drawn despite geometry");
        // The ghost repeats the shapes (translucent).
        assert_eq!(of(Style::Ghost).filter(|s| matches!(s, Shape::Cuboid { .. })).count(), 1);
    }

    #[test]
    fn visuals_are_drawn_in_their_colours_instead_of_the_collision_shapes_and_base_shapes_replace_the_block() {
        let boxed = LinkGeometry { origin: Transform::identity(), geometry: Geometry::Box { size: Vector3::new(0.4, 0.04, 0.1) } };
        let ball = LinkGeometry { origin: Transform::identity(), geometry: Geometry::Sphere { radius: 0.05 } };
        let shape = LinkShape {
            a: Point3::origin(),
            b: Point3::new(0.4, 0.0, 0.0),
            joint_anchor: Point3::origin(),
            joint_axis: Vector3::z(),
            geometry: vec![boxed.clone()],
            visuals: vec![Visual { shape: ball.clone(), rgba: Some([0.9, 0.3, 0.1, 0.5]) }, Visual { shape: ball.clone(), rgba: None }],
        };
        let shapes = ArmShapes { base: vec![(boxed, Some([0.2, 0.2, 0.2, 1.0]))], links: vec![shape], ghost_normals: Vec::new() }.with_normals();
        let pose = Isometry3::translation(0.0, 0.0, 0.3);
        let list = inset_list(&Isometry3::identity(), &[pose], &[pose], &shapes, 0.02, Vector3::zeros());
        let solids: Vec<&DrawItem> = list.items.iter().filter(|it| it.material.style == Style::Solid).collect();
        // Base: its box in its colour, no block; the link: two balls (its colour
        // opaque, then the link colour), its joint disc; the collision box is not drawn.
        assert_eq!(solids.len(), 4, "{solids:?}");
        assert!(matches!(solids[0].shape, Shape::Cuboid { half_extents, .. } if half_extents == Vector3::new(0.2, 0.02, 0.05)));
        assert_eq!(solids[0].material.color, Color::rgb(0.2, 0.2, 0.2));
        assert!(matches!(solids[1].shape, Shape::Sphere { radius, .. } if radius == 0.05));
        assert_eq!(solids[1].material.color, Color::rgb(0.9, 0.3, 0.1));
        assert_eq!(solids[2].material.color, link_color(0));
        assert!(matches!(solids[3].shape, Shape::Cylinder { .. }), "the joint disc");
        // The ghost repeats the visuals, grown by nothing at inset scale (inflate 1).
        let ghosts: Vec<&DrawItem> = list.items.iter().filter(|it| it.material.style == Style::Ghost).collect();
        assert_eq!(ghosts.len(), 2);
        // At frame scale the ghost of a shape is grown by (1.15 − 1) · radius; a mesh along its normals.
        let tetra = Geometry::Mesh {
            vertices: vec![Point3::origin(), Point3::new(1.0, 0.0, 0.0), Point3::new(0.0, 1.0, 0.0), Point3::new(0.0, 0.0, 1.0)],
            triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
        };
        let Shape::TriMesh { vertices, .. } = grown_shape(&Isometry3::identity(), &LinkGeometry { origin: Transform::identity(), geometry: tetra }, 0.01, None) else { panic!() };
        // The corner at the origin moves out along −(1, 1, 1)/√3 (its three faces' area-weighted normal).
        assert!((vertices[0].coords - Vector3::repeat(-0.01 / 3f64.sqrt())).norm() < 1e-12, "{:?}", vertices[0]);
        // The floor sits under the base's shapes (their lowest point in Σ0 here: −0.05 m).
        let mut fl = DrawList::default();
        floor(&mut fl, &Isometry3::identity(), &shapes, 0.02);
        let plane = fl.shadow.as_ref().expect("the floor's shadow plane").plane;
        assert!((plane.translation.vector.z + 0.05).abs() < 1e-12, "{plane:?}");
    }

    #[test]
    fn titles_are_readable_names_never_snake_case_ids() {
        for (id, title) in [
            ("rr_press_wall", "RR press wall"),
            ("parallel_3rrr_circle", "Parallel 3-RRR circle"),
            ("puma560_computed_torque", "Puma 560 computed torque"),
            ("joint_limits", "Joint limits"),
            ("ik_joint_pd", "IK joint PD"),
            ("iiwa14_computed_torque", "iiwa 14 computed torque"),
        ] {
            assert_eq!(humanise(id), title);
        }
        assert_eq!(title_of("rr_press_wall", &None), "RR press wall");
        assert_eq!(title_of("rr_press_wall", &Some("Pressing a wall".into())), "Pressing a wall");
    }
}
