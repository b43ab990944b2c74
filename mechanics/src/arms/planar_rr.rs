//! §3.2, §4.1, §6.3 — the planar 2-link revolute arm (`planar_rr`).
//!
//! Geometry (SPEC "Reference mechanisms"): both joint axes along +z of Σ0, the
//! arm moves in the x–y plane; q1 is the angle of link 1 from +x, q2 the angle
//! of link 2 relative to link 1. Link i has length Li, mass mi, centre of mass
//! at lgi from joint i along the link and moment of inertia Ii about its COM
//! around z. Gravity acts along −y with magnitude `gravity` (vertical plane,
//! the textbook default; set it to 0 for a horizontal plane).
//!
//! Hand position: x = L1 c1 + L2 c12, y = L1 s1 + L2 s12.
//!
//! The same arm as a general chain: [`crate::chain::builtins::planar_rr_from`];
//! its closed-form IK (both elbow branches): [`crate::ik::closed_form::planar_rr`].

use nalgebra::{Isometry3, Matrix2, Translation3, UnitQuaternion, Vector2, Vector3};

use crate::conventions::STANDARD_GRAVITY;
use crate::energy::PotentialEnergy;
use crate::dynamics::Dynamics;
use crate::error::{finite, non_negative, positive, ModelError};

/// Parameters of the planar RR arm (SI units). Immutable once built by
/// [`PlanarRr::new`], which checks them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanarRr {
    /// Length of link 1 (joint 1 to joint 2) \[m\].
    pub l1: f64,
    /// Length of link 2 (joint 2 to the hand) \[m\].
    pub l2: f64,
    /// Mass of link 1 \[kg\].
    pub m1: f64,
    /// Mass of link 2 \[kg\].
    pub m2: f64,
    /// Distance from joint 1 to the COM of link 1, along the link \[m\].
    pub lg1: f64,
    /// Distance from joint 2 to the COM of link 2, along the link \[m\].
    pub lg2: f64,
    /// Moment of inertia of link 1 about its COM around z [kg·m²].
    pub i1: f64,
    /// Moment of inertia of link 2 about its COM around z [kg·m²].
    pub i2: f64,
    /// Gravitational acceleration along −y of Σ0 [m/s²] (0 for a horizontal plane).
    pub gravity: f64,
}

impl Default for PlanarRr {
    /// Uniform rods L1 = 0.4 m, L2 = 0.3 m, m1 = 2 kg, m2 = 1.5 kg (lg = L/2,
    /// I = m L²/12), vertical plane, g = 9.81 m/s².
    fn default() -> Self {
        let (l1, l2, m1, m2) = (0.4, 0.3, 2.0, 1.5);
        PlanarRr {
            l1,
            l2,
            m1,
            m2,
            lg1: l1 / 2.0,
            lg2: l2 / 2.0,
            i1: m1 * l1 * l1 / 12.0,
            i2: m2 * l2 * l2 / 12.0,
            gravity: STANDARD_GRAVITY,
        }
    }
}

/// Every frame of the arm for one q (§3.1 forward kinematics), poses in Σ0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RrFrames {
    /// Σ1: origin at joint 1, x along link 1.
    pub link1: Isometry3<f64>,
    /// Σ2: origin at joint 2, x along link 2.
    pub link2: Isometry3<f64>,
    /// Σe: origin at the hand (tip of link 2), axes parallel to Σ2.
    pub hand: Isometry3<f64>,
}

impl PlanarRr {
    /// Checks the parameters: lengths and masses > 0, inertias ≥ 0, COM
    /// distances and gravity finite. The error names the offending field.
    pub fn new(p: PlanarRr) -> Result<PlanarRr, ModelError> {
        positive("l1", p.l1)?;
        positive("l2", p.l2)?;
        positive("m1", p.m1)?;
        positive("m2", p.m2)?;
        finite("lg1", p.lg1)?;
        finite("lg2", p.lg2)?;
        non_negative("i1", p.i1)?;
        non_negative("i2", p.i2)?;
        finite("gravity", p.gravity)?;
        Ok(p)
    }

    /// §3.1 forward kinematics of every link frame, in Σ0.
    pub fn frames(&self, q: &[f64; 2]) -> RrFrames {
        let rz = |a: f64| UnitQuaternion::from_axis_angle(&Vector3::z_axis(), a);
        let link1 = Isometry3::from_parts(Translation3::identity(), rz(q[0]));
        let link2 = link1 * Isometry3::from_parts(Translation3::new(self.l1, 0.0, 0.0), rz(q[1]));
        let hand = link2 * Isometry3::translation(self.l2, 0.0, 0.0);
        RrFrames { link1, link2, hand }
    }

    /// §3.2 hand position (x, y) in Σ0 \[m\]: (L1c1 + L2c12, L1s1 + L2s12).
    pub fn hand_position(&self, q: &[f64; 2]) -> Vector2<f64> {
        let (s1, c1) = q[0].sin_cos();
        let (s12, c12) = (q[0] + q[1]).sin_cos();
        Vector2::new(self.l1 * c1 + self.l2 * c12, self.l1 * s1 + self.l2 * s12)
    }

    /// §4.1 Jacobian of the hand position, ẋ = J q̇, Σ0 axes, rows (ẋ, ẏ) [m/rad].
    /// Its determinant is L1 L2 sin q2 ([`PlanarRr::jacobian_det`]).
    pub fn jacobian(&self, q: &[f64; 2]) -> Matrix2<f64> {
        let (s1, c1) = q[0].sin_cos();
        let (s12, c12) = (q[0] + q[1]).sin_cos();
        Matrix2::new(
            -self.l1 * s1 - self.l2 * s12,
            -self.l2 * s12,
            self.l1 * c1 + self.l2 * c12,
            self.l2 * c12,
        )
    }

    /// §4.3 det J = L1 L2 sin q2: zero at the singular poses q2 = 0, π.
    pub fn jacobian_det(&self, q: &[f64; 2]) -> f64 {
        self.l1 * self.l2 * q[1].sin()
    }

    /// §6.3 inertia matrix M(q) from Lagrange's equations [kg·m²]:
    /// M11 = I1 + I2 + m1lg1² + m2(L1² + lg2² + 2L1lg2c2),
    /// M12 = I2 + m2(lg2² + L1lg2c2), M22 = I2 + m2lg2².
    pub fn mass_matrix(&self, q: &[f64; 2]) -> Matrix2<f64> {
        let c2 = q[1].cos();
        let Self { l1, m1, m2, lg1, lg2, i1, i2, .. } = *self;
        let m11 = i1 + i2 + m1 * lg1 * lg1 + m2 * (l1 * l1 + lg2 * lg2 + 2.0 * l1 * lg2 * c2);
        let m12 = i2 + m2 * (lg2 * lg2 + l1 * lg2 * c2);
        let m22 = i2 + m2 * lg2 * lg2;
        Matrix2::new(m11, m12, m12, m22)
    }

    /// §6.3 Coriolis and centrifugal torques h(q, q̇) [N·m]:
    /// h1 = −m2L1lg2s2(2q̇1q̇2 + q̇2²), h2 = m2L1lg2s2q̇1².
    pub fn coriolis_centrifugal(&self, q: &[f64; 2], qd: &[f64; 2]) -> Vector2<f64> {
        let k = self.m2 * self.l1 * self.lg2 * q[1].sin();
        Vector2::new(-k * (2.0 * qd[0] * qd[1] + qd[1] * qd[1]), k * qd[0] * qd[0])
    }

    /// §6.3 gravity torques g(q) [N·m]: g1 = m1g lg1c1 + m2g(L1c1 + lg2c12),
    /// g2 = m2g lg2c12 — the torque that holds the arm still.
    pub fn gravity_torque(&self, q: &[f64; 2]) -> Vector2<f64> {
        let c1 = q[0].cos();
        let c12 = (q[0] + q[1]).cos();
        let g = self.gravity;
        Vector2::new(
            self.m1 * g * self.lg1 * c1 + self.m2 * g * (self.l1 * c1 + self.lg2 * c12),
            self.m2 * g * self.lg2 * c12,
        )
    }

    /// §6.3 forward dynamics q̈ = M⁻¹(τ − h − g) [rad/s²].
    pub fn forward_dynamics(&self, q: &[f64; 2], qd: &[f64; 2], tau: &[f64; 2]) -> Vector2<f64> {
        let rhs = Vector2::new(tau[0], tau[1]) - self.coriolis_centrifugal(q, qd) - self.gravity_torque(q);
        // M is 2×2 symmetric positive definite for valid parameters: solve directly.
        let m = self.mass_matrix(q);
        let det = m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)];
        Vector2::new(
            (m[(1, 1)] * rhs[0] - m[(0, 1)] * rhs[1]) / det,
            (-m[(1, 0)] * rhs[0] + m[(0, 0)] * rhs[1]) / det,
        )
    }

    /// §6.3 kinetic energy ½ q̇ᵀ M q̇ \[J\].
    pub fn kinetic_energy(&self, q: &[f64; 2], qd: &[f64; 2]) -> f64 {
        let v = Vector2::new(qd[0], qd[1]);
        0.5 * v.dot(&(self.mass_matrix(q) * v))
    }

    /// §6.3 potential energy m1 g y_g1 + m2 g y_g2 \[J\], zero at y = 0.
    pub fn potential_energy(&self, q: &[f64; 2]) -> f64 {
        let s1 = q[0].sin();
        let s12 = (q[0] + q[1]).sin();
        self.gravity * (self.m1 * self.lg1 * s1 + self.m2 * (self.l1 * s1 + self.lg2 * s12))
    }
}

fn arr2(s: &[f64]) -> [f64; 2] {
    [s[0], s[1]]
}

impl Dynamics for PlanarRr {
    type Data = ();

    fn dof(&self) -> usize {
        2
    }

    fn make_data(&self) {}

    fn mass_matrix_into(&self, _: &mut (), q: &[f64], m: &mut nalgebra::DMatrix<f64>) {
        m.copy_from(&self.mass_matrix(&arr2(q)));
    }

    fn bias_into(&self, _: &mut (), q: &[f64], qd: &[f64], h_plus_g: &mut nalgebra::DVector<f64>) {
        let q = arr2(q);
        h_plus_g.copy_from(&(self.coriolis_centrifugal(&q, &arr2(qd)) + self.gravity_torque(&q)));
    }
}

impl PotentialEnergy for PlanarRr {
    fn potential_energy_at(&self, _: &mut (), q: &[f64]) -> f64 {
        self.potential_energy(&[q[0], q[1]])
    }
}
