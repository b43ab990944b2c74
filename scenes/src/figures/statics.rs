//! Figures of chapter 5: τ = Jᵀf (§5.1–§5.3) as joint-torque bars beside the
//! arm holding a hand force, checked by virtual work against finite
//! differences of the forward kinematics.

use mechanics::kinematics::jacobian::jacobian;
use mechanics::statics::jacobian_transpose_mul;
use nalgebra::{Point3, Vector3, Vector6};
use renders::plot::BarChart;
use renders::{Anchor, DrawList, Material};
use serde::Deserialize;

use super::draw::{self, sub, FORCE_COLOR};
use super::{Ctx, Made};
use crate::error::SceneError;

/// `kind = "statics"`: at configuration `q`, the hand wrench [f; n]
/// (`force` \[N\], `moment` \[N·m\], reference axes) and the joint torques
/// τ = Jᵀ[f; n] that hold it (§5.1.2): the arm with the force arrow drawn
/// from the hand (`figure.png`) and the torques as bars (`torques.png/svg`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Statics {
    /// Joint configuration \[rad or m\].
    pub q: Vec<f64>,
    /// Hand force \[N\], reference axes.
    pub force: [f64; 3],
    /// Hand moment \[N·m\], reference axes (default 0).
    #[serde(default)]
    pub moment: [f64; 3],
}

impl Statics {
    pub(crate) fn make(&self, ctx: &mut Ctx) -> Result<Made, SceneError> {
        let model = ctx.model()?;
        let n = model.dof();
        if self.q.len() != n {
            return Err(ctx.invalid("figure.q", self.q.len(), format!("{n} joint values")));
        }
        if !self.force.iter().chain(&self.moment).all(|v| v.is_finite()) {
            return Err(ctx.invalid("figure.force", format!("{:?}", self.force), "finite force [N] and moment [N·m]"));
        }
        let wrench = Vector6::new(self.force[0], self.force[1], self.force[2], self.moment[0], self.moment[1], self.moment[2]);
        let mut data = draw::frames_at(ctx, &model, &self.q, "figure.q")?;
        let j = jacobian(&model, &mut data, &self.q).map_err(|e| ctx.invalid("figure.q", format!("{:?}", self.q), e.to_string()))?.clone();
        let mut tau = vec![0.0; n];
        jacobian_transpose_mul(&j, &wrench, &mut tau);
        // Virtual work, independently: τᵢ = f·∂p/∂qᵢ + n·(rotation rate about qᵢ),
        // both from central differences of the hand pose.
        let h = 1e-6;
        let mut vw_err: f64 = 0.0;
        let scale = wrench.norm().max(1e-12) * draw::reach(&model);
        for i in 0..n {
            let (mut qp, mut qm) = (self.q.clone(), self.q.clone());
            qp[i] += h;
            qm[i] -= h;
            let (tp, tm) = (model.fkine(&qp).map_err(|e| ctx.invalid("figure.q", i, e.to_string()))?, model.fkine(&qm).map_err(|e| ctx.invalid("figure.q", i, e.to_string()))?);
            let dp = (tp.pos - tm.pos) / (2.0 * h);
            let dr = mechanics::transforms::rotation_vector(&(tp.rot * tm.rot.transpose())) / (2.0 * h);
            let tau_fd = Vector3::from(self.force).dot(&dp) + Vector3::from(self.moment).dot(&dr);
            vw_err = vw_err.max((tau_fd - tau[i]).abs() / scale);
        }
        let (_, _label, small) = ctx.text_sizes();
        let reach = draw::reach(&model);
        let radius = ctx.scene.mechanism.as_ref().and_then(|m| m.link_radius).unwrap_or(0.02 * reach);
        let planar = draw::is_planar(&model);
        let mut list = DrawList::default();
        draw::arm(&mut list, &model, &data, radius, true, |i| Material::solid(crate::draw::link_color(i)));
        let mut bounds = draw::arm_extent(&data, 3.0 * radius);
        // The force arrow starts at the hand (the contact point) and points along f.
        let f = Vector3::from(self.force);
        if f.norm() > 0.0 {
            let from = Point3::from(data.hand.pos + if planar { Vector3::new(0.0, 0.0, 3.0 * radius) } else { Vector3::zeros() });
            let to = from + f / f.norm() * 0.3 * reach;
            list.arrow(from, to, 0.6 * radius, Material::solid(FORCE_COLOR));
            bounds.include_ball(&to, 2.0 * radius);
        }
        let fmt = |v: &[f64]| v.iter().map(|x| format!("{x:.2}")).collect::<Vec<_>>().join(", ");
        let mut lines = vec![format!("hand force f = ({}) N (purple arrow)", fmt(&self.force))];
        if self.moment.iter().any(|&m| m != 0.0) {
            lines.push(format!("hand moment n = ({}) N·m", fmt(&self.moment)));
        }
        lines.push(format!("τ = Jᵀ[f; n] = ({}) N·m", fmt(&tau)));
        draw::corner_text(&mut list, &lines, small, Anchor::BottomLeft);
        draw::title_block(&mut list, ctx);
        let camera = draw::camera(ctx, &ctx.scene.camera.clone(), &bounds, planar)?;
        draw::render(ctx, &list, &camera, "figure.png")?;
        let names: Vec<String> = (0..n).map(|i| format!("τ{}", sub(i + 1))).collect();
        let refs: Vec<&str> = names.iter().map(String::as_str).collect();
        // The figure's title already names the law: the chart names the load.
        let load = if self.moment.iter().any(|&m| m != 0.0) { format!("f = ({}) N, n = ({}) N·m", fmt(&self.force), fmt(&self.moment)) } else { format!("f = ({}) N", fmt(&self.force)) };
        let mut bars = BarChart::new(format!("Joint torques that hold the hand load {load}"), ("joint torque", "N·m"), &refs).group("τ = Jᵀ f", tau.clone());
        bars.width = ctx.scene.output.width;
        bars.height = ctx.scene.output.height;
        let mut files = vec!["figure.png".to_string()];
        files.extend(draw::save_plot(ctx, "torques", |p| bars.save(p))?);
        let mut made = Made { files, ..Made::default() };
        made.figures.insert("max_virtual_work_error".into(), vw_err);
        made.figures.insert("max_abs_torque".into(), tau.iter().fold(0.0, |m, t| m.max(t.abs())));
        made.figures.insert("min_abs_torque".into(), tau.iter().fold(f64::INFINITY, |m, t| m.min(t.abs())));
        Ok(made)
    }
}
