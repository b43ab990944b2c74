//! §7.3 wire mechanism: a planar rigid body driven by m ≥ 3 wires from fixed
//! anchors — structure matrix, tension distribution with every tension in
//! [t_min, t_max] (t_min > 0: a wire can only pull), and the wrench-feasible
//! workspace.
//!
//! # Conventions
//! Body pose [`PlanarPose`] (x, y, φ) of its reference point (= centre of mass)
//! in Σ0. Wire i runs from its attachment bᵢ (body frame) at Pᵢ = p + R(φ) bᵢ to
//! its fixed anchor Aᵢ (Σ0); uᵢ = (Aᵢ − Pᵢ)/|Aᵢ − Pᵢ| is the direction it pulls
//! the body, lᵢ = |Aᵢ − Pᵢ| its length. The wrench of tensions t ∈ Rᵐ on the body
//! about p is W t, with structure matrix W (3 × m), column i = [uᵢ; (R bᵢ) × uᵢ].
//! Statics: W t + w_ext = 0 for the external wrench w_ext [N, N, N·m] on the
//! body (gravity: [`WireMechanism::gravity_wrench`]).
//!
//! # Tension distribution — exact for m = 4
//! For m = 4 and rank W = 3, the solutions of W t = −w_ext form the line
//! t(λ) = t_p + λ n, with t_p = −Wᵀ(WWᵀ)⁻¹w_ext (minimum norm, t_p ⊥ n) and n the
//! generalised cross product of W's rows (nᵢ = (−1)ⁱ det W without column i,
//! W n = 0). The box t_min ≤ tᵢ ≤ t_max restricts λ to an interval [λ_lo, λ_hi]
//! (empty ⇔ the pose is outside the wrench-feasible workspace for w_ext). The
//! objective ½|t − t*|² (t* = 0 for [`TensionObjective::MinNorm`], t* = t₀·1 for
//! [`TensionObjective::Pretension`]) restricted to the line is the strictly
//! convex parabola ½|n|²λ² − λ nᵀ(t* − t_p) + const, so its minimiser over the
//! interval is the clamp of λ* = nᵀ(t* − t_p)/|n|² — the exact solution of the QP,
//! no iteration. For m ≠ 4 the same QP is solved by `clarabel`.
//!
//! The **tension margin** is max over solutions of minᵢ min(tᵢ − t_min, t_max − tᵢ)
//! \[N\]: ≥ 0 ⇔ wrench-feasible. For m = 4 it is the maximum of a concave
//! piecewise-linear function of λ, found exactly at the crossings of its pieces.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::{Matrix3, Matrix3x4, Matrix3xX, Vector2, Vector3, Vector4};
use thiserror::Error;

use crate::conventions::STANDARD_GRAVITY;
use crate::error::{positive, ModelError};
use crate::parallel::PlanarPose;

/// One wire: fixed anchor in Σ0 and attachment point in the body frame \[m\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wire {
    /// Anchor Aᵢ on the frame, Σ0 \[m\].
    pub anchor: Vector2<f64>,
    /// Attachment bᵢ on the body, body frame \[m\].
    pub attachment: Vector2<f64>,
}

/// A planar wire-driven body (§7.3): immutable model. Build with
/// [`wire_planar_4`] or [`WireMechanism::new`].
#[derive(Debug, Clone, PartialEq)]
pub struct WireMechanism {
    wires: Vec<Wire>,
    mass: f64,
    inertia: f64,
    gravity: Vector2<f64>,
    t_min: f64,
    t_max: f64,
}

/// Objective of the tension distribution (§7.3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TensionObjective {
    /// Minimise |t|² (the smallest tensions that hold the body).
    MinNorm,
    /// Minimise |t − t₀·1|² (tensions as close as possible to a pretension t₀ \[N\]).
    Pretension(f64),
}

/// Errors of the wire mechanism.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum WireError {
    /// The pose is outside the wrench-feasible workspace for this wrench.
    #[error("pose {pose} is outside the wrench-feasible workspace for external wrench (fx = {:.4} N, fy = {:.4} N, n = {:.4} N·m): no tensions in [{t_min}, {t_max}] N balance it (best margin {margin:.4} N); move the target inside the workspace or change t_min/t_max", wrench[0], wrench[1], wrench[2])]
    OutsideWorkspace {
        /// The offending pose.
        pose: PlanarPose,
        /// External wrench on the body [N, N, N·m].
        wrench: [f64; 3],
        /// Lower tension bound \[N\].
        t_min: f64,
        /// Upper tension bound \[N\].
        t_max: f64,
        /// Tension margin (negative) \[N\].
        margin: f64,
    },
    /// The structure matrix has rank < 3 at this pose (the wires cannot produce every wrench direction).
    #[error("structure matrix is rank-deficient at pose {pose}: the wires cannot balance every wrench there")]
    Degenerate {
        /// The pose.
        pose: PlanarPose,
    },
    /// The QP solver failed (m ≠ 4).
    #[error("tension QP solver failed at pose {pose}: {status}")]
    Solver {
        /// The pose.
        pose: PlanarPose,
        /// Solver verdict.
        status: String,
    },
    /// Forward kinematics found no pose for the measured wire lengths.
    #[error("no body pose has the measured wire lengths {lengths:?} m near pose {guess}: {reason}")]
    ForwardKinematics {
        /// The measured lengths \[m\].
        lengths: Vec<f64>,
        /// The starting guess.
        guess: PlanarPose,
        /// Why (rank-deficient W, no convergence, lengths of the wrong count).
        reason: String,
    },
    /// Invalid parameters.
    #[error(transparent)]
    Model(#[from] ModelError),
}

/// A tension distribution (§7.3).
#[derive(Debug, Clone, PartialEq)]
pub struct Tensions {
    /// Tensions tᵢ \[N\], one per wire.
    pub t: Vec<f64>,
    /// Tension margin \[N\] at the returned tensions: minᵢ min(tᵢ − t_min, t_max − tᵢ).
    pub margin: f64,
}

/// The wrench-feasible workspace over an x–y grid at fixed φ (§7.3), as data:
/// tension margins \[N\] (≥ 0 feasible; NaN where W is degenerate). Row-major:
/// index = iy · nx + ix.
#[derive(Debug, Clone, PartialEq)]
pub struct WorkspaceGrid {
    /// Grid x values \[m\].
    pub x: Vec<f64>,
    /// Grid y values \[m\].
    pub y: Vec<f64>,
    /// Body orientation φ \[rad\] of every cell.
    pub phi: f64,
    /// External wrench [N, N, N·m] of the evaluation.
    pub wrench: [f64; 3],
    /// Tension margin per cell \[N\].
    pub margin: Vec<f64>,
}

impl WorkspaceGrid {
    /// Margin \[N\] of cell (ix, iy).
    pub fn margin_at(&self, ix: usize, iy: usize) -> f64 {
        self.margin[iy * self.x.len() + ix]
    }
    /// Whether cell (ix, iy) is wrench-feasible.
    pub fn feasible(&self, ix: usize, iy: usize) -> bool {
        self.margin_at(ix, iy) >= 0.0
    }
    /// Fraction of feasible cells ∈ [0, 1].
    pub fn feasible_fraction(&self) -> f64 {
        self.margin.iter().filter(|m| **m >= 0.0).count() as f64 / self.margin.len().max(1) as f64
    }
    /// CSV with header `x,y,phi,margin,feasible` (one row per cell, SI units).
    pub fn to_csv(&self) -> String {
        let mut s = String::from("x,y,phi,margin,feasible\n");
        for (iy, y) in self.y.iter().enumerate() {
            for (ix, x) in self.x.iter().enumerate() {
                let m = self.margin_at(ix, iy);
                s.push_str(&format!("{x},{y},{},{m},{}\n", self.phi, u8::from(m >= 0.0)));
            }
        }
        s
    }
}

/// Builtin `wire_planar_4` (SPEC reference mechanisms): square frame of side
/// 1.0 m centred on the origin of Σ0, anchors at its corners A₀ = (−0.5, 0.5),
/// A₁ = (0.5, 0.5), A₂ = (0.5, −0.5), A₃ = (−0.5, −0.5); square body of side 0.1 m,
/// 1.0 kg, I = m(a² + a²)/12 = 1.667e-3 kg·m²; the wires are crossed pairwise
/// (A₀ ↔ body corner (+0.05, +0.05), A₁ ↔ (−0.05, +0.05), A₂ ↔ (−0.05, −0.05),
/// A₃ ↔ (+0.05, −0.05)) so that each has a moment arm about the body centre (with
/// uncrossed corner-to-corner wires all four pass through the centre at the home
/// pose and W loses rank); vertical plane, gravity (0, −9.81); t_min = 5 N,
/// t_max = 100 N.
pub fn wire_planar_4() -> WireMechanism {
    let a = 0.5;
    let w = 0.05;
    let wires = vec![
        Wire { anchor: Vector2::new(-a, a), attachment: Vector2::new(w, w) },
        Wire { anchor: Vector2::new(a, a), attachment: Vector2::new(-w, w) },
        Wire { anchor: Vector2::new(a, -a), attachment: Vector2::new(-w, -w) },
        Wire { anchor: Vector2::new(-a, -a), attachment: Vector2::new(w, -w) },
    ];
    let m = 1.0;
    WireMechanism::new(wires, m, m * (2.0 * (2.0 * w) * (2.0 * w)) / 12.0, Vector2::new(0.0, -STANDARD_GRAVITY), 5.0, 100.0)
        .expect("builtin parameters are valid")
}

impl WireMechanism {
    /// A wire mechanism from its wires (m ≥ 3), body mass \[kg\] and inertia about
    /// its centre [kg·m²], in-plane gravity [m/s²] and tension bounds
    /// 0 < t_min ≤ t_max \[N\] (`f64::INFINITY` for no upper bound).
    pub fn new(wires: Vec<Wire>, mass: f64, inertia: f64, gravity: Vector2<f64>, t_min: f64, t_max: f64) -> Result<Self, ModelError> {
        if wires.len() < 3 {
            return Err(ModelError::WrongLength { what: "wires", got: wires.len(), expected: 3 });
        }
        positive("body mass", mass)?;
        positive("body inertia", inertia)?;
        positive("t_min", t_min)?;
        if t_max.is_nan() || t_max < t_min {
            return Err(ModelError::InvalidParameter { name: "t_max".into(), value: t_max, rule: "must be >= t_min" });
        }
        Ok(Self { wires, mass, inertia, gravity, t_min, t_max })
    }
    /// The wires.
    pub fn wires(&self) -> &[Wire] {
        &self.wires
    }
    /// Number of wires m.
    pub fn num_wires(&self) -> usize {
        self.wires.len()
    }
    /// Body mass \[kg\].
    pub fn mass(&self) -> f64 {
        self.mass
    }
    /// Body inertia about its centre [kg·m²].
    pub fn inertia(&self) -> f64 {
        self.inertia
    }
    /// In-plane gravity [m/s²].
    pub fn gravity(&self) -> Vector2<f64> {
        self.gravity
    }
    /// Tension bounds (t_min, t_max) \[N\].
    pub fn tension_bounds(&self) -> (f64, f64) {
        (self.t_min, self.t_max)
    }
    /// Gravity wrench on the body about its centre (m g, 0) [N, N, N·m].
    pub fn gravity_wrench(&self) -> Vector3<f64> {
        Vector3::new(self.mass * self.gravity.x, self.mass * self.gravity.y, 0.0)
    }

    /// Attachment points Pᵢ in Σ0 \[m\].
    pub fn attachment_points(&self, pose: &PlanarPose) -> Vec<Vector2<f64>> {
        self.wires.iter().map(|w| pose.transform_point(&w.attachment)).collect()
    }

    /// Wire lengths lᵢ = |Aᵢ − Pᵢ| \[m\] (the inverse kinematics of a wire mechanism).
    pub fn wire_lengths(&self, pose: &PlanarPose) -> Vec<f64> {
        self.wires.iter().map(|w| (w.anchor - pose.transform_point(&w.attachment)).norm()).collect()
    }

    /// §7.3 forward kinematics: the body pose whose wire lengths match
    /// `lengths` \[m\] (one per wire) in least squares, by Gauss–Newton from
    /// `guess` on the length Jacobian ∂l/∂x = −Wᵀ (the dual of the statics
    /// W t = −w_ext): x ← x + (W Wᵀ)⁻¹ W (l(x) − l_measured). For
    /// consistent lengths (m ≥ 3 wires, W of rank 3) it converges to the
    /// pose that has them; a measurement error spreads over the m wires. Stops
    /// when the step is below 1e-13 (m, rad); no heap allocation.
    pub fn forward_kinematics(&self, lengths: &[f64], guess: &PlanarPose) -> Result<PlanarPose, WireError> {
        let fail = |reason: String| WireError::ForwardKinematics { lengths: lengths.to_vec(), guess: *guess, reason };
        if lengths.len() != self.wires.len() {
            return Err(fail(format!("{} lengths for {} wires", lengths.len(), self.wires.len())));
        }
        let mut x = guess.to_vector();
        for _ in 0..50 {
            let pose = PlanarPose::from_vector(&x);
            let (mut wwt, mut wr) = (Matrix3::zeros(), Vector3::zeros());
            for (i, (w, &l)) in self.wires.iter().zip(lengths).enumerate() {
                let c = self.column(i, &pose);
                wwt += c * c.transpose();
                wr += c * ((w.anchor - pose.transform_point(&w.attachment)).norm() - l);
            }
            let step = wwt.cholesky().ok_or_else(|| fail(format!("W Wᵀ is singular at {pose}")))?.solve(&wr);
            if !step.iter().all(|v| v.is_finite()) {
                return Err(fail(format!("a non-finite step at {pose}")));
            }
            x += step;
            if step.norm() < 1e-13 {
                return Ok(PlanarPose::from_vector(&x));
            }
        }
        Err(fail("Gauss–Newton did not converge in 50 steps".into()))
    }

    /// §7.3 body velocity (ẋ, ẏ, φ̇) [m/s, rad/s] at `pose` from the wire
    /// length rates `rates` [m/s] (l̇ = −Wᵀ ẋ), in least squares:
    /// ẋ = −(W Wᵀ)⁻¹ W l̇. No heap allocation.
    pub fn pose_rates(&self, pose: &PlanarPose, rates: &[f64]) -> Result<Vector3<f64>, WireError> {
        let fail = |reason: String| WireError::ForwardKinematics { lengths: Vec::new(), guess: *pose, reason };
        if rates.len() != self.wires.len() {
            return Err(fail(format!("{} length rates for {} wires", rates.len(), self.wires.len())));
        }
        let (mut wwt, mut wl) = (Matrix3::zeros(), Vector3::zeros());
        for (i, &r) in rates.iter().enumerate() {
            let c = self.column(i, pose);
            wwt += c * c.transpose();
            wl += c * r;
        }
        Ok(-wwt.cholesky().ok_or_else(|| fail(format!("W Wᵀ is singular at {pose}")))?.solve(&wl))
    }

    /// §7.3 wire length rates l̇ = −Wᵀ ẋ [m/s] of the body moving at
    /// `velocity` (ẋ, ẏ, φ̇) at `pose`, written into `out` (one per wire).
    pub fn length_rates(&self, pose: &PlanarPose, velocity: &Vector3<f64>, out: &mut [f64]) {
        for (i, o) in out.iter_mut().enumerate().take(self.wires.len()) {
            *o = -self.column(i, pose).dot(velocity);
        }
    }

    fn column(&self, i: usize, pose: &PlanarPose) -> Vector3<f64> {
        let w = &self.wires[i];
        let rb = pose.rotate(&w.attachment);
        let d = w.anchor - pose.position() - rb;
        let u = d / d.norm();
        Vector3::new(u.x, u.y, rb.x * u.y - rb.y * u.x)
    }

    /// §7.3 structure matrix W (3 × m): body wrench about p = W t.
    pub fn structure_matrix(&self, pose: &PlanarPose) -> Matrix3xX<f64> {
        Matrix3xX::from_fn(self.wires.len(), |r, c| self.column(c, pose)[r])
    }

    fn structure4(&self, pose: &PlanarPose) -> Matrix3x4<f64> {
        Matrix3x4::from_columns(&[self.column(0, pose), self.column(1, pose), self.column(2, pose), self.column(3, pose)])
    }

    /// m = 4: t_p, n and the λ interval; None when W is rank-deficient.
    pub(crate) fn line4(&self, pose: &PlanarPose, w_ext: &Vector3<f64>) -> Option<(Vector4<f64>, Vector4<f64>)> {
        let w = self.structure4(pose);
        let mut n = Vector4::zeros();
        for i in 0..4 {
            const OTHERS: [[usize; 3]; 4] = [[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]];
            let c = OTHERS[i];
            let m = Matrix3::from_columns(&[w.column(c[0]), w.column(c[1]), w.column(c[2])]);
            n[i] = if i % 2 == 0 { m.determinant() } else { -m.determinant() };
        }
        let nn = n.norm();
        if nn.is_nan() || nn <= 1e-9 {
            return None;
        }
        let wwt = w * w.transpose();
        let y = wwt.cholesky()?.solve(&(-w_ext));
        Some((w.transpose() * y, n / nn))
    }

    /// Piecewise-linear maximin of minᵢ min(tᵢ(λ) − t_min, t_max − tᵢ(λ)) over λ.
    fn margin4(&self, tp: &Vector4<f64>, n: &Vector4<f64>) -> (f64, f64) {
        // lines a + b λ
        let mut lines = [(0.0, 0.0); 8];
        let mut k = 0;
        for i in 0..4 {
            lines[k] = (tp[i] - self.t_min, n[i]);
            k += 1;
            if self.t_max.is_finite() {
                lines[k] = (self.t_max - tp[i], -n[i]);
                k += 1;
            }
        }
        let lines = &lines[..k];
        let eval = |lam: f64| lines.iter().map(|(a, b)| a + b * lam).fold(f64::INFINITY, f64::min);
        let has_pos = lines.iter().any(|l| l.1 > 1e-15);
        let has_neg = lines.iter().any(|l| l.1 < -1e-15);
        if !(has_pos && has_neg) {
            return (f64::INFINITY, 0.0); // margin unbounded in one direction of λ
        }
        let mut best = (f64::NEG_INFINITY, 0.0);
        for p in lines.iter().filter(|l| l.1 > 1e-15) {
            for q in lines.iter().filter(|l| l.1 < -1e-15) {
                let lam = (q.0 - p.0) / (p.1 - q.1);
                let v = eval(lam);
                if v > best.0 {
                    best = (v, lam);
                }
            }
        }
        best
    }

    /// §7.3 tension margin \[N\] at `pose` for external wrench `w_ext` (module doc):
    /// ≥ 0 ⇔ the pose is wrench-feasible; +∞ when t_max = ∞ and the null space
    /// of W is all-positive (any wrench held with enough pretension).
    pub fn tension_margin(&self, pose: &PlanarPose, w_ext: &Vector3<f64>) -> Result<f64, WireError> {
        if self.wires.len() == 4 {
            let (tp, n) = self.line4(pose, w_ext).ok_or(WireError::Degenerate { pose: *pose })?;
            Ok(self.margin4(&tp, &n).0)
        } else {
            self.tension_margin_clarabel(pose, w_ext)
        }
    }

    /// Whether `pose` is wrench-feasible for `w_ext` (§7.3).
    pub fn is_wrench_feasible(&self, pose: &PlanarPose, w_ext: &Vector3<f64>) -> bool {
        self.tension_margin(pose, w_ext).map(|m| m >= 0.0).unwrap_or(false)
    }

    /// §7.3 tension distribution: tensions t ∈ [t_min, t_max]ᵐ with W t = −w_ext
    /// minimising the objective (exact for m = 4, `clarabel` otherwise). A pose
    /// outside the wrench-feasible workspace is refused with
    /// [`WireError::OutsideWorkspace`] naming it.
    pub fn tensions(&self, pose: &PlanarPose, w_ext: &Vector3<f64>, objective: TensionObjective) -> Result<Tensions, WireError> {
        if self.wires.len() != 4 {
            return self.tensions_clarabel(pose, w_ext, objective);
        }
        let (tp, n) = self.line4(pose, w_ext).ok_or(WireError::Degenerate { pose: *pose })?;
        // λ interval from t_min ≤ tp + λ n ≤ t_max.
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        for i in 0..4 {
            if n[i].abs() < 1e-15 {
                if tp[i] < self.t_min || tp[i] > self.t_max {
                    lo = f64::INFINITY;
                }
                continue;
            }
            let a = (self.t_min - tp[i]) / n[i];
            let b = (self.t_max - tp[i]) / n[i];
            let (l, h) = if n[i] > 0.0 { (a, b) } else { (b, a) };
            lo = lo.max(l);
            hi = hi.min(h);
        }
        if lo.is_nan() || hi.is_nan() || lo > hi {
            let margin = self.margin4(&tp, &n).0;
            return Err(self.outside(pose, w_ext, margin));
        }
        let target = match objective {
            TensionObjective::MinNorm => 0.0,
            TensionObjective::Pretension(t0) => t0,
        };
        // n is unit, t_p ⊥ n: λ* = nᵀ(t*·1 − t_p) = t* Σnᵢ.
        let lam_star = target * n.sum() - n.dot(&tp);
        let lam = lam_star.clamp(lo, hi);
        let t = tp + lam * n;
        // Clamp rounding below t_min (|error| ≲ 1e-12 N) so the guarantee is exact.
        let t: Vec<f64> = t.iter().map(|&x| x.max(self.t_min).min(self.t_max)).collect();
        let margin = t.iter().map(|&x| (x - self.t_min).min(self.t_max - x)).fold(f64::INFINITY, f64::min);
        Ok(Tensions { t, margin })
    }

    /// Tensions holding the body against gravity alone (w_ext = gravity wrench).
    pub fn static_tensions(&self, pose: &PlanarPose, objective: TensionObjective) -> Result<Tensions, WireError> {
        self.tensions(pose, &self.gravity_wrench(), objective)
    }

    /// Refuses the first pose of `poses` outside the wrench-feasible workspace for
    /// `w_ext` (for a reference checked before a run).
    pub fn check_poses<'a>(&self, poses: impl IntoIterator<Item = &'a PlanarPose>, w_ext: &Vector3<f64>) -> Result<(), WireError> {
        for p in poses {
            let m = self.tension_margin(p, w_ext)?;
            if m.is_nan() || m < 0.0 {
                return Err(self.outside(p, w_ext, m));
            }
        }
        Ok(())
    }

    /// §7.3 wrench-feasible workspace: tension margin over an nx × ny grid of
    /// x ∈ [x_range.0, x_range.1], y ∈ [y_range.0, y_range.1] \[m\] at orientation φ
    /// \[rad\] for external wrench `w_ext`.
    pub fn workspace(&self, x_range: (f64, f64), y_range: (f64, f64), nx: usize, ny: usize, phi: f64, w_ext: &Vector3<f64>) -> WorkspaceGrid {
        let lin = |r: (f64, f64), n: usize| -> Vec<f64> {
            (0..n).map(|i| if n == 1 { r.0 } else { r.0 + (r.1 - r.0) * i as f64 / (n - 1) as f64 }).collect()
        };
        let x = lin(x_range, nx);
        let y = lin(y_range, ny);
        let mut margin = Vec::with_capacity(nx * ny);
        for yy in &y {
            for xx in &x {
                margin.push(self.tension_margin(&PlanarPose::new(*xx, *yy, phi), w_ext).unwrap_or(f64::NAN));
            }
        }
        WorkspaceGrid { x, y, phi, wrench: [w_ext[0], w_ext[1], w_ext[2]], margin }
    }

    fn outside(&self, pose: &PlanarPose, w_ext: &Vector3<f64>, margin: f64) -> WireError {
        WireError::OutsideWorkspace { pose: *pose, wrench: [w_ext[0], w_ext[1], w_ext[2]], t_min: self.t_min, t_max: self.t_max, margin }
    }

    fn solve_clarabel(&self, pose: &PlanarPose, p_diag: &[f64], q: &[f64], rows: &[Vec<f64>], b: &[f64], n_eq: usize) -> Result<Option<Vec<f64>>, WireError> {
        let nvar = q.len();
        let colptr: Vec<usize> = (0..=nvar).map(|i| p_diag.iter().take(i).filter(|v| **v != 0.0).count()).collect();
        let rowval: Vec<usize> = (0..nvar).filter(|&i| p_diag[i] != 0.0).collect();
        let nzval: Vec<f64> = p_diag.iter().copied().filter(|v| *v != 0.0).collect();
        let p = CscMatrix::new(nvar, nvar, colptr, rowval, nzval);
        let a = CscMatrix::from(rows);
        let cones = [SupportedConeT::ZeroConeT(n_eq), SupportedConeT::NonnegativeConeT(rows.len() - n_eq)];
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .build()
            .map_err(|e| WireError::Solver { pose: *pose, status: e.to_string() })?;
        let mut s = DefaultSolver::new(&p, q, &a, b, &cones, settings).map_err(|e| WireError::Solver { pose: *pose, status: e.to_string() })?;
        s.solve();
        match s.solution.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => Ok(Some(s.solution.x.clone())),
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => Ok(None),
            other => Err(WireError::Solver { pose: *pose, status: format!("{other:?}") }),
        }
    }

    /// §7.3 tension distribution for any m by `clarabel`: the QP
    /// min ½|t − t*|² s.t. W t = −w_ext, t_min ≤ t ≤ t_max. [`Self::tensions`] uses
    /// it for m ≠ 4 (and tests check the exact m = 4 path against it).
    pub fn tensions_clarabel(&self, pose: &PlanarPose, w_ext: &Vector3<f64>, objective: TensionObjective) -> Result<Tensions, WireError> {
        let m = self.wires.len();
        let w = self.structure_matrix(pose);
        let target = match objective {
            TensionObjective::MinNorm => 0.0,
            TensionObjective::Pretension(t0) => t0,
        };
        let (rows, b) = self.box_rows(&w, w_ext, m, 0);
        let q = vec![-target; m];
        match self.solve_clarabel(pose, &vec![1.0; m], &q, &rows, &b, 3)? {
            Some(t) => {
                let t: Vec<f64> = t.iter().map(|&x| x.max(self.t_min).min(self.t_max)).collect();
                let margin = t.iter().map(|&x| (x - self.t_min).min(self.t_max - x)).fold(f64::INFINITY, f64::min);
                Ok(Tensions { t, margin })
            }
            None => {
                let margin = self.tension_margin_clarabel(pose, w_ext).unwrap_or(f64::NEG_INFINITY);
                Err(self.outside(pose, w_ext, margin))
            }
        }
    }

    /// Rows [W | 0] (equalities, b = −w_ext) then the box rows; with `extra` = 1 a
    /// trailing margin variable s enters every box row (tᵢ − t_min ≥ s, t_max − tᵢ ≥ s).
    fn box_rows(&self, w: &Matrix3xX<f64>, w_ext: &Vector3<f64>, m: usize, extra: usize) -> (Vec<Vec<f64>>, Vec<f64>) {
        let mut rows = Vec::new();
        let mut b = Vec::new();
        for r in 0..3 {
            let mut row: Vec<f64> = (0..m).map(|c| w[(r, c)]).collect();
            row.extend(std::iter::repeat_n(0.0, extra));
            rows.push(row);
            b.push(-w_ext[r]);
        }
        for i in 0..m {
            // −tᵢ (+ s) ≤ −t_min
            let mut row = vec![0.0; m + extra];
            row[i] = -1.0;
            if extra > 0 {
                row[m] = 1.0;
            }
            rows.push(row);
            b.push(-self.t_min);
            if self.t_max.is_finite() {
                let mut row = vec![0.0; m + extra];
                row[i] = 1.0;
                if extra > 0 {
                    row[m] = 1.0;
                }
                rows.push(row);
                b.push(self.t_max);
            }
        }
        (rows, b)
    }

    /// §7.3 tension margin \[N\] for any m by `clarabel`: the LP max s s.t.
    /// W t = −w_ext, t − t_min ≥ s, t_max − t ≥ s (s capped at 10⁶ N, reported as
    /// +∞, when t_max = ∞). [`Self::tension_margin`] uses it for m ≠ 4.
    pub fn tension_margin_clarabel(&self, pose: &PlanarPose, w_ext: &Vector3<f64>) -> Result<f64, WireError> {
        let m = self.wires.len();
        let w = self.structure_matrix(pose);
        let (mut rows, mut b) = self.box_rows(&w, w_ext, m, 1);
        let mut cap = vec![0.0; m + 1];
        cap[m] = 1.0;
        rows.push(cap);
        b.push(1e6);
        let mut q = vec![0.0; m + 1];
        q[m] = -1.0;
        match self.solve_clarabel(pose, &vec![0.0; m + 1], &q, &rows, &b, 3)? {
            Some(x) => Ok(if x[m] >= 1e6 * (1.0 - 1e-6) { f64::INFINITY } else { x[m] }),
            None => Ok(f64::NEG_INFINITY),
        }
    }
}
