//! §7.3 A practical parallel mechanism: the Delta robot (Clavel) — three
//! identical R-(SS)₂ legs carrying a platform that only translates. Closed-form
//! inverse kinematics per leg, forward kinematics by intersecting three
//! spheres, the velocity relation A ṗ = B θ̇ with both singularity types, and
//! the Jacobian J = A⁻¹ B.
//!
//! # Geometry and conventions
//! World frame Σ0: z up, the **base plane is z = 0**, the platform hangs below
//! it (z < 0). Leg i (i = 0, 1, 2) sits at the angle φᵢ = 0°, 120°, 240°
//! ([`LEG_ANGLES_DEG`]) counter-clockwise about +z from +x; its unit vectors
//! are the radial uᵢ = (cos φᵢ, sin φᵢ, 0), the tangent tᵢ = e_z × uᵢ =
//! (−sin φᵢ, cos φᵢ, 0) and e_z.
//! - **Active joint** (the motor) at Bᵢ = R uᵢ (R = base radius): a revolute
//!   joint whose axis is the horizontal tangent tᵢ of the base circle.
//! - **Upper arm** of length L_a from Bᵢ to the elbow
//!   Eᵢ = Bᵢ + L_a (cos θᵢ uᵢ − sin θᵢ e_z). **θᵢ = 0: the upper arm is
//!   horizontal, pointing radially outward; positive θᵢ turns it downward**
//!   (θᵢ = π/2: straight down). This is a right-handed rotation by θᵢ about tᵢ.
//! - **Forearm** of length L_b (in a real Delta a parallelogram of two
//!   parallel rods with ball joints, which keeps the platform from rotating)
//!   from Eᵢ to the platform joint Pᵢ = p + r uᵢ (r = platform radius).
//! - **Platform**: translation only, no rotation; its pose is the position
//!   p = (x, y, z) of its centre in Σ0 \[m\].
//!
//! Each leg closes the loop |sᵢ| = L_b with the forearm vector
//! sᵢ = Pᵢ − Eᵢ = p + r uᵢ − R uᵢ − aᵢ(θᵢ), aᵢ(θ) = L_a (cos θ uᵢ − sin θ e_z).
//!
//! # Inverse kinematics (one leg at a time, closed form)
//! With dᵢ = Pᵢ − Bᵢ = p − (R − r) uᵢ written in the leg's frame as
//! x = dᵢ·uᵢ (radial), y = dᵢ·tᵢ (tangential), z = dᵢ·e_z, the closure is
//! x cos θ − z sin θ = K, K = (|dᵢ|² + L_a² − L_b²) / (2 L_a).
//! The tangent half-angle t = tan(θ/2) turns it into the quadratic
//! (K + x) t² + 2 z t + (K − x) = 0, real iff Δ = x² + z² − K² ≥ 0 (the
//! forearm sphere about Pᵢ meets the elbow's circle). Of the two roots the
//! **elbow-out** one is kept: the elbow lies on the outer side of the line from
//! Bᵢ to Pᵢ in the leg plane, x sin θ + z cos θ < 0 (for a platform straight
//! below the base joint, the elbow points away from the z axis).
//!
//! # Forward kinematics (three spheres)
//! For given θ, p lies on the three spheres of radius L_b about the shifted
//! elbows cᵢ = Eᵢ − r uᵢ. Their pairwise differences are two planes whose
//! line passes through the circumcentre o of c₀c₁c₂ along n = (c₁ − c₀) × (c₂ − c₀);
//! p = o ± h n̂ with h² = L_b² − |o − c₀|². The **lower** solution (smaller z,
//! the platform below the base) is returned.
//!
//! # Velocity relation and singularities
//! Differentiating |sᵢ|² = L_b² gives sᵢ·ṗ = sᵢ·aᵢ′(θᵢ) θ̇ᵢ, i.e. A ṗ = B θ̇
//! with rows of A the forearm vectors sᵢᵀ and B = diag(sᵢ·aᵢ′(θᵢ)),
//! aᵢ′(θ) = L_a (−sin θ uᵢ − cos θ e_z) (the elbow's velocity per unit θ̇ᵢ).
//! J = A⁻¹ B maps θ̇ \[rad/s\] to ṗ \[m/s\] in Σ0.
//! - det B = 0, **type 1** (serial, IK singularity): a forearm lies in the plane
//!   of its upper arm and motor axis (leg stretched or folded); the motor
//!   loses its action on the platform along that forearm.
//! - det A = 0, **type 2** (parallel, FK singularity): the three forearms are
//!   parallel to one plane; the platform gains an uncontrolled motion.
//!
//! [`Delta::jacobian`] refuses both with [`ModelError::Singular`] when the
//! normalised measures |det A| / L_b³ or minᵢ |Bᵢᵢ| / (L_a L_b) fall below
//! [`SINGULAR_TOL`].

use nalgebra::{Matrix3, Vector3};

use crate::error::{positive, ModelError};
use crate::parallel::wrap_angle;

/// Angles φᵢ \[deg\] of the three legs about world z, counter-clockwise from +x.
pub const LEG_ANGLES_DEG: [f64; 3] = [0.0, 120.0, 240.0];

/// Threshold on the normalised singularity measures of [`Delta::jacobian`]
/// (|det A| / L_b³ and minᵢ |Bᵢᵢ| / (L_a L_b), both dimensionless).
pub const SINGULAR_TOL: f64 = 1e-9;

/// A Delta robot (§7.3): three legs at [`LEG_ANGLES_DEG`] about world z, each an
/// active revolute joint on the base circle, an upper arm and a
/// parallelogram forearm to a translating platform (see the module docs for
/// frames and the sign of θ). All lengths in m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Delta {
    base_radius: f64,
    platform_radius: f64,
    upper_arm: f64,
    forearm: f64,
}

impl Delta {
    /// A Delta from its base radius R (Σ0 origin to a motor axis), platform
    /// radius r (platform centre to a forearm's platform joint), upper-arm
    /// length L_a and forearm length L_b \[m\]. Error
    /// ([`ModelError::InvalidParameter`]) naming the first that is not a
    /// finite number > 0.
    pub fn new(base_radius: f64, platform_radius: f64, upper_arm: f64, forearm: f64) -> Result<Delta, ModelError> {
        positive("base_radius", base_radius)?;
        positive("platform_radius", platform_radius)?;
        positive("upper_arm", upper_arm)?;
        positive("forearm", forearm)?;
        Ok(Delta { base_radius, platform_radius, upper_arm, forearm })
    }

    /// The textbook Delta of §7.3 (a pick-and-place size): R = 0.20 m,
    /// r = 0.05 m, L_a = 0.30 m, L_b = 0.70 m. At θ = 0 the platform hangs at
    /// z = −√(L_b² − (R − r + L_a)²) ≈ −0.536 m.
    pub fn textbook() -> Delta {
        Delta { base_radius: 0.20, platform_radius: 0.05, upper_arm: 0.30, forearm: 0.70 }
    }

    /// Base radius R \[m\]: distance from the Σ0 origin to each motor axis.
    pub fn base_radius(&self) -> f64 {
        self.base_radius
    }

    /// Platform radius r \[m\]: distance from the platform centre to each
    /// forearm's platform joint.
    pub fn platform_radius(&self) -> f64 {
        self.platform_radius
    }

    /// Upper-arm length L_a \[m\] (motor axis to elbow).
    pub fn upper_arm(&self) -> f64 {
        self.upper_arm
    }

    /// Forearm length L_b \[m\] (elbow to platform joint).
    pub fn forearm(&self) -> f64 {
        self.forearm
    }

    /// Radial unit vector uᵢ of leg `i` (0, 1, 2) in Σ0 (horizontal).
    pub fn radial(i: usize) -> Vector3<f64> {
        let (s, c) = LEG_ANGLES_DEG[i].to_radians().sin_cos();
        Vector3::new(c, s, 0.0)
    }

    /// Unit axis tᵢ = e_z × uᵢ of leg `i`'s active joint in Σ0 (horizontal,
    /// tangent to the base circle); θᵢ is right-handed about it.
    pub fn axis(i: usize) -> Vector3<f64> {
        let (s, c) = LEG_ANGLES_DEG[i].to_radians().sin_cos();
        Vector3::new(-s, c, 0.0)
    }

    /// Active-joint centres Bᵢ = R uᵢ in Σ0 \[m\] (on the base plane z = 0).
    pub fn base_joints(&self) -> [Vector3<f64>; 3] {
        [0, 1, 2].map(|i| Self::radial(i) * self.base_radius)
    }

    /// Upper-arm vector aᵢ(θ) = L_a (cos θ uᵢ − sin θ e_z) of leg `i` \[m\].
    fn upper(&self, i: usize, theta: f64) -> Vector3<f64> {
        let (s, c) = theta.sin_cos();
        (Self::radial(i) * c - Vector3::z() * s) * self.upper_arm
    }

    /// Elbows Eᵢ = Bᵢ + aᵢ(θᵢ) in Σ0 \[m\] for active angles `theta` \[rad\].
    pub fn elbows(&self, theta: &[f64; 3]) -> [Vector3<f64>; 3] {
        [0, 1, 2].map(|i| Self::radial(i) * self.base_radius + self.upper(i, theta[i]))
    }

    /// Platform joints Pᵢ = p + r uᵢ in Σ0 \[m\] for the platform centre `p`
    /// \[m\] (the platform translates only).
    pub fn platform_joints(&self, p: &Vector3<f64>) -> [Vector3<f64>; 3] {
        [0, 1, 2].map(|i| p + Self::radial(i) * self.platform_radius)
    }

    /// Loop-closure residual \[m\]: maxᵢ | |Pᵢ − Eᵢ| − L_b | for active
    /// angles `theta` \[rad\] and platform centre `p` \[m\] (0 when they fit).
    pub fn closure_residual(&self, theta: &[f64; 3], p: &Vector3<f64>) -> f64 {
        let (e, q) = (self.elbows(theta), self.platform_joints(p));
        (0..3).map(|i| ((q[i] - e[i]).norm() - self.forearm).abs()).fold(0.0, f64::max)
    }

    /// Inverse kinematics (§7.3): the active angles θ \[rad\], each in
    /// (−π, π], that put the platform centre at `p` (Σ0, m), leg by leg in
    /// closed form (tangent half-angle), elbow-out branch (module docs).
    /// Error ([`ModelError::Unreachable`]) naming the target and the first leg
    /// whose forearm cannot span the distance from its platform joint to the
    /// circle its elbow moves on.
    pub fn ik(&self, p: &Vector3<f64>) -> Result<[f64; 3], ModelError> {
        if !p.iter().all(|v| v.is_finite()) {
            return Err(ModelError::InvalidParameter { name: "p".into(), value: p.iter().copied().find(|v| !v.is_finite()).unwrap_or(f64::NAN), rule: "platform position must be finite" });
        }
        let mut theta = [0.0; 3];
        for (i, t) in theta.iter_mut().enumerate() {
            *t = self.ik_leg(i, p)?;
        }
        Ok(theta)
    }

    fn ik_leg(&self, i: usize, p: &Vector3<f64>) -> Result<f64, ModelError> {
        let (u, t) = (Self::radial(i), Self::axis(i));
        let d = p - u * (self.base_radius - self.platform_radius);
        let (x, y, z) = (d.dot(&u), d.dot(&t), d.z);
        let la = self.upper_arm;
        let k = (d.norm_squared() + la * la - self.forearm * self.forearm) / (2.0 * la);
        let disc = x * x + z * z - k * k;
        if !(disc >= 0.0) {
            let rho = x.hypot(z);
            let near = (rho - la).hypot(y);
            let far = (rho + la).hypot(y);
            return Err(ModelError::Unreachable {
                target: format!("Delta platform position ({:.6}, {:.6}, {:.6}) m", p.x, p.y, p.z),
                reason: format!(
                    "leg {i} (at {:.0}°): its platform joint is {near:.6}..{far:.6} m from the circle of its elbow, the forearm is L_b = {:.6} m",
                    LEG_ANGLES_DEG[i], self.forearm
                ),
            });
        }
        // (K + x) t² + 2 z t + (K − x) = 0, t = tan(θ/2); roots
        // t = (−z ± √Δ)/(K + x) = (K − x)/(−z ∓ √Δ), each written in the form
        // without cancellation and turned into an angle by atan2 (K + x = 0
        // gives θ = π, no division).
        let root = disc.sqrt();
        let q = -z - z.signum() * root;
        let candidates = if q == 0.0 {
            // Δ = 0 and z = 0: the double root t = −z/(K + x) = 0 unless K + x = 0.
            [2.0 * f64::atan2(0.0, k + x); 2]
        } else {
            [2.0 * f64::atan2(q, k + x), 2.0 * f64::atan2(k - x, q)]
        };
        // Elbow-out: the elbow on the outer side of Bᵢ → Pᵢ, x sin θ + z cos θ < 0.
        let side = |th: f64| x * th.sin() + z * th.cos();
        let best = if side(candidates[0]) <= side(candidates[1]) { candidates[0] } else { candidates[1] };
        Ok(wrap_angle(best))
    }

    /// Forward kinematics (§7.3): the platform centre p (Σ0, m) for active
    /// angles `theta` \[rad\], the lower (smaller z) intersection of the three
    /// spheres of radius L_b about the shifted elbows Eᵢ − r uᵢ. Error
    /// ([`ModelError::Unreachable`]) naming the angles when the spheres do not
    /// meet (the forearms cannot close the loops) or their centres are
    /// collinear.
    pub fn fk(&self, theta: &[f64; 3]) -> Result<Vector3<f64>, ModelError> {
        let target = || format!("Delta active angles θ = ({:.6}, {:.6}, {:.6}) rad", theta[0], theta[1], theta[2]);
        if !theta.iter().all(|t| t.is_finite()) {
            return Err(ModelError::Unreachable { target: target(), reason: "the angles must be finite".into() });
        }
        let e = self.elbows(theta);
        let c = [0, 1, 2].map(|i| e[i] - Self::radial(i) * self.platform_radius);
        let (a, b) = (c[1] - c[0], c[2] - c[0]);
        let n = a.cross(&b);
        let n2 = n.norm_squared();
        let scale = a.norm_squared().max(b.norm_squared());
        if !(n2 > 1e-24 * scale * scale) {
            return Err(ModelError::Unreachable { target: target(), reason: "the three shifted elbows are collinear: the sphere intersection is not two points".into() });
        }
        // Circumcentre of c₀c₁c₂ (in their plane).
        let o_rel = (b * a.norm_squared() - a * b.norm_squared()).cross(&n) / (2.0 * n2);
        let h2 = self.forearm * self.forearm - o_rel.norm_squared();
        if !(h2 >= 0.0) {
            return Err(ModelError::Unreachable {
                target: target(),
                reason: format!("the forearm spheres do not meet: the shifted elbows' circumradius {:.6} m exceeds L_b = {:.6} m", o_rel.norm(), self.forearm),
            });
        }
        let n_hat = n / n2.sqrt();
        let down = if n_hat.z > 0.0 { -n_hat } else { n_hat };
        Ok(c[0] + o_rel + down * h2.sqrt())
    }

    /// The velocity relation A ṗ = B θ̇ (§7.3) at active angles `theta`
    /// \[rad\] and platform centre `p` \[m\] (Σ0): row i of A is the forearm
    /// vector sᵢᵀ = (Pᵢ − Eᵢ)ᵀ \[m\], B = diag(sᵢ · aᵢ′(θᵢ)) \[m²/rad\]. Returns (A, B).
    pub fn velocity_relation(&self, theta: &[f64; 3], p: &Vector3<f64>) -> (Matrix3<f64>, Matrix3<f64>) {
        let (e, q) = (self.elbows(theta), self.platform_joints(p));
        let mut a = Matrix3::zeros();
        let mut b = Matrix3::zeros();
        for i in 0..3 {
            let s = q[i] - e[i];
            a.set_row(i, &s.transpose());
            let (sn, cs) = theta[i].sin_cos();
            let da = (Self::radial(i) * (-sn) - Vector3::z() * cs) * self.upper_arm;
            b[(i, i)] = s.dot(&da);
        }
        (a, b)
    }

    /// The Jacobian J = A⁻¹ B (§7.3), ṗ = J θ̇ (ṗ in Σ0 \[m/s\], θ̇ \[rad/s\]), at
    /// active angles `theta` \[rad\], the platform from [`Delta::fk`]. Errors:
    /// those of `fk`; [`ModelError::Singular`] at a type-1 singularity
    /// (minᵢ |Bᵢᵢ| / (L_a L_b) < [`SINGULAR_TOL`]) or a type-2 singularity
    /// (|det A| / L_b³ < [`SINGULAR_TOL`]).
    pub fn jacobian(&self, theta: &[f64; 3]) -> Result<Matrix3<f64>, ModelError> {
        let p = self.fk(theta)?;
        let (a, b) = self.velocity_relation(theta, &p);
        let lb = self.forearm;
        if (0..3).any(|i| b[(i, i)].abs() < SINGULAR_TOL * self.upper_arm * lb) {
            return Err(ModelError::Singular("Delta matrix B (type-1 singularity: a forearm in the plane of its upper arm and motor axis)"));
        }
        if a.determinant().abs() < SINGULAR_TOL * lb * lb * lb {
            return Err(ModelError::Singular("Delta matrix A (type-2 singularity: the three forearms parallel to one plane)"));
        }
        let a_inv = a.try_inverse().ok_or(ModelError::Singular("Delta matrix A (type-2 singularity: the three forearms parallel to one plane)"))?;
        Ok(a_inv * b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid() -> Vec<Vector3<f64>> {
        let mut pts = Vec::new();
        for ix in -3..=3 {
            for iy in -3..=3 {
                for iz in 0..=4 {
                    pts.push(Vector3::new(0.05 * ix as f64, 0.05 * iy as f64, -0.50 - 0.06 * iz as f64));
                }
            }
        }
        pts
    }

    #[test]
    fn delta_new_refuses_bad_dimensions() {
        assert!(Delta::new(0.2, 0.05, 0.3, 0.7).is_ok());
        let e = Delta::new(0.2, 0.05, -0.3, 0.7).unwrap_err().to_string();
        assert!(e.contains("upper_arm") && e.contains("-0.3"), "{e}");
        assert!(Delta::new(f64::NAN, 0.05, 0.3, 0.7).unwrap_err().to_string().contains("base_radius"));
        assert!(Delta::new(0.2, 0.05, 0.3, 0.0).unwrap_err().to_string().contains("forearm"));
    }

    #[test]
    fn delta_fk_of_ik_is_the_identity_over_the_workspace() {
        let d = Delta::textbook();
        let mut worst: f64 = 0.0;
        let mut worst_closure: f64 = 0.0;
        let pts = grid();
        for p in &pts {
            let th = d.ik(p).unwrap_or_else(|e| panic!("{p:?}: {e}"));
            let back = d.fk(&th).unwrap();
            worst = worst.max((back - p).amax());
            // Forearm length of the FK result, from the geometry directly.
            let (e, q) = (d.elbows(&th), d.platform_joints(&back));
            for i in 0..3 {
                worst_closure = worst_closure.max(((q[i] - e[i]).norm() - d.forearm()).abs());
            }
        }
        eprintln!("delta: {} grid points, max |FK(IK(p)) − p| = {worst:.3e} m, max ||Pᵢ − Eᵢ| − L_b| = {worst_closure:.3e} m", pts.len());
        assert!(worst < 1e-12, "{worst}");
        assert!(worst_closure < 1e-12, "{worst_closure}");
    }

    #[test]
    fn delta_ik_of_fk_is_the_identity() {
        let d = Delta::textbook();
        let mut worst: f64 = 0.0;
        let mut worst_closure: f64 = 0.0;
        let mut n = 0;
        let angles: Vec<f64> = (0..=6).map(|k| (-20.0 + 15.0 * k as f64).to_radians()).collect();
        for &a in &angles {
            for &b in &angles {
                for &c in &angles {
                    let th = [a, b, c];
                    let p = d.fk(&th).unwrap_or_else(|e| panic!("{th:?}: {e}"));
                    assert!(p.z < 0.0, "{th:?}: platform at {p:?}");
                    worst_closure = worst_closure.max(d.closure_residual(&th, &p));
                    let back = d.ik(&p).unwrap();
                    for i in 0..3 {
                        worst = worst.max(wrap_angle(back[i] - th[i]).abs());
                    }
                    n += 1;
                }
            }
        }
        eprintln!("delta: {n} angle triples in [−20°, 70°]³, max |IK(FK(θ)) − θ| = {worst:.3e} rad, max closure {worst_closure:.3e} m");
        assert!(worst < 1e-11, "{worst}");
        assert!(worst_closure < 1e-12, "{worst_closure}");
    }

    #[test]
    fn delta_symmetric_angles_put_the_platform_on_the_axis_at_the_analytic_height() {
        // θ = (t, t, t): by symmetry the shifted elbows lie on a circle of
        // radius ρ = R − r + L_a cos t at height −L_a sin t, so the platform is on
        // the z axis at z = −L_a sin t − √(L_b² − ρ²).
        let d = Delta::textbook();
        let mut worst: f64 = 0.0;
        for k in 0..=10 {
            let t = (-30.0 + 10.0 * k as f64).to_radians();
            let p = d.fk(&[t, t, t]).unwrap();
            let rho = d.base_radius() - d.platform_radius() + d.upper_arm() * t.cos();
            let z = -d.upper_arm() * t.sin() - (d.forearm().powi(2) - rho * rho).sqrt();
            worst = worst.max(p.x.abs()).max(p.y.abs()).max((p.z - z).abs());
        }
        // θ = 0: z = −√(0.7² − 0.45²).
        let p0 = d.fk(&[0.0; 3]).unwrap();
        assert!((p0.z + (0.49f64 - 0.2025).sqrt()).abs() < 1e-14, "{p0:?}");
        eprintln!("delta: symmetric poses, max deviation from (0, 0, z(t)) = {worst:.3e} m; θ = 0 → z = {:.6} m", p0.z);
        assert!(worst < 1e-14, "{worst}");
    }

    #[test]
    fn delta_jacobian_matches_central_differences_of_fk() {
        let d = Delta::textbook();
        let h = 1e-6;
        let mut worst: f64 = 0.0;
        for th in [[0.0, 0.0, 0.0], [0.3, -0.1, 0.6], [0.9, 0.2, 0.4], [-0.2, 0.5, 1.0]] {
            let j = d.jacobian(&th).unwrap();
            let mut fd = Matrix3::zeros();
            for k in 0..3 {
                let (mut tp, mut tm) = (th, th);
                tp[k] += h;
                tm[k] -= h;
                fd.set_column(k, &((d.fk(&tp).unwrap() - d.fk(&tm).unwrap()) / (2.0 * h)));
            }
            worst = worst.max((j - fd).amax() / j.amax());
            // The velocity relation itself: A J = B.
            let (a, b) = d.velocity_relation(&th, &d.fk(&th).unwrap());
            assert!((a * j - b).amax() < 1e-12);
        }
        eprintln!("delta: max |J − J_fd| / max|J| = {worst:.3e}");
        assert!(worst < 1e-6, "{worst}");
    }

    #[test]
    fn delta_unreachable_targets_and_singular_poses_are_errors() {
        let d = Delta::textbook();
        let e = d.ik(&Vector3::new(0.0, 0.0, -2.0)).unwrap_err();
        let text = e.to_string();
        assert!(matches!(e, ModelError::Unreachable { .. }) && text.contains("(0.000000, 0.000000, -2.000000)") && text.contains("leg 0"), "{text}");
        assert!(d.ik(&Vector3::new(1.5, 0.0, -0.3)).is_err());
        assert!(d.ik(&Vector3::new(f64::NAN, 0.0, -0.5)).is_err());
        // Short forearms on a wide base: at θ = (0, 0, −0.5) the shifted elbows
        // are farther than L_b from their circumcentre, the loops cannot close.
        let short = Delta::new(0.5, 0.05, 0.3, 0.3).unwrap();
        let text = short.fk(&[0.0, 0.0, -0.5]).unwrap_err().to_string();
        assert!(text.contains("do not meet") && text.contains("-0.500000"), "{text}");
        // Type 1: every leg stretched (upper arm and forearm in line, pointing
        // inward): cos t = −(R − r)/(L_a + L_b); Bᵢᵢ = sᵢ · aᵢ′ = 0.
        let t = (-(d.base_radius() - d.platform_radius()) / (d.upper_arm() + d.forearm())).acos();
        let p = d.fk(&[t; 3]).unwrap();
        assert!((p.z + (d.upper_arm() + d.forearm()) * t.sin()).abs() < 1e-12, "{p:?}");
        let e = d.jacobian(&[t; 3]).unwrap_err().to_string();
        assert!(e.contains("type-1"), "{e}");
        // Type 2: forearms horizontal (platform at the elbows' height), all in
        // one plane: R − r + L_a cos t = L_b. With rounding the spheres touch
        // or just miss: an error either way; slightly off it, A is near-singular.
        let w = Delta::new(0.5, 0.05, 0.3, 0.5).unwrap();
        let t = ((0.5 - 0.45) / 0.3f64).acos();
        assert!(w.jacobian(&[t; 3]).is_err());
        let (_, b) = w.velocity_relation(&[t + 1e-8; 3], &w.fk(&[t + 1e-8; 3]).unwrap());
        let near = w.velocity_relation(&[t + 1e-8; 3], &w.fk(&[t + 1e-8; 3]).unwrap()).0.determinant().abs() / 0.125;
        let far = w.velocity_relation(&[t + 0.3; 3], &w.fk(&[t + 0.3; 3]).unwrap()).0.determinant().abs() / 0.125;
        eprintln!("delta: type-2 approach |det A|/L_b³ = {near:.3e} (1e-8 rad away) vs {far:.3e} (0.3 rad away); B = {:?}", b.diagonal());
        assert!(near < 1e-3 && far > 0.5, "{near} {far}");
    }
}
