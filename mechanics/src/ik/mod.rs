//! §3.3 inverse kinematics: closed forms with every branch ([`closed_form`])
//! and general numerical IK ([`numerical`]).

pub mod closed_form;
pub mod numerical;

use thiserror::Error;

use crate::error::ModelError;

/// Why inverse kinematics found no solution.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum IkError {
    /// No configuration reaches the target: `best_residual` is the smallest
    /// error found (numerical IK: ‖e‖ in m/rad; closed forms: the distance \[m\]
    /// by which the target lies outside the workspace), `best_q` the q that
    /// achieved it (empty for closed forms).
    #[error("target unreachable: best residual {best_residual:.3e}")]
    Unreachable {
        /// Smallest residual found.
        best_residual: f64,
        /// Configuration of the smallest residual (empty for closed forms).
        best_q: Vec<f64>,
    },
    /// The model or an argument is invalid.
    #[error(transparent)]
    Model(#[from] ModelError),
}

pub use numerical::{IkOptions, IkSolution, IkTarget};

use crate::chain::builtins::SpatialRrrParams;
use crate::chain::Model;
use crate::transforms::Transform;

/// How [`solve_all`] found its solutions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IkMethod {
    /// A closed form of §3.3 (all branches).
    ClosedForm,
    /// Numerical IK (one solution).
    Numerical,
}

/// Tolerance [m, rad entry-wise] with which [`solve_all`] checks that a closed-form
/// branch reproduces the target.
pub const SOLUTION_CHECK_TOL: f64 = 1e-9;

/// §3.3 every inverse-kinematics solution for `target` (reference frame):
/// the closed form of the builtin arms (`planar_pp`, `planar_rp`,
/// `planar_rr`, `spatial_rrr` — hand position — and `puma560` — full pose),
/// keeping only branches whose FK reproduces the target within
/// [`SOLUTION_CHECK_TOL`]; for any other model one numerical solution
/// (full pose for n ≥ 6 joints, position otherwise) from the middle of the
/// joint limits with [`IkOptions::default`].
pub fn solve_all(model: &Model, target: &Transform) -> Result<(IkMethod, Vec<Vec<f64>>), IkError> {
    let xy = target.pos.xy();
    let closed: Option<Vec<Vec<f64>>> = match model.name() {
        "planar_pp" if model.dof() == 2 => Some(closed_form::planar_pp(&xy).into_iter().map(Vec::from).collect()),
        "planar_rp" if model.dof() == 2 => Some(closed_form::planar_rp(&xy).into_iter().map(Vec::from).collect()),
        "planar_rr" if model.dof() == 2 => {
            let (l1, l2) = planar_lengths(model);
            Some(closed_form::planar_rr(l1, l2, &xy)?.into_iter().map(Vec::from).collect())
        }
        "spatial_rrr" if model.dof() == 3 => Some(
            closed_form::spatial_rrr(&SpatialRrrParams::default(), &target.pos)?.into_iter().map(Vec::from).collect(),
        ),
        "puma560" if model.dof() == 6 => {
            let p = closed_form::Puma560Params { base: *model.base(), tool: *model.tool(), ..Default::default() };
            Some(closed_form::puma560(&p, target)?.into_iter().map(Vec::from).collect())
        }
        _ => None,
    };
    if let Some(sols) = closed {
        let full_pose = model.name() == "puma560";
        let mut kept = Vec::with_capacity(sols.len());
        for q in sols {
            let t = model.fkine(&q)?;
            let ok = if full_pose {
                t.max_abs_diff(target) < SOLUTION_CHECK_TOL
            } else {
                (t.pos - target.pos).abs().max() < SOLUTION_CHECK_TOL
            };
            if ok {
                kept.push(q);
            }
        }
        return Ok((IkMethod::ClosedForm, kept));
    }
    let mid: Vec<f64> = model
        .joints()
        .iter()
        .map(|j| if j.limits.lower.is_finite() && j.limits.upper.is_finite() { 0.5 * (j.limits.lower + j.limits.upper) } else { 0.0 })
        .collect();
    let opts = IkOptions {
        target: if model.dof() >= 6 { IkTarget::Pose } else { IkTarget::Position },
        ..IkOptions::default()
    };
    let sol = numerical::solve(model, target, &mid, &opts)?;
    Ok((IkMethod::Numerical, vec![sol.q]))
}

/// Link lengths a1, a2 of a standard-DH planar RR chain (as built by the builtins).
fn planar_lengths(model: &Model) -> (f64, f64) {
    let a = |i: usize| match model.joints()[i].placement {
        crate::chain::Placement::StandardDh { a, .. } => a,
        _ => f64::NAN,
    };
    (a(0), a(1))
}
