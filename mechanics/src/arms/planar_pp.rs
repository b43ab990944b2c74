//! §3.2, §4.1, §6.3 — the planar 2-link prismatic arm (`planar_pp`).
//!
//! Geometry (SPEC "Reference mechanisms"): joint 1 slides along +x of Σ0 and
//! carries both links; joint 2, mounted on link 1, slides along +y and carries
//! link 2. q1 is the x displacement of link 1, q2 the y displacement of link 2
//! relative to link 1 \[m\]. Neither link rotates, so only the masses m1, m2
//! enter the dynamics. Gravity acts along −y with magnitude `gravity`
//! (vertical plane; 0 for a horizontal plane).
//!
//! Frames: Σ1 has its origin at (q1, 0), Σ2 and the hand Σe at (q1, q2), all
//! axes parallel to Σ0. The COM of link 1 is at Σ1's origin, the COM of link 2
//! at Σ2's origin (constant COM offsets within a link would only add a
//! constant to the potential energy and change nothing in M, h, g).
//!
//! Hand position: x = q1, y = q2.

use nalgebra::{DMatrix, DVector, Isometry3, Matrix2, Vector2};

use crate::conventions::STANDARD_GRAVITY;
use crate::dynamics::Dynamics;
use crate::energy::PotentialEnergy;
use crate::error::{finite, positive, ModelError};

/// Parameters of the planar PP arm (SI units). Immutable once built by
/// [`PlanarPp::new`], which checks them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanarPp {
    /// Mass of link 1 (moves along x) \[kg\].
    pub m1: f64,
    /// Mass of link 2 (moves along x with link 1 and along y on it) \[kg\].
    pub m2: f64,
    /// Gravitational acceleration along −y of Σ0 [m/s²] (0 for a horizontal plane).
    pub gravity: f64,
}

impl Default for PlanarPp {
    /// m1 = 2 kg, m2 = 1 kg, vertical plane, g = 9.81 m/s².
    fn default() -> Self {
        PlanarPp { m1: 2.0, m2: 1.0, gravity: STANDARD_GRAVITY }
    }
}

/// Every frame of the PP arm for one q (§3.1 forward kinematics), poses in Σ0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PpFrames {
    /// Σ1: origin at (q1, 0), axes parallel to Σ0.
    pub link1: Isometry3<f64>,
    /// Σ2: origin at (q1, q2), axes parallel to Σ0.
    pub link2: Isometry3<f64>,
    /// Σe: the hand, coincident with Σ2.
    pub hand: Isometry3<f64>,
}

impl PlanarPp {
    /// Checks the parameters: masses > 0, gravity finite. The error names the
    /// offending field.
    pub fn new(p: PlanarPp) -> Result<PlanarPp, ModelError> {
        positive("m1", p.m1)?;
        positive("m2", p.m2)?;
        finite("gravity", p.gravity)?;
        Ok(p)
    }

    /// §3.1 forward kinematics of every link frame, in Σ0.
    pub fn frames(&self, q: &[f64; 2]) -> PpFrames {
        let link1 = Isometry3::translation(q[0], 0.0, 0.0);
        let link2 = link1 * Isometry3::translation(0.0, q[1], 0.0);
        PpFrames { link1, link2, hand: link2 }
    }

    /// §3.2 hand position (x, y) in Σ0 \[m\]: (q1, q2).
    pub fn hand_position(&self, q: &[f64; 2]) -> Vector2<f64> {
        Vector2::new(q[0], q[1])
    }

    /// §4.1 Jacobian of the hand position, ẋ = J q̇, Σ0 axes: the identity [m/m].
    pub fn jacobian(&self, _q: &[f64; 2]) -> Matrix2<f64> {
        Matrix2::identity()
    }

    /// §6.3 inertia matrix M = diag(m1 + m2, m2) \[kg\]; independent of q.
    pub fn mass_matrix(&self, _q: &[f64; 2]) -> Matrix2<f64> {
        Matrix2::new(self.m1 + self.m2, 0.0, 0.0, self.m2)
    }

    /// §6.3 Coriolis and centrifugal forces h(q, q̇) \[N\]: identically 0 (M is constant).
    pub fn coriolis_centrifugal(&self, _q: &[f64; 2], _qd: &[f64; 2]) -> Vector2<f64> {
        Vector2::zeros()
    }

    /// §6.3 Coriolis matrix C(q, q̇) from the Christoffel symbols of M (C q̇ = h,
    /// Ṁ − 2C skew-symmetric): identically 0.
    pub fn coriolis_matrix(&self, _q: &[f64; 2], _qd: &[f64; 2]) -> Matrix2<f64> {
        Matrix2::zeros()
    }

    /// §6.3 gravity forces g(q) = (0, m2 g) \[N\] — the force that holds the arm still.
    pub fn gravity_torque(&self, _q: &[f64; 2]) -> Vector2<f64> {
        Vector2::new(0.0, self.m2 * self.gravity)
    }

    /// §6.3 forward dynamics q̈ = M⁻¹(τ − h − g) [m/s²].
    pub fn forward_dynamics(&self, q: &[f64; 2], qd: &[f64; 2], tau: &[f64; 2]) -> Vector2<f64> {
        let rhs = Vector2::new(tau[0], tau[1]) - self.coriolis_centrifugal(q, qd) - self.gravity_torque(q);
        Vector2::new(rhs[0] / (self.m1 + self.m2), rhs[1] / self.m2)
    }

    /// §6.3 kinetic energy ½ q̇ᵀ M q̇ \[J\].
    pub fn kinetic_energy(&self, q: &[f64; 2], qd: &[f64; 2]) -> f64 {
        let v = Vector2::new(qd[0], qd[1]);
        0.5 * v.dot(&(self.mass_matrix(q) * v))
    }

    /// §6.3 potential energy m2 g q2 \[J\] (link 1's COM stays at y = 0), zero at y = 0.
    pub fn potential_energy(&self, q: &[f64; 2]) -> f64 {
        self.m2 * self.gravity * q[1]
    }
}

fn arr2(s: &[f64]) -> [f64; 2] {
    [s[0], s[1]]
}

impl Dynamics for PlanarPp {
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

impl PotentialEnergy for PlanarPp {
    fn potential_energy_at(&self, _: &mut (), q: &[f64]) -> f64 {
        self.potential_energy(&arr2(q))
    }
}
