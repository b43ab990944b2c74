//! §3.3 which closed form a chain admits, recognised from the chain's own
//! geometry (never from its name), with the chain's own lengths, offsets,
//! base and tool.
//!
//! The planar and spatial families are read off the chain at q = 0 (joint
//! axes, points on them and the hand point in the reference frame, as
//! [`crate::kinematics::fk::fk_all`] computes them), so they hold for any
//! placement form (standard DH, modified DH or URDF origin + axis) and any
//! joint offset. The Puma family is a pattern of standard DH rows.

use nalgebra::{Matrix2, Vector2, Vector3};

use super::closed_form::{self, Puma560Params};
use super::IkError;
use crate::chain::{Data, JointKind, Model, Placement};
use crate::kinematics::fk::fk_all;
use crate::transforms::{rot_from_angle_axis, wrap_angle, Transform};

/// Geometric tolerance of the recognition (parallel axes, intersecting
/// lines, zero offsets) \[m or rad\].
const GEOMETRY_TOL: f64 = 1e-9;

/// A chain's closed-form family (§3.1, §3.3) with the parameters the closed
/// form needs, in the reference frame.
#[derive(Debug, Clone, PartialEq)]
pub enum Structure {
    /// Two prismatic joints with independent axes (§3.1.1): the hand moves on
    /// the plane p = p₀ + a₁q₁ + a₂q₂; one solution.
    PlanarPp {
        /// Hand position at q = 0 \[m\].
        p0: Vector3<f64>,
        /// Unit axes of the two joints.
        axes: [Vector3<f64>; 2],
    },
    /// Revolute then prismatic, the slide passing through the revolute axis
    /// (§3.1.2): polar coordinates about joint 1; two branches (r and −r).
    PlanarRp {
        /// Plane frame: origin on axis 1, x along the slide at q1 = 0, z along axis 1.
        plane: Transform,
        /// Hand distance from axis 1 along the slide at q2 = 0 \[m\].
        r0: f64,
        /// Hand height above the plane (along axis 1) \[m\].
        height: f64,
    },
    /// Two revolute joints with parallel axes (§3.2.1): the two-link planar
    /// arm; two branches (elbow ±).
    PlanarRr(TwoLink),
    /// A revolute joint followed by a planar RR pair whose axes are
    /// perpendicular to it and meet it, the hand in the RR plane (§3.2.2):
    /// four branches (reach forward/back × elbow ±).
    SpatialRrr {
        /// Unit axis of joint 1.
        axis1: Vector3<f64>,
        /// Where axis 2 meets axis 1 \[m\].
        centre: Vector3<f64>,
        /// Unit vector in the RR plane at q1 = 0, perpendicular to axis 1.
        forward: Vector3<f64>,
        /// The RR sub-arm (joints 2 and 3) at q1 = 0.
        arm: TwoLink,
    },
    /// Six revolute joints in the standard-DH pattern of the Puma 560
    /// (α = π/2, 0, −π/2, π/2, −π/2, 0; a1 = d2 = a4 = a5 = a6 = d5 = 0;
    /// spherical wrist), §3.4.2: up to eight solutions.
    Puma {
        /// The lengths, base and tool (d6 folded into the tool).
        params: Puma560Params,
        /// θ_i = q_i + `theta0[i]` (the row's constant θ plus the joint offset) \[rad\].
        theta0: [f64; 6],
    },
}

/// A planar two-link sub-arm read off the chain at q = 0: joint A on the
/// axis through `plane`'s origin along its z, joint B at distance `l1` along
/// the plane's x, the hand at distance `l2` from B's axis.
#[derive(Debug, Clone, PartialEq)]
pub struct TwoLink {
    /// Plane frame: origin on axis A, x towards axis B, z along axis A.
    pub plane: Transform,
    /// Distance between the two axes \[m\].
    pub l1: f64,
    /// Distance from axis B to the hand point \[m\].
    pub l2: f64,
    /// Angle of the hand seen from axis B, relative to the plane's x, at q = 0 \[rad\].
    pub beta0: f64,
    /// +1 when axis B points like axis A, −1 when opposite.
    pub sign_b: f64,
    /// Hand height above the plane (along axis A) \[m\].
    pub height: f64,
}

impl TwoLink {
    /// Reads the sub-arm from axis A (point `oa`, unit `za`), axis B (`ob`,
    /// `zb`) and the hand point `hand`, all at q = 0; `None` unless the axes
    /// are parallel and both lengths positive.
    fn read(oa: Vector3<f64>, za: Vector3<f64>, ob: Vector3<f64>, zb: Vector3<f64>, hand: Vector3<f64>) -> Option<TwoLink> {
        if za.cross(&zb).norm() > GEOMETRY_TOL {
            return None;
        }
        let perp = |v: Vector3<f64>| v - za * za.dot(&v);
        let ab = perp(ob - oa);
        let l1 = ab.norm();
        let bh = perp(hand - ob);
        let l2 = bh.norm();
        if l1 < GEOMETRY_TOL || l2 < GEOMETRY_TOL {
            return None;
        }
        let ex = ab / l1;
        let ey = za.cross(&ex);
        let rot = nalgebra::Matrix3::from_columns(&[ex, ey, za]);
        Some(TwoLink {
            plane: Transform::new(rot, oa),
            l1,
            l2,
            beta0: bh.dot(&ey).atan2(bh.dot(&ex)),
            sign_b: za.dot(&zb).signum(),
            height: za.dot(&(hand - oa)),
        })
    }

    /// Both joint solutions (q_A, q_B) putting the hand at `target`
    /// (reference frame), or `Unreachable` with the distance \[m\] by which
    /// the target misses the arm's annulus or its plane.
    fn solve(&self, target: &Vector3<f64>) -> Result<Vec<[f64; 2]>, IkError> {
        let local = self.plane.inverse().transform_point(target);
        let off_plane = (local.z - self.height).abs();
        if off_plane > GEOMETRY_TOL * (1.0 + self.l1 + self.l2) {
            return Err(IkError::Unreachable { best_residual: off_plane, best_q: vec![] });
        }
        let sols = closed_form::planar_rr(self.l1, self.l2, &local.xy())?;
        Ok(sols.into_iter().map(|[qa, rel]| [qa, wrap_angle(self.sign_b * (rel - self.beta0))]).collect())
    }
}

impl Structure {
    /// The closed-form family of `model`, or `None` when none applies
    /// (then numerical IK is the way, §3.3).
    pub fn recognise(model: &Model) -> Option<Structure> {
        let n = model.dof();
        let kinds: Vec<JointKind> = model.joints().iter().map(|j| j.kind).collect();
        if n == 6 {
            return puma(model).map(|(params, theta0)| Structure::Puma { params, theta0 });
        }
        let mut data = Data::new(model);
        fk_all(model, &mut data, &vec![0.0; n]).ok()?;
        let (z, o, hand) = (&data.joint_axes, &data.joint_points, data.hand.pos);
        use JointKind::{Prismatic as P, Revolute as R};
        match kinds.as_slice() {
            [P, P] => {
                let axes = [z[0], z[1]];
                (axes[0].cross(&axes[1]).norm() > GEOMETRY_TOL).then_some(Structure::PlanarPp { p0: hand, axes })
            }
            [R, P] => {
                let (za, u) = (z[0], z[1]);
                if za.dot(&u).abs() > GEOMETRY_TOL {
                    return None;
                }
                let ey = za.cross(&u);
                // The slide line through the hand must pass through axis 1.
                if ey.dot(&(hand - o[0])).abs() > GEOMETRY_TOL {
                    return None;
                }
                let plane = Transform::new(nalgebra::Matrix3::from_columns(&[u, ey, za]), o[0]);
                Some(Structure::PlanarRp { plane, r0: u.dot(&(hand - o[0])), height: za.dot(&(hand - o[0])) })
            }
            [R, R] => TwoLink::read(o[0], z[0], o[1], z[1], hand).map(Structure::PlanarRr),
            [R, R, R] => {
                let (a1, a2) = (z[0], z[1]);
                if a1.dot(&a2).abs() > GEOMETRY_TOL {
                    return None;
                }
                // Axis 2 meets axis 1: closest points of the two lines coincide.
                let w = o[1] - o[0];
                let normal = a1.cross(&a2);
                if normal.dot(&w).abs() > GEOMETRY_TOL {
                    return None;
                }
                // Point on axis 2 closest to axis 1 (lines perpendicular): o2 − a2 (a2·w).
                let centre = o[1] - a2 * a2.dot(&w);
                // The hand lies in the RR plane (no offset along axis 2).
                if a2.dot(&(hand - centre)).abs() > GEOMETRY_TOL {
                    return None;
                }
                let arm = TwoLink::read(o[1], a2, o[2], z[2], hand)?;
                Some(Structure::SpatialRrr { axis1: a1, centre, forward: a2.cross(&a1), arm })
            }
            _ => None,
        }
    }

    /// Whether the closed form fixes the whole hand pose (Puma) or only the
    /// hand position (the planar arms and the spatial RRR).
    pub fn full_pose(&self) -> bool {
        matches!(self, Structure::Puma { .. })
    }

    /// §3.3 every closed-form solution q for `target` (reference frame;
    /// only the position is used unless [`Structure::full_pose`]). Branches
    /// are not filtered by joint limits.
    pub fn solve(&self, target: &Transform) -> Result<Vec<Vec<f64>>, IkError> {
        let p = target.pos;
        Ok(match self {
            Structure::PlanarPp { p0, axes } => {
                let a = nalgebra::Matrix3x2::from_columns(axes);
                let ata: Matrix2<f64> = a.transpose() * a;
                let q: Vector2<f64> = ata.try_inverse().expect("independent axes") * (a.transpose() * (p - p0));
                let miss = (p0 + a * q - p).norm();
                if miss > GEOMETRY_TOL * (1.0 + (p - p0).norm()) {
                    return Err(IkError::Unreachable { best_residual: miss, best_q: vec![] });
                }
                vec![vec![q.x, q.y]]
            }
            Structure::PlanarRp { plane, r0, height } => {
                let local = plane.inverse().transform_point(&p);
                let off_plane = (local.z - height).abs();
                if off_plane > GEOMETRY_TOL * (1.0 + local.xy().norm()) {
                    return Err(IkError::Unreachable { best_residual: off_plane, best_q: vec![] });
                }
                closed_form::planar_rp(&local.xy()).into_iter().map(|[q1, r]| vec![q1, r - r0]).collect()
            }
            Structure::PlanarRr(arm) => arm.solve(&p)?.into_iter().map(Vec::from).collect(),
            Structure::SpatialRrr { axis1, centre, forward, arm } => {
                let d = p - centre;
                let radial = d - axis1 * axis1.dot(&d);
                let q1 = if radial.norm() > GEOMETRY_TOL {
                    axis1.dot(&forward.cross(&radial)).atan2(forward.dot(&radial))
                } else {
                    0.0
                };
                let mut sols = Vec::with_capacity(4);
                let mut worst = f64::INFINITY;
                for q1 in [q1, q1 + std::f64::consts::PI] {
                    let back = rot_from_angle_axis(&nalgebra::Unit::new_unchecked(*axis1), -q1);
                    match arm.solve(&(centre + back * d)) {
                        Ok(pairs) => sols.extend(pairs.into_iter().map(|[q2, q3]| vec![wrap_angle(q1), q2, q3])),
                        Err(IkError::Unreachable { best_residual, .. }) => worst = worst.min(best_residual),
                        Err(e) => return Err(e),
                    }
                }
                if sols.is_empty() {
                    return Err(IkError::Unreachable { best_residual: worst, best_q: vec![] });
                }
                sols
            }
            Structure::Puma { params, theta0 } => closed_form::puma560(params, target)?
                .into_iter()
                .map(|th| (0..6).map(|i| wrap_angle(th[i] - theta0[i])).collect())
                .collect(),
        })
    }
}

/// The Puma pattern of six standard-DH revolute rows, with the chain's own
/// d1, a2, a3, d3, d4 (d6 folded into the tool).
fn puma(model: &Model) -> Option<(Puma560Params, [f64; 6])> {
    use std::f64::consts::FRAC_PI_2;
    const ALPHA: [f64; 6] = [FRAC_PI_2, 0.0, -FRAC_PI_2, FRAC_PI_2, -FRAC_PI_2, 0.0];
    let (mut a, mut d, mut theta0) = ([0.0; 6], [0.0; 6], [0.0; 6]);
    for (i, j) in model.joints().iter().enumerate() {
        let Placement::StandardDh { a: ai, alpha, d: di, theta } = j.placement else { return None };
        if j.kind != JointKind::Revolute || (alpha - ALPHA[i]).abs() > GEOMETRY_TOL {
            return None;
        }
        (a[i], d[i], theta0[i]) = (ai, di, theta + j.offset);
    }
    let zero = |x: f64| x.abs() <= GEOMETRY_TOL;
    if !(zero(a[0]) && zero(d[1]) && zero(a[3]) && zero(a[4]) && zero(a[5]) && zero(d[4])) {
        return None;
    }
    let params = Puma560Params {
        d1: d[0],
        a2: a[1],
        a3: a[2],
        d3: d[2],
        d4: d[3],
        base: *model.base(),
        tool: Transform::tz(d[5]) * *model.tool(),
    };
    Some((params, theta0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_link_reads_lengths_off_the_geometry() {
        let arm = TwoLink::read(Vector3::zeros(), Vector3::z(), Vector3::new(0.0, 0.5, 0.0), Vector3::z(), Vector3::new(-0.3, 0.5, 0.1))
            .expect("parallel axes");
        assert!((arm.l1 - 0.5).abs() < 1e-15 && (arm.l2 - 0.3).abs() < 1e-15);
        assert!((arm.beta0 - std::f64::consts::FRAC_PI_2).abs() < 1e-15, "hand at right angles to link 1 at q = 0");
        assert!((arm.height - 0.1).abs() < 1e-15);
    }
}
