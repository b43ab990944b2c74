//! §3.2, §4.1, §6.3 — the planar revolute–prismatic arm (`planar_rp`).
//!
//! Geometry (SPEC "Reference mechanisms"): joint 1 is revolute about +z of Σ0;
//! q1 is the angle of link 1 from +x. Link 2 slides along link 1's x axis;
//! q2 = r is the distance from joint 1's axis to **the COM of link 2** \[m\].
//! Link 1 has mass m1, COM at lg1 from joint 1 along the link and moment of
//! inertia I1 about its COM around z; link 2 has mass m2 and moment I2 about
//! its COM around z. Gravity acts along −y with magnitude `gravity` (vertical
//! plane; 0 for a horizontal plane).
//!
//! Hand position: the hand sits on link 2 at `lh` beyond link 2's COM, i.e. at
//! distance ρ = r + lh from joint 1: x = ρ c1, y = ρ s1. The default lh = 0
//! puts the hand at link 2's COM, which is SPEC §3's RP kinematics
//! (x = q2 cos q1, y = q2 sin q1).

use nalgebra::{DMatrix, DVector, Isometry3, Matrix2, Translation3, UnitQuaternion, Vector2, Vector3};

use crate::conventions::STANDARD_GRAVITY;
use crate::dynamics::Dynamics;
use crate::energy::PotentialEnergy;
use crate::error::{finite, non_negative, positive, ModelError};

/// Parameters of the planar RP arm (SI units). Immutable once built by
/// [`PlanarRp::new`], which checks them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanarRp {
    /// Mass of link 1 (the revolute link) \[kg\].
    pub m1: f64,
    /// Mass of link 2 (the sliding link) \[kg\].
    pub m2: f64,
    /// Distance from joint 1 to the COM of link 1, along the link \[m\].
    pub lg1: f64,
    /// Moment of inertia of link 1 about its COM around z [kg·m²].
    pub i1: f64,
    /// Moment of inertia of link 2 about its COM around z [kg·m²].
    pub i2: f64,
    /// Position of the hand on link 2, measured from link 2's COM outwards along
    /// the link \[m\] (the hand is at ρ = q2 + lh from joint 1).
    pub lh: f64,
    /// Gravitational acceleration along −y of Σ0 [m/s²] (0 for a horizontal plane).
    pub gravity: f64,
}

impl Default for PlanarRp {
    /// Link 1 a uniform rod 0.4 m, m1 = 2 kg (lg1 = 0.2 m, I1 = m1·0.4²/12);
    /// link 2 a uniform rod 0.3 m, m2 = 1 kg (I2 = m2·0.3²/12); hand at link 2's
    /// COM (lh = 0, the SPEC §3 kinematics); vertical plane, g = 9.81 m/s².
    fn default() -> Self {
        let (l1, l2, m1, m2) = (0.4, 0.3, 2.0, 1.0);
        PlanarRp {
            m1,
            m2,
            lg1: l1 / 2.0,
            i1: m1 * l1 * l1 / 12.0,
            i2: m2 * l2 * l2 / 12.0,
            lh: 0.0,
            gravity: STANDARD_GRAVITY,
        }
    }
}

/// Every frame of the RP arm for one q (§3.1 forward kinematics), poses in Σ0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RpFrames {
    /// Σ1: origin at joint 1, x along link 1.
    pub link1: Isometry3<f64>,
    /// Σ2: origin at link 2's COM (r = q2 along Σ1's x), axes parallel to Σ1.
    pub link2: Isometry3<f64>,
    /// Σe: origin at the hand (lh along Σ2's x), axes parallel to Σ2.
    pub hand: Isometry3<f64>,
}

impl PlanarRp {
    /// Checks the parameters: masses > 0, inertias ≥ 0, lg1, lh and gravity
    /// finite. The error names the offending field.
    pub fn new(p: PlanarRp) -> Result<PlanarRp, ModelError> {
        positive("m1", p.m1)?;
        positive("m2", p.m2)?;
        finite("lg1", p.lg1)?;
        non_negative("i1", p.i1)?;
        non_negative("i2", p.i2)?;
        finite("lh", p.lh)?;
        finite("gravity", p.gravity)?;
        Ok(p)
    }

    /// §3.1 forward kinematics of every link frame, in Σ0.
    pub fn frames(&self, q: &[f64; 2]) -> RpFrames {
        let link1 =
            Isometry3::from_parts(Translation3::identity(), UnitQuaternion::from_axis_angle(&Vector3::z_axis(), q[0]));
        let link2 = link1 * Isometry3::translation(q[1], 0.0, 0.0);
        let hand = link2 * Isometry3::translation(self.lh, 0.0, 0.0);
        RpFrames { link1, link2, hand }
    }

    /// §3.2 hand position (x, y) in Σ0 \[m\]: (ρ c1, ρ s1) with ρ = q2 + lh.
    pub fn hand_position(&self, q: &[f64; 2]) -> Vector2<f64> {
        let (s1, c1) = q[0].sin_cos();
        let rho = q[1] + self.lh;
        Vector2::new(rho * c1, rho * s1)
    }

    /// §4.1 Jacobian of the hand position, ẋ = J q̇, Σ0 axes, rows (ẋ, ẏ),
    /// columns (q̇1 [rad/s], q̇2 [m/s]): [[−ρ s1, c1], [ρ c1, s1]], ρ = q2 + lh.
    /// Its determinant is −ρ ([`PlanarRp::jacobian_det`]).
    pub fn jacobian(&self, q: &[f64; 2]) -> Matrix2<f64> {
        let (s1, c1) = q[0].sin_cos();
        let rho = q[1] + self.lh;
        Matrix2::new(-rho * s1, c1, rho * c1, s1)
    }

    /// §4.3 det J = −ρ = −(q2 + lh): singular when the hand is on joint 1's axis.
    pub fn jacobian_det(&self, q: &[f64; 2]) -> f64 {
        -(q[1] + self.lh)
    }

    /// §6.3 inertia matrix M(q) from Lagrange's equations:
    /// M = diag(I1 + m1lg1² + I2 + m2r², m2), r = q2 (M11 in kg·m², M22 in kg).
    pub fn mass_matrix(&self, q: &[f64; 2]) -> Matrix2<f64> {
        let r = q[1];
        let m11 = self.i1 + self.m1 * self.lg1 * self.lg1 + self.i2 + self.m2 * r * r;
        Matrix2::new(m11, 0.0, 0.0, self.m2)
    }

    /// §6.3 Coriolis and centrifugal terms h(q, q̇):
    /// h1 = 2 m2 r ṙ q̇1 [N·m], h2 = −m2 r q̇1² \[N\].
    pub fn coriolis_centrifugal(&self, q: &[f64; 2], qd: &[f64; 2]) -> Vector2<f64> {
        let mr = self.m2 * q[1];
        Vector2::new(2.0 * mr * qd[1] * qd[0], -mr * qd[0] * qd[0])
    }

    /// §6.3 Coriolis matrix C(q, q̇) from the Christoffel symbols of M,
    /// C_ij = Σ_k ½(∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i) q̇_k:
    /// C = m2 r [[ṙ, q̇1], [−q̇1, 0]]. C q̇ = h and Ṁ − 2C is skew-symmetric.
    pub fn coriolis_matrix(&self, q: &[f64; 2], qd: &[f64; 2]) -> Matrix2<f64> {
        let mr = self.m2 * q[1];
        Matrix2::new(mr * qd[1], mr * qd[0], -mr * qd[0], 0.0)
    }

    /// §6.3 gravity terms g(q): g1 = (m1lg1 + m2r) g c1 [N·m], g2 = m2 g s1 \[N\]
    /// — what holds the arm still.
    pub fn gravity_torque(&self, q: &[f64; 2]) -> Vector2<f64> {
        let (s1, c1) = q[0].sin_cos();
        let g = self.gravity;
        Vector2::new((self.m1 * self.lg1 + self.m2 * q[1]) * g * c1, self.m2 * g * s1)
    }

    /// §6.3 forward dynamics q̈ = M⁻¹(τ − h − g) (M is diagonal) [rad/s², m/s²].
    pub fn forward_dynamics(&self, q: &[f64; 2], qd: &[f64; 2], tau: &[f64; 2]) -> Vector2<f64> {
        let rhs = Vector2::new(tau[0], tau[1]) - self.coriolis_centrifugal(q, qd) - self.gravity_torque(q);
        let m = self.mass_matrix(q);
        Vector2::new(rhs[0] / m[(0, 0)], rhs[1] / m[(1, 1)])
    }

    /// §6.3 kinetic energy ½ q̇ᵀ M q̇ \[J\].
    pub fn kinetic_energy(&self, q: &[f64; 2], qd: &[f64; 2]) -> f64 {
        let v = Vector2::new(qd[0], qd[1]);
        0.5 * v.dot(&(self.mass_matrix(q) * v))
    }

    /// §6.3 potential energy g (m1 lg1 + m2 r) s1 \[J\] (heights of the two COMs),
    /// zero at y = 0.
    pub fn potential_energy(&self, q: &[f64; 2]) -> f64 {
        self.gravity * (self.m1 * self.lg1 + self.m2 * q[1]) * q[0].sin()
    }
}

fn arr2(s: &[f64]) -> [f64; 2] {
    [s[0], s[1]]
}

impl Dynamics for PlanarRp {
    type Data = ();

    fn dof(&self) -> usize {
        2
    }

    fn make_data(&self) {}

    fn mass_matrix_into(&self, _: &mut (), q: &[f64], m: &mut DMatrix<f64>) {
        m.copy_from(&self.mass_matrix(&arr2(q)));
    }

    fn bias_into(&self, _: &mut (), q: &[f64], qd: &[f64], h_plus_g: &mut DVector<f64>) {
        let q = arr2(q);
        h_plus_g.copy_from(&(self.coriolis_centrifugal(&q, &arr2(qd)) + self.gravity_torque(&q)));
    }
}

impl PotentialEnergy for PlanarRp {
    fn potential_energy_at(&self, _: &mut (), q: &[f64]) -> f64 {
        self.potential_energy(&arr2(q))
    }
}
