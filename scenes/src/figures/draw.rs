//! Drawing helpers of the figure book: the analytic arm as a textbook stick
//! figure (links between successive joint points, revolute joints as discs,
//! prismatic joints as sleeves), frame triads with Σ labels, the camera of a
//! figure and the title block. World frame = the model's reference frame.

use mechanics::chain::{Data, JointKind, Model};
use mechanics::kinematics::fk::fk_all;
use mechanics::transforms::Transform;
use nalgebra::{Isometry3, Point3, Rotation3, UnitQuaternion, Vector3};
use renders::{Anchor, Bounds, Camera, Color, DrawList, Label, LabelPos, Material, Projection, Style, View};


use super::{CameraSpec, Ctx};
use crate::error::SceneError;

/// Colour of the base block and joint markers.
pub const JOINT_COLOR: Color = Color { r: 0.22, g: 0.22, b: 0.25, a: 1.0 };
/// Colour of force and moment arrows: a purple no frame axis uses (axes are red, green, blue).
pub const FORCE_COLOR: Color = Color { r: 0.58, g: 0.2, b: 0.74, a: 1.0 };

/// Subscript form of a number (`12` → `₁₂`), for Σᵢ, θᵢ, lᵢ labels.
pub fn sub(i: usize) -> String {
    i.to_string().chars().map(|c| char::from_u32(0x2080 + c.to_digit(10).unwrap_or(0)).unwrap_or(c)).collect()
}

/// Forward kinematics of every frame at `q` (errors name the field `field`).
pub fn frames_at(ctx: &Ctx, model: &Model, q: &[f64], field: &str) -> Result<Data, SceneError> {
    let mut data = Data::new(model);
    fk_all(model, &mut data, q).map_err(|e| ctx.invalid(field, format!("{q:?}"), e.to_string()))?;
    Ok(data)
}

/// Length scale of the arm \[m\]: the sum of the distances between
/// successive joint points and the hand at q = 0 (at least 0.1 m).
pub fn reach(model: &Model) -> f64 {
    let mut data = Data::new(model);
    if fk_all(model, &mut data, &vec![0.0; model.dof()]).is_err() {
        return 1.0;
    }
    let mut pts: Vec<Vector3<f64>> = data.joint_points.clone();
    pts.push(data.hand.pos);
    pts.windows(2).map(|w| (w[1] - w[0]).norm()).sum::<f64>().max(0.1)
}

/// True for a planar arm in the x–y plane at q = 0: every revolute axis along
/// world z, every prismatic axis in the plane, every joint point and the
/// hand at z = 0 (textbook top view, orthographic).
pub fn is_planar(model: &Model) -> bool {
    let mut data = Data::new(model);
    if fk_all(model, &mut data, &vec![0.0; model.dof()]).is_err() {
        return false;
    }
    let axes_ok = model.joints().iter().zip(&data.joint_axes).all(|(j, a)| match j.kind {
        JointKind::Revolute => a.x.abs() < 1e-9 && a.y.abs() < 1e-9,
        JointKind::Prismatic => a.z.abs() < 1e-9,
    });
    axes_ok && data.joint_points.iter().all(|p| p.z.abs() < 1e-9) && data.hand.pos.z.abs() < 1e-9
}

fn point(v: &Vector3<f64>) -> Point3<f64> {
    Point3::from(*v)
}

/// The frame `t` as a renders isometry.
pub fn iso(t: &Transform) -> Isometry3<f64> {
    t.to_isometry()
}

/// Rotation taking x to the unit vector `dir`.
fn along(dir: &Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::rotation_between(&Vector3::x(), dir).unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI))
}

/// Draws the arm whose frames are in `data` as a stick figure of link
/// `radius` \[m\]: a base block under Σ0, a capsule from each joint point to
/// the next (the last to the hand), revolute joints as discs along their
/// axis, prismatic joints as square sleeves. `link` gives each link's
/// material (e.g. the palette for the body, a ghost for an overlay).
pub fn arm(list: &mut DrawList, model: &Model, data: &Data, radius: f64, base: bool, link: impl Fn(usize) -> Material) {
    if base {
        let b = iso(&data.frames[0]) * Isometry3::translation(0.0, 0.0, -2.2 * radius);
        list.cuboid(b, Vector3::new(2.4 * radius, 2.4 * radius, radius), Material::solid(Color::rgb(0.62, 0.62, 0.65)));
    }
    let n = model.dof();
    for i in 0..n {
        let a = data.joint_points[i];
        let b = if i + 1 < n { data.joint_points[i + 1] } else { data.hand.pos };
        let m = link(i);
        if (b - a).norm() > 1e-9 {
            list.capsule(point(&a), point(&b), radius, m);
        }
        let axis = data.joint_axes[i];
        let joint = if m.style == Style::Ghost { Material::ghost(JOINT_COLOR.with_alpha(0.3)) } else { Material::solid(JOINT_COLOR) };
        match model.joints()[i].kind {
            JointKind::Revolute => {
                list.cylinder(point(&(a - axis * 1.1 * radius)), point(&(a + axis * 1.1 * radius)), 1.45 * radius, joint);
            }
            JointKind::Prismatic => {
                let pose = Isometry3::from_parts(a.into(), along(&axis));
                list.cuboid(pose, Vector3::new(2.2 * radius, 1.5 * radius, 1.5 * radius), joint);
            }
        }
    }
}

/// A frame triad of `length` \[m\] at `t` with the label `name` next to its
/// origin (`size` px), shaft radius 5 % of the length.
pub fn triad(list: &mut DrawList, t: &Transform, length: f64, name: &str, size: f32, style: Style) {
    list.triad(&iso(t), length, 0.05 * length, style);
    if !name.is_empty() {
        list.label(Label {
            text: name.into(),
            pos: LabelPos::World { point: point(&t.pos), offset_px: (-0.35 * size as f64, 0.35 * size as f64) },
            anchor: Anchor::TopRight,
            size_px: size,
            color: Color::BLACK,
            background: Some(Color::WHITE.with_alpha(0.7)),
        });
    }
}

/// Title (and subtitle) of the figure at the top centre.
pub fn title_block(list: &mut DrawList, ctx: &Ctx) {
    let (title, label, _) = ctx.text_sizes();
    list.title(&ctx.scene.title, title);
    if let Some(sub) = &ctx.scene.subtitle {
        list.label(
            Label::new(sub.clone(), LabelPos::Relative { fx: 0.5, fy: 0.0, offset_px: (0.0, 1.75 * title as f64) }, 0.8 * label)
                .anchored(Anchor::TopCenter)
                .colored(Color::DARK_GREY),
        );
    }
}

/// Lines of text in the bottom-left corner (tables, legends), `size` px.
pub fn corner_text(list: &mut DrawList, lines: &[String], size: f32, corner: Anchor) {
    let (fx, fy, ox, oy) = match corner {
        Anchor::BottomRight => (1.0, 1.0, -0.6, -0.6),
        Anchor::TopLeft => (0.0, 0.0, 0.6, 0.6),
        Anchor::TopRight => (1.0, 0.0, -0.6, 0.6),
        _ => (0.0, 1.0, 0.6, -0.6),
    };
    list.label(Label {
        text: lines.join("\n"),
        pos: LabelPos::Relative { fx, fy, offset_px: (ox * size as f64, oy * size as f64) },
        anchor: corner,
        size_px: size,
        color: Color::BLACK,
        background: Some(Color::WHITE.with_alpha(0.85)),
    });
}

/// The camera of a figure: `[camera]` overrides on top of the default view
/// (planar: top view, orthographic; spatial: isometric, perspective), fitted
/// so the drawing's `bounds` fill `fill` (default 0.7) of the frame.
pub fn camera(ctx: &Ctx, spec: &CameraSpec, extent: &Extent, planar: bool) -> Result<Camera, SceneError> {
    let bounds = &extent.bounds;
    let view = match spec.view.as_deref() {
        None => {
            if planar {
                View::Top
            } else {
                View::Iso
            }
        }
        Some("top") => View::Top,
        Some("front") => View::Front,
        Some("side") => View::Side,
        Some("iso") => View::Iso,
        Some(other) => return Err(ctx.invalid("camera.view", format!("{other:?}"), "one of \"top\", \"front\", \"side\", \"iso\"")),
    };
    let perspective = match spec.projection.as_deref() {
        None => !planar,
        Some("orthographic") => false,
        Some("perspective") => true,
        Some(other) => return Err(ctx.invalid("camera.projection", format!("{other:?}"), "\"orthographic\" or \"perspective\"")),
    };
    let (mut back, up) = view.directions();
    let az = spec.azimuth.unwrap_or(0.0).to_radians();
    let el = spec.elevation.unwrap_or(0.0).to_radians();
    if !(az.is_finite() && el.is_finite() && el.abs() < 1.5) {
        return Err(ctx.invalid("camera", format!("azimuth {az}, elevation {el}"), "finite angles in degrees, |elevation| < 86°"));
    }
    back = Rotation3::from_axis_angle(&Vector3::z_axis(), az) * back;
    let side = back.cross(&Vector3::z());
    if side.norm() > 1e-9 {
        back = Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(side), -el) * back;
    }
    let projection = if perspective { Projection::Perspective { fovy_rad: 35f64.to_radians() } } else { Projection::Orthographic { half_height: 1.0 } };
    let cam = Camera { eye: Point3::from(back * 10.0), target: Point3::origin(), up, projection };
    let fill = spec.fill.unwrap_or(0.7);
    let (w, h) = (ctx.scene.output.width, ctx.scene.output.height);
    let mut cam = cam.fit_bounds(bounds, w, h, 1.0 / fill - 1.0);
    if !extent.balls.is_empty() {
        // Fit the drawing itself, not its box (whose corners in an oblique
        // view lie far outside it): a few fixed-point steps that scale the
        // view until the projected balls fill `fill` of the tighter image
        // dimension, re-centring orthographic views on them.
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
            let extent = ((x1 - x0) / w as f64).max((y1 - y0) / h as f64);
            if !(extent.is_finite() && extent > 1e-6) {
                break;
            }
            let factor = (extent / fill).clamp(0.5, 2.0);
            match cam.projection {
                Projection::Orthographic { half_height } => {
                    // Shift by the projected centre's offset from the image centre.
                    let px_per_m = h as f64 / (2.0 * half_height);
                    let (dx, dy) = (0.5 * (x0 + x1) - 0.5 * w as f64, 0.5 * (y0 + y1) - 0.5 * h as f64);
                    let f = (cam.target - cam.eye).normalize();
                    let right = f.cross(&cam.up).normalize();
                    let up = right.cross(&f);
                    let shift = right * (dx / px_per_m) - up * (dy / px_per_m);
                    cam.eye += shift;
                    cam.target += shift;
                    cam.projection = Projection::Orthographic { half_height: half_height * factor };
                }
                Projection::Perspective { .. } => {
                    let d = cam.eye - cam.target;
                    cam.eye = cam.target + d * factor;
                }
            }
        }
    }
    Ok(cam)
}

/// Renders `list` with `camera` into `<dir>/<file>` (PNG) and returns the image.
pub fn render(ctx: &mut Ctx, list: &DrawList, camera: &Camera, file: &str) -> Result<renders::image::RgbaImage, SceneError> {
    let (w, h) = (ctx.scene.output.width, ctx.scene.output.height);
    let scene = ctx.scene.name.clone();
    let render_err = |source| SceneError::Render { scene: scene.clone(), source };
    let img = ctx.renderer.get(w, h).map_err(render_err)?.render(list, camera).map_err(render_err)?;
    renders::save_png_atomic(&img, &ctx.dir.join(file)).map_err(render_err)?;
    Ok(img)
}

/// Saves a plot as `<stem>.png` and `<stem>.svg`; returns both file names.
pub fn save_plot(ctx: &Ctx, stem: &str, png: impl Fn(&std::path::Path) -> Result<(), renders::plot::PlotError>) -> Result<Vec<String>, SceneError> {
    let mut files = Vec::new();
    for ext in ["png", "svg"] {
        let name = format!("{stem}.{ext}");
        png(&ctx.dir.join(&name)).map_err(|source| SceneError::Plot { scene: ctx.scene.name.clone(), plot: name.clone(), source })?;
        files.push(name);
    }
    Ok(files)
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

impl Extent {
    /// Adds the ball of `radius` \[m\] around `c`.
    pub fn include_ball(&mut self, c: &Point3<f64>, radius: f64) {
        self.bounds.include_ball(c, radius);
        self.balls.push((*c, radius));
    }

    /// Adds everything of `other`.
    pub fn extend(&mut self, other: Extent) {
        for (c, r) in other.balls {
            self.include_ball(&c, r);
        }
    }
}

/// The extent of every frame origin and the hand of `data`, padded by `pad` \[m\].
pub fn arm_extent(data: &Data, pad: f64) -> Extent {
    let mut b = Extent::default();
    for p in data.joint_points.iter().chain(std::iter::once(&data.hand.pos)) {
        b.include_ball(&point(p), pad);
    }
    for f in &data.frames {
        b.include_ball(&point(&f.pos), pad);
    }
    b
}
