//! Drawing helpers of the figure book: the analytic arm as a textbook stick
//! figure (links between successive joint points, revolute joints as discs,
//! prismatic joints as sleeves), frame triads with Σ labels, the camera of a
//! figure and the title block. World frame = the model's reference frame.

use mechanics::chain::{Data, JointKind, Model};
use mechanics::kinematics::fk::fk_all;
use mechanics::transforms::Transform;
use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use renders::{Anchor, Camera, Color, DrawList, Label, LabelPos, Material, Style};


use super::Ctx;
pub use crate::draw::{CameraSpec, Extent};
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

/// The camera of a figure ([`crate::draw::fit_camera`] of its `[camera]`),
/// errors naming the figure's field.
pub fn camera(ctx: &Ctx, spec: &CameraSpec, extent: &Extent, planar: bool) -> Result<Camera, SceneError> {
    let (w, h) = (ctx.scene.output.width, ctx.scene.output.height);
    crate::draw::fit_camera(spec, extent, planar, w, h).map_err(|(field, value, rule)| ctx.invalid(&field, value, rule))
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


impl Extent {
    /// Adds the ball of `radius` \[m\] around `c`.
    pub fn include_ball(&mut self, c: &Point3<f64>, radius: f64) {
        self.bounds.include_ball(c, radius);
        self.balls.push((*c, radius));
    }

    /// Adds a frame triad of `length` \[m\] at `t` (its origin and its three
    /// arrow tips, with the arrow heads' size), so a fit keeps it in frame.
    pub fn include_triad(&mut self, t: &Transform, length: f64) {
        for k in 0..3 {
            self.include_ball(&Point3::from(t.pos + t.rot.column(k) * length), 0.15 * length);
        }
        self.include_ball(&Point3::from(t.pos), 0.15 * length);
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
