//! §6 the workspace of the chapter-6 algorithms of one chain [`Model`]
//! (Pinocchio's `Data`): [`DynamicsData`] holds the joint-frame constants
//! compiled from the model and the per-call buffers that recursive
//! Newton–Euler ([`super::rnea`]), the composite-rigid-body algorithm
//! ([`super::crba`]), the articulated-body algorithm ([`super::aba`]), the
//! Coriolis matrix ([`super::coriolis`]) and the potential energy
//! ([`crate::energy::potential_energy`]) share; the outward kinematic pass in reference-frame
//! coordinates that ABA and the Coriolis matrix start from
//! (`world_pass`; CRBA works in the joint frames, with its own constants);
//! and [`ExternalLoads`], what acts on the chain besides the joint torques. The algorithm files depend on this one, never on each other.
//!
//! # Frames
//! Each link i gets a *joint frame* F_i fixed to link i whose z axis is joint
//! i's axis (through its origin for a revolute joint); F_0 is the reference
//! frame (the model's base transform is folded into F_1's placement). The
//! placement of F_i in F_{i−1} is a constant transform C_i followed by the
//! joint motion Rz(q_i) or Tz(q_i); the link frame is Σ_i = F_i E_i with a
//! constant E_i (for modified DH, E_i = I and F_i = Σ_i; for standard DH,
//! F_i = Σ_{i−1} Rz(θ_i) Tz(d_i), the frame in which link i's joint turns).
//! The constants C_i, E_i and the inertial parameters in F_i are compiled once,
//! when the workspace is made ([`DynamicsData::new`]); a call then costs one
//! `sin_cos` and a few fixed-size 3×3 operations per joint, allocation-free.
//!
//! # External hand wrench (sign convention)
//! [`ExternalLoads::hand_wrench`] = `[f; n]` is the wrench that the
//! **environment applies to the hand**, at the hand frame origin, reference
//! axes (force in N, moment in N·m). It enters the last link with a minus sign,
//! so that at rest RNEA(q, 0, 0) − g(q) = −Jᵀ `[f; n]`. The wrench the hand
//! *exerts* is −`[f; n]`, and the static torque that produces it is
//! Jᵀ(−`[f; n]`), as in [`crate::statics::hand_wrench_torques`] (§5.2).


use nalgebra::{Matrix3, Vector3, Vector6};

use crate::chain::{JointKind, Model, Placement};
use crate::error::ModelError;
use crate::transforms::Transform;

/// Constant part C_i of the placement of F_i in F_{i−1}.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Place {
    /// DH form C = Tx(a) Rx(α) Rz(θ0) Tz(d0) (both DH conventions reduce to
    /// it); for a revolute joint θ = θ0 + q, for a prismatic one d = d0 + q
    /// (cos/sin θ0 precomputed).
    Dh { ca: f64, sa: f64, a: f64, theta0: f64, ct: f64, st: f64, d0: f64 },
    /// General rotation and translation of C (origin + axis placements, a base transform).
    General { rc: Matrix3<f64>, pc: Vector3<f64> },
}

/// Constants of link i compiled from the model (joint frame F_i).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct LinkConst {
    /// Prismatic joint (else revolute).
    pub(crate) prismatic: bool,
    /// C_i: F_i before the joint motion, in F_{i−1}.
    pub(crate) place: Place,
    /// Link mass \[kg\].
    pub(crate) mass: f64,
    /// Centre of mass in F_i \[m\].
    pub(crate) com: Vector3<f64>,
    /// Inertia about the COM, F_i axes [kg·m²].
    pub(crate) inertia_com: Matrix3<f64>,
    /// `inertia_com` is diagonal (principal axes along F_i): R I Rᵀ costs 9
    /// multiplications less.
    pub(crate) diagonal_inertia: bool,
}

impl LinkConst {
    /// Placement of F_i in F_{i−1} for joint variable q: (rotation, origin).
    #[inline(always)]
    pub(crate) fn relative(&self, q: f64) -> (Matrix3<f64>, Vector3<f64>) {
        match self.place {
            Place::Dh { ca, sa, a, theta0, ct, st, d0 } => {
                let ((s, c), d) = if self.prismatic { ((st, ct), d0 + q) } else { ((theta0 + q).sin_cos(), d0) };
                // Rx(α) Rz(θ), origin Tx(a) Rx(α) (0, 0, d).
                let r = Matrix3::new(c, -s, 0.0, ca * s, ca * c, -sa, sa * s, sa * c, ca);
                (r, Vector3::new(a, -sa * d, ca * d))
            }
            Place::General { rc, pc } => {
                if self.prismatic {
                    (rc, pc + rc.column(2) * q)
                } else {
                    let (s, c) = q.sin_cos();
                    let x = rc.column(0).into_owned();
                    let y = rc.column(1).into_owned();
                    let mut r = rc;
                    r.set_column(0, &(x * c + y * s));
                    r.set_column(1, &(y * c - x * s));
                    (r, pc)
                }
            }
        }
    }
}

/// RNEA per-link buffers (F_i axes).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct RneaLink {
    /// Rotation of F_i in F_{i−1}.
    pub(crate) r: Matrix3<f64>,
    /// Origin of F_i in F_{i−1} \[m\].
    pub(crate) p: Vector3<f64>,
    /// Inertial force F_i = m p̈_c \[N\].
    pub(crate) f: Vector3<f64>,
    /// Inertial moment about F_i's origin, N_i + c × F_i [N·m].
    pub(crate) n: Vector3<f64>,
}

/// World-frame per-link quantities (reference axes, about the reference
/// origin) shared by ABA, the Coriolis matrix and the potential energy.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct WorldLink {
    /// Rotation of F_i in the reference frame.
    pub(crate) rot: Matrix3<f64>,
    /// Origin of F_i in the reference frame \[m\].
    pub(crate) pos: Vector3<f64>,
    /// Motion subspace S_i, linear part (velocity of the body point at the reference origin per unit q̇).
    pub(crate) s_lin: Vector3<f64>,
    /// Motion subspace S_i, angular part.
    pub(crate) s_ang: Vector3<f64>,
    /// Mass \[kg\].
    pub(crate) mass: f64,
    /// First moment m c (c = COM in the reference frame) [kg·m].
    pub(crate) h: Vector3<f64>,
    /// Rotational inertia about the reference origin, reference axes [kg·m²].
    pub(crate) io: Matrix3<f64>,
}

/// Rx(α) of a [`Place::Dh`] placement, classified once when the workspace is
/// made so that CRBA turns spatial quantities by it with moves and signs: a
/// twist within 1e−15 of a multiple of π/2 (cos α = 6e−17 for α = π/2 in
/// floating point) is taken as exact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Twist {
    /// α = 0: no turn.
    Zero,
    /// α = ±π/2 (sin α = `sa` = ±1): (x, y, z) ↦ (x, −sa z, sa y).
    Quarter { sa: f64 },
    /// α = π: (x, y, z) ↦ (x, −y, −z).
    Half,
    /// Any other α.
    General { ca: f64, sa: f64 },
}

/// Link i's spatial inertia about the origin of F_i, F_i axes: mass, first
/// moment h = m c and rotational inertia about the origin, symmetric
/// (`[xx, yy, zz, xy, xz, yz]`). Also the composite inertia of links i…n in CRBA.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct BodyInertia {
    pub(crate) m: f64,
    pub(crate) h: [f64; 3],
    pub(crate) i: [f64; 6],
}

/// CRBA constants of link i (joint frame F_i), compiled with the workspace.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct CrbaConst {
    /// Prismatic joint (else revolute).
    pub(crate) prismatic: bool,
    /// Placement C_i of DH form (else general).
    pub(crate) dh: bool,
    /// DH form: Tx(a) and the twist Rx(α).
    pub(crate) a: f64,
    pub(crate) twist: Twist,
    /// Link i's own inertia in F_i.
    pub(crate) body: BodyInertia,
}

/// CRBA per-call placement of F_i in F_{i−1} for the current q_i: DH form
/// Tx(a) Rx(α) Rz(θ) Tz(d) as (cos θ, sin θ, d); general form as (r, p).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct CrbaStep {
    pub(crate) c: f64,
    pub(crate) s: f64,
    pub(crate) d: f64,
    pub(crate) r: Matrix3<f64>,
    pub(crate) p: Vector3<f64>,
}

/// A 6×6 symmetric spatial (articulated) inertia in blocks, `[lin; ang]` order:
/// force = `[A x_lin + B x_ang; Bᵀ x_lin + C x_ang]`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct SpatialInertia {
    pub(crate) a: Matrix3<f64>,
    pub(crate) b: Matrix3<f64>,
    pub(crate) c: Matrix3<f64>,
}

/// ABA per-link buffers (reference axes).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct AbaLink {
    pub(crate) c_lin: Vector3<f64>,
    pub(crate) c_ang: Vector3<f64>,
    pub(crate) ia: SpatialInertia,
    pub(crate) pa_lin: Vector3<f64>,
    pub(crate) pa_ang: Vector3<f64>,
    pub(crate) u_lin: Vector3<f64>,
    pub(crate) u_ang: Vector3<f64>,
    pub(crate) d_inv: f64,
    pub(crate) u: f64,
}

/// §6 workspace of the chapter-6 algorithms of one chain [`Model`]
/// (Pinocchio's `Data`): the joint-frame constants compiled from the model
/// (see the module doc) and every per-call buffer (fixed-size 3-vectors and
/// 3×3 matrices per link). Make it once with [`DynamicsData::new`] (or
/// [`super::Dynamics::make_data`]) **for the model you will call with**, then reuse
/// it: RNEA, CRBA, ABA and the Coriolis matrix allocate nothing. Entry checks
/// compare the degrees of freedom only, so do not share a workspace between
/// models of the same size.
#[derive(Debug, Clone, PartialEq)]
pub struct DynamicsData {
    pub(crate) links: Vec<LinkConst>,
    /// Hand frame Σe in F_n.
    pub(crate) hand_in_last: Transform,
    pub(crate) gravity: Vector3<f64>,
    pub(crate) rnea: Vec<RneaLink>,
    pub(crate) world: Vec<WorldLink>,
    pub(crate) aba: Vec<AbaLink>,
    /// CRBA constants and per-call placements.
    pub(crate) crba_const: Vec<CrbaConst>,
    pub(crate) crba_step: Vec<CrbaStep>,
    /// Zero joint vector (q̇ = 0 or q̈ = 0 inputs).
    pub(crate) zeros: Vec<f64>,
    /// Joint-space scratch vectors.
    pub(crate) scratch: Vec<f64>,
    pub(crate) scratch2: Vec<f64>,
    /// Coriolis-matrix scratch: spatial velocity and Ṡ per link.
    pub(crate) vel: Vec<Vector6<f64>>,
    pub(crate) sdot: Vec<Vector6<f64>>,
}

/// Rotation whose third column is the unit vector `k` (right-handed, exact for ±x, ±y, ±z).
fn frame_with_z(k: &Vector3<f64>) -> Matrix3<f64> {
    let a = if k.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
    let u = (a - k * a.dot(k)).normalize();
    let w = k.cross(&u);
    Matrix3::from_columns(&[u, w, *k])
}

/// CRBA constants of one link: the twist class of a DH placement and the
/// link's spatial inertia about the origin of F_i,
/// I_O = I_c + m (|c|² 1 − c cᵀ).
fn crba_const(lc: &LinkConst) -> CrbaConst {
    const EPS: f64 = 1e-15;
    let (dh, a, twist) = match lc.place {
        Place::Dh { ca, sa, a, .. } => {
            let twist = if sa.abs() <= EPS {
                if ca > 0.0 { Twist::Zero } else { Twist::Half }
            } else if ca.abs() <= EPS {
                Twist::Quarter { sa: sa.signum() }
            } else {
                Twist::General { ca, sa }
            };
            (true, a, twist)
        }
        Place::General { .. } => (false, 0.0, Twist::Zero),
    };
    let (m, c, ic) = (lc.mass, lc.com, lc.inertia_com);
    let cc = c.norm_squared();
    let body = BodyInertia {
        m,
        h: [m * c.x, m * c.y, m * c.z],
        i: [
            ic[(0, 0)] + m * (cc - c.x * c.x),
            ic[(1, 1)] + m * (cc - c.y * c.y),
            ic[(2, 2)] + m * (cc - c.z * c.z),
            ic[(0, 1)] - m * c.x * c.y,
            ic[(0, 2)] - m * c.x * c.z,
            ic[(1, 2)] - m * c.y * c.z,
        ],
    };
    CrbaConst { prismatic: lc.prismatic, dh, a, twist, body }
}

impl DynamicsData {
    /// Compiles the joint-frame constants of `model` and sizes every buffer.
    pub fn new(model: &Model) -> Self {
        let n = model.dof();
        let mut links = Vec::with_capacity(n);
        // E_{i−1}: link frame Σ_{i−1} in F_{i−1}; for i = 1 the base (Σ0 in the
        // reference frame). `e_dh` = Some((a, α)) when E_{i−1} = Tx(a) Rx(α).
        let mut e_prev = *model.base();
        let mut e_dh = (e_prev == Transform::identity()).then_some((0.0, 0.0));
        for joint in model.joints() {
            let prismatic = joint.kind == JointKind::Prismatic;
            let off = joint.offset;
            let (t0, d0) = if prismatic { (0.0, off) } else { (off, 0.0) };
            // B: F_i (before the joint motion) in Σ_{i−1}; E: Σ_i in F_i;
            // `b_dh` = Some((α, a, θ0, d0)) when B = Rx(α) Tx(a) Rz(θ0) Tz(d0).
            let (b, b_dh, e, next_e_dh) = match joint.placement {
                Placement::StandardDh { a, alpha, d, theta } => (
                    Transform::rz(theta + t0) * Transform::tz(d + d0),
                    Some((0.0, 0.0, theta + t0, d + d0)),
                    Transform::tx(a) * Transform::rx(alpha),
                    Some((a, alpha)),
                ),
                Placement::ModifiedDh { a, alpha, d, theta } => (
                    Transform::rx(alpha) * Transform::tx(a) * Transform::rz(theta + t0) * Transform::tz(d + d0),
                    Some((alpha, a, theta + t0, d + d0)),
                    Transform::identity(),
                    Some((0.0, 0.0)),
                ),
                Placement::Origin { origin, axis } => {
                    let q = frame_with_z(&axis.into_inner());
                    let motion = if prismatic { Transform::tz(off) } else { Transform::rz(off) };
                    (origin * Transform::rotation(q) * motion, None, Transform::rotation(q.transpose()), None)
                }
            };
            let place = match (e_dh, b_dh) {
                // Tx(a1) Rx(α1) Rx(α2) Tx(a2) Rz Tz = Tx(a1 + a2) Rx(α1 + α2) Rz Tz.
                (Some((a1, al1)), Some((al2, a2, theta0, d0))) => {
                    let (sa, ca) = (al1 + al2).sin_cos();
                    let (st, ct) = theta0.sin_cos();
                    Place::Dh { ca, sa, a: a1 + a2, theta0, ct, st, d0 }
                }
                _ => {
                    let c = e_prev * b;
                    Place::General { rc: c.rot, pc: c.pos }
                }
            };
            let inertial = &joint.inertial;
            let mut inertia_com = e.rot * inertial.inertia * e.rot.transpose();
            // Off-diagonal entries at rounding level (a diagonal tensor turned
            // by α = ±π/2, cos α ≈ 6e-17) are zeros: principal axes along F_i.
            let scale = inertia_com.diagonal().amax();
            let diagonal_inertia = (0..3).all(|r| (0..3).all(|c| r == c || inertia_com[(r, c)].abs() <= 1e-15 * scale));
            if diagonal_inertia {
                inertia_com = Matrix3::from_diagonal(&inertia_com.diagonal());
            }
            links.push(LinkConst { prismatic, place, mass: inertial.mass, com: e.transform_point(&inertial.com), inertia_com, diagonal_inertia });
            e_prev = e;
            e_dh = next_e_dh;
        }
        let crba_const = links.iter().map(crba_const).collect();
        DynamicsData {
            links,
            hand_in_last: e_prev * *model.tool(),
            gravity: *model.gravity(),
            rnea: vec![RneaLink::default(); n],
            world: vec![WorldLink::default(); n],
            aba: vec![AbaLink::default(); n],
            crba_const,
            crba_step: vec![CrbaStep::default(); n],
            zeros: vec![0.0; n],
            scratch: vec![0.0; n],
            scratch2: vec![0.0; n],
            vel: vec![Vector6::zeros(); n],
            sdot: vec![Vector6::zeros(); n],
        }
    }

    /// Number of joints n this workspace was made for.
    pub fn dof(&self) -> usize {
        self.links.len()
    }

    /// Entry check: workspace and every joint vector have the model's n entries.
    pub(crate) fn check(&self, model: &Model, vectors: &[(&'static str, usize)]) -> Result<(), ModelError> {
        let n = model.dof();
        if self.dof() != n {
            return Err(ModelError::WrongLength { what: "dynamics data (make it with DynamicsData::new(model))", got: self.dof(), expected: n });
        }
        for &(what, got) in vectors {
            if got != n {
                return Err(ModelError::WrongLength { what, got, expected: n });
            }
        }
        Ok(())
    }

    /// Outward kinematics in the reference frame: pose of every F_i, motion
    /// subspaces S_i and the spatial inertia of every link about the
    /// reference origin (`self.world`).
    #[inline]
    pub(crate) fn world_pass(&mut self, q: &[f64]) {
        let mut rot = Matrix3::identity();
        let mut pos = Vector3::zeros();
        for ((lc, wl), &qi) in self.links.iter().zip(self.world.iter_mut()).zip(q) {
            match lc.place {
                Place::Dh { ca, sa, a, theta0, ct, st, d0 } => {
                    // rot ← rot Rx(α) Rz(θ), pos ← pos + rot Tx(a) Rx(α) (0, 0, d),
                    // column by column (x, y, z the columns of the old rot).
                    let ((s, c), d) = if lc.prismatic { ((st, ct), d0 + qi) } else { ((theta0 + qi).sin_cos(), d0) };
                    let x = rot.column(0).into_owned();
                    let y = rot.column(1).into_owned();
                    let z = rot.column(2).into_owned();
                    let w = y * ca + z * sa;
                    let z_new = z * ca - y * sa;
                    pos += x * a + z_new * d;
                    rot = Matrix3::from_columns(&[x * c + w * s, w * c - x * s, z_new]);
                }
                Place::General { .. } => {
                    let (r, p) = lc.relative(qi);
                    pos += rot * p;
                    rot *= r;
                }
            }
            let z = rot.column(2).into_owned();
            if lc.prismatic {
                wl.s_lin = z;
                wl.s_ang = Vector3::zeros();
            } else {
                wl.s_lin = pos.cross(&z);
                wl.s_ang = z;
            }
            let c = rot * lc.com + pos;
            let m = lc.mass;
            let h = c * m;
            // I_O = R I_c Rᵀ + m (|c|² 1 − c cᵀ), symmetric: 6 entries.
            let t = if lc.diagonal_inertia {
                let i = &lc.inertia_com;
                Matrix3::from_columns(&[rot.column(0) * i[(0, 0)], rot.column(1) * i[(1, 1)], rot.column(2) * i[(2, 2)]])
            } else {
                rot * lc.inertia_com
            };
            let row = |a: usize, b: usize| {
                t[(a, 0)] * rot[(b, 0)] + t[(a, 1)] * rot[(b, 1)] + t[(a, 2)] * rot[(b, 2)]
            };
            let cc = h.dot(&c);
            let xx = row(0, 0) + cc - h.x * c.x;
            let yy = row(1, 1) + cc - h.y * c.y;
            let zz = row(2, 2) + cc - h.z * c.z;
            let xy = row(0, 1) - h.x * c.y;
            let xz = row(0, 2) - h.x * c.z;
            let yz = row(1, 2) - h.y * c.z;
            wl.rot = rot;
            wl.pos = pos;
            wl.mass = m;
            wl.h = h;
            wl.io = Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz);
        }
    }

    /// Hand frame Σe in the reference frame from the world pass (call `world_pass` first).
    pub(crate) fn hand_from_world(&self) -> Transform {
        let last = self.world.last().expect("at least one joint");
        Transform::new(last.rot, last.pos) * self.hand_in_last
    }
}

/// What acts on the chain besides the joint torques (§6.4): gravity, the
/// acceleration of the base and a wrench on the hand. Used by
/// [`super::rnea::rnea_with`] and [`super::aba::aba_with`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExternalLoads {
    /// Gravitational acceleration, reference axes [m/s²] (the model's by default).
    pub gravity: Vector3<f64>,
    /// Acceleration of the base (the reference frame, at rest at this instant)
    /// `[a; α]`: linear acceleration of its origin [m/s²] and angular
    /// acceleration [rad/s²], reference axes. Zero for a fixed base.
    pub base_acceleration: Vector6<f64>,
    /// Wrench `[f; n]` the environment applies to the hand, at the hand frame
    /// origin, reference axes `[N; N·m]` (see the module doc for the sign).
    pub hand_wrench: Vector6<f64>,
}

impl ExternalLoads {
    /// The model's gravity, fixed base, no hand wrench.
    pub fn of(model: &Model) -> Self {
        ExternalLoads { gravity: *model.gravity(), base_acceleration: Vector6::zeros(), hand_wrench: Vector6::zeros() }
    }

    /// Nothing at all: no gravity, fixed base, no hand wrench.
    pub fn none() -> Self {
        ExternalLoads { gravity: Vector3::zeros(), base_acceleration: Vector6::zeros(), hand_wrench: Vector6::zeros() }
    }

    /// Sets the hand wrench `[f; n]` applied **to** the hand (hand origin, reference axes) `[N; N·m]`.
    pub fn with_hand_wrench(mut self, wrench: Vector6<f64>) -> Self {
        self.hand_wrench = wrench;
        self
    }

    /// Sets the base acceleration `[a; α]` (reference axes) `[m/s²; rad/s²]`.
    pub fn with_base_acceleration(mut self, acceleration: Vector6<f64>) -> Self {
        self.base_acceleration = acceleration;
        self
    }

    /// Sets gravity (reference axes) [m/s²].
    pub fn with_gravity(mut self, gravity: Vector3<f64>) -> Self {
        self.gravity = gravity;
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chain::builtins::{panda, puma560};
    use crate::kinematics::fk_all;

    /// Σ_i = F_i E_i must equal the chain's own forward kinematics.
    #[test]
    fn joint_frames_reproduce_chain_fk() {
        for model in [puma560(), panda()] {
            let q: Vec<f64> = (0..model.dof()).map(|i| 0.3 + 0.4 * i as f64).collect();
            let mut data = DynamicsData::new(&model);
            data.world_pass(&q);
            let mut kin = model.create_data();
            fk_all(&model, &mut kin, &q).unwrap();
            let hand = data.hand_from_world();
            assert!(hand.max_abs_diff(&kin.hand) < 1e-13, "{}", model.name());
            for i in 0..model.dof() {
                // joint axis of F_i is z_i = joint axis i of the chain
                let z = data.world[i].rot.column(2).into_owned();
                assert!((z - kin.joint_axes[i]).norm() < 1e-13, "{} axis {i}", model.name());
            }
        }
    }
}

