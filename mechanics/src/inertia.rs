//! §6.1 mass and moment of inertia of single rigid bodies; Newton's and
//! Euler's equations of one body.
//!
//! Inertia tensors are 3×3 symmetric matrices [kg·m²]. A tensor is always
//! *about a point* (usually the centre of mass G) and *expressed in the axes of
//! a frame*; every function says which. The primitive solids (box, cylinder,
//! sphere) are given about their centre, in axes aligned with their symmetry
//! axes. Shift the reference point with [`parallel_axis`] and change the axes
//! with [`rotate_inertia`].
//!
//! The analytic library accepts any symmetric positive semi-definite tensor
//! (SPEC "Conventions": lumped rotor inertias are not physical bodies);
//! [`check_physically_realisable`] says which rule a tensor breaks when a
//! physical body is required (the simulation).

use nalgebra::{Matrix3, SymmetricEigen, Vector3};

use crate::error::{finite, non_negative, ModelError};

/// §6.1 moment of inertia of a uniform thin rod of mass `mass` \[kg\] and length
/// `length` \[m\] about an axis through its centre, perpendicular to the rod:
/// I = m L² / 12 [kg·m²].
pub fn rod_inertia_centre(mass: f64, length: f64) -> f64 {
    mass * length * length / 12.0
}

/// §6.1 moment of inertia of a uniform thin rod about an axis through one end,
/// perpendicular to the rod: I = m L² / 3 [kg·m²] (= m L²/12 + m (L/2)², the
/// parallel-axis theorem).
pub fn rod_inertia_end(mass: f64, length: f64) -> f64 {
    mass * length * length / 3.0
}

/// §6.1 inertia tensor of a solid uniform box (cuboid) about its centre, axes
/// along its edges. `size` = full edge lengths (a, b, c) along (x, y, z) \[m\]:
/// diag(m(b² + c²), m(a² + c²), m(a² + b²)) / 12 [kg·m²].
pub fn box_inertia(mass: f64, size: Vector3<f64>) -> Matrix3<f64> {
    let (a2, b2, c2) = (size.x * size.x, size.y * size.y, size.z * size.z);
    Matrix3::from_diagonal(&Vector3::new(b2 + c2, a2 + c2, a2 + b2)) * (mass / 12.0)
}

/// §6.1 inertia tensor of a solid uniform circular cylinder of radius
/// `radius` and length `length` \[m\] about its centre, its axis along z:
/// I_zz = m r²/2 (about the axis), I_xx = I_yy = m(3r² + L²)/12 (transverse)
/// [kg·m²]. As r → 0 the transverse moment is the rod's m L²/12.
pub fn cylinder_inertia(mass: f64, radius: f64, length: f64) -> Matrix3<f64> {
    let r2 = radius * radius;
    let transverse = mass * (3.0 * r2 + length * length) / 12.0;
    Matrix3::from_diagonal(&Vector3::new(transverse, transverse, 0.5 * mass * r2))
}

/// §6.1 inertia tensor of a solid uniform sphere of radius `radius` \[m\] about
/// its centre: (2/5) m r² E [kg·m²] (any axes).
pub fn sphere_inertia(mass: f64, radius: f64) -> Matrix3<f64> {
    Matrix3::identity() * (0.4 * mass * radius * radius)
}

/// §6.1 parallel-axis theorem, full tensor: the inertia about a point O of a
/// body of mass `mass` \[kg\] whose inertia about its centre of mass G is
/// `inertia_com`, with `r` the vector from O to G \[m\] (the sign of r does not
/// matter), all in the same axes:
/// I_O = I_G + m (|r|² E − r rᵀ) [kg·m²].
pub fn parallel_axis(inertia_com: &Matrix3<f64>, mass: f64, r: &Vector3<f64>) -> Matrix3<f64> {
    inertia_com + point_mass_inertia(mass, r)
}

/// §6.1 the parallel-axis theorem read backwards: the inertia about the centre
/// of mass G from the inertia `inertia_o` about a point O, with `r` the vector
/// from O to G \[m\]: I_G = I_O − m (|r|² E − r rᵀ) [kg·m²].
pub fn parallel_axis_to_com(inertia_o: &Matrix3<f64>, mass: f64, r: &Vector3<f64>) -> Matrix3<f64> {
    inertia_o - point_mass_inertia(mass, r)
}

/// §6.1 inertia of a point mass `mass` \[kg\] at `r` \[m\] about the origin:
/// m (|r|² E − r rᵀ) [kg·m²] — the term the parallel-axis theorem adds.
pub fn point_mass_inertia(mass: f64, r: &Vector3<f64>) -> Matrix3<f64> {
    (Matrix3::identity() * r.norm_squared() - r * r.transpose()) * mass
}

/// §6.1 change of axes of an inertia tensor: with `rot` the rotation matrix
/// whose columns are the axes of frame B expressed in frame A (ᴬR_B), a tensor
/// `inertia_b` expressed in B's axes is ᴬI = ᴬR_B ᴮI ᴬR_Bᵀ in A's axes (same
/// reference point). Trace, determinant and principal moments are invariant.
pub fn rotate_inertia(rot: &Matrix3<f64>, inertia_b: &Matrix3<f64>) -> Matrix3<f64> {
    rot * inertia_b * rot.transpose()
}

/// Which rule of a physical inertia tensor is broken
/// ([`check_physically_realisable`]). Rules are checked in the order listed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum InertiaViolation {
    /// The mass is not finite and > 0 (a physical body has positive mass).
    NonPositiveMass {
        /// The offending mass \[kg\].
        mass: f64,
    },
    /// An entry of the tensor is NaN or infinite.
    NonFinite,
    /// I ≠ Iᵀ: the largest |I_ij − I_ji| exceeds the tolerance.
    NotSymmetric {
        /// max |I_ij − I_ji| [kg·m²].
        asymmetry: f64,
    },
    /// A principal moment is negative (the tensor is not positive semi-definite).
    NotPositiveSemidefinite {
        /// The smallest eigenvalue [kg·m²].
        min_principal_moment: f64,
    },
    /// The principal moments break the triangle inequality I_a + I_b ≥ I_c
    /// (no mass distribution produces them).
    TriangleInequality {
        /// The principal moments sorted ascending (I_a ≤ I_b ≤ I_c), with
        /// I_a + I_b < I_c [kg·m²].
        principal_moments: [f64; 3],
    },
}

impl std::fmt::Display for InertiaViolation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            InertiaViolation::NonPositiveMass { mass } => write!(f, "mass {mass} kg must be > 0"),
            InertiaViolation::NonFinite => write!(f, "inertia tensor has a NaN or infinite entry"),
            InertiaViolation::NotSymmetric { asymmetry } => {
                write!(f, "inertia tensor is not symmetric (max |I_ij - I_ji| = {asymmetry:e})")
            }
            InertiaViolation::NotPositiveSemidefinite { min_principal_moment } => write!(
                f,
                "inertia tensor is not positive semi-definite (smallest principal moment {min_principal_moment:e} kg·m²)"
            ),
            InertiaViolation::TriangleInequality { principal_moments: [a, b, c] } => write!(
                f,
                "principal moments {a:e}, {b:e}, {c:e} kg·m² break the triangle inequality ({a:e} + {b:e} < {c:e})"
            ),
        }
    }
}

/// Principal moments of a symmetric tensor (its eigenvalues), sorted ascending
/// [kg·m²]. Only the lower triangle is read.
pub fn principal_moments(inertia: &Matrix3<f64>) -> [f64; 3] {
    let sym = symmetrised(inertia);
    let e = SymmetricEigen::new(sym).eigenvalues;
    let mut v = [e[0], e[1], e[2]];
    v.sort_by(|a, b| a.total_cmp(b));
    v
}

fn symmetrised(i: &Matrix3<f64>) -> Matrix3<f64> {
    (i + i.transpose()) * 0.5
}

/// Tolerance of [`check_physically_realisable`] relative to the tensor's scale
/// (its largest absolute entry).
pub const REALISABILITY_RELATIVE_TOLERANCE: f64 = 1e-9;

/// §6.1 checks that `mass` \[kg\] and `inertia` (about the centre of mass, any
/// axes) [kg·m²] describe a physical rigid body: mass > 0, finite entries,
/// symmetric, positive semi-definite, and principal moments satisfying the
/// triangle inequality. Each comparison allows
/// [`REALISABILITY_RELATIVE_TOLERANCE`] × (largest |entry|), so that a thin
/// rod (I_a ≈ 0, I_b = I_c) or a flat plate (I_a + I_b = I_c) passes. Returns
/// the first rule broken.
pub fn check_physically_realisable(mass: f64, inertia: &Matrix3<f64>) -> Result<(), InertiaViolation> {
    if !(mass.is_finite() && mass > 0.0) {
        return Err(InertiaViolation::NonPositiveMass { mass });
    }
    check_inertia_tensor(inertia)?;
    let tol = REALISABILITY_RELATIVE_TOLERANCE * inertia.amax();
    let p = principal_moments(inertia);
    if p[0] + p[1] < p[2] - tol {
        return Err(InertiaViolation::TriangleInequality { principal_moments: p });
    }
    Ok(())
}

/// §6.1 the rules the analytic library needs of an inertia tensor: finite,
/// symmetric and positive semi-definite (within
/// [`REALISABILITY_RELATIVE_TOLERANCE`] of its largest |entry|). No mass or
/// triangle-inequality rule, so lumped rotor inertias pass.
pub fn check_inertia_tensor(inertia: &Matrix3<f64>) -> Result<(), InertiaViolation> {
    if inertia.iter().any(|x| !x.is_finite()) {
        return Err(InertiaViolation::NonFinite);
    }
    let tol = REALISABILITY_RELATIVE_TOLERANCE * inertia.amax();
    let asymmetry = (inertia - inertia.transpose()).amax();
    if asymmetry > tol {
        return Err(InertiaViolation::NotSymmetric { asymmetry });
    }
    let p = principal_moments(inertia);
    if p[0] < -tol {
        return Err(InertiaViolation::NotPositiveSemidefinite { min_principal_moment: p[0] });
    }
    Ok(())
}

/// `true` when [`check_physically_realisable`] finds no broken rule.
pub fn is_physically_realisable(mass: f64, inertia: &Matrix3<f64>) -> bool {
    check_physically_realisable(mass, inertia).is_ok()
}

/// §6.2.1 Newton's equation of one rigid body: the net external force
/// f = m a_G \[N\] needed for the centre-of-mass acceleration `a_com` [m/s²]
/// (any inertial-frame axes; with gravity g the applied force is m (a_G − g)).
pub fn newton_force(mass: f64, a_com: &Vector3<f64>) -> Vector3<f64> {
    a_com * mass
}

/// §6.2.1 Euler's equation of one rigid body: the net external moment about
/// the centre of mass n = I ω̇ + ω × (I ω) [N·m], with `inertia_com` the
/// tensor about the COM [kg·m²], angular velocity `omega` [rad/s] and angular
/// acceleration `omega_dot` [rad/s²], all three expressed in the **same**
/// frame's axes (the base frame, with the tensor rotated into it by
/// [`rotate_inertia`], or the body frame; n comes out in those axes).
pub fn euler_moment(inertia_com: &Matrix3<f64>, omega: &Vector3<f64>, omega_dot: &Vector3<f64>) -> Vector3<f64> {
    inertia_com * omega_dot + omega.cross(&(inertia_com * omega))
}

/// §6.1 inertial parameters of one rigid link (SPEC "Conventions"): mass, centre
/// of mass in the link frame Σi, inertia tensor about the COM in Σi's axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidBodyInertia {
    /// Mass m \[kg\] (≥ 0; 0 for a massless link or a lumped rotor inertia).
    pub mass: f64,
    /// Centre of mass in the link frame Σi \[m\].
    pub com: Vector3<f64>,
    /// Inertia tensor about the centre of mass, Σi's axes [kg·m²] (symmetric PSD).
    pub inertia: Matrix3<f64>,
}

impl Default for RigidBodyInertia {
    /// A massless body: mass 0, COM at the origin, zero tensor.
    fn default() -> Self {
        RigidBodyInertia::zero()
    }
}

impl RigidBodyInertia {
    /// Checks the parameters as the analytic library needs them: mass finite and
    /// ≥ 0, COM finite, inertia finite, symmetric and positive semi-definite
    /// ([`check_inertia_tensor`]). The error names the offending field.
    pub fn new(mass: f64, com: Vector3<f64>, inertia: Matrix3<f64>) -> Result<Self, ModelError> {
        non_negative("mass", mass)?;
        for (name, x) in ["com.x", "com.y", "com.z"].iter().zip(com.iter()) {
            finite(name, *x)?;
        }
        if let Err(v) = check_inertia_tensor(&inertia) {
            let (value, rule) = match v {
                InertiaViolation::NotSymmetric { asymmetry } => (asymmetry, "inertia tensor must be symmetric"),
                InertiaViolation::NotPositiveSemidefinite { min_principal_moment } => {
                    (min_principal_moment, "inertia tensor must be positive semi-definite")
                }
                _ => (f64::NAN, "inertia tensor entries must be finite numbers"),
            };
            return Err(ModelError::InvalidParameter { name: "inertia".to_string(), value, rule });
        }
        Ok(RigidBodyInertia { mass, com, inertia })
    }

    /// The massless body (all zero).
    pub fn zero() -> Self {
        RigidBodyInertia { mass: 0.0, com: Vector3::zeros(), inertia: Matrix3::zeros() }
    }

    /// A point mass `mass` \[kg\] at `com` \[m\] (zero tensor about the COM).
    pub fn point_mass(mass: f64, com: Vector3<f64>) -> Self {
        RigidBodyInertia { mass, com, inertia: Matrix3::zeros() }
    }

    /// §6.1 a uniform thin rod of mass `mass` and length `length` lying along
    /// the link's x axis from the origin to (L, 0, 0): COM at (L/2, 0, 0),
    /// tensor diag(0, mL²/12, mL²/12).
    pub fn uniform_rod_x(mass: f64, length: f64) -> Self {
        let i = rod_inertia_centre(mass, length);
        RigidBodyInertia {
            mass,
            com: Vector3::new(0.5 * length, 0.0, 0.0),
            inertia: Matrix3::from_diagonal(&Vector3::new(0.0, i, i)),
        }
    }

    /// [`check_physically_realisable`] on this body (the simulation's rule).
    pub fn check_physically_realisable(&self) -> Result<(), InertiaViolation> {
        check_physically_realisable(self.mass, &self.inertia)
    }

    /// §6.1 the tensor about the link-frame point `point` \[m\], Σi's axes, by the
    /// parallel-axis theorem (r = com − point) [kg·m²].
    pub fn inertia_about(&self, point: &Vector3<f64>) -> Matrix3<f64> {
        parallel_axis(&self.inertia, self.mass, &(self.com - point))
    }

    /// §6.1 the same body described in another frame A: given ᴬR_i (`rot`) and
    /// the position of Σi's origin in A (`origin`), returns the body with COM
    /// and tensor in A.
    pub fn transformed(&self, rot: &Matrix3<f64>, origin: &Vector3<f64>) -> Self {
        RigidBodyInertia { mass: self.mass, com: rot * self.com + origin, inertia: rotate_inertia(rot, &self.inertia) }
    }

    /// §6.1 the composite body of two bodies described in the same frame: total
    /// mass, mass-weighted COM and the tensor about the new COM (parallel-axis
    /// theorem on each). Two massless bodies combine to a massless body at the
    /// origin with the sum of their tensors.
    pub fn combined(&self, other: &Self) -> Self {
        let mass = self.mass + other.mass;
        let com = if mass > 0.0 { (self.com * self.mass + other.com * other.mass) / mass } else { Vector3::zeros() };
        let inertia = self.inertia_about(&com) + other.inertia_about(&com);
        RigidBodyInertia { mass, com, inertia }
    }

    /// §6.3 kinetic energy ½ m |v_G|² + ½ ωᵀ I ω \[J\] for the COM velocity
    /// `v_com` [m/s] and angular velocity `omega` [rad/s], both in the axes of
    /// the frame the tensor is expressed in.
    pub fn kinetic_energy(&self, v_com: &Vector3<f64>, omega: &Vector3<f64>) -> f64 {
        0.5 * self.mass * v_com.norm_squared() + 0.5 * omega.dot(&(self.inertia * omega))
    }
}
