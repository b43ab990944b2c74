//! §8.1 kinematic redundancy of serial arms: an arm with n joints on an
//! m-dimensional hand task, m < n (SPEC: `planar_rrr` on the 2-D hand
//! position, the 7-DOF Panda on the 6-D pose).
//!
//! - [`RowSvd`]: the SVD J = U Σ Vᵀ of an m×n task Jacobian (m ≤ n) by
//!   one-sided Jacobi rotations on its rows (Hestenes): fixed-size, no
//!   allocation, accurate singular values.
//! - [`Pseudoinverse`]: from that SVD, the Moore–Penrose pseudo-inverse
//!   J⁺ = V Σ⁻¹ Uᵀ (§8.1, minimum-norm q̇ for a given ẋ), damped near a
//!   singularity (J⁺_λ = V Σ (Σ² + λ²)⁻¹ Uᵀ, λ switched on smoothly as σ_min
//!   falls below a threshold), the weighted pseudo-inverse
//!   J⁺_W = W⁻¹Jᵀ(JW⁻¹Jᵀ)⁻¹ (minimum q̇ᵀWq̇), the null-space projector
//!   I − J⁺J, and a [`PinvReport`] (σ_min, σ_max, condition number, rank, λ).
//! - Secondary objectives H(q) to be **maximised**, as gradients ∇H that the
//!   null space carries out without disturbing the hand (§8.1,
//!   q̇ = J⁺ẋ + (I − J⁺J) k ∇H): joint-limit avoidance ([`joint_centering`],
//!   [`joint_limit_barrier`]), manipulability ([`manipulability_gradient`],
//!   analytic), distance from an obstacle point to the nearest link point
//!   ([`nearest_link_point`], [`obstacle_distance_gradient`]).
//! - Control ticks: [`ResolvedRate`] (velocity level, q̇ command). The
//!   acceleration level with the dynamics (§8.2, q̈ command and
//!   τ = M q̈ + h + g by RNEA, optionally inertia-weighted) is the one
//!   resolved-acceleration law of `control/resolved_acceleration.rs`, with
//!   this file's [`Pseudoinverse`] and [`Secondary`] plugged in
//!   ([`crate::control::RedundantResolvedAcceleration`]).
//!
//! Conventions: SPEC (see [`crate::conventions`]). The task is a selection of
//! `M` rows of the 6×n geometric hand Jacobian (rows [v; ω], reference axes),
//! given as row indices: `[0, 1]` for a planar arm's (v_x, v_y),
//! `[0, 1, 2, 3, 4, 5]` for the full pose. Task errors are
//! e = S [p_d − p; rotvec(R_d Rᵀ)] (S = that row selection) [m; rad].
//! Every per-tick function works in a workspace created once and allocates
//! nothing.

use nalgebra::{Cholesky, SMatrix, SVector, Vector3, Vector6};

use crate::chain::{Data, JointKind, Model};
use crate::error::ModelError;
use crate::kinematics::jacobian::jacobian;
use crate::transforms::{pose_error, Transform};

/// Most Jacobi sweeps of [`RowSvd::compute`] (it converges quadratically;
/// a 6×7 Jacobian takes 5–8).
pub const MAX_JACOBI_SWEEPS: usize = 40;

/// Relative orthogonality below which two rows count as orthogonal in the
/// Jacobi iteration: |w_p · w_q| ≤ tol ‖w_p‖ ‖w_q‖.
const JACOBI_TOL: f64 = 1e-15;

/// §8.1 singular-value decomposition J = U Σ Vᵀ of an m×n matrix, m ≤ n,
/// stored as J = U W with W = Σ Vᵀ (rows w_i = σ_i v_iᵀ mutually orthogonal).
/// Computed by one-sided Jacobi rotations on the rows of J; singular values
/// sorted σ_1 ≥ … ≥ σ_m ≥ 0. Units: those of J (m/rad, 1 for a hand Jacobian).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RowSvd<const M: usize, const N: usize> {
    /// Left singular vectors u_i as the columns of an m×m orthogonal matrix.
    pub u: SMatrix<f64, M, M>,
    /// Singular values σ_i, descending.
    pub sigma: SVector<f64, M>,
    /// W = Uᵀ J = Σ Vᵀ: row i is σ_i v_iᵀ (v_i the right singular vectors).
    pub w: SMatrix<f64, M, N>,
    /// Jacobi sweeps the last decomposition took.
    pub sweeps: usize,
}

impl<const M: usize, const N: usize> Default for RowSvd<M, N> {
    fn default() -> Self {
        RowSvd { u: SMatrix::identity(), sigma: SVector::zeros(), w: SMatrix::zeros(), sweeps: 0 }
    }
}

impl<const M: usize, const N: usize> RowSvd<M, N> {
    /// Decomposes `j` (m×n, m ≤ n; panics otherwise — a compile-time size in
    /// practice). Allocation-free.
    pub fn compute(&mut self, j: &SMatrix<f64, M, N>) {
        assert!(M <= N, "RowSvd needs m <= n (a task no larger than the joint space)");
        self.u = SMatrix::identity();
        self.w = *j;
        let w = &mut self.w;
        let u = &mut self.u;
        let mut d = [0.0f64; M];
        let mut sweeps = 0;
        for _ in 0..MAX_JACOBI_SWEEPS {
            sweeps += 1;
            for (i, di) in d.iter_mut().enumerate() {
                *di = row_dot(w, i, i);
            }
            let mut rotated = false;
            for p in 0..M {
                for q in p + 1..M {
                    let (alpha, beta) = (d[p], d[q]);
                    let gamma = row_dot(w, p, q);
                    if gamma.abs() <= JACOBI_TOL * (alpha * beta).sqrt() || gamma == 0.0 {
                        continue;
                    }
                    rotated = true;
                    let zeta = (beta - alpha) / (2.0 * gamma);
                    let t = zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt());
                    let c = 1.0 / (1.0 + t * t).sqrt();
                    let s = c * t;
                    for k in 0..N {
                        let (wp, wq) = (w[(p, k)], w[(q, k)]);
                        w[(p, k)] = c * wp - s * wq;
                        w[(q, k)] = s * wp + c * wq;
                    }
                    for k in 0..M {
                        let (up, uq) = (u[(k, p)], u[(k, q)]);
                        u[(k, p)] = c * up - s * uq;
                        u[(k, q)] = s * up + c * uq;
                    }
                    d[p] = alpha - t * gamma;
                    d[q] = beta + t * gamma;
                }
            }
            if !rotated {
                break;
            }
        }
        self.sweeps = sweeps;
        for i in 0..M {
            self.sigma[i] = row_dot(w, i, i).sqrt();
        }
        // Selection sort, descending (m ≤ 6: at most 15 comparisons).
        for i in 0..M {
            let mut best = i;
            for k in i + 1..M {
                if self.sigma[k] > self.sigma[best] {
                    best = k;
                }
            }
            if best != i {
                self.sigma.swap_rows(i, best);
                self.w.swap_rows(i, best);
                self.u.swap_columns(i, best);
            }
        }
    }

    /// Right singular vector v_i (unit, n entries) for σ_i > 0; zero otherwise.
    pub fn v(&self, i: usize) -> SVector<f64, N> {
        let s = self.sigma[i];
        if s > 0.0 {
            self.w.row(i).transpose() / s
        } else {
            SVector::zeros()
        }
    }
}

#[inline(always)]
fn row_dot<const M: usize, const N: usize>(w: &SMatrix<f64, M, N>, p: usize, q: usize) -> f64 {
    let mut s = 0.0;
    for k in 0..N {
        s += w[(p, k)] * w[(q, k)];
    }
    s
}

/// §8.1 options of [`Pseudoinverse`]: the damping schedule near singular
/// configurations and the rank tolerance. Units: those of the singular values
/// of J (m/rad for position rows).
///
/// Damping (Nakamura & Hanafusa 1986; Chiaverini 1997): λ² = 0 while
/// σ_min ≥ ε, else λ² = (1 − (σ_min/ε)²) λ_max², so J⁺_λ = V Σ (Σ² + λ²)⁻¹ Uᵀ
/// equals J⁺ away from singularities and every gain σ/(σ² + λ²) stays
/// ≤ max(1/ε, 1/(2λ_max)) through one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PinvOptions {
    /// ε: damping starts when σ_min < ε (0 = never damp).
    pub damping_threshold: f64,
    /// λ_max: the damping factor reached at σ_min = 0.
    pub max_damping: f64,
    /// Singular values ≤ this count as zero: they set the rank, drop out of the
    /// undamped inverse and their directions join the null space.
    pub rank_tol: f64,
}

impl PinvOptions {
    /// The plain Moore–Penrose pseudo-inverse (no damping), rank tolerance 1e-10.
    pub fn undamped() -> Self {
        PinvOptions { damping_threshold: 0.0, max_damping: 0.0, rank_tol: 1e-10 }
    }

    /// Damped below σ_min = `threshold` up to λ = `max_damping` (rank tolerance 1e-10).
    pub fn damped(threshold: f64, max_damping: f64) -> Self {
        PinvOptions { damping_threshold: threshold, max_damping, rank_tol: 1e-10 }
    }
}

impl Default for PinvOptions {
    /// Damped below σ_min = 0.02 up to λ = 0.05 (unit-scale arms: a hand
    /// Jacobian of a ~1 m arm has σ ~ 0.1–1 m/rad away from singularities).
    fn default() -> Self {
        PinvOptions::damped(0.02, 0.05)
    }
}

/// §8.1 what the last pseudo-inverse saw: singular values, condition and the
/// damping used.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PinvReport {
    /// Largest singular value σ_max.
    pub sigma_max: f64,
    /// Smallest singular value σ_min (the distance to a singular configuration).
    pub sigma_min: f64,
    /// Condition number κ = σ_max / σ_min (∞ at a singularity).
    pub condition: f64,
    /// Number of singular values above [`PinvOptions::rank_tol`].
    pub rank: usize,
    /// Damping factor λ applied (0 = the exact pseudo-inverse).
    pub damping: f64,
}

/// §8.1 pseudo-inverse workspace of an m×n task Jacobian (m ≤ n): the SVD, J⁺
/// (damped by [`PinvOptions`]), the null-space projector I − J⁺J and the
/// report. Fixed-size; [`Pseudoinverse::compute`] allocates nothing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pseudoinverse<const M: usize, const N: usize> {
    /// Damping schedule and rank tolerance.
    pub options: PinvOptions,
    /// SVD of the last (scaled, for the weighted form) Jacobian.
    pub svd: RowSvd<M, N>,
    /// J⁺ (n×m): damped Moore–Penrose inverse, or the weighted one after
    /// [`Pseudoinverse::compute_weighted`].
    pub pinv: SMatrix<f64, N, M>,
    /// Null-space projector P (n×n) with J P = 0: I − Σ_{σ_i > tol} v_i v_iᵀ
    /// (= I − J⁺J for the exact inverse; kept an exact projector when J⁺ is
    /// damped so that null-space motion never moves the hand). For the weighted
    /// form, P_W = I − J⁺_W J.
    pub null_projector: SMatrix<f64, N, N>,
    /// Singular values, condition and damping of the last call.
    pub report: PinvReport,
}

impl<const M: usize, const N: usize> Pseudoinverse<M, N> {
    /// A workspace with the given options.
    pub fn new(options: PinvOptions) -> Self {
        Pseudoinverse {
            options,
            svd: RowSvd::default(),
            pinv: SMatrix::zeros(),
            null_projector: SMatrix::identity(),
            report: PinvReport::default(),
        }
    }

    /// §8.1 SVD of `j`, then J⁺ (damped per the options) and the report;
    /// not the null-space projector (see [`Pseudoinverse::compute`]).
    pub fn compute_pinv(&mut self, j: &SMatrix<f64, M, N>) -> PinvReport {
        self.svd.compute(j);
        let o = self.options;
        let s = &self.svd.sigma;
        let (smax, smin) = (s[0], s[M - 1]);
        let lambda2 = if smin < o.damping_threshold {
            let r = smin / o.damping_threshold;
            (1.0 - r * r) * o.max_damping * o.max_damping
        } else {
            0.0
        };
        let mut rank = 0;
        // f_i multiplies w_i u_iᵀ: J⁺ = Σ w_iᵀ u_iᵀ / (σ_i² + λ²) (σ_i v_i = w_iᵀ).
        let mut f = [0.0f64; M];
        for i in 0..M {
            let s2 = s[i] * s[i];
            if s[i] > o.rank_tol {
                rank += 1;
            }
            f[i] = if lambda2 > 0.0 {
                1.0 / (s2 + lambda2)
            } else if s[i] > o.rank_tol {
                1.0 / s2
            } else {
                0.0
            };
        }
        let w = &self.svd.w;
        let u = &self.svd.u;
        for k in 0..N {
            for r in 0..M {
                let mut acc = 0.0;
                for i in 0..M {
                    acc += w[(i, k)] * f[i] * u[(r, i)];
                }
                self.pinv[(k, r)] = acc;
            }
        }
        self.report = PinvReport {
            sigma_max: smax,
            sigma_min: smin,
            condition: if smin > 0.0 { smax / smin } else { f64::INFINITY },
            rank,
            damping: lambda2.sqrt(),
        };
        self.report
    }

    /// §8.1 J⁺ and the null-space projector P = I − Σ_{σ_i > tol} v_i v_iᵀ of
    /// `j` (m×n). Returns the report; results in `pinv`, `null_projector`.
    pub fn compute(&mut self, j: &SMatrix<f64, M, N>) -> PinvReport {
        let report = self.compute_pinv(j);
        self.fill_projector();
        report
    }

    /// P = I − Σ_{σ_i > tol} w_iᵀ w_i / σ_i² from the current SVD.
    fn fill_projector(&mut self) {
        let w = &self.svd.w;
        let mut g = [0.0f64; M];
        for (i, gi) in g.iter_mut().enumerate() {
            let s = self.svd.sigma[i];
            *gi = if s > self.options.rank_tol { 1.0 / (s * s) } else { 0.0 };
        }
        for a in 0..N {
            for b in a..N {
                let mut acc = 0.0;
                for i in 0..M {
                    acc += w[(i, a)] * w[(i, b)] * g[i];
                }
                let v = if a == b { 1.0 - acc } else { -acc };
                self.null_projector[(a, b)] = v;
                self.null_projector[(b, a)] = v;
            }
        }
    }

    /// §8.1 weighted pseudo-inverse J⁺_W = W⁻¹Jᵀ(JW⁻¹Jᵀ)⁻¹ (q̇ = J⁺_W ẋ minimises
    /// q̇ᵀ W q̇ subject to J q̇ = ẋ; W = M(q) gives the inertia-weighted,
    /// dynamically consistent inverse) and P_W = I − J⁺_W J, for a symmetric
    /// positive definite n×n `weight`. Computed from the SVD of J̃ = J L⁻ᵀ
    /// (W = L Lᵀ, Cholesky): J⁺_W = L⁻ᵀ J̃⁺, P_W = L⁻ᵀ (I − J̃⁺J̃) Lᵀ. Damping
    /// and the report refer to J̃. Errors with `Singular` when W is not positive
    /// definite. Allocation-free.
    pub fn compute_weighted(
        &mut self,
        j: &SMatrix<f64, M, N>,
        weight: &SMatrix<f64, N, N>,
    ) -> Result<PinvReport, ModelError> {
        let chol =
            Cholesky::new(*weight).ok_or(ModelError::Singular("weight matrix W of the weighted pseudo-inverse"))?;
        let l = chol.l();
        let l_inv = l.try_inverse().ok_or(ModelError::Singular("weight matrix W of the weighted pseudo-inverse"))?;
        let l_inv_t = l_inv.transpose();
        let jt = j * l_inv_t;
        let report = self.compute_pinv(&jt);
        self.fill_projector();
        self.pinv = l_inv_t * self.pinv;
        self.null_projector = l_inv_t * self.null_projector * l.transpose();
        Ok(report)
    }

    /// §8.1 resolution q̇ = J⁺ ẋ + P z: the task part plus the null-space part
    /// of an arbitrary joint vector z (e.g. k ∇H). Uses the last computed J⁺, P.
    pub fn resolve(&self, xdot: &SVector<f64, M>, z: &SVector<f64, N>) -> SVector<f64, N> {
        self.pinv * xdot + self.null_projector * z
    }
}

impl<const M: usize, const N: usize> Default for Pseudoinverse<M, N> {
    fn default() -> Self {
        Pseudoinverse::new(PinvOptions::default())
    }
}

/// §8.1 Moore–Penrose pseudo-inverse J⁺ (n×m) of an m×n `j`, m ≤ n, by SVD
/// (teaching form of [`Pseudoinverse::compute`], undamped).
pub fn pinv<const M: usize, const N: usize>(j: &SMatrix<f64, M, N>) -> SMatrix<f64, N, M> {
    let mut p = Pseudoinverse::new(PinvOptions::undamped());
    p.compute_pinv(j);
    p.pinv
}

/// §8.1 damped least-squares inverse Jᵀ(JJᵀ + λ²I)⁻¹ with a constant `lambda`
/// (same units as J), by SVD.
pub fn damped_pinv<const M: usize, const N: usize>(j: &SMatrix<f64, M, N>, lambda: f64) -> SMatrix<f64, N, M> {
    // threshold = ∞ makes λ² = max_damping² exactly (σ_min/∞ = 0).
    let mut p =
        Pseudoinverse::new(PinvOptions { damping_threshold: f64::INFINITY, max_damping: lambda, rank_tol: 1e-10 });
    p.compute_pinv(j);
    p.pinv
}

/// §8.1 null-space projector I − J⁺J (n×n) of an m×n `j`.
pub fn null_projector<const M: usize, const N: usize>(j: &SMatrix<f64, M, N>) -> SMatrix<f64, N, N> {
    let mut p = Pseudoinverse::new(PinvOptions::undamped());
    p.compute(j);
    p.null_projector
}

/// §8.1 weighted pseudo-inverse W⁻¹Jᵀ(JW⁻¹Jᵀ)⁻¹ for symmetric positive definite
/// `weight`; `None` when W is not positive definite.
pub fn weighted_pinv<const M: usize, const N: usize>(
    j: &SMatrix<f64, M, N>,
    weight: &SMatrix<f64, N, N>,
) -> Option<SMatrix<f64, N, M>> {
    let mut p = Pseudoinverse::new(PinvOptions::undamped());
    p.compute_weighted(j, weight).ok()?;
    Some(p.pinv)
}

/// Checks that the task rows are valid indices into [v; ω] (0…5) and distinct.
pub fn check_task_rows<const M: usize>(rows: &[usize; M]) -> Result<(), ModelError> {
    for (i, &r) in rows.iter().enumerate() {
        if r > 5 || rows[..i].contains(&r) {
            return Err(ModelError::InvalidParameter {
                name: format!("task row {i}"),
                value: r as f64,
                rule: "task rows must be distinct indices 0..=5 into [v; ω]",
            });
        }
    }
    Ok(())
}

/// §8.1 the task Jacobian S J (m×n): rows `rows` of the 6×n hand Jacobian
/// in `data` (run [`jacobian`] first).
pub fn task_jacobian<const M: usize, const N: usize>(data: &Data, rows: &[usize; M], out: &mut SMatrix<f64, M, N>) {
    for (r, &row) in rows.iter().enumerate() {
        for c in 0..N {
            out[(r, c)] = data.jacobian[(row, c)];
        }
    }
}

/// Selects `rows` of a 6-vector.
pub fn select_rows<const M: usize>(v: &Vector6<f64>, rows: &[usize; M]) -> SVector<f64, M> {
    SVector::from_fn(|r, _| v[rows[r]])
}

// ---------------------------------------------------------------------------
// Secondary objectives (H to maximise, gradients ∂H/∂q).
// ---------------------------------------------------------------------------

/// §8.1 joint-limit avoidance by centring (Liégeois 1977):
/// H(q) = −(1/2n) Σ_i ((q_i − q̄_i)/(q_max,i − q_min,i))², q̄ the mid-range;
/// writes ∂H/∂q_i = −(q_i − q̄_i)/(n (q_max,i − q_min,i)²) into `grad`
/// [1/rad] and returns H. Joints without finite limits contribute 0.
/// Panics when `q` or `grad` do not have n entries.
pub fn joint_centering(model: &Model, q: &[f64], grad: &mut [f64]) -> f64 {
    let n = model.dof();
    assert!(q.len() == n && grad.len() == n, "joint_centering: q and grad need {n} entries");
    let mut h = 0.0;
    for ((j, &qi), g) in model.joints().iter().zip(q).zip(grad.iter_mut()) {
        let (lo, hi) = (j.limits.lower, j.limits.upper);
        if !(lo.is_finite() && hi.is_finite()) || hi <= lo {
            *g = 0.0;
            continue;
        }
        let r = hi - lo;
        let e = qi - 0.5 * (lo + hi);
        h -= e * e / (r * r) / (2.0 * n as f64);
        *g = -e / (n as f64 * r * r);
    }
    h
}

/// §8.1 joint-limit avoidance by a barrier (Zghal, Dubey & Euler 1990):
/// H(q) = −Σ_i r_i² / (4 (q_max,i − q_i)(q_i − q_min,i)), r_i the range:
/// −1 per joint at mid-range, → −∞ at a limit, so its gradient
/// ∂H/∂q_i = r_i² (q_max,i + q_min,i − 2 q_i) / (4 ((q_max,i − q_i)(q_i − q_min,i))²)
/// [1/rad] grows without bound near a limit (unlike [`joint_centering`]).
/// The product is clamped at (10⁻³ r_i)² so a joint at or beyond its limit
/// still gets a finite push inward. Writes `grad`, returns H. Joints without
/// finite limits contribute 0. Panics on wrong lengths.
pub fn joint_limit_barrier(model: &Model, q: &[f64], grad: &mut [f64]) -> f64 {
    let n = model.dof();
    assert!(q.len() == n && grad.len() == n, "joint_limit_barrier: q and grad need {n} entries");
    let mut h = 0.0;
    for ((j, &qi), g) in model.joints().iter().zip(q).zip(grad.iter_mut()) {
        let (lo, hi) = (j.limits.lower, j.limits.upper);
        if !(lo.is_finite() && hi.is_finite()) || hi <= lo {
            *g = 0.0;
            continue;
        }
        let r = hi - lo;
        let floor = 1e-3 * r;
        let prod = ((hi - qi).max(floor)) * ((qi - lo).max(floor));
        h -= r * r / (4.0 * prod);
        *g = r * r * (hi + lo - 2.0 * qi) / (4.0 * prod * prod);
    }
    h
}

/// §8.1 manipulability w = √det(J_t J_tᵀ) = σ_1⋯σ_m of the task Jacobian and
/// its **analytic** gradient ∂w/∂q_k = w · tr(J_t⁺ ∂J_t/∂q_k) (from
/// ∂ ln det A = tr(A⁻¹ ∂A), A = J_t J_tᵀ), written into `grad`.
///
/// ∂J/∂q_k is the manipulator Hessian of the geometric Jacobian, column i
/// (J_i = [v_i; ω_i], z_k the axis of joint k, reference axes):
/// k ≤ i, joint k revolute: [z_k × v_i; z_k × ω_i]; k ≤ i, prismatic: 0;
/// k > i: [ω_i × v_k; 0]. Needs `data` from [`jacobian`] at q and `pinv`
/// computed from the same task rows (its SVD gives w; its *undamped* inverse
/// Σ w_iᵀu_iᵀ/σ_i² is rebuilt here, so damping does not bias the gradient).
/// Zero gradient when J_t is rank-deficient (w = 0). Allocation-free.
pub fn manipulability_gradient<const M: usize, const N: usize>(
    model: &Model,
    data: &Data,
    rows: &[usize; M],
    pinv: &Pseudoinverse<M, N>,
    grad: &mut SVector<f64, N>,
) -> f64 {
    let svd = &pinv.svd;
    let w_meas: f64 = svd.sigma.iter().product();
    grad.fill(0.0);
    if svd.sigma[M - 1] <= pinv.options.rank_tol {
        return w_meas;
    }
    // Exact J_t⁺ (n×m) from the SVD.
    let mut jp = [[0.0f64; M]; N];
    for (k, jpk) in jp.iter_mut().enumerate() {
        for (r, jpkr) in jpk.iter_mut().enumerate() {
            let mut acc = 0.0;
            for i in 0..M {
                acc += svd.w[(i, k)] * svd.u[(r, i)] / (svd.sigma[i] * svd.sigma[i]);
            }
            *jpkr = acc;
        }
    }
    let jac = &data.jacobian;
    let col = |i: usize| -> (Vector3<f64>, Vector3<f64>) {
        (jac.fixed_view::<3, 1>(0, i).into_owned(), jac.fixed_view::<3, 1>(3, i).into_owned())
    };
    let joints = model.joints();
    for k in 0..N {
        let z_k = data.joint_axes[k];
        let (v_k, _) = col(k);
        let revolute_k = joints[k].kind == JointKind::Revolute;
        let mut tr = 0.0;
        for (i, jpi) in jp.iter().enumerate() {
            let (v_i, w_i) = col(i);
            let (dv, dw) = if k <= i {
                if !revolute_k {
                    continue;
                }
                (z_k.cross(&v_i), z_k.cross(&w_i))
            } else {
                (w_i.cross(&v_k), Vector3::zeros())
            };
            for (r, &row) in rows.iter().enumerate() {
                let d = if row < 3 { dv[row] } else { dw[row - 3] };
                tr += jpi[r] * d;
            }
        }
        grad[k] = w_meas * tr;
    }
    w_meas
}

/// §8.1 the point of the arm's skeleton nearest to an obstacle point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkPoint {
    /// Link carrying the point (1…n).
    pub link: usize,
    /// The nearest point, reference frame \[m\].
    pub point: Vector3<f64>,
    /// Distance from it to the obstacle point \[m\].
    pub distance: f64,
    /// Unit vector from the link point towards the obstacle (zero when they coincide).
    pub normal: Vector3<f64>,
}

/// Closest point to `p` on the segment a–b.
fn closest_on_segment(a: &Vector3<f64>, b: &Vector3<f64>, p: &Vector3<f64>) -> Vector3<f64> {
    let ab = b - a;
    let len2 = ab.norm_squared();
    if len2 <= 0.0 {
        return *a;
    }
    let t = ((p - a).dot(&ab) / len2).clamp(0.0, 1.0);
    a + ab * t
}

/// §8.1 nearest point of the arm to `obstacle` (reference frame \[m\]). The arm
/// is its skeleton: link i (1…n) is the segment from the axis point of joint
/// i to that of joint i + 1 (the hand origin for i = n), both fixed on link i
/// for revolute joints (for a prismatic joint i the start point is its axis
/// point on link i − 1). The base (link 0) is left out: it cannot move away.
/// Needs the frames in `data` ([`crate::kinematics::fk_all`] or [`jacobian`]).
pub fn nearest_link_point(model: &Model, data: &Data, obstacle: &Vector3<f64>) -> LinkPoint {
    let n = model.dof();
    let mut best = LinkPoint { link: n, point: data.hand.pos, distance: f64::INFINITY, normal: Vector3::zeros() };
    for i in 0..n {
        let a = data.joint_points[i];
        let b = if i + 1 < n { data.joint_points[i + 1] } else { data.hand.pos };
        let c = closest_on_segment(&a, &b, obstacle);
        let d = (obstacle - c).norm();
        if d < best.distance {
            best = LinkPoint { link: i + 1, point: c, distance: d, normal: Vector3::zeros() };
        }
    }
    if best.distance > 0.0 {
        best.normal = (obstacle - best.point) / best.distance;
    }
    best
}

/// §8.1 obstacle avoidance: H(q) = d, the distance from the obstacle point to
/// the nearest link point p_c ([`nearest_link_point`]), and its gradient
/// ∂d/∂q_j = −nᵀ J_{c,j} (n the unit normal towards the obstacle, J_{c,j} the
/// linear-velocity column of joint j ≤ link at p_c: z_j × (p_c − p_j) or z_j;
/// p_c held fixed on its link — its sliding along the segment does not change
/// d to first order) [m/rad], written into `grad`. Returns the nearest point.
pub fn obstacle_distance_gradient<const N: usize>(
    model: &Model,
    data: &Data,
    obstacle: &Vector3<f64>,
    grad: &mut SVector<f64, N>,
) -> LinkPoint {
    let lp = nearest_link_point(model, data, obstacle);
    grad.fill(0.0);
    for (j, joint) in model.joints().iter().enumerate().take(lp.link) {
        let z = data.joint_axes[j];
        let v = match joint.kind {
            JointKind::Revolute => z.cross(&(lp.point - data.joint_points[j])),
            JointKind::Prismatic => z,
        };
        grad[j] = -lp.normal.dot(&v);
    }
    lp
}

/// §8.1 which joint-limit criterion a [`Secondary`] uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum JointLimitCriterion {
    /// [`joint_centering`] (Liégeois): quadratic pull to mid-range.
    Centering,
    /// [`joint_limit_barrier`] (Zghal et al.): push that grows without bound at a limit.
    #[default]
    Barrier,
}

/// §8.1 secondary objectives of a redundancy-resolution tick: z = Σ k ∇H
/// (gain 0 = off), carried out in the null space. Gains have the units that
/// make k ∇H a joint velocity [rad/s] (resolved rate) or acceleration
/// [rad/s²] (resolved acceleration).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Secondary {
    /// Gain of the joint-limit criterion.
    pub joint_limit_gain: f64,
    /// Which joint-limit criterion.
    pub joint_limit_criterion: JointLimitCriterion,
    /// Gain of the manipulability gradient ∇w.
    pub manipulability_gain: f64,
    /// Obstacle point (reference frame \[m\]) and the gain of ∇d.
    pub obstacle: Option<(Vector3<f64>, f64)>,
}

impl Secondary {
    /// No secondary objective (the minimum-norm solution).
    pub fn none() -> Self {
        Secondary::default()
    }

    /// Adds joint-limit avoidance with gain `k` and criterion `criterion`.
    pub fn with_joint_limits(mut self, k: f64, criterion: JointLimitCriterion) -> Self {
        self.joint_limit_gain = k;
        self.joint_limit_criterion = criterion;
        self
    }

    /// Adds manipulability maximisation with gain `k`.
    pub fn with_manipulability(mut self, k: f64) -> Self {
        self.manipulability_gain = k;
        self
    }

    /// Adds avoidance of the obstacle point `p` \[m\] with gain `k`.
    pub fn with_obstacle(mut self, p: Vector3<f64>, k: f64) -> Self {
        self.obstacle = Some((p, k));
        self
    }
}

/// Scratch and diagnostics of [`Secondary`] evaluated at one configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SecondaryState<const N: usize> {
    /// z = Σ k ∇H (before projection).
    pub z: SVector<f64, N>,
    /// Manipulability w of the task Jacobian.
    pub manipulability: f64,
    /// Nearest link point to the obstacle (when an obstacle is set).
    pub obstacle: Option<LinkPoint>,
    grad: SVector<f64, N>,
    slice: [f64; N],
}

impl<const N: usize> Default for SecondaryState<N> {
    fn default() -> Self {
        SecondaryState {
            z: SVector::zeros(),
            manipulability: 0.0,
            obstacle: None,
            grad: SVector::zeros(),
            slice: [0.0; N],
        }
    }
}

impl Secondary {
    /// §8.1 evaluates z = Σ k ∇H at the configuration whose Jacobian is in
    /// `data` and whose task pseudo-inverse is in `pinv`; writes `state`.
    pub fn evaluate<const M: usize, const N: usize>(
        &self,
        model: &Model,
        data: &Data,
        q: &[f64],
        rows: &[usize; M],
        pinv: &Pseudoinverse<M, N>,
        state: &mut SecondaryState<N>,
    ) {
        state.z.fill(0.0);
        state.manipulability = manipulability_gradient(model, data, rows, pinv, &mut state.grad);
        if self.manipulability_gain != 0.0 {
            state.z += state.grad * self.manipulability_gain;
        }
        if self.joint_limit_gain != 0.0 {
            match self.joint_limit_criterion {
                JointLimitCriterion::Centering => joint_centering(model, q, &mut state.slice),
                JointLimitCriterion::Barrier => joint_limit_barrier(model, q, &mut state.slice),
            };
            for i in 0..N {
                state.z[i] += self.joint_limit_gain * state.slice[i];
            }
        }
        state.obstacle = None;
        if let Some((p, k)) = self.obstacle {
            let lp = obstacle_distance_gradient(model, data, &p, &mut state.grad);
            state.z += state.grad * k;
            state.obstacle = Some(lp);
        }
    }
}

fn check_sizes<const M: usize, const N: usize>(model: &Model, rows: &[usize; M]) -> Result<(), ModelError> {
    if model.dof() != N {
        return Err(ModelError::WrongLength { what: "redundancy workspace joints N", got: N, expected: model.dof() });
    }
    if M > N {
        return Err(ModelError::WrongLength { what: "task rows M (must be <= joints)", got: M, expected: N });
    }
    check_task_rows(rows)
}

/// What one [`ResolvedRate`] tick computed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateOutput<const M: usize, const N: usize> {
    /// Joint-velocity command q̇ = J⁺ ẋ_ref + P z [rad/s or m/s].
    pub qd: SVector<f64, N>,
    /// Its task part J⁺ ẋ_ref.
    pub qd_task: SVector<f64, N>,
    /// Its null-space part P z.
    pub qd_null: SVector<f64, N>,
    /// Task error e = S [p_d − p; rotvec(R_d Rᵀ)] [m; rad].
    pub task_error: SVector<f64, M>,
    /// Pseudo-inverse report (σ_min, condition, damping).
    pub report: PinvReport,
}

/// §8.1 resolved-rate (velocity-level) redundancy resolution for an n = `N`
/// joint chain on an m = `M` row task:
/// q̇ = J⁺ (ẋ_d + K_p e) + (I − J⁺J) z, z = Σ k ∇H ([`Secondary`]).
/// Holds every buffer (chain [`Data`], SVD, J⁺, P); [`ResolvedRate::tick`]
/// allocates nothing.
#[derive(Debug, Clone)]
pub struct ResolvedRate<const M: usize, const N: usize> {
    /// Task rows of [v; ω].
    pub rows: [usize; M],
    /// Task-error feedback gain K_p [1/s].
    pub kp: f64,
    /// Secondary objectives.
    pub secondary: Secondary,
    /// Pseudo-inverse workspace (its options set the damping).
    pub pinv: Pseudoinverse<M, N>,
    /// Chain workspace (frames, Jacobian at the last tick).
    pub data: Data,
    /// Task Jacobian S J at the last tick.
    pub task_jacobian: SMatrix<f64, M, N>,
    /// Secondary-objective diagnostics of the last tick.
    pub secondary_state: SecondaryState<N>,
    /// Result of the last tick.
    pub output: RateOutput<M, N>,
}

impl<const M: usize, const N: usize> ResolvedRate<M, N> {
    /// A workspace for `model` (n = `N` joints) on task `rows`, feedback gain
    /// `kp` [1/s], default damping ([`PinvOptions::default`]), no secondary
    /// objective. Errors when n ≠ N, M > N or a row is invalid.
    pub fn new(model: &Model, rows: [usize; M], kp: f64) -> Result<Self, ModelError> {
        check_sizes::<M, N>(model, &rows)?;
        crate::error::non_negative("kp", kp)?;
        Ok(ResolvedRate {
            rows,
            kp,
            secondary: Secondary::none(),
            pinv: Pseudoinverse::default(),
            data: Data::new(model),
            task_jacobian: SMatrix::zeros(),
            secondary_state: SecondaryState::default(),
            output: RateOutput {
                qd: SVector::zeros(),
                qd_task: SVector::zeros(),
                qd_null: SVector::zeros(),
                task_error: SVector::zeros(),
                report: PinvReport::default(),
            },
        })
    }

    /// Sets the secondary objectives.
    pub fn with_secondary(mut self, secondary: Secondary) -> Self {
        self.secondary = secondary;
        self
    }

    /// Sets the pseudo-inverse options (damping, rank tolerance).
    pub fn with_pinv_options(mut self, options: PinvOptions) -> Self {
        self.pinv.options = options;
        self
    }

    /// §8.1 one control tick at q: hand Jacobian, task error against the
    /// desired hand pose `desired` (only the task rows matter), J⁺ and P, the
    /// secondary gradients, and q̇ = J⁺ (`xd_desired` + K_p e) + P z, where
    /// `xd_desired` is the feed-forward task velocity [m/s; rad/s].
    /// Allocation-free; errors only on a wrong length of `q`.
    pub fn tick(
        &mut self,
        model: &Model,
        q: &[f64],
        desired: &Transform,
        xd_desired: &SVector<f64, M>,
    ) -> Result<&RateOutput<M, N>, ModelError> {
        jacobian(model, &mut self.data, q)?;
        task_jacobian(&self.data, &self.rows, &mut self.task_jacobian);
        let e = select_rows(&pose_error(desired, &self.data.hand), &self.rows);
        let report = self.pinv.compute(&self.task_jacobian);
        self.secondary.evaluate(model, &self.data, q, &self.rows, &self.pinv, &mut self.secondary_state);
        let xref = xd_desired + e * self.kp;
        let out = &mut self.output;
        out.qd_task = self.pinv.pinv * xref;
        out.qd_null = self.pinv.null_projector * self.secondary_state.z;
        out.qd = out.qd_task + out.qd_null;
        out.task_error = e;
        out.report = report;
        Ok(&self.output)
    }
}
