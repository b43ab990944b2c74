//! §7.1 3-DOF planar parallel-link mechanism (3-RRR): inverse kinematics of
//! every branch, forward kinematics of every assembly mode, the velocity
//! relation A ẋ = B θ̇ₐ with both singularity types, statics τₐ = Jᵀ f, and
//! dynamics of the three sub-arms + plate under the loop-closure constraint.
//!
//! # Geometry (SPEC §7)
//! All in the base plane x–y of Σ0 (joint axes along +z). Sub-arm i (i = 0, 1, 2)
//! has its **active** joint at Bᵢ on a circle of radius Rb at 90°, 210°, 330°;
//! a proximal link of length L1 to the passive elbow Eᵢ = Bᵢ + L1 (cos θᵢ, sin θᵢ);
//! a distal link of length L2 to the passive plate joint Cᵢ = p + R(φ) pᵢ, where
//! pᵢ lies in the plate frame on a circle of radius Rp (default at the same
//! angles as the base joints). The plate pose is [`PlanarPose`] (x, y, φ): the
//! position p of the plate centre (which is also its centre of mass) in Σ0 \[m\]
//! and its angle φ \[rad\] from the x-axis of Σ0. θᵢ is measured from the x-axis
//! of Σ0 (absolute angle of the proximal link), not from the radial direction.
//!
//! # Branches
//! For a plate pose, sub-arm i has two IK solutions θᵢ = atan2(dᵢ) + σᵢ acos(kᵢ/|dᵢ|)
//! with dᵢ = Cᵢ − Bᵢ; [`Branch::Plus`] (σ = +1) puts the elbow on the left of the
//! directed line Bᵢ → Cᵢ, [`Branch::Minus`] on its right. Three arms → 8 combinations
//! ([`Branches::ALL`]).
//!
//! # Forward kinematics: univariate polynomial, not multi-start
//! With the elbows Eᵢ known, the plate must satisfy |p + R(φ)pᵢ − Eᵢ|² = L2²
//! (i = 0, 1, 2). Subtracting equation 0 from equations 1 and 2 leaves two
//! equations *linear* in p whose coefficients are trigonometric polynomials of
//! degree 1 in φ (|R pᵢ|² does not depend on φ); Cramer's rule gives p = N(φ)/D(φ)
//! and substituting into equation 0 gives g(φ) = |N + D w₀|² − L2² D² = 0, a
//! trigonometric polynomial of degree 4 in φ. Its Fourier coefficients are
//! computed exactly from 16 equispaced samples, the half-angle substitution
//! t = tan((φ − φ₀)/2) turns it into a real polynomial of degree ≤ 8 whose roots
//! are the eigenvalues of its companion matrix; every (nearly) real root is
//! polished by Newton's method on the full 3 × 3 closure system and kept if the
//! closure residual is below [`FK_CLOSURE_TOL`], duplicates removed. The known
//! bound for this mechanism is 6 real assembly modes (the two extra degrees of
//! g are always complex or spurious). [`Parallel3Rrr::fk_tracking`] follows
//! one mode from a previous pose (Newton, with `fk_all` + nearest as fallback).
//!
//! # Velocity and singularities (§7.1)
//! Differentiating |cᵢ|² = L2² with cᵢ = Cᵢ − Eᵢ gives A ẋ = B θ̇ₐ, ẋ = (ẋ, ẏ, φ̇):
//! row i of A = [cᵢₓ, cᵢᵧ, cᵢ · (e_z × R pᵢ)], B = diag(cᵢ · (e_z × L1 uᵢ)).
//! det B = 0 (type 1, "serial"/IK singularity: a sub-arm stretched or folded) and
//! det A = 0 (type 2, "parallel"/FK singularity: the three distal links concurrent
//! or parallel, the plate gains a free motion). J = A⁻¹ B maps θ̇ₐ to ẋ.
//!
//! # Dynamics (§7.1, §6)
//! Full coordinates q = [θ₀, α₀, θ₁, α₁, θ₂, α₂, x, y, φ] (αᵢ = elbow angle of
//! sub-arm i, relative to its proximal link) with the 6 closure constraints
//! Φ(q) = Eᵢ + L2 u(θᵢ+αᵢ) − Cᵢ = 0. Each sub-arm is the RR arm of SPEC (Lagrange
//! closed form, gravity vector in the plane), the plate a free planar body.
//! Inverse dynamics projects M q̈ + h + g onto the 3-dimensional tangent space
//! q̇ = T(q) ẋ (virtual work: the constraint forces do none); forward dynamics
//! solves the Lagrange-multiplier system with Baumgarte stabilisation.

use nalgebra::{DMatrix, Matrix2, Matrix3, SMatrix, SVector, Vector2, Vector3};
use thiserror::Error;

use crate::error::{non_negative, positive, ModelError};

/// Closure residual \[m\] below which a forward-kinematics root is accepted as an
/// assembly mode (max over sub-arms of | |Cᵢ − Eᵢ| − L2 |).
pub const FK_CLOSURE_TOL: f64 = 1e-10;

/// A planar rigid-body pose (x, y, φ) in Σ0: position \[m\] of the body's
/// reference point and angle \[rad\] of its frame from the x-axis of Σ0. Shared by
/// the 3-RRR plate (§7.1), the grasped object (§7.2) and the wire-driven body (§7.3).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlanarPose {
    /// x of the reference point in Σ0 \[m\].
    pub x: f64,
    /// y of the reference point in Σ0 \[m\].
    pub y: f64,
    /// Orientation \[rad\], counter-clockwise from the x-axis of Σ0.
    pub phi: f64,
}

impl PlanarPose {
    /// A pose from x \[m\], y \[m\], φ \[rad\].
    pub const fn new(x: f64, y: f64, phi: f64) -> Self {
        Self { x, y, phi }
    }
    /// [x; y; φ].
    pub fn to_vector(&self) -> Vector3<f64> {
        Vector3::new(self.x, self.y, self.phi)
    }
    /// From [x; y; φ].
    pub fn from_vector(v: &Vector3<f64>) -> Self {
        Self::new(v[0], v[1], v[2])
    }
    /// Position (x, y) \[m\].
    pub fn position(&self) -> Vector2<f64> {
        Vector2::new(self.x, self.y)
    }
    /// A body-frame vector expressed in Σ0 axes: R(φ) v.
    pub fn rotate(&self, v: &Vector2<f64>) -> Vector2<f64> {
        rot(self.phi, v)
    }
    /// A body-frame point expressed in Σ0: p + R(φ) v \[m\].
    pub fn transform_point(&self, v: &Vector2<f64>) -> Vector2<f64> {
        self.position() + self.rotate(v)
    }
    /// Distance between two poses: sqrt(Δx² + Δy² + (ℓ Δφ)²) \[m\], Δφ wrapped to
    /// (−π, π], `length` ℓ \[m\] converting angle to length (e.g. Rp).
    pub fn distance(&self, other: &PlanarPose, length: f64) -> f64 {
        let dphi = wrap_angle(self.phi - other.phi);
        ((self.x - other.x).powi(2) + (self.y - other.y).powi(2) + (length * dphi).powi(2)).sqrt()
    }
}

impl std::fmt::Display for PlanarPose {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "(x = {:.6} m, y = {:.6} m, φ = {:.6} rad)", self.x, self.y, self.phi)
    }
}

/// Wraps an angle \[rad\] to (−π, π].
pub fn wrap_angle(a: f64) -> f64 {
    let two_pi = 2.0 * std::f64::consts::PI;
    let mut r = a.rem_euclid(two_pi);
    if r > std::f64::consts::PI {
        r -= two_pi;
    }
    r
}

#[inline]
fn rot(phi: f64, v: &Vector2<f64>) -> Vector2<f64> {
    let (s, c) = phi.sin_cos();
    Vector2::new(c * v.x - s * v.y, s * v.x + c * v.y)
}

/// e_z × v for a planar vector v.
#[inline]
fn perp(v: &Vector2<f64>) -> Vector2<f64> {
    Vector2::new(-v.y, v.x)
}

#[inline]
fn cross2(a: &Vector2<f64>, b: &Vector2<f64>) -> f64 {
    a.x * b.y - a.y * b.x
}

#[inline]
fn unit(a: f64) -> Vector2<f64> {
    let (s, c) = a.sin_cos();
    Vector2::new(c, s)
}

/// IK branch of one RR sub-arm (or RR finger, §7.2): which side of the directed
/// line from its base joint to its tip the elbow lies on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Branch {
    /// Elbow on the left of base → tip (σ = +1, θ = atan2(d) + acos(…)).
    Plus,
    /// Elbow on the right of base → tip (σ = −1).
    Minus,
}

impl Branch {
    /// σ = ±1.
    pub fn sign(self) -> f64 {
        match self {
            Branch::Plus => 1.0,
            Branch::Minus => -1.0,
        }
    }
}

/// The branches of the three sub-arms of a 3-RRR, arm 0 first.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Branches(pub [Branch; 3]);

impl Branches {
    /// All 8 combinations, index bit i = 1 meaning arm i on [`Branch::Minus`].
    pub const ALL: [Branches; 8] = {
        use Branch::{Minus as M, Plus as P};
        [
            Branches([P, P, P]),
            Branches([M, P, P]),
            Branches([P, M, P]),
            Branches([M, M, P]),
            Branches([P, P, M]),
            Branches([M, P, M]),
            Branches([P, M, M]),
            Branches([M, M, M]),
        ]
    };
}

/// One RRR sub-arm of the 3-RRR: placement, link lengths and inertial
/// parameters of its two moving links (uniform planar links, SPEC's RR notation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SubArm {
    /// Active (base) joint Bᵢ in Σ0 \[m\].
    pub base: Vector2<f64>,
    /// Plate joint pᵢ in the plate frame \[m\].
    pub plate_point: Vector2<f64>,
    /// Proximal link length L1 (Bᵢ → Eᵢ) \[m\].
    pub l1: f64,
    /// Distal link length L2 (Eᵢ → Cᵢ) \[m\].
    pub l2: f64,
    /// Proximal link mass m1 \[kg\].
    pub m1: f64,
    /// Proximal COM distance lg1 from Bᵢ along the link \[m\].
    pub lg1: f64,
    /// Proximal inertia I1 about its COM, around z [kg·m²].
    pub i1: f64,
    /// Distal link mass m2 \[kg\].
    pub m2: f64,
    /// Distal COM distance lg2 from Eᵢ along the link \[m\].
    pub lg2: f64,
    /// Distal inertia I2 about its COM, around z [kg·m²].
    pub i2: f64,
}

impl SubArm {
    /// Elbow Eᵢ \[m\] for active angle θ \[rad\].
    pub fn elbow(&self, theta: f64) -> Vector2<f64> {
        self.base + self.l1 * unit(theta)
    }
}

/// The 3-RRR planar parallel-link mechanism (§7.1): immutable model. Build with
/// [`parallel_3rrr`] (defaults) or [`Parallel3RrrBuilder`].
#[derive(Debug, Clone, PartialEq)]
pub struct Parallel3Rrr {
    arms: [SubArm; 3],
    plate_mass: f64,
    plate_inertia: f64,
    gravity: Vector2<f64>,
    char_length: f64,
}

/// Defaults of [`parallel_3rrr`]: base radius Rb \[m\].
pub const PARALLEL_3RRR_RB: f64 = 0.30;
/// Defaults of [`parallel_3rrr`]: plate radius Rp \[m\].
pub const PARALLEL_3RRR_RP: f64 = 0.10;
/// Defaults of [`parallel_3rrr`]: proximal link length L1 \[m\].
pub const PARALLEL_3RRR_L1: f64 = 0.20;
/// Defaults of [`parallel_3rrr`]: distal link length L2 \[m\].
pub const PARALLEL_3RRR_L2: f64 = 0.20;

/// Builtin `parallel_3rrr` (SPEC reference mechanisms): Rb = 0.30 m,
/// Rp = 0.10 m (plate joints at 90°, 210°, 330° in the plate frame),
/// L1 = L2 = 0.20 m; uniform links m1 = 0.50 kg, m2 = 0.40 kg (lg = L/2,
/// I = mL²/12); plate a uniform disk of 0.60 kg, I = m Rp²/2 = 3.0e-3 kg·m²;
/// horizontal plane (gravity (0, 0) in the plane — the mechanism lies on a
/// table; set [`Parallel3RrrBuilder::gravity`] to (0, −9.81) for a vertical one).
/// Home pose (0, 0, 0) is an equilateral-triangle configuration of every sub-arm,
/// far from both singularity types.
pub fn parallel_3rrr() -> Parallel3Rrr {
    Parallel3RrrBuilder::new().build().expect("builtin parameters are valid")
}

/// Builder of a symmetric 3-RRR (all sub-arms equal, joints at 90°, 210°, 330°).
#[derive(Debug, Clone, PartialEq)]
pub struct Parallel3RrrBuilder {
    rb: f64,
    rp: f64,
    plate_offset: f64,
    l1: f64,
    l2: f64,
    m1: f64,
    m2: f64,
    plate_mass: f64,
    plate_inertia: Option<f64>,
    gravity: Vector2<f64>,
}

impl Default for Parallel3RrrBuilder {
    fn default() -> Self {
        Self::new()
    }
}

impl Parallel3RrrBuilder {
    /// The defaults of [`parallel_3rrr`].
    pub fn new() -> Self {
        Self {
            rb: PARALLEL_3RRR_RB,
            rp: PARALLEL_3RRR_RP,
            plate_offset: 0.0,
            l1: PARALLEL_3RRR_L1,
            l2: PARALLEL_3RRR_L2,
            m1: 0.5,
            m2: 0.4,
            plate_mass: 0.6,
            plate_inertia: None,
            gravity: Vector2::zeros(),
        }
    }
    /// Base radius Rb \[m\].
    pub fn base_radius(mut self, rb: f64) -> Self {
        self.rb = rb;
        self
    }
    /// Plate radius Rp \[m\].
    pub fn plate_radius(mut self, rp: f64) -> Self {
        self.rp = rp;
        self
    }
    /// Angle \[rad\] added to 90°/210°/330° for the plate joints in the plate frame.
    pub fn plate_joint_offset(mut self, offset: f64) -> Self {
        self.plate_offset = offset;
        self
    }
    /// Link lengths L1 (proximal), L2 (distal) \[m\].
    pub fn link_lengths(mut self, l1: f64, l2: f64) -> Self {
        self.l1 = l1;
        self.l2 = l2;
        self
    }
    /// Uniform-link masses m1 (proximal), m2 (distal) \[kg\] (lg = L/2, I = mL²/12).
    pub fn link_masses(mut self, m1: f64, m2: f64) -> Self {
        self.m1 = m1;
        self.m2 = m2;
        self
    }
    /// Plate mass \[kg\] and inertia about its centre [kg·m²] (`None`: disk m Rp²/2).
    pub fn plate(mut self, mass: f64, inertia: Option<f64>) -> Self {
        self.plate_mass = mass;
        self.plate_inertia = inertia;
        self
    }
    /// Gravity in the mechanism plane [m/s²], e.g. (0, −9.81) for a vertical plane.
    pub fn gravity(mut self, g: Vector2<f64>) -> Self {
        self.gravity = g;
        self
    }
    /// Checks the parameters and builds the model.
    pub fn build(self) -> Result<Parallel3Rrr, ModelError> {
        positive("Rb", self.rb)?;
        positive("Rp", self.rp)?;
        positive("L1", self.l1)?;
        positive("L2", self.l2)?;
        non_negative("m1", self.m1)?;
        non_negative("m2", self.m2)?;
        positive("plate mass", self.plate_mass)?;
        let ip = self.plate_inertia.unwrap_or(0.5 * self.plate_mass * self.rp * self.rp);
        positive("plate inertia", ip)?;
        crate::error::finite("gravity x", self.gravity.x)?;
        crate::error::finite("gravity y", self.gravity.y)?;
        let angles = [90f64.to_radians(), 210f64.to_radians(), 330f64.to_radians()];
        let arms = angles.map(|a| SubArm {
            base: self.rb * unit(a),
            plate_point: self.rp * unit(a + self.plate_offset),
            l1: self.l1,
            l2: self.l2,
            m1: self.m1,
            lg1: 0.5 * self.l1,
            i1: self.m1 * self.l1 * self.l1 / 12.0,
            m2: self.m2,
            lg2: 0.5 * self.l2,
            i2: self.m2 * self.l2 * self.l2 / 12.0,
        });
        Ok(Parallel3Rrr { arms, plate_mass: self.plate_mass, plate_inertia: ip, gravity: self.gravity, char_length: self.rp })
    }
}

/// Errors of the 3-RRR model.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ParallelError {
    /// A plate joint is out of its sub-arm's reach.
    #[error("sub-arm {arm} cannot reach its plate joint at plate pose {pose}: distance {distance:.6} m outside [{min:.6}, {max:.6}] m")]
    Unreachable {
        /// Sub-arm index 0..3.
        arm: usize,
        /// Requested plate pose.
        pose: PlanarPose,
        /// |Cᵢ − Bᵢ| \[m\].
        distance: f64,
        /// |L1 − L2| \[m\].
        min: f64,
        /// L1 + L2 \[m\].
        max: f64,
    },
    /// No assembly mode exists for these active angles.
    #[error("no assembly mode for active angles θ = {theta:?} rad: the plate cannot close the three loops")]
    NoAssembly {
        /// The active angles \[rad\].
        theta: [f64; 3],
    },
    /// Type-2 (parallel / direct-kinematic) singularity: A is singular.
    #[error("type-2 (parallel) singularity at plate pose {pose}: det A ≈ 0 (distance {distance:.3e}); the plate has an uncontrolled motion")]
    ParallelSingular {
        /// Plate pose.
        pose: PlanarPose,
        /// Type-2 distance measure (see [`SingularityMeasure`]).
        distance: f64,
    },
    /// Type-1 (serial / inverse-kinematic) singularity: a sub-arm stretched or folded.
    #[error("type-1 (serial) singularity of sub-arm {arm} at plate pose {pose}: arm stretched or folded (|sin elbow| = {distance:.3e})")]
    SerialSingular {
        /// Sub-arm index.
        arm: usize,
        /// Plate pose.
        pose: PlanarPose,
        /// |sin of the elbow angle|.
        distance: f64,
    },
    /// The constrained dynamics system is singular.
    #[error("constrained dynamics matrix is singular at q = {q:?}")]
    SingularDynamics {
        /// Full coordinates.
        q: [f64; 9],
    },
}

/// Up to 8 forward-kinematics solutions (assembly modes) without allocation
/// (at most 6 occur for a 3-RRR; the capacity equals the degree of g).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AssemblyModes {
    poses: [PlanarPose; 8],
    len: usize,
}

impl AssemblyModes {
    /// The modes as a slice, in increasing φ − φ₀ order of the polynomial roots.
    pub fn as_slice(&self) -> &[PlanarPose] {
        &self.poses[..self.len]
    }
    /// Number of modes.
    pub fn len(&self) -> usize {
        self.len
    }
    /// True when no mode was found (active angles outside the workspace).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    /// The mode nearest `pose` in [`PlanarPose::distance`] with length ℓ \[m\].
    pub fn nearest(&self, pose: &PlanarPose, length: f64) -> Option<PlanarPose> {
        self.as_slice()
            .iter()
            .copied()
            .min_by(|a, b| a.distance(pose, length).total_cmp(&b.distance(pose, length)))
    }
    fn push(&mut self, p: PlanarPose, length: f64) {
        if self.as_slice().iter().any(|q| q.distance(&p, length) < 1e-8) || self.len == 8 {
            return;
        }
        self.poses[self.len] = p;
        self.len += 1;
    }
}

/// The velocity relation A ẋ = B θ̇ₐ (§7.1) at one configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VelocityRelation {
    /// A (3 × 3): row i = [cᵢₓ, cᵢᵧ, cᵢ · (e_z × R pᵢ)], cᵢ = Cᵢ − Eᵢ [m, m, m²].
    pub a: Matrix3<f64>,
    /// B (3 × 3, diagonal): bᵢᵢ = cᵢ · (e_z × L1 uᵢ) \[m²\].
    pub b: Matrix3<f64>,
}

/// Which singularity type (§7.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SingularityType {
    /// det B = 0: a sub-arm stretched or folded (loses an IK branch; an
    /// active-joint motion produces no plate motion).
    Serial,
    /// det A = 0: distal links concurrent or parallel (the plate moves with the
    /// actuators locked).
    Parallel,
}

/// Dimensionless distances to both singularity types (§7.1); 0 = singular.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SingularityMeasure {
    /// Type 1: minᵢ |bᵢᵢ| / (L1 L2) = minᵢ |sin(elbow angle of sub-arm i)| ∈ [0, 1].
    pub type1: f64,
    /// Sub-arm attaining `type1`.
    pub type1_arm: usize,
    /// Type 2: smallest singular value of A normalised as diag(1/L2ᵢ) A diag(1, 1, 1/Rp)
    /// (each row a unit distal-link direction and its moment arm in units of Rp).
    pub type2: f64,
}

impl SingularityMeasure {
    /// The singularity type whose distance is below `tol`, serial checked first.
    pub fn detect(&self, tol: f64) -> Option<SingularityType> {
        if self.type1 < tol {
            Some(SingularityType::Serial)
        } else if self.type2 < tol {
            Some(SingularityType::Parallel)
        } else {
            None
        }
    }
}

/// Baumgarte constraint stabilisation Φ̈ + 2α Φ̇ + β² Φ = 0 (§7.1 dynamics).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Baumgarte {
    /// Velocity gain α [1/s].
    pub alpha: f64,
    /// Position gain β [1/s].
    pub beta: f64,
}

impl Default for Baumgarte {
    /// α = β = 20 s⁻¹ (critically damped closure error, time constant 50 ms).
    fn default() -> Self {
        Self { alpha: 20.0, beta: 20.0 }
    }
}

/// Full coordinates of the closed chain: q = [θ₀, α₀, θ₁, α₁, θ₂, α₂, x, y, φ]
/// (θᵢ active angle from the x-axis of Σ0, αᵢ elbow angle relative to the proximal
/// link \[rad\]; plate pose [m, m, rad]) and their rates q̇.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosedChainState {
    /// Coordinates q.
    pub q: SVector<f64, 9>,
    /// Rates q̇.
    pub qd: SVector<f64, 9>,
}

impl ClosedChainState {
    /// Plate pose (q₆, q₇, q₈).
    pub fn plate_pose(&self) -> PlanarPose {
        PlanarPose::new(self.q[6], self.q[7], self.q[8])
    }
    /// Active angles (θ₀, θ₁, θ₂) \[rad\].
    pub fn active_angles(&self) -> [f64; 3] {
        [self.q[0], self.q[2], self.q[4]]
    }
}

/// Result of [`Parallel3Rrr::forward_dynamics`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosedChainAccel {
    /// q̈ in the order of [`ClosedChainState::q`].
    pub qdd: SVector<f64, 9>,
    /// Constraint forces λ = [λ₀; λ₁; λ₂] \[N\]: λᵢ is the force the plate exerts on
    /// the tip of sub-arm i (Σ0 axes); the plate receives −λᵢ at Cᵢ.
    pub lambda: SVector<f64, 6>,
}

impl Parallel3Rrr {
    /// The three sub-arms.
    pub fn arms(&self) -> &[SubArm; 3] {
        &self.arms
    }
    /// Plate mass \[kg\].
    pub fn plate_mass(&self) -> f64 {
        self.plate_mass
    }
    /// Plate inertia about its centre [kg·m²].
    pub fn plate_inertia(&self) -> f64 {
        self.plate_inertia
    }
    /// Gravity in the plane [m/s²].
    pub fn gravity(&self) -> Vector2<f64> {
        self.gravity
    }
    /// Characteristic length \[m\] (Rp) used to compare angles with lengths.
    pub fn char_length(&self) -> f64 {
        self.char_length
    }

    /// Plate joints Cᵢ = p + R(φ) pᵢ in Σ0 \[m\].
    pub fn plate_joints(&self, pose: &PlanarPose) -> [Vector2<f64>; 3] {
        self.arms.map(|a| pose.transform_point(&a.plate_point))
    }

    /// Elbows Eᵢ in Σ0 \[m\] for active angles θ \[rad\].
    pub fn elbows(&self, theta: &[f64; 3]) -> [Vector2<f64>; 3] {
        [self.arms[0].elbow(theta[0]), self.arms[1].elbow(theta[1]), self.arms[2].elbow(theta[2])]
    }

    /// §7.1 IK: active angles θ \[rad\] placing the plate at `pose` with the given
    /// sub-arm branches. Allocation-free closed form.
    #[allow(clippy::needless_range_loop)] // i indexes arms, branches and θ alike
    pub fn ik(&self, pose: &PlanarPose, branches: Branches) -> Result<[f64; 3], ParallelError> {
        let (s, c) = pose.phi.sin_cos();
        let mut theta = [0.0; 3];
        for i in 0..3 {
            let a = &self.arms[i];
            let pp = a.plate_point;
            let d = Vector2::new(pose.x + c * pp.x - s * pp.y - a.base.x, pose.y + s * pp.x + c * pp.y - a.base.y);
            let dn2 = d.norm_squared();
            // Elbow direction u = (k d + σ h e_z×d) / |d|², h = sqrt(|d|² − k²):
            // one sqrt and one atan2 per arm, θ ∈ (−π, π].
            let k = (dn2 + a.l1 * a.l1 - a.l2 * a.l2) * (0.5 / a.l1);
            let h2 = dn2 - k * k;
            if h2.is_nan() || h2 < 0.0 || dn2 == 0.0 {
                let dn = dn2.sqrt();
                return Err(ParallelError::Unreachable {
                    arm: i,
                    pose: *pose,
                    distance: dn,
                    min: (a.l1 - a.l2).abs(),
                    max: a.l1 + a.l2,
                });
            }
            let sh = branches.0[i].sign() * h2.sqrt();
            theta[i] = (k * d.y + sh * d.x).atan2(k * d.x - sh * d.y);
        }
        Ok(theta)
    }

    /// §7.1 IK of all 8 branch combinations, in the order of [`Branches::ALL`].
    pub fn ik_all(&self, pose: &PlanarPose) -> Result<[[f64; 3]; 8], ParallelError> {
        let mut out = [[0.0; 3]; 8];
        for (o, b) in out.iter_mut().zip(Branches::ALL) {
            *o = self.ik(pose, b)?;
        }
        Ok(out)
    }

    /// §7.1 the working branches at `pose`: of the combinations whose IK
    /// reaches it, the one farthest from both singularity types (largest
    /// min(type 1, type 2) of [`Self::singularity`]; on a tie the later in
    /// [`Branches::ALL`]). `None` when no combination reaches the pose.
    pub fn most_dexterous_branches(&self, pose: &PlanarPose) -> Option<Branches> {
        Branches::ALL
            .iter()
            .filter_map(|b| self.ik(pose, *b).ok().map(|th| (*b, self.singularity(&th, pose))))
            .max_by(|a, b| a.1.type1.min(a.1.type2).total_cmp(&b.1.type1.min(b.1.type2)))
            .map(|(b, _)| b)
    }

    /// The branch each sub-arm is on at (θ, pose): sign of (Cᵢ − Bᵢ) × (Eᵢ − Bᵢ).
    pub fn branches_of(&self, theta: &[f64; 3], pose: &PlanarPose) -> Branches {
        let c = self.plate_joints(pose);
        let e = self.elbows(theta);
        let mut b = [Branch::Plus; 3];
        for i in 0..3 {
            if cross2(&(c[i] - self.arms[i].base), &(e[i] - self.arms[i].base)) < 0.0 {
                b[i] = Branch::Minus;
            }
        }
        Branches(b)
    }

    /// Loop-closure residual \[m\]: maxᵢ | |Cᵢ − Eᵢ| − L2 |.
    pub fn closure_residual(&self, theta: &[f64; 3], pose: &PlanarPose) -> f64 {
        let c = self.plate_joints(pose);
        let e = self.elbows(theta);
        (0..3).map(|i| ((c[i] - e[i]).norm() - self.arms[i].l2).abs()).fold(0.0, f64::max)
    }

    /// g(φ) of the module doc and, where D ≠ 0, the plate position p(φ).
    fn fk_eliminant(&self, e: &[Vector2<f64>; 3], phi: f64) -> (f64, f64, Vector2<f64>) {
        let w = [0, 1, 2].map(|i| rot(phi, &self.arms[i].plate_point) - e[i]);
        let rho2 = self.arms.map(|a| a.l2 * a.l2);
        let m = Matrix2::new(
            2.0 * (w[1].x - w[0].x),
            2.0 * (w[1].y - w[0].y),
            2.0 * (w[2].x - w[0].x),
            2.0 * (w[2].y - w[0].y),
        );
        let r = Vector2::new(
            rho2[1] - rho2[0] - w[1].norm_squared() + w[0].norm_squared(),
            rho2[2] - rho2[0] - w[2].norm_squared() + w[0].norm_squared(),
        );
        let d = m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)];
        let n = Vector2::new(m[(1, 1)] * r.x - m[(0, 1)] * r.y, -m[(1, 0)] * r.x + m[(0, 0)] * r.y);
        let g = (n + d * w[0]).norm_squared() - rho2[0] * d * d;
        (g, d, n)
    }

    /// Closure residuals Fᵢ = |p + R pᵢ − Eᵢ|² − L2² and their Jacobian (= 2A).
    fn closure_newton(&self, e: &[Vector2<f64>; 3], v: &mut Vector3<f64>, iters: usize) -> bool {
        for _ in 0..iters {
            let mut f = Vector3::zeros();
            let mut jac = Matrix3::zeros();
            for i in 0..3 {
                let rp = rot(v[2], &self.arms[i].plate_point);
                let c = Vector2::new(v[0], v[1]) + rp - e[i];
                f[i] = c.norm_squared() - self.arms[i].l2 * self.arms[i].l2;
                jac[(i, 0)] = 2.0 * c.x;
                jac[(i, 1)] = 2.0 * c.y;
                jac[(i, 2)] = 2.0 * c.dot(&perp(&rp));
            }
            let Some(step) = jac.lu().solve(&f) else { return false };
            *v -= step;
            if !v.iter().all(|x| x.is_finite()) {
                return false;
            }
            if step[0].abs() + step[1].abs() + self.char_length * step[2].abs() < 1e-15 {
                break;
            }
        }
        v[2] = wrap_angle(v[2]);
        true
    }

    /// §7.1 FK: every real assembly mode (plate pose) for active angles θ \[rad\],
    /// by the degree-4 trigonometric eliminant (module doc). Each returned pose
    /// closes the loops within [`FK_CLOSURE_TOL`].
    pub fn fk_all(&self, theta: &[f64; 3]) -> AssemblyModes {
        const N: usize = 16;
        const DEG: usize = 4;
        // Offset of the half-angle substitution: a root exactly at φ₀ + π maps to
        // t = ∞, so φ₀ is an arbitrary irrational-looking angle and φ₀ + π is also
        // tried directly.
        const PHI0: f64 = 0.377_733_190_123;
        let e = self.elbows(theta);
        let mut gs = [0.0; N];
        for (j, g) in gs.iter_mut().enumerate() {
            let psi = 2.0 * std::f64::consts::PI * j as f64 / N as f64;
            *g = self.fk_eliminant(&e, PHI0 + psi).0;
        }
        // Fourier coefficients g(ψ) = a0 + Σ a_k cos kψ + b_k sin kψ (exact for degree ≤ 7).
        let mut a = [0.0; DEG + 1];
        let mut b = [0.0; DEG + 1];
        for (j, g) in gs.iter().enumerate() {
            let psi = 2.0 * std::f64::consts::PI * j as f64 / N as f64;
            for k in 0..=DEG {
                let (s, c) = (k as f64 * psi).sin_cos();
                a[k] += g * c;
                b[k] += g * s;
            }
        }
        a[0] /= N as f64;
        for k in 1..=DEG {
            a[k] *= 2.0 / N as f64;
            b[k] *= 2.0 / N as f64;
        }
        // P(t) = (1 + t²)^DEG g, with e^{ikψ} = (1 + it)^{2k} / (1 + t²)^k.
        let mut poly = [0.0; 2 * DEG + 1];
        for k in 0..=DEG {
            // Re[(a − ib)(1 + it)^{2k}] = Σ_m C(2k, m) t^m Re[(a − ib) iᵐ].
            let mut re = [0.0; 2 * DEG + 1];
            for (m, r) in re.iter_mut().enumerate().take(2 * k + 1) {
                *r = binom(2 * k, m)
                    * match m % 4 {
                        0 => a[k],
                        1 => b[k],
                        2 => -a[k],
                        _ => -b[k],
                    };
            }
            // × (1 + t²)^{DEG − k}
            let p = DEG - k;
            for jj in 0..=p {
                let c = binom(p, jj);
                for m in 0..=2 * k {
                    poly[m + 2 * jj] += c * re[m];
                }
            }
        }
        let scale = poly.iter().fold(0.0f64, |s, c| s.max(c.abs()));
        let mut modes = AssemblyModes { poses: [PlanarPose::default(); 8], len: 0 };
        if scale == 0.0 || !scale.is_finite() {
            return modes;
        }
        let mut deg = 2 * DEG;
        while deg > 0 && poly[deg].abs() < 1e-13 * scale {
            deg -= 1;
        }
        let mut candidates: [f64; 9] = [0.0; 9];
        let mut nc = 0;
        if deg > 0 {
            let mut comp = DMatrix::<f64>::zeros(deg, deg);
            for i in 0..deg {
                comp[(0, i)] = -poly[deg - 1 - i] / poly[deg];
                if i + 1 < deg {
                    comp[(i + 1, i)] = 1.0;
                }
            }
            for z in comp.complex_eigenvalues().iter() {
                if z.im.abs() <= 1e-2 * (1.0 + z.re.abs()) {
                    candidates[nc] = PHI0 + 2.0 * z.re.atan();
                    nc += 1;
                }
            }
        }
        candidates[nc] = PHI0 + std::f64::consts::PI;
        nc += 1;
        let mut sorted = candidates;
        sorted[..nc].sort_by(|x, y| x.total_cmp(y));
        for &phi in &sorted[..nc] {
            let (_, d, n) = self.fk_eliminant(&e, phi);
            if d.abs() < 1e-300 {
                continue;
            }
            let p = n / d;
            let mut v = Vector3::new(p.x, p.y, phi);
            if !self.closure_newton(&e, &mut v, 30) {
                continue;
            }
            let pose = PlanarPose::from_vector(&v);
            if self.closure_residual(theta, &pose) < FK_CLOSURE_TOL {
                modes.push(pose, self.char_length);
            }
        }
        modes
    }

    /// §7.1 tracking FK: the assembly mode followed from `previous` (e.g. the
    /// last control tick's pose). Newton on the closure equations from
    /// `previous`; if it fails or jumps farther than Rp (in
    /// [`PlanarPose::distance`] with ℓ = Rp), the nearest of [`Self::fk_all`].
    pub fn fk_tracking(&self, theta: &[f64; 3], previous: &PlanarPose) -> Result<PlanarPose, ParallelError> {
        let e = self.elbows(theta);
        let mut v = previous.to_vector();
        if self.closure_newton(&e, &mut v, 30) {
            let pose = PlanarPose::from_vector(&v);
            if self.closure_residual(theta, &pose) < FK_CLOSURE_TOL
                && pose.distance(previous, self.char_length) < self.char_length
            {
                return Ok(pose);
            }
        }
        self.fk_all(theta).nearest(previous, self.char_length).ok_or(ParallelError::NoAssembly { theta: *theta })
    }

    /// §7.1 velocity relation A ẋ = B θ̇ₐ at (θ, pose).
    pub fn velocity_relation(&self, theta: &[f64; 3], pose: &PlanarPose) -> VelocityRelation {
        let mut a = Matrix3::zeros();
        let mut b = Matrix3::zeros();
        for i in 0..3 {
            let arm = &self.arms[i];
            let rp = pose.rotate(&arm.plate_point);
            let u = unit(theta[i]);
            let c = pose.position() + rp - arm.base - arm.l1 * u;
            a[(i, 0)] = c.x;
            a[(i, 1)] = c.y;
            a[(i, 2)] = c.dot(&perp(&rp));
            b[(i, i)] = arm.l1 * c.dot(&perp(&u));
        }
        VelocityRelation { a, b }
    }

    /// §7.1 distances to both singularity types at (θ, pose).
    pub fn singularity(&self, theta: &[f64; 3], pose: &PlanarPose) -> SingularityMeasure {
        let vr = self.velocity_relation(theta, pose);
        let mut type1 = f64::INFINITY;
        let mut type1_arm = 0;
        let mut an = vr.a;
        for i in 0..3 {
            let arm = &self.arms[i];
            let s = vr.b[(i, i)].abs() / (arm.l1 * arm.l2);
            if s < type1 {
                type1 = s;
                type1_arm = i;
            }
            for j in 0..3 {
                an[(i, j)] /= arm.l2;
            }
            an[(i, 2)] /= self.char_length;
        }
        let sv = an.singular_values();
        SingularityMeasure { type1, type1_arm, type2: sv.min() }
    }

    /// §7.1 Jacobian J = A⁻¹B: ẋ = J θ̇ₐ ([m/s, m/s, rad/s] per rad/s).
    /// Errors at a type-2 singularity (type2 < 1e-12).
    pub fn jacobian(&self, theta: &[f64; 3], pose: &PlanarPose) -> Result<Matrix3<f64>, ParallelError> {
        let vr = self.velocity_relation(theta, pose);
        self.check_type2(theta, pose)?;
        vr.a.lu().solve(&vr.b).ok_or(ParallelError::ParallelSingular { pose: *pose, distance: 0.0 })
    }

    fn check_type2(&self, theta: &[f64; 3], pose: &PlanarPose) -> Result<(), ParallelError> {
        let m = self.singularity(theta, pose);
        if m.type2 < 1e-12 {
            return Err(ParallelError::ParallelSingular { pose: *pose, distance: m.type2 });
        }
        Ok(())
    }

    /// §7.1 statics τₐ = Jᵀ f = Bᵀ A⁻ᵀ f: active-joint torques [N·m] that balance
    /// a plate wrench f = (fₓ \[N\], f_y \[N\], n [N·m]) exerted by the plate on its
    /// environment at the plate centre (Σ0 axes); by virtual work τₐᵀθ̇ₐ = fᵀẋ.
    pub fn actuator_torques(&self, theta: &[f64; 3], pose: &PlanarPose, wrench: &Vector3<f64>) -> Result<Vector3<f64>, ParallelError> {
        let vr = self.velocity_relation(theta, pose);
        self.check_type2(theta, pose)?;
        let y = vr.a.transpose().lu().solve(wrench).ok_or(ParallelError::ParallelSingular { pose: *pose, distance: 0.0 })?;
        Ok(vr.b.transpose() * y)
    }

    // ---------------------------------------------------------------- dynamics

    /// Sub-arm i's tip Jacobian (2 × 2, columns θ̇ᵢ, α̇ᵢ) and its unit vectors u1, u12.
    fn arm_jacobian(&self, i: usize, th: f64, al: f64) -> (Matrix2<f64>, Vector2<f64>, Vector2<f64>) {
        let a = &self.arms[i];
        let u1 = unit(th);
        let u12 = unit(th + al);
        let c1 = a.l1 * perp(&u1) + a.l2 * perp(&u12);
        let c2 = a.l2 * perp(&u12);
        (Matrix2::new(c1.x, c2.x, c1.y, c2.y), u1, u12)
    }

    /// Full state q, q̇ from a plate pose and velocity (ẋ, ẏ, φ̇) and branches:
    /// IK of each sub-arm at position and velocity level.
    pub fn state_from_plate(&self, pose: &PlanarPose, pose_dot: &Vector3<f64>, branches: Branches) -> Result<ClosedChainState, ParallelError> {
        let theta = self.ik(pose, branches)?;
        let c = self.plate_joints(pose);
        let mut q = SVector::<f64, 9>::zeros();
        let mut qd = SVector::<f64, 9>::zeros();
        for i in 0..3 {
            let e = self.arms[i].elbow(theta[i]);
            let d = c[i] - e;
            let al = wrap_angle(d.y.atan2(d.x) - theta[i]);
            q[2 * i] = theta[i];
            q[2 * i + 1] = al;
            let (j, _, _) = self.arm_jacobian(i, theta[i], al);
            let rp = pose.rotate(&self.arms[i].plate_point);
            let vc = Vector2::new(pose_dot[0], pose_dot[1]) + pose_dot[2] * perp(&rp);
            let w = j.lu().solve(&vc).ok_or(ParallelError::SerialSingular { arm: i, pose: *pose, distance: 0.0 })?;
            qd[2 * i] = w.x;
            qd[2 * i + 1] = w.y;
        }
        q.fixed_rows_mut::<3>(6).copy_from(&pose.to_vector());
        qd.fixed_rows_mut::<3>(6).copy_from(pose_dot);
        Ok(ClosedChainState { q, qd })
    }

    /// Closure constraint Φ(q) = [E₀ + L2 u(θ₀+α₀) − C₀; …] \[m\] (zero when closed).
    pub fn constraint(&self, q: &SVector<f64, 9>) -> SVector<f64, 6> {
        let pose = PlanarPose::new(q[6], q[7], q[8]);
        let mut phi = SVector::<f64, 6>::zeros();
        for i in 0..3 {
            let a = &self.arms[i];
            let tip = a.base + a.l1 * unit(q[2 * i]) + a.l2 * unit(q[2 * i] + q[2 * i + 1]);
            let r = tip - pose.transform_point(&a.plate_point);
            phi[2 * i] = r.x;
            phi[2 * i + 1] = r.y;
        }
        phi
    }

    /// Constraint Jacobian Φ_q (6 × 9).
    pub fn constraint_jacobian(&self, q: &SVector<f64, 9>) -> SMatrix<f64, 6, 9> {
        let mut jac = SMatrix::<f64, 6, 9>::zeros();
        for i in 0..3 {
            let (j, _, _) = self.arm_jacobian(i, q[2 * i], q[2 * i + 1]);
            jac.fixed_view_mut::<2, 2>(2 * i, 2 * i).copy_from(&j);
            let rp = rot(q[8], &self.arms[i].plate_point);
            jac[(2 * i, 6)] = -1.0;
            jac[(2 * i + 1, 7)] = -1.0;
            jac[(2 * i, 8)] = rp.y;
            jac[(2 * i + 1, 8)] = -rp.x;
        }
        jac
    }

    /// Joint-space mass matrix M(q) (9 × 9, block diagonal: three RR sub-arms of
    /// SPEC's Lagrange form, then diag(m_p, m_p, I_p)).
    pub fn mass_matrix(&self, q: &SVector<f64, 9>) -> SMatrix<f64, 9, 9> {
        let mut m = SMatrix::<f64, 9, 9>::zeros();
        for i in 0..3 {
            let a = &self.arms[i];
            let c2 = q[2 * i + 1].cos();
            let m11 = a.i1 + a.i2 + a.m1 * a.lg1 * a.lg1 + a.m2 * (a.l1 * a.l1 + a.lg2 * a.lg2 + 2.0 * a.l1 * a.lg2 * c2);
            let m12 = a.i2 + a.m2 * (a.lg2 * a.lg2 + a.l1 * a.lg2 * c2);
            let m22 = a.i2 + a.m2 * a.lg2 * a.lg2;
            m[(2 * i, 2 * i)] = m11;
            m[(2 * i, 2 * i + 1)] = m12;
            m[(2 * i + 1, 2 * i)] = m12;
            m[(2 * i + 1, 2 * i + 1)] = m22;
        }
        m[(6, 6)] = self.plate_mass;
        m[(7, 7)] = self.plate_mass;
        m[(8, 8)] = self.plate_inertia;
        m
    }

    /// Coriolis/centrifugal + gravity terms h(q, q̇) + g(q) (9) of the unconstrained
    /// sub-arms and plate [N·m, N].
    pub fn bias_forces(&self, q: &SVector<f64, 9>, qd: &SVector<f64, 9>) -> SVector<f64, 9> {
        let mut b = SVector::<f64, 9>::zeros();
        let g = self.gravity;
        for i in 0..3 {
            let a = &self.arms[i];
            let (th, al) = (q[2 * i], q[2 * i + 1]);
            let (thd, ald) = (qd[2 * i], qd[2 * i + 1]);
            let s2 = al.sin();
            let hh = a.m2 * a.l1 * a.lg2 * s2;
            let p1 = perp(&unit(th));
            let p12 = perp(&unit(th + al));
            b[2 * i] = -hh * (2.0 * thd * ald + ald * ald) - g.dot(&(a.m1 * a.lg1 * p1 + a.m2 * (a.l1 * p1 + a.lg2 * p12)));
            b[2 * i + 1] = hh * thd * thd - g.dot(&(a.m2 * a.lg2 * p12));
        }
        b[6] = -self.plate_mass * g.x;
        b[7] = -self.plate_mass * g.y;
        b
    }

    /// Φ̇ q̇ (6): the velocity-product part of the constraint acceleration.
    fn constraint_bias(&self, q: &SVector<f64, 9>, qd: &SVector<f64, 9>) -> SVector<f64, 6> {
        let mut r = SVector::<f64, 6>::zeros();
        for i in 0..3 {
            let a = &self.arms[i];
            let w1 = qd[2 * i];
            let w12 = qd[2 * i] + qd[2 * i + 1];
            let rp = rot(q[8], &a.plate_point);
            let v = -a.l1 * w1 * w1 * unit(q[2 * i]) - a.l2 * w12 * w12 * unit(q[2 * i] + q[2 * i + 1]) + qd[8] * qd[8] * rp;
            r[2 * i] = v.x;
            r[2 * i + 1] = v.y;
        }
        r
    }

    /// §7.1 inverse dynamics of the closed chain: active torques τₐ [N·m] that give
    /// the plate acceleration `pose_ddot` at (pose, pose_dot) on the given branches.
    /// Virtual work: q̇ = T ẋ, q̈ = T ẍ + Ṫ ẋ (sub-arm IK at velocity and
    /// acceleration level), W = Tᵀ (M q̈ + h + g) is the plate-space generalised
    /// force, and τₐ solves T_θᵀ τₐ = W where T_θ = J⁻¹ are the active rows of T.
    pub fn inverse_dynamics(
        &self,
        pose: &PlanarPose,
        pose_dot: &Vector3<f64>,
        pose_ddot: &Vector3<f64>,
        branches: Branches,
    ) -> Result<Vector3<f64>, ParallelError> {
        let st = self.state_from_plate(pose, pose_dot, branches)?;
        let (q, qd) = (st.q, st.qd);
        let mut qdd = SVector::<f64, 9>::zeros();
        let mut t = SMatrix::<f64, 9, 3>::zeros();
        for i in 0..3 {
            let a = &self.arms[i];
            let (j, u1, u12) = self.arm_jacobian(i, q[2 * i], q[2 * i + 1]);
            let ji = j.try_inverse().ok_or(ParallelError::SerialSingular { arm: i, pose: *pose, distance: 0.0 })?;
            let rp = pose.rotate(&a.plate_point);
            let prp = perp(&rp);
            // a_C = ẍ_p + φ̈ e_z × Rp − φ̇² Rp; q̈ = J⁻¹ (a_C − J̇ q̇).
            let ac = Vector2::new(pose_ddot[0], pose_ddot[1]) + pose_ddot[2] * prp - pose_dot[2] * pose_dot[2] * rp;
            let w1 = qd[2 * i];
            let w12 = qd[2 * i] + qd[2 * i + 1];
            let jdqd = -a.l1 * w1 * w1 * u1 - a.l2 * w12 * w12 * u12;
            let acc = ji * (ac - jdqd);
            qdd[2 * i] = acc.x;
            qdd[2 * i + 1] = acc.y;
            let map = SMatrix::<f64, 2, 3>::new(1.0, 0.0, prp.x, 0.0, 1.0, prp.y);
            t.fixed_view_mut::<2, 3>(2 * i, 0).copy_from(&(ji * map));
        }
        qdd.fixed_rows_mut::<3>(6).copy_from(pose_ddot);
        t.fixed_view_mut::<3, 3>(6, 0).copy_from(&Matrix3::identity());
        let gen = self.mass_matrix(&q) * qdd + self.bias_forces(&q, &qd);
        let w = t.transpose() * gen;
        let t_theta = Matrix3::from_rows(&[t.row(0), t.row(2), t.row(4)]);
        t_theta
            .transpose()
            .lu()
            .solve(&w)
            .ok_or(ParallelError::ParallelSingular { pose: *pose, distance: 0.0 })
    }

    /// §7.1 forward dynamics of the closed chain by Lagrange multipliers:
    /// [M −Φ_qᵀ; Φ_q 0] [q̈; λ] = [S τₐ − h − g; −Φ̇q̇ − 2α Φ_q q̇ − β² Φ], with S
    /// placing τₐ on the active joints θᵢ (passive joints free). Returns q̈ and
    /// the constraint forces λ.
    pub fn forward_dynamics(&self, state: &ClosedChainState, tau: &Vector3<f64>, stab: Baumgarte) -> Result<ClosedChainAccel, ParallelError> {
        let (q, qd) = (&state.q, &state.qd);
        let m = self.mass_matrix(q);
        let phi_q = self.constraint_jacobian(q);
        let mut kkt = SMatrix::<f64, 15, 15>::zeros();
        kkt.fixed_view_mut::<9, 9>(0, 0).copy_from(&m);
        kkt.fixed_view_mut::<9, 6>(0, 9).copy_from(&(-phi_q.transpose()));
        kkt.fixed_view_mut::<6, 9>(9, 0).copy_from(&phi_q);
        let mut rhs = SVector::<f64, 15>::zeros();
        let mut f = -self.bias_forces(q, qd);
        f[0] += tau[0];
        f[2] += tau[1];
        f[4] += tau[2];
        rhs.fixed_rows_mut::<9>(0).copy_from(&f);
        let gamma = -self.constraint_bias(q, qd) - 2.0 * stab.alpha * (phi_q * qd) - stab.beta * stab.beta * self.constraint(q);
        rhs.fixed_rows_mut::<6>(9).copy_from(&gamma);
        let sol = kkt.lu().solve(&rhs).ok_or(ParallelError::SingularDynamics { q: q.as_slice().try_into().unwrap() })?;
        Ok(ClosedChainAccel { qdd: sol.fixed_rows::<9>(0).into_owned(), lambda: sol.fixed_rows::<6>(9).into_owned() })
    }
}

fn binom(n: usize, k: usize) -> f64 {
    let mut r = 1.0;
    for i in 0..k {
        r = r * (n - i) as f64 / (i + 1) as f64;
    }
    r
}
