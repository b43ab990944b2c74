//! §3.3 general numerical inverse kinematics for any chain: Levenberg–Marquardt
//! (damped least squares with error-dependent damping, Sugihara 2011) on the
//! hand pose or position, joint limits by projection, seeded random restarts.

use nalgebra::{DMatrix, DVector};

use super::IkError;
use crate::chain::{Data, Model};
use crate::kinematics::jacobian::jacobian;
use crate::transforms::{pose_error, Transform};

/// What numerical IK matches.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IkTarget {
    /// Position and orientation of the hand (6 equations).
    Pose,
    /// Position of the hand origin only (3 equations).
    Position,
}

/// Options of [`solve`].
#[derive(Debug, Clone, PartialEq)]
pub struct IkOptions {
    /// Pose or position only.
    pub target: IkTarget,
    /// Converged when the residual ‖e‖ (position error \[m\] and rotation-vector error
    /// \[rad\] stacked) is below this.
    pub tolerance: f64,
    /// LM iterations per start.
    pub max_iterations: usize,
    /// Random restarts after the first start (the seed q).
    pub restarts: usize,
    /// Base damping λ̄ added to ½‖e‖² (keeps steps bounded near singularities).
    pub damping: f64,
    /// Keep q within the position limits (projection after each step); random
    /// starts are drawn within the limits (or ±π where a joint has none).
    pub respect_limits: bool,
    /// Seed of the restart generator (same seed, same answer).
    pub seed: u64,
}

impl Default for IkOptions {
    /// Full pose, tolerance 1e-10, 100 iterations, 20 restarts, λ̄ = 1e-6,
    /// limits respected, seed 1.
    fn default() -> Self {
        IkOptions {
            target: IkTarget::Pose,
            tolerance: 1e-10,
            max_iterations: 100,
            restarts: 20,
            damping: 1e-6,
            respect_limits: true,
            seed: 1,
        }
    }
}

/// A converged numerical IK solution.
#[derive(Debug, Clone, PartialEq)]
pub struct IkSolution {
    /// Joint variables [rad or m].
    pub q: Vec<f64>,
    /// Final residual ‖e‖ (≤ the tolerance).
    pub residual: f64,
    /// Total LM iterations used, all starts together.
    pub iterations: usize,
    /// Which start converged (0 = the seed q).
    pub start: usize,
}

/// SplitMix64: a tiny seeded generator for restarts (reproducible, no dependency).
#[derive(Debug, Clone)]
struct SplitMix64(u64);

impl SplitMix64 {
    fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn error_into(target: &Transform, hand: &Transform, mode: IkTarget, e: &mut DVector<f64>) {
    if mode == IkTarget::Pose {
        e.fixed_rows_mut::<6>(0).copy_from(&pose_error(target, hand));
    } else {
        e.fixed_rows_mut::<3>(0).copy_from(&(target.pos - hand.pos));
    }
}

/// §3.3 numerical IK: finds q with hand pose (or position) = `target`
/// (reference frame), starting from `q_seed` and then from seeded random
/// configurations. Each LM step solves (JᵀJ + (½‖e‖² + λ̄) I) Δq = Jᵀ e with
/// e = [p* − p; rotvec(R* Rᵀ)]. Returns the first solution with residual ≤
/// tolerance, or [`IkError::Unreachable`] with the best residual and q found.
pub fn solve(model: &Model, target: &Transform, q_seed: &[f64], opts: &IkOptions) -> Result<IkSolution, IkError> {
    model.check_q("q_seed", q_seed)?;
    let n = model.dof();
    let m = if opts.target == IkTarget::Pose { 6 } else { 3 };
    let mut data = Data::new(model);
    let (mut e, mut g, mut h) = (DVector::zeros(m), DVector::zeros(n), DMatrix::zeros(n, n));
    let mut q = q_seed.to_vec();
    let mut trial = vec![0.0; n];
    let lower = model.lower_limits();
    let upper = model.upper_limits();
    let clamp = |q: &mut [f64]| {
        if opts.respect_limits {
            for i in 0..n {
                q[i] = q[i].clamp(lower[i], upper[i]);
            }
        }
    };
    let mut rng = SplitMix64(opts.seed);
    let (mut best_residual, mut best_q) = (f64::INFINITY, q.clone());
    let mut iterations = 0;
    for start in 0..=opts.restarts {
        if start > 0 {
            for i in 0..n {
                let (lo, hi) = if opts.respect_limits && lower[i].is_finite() && upper[i].is_finite() {
                    (lower[i], upper[i])
                } else {
                    (-std::f64::consts::PI, std::f64::consts::PI)
                };
                q[i] = lo + (hi - lo) * rng.next_f64();
            }
        }
        clamp(&mut q);
        jacobian(model, &mut data, &q)?;
        error_into(target, &data.hand, opts.target, &mut e);
        let mut err2 = e.norm_squared();
        for _ in 0..opts.max_iterations {
            if err2.sqrt() <= opts.tolerance {
                break;
            }
            iterations += 1;
            let j = data.jacobian.rows(0, m);
            h.gemm_tr(1.0, &j, &j, 0.0);
            g.gemv_tr(1.0, &j, &e, 0.0);
            let lambda = 0.5 * err2 + opts.damping;
            for i in 0..n {
                h[(i, i)] += lambda;
            }
            if crate::dynamics::cholesky_solve_in_place(&mut h, &mut g).is_none() {
                break;
            }
            for i in 0..n {
                trial[i] = q[i] + g[i];
            }
            clamp(&mut trial);
            jacobian(model, &mut data, &trial)?;
            error_into(target, &data.hand, opts.target, &mut e);
            let new_err2 = e.norm_squared();
            q.copy_from_slice(&trial);
            if (err2 - new_err2).abs() < 1e-30 && new_err2.sqrt() > opts.tolerance {
                err2 = new_err2;
                break; // stalled (e.g. against a limit or outside the workspace)
            }
            err2 = new_err2;
        }
        let residual = err2.sqrt();
        if residual < best_residual {
            best_residual = residual;
            best_q.copy_from_slice(&q);
        }
        if residual <= opts.tolerance {
            return Ok(IkSolution { q, residual, iterations, start });
        }
    }
    Err(IkError::Unreachable { best_residual, best_q })
}
