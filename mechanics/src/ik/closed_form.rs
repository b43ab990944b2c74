//! §3.3 closed-form inverse kinematics returning **all** branches: PP, RP, RR
//! planar arms, the spatial RRR arm (4 branches) and the Puma 560 (8 branches:
//! shoulder left/right × elbow up/down × wrist flip). Angles are wrapped into
//! (−π, π]; joint limits are not applied (filter with
//! [`crate::chain::Model::within_limits`]).

use nalgebra::{Vector2, Vector3};

use super::IkError;
use crate::chain::builtins::{PUMA560_DH, SpatialRrrParams};
use crate::transforms::{rot_z, wrap_angle, Transform};

/// Relative tolerance for a target on the workspace boundary (cos ∈ [−1 − ε, 1 + ε] is clamped).
const BOUNDARY_EPS: f64 = 1e-12;

/// Two-link planar sub-problem (§3.3): lengths l1, l2 \[m\], target (x, y).
/// Returns (θ1, θ2) for elbow sign +1 and −1 (θ2 = ±acos c2), or the distance
/// \[m\] by which the target is out of reach.
fn two_link(l1: f64, l2: f64, x: f64, y: f64) -> Result<[[f64; 2]; 2], f64> {
    let r2 = x * x + y * y;
    let c2 = (r2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
    if c2 > 1.0 + BOUNDARY_EPS {
        return Err(r2.sqrt() - (l1 + l2));
    }
    if c2 < -1.0 - BOUNDARY_EPS {
        return Err((l1 - l2).abs() - r2.sqrt());
    }
    // On the boundary (|c2| within ε of 1) snap to the single stretched/folded solution.
    let c2 = if 1.0 - c2.abs() < BOUNDARY_EPS { c2.signum() } else { c2 };
    let s2 = (1.0 - c2 * c2).max(0.0).sqrt();
    let mut out = [[0.0; 2]; 2];
    for (k, sign) in [1.0, -1.0].into_iter().enumerate() {
        let q2 = (sign * s2).atan2(c2);
        let q1 = y.atan2(x) - (l2 * sign * s2).atan2(l1 + l2 * c2);
        out[k] = [wrap_angle(q1), wrap_angle(q2)];
    }
    Ok(out)
}

/// §3.3 PP planar arm (x = q1, y = q2): the single solution q = (x, y) \[m\].
pub fn planar_pp(target: &Vector2<f64>) -> Vec<[f64; 2]> {
    vec![[target.x, target.y]]
}

/// §3.3 RP planar arm (x = q2 cos q1, y = q2 sin q1): two branches
/// (atan2(y, x), r) and (atan2(y, x) + π, −r), r = √(x² + y²); at the origin
/// (q1 arbitrary) one solution (0, 0).
pub fn planar_rp(target: &Vector2<f64>) -> Vec<[f64; 2]> {
    let r = target.norm();
    if r == 0.0 {
        return vec![[0.0, 0.0]];
    }
    let q1 = target.y.atan2(target.x);
    vec![[q1, r], [wrap_angle(q1 + std::f64::consts::PI), -r]]
}

/// §3.3 RR planar arm (x = L1c1 + L2c12, y = L1s1 + L2s12): two branches,
/// q2 > 0 first ("elbow up" for the textbook's counter-clockwise q2) then
/// q2 < 0; one solution on the workspace boundary (q2 = 0 or π).
/// `Unreachable` with the distance outside the annulus |L1 − L2| ≤ r ≤ L1 + L2.
pub fn planar_rr(l1: f64, l2: f64, target: &Vector2<f64>) -> Result<Vec<[f64; 2]>, IkError> {
    let sols = two_link(l1, l2, target.x, target.y).map_err(|d| IkError::Unreachable { best_residual: d, best_q: vec![] })?;
    Ok(dedup(sols.to_vec()))
}

fn dedup<const N: usize>(mut sols: Vec<[f64; N]>) -> Vec<[f64; N]> {
    let mut out: Vec<[f64; N]> = Vec::with_capacity(sols.len());
    for s in sols.drain(..) {
        let same = |o: &[f64; N]| o.iter().zip(&s).all(|(a, b)| wrap_angle(a - b).abs() < 1e-12);
        if !out.iter().any(same) {
            out.push(s);
        }
    }
    out
}

/// §3.3 spatial RRR arm (q1 about z; q2, q3 about horizontal axes):
/// x = c1(L2c2 + L3c23), y = s1(L2c2 + L3c23), z = L1 + L2s2 + L3s23.
/// Four branches: q1 = atan2(y, x) (reaching forward) or + π (reaching over
/// backwards) × elbow ±. On the z axis (x = y = 0) q1 is arbitrary and 0 is used.
pub fn spatial_rrr(p: &SpatialRrrParams, target: &Vector3<f64>) -> Result<Vec<[f64; 3]>, IkError> {
    let rho = target.x.hypot(target.y);
    let h = target.z - p.l1;
    let q1 = if rho > 0.0 { target.y.atan2(target.x) } else { 0.0 };
    let mut sols = Vec::with_capacity(4);
    let mut worst = f64::INFINITY;
    for (q1, r) in [(q1, rho), (wrap_angle(q1 + std::f64::consts::PI), -rho)] {
        match two_link(p.l2, p.l3, r, h) {
            Ok(pair) => sols.extend(pair.iter().map(|[q2, q3]| [q1, *q2, *q3])),
            Err(d) => worst = worst.min(d),
        }
    }
    if sols.is_empty() {
        return Err(IkError::Unreachable { best_residual: worst, best_q: vec![] });
    }
    Ok(dedup(sols))
}

/// Geometry of a Puma-560-type arm (standard DH, spherical wrist) for closed-form IK \[m\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Puma560Params {
    /// d1: height of the shoulder \[m\].
    pub d1: f64,
    /// a2: upper-arm length \[m\].
    pub a2: f64,
    /// a3: elbow offset \[m\].
    pub a3: f64,
    /// d3: shoulder offset along the joint-2 axis \[m\].
    pub d3: f64,
    /// d4: forearm length (elbow to wrist centre) \[m\].
    pub d4: f64,
    /// Base transform (pose of Σ0 in the reference frame).
    pub base: Transform,
    /// Tool transform (pose of Σe in Σ6).
    pub tool: Transform,
}

impl Default for Puma560Params {
    /// The values of mechanics/data/puma560.md (base and tool identity).
    fn default() -> Self {
        Puma560Params {
            d1: PUMA560_DH[0].0,
            a2: PUMA560_DH[1].1,
            a3: PUMA560_DH[2].1,
            d3: PUMA560_DH[2].0,
            d4: PUMA560_DH[3].0,
            base: Transform::identity(),
            tool: Transform::identity(),
        }
    }
}

/// §3.3 Puma 560 inverse kinematics (standard DH of mechanics/data/puma560.md, all
/// θ offsets 0): all solutions for the hand pose `target` (reference frame).
/// Up to 8: shoulder (θ1, 2 ways) × elbow (θ3, 2 ways) × wrist flip
/// (θ4 + π, −θ5, θ6 + π). At the wrist singularity (sin θ5 ≈ 0) θ4 = 0 is
/// chosen and the flip is dropped. `Unreachable` with the distance \[m\] by
/// which the wrist centre is out of reach.
///
/// Derivation: the wrist centre p (origin of Σ4…Σ6) satisfies
/// px s1 − py c1 = d3 (→ θ1), then in Σ1 a two-link planar problem with links
/// a2 and √(a3² + d4²) (→ θ2, θ3); R36 = R03ᵀ R06 = Rz(θ4) Ry(−θ5) Rz(θ6) (→ wrist).
pub fn puma560(p: &Puma560Params, target: &Transform) -> Result<Vec<[f64; 6]>, IkError> {
    let t06 = p.base.inverse() * *target * p.tool.inverse();
    let (px, py, pz) = (t06.pos.x, t06.pos.y, t06.pos.z);
    let rho2 = px * px + py * py;
    let disc = rho2 - p.d3 * p.d3;
    if disc < -BOUNDARY_EPS {
        return Err(IkError::Unreachable { best_residual: p.d3.abs() - rho2.sqrt(), best_q: vec![] });
    }
    let root = disc.max(0.0).sqrt();
    let phi = py.atan2(px);
    let l3 = p.a3.hypot(p.d4);
    let beta = p.d4.atan2(p.a3);
    let mut sols = Vec::with_capacity(8);
    let mut worst = f64::INFINITY;
    for shoulder in [1.0, -1.0] {
        let th1 = phi + p.d3.atan2(shoulder * root);
        let (s1, c1) = th1.sin_cos();
        let x1 = c1 * px + s1 * py;
        let y1 = pz - p.d1;
        let arm = match two_link(p.a2, l3, x1, y1) {
            Ok(a) => a,
            Err(d) => {
                worst = worst.min(d);
                continue;
            }
        };
        for [th2, psi] in arm {
            let th3 = psi - beta;
            // R03 = Rz(θ1) Rx(π/2) Rz(θ2 + θ3) Rx(−π/2).
            let r03 = rot_z(th1) * rx_half_pi(1.0) * rot_z(th2 + th3) * rx_half_pi(-1.0);
            let r36 = r03.transpose() * t06.rot;
            let s5 = r36[(0, 2)].hypot(r36[(1, 2)]);
            let th5 = s5.atan2(r36[(2, 2)]);
            let wrists: Vec<(f64, f64)> = if s5 < 1e-12 {
                vec![(0.0, th5)]
            } else {
                // r13 = −c4 s5, r23 = −s4 s5 with θ5 ≥ 0.
                let th4 = (-r36[(1, 2)]).atan2(-r36[(0, 2)]);
                vec![(th4, th5), (th4 + std::f64::consts::PI, -th5)]
            };
            for (th4, th5) in wrists {
                // M = Rz(θ4)ᵀ R36 = Ry(−θ5) Rz(θ6): m10 = s6, m11 = c6.
                let m = rot_z(-th4) * r36;
                let th6 = m[(1, 0)].atan2(m[(1, 1)]);
                sols.push([th1, th2, th3, th4, th5, th6].map(wrap_angle));
            }
        }
    }
    if sols.is_empty() {
        return Err(IkError::Unreachable { best_residual: worst, best_q: vec![] });
    }
    Ok(dedup(sols))
}

/// Rx(±π/2) exactly (no rounding of cos π/2).
fn rx_half_pi(sign: f64) -> nalgebra::Matrix3<f64> {
    nalgebra::Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, -sign, 0.0, sign, 0.0)
}
