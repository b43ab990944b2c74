//! Figures of chapters 2–4 (and the arm drawings of §1.2, §3.4): frames
//! placed by rotations ([`Frames`]), the arm with its DH frames
//! ([`ArmPose`]), every IK branch ([`IkBranches`]), planar workspaces
//! ([`Workspace`]), velocity and force ellipses ([`Ellipses`]) and the
//! twist/wrench transfer on one body ([`Transfer`]). Each computes its check
//! figures from a path independent of the code it draws with.

use mechanics::chain::{JointKind, Model, Placement};
use mechanics::ik::{solve_all, Structure};
use mechanics::kinematics::jacobian::jacobian;
use mechanics::kinematics::singularity::{manipulability, velocity_ellipsoid};
use mechanics::transforms::{rot_from_rpy, rpy_from_rot, wrap_angle, Rpy, Transform};
use nalgebra::{DMatrix, Matrix3, Matrix4, Point3, Vector3, Vector6};
use renders::plot::{LinePlot, Series};
use renders::{Anchor, Color, DrawList, Label, LabelPos, Material, Style};
use serde::Deserialize;

use super::draw::{self, sub, FORCE_COLOR};
use super::{Ctx, Made};
use crate::error::SceneError;

// ---------------------------------------------------------------------------
// Independent 4×4 homogeneous matrices (textbook formulas written out), the
// reference the drawn frames are checked against.
// ---------------------------------------------------------------------------

fn hrot(axis: char, a: f64) -> Matrix4<f64> {
    let (s, c) = a.sin_cos();
    match axis {
        'x' => Matrix4::new(1.0, 0.0, 0.0, 0.0, 0.0, c, -s, 0.0, 0.0, s, c, 0.0, 0.0, 0.0, 0.0, 1.0),
        'y' => Matrix4::new(c, 0.0, s, 0.0, 0.0, 1.0, 0.0, 0.0, -s, 0.0, c, 0.0, 0.0, 0.0, 0.0, 1.0),
        _ => Matrix4::new(c, -s, 0.0, 0.0, s, c, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0),
    }
}

fn htrans(v: &Vector3<f64>) -> Matrix4<f64> {
    let mut m = Matrix4::identity();
    m[(0, 3)] = v.x;
    m[(1, 3)] = v.y;
    m[(2, 3)] = v.z;
    m
}

/// Rodrigues' rotation about a unit `axis` by `a`, as a 4×4.
fn haxis(axis: &Vector3<f64>, a: f64) -> Matrix4<f64> {
    let k = Matrix3::new(0.0, -axis.z, axis.y, axis.z, 0.0, -axis.x, -axis.y, axis.x, 0.0);
    let r = Matrix3::identity() + k * a.sin() + k * k * (1.0 - a.cos());
    let mut m = Matrix4::identity();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&r);
    m
}

fn max_diff(t: &Transform, m: &Matrix4<f64>) -> f64 {
    (t.to_homogeneous() - m).abs().max()
}

/// The link frames Σ0…Σn of `model` at `q` by multiplying the textbook 4×4
/// matrices of each row (standard DH Rz Tz Tx Rx, modified DH Rx Tx Rz Tz, or
/// origin · Rot/Trans(axis)) — independent of the chain's own FK code.
pub fn frames_by_table(model: &Model, q: &[f64]) -> Vec<Matrix4<f64>> {
    let mut t = model.base().to_homogeneous();
    let mut out = vec![t];
    for (j, &qi) in model.joints().iter().zip(q) {
        let var = qi + j.offset;
        let revolute = j.kind == JointKind::Revolute;
        let a = match j.placement {
            Placement::StandardDh { a, alpha, d, theta } => {
                let (th, d) = if revolute { (theta + var, d) } else { (theta, d + var) };
                hrot('z', th) * htrans(&Vector3::new(0.0, 0.0, d)) * htrans(&Vector3::new(a, 0.0, 0.0)) * hrot('x', alpha)
            }
            Placement::ModifiedDh { a, alpha, d, theta } => {
                let (th, d) = if revolute { (theta + var, d) } else { (theta, d + var) };
                hrot('x', alpha) * htrans(&Vector3::new(a, 0.0, 0.0)) * hrot('z', th) * htrans(&Vector3::new(0.0, 0.0, d))
            }
            Placement::Origin { origin, axis } => {
                let motion = if revolute { haxis(&axis, var) } else { htrans(&(axis.into_inner() * var)) };
                origin.to_homogeneous() * motion
            }
        };
        t *= a;
        out.push(t);
    }
    out
}

// ---------------------------------------------------------------------------
// Frames (§2)
// ---------------------------------------------------------------------------

/// `kind = "frames"`: frames placed by rotations and translations, each
/// relative to the world or to a `parent` frame (§2.1–§2.2.3).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Frames {
    /// The frames, in drawing order (a parent before its children).
    pub frame: Vec<FrameSpec>,
    /// Triad length \[m\] (default 1).
    #[serde(default = "one")]
    pub length: f64,
}

fn one() -> f64 {
    1.0
}

/// One frame of a [`Frames`] figure: pose = parent · Trans(xyz) · R, with R
/// the product of `rotations` (each `[axis, degrees]` about the current
/// axes, left to right) or the RPY angles `rpy` \[deg\] (R = Rz(yaw) Ry(pitch) Rx(roll)).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrameSpec {
    /// Label, e.g. `Σ_A` written as `"Σᴬ"` or `"Σ₁"`.
    pub name: String,
    /// Name of the frame this one is placed in (default: the world).
    #[serde(default)]
    pub parent: Option<String>,
    /// Translation in the parent frame \[m\].
    #[serde(default)]
    pub xyz: [f64; 3],
    /// Elementary rotations `[["z", 30.0], ["x", -45.0]]` about the current axes \[deg\].
    #[serde(default)]
    pub rotations: Vec<(String, f64)>,
    /// Roll, pitch, yaw \[deg\] (instead of `rotations`).
    #[serde(default)]
    pub rpy: Option<[f64; 3]>,
    /// Drawn translucent (e.g. the frame before the rotation).
    #[serde(default)]
    pub faded: bool,
    /// Draw the translation vector from the parent's origin as an arrow.
    #[serde(default)]
    pub arrow: bool,
}

impl Frames {
    pub(crate) fn make(&self, ctx: &mut Ctx) -> Result<Made, SceneError> {
        if self.frame.is_empty() {
            return Err(ctx.invalid("figure.frame", "[]", "give at least one [[figure.frame]]"));
        }
        if !(self.length > 0.0 && self.length.is_finite()) {
            return Err(ctx.invalid("figure.length", self.length, "a triad length > 0 m"));
        }
        let (_, label, small) = ctx.text_sizes();
        let mut poses: Vec<(String, Transform, Matrix4<f64>)> = Vec::new();
        let mut list = DrawList::default();
        let (mut homogeneous, mut ortho, mut rpy_trip): (f64, f64, f64) = (0.0, 0.0, 0.0);
        let mut bounds = draw::Extent::default();
        for (i, f) in self.frame.iter().enumerate() {
            let field = format!("figure.frame[{i}]");
            let (parent, parent_h) = match &f.parent {
                None => (Transform::identity(), Matrix4::identity()),
                Some(p) => match poses.iter().find(|(n, _, _)| n == p) {
                    Some((_, t, h)) => (*t, *h),
                    None => return Err(ctx.invalid(&format!("{field}.parent"), format!("{p:?}"), "name a frame listed before this one")),
                },
            };
            let (rot, rot_h) = if let Some([r, p, y]) = f.rpy {
                if !f.rotations.is_empty() {
                    return Err(ctx.invalid(&field, "rpy and rotations", "give one of `rpy` or `rotations`"));
                }
                let rpy = Rpy::new(r.to_radians(), p.to_radians(), y.to_radians());
                let rot = rot_from_rpy(rpy);
                let back = rpy_from_rot(&rot);
                rpy_trip = rpy_trip.max((rot_from_rpy(back) - rot).abs().max());
                (rot, hrot('z', rpy.yaw) * hrot('y', rpy.pitch) * hrot('x', rpy.roll))
            } else {
                let mut rot = Matrix3::identity();
                let mut h = Matrix4::identity();
                for (k, (axis, deg)) in f.rotations.iter().enumerate() {
                    let a = deg.to_radians();
                    let r = match axis.as_str() {
                        "x" => mechanics::transforms::rot_x(a),
                        "y" => mechanics::transforms::rot_y(a),
                        "z" => mechanics::transforms::rot_z(a),
                        other => return Err(ctx.invalid(&format!("{field}.rotations[{k}]"), format!("{other:?}"), "axis \"x\", \"y\" or \"z\"")),
                    };
                    if !a.is_finite() {
                        return Err(ctx.invalid(&format!("{field}.rotations[{k}]"), deg, "a finite angle in degrees"));
                    }
                    rot *= r;
                    h *= hrot(axis.chars().next().unwrap_or('z'), a);
                }
                (rot, h)
            };
            let xyz = Vector3::from(f.xyz);
            if !xyz.iter().all(|v| v.is_finite()) {
                return Err(ctx.invalid(&format!("{field}.xyz"), format!("{:?}", f.xyz), "finite coordinates in m"));
            }
            let t = parent * Transform::new(rot, xyz);
            let h = parent_h * htrans(&xyz) * rot_h;
            homogeneous = homogeneous.max(max_diff(&t, &h));
            ortho = ortho.max((t.rot.transpose() * t.rot - Matrix3::identity()).abs().max());
            let style = if f.faded { Style::Ghost } else { Style::Solid };
            draw::triad(&mut list, &t, self.length, &f.name, label, style);
            if f.arrow {
                let from = Point3::from(parent.pos);
                let to = Point3::from(t.pos);
                if (to - from).norm() > 1e-9 {
                    list.arrow(from, to, 0.025 * self.length, Material::solid(Color::DARK_GREY));
                    let mid = from + (to - from) * 0.5;
                    list.label(Label::new(format!("p = ({:.2}, {:.2}, {:.2}) m", f.xyz[0], f.xyz[1], f.xyz[2]), LabelPos::World { point: mid, offset_px: (0.0, -0.4 * small as f64) }, small).anchored(Anchor::BottomCenter).colored(Color::DARK_GREY));
                }
            }
            bounds.include_triad(&t, self.length);
            poses.push((f.name.clone(), t, h));
        }
        draw::title_block(&mut list, ctx);
        draw::corner_text(&mut list, &["axes: x red, y green, z blue".to_string()], small, Anchor::BottomLeft);
        let camera = draw::camera(ctx, &ctx.scene.camera.clone(), &bounds, false)?;
        draw::render(ctx, &list, &camera, "figure.png")?;
        let mut made = Made { files: vec!["figure.png".into()], ..Made::default() };
        made.figures.insert("max_homogeneous_error".into(), homogeneous);
        made.figures.insert("max_orthonormality_error".into(), ortho);
        made.figures.insert("max_rpy_roundtrip_error".into(), rpy_trip);
        Ok(made)
    }
}

// ---------------------------------------------------------------------------
// Arm poses (§1.2, §3.1–§3.4)
// ---------------------------------------------------------------------------

/// `kind = "arm_pose"`: the arm in one or more poses (the first solid, the
/// others translucent), with its frames, joint variables, link lengths and
/// DH table labelled.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmPose {
    /// Joint configurations \[rad or m\] (default: the home pose q = 0).
    #[serde(default)]
    pub poses: Vec<Vec<f64>>,
    /// Which frames to draw: `"all"` (Σ0…Σn and Σe, default), `"ends"` (Σ0 and Σe) or `"none"`.
    #[serde(default = "all")]
    pub frames: String,
    /// Print the joint table (DH rows or origin + axis) in a corner.
    #[serde(default)]
    pub table: bool,
    /// Label each joint with its variable θᵢ / dᵢ and its value.
    #[serde(default)]
    pub joint_labels: bool,
    /// Label each link with its length lᵢ.
    #[serde(default)]
    pub link_labels: bool,
    /// Draw the hand's path through the poses.
    #[serde(default)]
    pub trail: bool,
}

fn all() -> String {
    "all".into()
}

/// The joint table as text lines (one row per joint).
fn table_lines(model: &Model) -> Vec<String> {
    let deg = |x: f64| format!("{:.0}°", x.to_degrees());
    let mut lines = Vec::new();
    let dh = model.joints().iter().all(|j| matches!(j.placement, Placement::StandardDh { .. }));
    let mdh = model.joints().iter().all(|j| matches!(j.placement, Placement::ModifiedDh { .. }));
    if dh || mdh {
        lines.push(format!("{}  i    aᵢ [m]     αᵢ      dᵢ [m]    θᵢ", if dh { "standard DH" } else { "modified DH" }));
    } else {
        lines.push("joint  origin xyz [m]              axis".into());
    }
    for (i, j) in model.joints().iter().enumerate() {
        let var = if j.kind == JointKind::Revolute { format!("θ{}", sub(i + 1)) } else { format!("d{}", sub(i + 1)) };
        lines.push(match j.placement {
            Placement::StandardDh { a, alpha, d, theta } | Placement::ModifiedDh { a, alpha, d, theta } => {
                let (dv, tv) = if j.kind == JointKind::Revolute {
                    (format!("{d:.4}"), if theta == 0.0 { var } else { format!("{var} + {}", deg(theta)) })
                } else {
                    (if d == 0.0 { var } else { format!("{var} + {d:.3}") }, deg(theta))
                };
                format!("{:>14}  {:<9.4}  {:<6}  {:<8}  {}", i + 1, a, deg(alpha), dv, tv)
            }
            Placement::Origin { origin, axis } => format!(
                "{:>5}  ({:.3}, {:.3}, {:.3})   ({:.2}, {:.2}, {:.2}) {var}",
                i + 1,
                origin.pos.x,
                origin.pos.y,
                origin.pos.z,
                axis.x,
                axis.y,
                axis.z
            ),
        });
    }
    lines
}

impl ArmPose {
    pub(crate) fn make(&self, ctx: &mut Ctx) -> Result<Made, SceneError> {
        let model = ctx.model()?;
        let n = model.dof();
        let poses = if self.poses.is_empty() { vec![vec![0.0; n]] } else { self.poses.clone() };
        let (_, label, small) = ctx.text_sizes();
        let reach = draw::reach(&model);
        let radius = ctx.scene.mechanism.as_ref().and_then(|m| m.link_radius).unwrap_or(0.02 * reach);
        let planar = draw::is_planar(&model);
        let mut list = DrawList::default();
        let mut bounds = draw::Extent::default();
        let mut all = Vec::new();
        for (k, q) in poses.iter().enumerate() {
            let data = draw::frames_at(ctx, &model, q, &format!("figure.poses[{k}]"))?;
            let material = |i: usize| {
                if k == 0 {
                    Material::solid(crate::draw::link_color(i))
                } else {
                    Material::ghost(crate::draw::link_color(i).with_alpha(0.3))
                }
            };
            draw::arm(&mut list, &model, &data, radius, k == 0, material);
            bounds.extend(draw::arm_extent(&data, 3.0 * radius));
            all.push(data);
        }
        let first = &all[0];
        let triad = (0.12 * reach).max(3.0 * radius);
        let lift = if planar { Vector3::new(0.0, 0.0, 3.0 * radius) } else { Vector3::zeros() };
        let lifted = |t: &Transform| Transform::new(t.rot, t.pos + lift);
        match self.frames.as_str() {
            "all" => {
                // Frames with one origin (a spherical wrist, a tool at the
                // flange) share one label and get shorter triads, so each
                // stays visible.
                let mut named: Vec<(Transform, String)> = first.frames.iter().enumerate().map(|(i, f)| (*f, format!("Σ{}", sub(i)))).collect();
                named.push((first.hand, "Σₑ".to_string()));
                for (k, (f, name)) in named.iter().enumerate() {
                    let same: Vec<&String> = named[..k].iter().filter(|(g, _)| (g.pos - f.pos).norm() < 1e-6 * reach).map(|(_, n)| n).collect();
                    let later = named[k + 1..].iter().filter(|(g, _)| (g.pos - f.pos).norm() < 1e-6 * reach).map(|(_, n)| n.as_str());
                    let text = if same.is_empty() { std::iter::once(name.as_str()).chain(later).collect::<Vec<_>>().join(", ") } else { String::new() };
                    let shrink = same.len() as f64;
                    let length = triad * (1.0 - 0.18 * shrink).max(0.3);
                    draw::triad(&mut list, &lifted(f), length, &text, label, Style::Solid);
                    bounds.include_triad(&lifted(f), length);
                }
            }
            "ends" => {
                draw::triad(&mut list, &lifted(&first.frames[0]), triad, "Σ₀", label, Style::Solid);
                draw::triad(&mut list, &lifted(&first.hand), 0.8 * triad, "Σₑ", label, Style::Solid);
                bounds.include_triad(&lifted(&first.frames[0]), triad);
                bounds.include_triad(&lifted(&first.hand), 0.8 * triad);
            }
            "none" => {}
            other => return Err(ctx.invalid("figure.frames", format!("{other:?}"), "\"all\", \"ends\" or \"none\"")),
        }
        let q0 = &poses[0];
        if self.joint_labels {
            for (i, j) in model.joints().iter().enumerate() {
                let (name, value) = if j.kind == JointKind::Revolute {
                    (format!("θ{}", sub(i + 1)), format!("{:.0}°", q0[i].to_degrees()))
                } else {
                    (format!("d{}", sub(i + 1)), format!("{:.2} m", q0[i]))
                };
                let p = Point3::from(first.joint_points[i] + lift);
                list.label(Label::new(format!("{name} = {value}"), LabelPos::World { point: p, offset_px: (0.8 * label as f64, 0.6 * label as f64) }, small).anchored(Anchor::TopLeft).colored(Color::DARK_GREY).with_background(Color::WHITE.with_alpha(0.7)));
            }
        }
        if self.link_labels {
            for i in 0..n {
                let a = first.joint_points[i];
                let b = if i + 1 < n { first.joint_points[i + 1] } else { first.hand.pos };
                let l = (b - a).norm();
                if l > 1e-9 {
                    let mid = Point3::from(0.5 * (a + b) + lift);
                    list.label(Label::new(format!("l{} = {l:.3} m", sub(i + 1)), LabelPos::World { point: mid, offset_px: (0.0, -0.8 * label as f64) }, small).anchored(Anchor::BottomCenter).with_background(Color::WHITE.with_alpha(0.7)));
                }
            }
        }
        if self.trail && all.len() > 1 {
            let pts: Vec<Point3<f64>> = all.iter().map(|d| Point3::from(d.hand.pos + lift)).collect();
            list.polyline(pts, 0.25 * radius, Material::solid(Color::DARK_GREY));
        }
        if self.table {
            draw::corner_text(&mut list, &table_lines(&model), small, Anchor::BottomLeft);
        }
        draw::title_block(&mut list, ctx);
        let camera = draw::camera(ctx, &ctx.scene.camera.clone(), &bounds, planar)?;
        let (w, h) = (ctx.scene.output.width, ctx.scene.output.height);
        // Check: the drawn frame origins (the chain's FK) against the frames
        // multiplied out from the joint table, in metres and in pixels.
        let (mut err_m, mut err_px): (f64, f64) = (0.0, 0.0);
        for (q, data) in poses.iter().zip(&all) {
            for (f, m) in data.frames.iter().zip(frames_by_table(&model, q)) {
                err_m = err_m.max(max_diff(f, &m));
                let p = Point3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]);
                let (x0, y0) = camera.project(&Point3::from(f.pos), w, h);
                let (x1, y1) = camera.project(&p, w, h);
                err_px = err_px.max((x0 - x1).hypot(y0 - y1));
            }
        }
        draw::render(ctx, &list, &camera, "figure.png")?;
        let mut made = Made { files: vec!["figure.png".into()], ..Made::default() };
        // How far apart the poses put the hand (0 for a self-motion: every
        // pose on one hand position), in m.
        let spread = all.iter().map(|d| (d.hand.pos - all[0].hand.pos).norm()).fold(0.0, f64::max);
        made.figures.insert("max_hand_spread".into(), spread);
        made.figures.insert("max_dh_frame_error".into(), err_m);
        made.figures.insert("max_dh_frame_error_px".into(), err_px);
        Ok(made)
    }
}

// ---------------------------------------------------------------------------
// IK branches (§3.3)
// ---------------------------------------------------------------------------

/// `kind = "ik_branches"`: every IK solution for one hand pose overlaid,
/// one colour per branch. The pose is the FK of `q`, or `xyz` (+ `rpy` \[deg\]).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IkBranches {
    /// Configuration whose hand pose is the target \[rad or m\].
    #[serde(default)]
    pub q: Option<Vec<f64>>,
    /// Target hand position \[m\] (instead of `q`).
    #[serde(default)]
    pub xyz: Option<[f64; 3]>,
    /// Target hand orientation, roll/pitch/yaw \[deg\] (with `xyz`).
    #[serde(default)]
    pub rpy: Option<[f64; 3]>,
}

impl IkBranches {
    pub(crate) fn make(&self, ctx: &mut Ctx) -> Result<Made, SceneError> {
        let model = ctx.model()?;
        let target = match (&self.q, &self.xyz) {
            (Some(q), None) => model.fkine(q).map_err(|e| ctx.invalid("figure.q", format!("{q:?}"), e.to_string()))?,
            (None, Some(p)) => {
                let r = self.rpy.unwrap_or([0.0; 3]).map(f64::to_radians);
                Transform::from_xyz_rpy(Vector3::from(*p), Rpy::new(r[0], r[1], r[2]))
            }
            _ => return Err(ctx.invalid("figure", "q/xyz", "give `q` (target = its hand pose) or `xyz` (+ `rpy`)")),
        };
        let (_, label, small) = ctx.text_sizes();
        let (method, sols) = solve_all(&model, &target).map_err(|e| ctx.invalid("figure", "target", format!("{e}: choose a reachable hand pose")))?;
        let full_pose = Structure::recognise(&model).map(|s| s.full_pose()).unwrap_or(model.dof() >= 6);
        let reach = draw::reach(&model);
        let radius = ctx.scene.mechanism.as_ref().and_then(|m| m.link_radius).unwrap_or(0.018 * reach);
        let planar = draw::is_planar(&model);
        let mut list = DrawList::default();
        let mut bounds = draw::Extent::default();
        let mut fk_err: f64 = 0.0;
        let mut lines = Vec::new();
        for (k, q) in sols.iter().enumerate() {
            let data = draw::frames_at(ctx, &model, q, "figure")?;
            let c = Color::palette(k);
            let lift = if planar { k as f64 * 0.1 * radius } else { 0.0 };
            let lifted = |d: &mechanics::chain::Data| {
                let mut d = d.clone();
                for p in d.joint_points.iter_mut() {
                    p.z += lift;
                }
                d.hand.pos.z += lift;
                d
            };
            let style = if k == 0 { Material::solid(c) } else { Material::ghost(c.with_alpha(0.5)) };
            draw::arm(&mut list, &model, &lifted(&data), radius, k == 0, |_| style);
            bounds.extend(draw::arm_extent(&data, 3.0 * radius));
            let t = data.hand;
            fk_err = fk_err.max(if full_pose { t.max_abs_diff(&target) } else { (t.pos - target.pos).abs().max() });
            let qs: Vec<String> = q.iter().map(|v| format!("{:.0}°", v.to_degrees())).collect();
            lines.push((format!("branch {}: ({})", k + 1, qs.join(", ")), c));
        }
        let mut sep = f64::INFINITY;
        for a in 0..sols.len() {
            for b in a + 1..sols.len() {
                let d = sols[a].iter().zip(&sols[b]).map(|(x, y)| wrap_angle(x - y).abs()).fold(0.0, f64::max);
                sep = sep.min(d);
            }
        }
        if sols.len() < 2 {
            sep = 0.0;
        }
        draw::triad(&mut list, &target, 0.12 * reach, "target", label, Style::Solid);
        bounds.include_triad(&target, 0.12 * reach);
        for (k, (text, c)) in lines.iter().enumerate().rev() {
            let y = -(0.6 + 1.3 * (lines.len() - 1 - k) as f64) * small as f64;
            list.label(Label::new(text.clone(), LabelPos::Relative { fx: 0.0, fy: 1.0, offset_px: (0.6 * small as f64, y) }, small).anchored(Anchor::BottomLeft).colored(*c).with_background(Color::WHITE.with_alpha(0.85)));
        }
        let how = match method {
            mechanics::ik::IkMethod::ClosedForm => "closed form",
            mechanics::ik::IkMethod::Numerical => "numerical",
        };
        draw::corner_text(&mut list, &[format!("{} solutions ({how})", sols.len())], small, Anchor::BottomRight);
        draw::title_block(&mut list, ctx);
        let camera = draw::camera(ctx, &ctx.scene.camera.clone(), &bounds, planar)?;
        draw::render(ctx, &list, &camera, "figure.png")?;
        let mut made = Made { files: vec!["figure.png".into()], ..Made::default() };
        made.figures.insert("min_branches".into(), sols.len() as f64);
        made.figures.insert("max_fk_error".into(), fk_err);
        made.figures.insert("min_branch_separation".into(), sep);
        Ok(made)
    }
}

// ---------------------------------------------------------------------------
// Workspace (§3.1)
// ---------------------------------------------------------------------------

/// `kind = "workspace"`: the reachable hand positions of a planar arm, a grid
/// of `samples` values per joint over its limits (or `ranges`), as a scatter
/// plot in the arm's plane (equal axes), with the closed-form boundary
/// circles of an RR arm.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Workspace {
    /// Grid points per joint (2..=400, default 60).
    #[serde(default = "sixty")]
    pub samples: usize,
    /// Joint ranges `[[lo, hi], …]` \[rad or m\] (default: the joint limits; revolute joints without limits ±π).
    #[serde(default)]
    pub ranges: Option<Vec<[f64; 2]>>,
}

fn sixty() -> usize {
    60
}

impl Workspace {
    pub(crate) fn make(&self, ctx: &mut Ctx) -> Result<Made, SceneError> {
        let model = ctx.model()?;
        let n = model.dof();
        if !(2..=400).contains(&self.samples) || self.samples.pow(n as u32) > 400_000 {
            return Err(ctx.invalid("figure.samples", self.samples, "2..=400 per joint and at most 400000 grid points in all"));
        }
        let ranges: Vec<[f64; 2]> = match &self.ranges {
            Some(r) if r.len() == n => r.clone(),
            Some(r) => return Err(ctx.invalid("figure.ranges", r.len(), format!("one [lo, hi] per joint ({n})"))),
            None => model
                .joints()
                .iter()
                .enumerate()
                .map(|(i, j)| {
                    let (lo, hi) = (j.limits.lower, j.limits.upper);
                    if lo.is_finite() && hi.is_finite() {
                        Ok([lo, hi])
                    } else if j.kind == JointKind::Revolute {
                        Ok([-std::f64::consts::PI, std::f64::consts::PI])
                    } else {
                        Err(ctx.invalid("figure.ranges", format!("joint {}", i + 1), "a prismatic joint without limits needs `ranges`"))
                    }
                })
                .collect::<Result<_, _>>()?,
        };
        for (i, r) in ranges.iter().enumerate() {
            if !(r[0].is_finite() && r[1].is_finite() && r[0] < r[1]) {
                return Err(ctx.invalid(&format!("figure.ranges[{i}]"), format!("{r:?}"), "finite lo < hi"));
            }
        }
        let total = self.samples.pow(n as u32);
        let (mut xs, mut ys) = (Vec::with_capacity(total), Vec::with_capacity(total));
        let mut q = vec![0.0; n];
        let mut worst_ik: f64 = 0.0;
        for idx in 0..total {
            let mut rem = idx;
            for (i, r) in ranges.iter().enumerate() {
                let k = rem % self.samples;
                rem /= self.samples;
                q[i] = r[0] + (r[1] - r[0]) * k as f64 / (self.samples - 1) as f64;
            }
            let t = model.fkine(&q).map_err(|e| ctx.invalid("mechanism", model.name(), e.to_string()))?;
            xs.push(t.pos.x);
            ys.push(t.pos.y);
            // Every 97th point: IK brings the hand back to it.
            if idx % 97 == 0 {
                let best = match solve_all(&model, &t) {
                    Ok((_, sols)) => sols.iter().filter_map(|s| model.fkine(s).ok()).map(|f| (f.pos - t.pos).norm()).fold(f64::INFINITY, f64::min),
                    Err(_) => f64::INFINITY,
                };
                worst_ik = worst_ik.max(best);
            }
        }
        let (tw, th) = (ctx.scene.output.width, ctx.scene.output.height);
        let mut plot = LinePlot::new(ctx.scene.title.clone(), ("x", "m"), ("y", "m"))
            .size(tw, th)
            .equal_aspect(true)
            .series(Series::new("reachable hand positions", xs, ys).points().width(2).color(Color::palette(0)));
        if let Some(Structure::PlanarRr(arm)) = Structure::recognise(&model) {
            let circle = |r: f64, name: &str| {
                let c = arm.plane.pos;
                let pts: Vec<f64> = (0..=240).map(|k| k as f64 / 240.0 * std::f64::consts::TAU).collect();
                Series::new(name, pts.iter().map(|a| c.x + r * a.cos()).collect(), pts.iter().map(|a| c.y + r * a.sin()).collect())
            };
            plot = plot
                .series(circle(arm.l1 + arm.l2, "outer boundary  r = l₁ + l₂").color(Color::palette(3)).dashed())
                .series(circle((arm.l1 - arm.l2).abs(), "inner boundary  r = |l₁ − l₂|").color(Color::palette(2)).dashed());
        }
        let files = draw::save_plot(ctx, "figure", |p| plot.save(p))?;
        let mut made = Made { files, ..Made::default() };
        made.figures.insert("max_ik_roundtrip_error".into(), worst_ik);
        made.figures.insert("min_points".into(), total as f64);
        Ok(made)
    }
}

// ---------------------------------------------------------------------------
// Velocity and force ellipses (§4.2, §5.2)
// ---------------------------------------------------------------------------

/// `kind = "ellipses"`: the velocity (`ellipse = "velocity"`, radii σᵢ of the
/// position Jacobian: hand speeds for unit joint speed) or force
/// (`"force"`, radii 1/σᵢ: hand forces for unit joint torque) ellipse at
/// `samples` poses along a joint-space polyline through `waypoints`, drawn
/// at the hand (planar arms: ellipses in the plane; spatial: ellipsoids),
/// plus `manipulability.png/svg`: w = √det(J Jᵀ) along the path.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ellipses {
    /// `"velocity"` or `"force"`.
    pub ellipse: String,
    /// Joint configurations the path runs through \[rad or m\] (≥ 1).
    pub waypoints: Vec<Vec<f64>>,
    /// Poses drawn along the path (≥ 1, default 5).
    #[serde(default = "five")]
    pub samples: usize,
    /// Drawing scale \[m per (m/s) or m per N\] (default: 15 % of the reach over the largest radius).
    #[serde(default)]
    pub scale: Option<f64>,
}

fn five() -> usize {
    5
}

impl Ellipses {
    pub(crate) fn make(&self, ctx: &mut Ctx) -> Result<Made, SceneError> {
        let model = ctx.model()?;
        let n = model.dof();
        let force = match self.ellipse.as_str() {
            "velocity" => false,
            "force" => true,
            other => return Err(ctx.invalid("figure.ellipse", format!("{other:?}"), "\"velocity\" or \"force\"")),
        };
        if self.waypoints.is_empty() || self.waypoints.iter().any(|w| w.len() != n) {
            return Err(ctx.invalid("figure.waypoints", self.waypoints.len(), format!("at least one configuration of {n} joint values")));
        }
        if !(1..=60).contains(&self.samples) {
            return Err(ctx.invalid("figure.samples", self.samples, "1..=60 poses"));
        }
        let planar = draw::is_planar(&model);
        let rows = if planar { 2 } else { 3 };
        // Dense path for the plot, the drawn poses a subset.
        let dense = 200usize.max(self.samples);
        let along = |s: f64| -> Vec<f64> {
            let segs = self.waypoints.len().saturating_sub(1);
            if segs == 0 {
                return self.waypoints[0].clone();
            }
            let x = s * segs as f64;
            let k = (x.floor() as usize).min(segs - 1);
            let f = x - k as f64;
            self.waypoints[k].iter().zip(&self.waypoints[k + 1]).map(|(a, b)| a + (b - a) * f).collect()
        };
        let mut data = mechanics::chain::Data::new(&model);
        let (mut path_s, mut path_w) = (Vec::new(), Vec::new());
        let (mut axis_err, mut w_err): (f64, f64) = (0.0, 0.0);
        let mut w_min = f64::INFINITY;
        let mut drawn = Vec::new();
        let picks: Vec<usize> = (0..self.samples)
            .map(|i| if self.samples == 1 { 0 } else { (i as f64 * (dense - 1) as f64 / (self.samples - 1) as f64).round() as usize })
            .collect();
        for k in 0..dense {
            let s = if dense == 1 { 0.0 } else { k as f64 / (dense - 1) as f64 };
            let q = along(s);
            let j = jacobian(&model, &mut data, &q).map_err(|e| ctx.invalid("figure.waypoints", format!("{q:?}"), e.to_string()))?;
            let jv: DMatrix<f64> = DMatrix::from_fn(rows, n, |r, c| j[(r, c)]);
            let w = manipulability(&jv);
            // Independent: √det(J Jᵀ) and the radii as √eig(J Jᵀ) (symmetric eigen, not the SVD).
            // JJᵀ when the task has no more rows than joints, else JᵀJ (w = Π σᵢ).
            let jjt = if rows <= n { &jv * jv.transpose() } else { jv.transpose() * &jv };
            let w_det = jjt.determinant().max(0.0).sqrt();
            w_err = w_err.max((w - w_det).abs());
            let mut eig: Vec<f64> = jjt.clone().symmetric_eigen().eigenvalues.iter().map(|e| e.max(0.0).sqrt()).collect();
            eig.sort_by(|a, b| b.total_cmp(a));
            let e = velocity_ellipsoid(&jv);
            let mut radii: Vec<f64> = e.radii.iter().copied().collect();
            radii.sort_by(|a, b| b.total_cmp(a));
            let scale = radii[0].max(1e-12);
            for (a, b) in radii.iter().zip(&eig) {
                axis_err = axis_err.max((a - b).abs() / scale);
            }
            w_min = w_min.min(w);
            path_s.push(s);
            path_w.push(w);
            if picks.contains(&k) {
                drawn.push((q.clone(), data.hand, e));
            }
        }
        let reach = draw::reach(&model);
        let radius = ctx.scene.mechanism.as_ref().and_then(|m| m.link_radius).unwrap_or(0.012 * reach);
        // Drawn radii: σ (velocity) or 1/σ (force), capped at the reach.
        let cap = reach;
        let shown = |sigma: f64| if force { if sigma > 1e-12 { 1.0 / sigma } else { f64::INFINITY } } else { sigma };
        let largest = drawn.iter().flat_map(|(_, _, e)| e.radii.iter().map(|&s| shown(s))).filter(|r| r.is_finite()).fold(0.0, f64::max);
        let scale = self.scale.unwrap_or(0.15 * reach / largest.max(1e-12));
        if !(scale > 0.0 && scale.is_finite()) {
            return Err(ctx.invalid("figure.scale", scale, "a drawing scale > 0"));
        }
        let (_, _label, small) = ctx.text_sizes();
        let mut list = DrawList::default();
        let mut bounds = draw::Extent::default();
        let lift = if planar { Vector3::new(0.0, 0.0, 4.0 * radius) } else { Vector3::zeros() };
        for (k, (q, hand, e)) in drawn.iter().enumerate() {
            let d = draw::frames_at(ctx, &model, q, "figure.waypoints")?;
            let m = |i: usize| if k == 0 { Material::solid(crate::draw::link_color(i)) } else { Material::ghost(crate::draw::link_color(i).with_alpha(0.25)) };
            draw::arm(&mut list, &model, &d, radius, k == 0, m);
            bounds.extend(draw::arm_extent(&d, 3.0 * radius));
            let c = hand.pos + lift;
            let col = Color::palette(if force { 3 } else { 0 });
            let r: Vec<f64> = e.radii.iter().map(|&s| (shown(s) * scale).min(cap)).collect();
            if planar {
                let u0 = Vector3::new(e.axes[(0, 0)], e.axes[(1, 0)], 0.0);
                let u1 = Vector3::new(e.axes[(0, 1)], e.axes[(1, 1)], 0.0);
                let pts: Vec<Point3<f64>> = (0..=96)
                    .map(|i| {
                        let a = i as f64 / 96.0 * std::f64::consts::TAU;
                        Point3::from(c + u0 * r[0] * a.cos() + u1 * r[1] * a.sin())
                    })
                    .collect();
                for p in &pts {
                    bounds.include_ball(p, radius);
                }
                list.polyline(pts, 0.35 * radius, Material::solid(col));
                for (u, rr) in [(u0, r[0]), (u1, r[1])] {
                    list.capsule(Point3::from(c - u * rr), Point3::from(c + u * rr), 0.15 * radius, Material::solid(col.with_alpha(1.0)));
                }
            } else {
                let (verts, tris) = ellipsoid_mesh(&c, &e.axes, &r);
                for p in &verts {
                    bounds.include_ball(p, radius);
                }
                list.trimesh(verts, tris, Material::ghost(col.with_alpha(0.45)));
            }
        }
        let what = if force { "force ellipse: hand forces for ‖τ‖ = 1 (radii 1/σᵢ)" } else { "velocity ellipse: hand velocities for ‖q̇‖ = 1 (radii σᵢ)" };
        draw::corner_text(&mut list, &[what.to_string(), format!("min w along the path = {w_min:.4}")], small, Anchor::BottomLeft);
        draw::title_block(&mut list, ctx);
        let camera = draw::camera(ctx, &ctx.scene.camera.clone(), &bounds, planar)?;
        draw::render(ctx, &list, &camera, "figure.png")?;
        let (tw, th) = (ctx.scene.output.width, ctx.scene.output.height);
        let plot = LinePlot::new("Manipulability w = √det(J Jᵀ) along the path", ("path parameter s", ""), ("w", if planar { "m²" } else { "m³" }))
            .size(tw, th)
            .series(Series::new("w(s)", path_s, path_w).color(Color::palette(0)));
        let mut files = vec!["figure.png".to_string()];
        files.extend(draw::save_plot(ctx, "manipulability", |p| plot.save(p))?);
        let mut made = Made { files, ..Made::default() };
        made.figures.insert("max_axis_error".into(), axis_err);
        made.figures.insert("max_manipulability_error".into(), w_err);
        made.figures.insert("min_manipulability".into(), w_min);
        // Upper bound on the path's smallest w: the path reaches a singular pose.
        made.figures.insert("max_min_manipulability".into(), w_min);
        Ok(made)
    }
}

/// Triangle mesh of the ellipsoid with centre `c`, unit axes (columns of
/// `axes`) and radii `r` (a UV sphere of 24 × 12 quads, scaled).
fn ellipsoid_mesh(c: &Vector3<f64>, axes: &DMatrix<f64>, r: &[f64]) -> (Vec<Point3<f64>>, Vec<[u32; 3]>) {
    let col = |k: usize| if k < axes.ncols() { Vector3::new(axes[(0, k)], axes[(1, k)], axes[(2, k)]) } else { Vector3::zeros() };
    let (u, v, w) = (col(0), col(1), col(2));
    let rad = |k: usize| r.get(k).copied().unwrap_or(0.0);
    let (nu, nv) = (24u32, 12u32);
    let mut verts = Vec::new();
    for i in 0..=nv {
        let th = std::f64::consts::PI * i as f64 / nv as f64;
        for j in 0..nu {
            let ph = std::f64::consts::TAU * j as f64 / nu as f64;
            let p = c + u * rad(0) * th.sin() * ph.cos() + v * rad(1) * th.sin() * ph.sin() + w * rad(2) * th.cos();
            verts.push(Point3::from(p));
        }
    }
    let mut tris = Vec::new();
    for i in 0..nv {
        for j in 0..nu {
            let a = i * nu + j;
            let b = i * nu + (j + 1) % nu;
            let c2 = (i + 1) * nu + j;
            let d = (i + 1) * nu + (j + 1) % nu;
            tris.push([a, b, d]);
            tris.push([a, d, c2]);
        }
    }
    (verts, tris)
}

// ---------------------------------------------------------------------------
// Twist and wrench transfer (§4.3.2, §5.3.2)
// ---------------------------------------------------------------------------

/// `kind = "transfer"`: one rigid body with frames Σ_A (world) and Σ_B
/// (`xyz`, `rpy` \[deg\] in Σ_A); a twist [v; ω] (`quantity = "twist"`) or a
/// wrench [f; n] (`"wrench"`) given at B in B's axes (`at_b`), carried to A
/// by the equivalent transformation; arrows at both origins.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Transfer {
    /// `"twist"` or `"wrench"`.
    pub quantity: String,
    /// Origin of Σ_B in Σ_A \[m\].
    pub xyz: [f64; 3],
    /// Orientation of Σ_B in Σ_A, roll/pitch/yaw \[deg\].
    #[serde(default)]
    pub rpy: [f64; 3],
    /// [v (m/s); ω (rad/s)] or [f (N); n (N·m)] at B, B's axes.
    pub at_b: [f64; 6],
}

impl Transfer {
    pub(crate) fn make(&self, ctx: &mut Ctx) -> Result<Made, SceneError> {
        use mechanics::kinematics::twist::transfer_twist;
        use mechanics::statics::transfer_wrench;
        let twist = match self.quantity.as_str() {
            "twist" => true,
            "wrench" => false,
            other => return Err(ctx.invalid("figure.quantity", format!("{other:?}"), "\"twist\" or \"wrench\"")),
        };
        if !self.xyz.iter().chain(&self.rpy).chain(&self.at_b).all(|v| v.is_finite()) {
            return Err(ctx.invalid("figure", "xyz/rpy/at_b", "finite numbers"));
        }
        let r = self.rpy.map(f64::to_radians);
        let a_t_b = Transform::from_xyz_rpy(Vector3::from(self.xyz), Rpy::new(r[0], r[1], r[2]));
        let xb = Vector6::from_row_slice(&self.at_b);
        let xa = if twist { transfer_twist(&a_t_b, &xb) } else { transfer_wrench(&a_t_b, &xb) };
        // Independent checks. Twist: the velocity of A's origin by a finite
        // motion of the body (central difference of the rigid motion with
        // [v_B; ω] held). Wrench: power F·V invariant for two test twists.
        let err = if twist {
            let h = 1e-6;
            let v_b = a_t_b.rot * xb.fixed_rows::<3>(0).into_owned();
            let w = a_t_b.rot * xb.fixed_rows::<3>(3).into_owned();
            let pos_a = |t: f64| {
                let rot = mechanics::transforms::rot_from_angle_axis(&nalgebra::Unit::new_normalize(if w.norm() > 0.0 { w } else { Vector3::z() }), w.norm() * t);
                // Body point at A's origin: r = p_A − p_B, moves with the body.
                a_t_b.pos + v_b * t + rot * (-a_t_b.pos)
            };
            let v_fd = (pos_a(h) - pos_a(-h)) / (2.0 * h);
            (v_fd - xa.fixed_rows::<3>(0)).abs().max().max((w - xa.fixed_rows::<3>(3)).abs().max())
        } else {
            let mut e: f64 = 0.0;
            for t in [Vector6::new(0.3, -0.2, 0.5, 0.7, 0.1, -0.4), Vector6::new(-1.0, 0.4, 0.2, -0.3, 0.9, 0.6)] {
                let ta = transfer_twist(&a_t_b, &t);
                e = e.max((xa.dot(&ta) - xb.dot(&t)).abs());
            }
            e
        };
        let (_, label, small) = ctx.text_sizes();
        let d = Vector3::from(self.xyz).norm().max(0.1);
        let mut list = DrawList::default();
        // The body: a translucent bar from A to B.
        list.capsule(Point3::origin(), Point3::from(a_t_b.pos), 0.04 * d, Material::ghost(Color::rgb(0.55, 0.6, 0.7).with_alpha(0.35)));
        draw::triad(&mut list, &Transform::identity(), 0.3 * d, "Σᴬ", label, Style::Solid);
        draw::triad(&mut list, &a_t_b, 0.3 * d, "Σᴮ", label, Style::Solid);
        let lin_b = a_t_b.rot * xb.fixed_rows::<3>(0).into_owned();
        let ang_b = a_t_b.rot * xb.fixed_rows::<3>(3).into_owned();
        let (lin_a, ang_a) = (xa.fixed_rows::<3>(0).into_owned(), xa.fixed_rows::<3>(3).into_owned());
        let big = [lin_b, ang_b, lin_a, ang_a].iter().map(|v| v.norm()).fold(1e-12, f64::max);
        let s = 0.6 * d / big;
        let (lin_c, ang_c) = (FORCE_COLOR, Color::palette(1));
        let mut bounds = draw::Extent::default();
        bounds.include_ball(&Point3::origin(), 0.05 * d);
        bounds.include_ball(&Point3::from(a_t_b.pos), 0.05 * d);
        for (o, v, c) in [(a_t_b.pos, lin_b, lin_c), (a_t_b.pos, ang_b, ang_c), (Vector3::zeros(), lin_a, lin_c), (Vector3::zeros(), ang_a, ang_c)] {
            if v.norm() > 1e-12 {
                list.arrow(Point3::from(o), Point3::from(o + v * s), 0.02 * d, Material::solid(c));
                bounds.include_ball(&Point3::from(o + v * s), 0.1 * d);
            }
        }
        for p in [Vector3::zeros(), a_t_b.pos] {
            for k in 0..3 {
                let mut e = Vector3::zeros();
                e[k] = 0.35 * d;
                bounds.include_ball(&Point3::from(p + e), 0.05 * d);
            }
        }
        let (l, a, u) = if twist { ("v", "ω", ("m/s", "rad/s")) } else { ("f", "n", ("N", "N·m")) };
        let fmt = |v: &Vector3<f64>| format!("({:.2}, {:.2}, {:.2})", v.x, v.y, v.z);
        let lines = vec![
            format!("at Σᴮ: {l} = {} {}, {a} = {} {}   (purple: {l}, orange: {a}; Σᴬ axes)", fmt(&lin_b), u.0, fmt(&ang_b), u.1),
            format!("at Σᴬ: {l} = {} {}, {a} = {} {}", fmt(&lin_a), u.0, fmt(&ang_a), u.1),
            if twist { "at Σᴬ:  ω is the same,  v = R v(Σᴮ) + p × ω".to_string() } else { "at Σᴬ:  f is the same,  n = R n(Σᴮ) + p × f".to_string() },
        ];
        draw::corner_text(&mut list, &lines, small, Anchor::BottomLeft);
        draw::title_block(&mut list, ctx);
        let camera = draw::camera(ctx, &ctx.scene.camera.clone(), &bounds, false)?;
        draw::render(ctx, &list, &camera, "figure.png")?;
        let mut made = Made { files: vec!["figure.png".into()], ..Made::default() };
        made.figures.insert("max_transfer_error".into(), err);
        Ok(made)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mechanics::chain::builtins;

    #[test]
    fn table_frames_match_the_chain_fk_for_every_placement_form() {
        for model in [builtins::puma560(), builtins::panda(), builtins::planar_rp(), builtins::spatial_rrr()] {
            let q: Vec<f64> = (0..model.dof()).map(|i| 0.3 * i as f64 - 0.4).collect();
            let frames = model.fkine_all(&q).unwrap();
            for (f, m) in frames.iter().zip(frames_by_table(&model, &q)) {
                assert!(max_diff(f, &m) < 1e-12, "{}: {}", model.name(), max_diff(f, &m));
            }
        }
    }
}
