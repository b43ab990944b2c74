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
