//! §1, §6.3 — the 1-DOF arm (`one_link`): one revolute joint, one link.
//!
//! Geometry (SPEC "Reference mechanisms"): the joint axis is +z of Σ0, the link
//! moves in the x–y plane; θ is the angle of the link from +x (the horizontal).
//! The link has length L, mass m, centre of mass at l_g from the joint along the
//! link and moment of inertia I_g about its COM around z. Gravity acts along −y
//! with magnitude `gravity` (vertical plane; 0 for a horizontal plane).
//!
//! Equation of motion (§1): (I_g + m l_g²) θ̈ + m g l_g cos θ = τ.
//!
//! Hand position: the tip of the link, x = L cos θ, y = L sin θ.

use nalgebra::{DMatrix, DVector, Isometry3, Translation3, UnitQuaternion, Vector2, Vector3};

use crate::conventions::STANDARD_GRAVITY;
use crate::dynamics::Dynamics;
use crate::energy::PotentialEnergy;
use crate::error::{finite, non_negative, positive, ModelError};

/// Parameters of the 1-DOF arm (SI units). Immutable once built by
/// [`OneLink::new`], which checks them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OneLink {
    /// Length of the link (joint to the hand) \[m\].
    pub l: f64,
    /// Mass of the link \[kg\].
    pub m: f64,
    /// Distance from the joint to the COM, along the link \[m\].
    pub lg: f64,
    /// Moment of inertia about the COM around z [kg·m²].
    pub ig: f64,
    /// Gravitational acceleration along −y of Σ0 [m/s²] (0 for a horizontal plane).
    pub gravity: f64,
}

impl Default for OneLink {
    /// A uniform rod L = 0.5 m, m = 1 kg (l_g = L/2, I_g = m L²/12), vertical
    /// plane, g = 9.81 m/s².
    fn default() -> Self {
        let (l, m) = (0.5, 1.0);
        OneLink { l, m, lg: l / 2.0, ig: m * l * l / 12.0, gravity: STANDARD_GRAVITY }
    }
}

/// Every frame of the 1-DOF arm for one θ (§3.1 forward kinematics), poses in Σ0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OneLinkFrames {
    /// Σ1: origin at the joint, x along the link.
    pub link1: Isometry3<f64>,
    /// Σe: origin at the hand (tip of the link), axes parallel to Σ1.
    pub hand: Isometry3<f64>,
}

impl OneLink {
    /// Checks the parameters: length and mass > 0, inertia ≥ 0, COM distance
    /// and gravity finite. The error names the offending field.
    pub fn new(p: OneLink) -> Result<OneLink, ModelError> {
        positive("l", p.l)?;
        positive("m", p.m)?;
        finite("lg", p.lg)?;
        non_negative("ig", p.ig)?;
        finite("gravity", p.gravity)?;
        Ok(p)
    }

    /// §3.1 forward kinematics of every frame, in Σ0, for the joint angle θ \[rad\].
    pub fn frames(&self, theta: f64) -> OneLinkFrames {
        let link1 =
            Isometry3::from_parts(Translation3::identity(), UnitQuaternion::from_axis_angle(&Vector3::z_axis(), theta));
        let hand = link1 * Isometry3::translation(self.l, 0.0, 0.0);
        OneLinkFrames { link1, hand }
    }

    /// §3.2 hand position (x, y) in Σ0 \[m\]: (L cos θ, L sin θ).
    pub fn hand_position(&self, theta: f64) -> Vector2<f64> {
        let (s, c) = theta.sin_cos();
        Vector2::new(self.l * c, self.l * s)
    }

    /// §4.1 Jacobian of the hand position, ẋ = J θ̇, Σ0 axes, rows (ẋ, ẏ) [m/rad]:
    /// (−L sin θ, L cos θ).
    pub fn jacobian(&self, theta: f64) -> Vector2<f64> {
        let (s, c) = theta.sin_cos();
        Vector2::new(-self.l * s, self.l * c)
    }

    /// §6.3 inertia "matrix" (1×1) I_g + m l_g², the moment of inertia about the
    /// joint axis [kg·m²]; independent of θ.
    pub fn mass_matrix(&self) -> f64 {
        self.ig + self.m * self.lg * self.lg
    }

    /// §6.3 Coriolis and centrifugal torque h(θ, θ̇) [N·m]: identically 0 for one link.
    pub fn coriolis_centrifugal(&self, _theta: f64, _theta_dot: f64) -> f64 {
        0.0
    }

    /// §6.3 gravity torque g(θ) = m g l_g cos θ [N·m] — the torque that holds
    /// the arm still.
    pub fn gravity_torque(&self, theta: f64) -> f64 {
        self.m * self.gravity * self.lg * theta.cos()
    }

    /// §6.3 forward dynamics θ̈ = (τ − m g l_g cos θ) / (I_g + m l_g²) [rad/s²].
    pub fn forward_dynamics(&self, theta: f64, theta_dot: f64, tau: f64) -> f64 {
        (tau - self.coriolis_centrifugal(theta, theta_dot) - self.gravity_torque(theta)) / self.mass_matrix()
    }

    /// §6.3 kinetic energy ½ (I_g + m l_g²) θ̇² \[J\].
    pub fn kinetic_energy(&self, theta_dot: f64) -> f64 {
        0.5 * self.mass_matrix() * theta_dot * theta_dot
    }

    /// §6.3 potential energy m g l_g sin θ \[J\] (height of the COM), zero at y = 0.
    pub fn potential_energy(&self, theta: f64) -> f64 {
        self.m * self.gravity * self.lg * theta.sin()
    }
}

impl Dynamics for OneLink {
    type Data = ();

    fn dof(&self) -> usize {
        1
    }

    fn make_data(&self) {}

    fn mass_matrix_into(&self, _: &mut (), _q: &[f64], m: &mut DMatrix<f64>) {
        m[(0, 0)] = self.mass_matrix();
    }

    fn bias_into(&self, _: &mut (), q: &[f64], qd: &[f64], h_plus_g: &mut DVector<f64>) {
        h_plus_g[0] = self.coriolis_centrifugal(q[0], qd[0]) + self.gravity_torque(q[0]);
    }
}

impl PotentialEnergy for OneLink {
    fn potential_energy_at(&self, _: &mut (), q: &[f64]) -> f64 {
        self.potential_energy(q[0])
    }
}
