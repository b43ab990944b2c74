//! §8.3 actuation redundancy of parallel mechanisms: more actuators than
//! degrees of freedom, minimum-norm actuation plus an internal-force term, and
//! the uses of the internal force (wire pretension, stiffness, preload against
//! backlash). Two mechanisms of §7:
//!
//! - the 3-RRR ([`Parallel3Rrr`]) with its elbows actuated too: 6 actuators,
//!   3 plate DOF ([`RedundantActuation`]);
//! - the 4-wire body ([`WireMechanism`]): 4 tensions, 3 DOF
//!   ([`WireMechanism::internal_force`], [`WireMechanism::stiffness`]).
//!
//! # 3-RRR with actuated elbows: the actuation map (virtual work)
//! Full coordinates q = [θ₀, α₀, θ₁, α₁, θ₂, α₂, x, y, φ] as in
//! [`crate::parallel`] (θᵢ active angle from the x-axis of Σ0, αᵢ elbow angle
//! relative to the proximal link), closure Φ(q) = 0 (6 equations). On the
//! closed chain every joint rate follows from the plate twist ẋ = (ẋ, ẏ, φ̇):
//! the tip of sub-arm i moves with the plate joint Cᵢ,
//! Jᵢ [θ̇ᵢ; α̇ᵢ] = Gᵢ ẋ, Gᵢ = [1 0 −(Rpᵢ)_y; 0 1 (Rpᵢ)_x], with Jᵢ the 2 × 2 tip
//! Jacobian of the RR sub-arm (columns L1 e_z×u₁ + L2 e_z×u₁₂ and L2 e_z×u₁₂).
//! Stacking Tᵢ = Jᵢ⁻¹ Gᵢ gives q̇_act = T_act ẋ (6 × 3) for the six actuated
//! joints (θᵢ, αᵢ; the plate joints stay passive). The constraint forces do no
//! work on admissible motions, so by virtual work the actuator torques
//! τ = (τ_θ₀, τ_α₀, τ_θ₁, τ_α₁, τ_θ₂, τ_α₂) [N·m] deliver the plate wrench
//!
//! f = W τ,  W = T_actᵀ (3 × 6),  τᵀ δq_act = fᵀ δx for every δx,
//!
//! where f = (fₓ \[N\], f_y \[N\], n [N·m]) about the plate centre in Σ0 axes is the
//! wrench the plate exerts on its environment in statics (the same convention
//! as [`Parallel3Rrr::actuator_torques`]; the three base columns of W are that
//! method's T_θᵀ = J⁻¹ᵀ, J = A⁻¹B), and in dynamics the plate-space generalised
//! force Tᵀ(M q̈ + h + g) of [`Parallel3Rrr::inverse_dynamics`]. Column pair i
//! of W is Gᵢᵀ Jᵢ⁻ᵀ: the joint torques of sub-arm i become the tip force
//! Fᵢ = Jᵢ⁻ᵀ τᵢ on the plate, carried to the plate centre as [Fᵢ; Rpᵢ × Fᵢ].
//!
//! # Minimum norm plus internal force
//! With rank W = 3 the solutions of W τ = f are
//!
//! τ = W⁺ f + N λ,  W⁺ = Wᵀ(WWᵀ)⁻¹,  W N = 0,
//!
//! W⁺ f the minimum-norm actuation (|τ|² smallest) and the columns of N (6 × 3,
//! orthonormal) spanning the internal-force space: torque sets whose tip forces
//! Fᵢ are in self-equilibrium on the plate — they stress the closed loops and
//! move nothing. λ ∈ R³ [N·m] is free. [`RedundantActuation::preload`] picks λ
//! so that one joint's torque keeps a chosen sign (preload against backlash).
//!
//! # Wire body: the internal force is the pretension
//! For m = 4 the null space of the 3 × 4 structure matrix W (wrench = W t) is
//! one vector n; t = t_p + λ n with t_p = −W⁺ w_ext the minimum-norm tensions and
//! λ the pretension level ([`WireMechanism::internal_force`]; the tension
//! distribution of [`crate::wire`] chooses λ ≥ the level that keeps every wire
//! at t_min).
//!
//! # Wire body: stiffness at fixed commanded tensions
//! Model chosen: **force-controlled (tension-commanded), inextensible wires** —
//! the winches hold the commanded tensions tᵢ whatever the wire length (this is
//! what the physics twin `sim::wire` applies). A small displacement δx of the
//! body then changes the wrench only through the geometry: the wire directions
//! uᵢ rotate and the lever arms Rbᵢ rotate. The restoring stiffness
//! K = −∂(W(x) t)/∂x |_t is the Hessian of U(x) = Σ tᵢ Lᵢ(x) (constant tensions
//! are conservative forces, −∂U/∂x = W t), hence symmetric. With Pᵢ = p + rᵢ,
//! rᵢ = R(φ) bᵢ, Lᵢ = |Aᵢ − Pᵢ|, uᵢ = (Aᵢ − Pᵢ)/Lᵢ and Eᵢ = [I₂ | e_z × rᵢ] (2 × 3,
//! ∂Pᵢ/∂x):
//!
//! ∂uᵢ/∂Pᵢ = −(I − uᵢuᵢᵀ)/Lᵢ,  ∂rᵢ/∂φ = e_z × rᵢ,
//!
//! K = Σᵢ (tᵢ/Lᵢ) Eᵢᵀ (I − uᵢuᵢᵀ) Eᵢ + diag(0, 0, Σᵢ tᵢ rᵢ·uᵢ)  [N/m, N/rad; N·m/m, N·m/rad].
//!
//! The translation block Σ tᵢ (I − uᵢuᵢᵀ)/Lᵢ is positive semi-definite and grows
//! linearly with every tension; the last term (the lever arm rotating under a
//! fixed force) is negative when the attachment lies behind its wire (rᵢ·uᵢ < 0,
//! as for the crossed wires of [`crate::wire::wire_planar_4`]), where pretension
//! *softens* the rotation. K is linear in t, so along t = t_p + λ n it changes
//! by λ Σ nᵢ Hᵢ (Hᵢ the per-wire term): stiffness rises with pretension in every
//! direction where that sum is positive definite.

use nalgebra::{Matrix2, Matrix3, SMatrix, SVector, Vector2, Vector3, Vector4};
use thiserror::Error;

use crate::parallel::{Branches, Parallel3Rrr, ParallelError, PlanarPose};
use crate::wire::{WireError, WireMechanism};
use crate::ModelError;

/// 6 actuator torques / joint values of the redundantly actuated 3-RRR, in the
/// order (θ₀, α₀, θ₁, α₁, θ₂, α₂) of [`crate::parallel::ClosedChainState::q`].
pub type Torques6 = SVector<f64, 6>;

/// Index in [`Torques6`] of the base (active) joint of sub-arm i.
pub const fn base_joint(i: usize) -> usize {
    2 * i
}

/// Index in [`Torques6`] of the elbow joint of sub-arm i.
pub const fn elbow_joint(i: usize) -> usize {
    2 * i + 1
}

/// Errors of the actuation-redundancy computations (§8.3).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ActuationError {
    /// The 3-RRR model refused (unreachable pose, serial singularity, …).
    #[error(transparent)]
    Parallel(#[from] ParallelError),
    /// The wire model refused.
    #[error(transparent)]
    Wire(#[from] WireError),
    /// The actuation map has rank < 3: the actuators cannot produce every plate wrench.
    #[error("actuation map W has rank < 3 at plate pose {pose} (smallest singular value {sigma_min:.3e}): the actuators cannot balance every plate wrench there")]
    RankDeficient {
        /// Plate pose.
        pose: PlanarPose,
        /// Smallest singular value of W.
        sigma_min: f64,
    },
    /// No internal force can move this joint's torque (its row of N is zero).
    #[error("joint {joint}: the internal-force space does not reach this joint (|row of N|² = {reach:.3e}); it cannot be preloaded")]
    NotPreloadable {
        /// Joint index in [`Torques6`].
        joint: usize,
        /// |Nᵀ e_joint|².
        reach: f64,
    },
}

/// §8.3 actuation map of the 3-RRR with actuated elbows at one configuration:
/// f = W τ, its minimum-norm inverse W⁺ and an orthonormal basis N of the
/// internal forces (module doc). Build with [`RedundantActuation::new`] or
/// [`RedundantActuation::at_pose`]; everything is stack-allocated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RedundantActuation {
    /// W (3 × 6): plate wrench [N, N, N·m] per unit actuator torque [N·m], columns (θ₀, α₀, …, α₂).
    pub w: SMatrix<f64, 3, 6>,
    /// W⁺ = Wᵀ(WWᵀ)⁻¹ (6 × 3): minimum-norm torques per unit wrench.
    pub w_pinv: SMatrix<f64, 6, 3>,
    /// N (6 × 3): orthonormal columns with W N = 0 (internal-force directions) \[dimensionless\].
    pub n: SMatrix<f64, 6, 3>,
    /// Elbow angles αᵢ \[rad\] of the configuration (relative to the proximal link).
    pub elbow_angles: [f64; 3],
}

#[inline]
fn perp(v: &Vector2<f64>) -> Vector2<f64> {
    Vector2::new(-v.y, v.x)
}

#[inline]
fn unit(a: f64) -> Vector2<f64> {
    let (s, c) = a.sin_cos();
    Vector2::new(c, s)
}

impl RedundantActuation {
    /// The map at active angles θ \[rad\] and plate pose (x, y, φ) (a closed
    /// configuration, e.g. IK or FK output, or measured angles with their FK).
    /// Errors: a sub-arm at a serial singularity (Jᵢ singular) or W of rank < 3.
    pub fn new(model: &Parallel3Rrr, theta: &[f64; 3], pose: &PlanarPose) -> Result<Self, ActuationError> {
        let mut t_act = SMatrix::<f64, 6, 3>::zeros();
        let mut elbow_angles = [0.0; 3];
        for (i, a) in model.arms().iter().enumerate() {
            let e = a.elbow(theta[i]);
            let rp = pose.rotate(&a.plate_point);
            let d = pose.position() + rp - e;
            let th12 = d.y.atan2(d.x);
            elbow_angles[i] = crate::parallel::wrap_angle(th12 - theta[i]);
            let p1 = perp(&unit(theta[i]));
            let p12 = perp(&unit(th12));
            let c1 = a.l1 * p1 + a.l2 * p12;
            let c2 = a.l2 * p12;
            let j = Matrix2::new(c1.x, c2.x, c1.y, c2.y);
            let ji = j.try_inverse().ok_or(ParallelError::SerialSingular {
                arm: i,
                pose: *pose,
                distance: (j.determinant() / (a.l1 * a.l2)).abs(),
            })?;
            let prp = perp(&rp);
            let g = SMatrix::<f64, 2, 3>::new(1.0, 0.0, prp.x, 0.0, 1.0, prp.y);
            t_act.fixed_view_mut::<2, 3>(2 * i, 0).copy_from(&(ji * g));
        }
        let w = t_act.transpose();
        let wwt = w * t_act;
        let sigma_min = wwt.symmetric_eigenvalues().min().max(0.0).sqrt();
        let scale = wwt.trace().max(f64::MIN_POSITIVE).sqrt();
        let Some(chol) = (sigma_min > 1e-10 * scale).then(|| wwt.cholesky()).flatten() else {
            return Err(ActuationError::RankDeficient { pose: *pose, sigma_min });
        };
        let w_pinv = t_act * chol.inverse();
        // Internal-force basis: eigenvectors of the projector P = I − W⁺W with
        // eigenvalue 1 (eigenvalues are exactly {1,1,1,0,0,0}: gap 1), refined
        // once by N ← N − W⁺(W N) and re-orthonormalised (thin QR).
        let p = SMatrix::<f64, 6, 6>::identity() - w_pinv * w;
        let eig = p.symmetric_eigen();
        let mut order = [0usize, 1, 2, 3, 4, 5];
        order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]).then(a.cmp(&b)));
        let mut n0 = SMatrix::<f64, 6, 3>::zeros();
        for (k, &o) in order.iter().take(3).enumerate() {
            n0.set_column(k, &eig.eigenvectors.column(o));
        }
        let n1 = n0 - w_pinv * (w * n0);
        let mut n = n1.qr().q();
        // Deterministic sign: the largest-magnitude entry of each column positive.
        for k in 0..3 {
            let col = n.column(k);
            let imax = col.iamax();
            if col[imax] < 0.0 {
                n.column_mut(k).neg_mut();
            }
        }
        Ok(Self { w, w_pinv, n, elbow_angles })
    }

    /// The map at a plate pose on the given sub-arm branches (θ from IK).
    pub fn at_pose(model: &Parallel3Rrr, pose: &PlanarPose, branches: Branches) -> Result<Self, ActuationError> {
        let theta = model.ik(pose, branches)?;
        Self::new(model, &theta, pose)
    }

    /// Plate wrench f = W τ [N, N, N·m] delivered by actuator torques τ [N·m].
    pub fn plate_wrench(&self, tau: &Torques6) -> Vector3<f64> {
        self.w * tau
    }

    /// Minimum-norm actuator torques W⁺ f [N·m] delivering plate wrench f.
    pub fn min_norm(&self, f: &Vector3<f64>) -> Torques6 {
        self.w_pinv * f
    }

    /// Internal torques N λ [N·m] (no plate wrench) for internal-force
    /// coordinates λ [N·m].
    pub fn internal(&self, lambda: &Vector3<f64>) -> Torques6 {
        self.n * lambda
    }

    /// τ = W⁺ f + N λ [N·m] (module doc).
    pub fn torques(&self, f: &Vector3<f64>, lambda: &Vector3<f64>) -> Torques6 {
        self.min_norm(f) + self.internal(lambda)
    }

    /// §8.3 preload against backlash: the smallest internal force along the
    /// direction that moves joint `joint` most (λ = c Nᵀ e_joint, c ≥ 0) such
    /// that that joint's torque of `tau` plus the internal term has the sign of
    /// `sign` with magnitude ≥ `min_torque` [N·m]:
    /// sign·(τ_j + c P_jj) ≥ min_torque, P = N Nᵀ. Returns λ (zero when `tau`
    /// already satisfies it). The other joints' torques change by c P e_j.
    pub fn preload(&self, tau: &Torques6, joint: usize, sign: f64, min_torque: f64) -> Result<Vector3<f64>, ActuationError> {
        let dir: Vector3<f64> = self.n.row(joint).transpose();
        let reach = dir.norm_squared();
        if reach < 1e-12 {
            return Err(ActuationError::NotPreloadable { joint, reach });
        }
        let s = if sign < 0.0 { -1.0 } else { 1.0 };
        let deficit = min_torque - s * tau[joint];
        Ok(if deficit > 0.0 { dir * (s * deficit / reach) } else { Vector3::zeros() })
    }
}

impl Parallel3Rrr {
    /// §8.3 inverse dynamics with actuated elbows: the torques
    /// τ = W⁺ w + N λ [N·m] (order of [`Torques6`]) giving the plate acceleration
    /// `pose_ddot` at (pose, pose_dot) on `branches`, where w = T_θᵀ τₐ is the
    /// plate-space generalised force of [`Parallel3Rrr::inverse_dynamics`]
    /// (τₐ its base-only solution) and λ the internal-force coordinates.
    /// Because w is obtained through the base-only map T_θ, this errors at a
    /// type-2 singularity of the base-actuated mechanism even though W itself
    /// may keep rank 3 there (the elbows can hold the plate).
    pub fn inverse_dynamics_redundant(
        &self,
        pose: &PlanarPose,
        pose_dot: &Vector3<f64>,
        pose_ddot: &Vector3<f64>,
        branches: Branches,
        lambda: &Vector3<f64>,
    ) -> Result<(Torques6, RedundantActuation), ActuationError> {
        let map = RedundantActuation::at_pose(self, pose, branches)?;
        let tau_a = self.inverse_dynamics(pose, pose_dot, pose_ddot, branches)?;
        let w = plate_force_of_base_torques(&map, &tau_a);
        Ok((map.torques(&w, lambda), map))
    }
}

/// Plate wrench [N, N, N·m] of base-only torques τₐ (elbows zero): the three
/// base columns of W times τₐ (= T_θᵀ τₐ).
pub fn plate_force_of_base_torques(map: &RedundantActuation, tau_a: &Vector3<f64>) -> Vector3<f64> {
    let mut t = Torques6::zeros();
    for i in 0..3 {
        t[base_joint(i)] = tau_a[i];
    }
    map.plate_wrench(&t)
}

impl WireMechanism {
    /// §8.3 internal force of a 4-wire body at `pose`: (t_p, n) with t_p = −W⁺ w_ext
    /// the minimum-norm tensions \[N\] (may be negative: not yet feasible) and n the
    /// unit null vector of the structure matrix (W n = 0), signed so that Σ nᵢ > 0
    /// (for an all-positive n, adding λ n with λ > 0 is pretension). Every
    /// solution of W t = −w_ext is t_p + λ n. Errors for m ≠ 4 or rank W < 3.
    pub fn internal_force(&self, pose: &PlanarPose, w_ext: &Vector3<f64>) -> Result<(Vector4<f64>, Vector4<f64>), WireError> {
        if self.num_wires() != 4 {
            return Err(WireError::Model(ModelError::WrongLength { what: "wires (internal_force needs m = 4)", got: self.num_wires(), expected: 4 }));
        }
        let (tp, n) = self.line4(pose, w_ext).ok_or(WireError::Degenerate { pose: *pose })?;
        Ok((tp, if n.sum() < 0.0 { -n } else { n }))
    }

    /// §8.3 stiffness K [N/m, N/rad; N·m/m, N·m/rad] of the body at `pose` with
    /// the wire tensions `t` \[N\] held fixed (force-controlled wires, module doc):
    /// K = −∂(W(x) t)/∂x = Σ (tᵢ/Lᵢ) Eᵢᵀ(I − uᵢuᵢᵀ)Eᵢ + diag(0, 0, Σ tᵢ rᵢ·uᵢ),
    /// x = (x, y, φ). A small push δw on the body (Σ0 axes, about its centre)
    /// moves it by δx ≈ K⁻¹ δw. Gravity is constant and adds nothing.
    pub fn stiffness(&self, pose: &PlanarPose, t: &[f64]) -> Result<Matrix3<f64>, ModelError> {
        if t.len() != self.num_wires() {
            return Err(ModelError::WrongLength { what: "tensions", got: t.len(), expected: self.num_wires() });
        }
        let mut k = Matrix3::zeros();
        for (w, &ti) in self.wires().iter().zip(t) {
            let r = pose.rotate(&w.attachment);
            let d = w.anchor - pose.position() - r;
            let l = d.norm();
            let u = d / l;
            let e = SMatrix::<f64, 2, 3>::new(1.0, 0.0, -r.y, 0.0, 1.0, r.x);
            let proj = Matrix2::identity() - u * u.transpose();
            k += (ti / l) * e.transpose() * proj * e;
            k[(2, 2)] += ti * r.dot(&u);
        }
        Ok(k)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::parallel::{parallel_3rrr, Branch};
    use crate::wire::{wire_planar_4, TensionObjective, Wire};

    fn poses() -> [PlanarPose; 5] {
        [
            PlanarPose::new(0.0, 0.0, 0.0),
            PlanarPose::new(0.03, 0.0, 0.0),
            PlanarPose::new(-0.02, 0.025, 0.1),
            PlanarPose::new(0.01, -0.03, -0.15),
            PlanarPose::new(0.04, 0.02, 0.05),
        ]
    }

    #[test]
    fn internal_forces_produce_no_plate_wrench() {
        let model = parallel_3rrr();
        let mut worst: f64 = 0.0;
        let mut worst_abs: f64 = 0.0;
        let mut count = 0;
        for pose in poses() {
            for br in Branches::ALL {
                let Ok(map) = RedundantActuation::at_pose(&model, &pose, br) else { continue };
                count += 1;
                let wn = map.w * map.n;
                worst = worst.max(wn.abs().max() / map.w.abs().max());
                worst_abs = worst_abs.max(wn.abs().max());
                let ntn = map.n.transpose() * map.n;
                assert!((ntn - Matrix3::identity()).abs().max() < 1e-13, "NᵀN = {ntn}");
                let wwp = map.w * map.w_pinv;
                assert!((wwp - Matrix3::identity()).abs().max() < 1e-12);
            }
        }
        println!("|W N|max / |W|max over {count} configurations: {worst:.2e} (|W N|max absolute {worst_abs:.2e})");
        assert!(worst_abs <= 1e-12, "{worst_abs}");
        assert!(count >= 30);
        assert!(worst <= 1e-12, "{worst}");
    }

    #[test]
    fn base_columns_of_w_reproduce_actuator_torques() {
        // W restricted to the base joints is T_θᵀ: the base-only torques of
        // Parallel3Rrr::actuator_torques (τₐ = Jᵀ f) deliver exactly f.
        let model = parallel_3rrr();
        let br = Branches([Branch::Plus; 3]);
        for pose in poses() {
            let map = RedundantActuation::at_pose(&model, &pose, br).unwrap();
            let theta = model.ik(&pose, br).unwrap();
            let f = Vector3::new(1.5, -0.7, 0.12);
            let tau_a = model.actuator_torques(&theta, &pose, &f).unwrap();
            let back = plate_force_of_base_torques(&map, &tau_a);
            assert!((back - f).norm() < 1e-12 * f.norm() * 10.0, "{back} vs {f}");
            // Minimum norm is no larger than the base-only solution and delivers f.
            let tmn = map.min_norm(&f);
            assert!((map.plate_wrench(&tmn) - f).norm() < 1e-12);
            assert!(tmn.norm() <= tau_a.norm() + 1e-12);
        }
    }

    #[test]
    fn actuation_map_satisfies_virtual_work() {
        // τᵀ δq_act = fᵀ δx with δq_act from IK (θ) and the elbow geometry (α),
        // central differences of a plate displacement δx.
        let model = parallel_3rrr();
        let br = Branches([Branch::Plus, Branch::Minus, Branch::Plus]);
        let pose = PlanarPose::new(0.012, -0.008, 0.04);
        let map = RedundantActuation::at_pose(&model, &pose, br).unwrap();
        let joints = |p: &PlanarPose| {
            let m = RedundantActuation::at_pose(&model, p, br).unwrap();
            let th = model.ik(p, br).unwrap();
            Torques6::from_column_slice(&[th[0], m.elbow_angles[0], th[1], m.elbow_angles[1], th[2], m.elbow_angles[2]])
        };
        let h = 1e-6;
        for k in 0..3 {
            let mut dx = Vector3::zeros();
            dx[k] = h;
            let dq = (joints(&PlanarPose::from_vector(&(pose.to_vector() + dx))) - joints(&PlanarPose::from_vector(&(pose.to_vector() - dx)))) / (2.0 * h);
            // Column k of T_act = Wᵀ.
            let err = (dq - map.w.row(k).transpose()).norm();
            assert!(err < 1e-6, "column {k}: {err}");
        }
    }

    #[test]
    fn preload_keeps_a_joint_torque_of_one_sign() {
        let model = parallel_3rrr();
        let map = RedundantActuation::at_pose(&model, &PlanarPose::new(0.01, 0.02, 0.0), Branches([Branch::Plus; 3])).unwrap();
        let f = Vector3::new(-2.0, 1.0, 0.05);
        let tau = map.min_norm(&f);
        for (joint, sign) in [(0, 1.0), (0, -1.0), (3, 1.0)] {
            let lam = map.preload(&tau, joint, sign, 0.3).unwrap();
            let t2 = tau + map.internal(&lam);
            assert!(sign * t2[joint] >= 0.3 - 1e-12, "joint {joint}: {}", t2[joint]);
            assert!((map.plate_wrench(&t2) - f).norm() < 1e-12);
        }
        // Already satisfied: no internal force added.
        let j = (0..6).max_by(|&a, &b| tau[a].total_cmp(&tau[b])).unwrap();
        assert_eq!(map.preload(&tau, j, 1.0, 0.5 * tau[j]).unwrap(), Vector3::zeros());
    }

    #[test]
    fn redundant_inverse_dynamics_same_plate_force_any_lambda() {
        let model = crate::parallel::Parallel3RrrBuilder::new().gravity(Vector2::new(0.0, -9.81)).build().unwrap();
        let br = Branches([Branch::Plus; 3]);
        let pose = PlanarPose::new(0.02, -0.01, 0.03);
        let (v, a) = (Vector3::new(0.05, -0.1, 0.2), Vector3::new(1.0, 0.5, -2.0));
        let (t0, map) = model.inverse_dynamics_redundant(&pose, &v, &a, br, &Vector3::zeros()).unwrap();
        let (t1, _) = model.inverse_dynamics_redundant(&pose, &v, &a, br, &Vector3::new(0.5, -1.0, 2.0)).unwrap();
        let tau_a = model.inverse_dynamics(&pose, &v, &a, br).unwrap();
        let w = plate_force_of_base_torques(&map, &tau_a);
        assert!((map.plate_wrench(&t0) - w).norm() < 1e-12 * (1.0 + w.norm()));
        assert!((map.plate_wrench(&t1) - w).norm() < 1e-12 * (1.0 + w.norm()));
        assert!((t1 - t0).norm() > 1.0);
    }

    #[test]
    fn wire_internal_force_is_the_null_space() {
        let model = wire_planar_4();
        let pose = PlanarPose::new(0.05, -0.03, 0.02);
        let (tp, n) = model.internal_force(&pose, &model.gravity_wrench()).unwrap();
        let w = model.structure_matrix(&pose);
        let wn = &w * nalgebra::DVector::from_column_slice(n.as_slice());
        assert!(wn.norm() < 1e-12, "{wn}");
        assert!(n.iter().all(|&x| x > 0.0), "builtin null vector is all-positive: {n}");
        let wt = &w * nalgebra::DVector::from_column_slice(tp.as_slice());
        assert!((wt + model.gravity_wrench()).norm() < 1e-12);
        // The pretension objective is t_p + λ n.
        let t = model.static_tensions(&pose, TensionObjective::Pretension(30.0)).unwrap();
        let lam = n.dot(&(Vector4::from_column_slice(&t.t) - tp));
        assert!((Vector4::from_column_slice(&t.t) - tp - lam * n).norm() < 1e-10);
    }

    fn wrench(model: &WireMechanism, pose: &PlanarPose, t: &[f64]) -> Vector3<f64> {
        &model.structure_matrix(pose) * nalgebra::DVector::from_column_slice(t)
    }

    fn side_midpoint_body() -> WireMechanism {
        // Wires to the side midpoints of the body (top pair and bottom pair):
        // every attachment in front of its wire (rᵢ·uᵢ > 0), so K is positive
        // definite at fixed tensions.
        let (a, h) = (0.5, 0.05);
        let wires = vec![
            Wire { anchor: Vector2::new(-a, a), attachment: Vector2::new(0.0, h) },
            Wire { anchor: Vector2::new(a, a), attachment: Vector2::new(0.0, h) },
            Wire { anchor: Vector2::new(a, -a), attachment: Vector2::new(0.0, -h) },
            Wire { anchor: Vector2::new(-a, -a), attachment: Vector2::new(0.0, -h) },
        ];
        WireMechanism::new(wires, 1.0, 1.667e-3, Vector2::new(0.0, -9.81), 5.0, 100.0).unwrap()
    }

    #[test]
    fn wire_stiffness_matches_finite_differences_and_rises_with_pretension() {
        for (name, model) in [("wire_planar_4", wire_planar_4()), ("side-midpoint", side_midpoint_body())] {
            let pose = PlanarPose::new(0.04, -0.02, 0.03);
            let mut prev: Option<Matrix3<f64>> = None;
            for t0 in [10.0, 20.0, 40.0] {
                let t = model.static_tensions(&pose, TensionObjective::Pretension(t0)).unwrap().t;
                let k = model.stiffness(&pose, &t).unwrap();
                let h = 1e-6;
                let mut kfd = Matrix3::zeros();
                for j in 0..3 {
                    let mut d = Vector3::zeros();
                    d[j] = h;
                    let wp = wrench(&model, &PlanarPose::from_vector(&(pose.to_vector() + d)), &t);
                    let wm = wrench(&model, &PlanarPose::from_vector(&(pose.to_vector() - d)), &t);
                    kfd.set_column(j, &(-(wp - wm) / (2.0 * h)));
                }
                let rel = (k - kfd).abs().max() / k.abs().max();
                assert!(rel < 1e-7, "{name}: K vs FD {rel}\n{k}{kfd}");
                assert!((k - k.transpose()).abs().max() < 1e-12 * k.abs().max());
                let ktr = k.fixed_view::<2, 2>(0, 0).into_owned();
                let eig = ktr.symmetric_eigenvalues();
                println!("{name} t0 = {t0} N: K = {k:.4}  translation eigenvalues {:.3} {:.3} N/m, K_φφ {:.4} N·m/rad", eig[0], eig[1], k[(2, 2)]);
                if let Some(p) = prev {
                    // Translation stiffness rises with pretension (difference PD).
                    let dk = ktr - p.fixed_view::<2, 2>(0, 0);
                    assert!(dk.symmetric_eigenvalues().min() > 0.0, "{name}: translation stiffness did not rise");
                }
                prev = Some(k);
            }
        }
        // Builtin (crossed wires): pretension softens the rotation (rᵢ·uᵢ < 0);
        // the side-midpoint body: stiffens every direction.
        let pose = PlanarPose::new(0.0, 0.0, 0.0);
        let m4 = wire_planar_4();
        let k_lo = m4.stiffness(&pose, &m4.static_tensions(&pose, TensionObjective::Pretension(10.0)).unwrap().t).unwrap();
        let k_hi = m4.stiffness(&pose, &m4.static_tensions(&pose, TensionObjective::Pretension(40.0)).unwrap().t).unwrap();
        assert!(k_hi[(2, 2)] < k_lo[(2, 2)] && k_hi[(2, 2)] < 0.0);
        let sm = side_midpoint_body();
        let k_lo = sm.stiffness(&pose, &sm.static_tensions(&pose, TensionObjective::Pretension(10.0)).unwrap().t).unwrap();
        let k_hi = sm.stiffness(&pose, &sm.static_tensions(&pose, TensionObjective::Pretension(40.0)).unwrap().t).unwrap();
        assert!(k_lo.symmetric_eigenvalues().min() > 0.0);
        assert!((k_hi - k_lo).symmetric_eigenvalues().min() > 0.0);
    }
}
