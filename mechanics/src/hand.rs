//! §7.2 multi-fingered hand: a planar two-finger hand (two RR fingers) holding
//! a rigid disk — contact points and normals, grasp matrix G, hand Jacobian,
//! friction cones, internal (squeezing) force in null(G), and a grasp-force
//! solver.
//!
//! # Conventions
//! Everything in the x–y plane of Σ0 (the hand's base frame). Contact k (k = 0, 1)
//! is a point contact with Coulomb friction at cₖ with unit normal nₖ pointing
//! **into** the object and tangent tₖ = e_z × nₖ. The contact force fₖ \[N\] is the
//! force finger k applies on the object, fₖ = f_nₖ nₖ + f_tₖ tₖ, stacked as
//! f = [f₀ₓ, f₀ᵧ, f₁ₓ, f₁ᵧ] (Σ0 axes). The object wrench they produce about the
//! object centre o is G f with G = [I₂ I₂; (c₀ − o)×· (c₁ − o)×·] (3 × 4, rows
//! [fₓ, f_y, n_z]). Equilibrium with an external wrench w_ext (gravity included,
//! see [`TwoFingerHand::gravity_wrench`]) on the object: G f + w_ext = 0.
//!
//! # Friction cone and solver
//! Planar cone: |f_tₖ| ≤ μ f_nₖ — exactly two linear inequalities, so the solver
//! problem is a QP with polyhedral cones: minimise ½ Σ (f_n² + f_t²) subject to
//! G f = −w_ext, f_min ≤ f_nₖ ≤ f_max, |f_tₖ| ≤ μ f_nₖ. It is solved by
//! `clarabel` (an interior-point conic solver; the same call takes the
//! second-order cones of a spatial hand). f_min is the minimum squeeze margin,
//! f_max the fingers' strength; a wrench outside the set they allow is reported
//! as [`HandError::Infeasible`].
//!
//! With two contacts null(G) is one-dimensional (the internal force e), so the
//! same problem also has an exact, allocation-free solution:
//! [`TwoFingerHand::grasp_forces_exact`] writes every balancing f as
//! f_p + λ e and clamps λ to the interval the cones allow — the per-tick solver
//! of a grasp controller (`sim::hand`). [`TwoFingerHand::grasp_forces_best_effort`]
//! gives the forces a hand applies when that interval is empty.
//!
//! # Round fingertips
//! A physical fingertip is a ball of radius ρ centred at the finger's FK point.
//! [`TwoFingerHand::grasp_from_tips`] builds the grasp from measured tip centres
//! (normal from tip centre to object centre, contact on the rim), and
//! [`RrFinger::jacobian_at`] maps a contact force at the off-tip contact point
//! to joint torques.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::{Matrix2, Matrix3x4, Matrix4, Vector2, Vector3, Vector4};
use thiserror::Error;

use crate::conventions::STANDARD_GRAVITY;
use crate::error::{non_negative, positive, ModelError};
use crate::parallel::Branch;

/// One planar RR finger: base in Σ0 and two link lengths (§7.2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RrFinger {
    /// Base joint position in Σ0 \[m\].
    pub base: Vector2<f64>,
    /// Proximal link length \[m\].
    pub l1: f64,
    /// Distal link length (to the fingertip) \[m\].
    pub l2: f64,
}

impl RrFinger {
    /// Fingertip position in Σ0 \[m\] for joint angles q = (q1 absolute from x, q2 relative) \[rad\].
    pub fn fk(&self, q: &[f64; 2]) -> Vector2<f64> {
        let (s1, c1) = q[0].sin_cos();
        let (s12, c12) = (q[0] + q[1]).sin_cos();
        self.base + Vector2::new(self.l1 * c1 + self.l2 * c12, self.l1 * s1 + self.l2 * s12)
    }
    /// Fingertip Jacobian (2 × 2, §4): ṗ = J q̇.
    pub fn jacobian(&self, q: &[f64; 2]) -> Matrix2<f64> {
        let (s1, c1) = q[0].sin_cos();
        let (s12, c12) = (q[0] + q[1]).sin_cos();
        Matrix2::new(-self.l1 * s1 - self.l2 * s12, -self.l2 * s12, self.l1 * c1 + self.l2 * c12, self.l2 * c12)
    }
    /// Elbow (joint 2) position in Σ0 \[m\] for joint angles q \[rad\].
    pub fn elbow(&self, q: &[f64; 2]) -> Vector2<f64> {
        self.base + self.l1 * Vector2::new(q[0].cos(), q[0].sin())
    }
    /// Jacobian (2 × 2, §4/§5) of a point `p` (Σ0 \[m\]) fixed on the distal link:
    /// ṗ = J q̇, and a force f applied at p needs the joint torques τ = Jᵀ f.
    /// Column j is e_z × (p − joint j). At p = [`Self::fk`] it equals [`Self::jacobian`];
    /// with a round fingertip the contact point sits off the link tip and this is
    /// the Jacobian the contact force maps through.
    pub fn jacobian_at(&self, q: &[f64; 2], p: &Vector2<f64>) -> Matrix2<f64> {
        let r1 = p - self.base;
        let r2 = p - self.elbow(q);
        Matrix2::new(-r1.y, -r2.y, r1.x, r2.x)
    }
    /// Closed-form IK (§3) of the fingertip to `tip`, elbow on the given side of
    /// base → tip. `None` when out of reach.
    pub fn ik(&self, tip: &Vector2<f64>, branch: Branch) -> Option<[f64; 2]> {
        let d = tip - self.base;
        let dn = d.norm();
        let k = (dn * dn + self.l1 * self.l1 - self.l2 * self.l2) / (2.0 * self.l1 * dn);
        if k.is_nan() || k.abs() > 1.0 {
            return None;
        }
        let q1 = d.y.atan2(d.x) + branch.sign() * k.acos();
        let e = self.base + self.l1 * Vector2::new(q1.cos(), q1.sin());
        let r = tip - e;
        Some([q1, r.y.atan2(r.x) - q1])
    }
}

/// A rigid disk object (§7.2): radius \[m\], mass \[kg\], inertia about its centre [kg·m²].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiskObject {
    /// Radius \[m\].
    pub radius: f64,
    /// Mass \[kg\].
    pub mass: f64,
    /// Inertia about the centre, around z [kg·m²].
    pub inertia: f64,
}

/// The planar two-finger hand and its object (§7.2): immutable model. Build with
/// [`two_finger_hand`] and adjust fields (all public, SI units).
#[derive(Debug, Clone, PartialEq)]
pub struct TwoFingerHand {
    /// Finger 0 (left) and finger 1 (right).
    pub fingers: [RrFinger; 2],
    /// Coulomb friction coefficient μ at both contacts.
    pub mu: f64,
    /// Minimum normal force (squeeze margin) f_min \[N\].
    pub min_normal_force: f64,
    /// Maximum normal force per finger f_max \[N\] (`f64::INFINITY` for none).
    pub max_normal_force: f64,
    /// The grasped object.
    pub object: DiskObject,
    /// Gravity in the plane [m/s²] (vertical plane: (0, −9.81)).
    pub gravity: Vector2<f64>,
}

/// Builtin `two_finger_hand` (SPEC reference mechanisms): finger bases at
/// (∓0.05, 0) m, link lengths 0.08 m and 0.06 m; μ = 0.8, f_min = 1 N,
/// f_max = 20 N; object a disk of radius 0.03 m, 0.1 kg, I = m r²/2; vertical
/// plane (gravity (0, −9.81)). The nominal grasp is [`HAND_NOMINAL_CENTRE`]
/// with antipodal contacts at 180° (finger 0) and 0° (finger 1).
pub fn two_finger_hand() -> TwoFingerHand {
    let r = 0.03;
    let m = 0.1;
    TwoFingerHand {
        fingers: [
            RrFinger { base: Vector2::new(-0.05, 0.0), l1: 0.08, l2: 0.06 },
            RrFinger { base: Vector2::new(0.05, 0.0), l1: 0.08, l2: 0.06 },
        ],
        mu: 0.8,
        min_normal_force: 1.0,
        max_normal_force: 20.0,
        object: DiskObject { radius: r, mass: m, inertia: 0.5 * m * r * r },
        gravity: Vector2::new(0.0, -STANDARD_GRAVITY),
    }
}

/// Object centre \[m\] of the builtin nominal grasp.
pub const HAND_NOMINAL_CENTRE: [f64; 2] = [0.0, 0.10];

/// A contact (§7.2): point in Σ0 \[m\] and unit normal into the object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// Contact point in Σ0 \[m\].
    pub point: Vector2<f64>,
    /// Unit normal, pointing into the object.
    pub normal: Vector2<f64>,
}

impl Contact {
    /// Tangent t = e_z × n.
    pub fn tangent(&self) -> Vector2<f64> {
        Vector2::new(-self.normal.y, self.normal.x)
    }
}

/// One grasp configuration: object centre, both contacts and the finger joint
/// angles that put the fingertips on them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grasp {
    /// Object centre o in Σ0 \[m\] (wrench reference point).
    pub object_centre: Vector2<f64>,
    /// Contacts of finger 0 and finger 1.
    pub contacts: [Contact; 2],
    /// Finger joint angles [[q1, q2] finger 0, [q1, q2] finger 1] \[rad\].
    pub finger_q: [[f64; 2]; 2],
}

/// Errors of the hand model.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum HandError {
    /// A fingertip cannot reach its contact point.
    #[error("finger {finger} cannot reach contact point ({x:.4}, {y:.4}) m")]
    Unreachable {
        /// Finger index.
        finger: usize,
        /// Contact x \[m\].
        x: f64,
        /// Contact y \[m\].
        y: f64,
    },
    /// No contact forces inside the friction cones (with f_min ≤ f_n ≤ f_max) resist the wrench.
    #[error("external wrench (fx = {:.4} N, fy = {:.4} N, n = {:.4} N·m) cannot be resisted inside the friction cones (μ = {mu}, f_n in [{f_min}, {f_max}] N): {status}", wrench[0], wrench[1], wrench[2])]
    Infeasible {
        /// The external wrench on the object [N, N, N·m].
        wrench: [f64; 3],
        /// Friction coefficient.
        mu: f64,
        /// Squeeze margin \[N\].
        f_min: f64,
        /// Finger strength \[N\].
        f_max: f64,
        /// Solver verdict.
        status: String,
    },
    /// The solver failed for a numerical reason.
    #[error("grasp-force solver failed: {0}")]
    Solver(String),
    /// Invalid parameters.
    #[error(transparent)]
    Model(#[from] ModelError),
}

/// Result of the grasp-force solver (§7.2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GraspForces {
    /// Contact forces f = [f₀ₓ, f₀ᵧ, f₁ₓ, f₁ᵧ] on the object, Σ0 axes \[N\].
    pub forces: Vector4<f64>,
    /// Normal components f_nₖ \[N\].
    pub normal: [f64; 2],
    /// Tangential components f_tₖ along tₖ \[N\].
    pub tangential: [f64; 2],
    /// Component of f along the unit internal-force direction of [`TwoFingerHand::internal_force`] \[N\].
    pub internal: f64,
    /// Finger joint torques τ = J_hᵀ f [N·m] (finger 0 q1, q2, finger 1 q1, q2).
    pub torques: Vector4<f64>,
}

impl TwoFingerHand {
    /// Checks the parameters (positive lengths, μ ≥ 0, 0 ≤ f_min ≤ f_max, positive object).
    pub fn validate(&self) -> Result<(), ModelError> {
        for f in &self.fingers {
            positive("finger l1", f.l1)?;
            positive("finger l2", f.l2)?;
        }
        non_negative("mu", self.mu)?;
        non_negative("min normal force", self.min_normal_force)?;
        if self.max_normal_force.is_nan() || self.max_normal_force < self.min_normal_force {
            return Err(ModelError::InvalidParameter {
                name: "max normal force".into(),
                value: self.max_normal_force,
                rule: "must be >= min normal force",
            });
        }
        positive("object radius", self.object.radius)?;
        positive("object mass", self.object.mass)?;
        positive("object inertia", self.object.inertia)
    }

    /// Wrench of gravity on the object about its centre: (m g, 0) [N, N, N·m].
    pub fn gravity_wrench(&self) -> Vector3<f64> {
        let f = self.object.mass * self.gravity;
        Vector3::new(f.x, f.y, 0.0)
    }

    /// A grasp of the disk centred at `centre` \[m\], finger k touching it at polar
    /// angle `angles[k]` \[rad\] on its rim (normal towards the centre), elbows on
    /// `elbows[k]`. Errors if a fingertip is out of reach.
    pub fn grasp_disk(&self, centre: Vector2<f64>, angles: [f64; 2], elbows: [Branch; 2]) -> Result<Grasp, HandError> {
        let mut contacts = [Contact { point: centre, normal: Vector2::x() }; 2];
        let mut finger_q = [[0.0; 2]; 2];
        for k in 0..2 {
            let dir = Vector2::new(angles[k].cos(), angles[k].sin());
            let point = centre + self.object.radius * dir;
            contacts[k] = Contact { point, normal: -dir };
            finger_q[k] = self.fingers[k].ik(&point, elbows[k]).ok_or(HandError::Unreachable { finger: k, x: point.x, y: point.y })?;
        }
        Ok(Grasp { object_centre: centre, contacts, finger_q })
    }

    /// The builtin nominal grasp: centre [`HAND_NOMINAL_CENTRE`], antipodal contacts
    /// at 180° and 0°, both elbows outside the grasp (finger 0 [`Branch::Plus`], on
    /// the left of base → tip; finger 1 [`Branch::Minus`], on the right).
    pub fn nominal_grasp(&self) -> Result<Grasp, HandError> {
        self.grasp_disk(
            Vector2::new(HAND_NOMINAL_CENTRE[0], HAND_NOMINAL_CENTRE[1]),
            [std::f64::consts::PI, 0.0],
            [Branch::Plus, Branch::Minus],
        )
    }

    /// §7.2 grasp matrix G (3 × 4): object wrench about the centre = G f.
    pub fn grasp_matrix(&self, grasp: &Grasp) -> Matrix3x4<f64> {
        let mut g = Matrix3x4::zeros();
        for k in 0..2 {
            let r = grasp.contacts[k].point - grasp.object_centre;
            g[(0, 2 * k)] = 1.0;
            g[(1, 2 * k + 1)] = 1.0;
            g[(2, 2 * k)] = -r.y;
            g[(2, 2 * k + 1)] = r.x;
        }
        g
    }

    /// §7.2 hand Jacobian J_h (4 × 4, block diagonal): fingertip velocities
    /// [ṗ₀; ṗ₁] = J_h [q̇₀; q̇₁]. Finger torques that apply f: τ = J_hᵀ f.
    pub fn hand_jacobian(&self, grasp: &Grasp) -> Matrix4<f64> {
        let mut j = Matrix4::zeros();
        for k in 0..2 {
            j.fixed_view_mut::<2, 2>(2 * k, 2 * k).copy_from(&self.fingers[k].jacobian(&grasp.finger_q[k]));
        }
        j
    }

    /// §7.2 internal (squeezing) force: unit basis of null(G) — equal and opposite
    /// forces along the line c₀ → c₁, oriented so that the fingers press inward
    /// (f₀ towards c₁). A squeeze λ adds λ times this vector to f without changing G f.
    pub fn internal_force(&self, grasp: &Grasp) -> Vector4<f64> {
        let d = (grasp.contacts[1].point - grasp.contacts[0].point).normalize();
        Vector4::new(d.x, d.y, -d.x, -d.y) / std::f64::consts::SQRT_2
    }

    /// True when f lies in every friction cone (|f_t| ≤ μ f_n + tol, f_n ≥ −tol).
    pub fn in_cones(&self, grasp: &Grasp, f: &Vector4<f64>, tol: f64) -> bool {
        (0..2).all(|k| {
            let fk = Vector2::new(f[2 * k], f[2 * k + 1]);
            let fnk = fk.dot(&grasp.contacts[k].normal);
            let ftk = fk.dot(&grasp.contacts[k].tangent());
            fnk >= -tol && ftk.abs() <= self.mu * fnk + tol
        })
    }

    /// §7.2 grasp-force solver: the minimum-norm contact forces that balance the
    /// external wrench `w_ext` on the object (G f = −w_ext) with every force in its
    /// friction cone and f_min ≤ f_n ≤ f_max (module doc), by `clarabel`.
    pub fn grasp_forces(&self, grasp: &Grasp, w_ext: &Vector3<f64>) -> Result<GraspForces, HandError> {
        self.validate()?;
        // Variables x = [f_n0, f_t0, f_n1, f_t1]; f = E x with E = blockdiag([n t]).
        let e = Self::contact_bases(grasp);
        let gl = self.grasp_matrix(grasp) * e;
        // A x + s = b: 3 equality rows (zero cone), then inequality rows (s ≥ 0).
        let mu = self.mu;
        let bounded = self.max_normal_force.is_finite();
        let mut rows: Vec<[f64; 4]> = Vec::with_capacity(11);
        let mut b: Vec<f64> = Vec::with_capacity(11);
        for i in 0..3 {
            rows.push([gl[(i, 0)], gl[(i, 1)], gl[(i, 2)], gl[(i, 3)]]);
            b.push(-w_ext[i]);
        }
        for k in 0..2 {
            let (n, t) = (2 * k, 2 * k + 1);
            let mut r = [0.0; 4];
            r[n] = -1.0;
            rows.push(r);
            b.push(-self.min_normal_force);
            if bounded {
                let mut r = [0.0; 4];
                r[n] = 1.0;
                rows.push(r);
                b.push(self.max_normal_force);
            }
            let mut r = [0.0; 4];
            r[n] = -mu;
            r[t] = 1.0;
            rows.push(r);
            b.push(0.0);
            let mut r = [0.0; 4];
            r[n] = -mu;
            r[t] = -1.0;
            rows.push(r);
            b.push(0.0);
        }
        let a = CscMatrix::from(&rows);
        let p = CscMatrix::identity(4);
        let q = [0.0; 4];
        let cones = [SupportedConeT::ZeroConeT(3), SupportedConeT::NonnegativeConeT(rows.len() - 3)];
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .presolve_enable(false)
            .build()
            .map_err(|e| HandError::Solver(e.to_string()))?;
        let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings).map_err(|e| HandError::Solver(e.to_string()))?;
        solver.solve();
        let status = solver.solution.status;
        match status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {}
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                return Err(HandError::Infeasible {
                    wrench: [w_ext[0], w_ext[1], w_ext[2]],
                    mu,
                    f_min: self.min_normal_force,
                    f_max: self.max_normal_force,
                    status: format!("{status:?} (no force in the cones balances it)"),
                })
            }
            other => return Err(HandError::Solver(format!("{other:?}"))),
        }
        let x = Vector4::from_column_slice(&solver.solution.x);
        let forces = e * x;
        let torques = self.hand_jacobian(grasp).transpose() * forces;
        Ok(GraspForces {
            forces,
            normal: [x[0], x[2]],
            tangential: [x[1], x[3]],
            internal: forces.dot(&self.internal_force(grasp)),
            torques,
        })
    }

    /// A grasp of the disk centred at `centre` \[m\] read from the centres `tips`
    /// \[m\] of round fingertips (`tips[k]` = [`RrFinger::fk`] of `finger_q[k]`):
    /// normal nₖ = (centre − tipₖ)/|centre − tipₖ| (into the object), contact point
    /// cₖ = centre − r nₖ on the rim (r = object radius; a touching fingertip of
    /// radius ρ has its centre at cₖ − ρ nₖ). The grasp a controller sees when it
    /// measures the object and its fingers.
    pub fn grasp_from_tips(&self, centre: Vector2<f64>, tips: &[Vector2<f64>; 2], finger_q: [[f64; 2]; 2]) -> Grasp {
        let contact = |k: usize| {
            let d = centre - tips[k];
            let n = d / d.norm();
            Contact { point: centre - self.object.radius * n, normal: n }
        };
        Grasp { object_centre: centre, contacts: [contact(0), contact(1)], finger_q }
    }

    /// §5 finger joint torques that apply the contact forces f (on the object,
    /// [`GraspForces::forces`] layout) at the grasp's contact points:
    /// τₖ = Jₖ(cₖ)ᵀ fₖ with [`RrFinger::jacobian_at`] — the contact points need not be
    /// the FK points (round fingertips). Order: finger 0 q1, q2, finger 1 q1, q2 [N·m].
    pub fn contact_torques(&self, grasp: &Grasp, f: &Vector4<f64>) -> Vector4<f64> {
        let mut tau = Vector4::zeros();
        for k in 0..2 {
            let j = self.fingers[k].jacobian_at(&grasp.finger_q[k], &grasp.contacts[k].point);
            let t = j.transpose() * Vector2::new(f[2 * k], f[2 * k + 1]);
            tau[2 * k] = t.x;
            tau[2 * k + 1] = t.y;
        }
        tau
    }

    /// Contact bases E = blockdiag([n₀ t₀], [n₁ t₁]) (f = E x, x = [f_n0, f_t0, f_n1, f_t1]).
    fn contact_bases(grasp: &Grasp) -> Matrix4<f64> {
        let mut e = Matrix4::zeros();
        for k in 0..2 {
            let c = &grasp.contacts[k];
            let t = c.tangent();
            e[(2 * k, 2 * k)] = c.normal.x;
            e[(2 * k + 1, 2 * k)] = c.normal.y;
            e[(2 * k, 2 * k + 1)] = t.x;
            e[(2 * k + 1, 2 * k + 1)] = t.y;
        }
        e
    }

    /// The solver problem of [`Self::grasp_forces`] reduced to its one free
    /// parameter: every f with G f = −w_ext is f = f_p + λ e, f_p the minimum-norm
    /// solution (f_p ⊥ e), e the unit internal force ([`Self::internal_force`]),
    /// λ the internal (squeezing) force \[N\]. Returns (f_p, e, λ_lo, λ_hi): the
    /// cones and normal bounds hold exactly for λ ∈ [λ_lo, λ_hi] (empty when
    /// λ_lo > λ_hi). Allocation-free. Errors if G has rank < 3 (coincident contacts).
    pub fn internal_force_interval(&self, grasp: &Grasp, w_ext: &Vector3<f64>) -> Result<(Vector4<f64>, Vector4<f64>, f64, f64), HandError> {
        let g = self.grasp_matrix(grasp);
        let ggt_inv = (g * g.transpose())
            .try_inverse()
            .ok_or_else(|| HandError::Solver("grasp matrix has rank < 3 (coincident contacts)".into()))?;
        let fp = g.transpose() * (ggt_inv * (-w_ext));
        let e = self.internal_force(grasp);
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        // Constraint a·f ≤ b on f(λ) = f_p + λ e → λ (a·e) ≤ b − a·f_p.
        let mut bound = |a: Vector4<f64>, b: f64| {
            let (ae, slack) = (a.dot(&e), b - a.dot(&fp));
            if ae.abs() < 1e-12 {
                if slack < -1e-9 {
                    lo = f64::INFINITY;
                    hi = f64::NEG_INFINITY;
                }
            } else if ae > 0.0 {
                hi = hi.min(slack / ae);
            } else {
                lo = lo.max(slack / ae);
            }
        };
        for k in 0..2 {
            let c = &grasp.contacts[k];
            let (n, t) = (c.normal, c.tangent());
            let row = |v: Vector2<f64>| {
                let mut a = Vector4::zeros();
                a[2 * k] = v.x;
                a[2 * k + 1] = v.y;
                a
            };
            bound(row(-n), -self.min_normal_force);
            if self.max_normal_force.is_finite() {
                bound(row(n), self.max_normal_force);
            }
            bound(row(t - self.mu * n), 0.0);
            bound(row(-t - self.mu * n), 0.0);
        }
        Ok((fp, e, lo, hi))
    }

    fn forces_from(&self, grasp: &Grasp, forces: Vector4<f64>) -> GraspForces {
        let e = Self::contact_bases(grasp);
        let x = e.transpose() * forces;
        GraspForces {
            forces,
            normal: [x[0], x[2]],
            tangential: [x[1], x[3]],
            internal: forces.dot(&self.internal_force(grasp)),
            torques: self.hand_jacobian(grasp).transpose() * forces,
        }
    }

    /// §7.2 grasp-force solver, exact and allocation-free: the same problem as
    /// [`Self::grasp_forces`] (minimum ½|f|² with G f = −w_ext, every force in its
    /// cone, f_min ≤ f_n ≤ f_max), solved on the one-dimensional null space of G
    /// ([`Self::internal_force_interval`]): λ* = clamp(0, λ_lo, λ_hi). This is the
    /// per-tick controller's solver; it agrees with the `clarabel` one to its
    /// tolerance (mechanics tests). An empty interval is [`HandError::Infeasible`].
    pub fn grasp_forces_exact(&self, grasp: &Grasp, w_ext: &Vector3<f64>) -> Result<GraspForces, HandError> {
        self.validate()?;
        let (fp, e, lo, hi) = self.internal_force_interval(grasp, w_ext)?;
        if lo > hi + 1e-9 * (1.0 + lo.abs().min(hi.abs())) {
            return Err(HandError::Infeasible {
                wrench: [w_ext[0], w_ext[1], w_ext[2]],
                mu: self.mu,
                f_min: self.min_normal_force,
                f_max: self.max_normal_force,
                status: format!("empty internal-force interval [{lo:.4}, {hi:.4}] N (no force in the cones balances it)"),
            });
        }
        let lambda = 0.0f64.max(lo).min(hi.max(lo));
        Ok(self.forces_from(grasp, fp + lambda * e))
    }

    /// Best-effort contact forces when [`Self::grasp_forces_exact`] finds the
    /// wrench infeasible (and the exact solution otherwise): the internal force
    /// halfway between the conflicting bounds, λ = (λ_lo + λ_hi)/2, then each contact
    /// force clipped into its normal bounds and friction cone. These forces do
    /// **not** balance w_ext (G f ≠ −w_ext): what a hand can do when the cones
    /// cannot hold the object, which then slips. Allocation-free (no error is
    /// built for an infeasible wrench; only a rank-deficient G is an error).
    pub fn grasp_forces_best_effort(&self, grasp: &Grasp, w_ext: &Vector3<f64>) -> Result<GraspForces, HandError> {
        let (fp, e, lo, hi) = self.internal_force_interval(grasp, w_ext)?;
        if lo <= hi + 1e-9 * (1.0 + lo.abs().min(hi.abs())) {
            return Ok(self.forces_from(grasp, fp + 0.0f64.max(lo).min(hi.max(lo)) * e));
        }
        let lambda = if lo.is_finite() && hi.is_finite() { 0.5 * (lo + hi) } else if lo.is_finite() { lo } else { hi };
        let f = fp + if lambda.is_finite() { lambda } else { 0.0 } * e;
        let mut out = Vector4::zeros();
        for k in 0..2 {
            let c = &grasp.contacts[k];
            let fk = Vector2::new(f[2 * k], f[2 * k + 1]);
            let fnk = fk.dot(&c.normal).clamp(self.min_normal_force, self.max_normal_force);
            let lim = self.mu * fnk;
            let ftk = fk.dot(&c.tangent()).clamp(-lim, lim);
            let v = fnk * c.normal + ftk * c.tangent();
            out[2 * k] = v.x;
            out[2 * k + 1] = v.y;
        }
        Ok(self.forces_from(grasp, out))
    }
}
