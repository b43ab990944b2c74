//! Figures of chapter 6: the joint torques along a trajectory split into
//! inertial, Coriolis/centrifugal and gravity parts ([`TorqueSplit`]), the
//! inertia matrix as a heat map ([`MassMatrix`]) and the moment of inertia
//! of a uniform rod about a moving pivot ([`RodInertia`]).

use mechanics::dynamics::crba::crba;
use mechanics::dynamics::data::DynamicsData;
use mechanics::dynamics::rnea::{coriolis_centrifugal_torques, gravity_term, mass_matrix_unit_vector, rnea};
use nalgebra::{DMatrix, Vector3};
use renders::plot::{HeatMap, LinePlot, Series};
use renders::Color;
use serde::Deserialize;

use super::draw::{self, sub};
use super::{Ctx, Made};
use crate::error::SceneError;

/// `kind = "torque_split"`: along the quintic rest-to-rest motion from `from`
/// to `to` in `duration` s, τ = M(q)q̈ + h(q, q̇) + g(q) per joint: one plot
/// per joint (`figure.*` for joint 1, `joint_<i>.*` for the others) with the
/// three parts and their sum, checked against one RNEA pass and, for the
/// planar RR arm, against the Lagrange closed forms of §6.3.3.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TorqueSplit {
    /// Start configuration \[rad or m\].
    pub from: Vec<f64>,
    /// End configuration \[rad or m\].
    pub to: Vec<f64>,
    /// Motion time \[s\] (> 0).
    pub duration: f64,
}

/// Quintic rest-to-rest blend s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ and its first two
/// time derivatives for τ = t / T.
fn quintic(t: f64, duration: f64) -> (f64, f64, f64) {
    let u = (t / duration).clamp(0.0, 1.0);
    let s = u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
    let ds = 30.0 * u * u * (1.0 - u) * (1.0 - u) / duration;
    let dds = 60.0 * u * (1.0 - u) * (1.0 - 2.0 * u) / (duration * duration);
    (s, ds, dds)
}

impl TorqueSplit {
    pub(crate) fn make(&self, ctx: &mut Ctx) -> Result<Made, SceneError> {
        let model = ctx.model()?;
        let n = model.dof();
        if self.from.len() != n || self.to.len() != n {
            return Err(ctx.invalid("figure.from", self.from.len(), format!("`from` and `to` with {n} joint values each")));
        }
        if !(self.duration > 0.0 && self.duration.is_finite() && self.duration <= 1e4) {
            return Err(ctx.invalid("figure.duration", self.duration, "a motion time in (0, 1e4] s"));
        }
        let steps = 400;
        let mut dd = DynamicsData::new(&model);
        let mut m = DMatrix::zeros(n, n);
        let (mut tau, mut h, mut g) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let mut series: Vec<[Vec<f64>; 4]> = (0..n).map(|_| [vec![], vec![], vec![], vec![]]).collect();
        let mut t_axis = Vec::with_capacity(steps + 1);
        let (mut split_err, mut lagrange_err, mut scale): (f64, f64, f64) = (0.0, 0.0, 1e-12);
        let rr = (model.name() == "planar_rr").then(mechanics::arms::PlanarRr::default);
        for k in 0..=steps {
            let t = self.duration * k as f64 / steps as f64;
            let (s, ds, dds) = quintic(t, self.duration);
            let q: Vec<f64> = self.from.iter().zip(&self.to).map(|(a, b)| a + (b - a) * s).collect();
            let qd: Vec<f64> = self.from.iter().zip(&self.to).map(|(a, b)| (b - a) * ds).collect();
            let qdd: Vec<f64> = self.from.iter().zip(&self.to).map(|(a, b)| (b - a) * dds).collect();
            let bad = |e: mechanics::ModelError| ctx.invalid("figure", format!("t = {t:.3} s"), e.to_string());
            crba(&model, &mut dd, &q, &mut m).map_err(bad)?;
            coriolis_centrifugal_torques(&model, &mut dd, &q, &qd, &mut h).map_err(bad)?;
            gravity_term(&model, &mut dd, &q, &mut g).map_err(bad)?;
            rnea(&model, &mut dd, &q, &qd, &qdd, &mut tau).map_err(bad)?;
            let inertial: Vec<f64> = (0..n).map(|i| (0..n).map(|j| m[(i, j)] * qdd[j]).sum()).collect();
            for i in 0..n {
                let sum = inertial[i] + h[i] + g[i];
                split_err = split_err.max((sum - tau[i]).abs());
                scale = scale.max(tau[i].abs());
                series[i][0].push(inertial[i]);
                series[i][1].push(h[i]);
                series[i][2].push(g[i]);
                series[i][3].push(tau[i]);
            }
            if let Some(arm) = &rr {
                let (q2, qd2, qdd2) = ([q[0], q[1]], [qd[0], qd[1]], nalgebra::Vector2::new(qdd[0], qdd[1]));
                let lag = arm.mass_matrix(&q2) * qdd2 + arm.coriolis_centrifugal(&q2, &qd2) + arm.gravity_torque(&q2);
                lagrange_err = lagrange_err.max((lag[0] - tau[0]).abs()).max((lag[1] - tau[1]).abs());
            }
            t_axis.push(t);
        }
        let (w, hgt) = (ctx.scene.output.width, ctx.scene.output.height);
        let mut files = Vec::new();
        for (i, s) in series.into_iter().enumerate() {
            let unit = if model.joints()[i].kind == mechanics::chain::JointKind::Revolute { "N·m" } else { "N" };
            let [inertial, coriolis, gravity, total] = s;
            let plot = LinePlot::new(format!("{} — joint {}", ctx.scene.title, i + 1), ("time t", "s"), (&format!("torque τ{}", sub(i + 1)), unit))
                .size(w, hgt)
                .series(Series::new("inertial  M(q) q̈", t_axis.clone(), inertial).color(Color::palette(0)).dashed())
                .series(Series::new("Coriolis/centrifugal  h(q, q̇)", t_axis.clone(), coriolis).color(Color::palette(1)).dotted())
                .series(Series::new("gravity  g(q)", t_axis.clone(), gravity).color(Color::palette(2)).dashed())
                .series(Series::new("total τ (RNEA)", t_axis.clone(), total).color(Color::BLACK).width(3));
            let stem = if i == 0 { "figure".to_string() } else { format!("joint_{}", i + 1) };
            files.extend(draw::save_plot(ctx, &stem, |p| plot.save(p))?);
        }
        let mut made = Made { files, ..Made::default() };
        made.figures.insert("max_split_error".into(), split_err / scale);
        if rr.is_some() {
            made.figures.insert("max_lagrange_error".into(), lagrange_err / scale);
        }
        Ok(made)
    }
}

/// `kind = "mass_matrix"`: M(q) at `q` as a heat map with the values in the
/// cells (§6.4.2), by the composite-rigid-body algorithm, checked against
/// the unit-vector method of Newton–Euler (column j = RNEA with q̈ = e_j, no
/// gravity, q̇ = 0).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MassMatrix {
    /// Configuration \[rad or m\].
    pub q: Vec<f64>,
}

impl MassMatrix {
    pub(crate) fn make(&self, ctx: &mut Ctx) -> Result<Made, SceneError> {
        let model = ctx.model()?;
        let n = model.dof();
        if self.q.len() != n {
            return Err(ctx.invalid("figure.q", self.q.len(), format!("{n} joint values")));
        }
        let mut dd = DynamicsData::new(&model);
        let (mut m, mut mu) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
        let bad = |e: mechanics::ModelError| ctx.invalid("figure.q", format!("{:?}", self.q), e.to_string());
        crba(&model, &mut dd, &self.q, &mut m).map_err(bad)?;
        mass_matrix_unit_vector(&model, &mut dd, &self.q, &mut mu).map_err(bad)?;
        let scale = m.abs().max().max(1e-12);
        let diff = (&m - &mu).abs().max() / scale;
        let asym = (&m - m.transpose()).abs().max() / scale;
        let min_eig = m.clone().symmetric_eigen().eigenvalues.min();
        let names: Vec<String> = (0..n).map(|i| format!("q{}", sub(i + 1))).collect();
        let values: Vec<Vec<f64>> = (0..n).map(|i| (0..n).map(|j| m[(i, j)]).collect()).collect();
        let unit = if model.joints().iter().all(|j| j.kind == mechanics::chain::JointKind::Revolute) { "kg·m²" } else { "kg, kg·m, kg·m²" };
        let map = HeatMap::new(ctx.scene.title.clone(), names.clone(), names, values, unit).size(ctx.scene.output.width, ctx.scene.output.height);
        let files = draw::save_plot(ctx, "figure", |p| map.save(p))?;
        let mut made = Made { files, ..Made::default() };
        made.figures.insert("max_unit_vector_error".into(), diff);
        made.figures.insert("max_asymmetry".into(), asym);
        made.figures.insert("min_eigenvalue".into(), min_eig);
        Ok(made)
    }
}

/// `kind = "rod_inertia"`: a uniform rod of `mass` \[kg\] and `length` \[m\]:
/// its moment of inertia about a perpendicular axis at distance d from the
/// centre, I(d) = mL²/12 + m d² (parallel-axis theorem, §6.1.1–§6.1.2),
/// plotted for d from the centre to the end, with the textbook values
/// mL²/12 (centre) and mL²/3 (end) marked.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RodInertia {
    /// Rod mass \[kg\] (> 0).
    pub mass: f64,
    /// Rod length \[m\] (> 0).
    pub length: f64,
}

impl RodInertia {
    pub(crate) fn make(&self, ctx: &mut Ctx) -> Result<Made, SceneError> {
        use mechanics::inertia::{parallel_axis, rod_inertia_centre, rod_inertia_end, RigidBodyInertia};
        if !(self.mass > 0.0 && self.mass.is_finite()) {
            return Err(ctx.invalid("figure.mass", self.mass, "a mass > 0 kg"));
        }
        if !(self.length > 0.0 && self.length.is_finite()) {
            return Err(ctx.invalid("figure.length", self.length, "a length > 0 m"));
        }
        let (m, l) = (self.mass, self.length);
        let rod = RigidBodyInertia::uniform_rod_x(m, l);
        let ic = rod.inertia[(2, 2)];
        let (mut d_axis, mut i_axis) = (Vec::new(), Vec::new());
        let mut pa_err: f64 = 0.0;
        for k in 0..=100 {
            let d = 0.5 * l * k as f64 / 100.0;
            let i_pa = parallel_axis(&rod.inertia, m, &Vector3::new(d, 0.0, 0.0))[(2, 2)];
            // By direct integration over 2000 slices of the rod.
            let slices = 2000;
            let i_int: f64 = (0..slices).map(|s| {
                let x = -0.5 * l + l * (s as f64 + 0.5) / slices as f64;
                (m / slices as f64) * (x - d) * (x - d)
            }).sum();
            pa_err = pa_err.max((i_pa - i_int).abs() / (m * l * l));
            d_axis.push(d);
            i_axis.push(i_pa);
        }
        let closed = ((ic - rod_inertia_centre(m, l)).abs() + (i_axis[100] - rod_inertia_end(m, l)).abs()) / (m * l * l);
        let (w, h) = (ctx.scene.output.width, ctx.scene.output.height);
        let plot = LinePlot::new(ctx.scene.title.clone(), ("pivot distance from the centre d", "m"), ("moment of inertia I", "kg·m²"))
            .size(w, h)
            .series(Series::new("I(d) = mL²/12 + m d²", d_axis, i_axis).color(Color::palette(0)).width(3))
            .series(Series::new(format!("centre: mL²/12 = {:.4} kg·m²", rod_inertia_centre(m, l)), vec![0.0], vec![rod_inertia_centre(m, l)]).points().width(9).color(Color::palette(1)))
            .series(Series::new(format!("end: mL²/3 = {:.4} kg·m²", rod_inertia_end(m, l)), vec![0.5 * l], vec![rod_inertia_end(m, l)]).points().width(9).color(Color::palette(3)));
        let files = draw::save_plot(ctx, "figure", |p| plot.save(p))?;
        let mut made = Made { files, ..Made::default() };
        made.figures.insert("max_parallel_axis_error".into(), pa_err);
        made.figures.insert("max_closed_form_error".into(), closed);
        Ok(made)
    }
}
