//! Figures of chapter 7: every assembly mode of the 3-RRR planar parallel
//! mechanism for one set of active angles (§7.2.2) and its singularity loci
//! (§7.2.2–§7.2.3), from the analytic model `mechanics::parallel`.

use mechanics::parallel::{parallel_3rrr, Branches, PlanarPose};
use nalgebra::{Point3, Vector2};
use renders::plot::{LinePlot, Series};
use renders::{Anchor, Color, DrawList, Material};
use serde::Deserialize;

use super::draw;
use super::{Ctx, Made};
use crate::error::SceneError;

/// `kind = "parallel_assembly"`: the builtin 3-RRR with active angles
/// `theta` \[deg\]: every real assembly mode (plate pose solving the three
/// loop closures) overlaid in its own colour (`figure.png`), and the
/// singularity loci over the plate's positions at φ = 0 for the working
/// branches of the home pose (`loci.png/svg`: det B = 0, a sub-arm stretched or folded;
/// det A = 0, distal links concurrent).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Assembly {
    /// Active joint angles θ₁, θ₂, θ₃ \[deg\].
    pub theta: [f64; 3],
}

fn at(v: &Vector2<f64>, z: f64) -> Point3<f64> {
    Point3::new(v.x, v.y, z)
}

impl Assembly {
    pub(crate) fn make(&self, ctx: &mut Ctx) -> Result<Made, SceneError> {
        if !self.theta.iter().all(|t| t.is_finite()) {
            return Err(ctx.invalid("figure.theta", format!("{:?}", self.theta), "finite angles in degrees"));
        }
        let mech = parallel_3rrr();
        let theta = self.theta.map(f64::to_radians);
        let modes = mech.fk_all(&theta);
        if modes.is_empty() {
            return Err(ctx.invalid("figure.theta", format!("{:?}", self.theta), "no assembly mode closes the loops: choose active angles inside the workspace"));
        }
        let (_, _label, small) = ctx.text_sizes();
        let r = 0.008;
        let mut list = DrawList::default();
        let mut bounds = draw::Extent::default();
        let elbows = mech.elbows(&theta);
        let mut closure: f64 = 0.0;
        for (i, arm) in mech.arms().iter().enumerate() {
            list.cylinder(at(&arm.base, -r), at(&arm.base, r), 2.2 * r, Material::solid(draw::JOINT_COLOR));
            list.capsule(at(&arm.base, 0.0), at(&elbows[i], 0.0), r, Material::solid(Color::rgb(0.3, 0.3, 0.34)));
            bounds.include_ball(&at(&arm.base, 0.0), 4.0 * r);
            bounds.include_ball(&at(&elbows[i], 0.0), 4.0 * r);
        }
        let mut lines = Vec::new();
        for (k, pose) in modes.as_slice().iter().enumerate() {
            let c = Color::palette(k);
            let z = 0.002 * (k + 1) as f64;
            let joints = mech.plate_joints(pose);
            closure = closure.max(mech.closure_residual(&theta, pose));
            let material = if k == 0 { Material::solid(c) } else { Material::ghost(c.with_alpha(0.55)) };
            for i in 0..3 {
                list.capsule(at(&elbows[i], z), at(&joints[i], z), 0.8 * r, material);
                bounds.include_ball(&at(&joints[i], z), 4.0 * r);
            }
            let tri: Vec<Point3<f64>> = joints.iter().map(|p| at(p, z)).collect();
            list.trimesh(tri.clone(), vec![[0, 1, 2]], material);
            let mut outline = tri;
            outline.push(outline[0]);
            list.polyline(outline, 0.5 * r, Material::solid(c));
            lines.push((format!("mode {}: x = {:.3} m, y = {:.3} m, φ = {:.1}°", k + 1, pose.x, pose.y, pose.phi.to_degrees()), c));
        }
        for (k, (text, c)) in lines.iter().enumerate() {
            let y = -(0.6 + 1.3 * (lines.len() - 1 - k) as f64) * small as f64;
            list.label(renders::Label::new(text.clone(), renders::LabelPos::Relative { fx: 0.0, fy: 1.0, offset_px: (0.6 * small as f64, y) }, small).anchored(Anchor::BottomLeft).colored(*c).with_background(Color::WHITE.with_alpha(0.85)));
        }
        let th: Vec<String> = self.theta.iter().map(|t| format!("{t:.0}°")).collect();
        draw::corner_text(&mut list, &[format!("active angles θ = ({})", th.join(", ")), format!("{} assembly modes", modes.len())], small, Anchor::BottomRight);
        draw::title_block(&mut list, ctx);
        let camera = draw::camera(ctx, &ctx.scene.camera.clone(), &bounds, true)?;
        draw::render(ctx, &list, &camera, "figure.png")?;
        // Singularity loci over the plate's positions at φ = 0, for the
        // branches that are farthest from both singularity types at the home
        // pose (the textbook's working branches).
        let home = PlanarPose::new(0.0, 0.0, 0.0);
        let branches: Branches = mech.most_dexterous_branches(&home).unwrap_or(Branches::ALL[0]);
        let n = 181;
        let half = 0.32;
        let grid = |i: usize| -half + 2.0 * half * i as f64 / (n - 1) as f64;
        let mut signs = vec![None; n * n];
        for iy in 0..n {
            for ix in 0..n {
                let pose = PlanarPose::new(grid(ix), grid(iy), 0.0);
                if let Ok(t) = mech.ik(&pose, branches) {
                    let vr = mech.velocity_relation(&t, &pose);
                    let det_b = vr.b[(0, 0)] * vr.b[(1, 1)] * vr.b[(2, 2)];
                    signs[iy * n + ix] = Some((det_b > 0.0, vr.a.determinant() > 0.0));
                }
            }
        }
        let (mut sx, mut sy, mut px, mut py, mut wx, mut wy) = (vec![], vec![], vec![], vec![], vec![], vec![]);
        for iy in 0..n {
            for ix in 0..n {
                let Some((b, a)) = signs[iy * n + ix] else { continue };
                wx.push(grid(ix));
                wy.push(grid(iy));
                for (jx, jy) in [(ix + 1, iy), (ix, iy + 1)] {
                    if jx >= n || jy >= n {
                        continue;
                    }
                    if let Some((b2, a2)) = signs[jy * n + jx] {
                        if b != b2 {
                            sx.push(grid(ix));
                            sy.push(grid(iy));
                        }
                        if a != a2 {
                            px.push(grid(ix));
                            py.push(grid(iy));
                        }
                    }
                }
            }
        }
        let (tw, th) = (ctx.scene.output.width, ctx.scene.output.height);
        let mut plot = LinePlot::new("3-RRR singularity loci at φ = 0° (working branches of the home pose)".to_string(), ("plate x", "m"), ("plate y", "m"))
            .size(tw, th)
            .equal_aspect(true)
            .series(Series::new("reachable plate positions", wx, wy).points().width(2).color(Color::rgb(0.82, 0.84, 0.9)));
        if !sx.is_empty() {
            plot = plot.series(Series::new("type 1: det B = 0 (sub-arm stretched/folded)", sx, sy).points().width(2).color(Color::palette(3)));
        }
        if !px.is_empty() {
            plot = plot.series(Series::new("type 2: det A = 0 (distal links concurrent)", px, py).points().width(2).color(Color::palette(0)));
        }
        let mut files = vec!["figure.png".to_string()];
        files.extend(draw::save_plot(ctx, "loci", |p| plot.save(p))?);
        let mut made = Made { files, ..Made::default() };
        made.figures.insert("min_modes".into(), modes.len() as f64);
        made.figures.insert("max_closure_residual".into(), closure);
        Ok(made)
    }
}

// ---------------------------------------------------------------------------
// Delta robot (§7.3)
// ---------------------------------------------------------------------------

/// `kind = "delta"`: the textbook Delta robot (`mechanics::delta::Delta::textbook`,
/// §7.3) in perspective (`figure.png`) with its platform centre at `position`
/// \[m, Σ0\] — base plate, motors, upper arms, parallelogram forearms (two
/// rods each), the translating platform, the world frame Σ₀ at the base
/// centre and the angles θ₁ θ₂ θ₃ — with the `ghosts` (earlier platform
/// positions along a short path that ends at `position`) overlaid as
/// translucent copies and the path drawn through their centres. A second
/// image (`workspace.png/svg`) is the reachable workspace's cross-section in
/// the x–z plane (y = 0): platform positions whose elbow-out IK exists with
/// every θᵢ in `joint_limits` and whose FK (lower solution) gives them back.
///
/// Checks: `max_fk_ik_error` \[m\] (|FK(IK(p)) − p| over the drawn poses),
/// `max_forearm_error` \[m\] (| |rod| − L_b | of every drawn forearm rod, the
/// elbows placed by rotating the upper arm about its motor axis, independent
/// of the library's elbow formula), `max_jacobian_fd_error` (relative
/// difference of J = A⁻¹B and central differences of FK at `position`) and
/// `min_workspace_points` (reachable points of the slice's 1 cm grid).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DeltaPoses {
    /// Platform centre of the solid pose \[m\] in Σ0 (z < 0: below the base).
    pub position: [f64; 3],
    /// Earlier platform centres along the path, drawn as ghosts \[m\] (the path
    /// runs through them in order and ends at `position`).
    #[serde(default)]
    pub ghosts: Vec<[f64; 3]>,
    /// Active-joint range used for the workspace slice \[deg\] (θ = 0: upper arm
    /// horizontal, positive downward).
    #[serde(default = "default_delta_limits")]
    pub joint_limits: [f64; 2],
}

fn default_delta_limits() -> [f64; 2] {
    [-45.0, 100.0]
}

fn pt(v: &nalgebra::Vector3<f64>) -> Point3<f64> {
    Point3::from(*v)
}

impl DeltaPoses {
    pub(crate) fn make(&self, ctx: &mut Ctx) -> Result<Made, SceneError> {
        use mechanics::delta::Delta;
        use nalgebra::{Rotation3, Unit, Vector3};
        let delta = Delta::textbook();
        let (r_base, r_plat, la, lb) = (delta.base_radius(), delta.platform_radius(), delta.upper_arm(), delta.forearm());
        let [lo, hi] = self.joint_limits;
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(ctx.invalid("figure.joint_limits", format!("{:?}", self.joint_limits), "[min, max] in degrees with min < max"));
        }
        // Every drawn pose: (field, platform centre, active angles).
        let mut poses = Vec::new();
        let mut fk_ik: f64 = 0.0;
        let mut named: Vec<(String, [f64; 3])> = self.ghosts.iter().enumerate().map(|(k, g)| (format!("figure.ghosts[{k}]"), *g)).collect();
        named.push(("figure.position".to_string(), self.position));
        for (field, p) in &named {
            let p = Vector3::from(*p);
            if !p.iter().all(|v| v.is_finite()) {
                return Err(ctx.invalid(field, format!("{:?}", p.as_slice()), "a finite platform position [x, y, z] in m"));
            }
            let theta = delta.ik(&p).map_err(|e| ctx.invalid(field, format!("{:?}", p.as_slice()), format!("{e}; choose a point in the workspace (workspace.png)")))?;
            let back = delta.fk(&theta).map_err(|e| ctx.invalid(field, format!("{:?}", p.as_slice()), e.to_string()))?;
            fk_ik = fk_ik.max((back - p).norm());
            poses.push((p, theta));
        }
        let (_, label, small) = ctx.text_sizes();
        let mut list = DrawList::default();
        let mut bounds = draw::Extent::default();
        // Base: a plate over the motors (translucent, so Σ₀ shows through),
        // the three motors along their axes tᵢ.
        let plate_r = r_base + 0.045;
        let plate = (0.035, 0.06);
        list.cylinder(Point3::new(0.0, 0.0, plate.0), Point3::new(0.0, 0.0, plate.1), plate_r, Material::ghost(Color::rgb(0.55, 0.57, 0.62).with_alpha(0.45)));
        for k in 0..12 {
            let a = k as f64 * std::f64::consts::TAU / 12.0;
            bounds.include_ball(&Point3::new(plate_r * a.cos(), plate_r * a.sin(), plate.1), 0.01);
        }
        let base = delta.base_joints();
        let motor = 0.035;
        for (i, b) in base.iter().enumerate() {
            let t = Delta::axis(i);
            list.cylinder(pt(&(b - t * 0.05)), pt(&(b + t * 0.05)), motor, Material::solid(draw::JOINT_COLOR));
            bounds.include_ball(&pt(b), 2.0 * motor);
        }
        let triad = 0.16;
        list.triad(&nalgebra::Isometry3::identity(), triad, 0.05 * triad, renders::Style::Solid);
        list.label(renders::Label::new("Σ₀", renders::LabelPos::World { point: Point3::origin(), offset_px: (-0.4 * label as f64, 0.3 * label as f64) }, label).anchored(Anchor::TopRight).with_background(Color::WHITE.with_alpha(0.7)));
        for k in 0..3 {
            let mut e = Vector3::zeros();
            e[k] = triad;
            bounds.include_ball(&pt(&e), 0.02);
        }
        // Legs and platform of every pose; the elbows by rotating the upper
        // arm L_a uᵢ about the motor axis tᵢ by θᵢ (independent of
        // `Delta::elbows`), the forearm rods ±w tᵢ apart.
        let w = 0.045;
        let rod = 0.009;
        let mut forearm: f64 = 0.0;
        let solid = poses.len() - 1;
        for (k, (p, theta)) in poses.iter().enumerate() {
            let ghost = k != solid;
            let leg_material = |i: usize| if ghost { Material::ghost(Color::palette(i).with_alpha(0.22)) } else { Material::solid(Color::palette(i)) };
            let dark = if ghost { Material::ghost(draw::JOINT_COLOR.with_alpha(0.25)) } else { Material::solid(draw::JOINT_COLOR) };
            let joints = delta.platform_joints(p);
            let mut hexagon = Vec::new();
            for i in 0..3 {
                let (u, t) = (Delta::radial(i), Delta::axis(i));
                let elbow = base[i] + Rotation3::from_axis_angle(&Unit::new_normalize(t), theta[i]) * (u * la);
                list.capsule(pt(&base[i]), pt(&elbow), 0.016, leg_material(i));
                list.cylinder(pt(&(elbow - t * (w + 0.012))), pt(&(elbow + t * (w + 0.012))), 0.011, dark);
                for s in [-1.0, 1.0] {
                    let (a, b) = (elbow + t * (s * w), joints[i] + t * (s * w));
                    forearm = forearm.max(((b - a).norm() - lb).abs());
                    list.capsule(pt(&a), pt(&b), rod, leg_material(i));
                    if !ghost {
                        list.sphere(pt(&a), 1.5 * rod, dark);
                        list.sphere(pt(&b), 1.5 * rod, dark);
                    }
                    bounds.include_ball(&pt(&a), 0.03);
                    bounds.include_ball(&pt(&b), 0.03);
                }
                hexagon.push(pt(&(joints[i] - t * w)));
                hexagon.push(pt(&(joints[i] + t * w)));
            }
            let plat = if ghost { Material::ghost(Color::rgb(0.45, 0.45, 0.5).with_alpha(0.3)) } else { Material::solid(Color::rgb(0.45, 0.45, 0.5)) };
            let centre = pt(p);
            let mut verts = vec![centre];
            verts.extend(hexagon.iter().copied());
            let tris: Vec<[u32; 3]> = (0..6u32).map(|j| [0, 1 + j, 1 + (j + 1) % 6]).collect();
            list.trimesh(verts, tris, plat);
            let mut outline = hexagon.clone();
            outline.push(hexagon[0]);
            list.polyline(outline, 0.006, dark);
            // The tool: a short spindle under the platform centre.
            list.cylinder(centre, centre - Vector3::z() * 0.05, 0.014, dark);
            bounds.include_ball(&(centre - Vector3::z() * 0.05), 0.03);
        }
        if poses.len() > 1 {
            let trail: Vec<Point3<f64>> = poses.iter().map(|(p, _)| pt(&(p - Vector3::z() * 0.05))).collect();
            for q in &trail {
                list.sphere(*q, 0.012, Material::solid(Color::palette(4)));
            }
            list.polyline(trail, 0.006, Material::solid(Color::palette(4)));
        }
        let (p, theta) = poses[solid];
        // θᵢ: the θ = 0 direction (horizontal, outward) as a thin line from the
        // motor, an arc from it to the upper arm, the value at the line's end.
        for (i, b) in base.iter().enumerate() {
            let u = Delta::radial(i);
            let arc_r = 0.6 * la;
            let n = 32;
            let arc: Vec<Point3<f64>> = (0..=n)
                .map(|j| {
                    let s = theta[i] * j as f64 / n as f64;
                    pt(&(b + (u * s.cos() - Vector3::z() * s.sin()) * arc_r))
                })
                .collect();
            let tip = b + u * (la + 0.04);
            list.polyline(vec![pt(b), pt(&tip)], 0.0035, Material::solid(Color::DARK_GREY));
            list.polyline(arc, 0.007, Material::solid(Color::palette(i).darker()));
            bounds.include_ball(&pt(&tip), 0.03);
            list.label(
                renders::Label::new(format!("θ{} = {:.1}°", draw::sub(i + 1), theta[i].to_degrees()), renders::LabelPos::World { point: pt(&tip), offset_px: (0.0, -0.3 * label as f64) }, label)
                    .anchored(Anchor::BottomCenter)
                    .colored(Color::palette(i).darker())
                    .with_background(Color::WHITE.with_alpha(0.8)),
            );
        }
        list.label(renders::Label::new("p", renders::LabelPos::World { point: pt(&(p - Vector3::z() * 0.05)), offset_px: (0.9 * label as f64, 0.5 * label as f64) }, label).anchored(Anchor::TopLeft).with_background(Color::WHITE.with_alpha(0.7)));
        let deg: Vec<String> = theta.iter().map(|t| format!("{:.1}°", t.to_degrees())).collect();
        let mut lines = vec![
            format!("platform p = ({:.3}, {:.3}, {:.3}) m", p.x, p.y, p.z),
            format!("θ₁, θ₂, θ₃ = {}", deg.join(", ")),
            format!("base R = {r_base:.2} m, platform r = {r_plat:.2} m, upper arm {la:.2} m, forearm {lb:.2} m"),
        ];
        if poses.len() > 1 {
            lines.push(format!("ghosts: {} earlier poses on the path (purple)", poses.len() - 1));
        }
        draw::corner_text(&mut list, &lines, small, Anchor::BottomLeft);
        draw::title_block(&mut list, ctx);
        let camera = draw::camera(ctx, &ctx.scene.camera.clone(), &bounds, false)?;
        draw::render(ctx, &list, &camera, "figure.png")?;

        // J = A⁻¹ B against central differences of FK at the solid pose.
        let j = delta.jacobian(&theta).map_err(|e| ctx.invalid("figure.position", format!("{:?}", self.position), e.to_string()))?;
        let h = 1e-6;
        let mut fd = nalgebra::Matrix3::zeros();
        for c in 0..3 {
            let (mut tp, mut tm) = (theta, theta);
            tp[c] += h;
            tm[c] -= h;
            let (fp, fm) = (delta.fk(&tp), delta.fk(&tm));
            let (Ok(fp), Ok(fm)) = (fp, fm) else {
                return Err(ctx.invalid("figure.position", format!("{:?}", self.position), "FK fails next to this pose: choose a point inside the workspace"));
            };
            fd.set_column(c, &((fp - fm) / (2.0 * h)));
        }
        let jac_err = (j - fd).amax() / j.amax();

        // Workspace slice y = 0 on a 1 cm grid.
        let (lo, hi) = (lo.to_radians(), hi.to_radians());
        let step = 0.01;
        let (nx, nz) = (141usize, 121usize);
        let gx = |i: usize| -0.70 + step * i as f64;
        let gz = |i: usize| -1.20 + step * i as f64;
        let mut inside = vec![false; nx * nz];
        for iz in 0..nz {
            for ix in 0..nx {
                let q = Vector3::new(gx(ix), 0.0, gz(iz));
                if q.z >= 0.0 {
                    continue;
                }
                let Ok(t) = delta.ik(&q) else { continue };
                if !t.iter().all(|a| (lo..=hi).contains(a)) {
                    continue;
                }
                if delta.fk(&t).is_ok_and(|b| (b - q).norm() < 1e-9) {
                    inside[iz * nx + ix] = true;
                }
            }
        }
        let (mut wx, mut wz, mut bx, mut bz) = (vec![], vec![], vec![], vec![]);
        for iz in 0..nz {
            for ix in 0..nx {
                if !inside[iz * nx + ix] {
                    continue;
                }
                wx.push(gx(ix));
                wz.push(gz(iz));
                let edge = ix == 0 || iz == 0 || ix + 1 == nx || iz + 1 == nz || !inside[iz * nx + ix - 1] || !inside[iz * nx + ix + 1] || !inside[(iz - 1) * nx + ix] || !inside[(iz + 1) * nx + ix];
                if edge {
                    bx.push(gx(ix));
                    bz.push(gz(iz));
                }
            }
        }
        let count = wx.len();
        // Leg 0 of the solid pose lies in the x–z plane when p.y = 0: drawn
        // over the slice for scale (motor, elbow, platform joint).
        let e0 = delta.elbows(&theta)[0];
        let j0 = delta.platform_joints(&p)[0];
        let (tw, th) = (ctx.scene.output.width, ctx.scene.output.height);
        let mut plot = LinePlot::new(format!("Delta workspace: x–z slice at y = 0, θᵢ in [{:.0}°, {:.0}°]", self.joint_limits[0], self.joint_limits[1]), ("platform x", "m"), ("platform z", "m"))
            .size(tw, th)
            .equal_aspect(true)
            .series(Series::new(format!("reachable ({count} points, 1 cm grid)"), wx, wz).points().width(2).color(Color::rgb(0.8, 0.92, 0.94)))
            .series(Series::new("boundary", bx, bz).points().width(2).color(Color::palette(9)))
            .series(Series::new("base plane z = 0", vec![-r_base - 0.045, r_base + 0.045], vec![0.0, 0.0]).width(4).color(Color::DARK_GREY))
            .series(Series::new("leg 1 (projected): motor, elbow, platform joint", vec![base[0].x, e0.x, j0.x], vec![base[0].z, e0.z, j0.z]).width(3).color(Color::palette(0)));
        if poses.len() > 1 {
            let (px, pz): (Vec<f64>, Vec<f64>) = poses.iter().map(|(q, _)| (q.x, q.z)).unzip();
            plot = plot.series(Series::new("platform path (projected)", px, pz).width(3).color(Color::palette(4)));
        }
        let mut files = vec!["figure.png".to_string()];
        files.extend(draw::save_plot(ctx, "workspace", |f| plot.save(f))?);
        let mut made = Made { files, ..Made::default() };
        made.figures.insert("max_fk_ik_error".into(), fk_ik);
        made.figures.insert("max_forearm_error".into(), forearm);
        made.figures.insert("max_jacobian_fd_error".into(), jac_err);
        made.figures.insert("min_workspace_points".into(), count as f64);
        Ok(made)
    }
}
