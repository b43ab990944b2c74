//! §3.3 inverse kinematics: closed forms with every branch ([`closed_form`]),
//! chosen by the chain's structure ([`structure`]), and general numerical IK
//! ([`numerical`]).

pub mod closed_form;
pub mod numerical;
pub mod structure;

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
pub use structure::Structure;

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

/// §3.3 every inverse-kinematics solution for `target` (reference frame).
/// When the chain's geometry admits a closed form ([`Structure::recognise`]:
/// PP, RP and RR planar arms and the spatial RRR — hand position — and the
/// Puma-560 DH pattern — full pose; recognised from the chain's joints with
/// its own lengths, offsets, base and tool, whatever its name), every branch
/// whose FK reproduces the target within [`SOLUTION_CHECK_TOL`]; otherwise
/// one numerical solution (full pose for n ≥ 6 joints, position otherwise)
/// from the middle of the joint limits with [`IkOptions::default`].
pub fn solve_all(model: &Model, target: &Transform) -> Result<(IkMethod, Vec<Vec<f64>>), IkError> {
    if let Some(structure) = Structure::recognise(model) {
        let full_pose = structure.full_pose();
        let mut kept = Vec::new();
        for q in structure.solve(target)? {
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
        if !kept.is_empty() {
            return Ok((IkMethod::ClosedForm, kept));
        }
        // The recognised form reproduced nothing (e.g. a target at the edge
        // of the tolerance): numerical IK below decides.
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
