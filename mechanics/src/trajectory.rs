//! §9 reference trajectories for the controllers of [`crate::control`]:
//! joint-space quintic paths through waypoints ([`QuinticPath`]) and
//! point-to-point moves with quintic or trapezoidal timing ([`JointMove`]);
//! hand-space paths of lines (with orientation interpolation), circles and
//! holds ([`HandPath`]); a desired-force ramp ([`ForceProfile`]); and the
//! guarded move of a contact task ([`GuardedMove`]: approach until the force
//! sensor reads contact, then switch to holding).
//!
//! Every generator samples into a caller-owned buffer ([`JointReference`],
//! [`HandReference`] or the bundle [`Reference`]) and allocates nothing per
//! sample. Hand quantities are in Σ0 axes (the model's reference frame) with
//! the SPEC row order [v; ω]; see [`HandReference`].

use nalgebra::{Matrix3, Unit, Vector3, Vector6};

use crate::error::ModelError;
use crate::transforms::{angle_axis_from_rot, rot_from_angle_axis, Transform};

/// A reference sample: desired position, velocity and acceleration per joint.
#[derive(Debug, Clone, PartialEq)]
pub struct JointReference {
    /// q_d [rad or m].
    pub q: Vec<f64>,
    /// q̇_d [rad/s or m/s].
    pub qd: Vec<f64>,
    /// q̈_d [rad/s² or m/s²].
    pub qdd: Vec<f64>,
}

impl JointReference {
    /// A zero reference for n joints (the buffer a trajectory samples into).
    pub fn zeros(n: usize) -> Self {
        JointReference { q: vec![0.0; n], qd: vec![0.0; n], qdd: vec![0.0; n] }
    }
}

/// Rest-to-rest quintic blend s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ on τ ∈ [0, 1], with its
/// first and second derivatives with respect to τ: zero velocity and
/// acceleration at both ends.
pub fn quintic_blend(tau: f64) -> (f64, f64, f64) {
    let t = tau.clamp(0.0, 1.0);
    let (t2, t3) = (t * t, t * t * t);
    let s = t3 * (10.0 - 15.0 * t + 6.0 * t2);
    let ds = 30.0 * t2 * (1.0 - 2.0 * t + t2);
    let dds = 60.0 * t * (1.0 - 3.0 * t + 2.0 * t2);
    (s, ds, dds)
}

/// Joint trajectory through waypoints q⁰ → q¹ → … with one quintic rest-to-rest
/// segment of `segment_time` seconds between consecutive waypoints; it holds
/// the last waypoint afterwards (and the first one before t = 0).
#[derive(Debug, Clone, PartialEq)]
pub struct QuinticPath {
    waypoints: Vec<Vec<f64>>,
    segment_time: f64,
}

impl QuinticPath {
    /// Checks that there is at least one waypoint, that all have the same length,
    /// all entries are finite, and `segment_time` > 0 \[s\].
    pub fn new(waypoints: Vec<Vec<f64>>, segment_time: f64) -> Result<Self, ModelError> {
        let n = waypoints.first().map(Vec::len).ok_or(ModelError::WrongLength {
            what: "waypoints",
            got: 0,
            expected: 1,
        })?;
        for w in &waypoints {
            if w.len() != n {
                return Err(ModelError::WrongLength { what: "waypoint", got: w.len(), expected: n });
            }
            for &v in w {
                crate::error::finite("waypoint entry", v)?;
            }
        }
        crate::error::positive("segment_time", segment_time)?;
        Ok(QuinticPath { waypoints, segment_time })
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.waypoints[0].len()
    }

    /// Time at which the last waypoint is reached \[s\].
    pub fn duration(&self) -> f64 {
        self.segment_time * (self.waypoints.len() - 1) as f64
    }

    /// Samples the reference at time `t` \[s\] into `out` (no allocation).
    pub fn sample_into(&self, t: f64, out: &mut JointReference) {
        let segments = self.waypoints.len() - 1;
        let (k, tau) = if segments == 0 || t <= 0.0 {
            (0, 0.0)
        } else if t >= self.duration() {
            (segments - 1, 1.0)
        } else {
            let k = ((t / self.segment_time) as usize).min(segments - 1);
            (k, t / self.segment_time - k as f64)
        };
        let a = &self.waypoints[k];
        let b = &self.waypoints[(k + 1).min(segments)];
        let (s, ds, dds) = quintic_blend(tau);
        let tt = self.segment_time;
        for i in 0..a.len() {
            let d = b[i] - a[i];
            out.q[i] = a[i] + d * s;
            out.qd[i] = d * ds / tt;
            out.qdd[i] = d * dds / (tt * tt);
        }
    }
}

// ---------------------------------------------------------------------------
// Reference samples beyond the joint space.
// ---------------------------------------------------------------------------

/// A hand reference sample in Σ0 axes (the model's reference frame), the
/// hand origin's pose and its derivatives in the SPEC twist layout:
/// `velocity` = [v; ω] [m/s; rad/s], `acceleration` = [a; ω̇] [m/s²; rad/s²].
/// The pose error a task-space controller uses is
/// e = [p_d − p; rotation_vector(R_d Rᵀ)] ([`crate::transforms::pose_error`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandReference {
    /// Desired hand position p_d \[m\].
    pub position: Vector3<f64>,
    /// Desired hand orientation R_d (Σe axes in Σ0).
    pub rotation: Matrix3<f64>,
    /// Desired twist [v_d; ω_d] [m/s; rad/s].
    pub velocity: Vector6<f64>,
    /// Desired acceleration [a_d; ω̇_d] [m/s²; rad/s²].
    pub acceleration: Vector6<f64>,
}

impl HandReference {
    /// Holding `pose` at rest (zero velocity and acceleration).
    pub fn hold(pose: &Transform) -> Self {
        HandReference { position: pose.pos, rotation: pose.rot, velocity: Vector6::zeros(), acceleration: Vector6::zeros() }
    }

    /// The desired pose as a [`Transform`].
    pub fn pose(&self) -> Transform {
        Transform::new(self.rotation, self.position)
    }
}

impl Default for HandReference {
    /// Identity pose at the origin, at rest.
    fn default() -> Self {
        HandReference::hold(&Transform::identity())
    }
}

/// §9 everything a controller may be asked to follow in one tick: a joint
/// sample (for joint-space laws), a hand sample (for task-space laws) and the
/// desired hand wrench `force` = [f_d; n_d] [N; N·m] that the **hand exerts on
/// the environment**, at the hand origin, Σ0 axes (the sign of the force
/// sensor reading, [`crate::control::SensedState::wrench`]). A controller
/// reads only the parts its law uses ([`crate::control::Controller`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Reference {
    /// Joint reference (q_d, q̇_d, q̈_d), n entries each.
    pub joint: JointReference,
    /// Hand reference (pose, twist, acceleration), Σ0.
    pub hand: HandReference,
    /// Desired wrench the hand exerts on the environment [N; N·m], Σ0.
    pub force: Vector6<f64>,
}

impl Reference {
    /// A zero reference for n joints (hand at the identity pose, no force).
    pub fn zeros(n: usize) -> Self {
        Reference { joint: JointReference::zeros(n), hand: HandReference::default(), force: Vector6::zeros() }
    }
}

// ---------------------------------------------------------------------------
// Time scaling.
// ---------------------------------------------------------------------------

/// §9 a rest-to-rest time scaling s(t) from 0 to 1 with its derivatives
/// ṡ [1/s] and s̈ [1/s²]; a path p(s) sampled through it starts and ends at rest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TimeScaling {
    /// Quintic s = 10τ³ − 15τ⁴ + 6τ⁵, τ = t / T ([`quintic_blend`]); peak
    /// ṡ = 1.875 / T, peak |s̈| = 5.7735 / T².
    Quintic {
        /// Duration T \[s\].
        duration: f64,
    },
    /// Trapezoidal velocity: constant acceleration `accel` to the cruise rate
    /// `rate`, cruise, constant deceleration (a triangle when the cruise rate is
    /// not reached: then the peak rate is √accel).
    Trapezoid {
        /// Cruise rate ṡ_max [1/s].
        rate: f64,
        /// Acceleration s̈_max [1/s²].
        accel: f64,
        /// Acceleration time t_a \[s\].
        t_acc: f64,
        /// Total duration T \[s\].
        duration: f64,
    },
}

impl TimeScaling {
    /// Quintic scaling of `duration` > 0 \[s\].
    pub fn quintic(duration: f64) -> Result<Self, ModelError> {
        crate::error::positive("duration", duration)?;
        Ok(TimeScaling::Quintic { duration })
    }

    /// Trapezoidal scaling of a path of length `distance` ≥ 0 (any unit L) with
    /// speed limit `v_max` > 0 [L/s] and acceleration limit `a_max` > 0 [L/s²]:
    /// the shortest-time trapezoid (triangle if the distance is too short to
    /// reach v_max). A zero distance gives a zero-duration scaling (s = 1).
    pub fn trapezoid(distance: f64, v_max: f64, a_max: f64) -> Result<Self, ModelError> {
        crate::error::non_negative("distance", distance)?;
        crate::error::positive("v_max", v_max)?;
        crate::error::positive("a_max", a_max)?;
        if distance == 0.0 {
            return Ok(TimeScaling::Trapezoid { rate: 0.0, accel: 0.0, t_acc: 0.0, duration: 0.0 });
        }
        Ok(Self::normalised_trapezoid(v_max / distance, a_max / distance))
    }

    /// Trapezoid in normalised units (distance 1): cruise rate `rate` [1/s], acceleration `accel` [1/s²].
    fn normalised_trapezoid(rate: f64, accel: f64) -> Self {
        if rate * rate / accel >= 1.0 {
            // Triangle: accelerate for half the distance.
            let t_acc = (1.0 / accel).sqrt();
            TimeScaling::Trapezoid { rate: accel * t_acc, accel, t_acc, duration: 2.0 * t_acc }
        } else {
            let t_acc = rate / accel;
            TimeScaling::Trapezoid { rate, accel, t_acc, duration: 1.0 / rate + t_acc }
        }
    }

    /// Duration T \[s\].
    pub fn duration(&self) -> f64 {
        match *self {
            TimeScaling::Quintic { duration } | TimeScaling::Trapezoid { duration, .. } => duration,
        }
    }

    /// (s, ṡ, s̈) at time `t` \[s\] after the start; s = 0 before, 1 after.
    #[inline]
    pub fn sample(&self, t: f64) -> (f64, f64, f64) {
        match *self {
            TimeScaling::Quintic { duration } => {
                if t <= 0.0 {
                    return (0.0, 0.0, 0.0);
                }
                if t >= duration {
                    return (1.0, 0.0, 0.0);
                }
                let (s, ds, dds) = quintic_blend(t / duration);
                (s, ds / duration, dds / (duration * duration))
            }
            TimeScaling::Trapezoid { rate, accel, t_acc, duration } => {
                if t <= 0.0 {
                    return (0.0, 0.0, 0.0);
                }
                if t >= duration {
                    return (1.0, 0.0, 0.0);
                }
                if t < t_acc {
                    (0.5 * accel * t * t, accel * t, accel)
                } else if t <= duration - t_acc {
                    (0.5 * accel * t_acc * t_acc + rate * (t - t_acc), rate, 0.0)
                } else {
                    let r = duration - t;
                    (1.0 - 0.5 * accel * r * r, accel * r, -accel)
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------
// Joint moves.
// ---------------------------------------------------------------------------

/// §9 joint-space point-to-point move q(t) = q⁰ + s(t) (q¹ − q⁰), all joints
/// on one time scaling (they start and stop together); holds q⁰ before
/// `start` and q¹ after the end.
#[derive(Debug, Clone, PartialEq)]
pub struct JointMove {
    from: Vec<f64>,
    to: Vec<f64>,
    start: f64,
    scaling: TimeScaling,
}

fn check_pair(from: &[f64], to: &[f64]) -> Result<(), ModelError> {
    if from.len() != to.len() {
        return Err(ModelError::WrongLength { what: "to", got: to.len(), expected: from.len() });
    }
    for &v in from.iter().chain(to) {
        crate::error::finite("joint move entry", v)?;
    }
    Ok(())
}

impl JointMove {
    /// Quintic rest-to-rest move of `duration` > 0 \[s\].
    pub fn quintic(from: Vec<f64>, to: Vec<f64>, duration: f64) -> Result<Self, ModelError> {
        check_pair(&from, &to)?;
        Ok(JointMove { from, to, start: 0.0, scaling: TimeScaling::quintic(duration)? })
    }

    /// Synchronised trapezoidal move: the shortest common trapezoid with which
    /// every joint i keeps |q̇_i| ≤ `v_max[i]` [rad/s or m/s] and |q̈_i| ≤
    /// `a_max[i]` [rad/s² or m/s²] (the normalised cruise rate and
    /// acceleration are the minima of v_max,i / |Δq_i| and a_max,i / |Δq_i|).
    pub fn trapezoid(from: Vec<f64>, to: Vec<f64>, v_max: &[f64], a_max: &[f64]) -> Result<Self, ModelError> {
        check_pair(&from, &to)?;
        let n = from.len();
        if v_max.len() != n {
            return Err(ModelError::WrongLength { what: "v_max", got: v_max.len(), expected: n });
        }
        if a_max.len() != n {
            return Err(ModelError::WrongLength { what: "a_max", got: a_max.len(), expected: n });
        }
        let (mut rate, mut accel) = (f64::INFINITY, f64::INFINITY);
        for i in 0..n {
            crate::error::positive("v_max", v_max[i])?;
            crate::error::positive("a_max", a_max[i])?;
            let d = (to[i] - from[i]).abs();
            if d > 0.0 {
                rate = rate.min(v_max[i] / d);
                accel = accel.min(a_max[i] / d);
            }
        }
        let scaling = if rate.is_finite() {
            TimeScaling::normalised_trapezoid(rate, accel)
        } else {
            TimeScaling::Trapezoid { rate: 0.0, accel: 0.0, t_acc: 0.0, duration: 0.0 }
        };
        Ok(JointMove { from, to, start: 0.0, scaling })
    }

    /// The same move starting at `start` \[s\] instead of 0.
    pub fn starting_at(mut self, start: f64) -> Self {
        self.start = start;
        self
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.from.len()
    }

    /// Time at which the move ends \[s\].
    pub fn end_time(&self) -> f64 {
        self.start + self.scaling.duration()
    }

    /// The time scaling used.
    pub fn scaling(&self) -> &TimeScaling {
        &self.scaling
    }

    /// Samples the move at time `t` \[s\] into `out` (no allocation).
    pub fn sample_into(&self, t: f64, out: &mut JointReference) {
        let (s, ds, dds) = self.scaling.sample(t - self.start);
        for i in 0..self.from.len() {
            let d = self.to[i] - self.from[i];
            out.q[i] = self.from[i] + d * s;
            out.qd[i] = d * ds;
            out.qdd[i] = d * dds;
        }
    }
}

// ---------------------------------------------------------------------------
// Hand paths.
// ---------------------------------------------------------------------------

/// How long a hand segment takes: a fixed-duration quintic, or the
/// shortest trapezoid for a path-speed limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Timing {
    /// Quintic rest-to-rest of the given duration \[s\].
    Quintic(f64),
    /// Trapezoid with path speed ≤ `v_max` and path acceleration ≤ `a_max`
    /// along the segment's length [m/s, m/s²]; a pure rotation (zero length)
    /// uses its rotation angle instead, the limits then in rad/s and rad/s².
    Trapezoid {
        /// Speed limit [m/s] (rad/s for a pure rotation).
        v_max: f64,
        /// Acceleration limit [m/s²] (rad/s² for a pure rotation).
        a_max: f64,
    },
}

impl Timing {
    fn scaling(&self, length: f64) -> Result<TimeScaling, ModelError> {
        match *self {
            Timing::Quintic(t) => TimeScaling::quintic(t),
            Timing::Trapezoid { v_max, a_max } => TimeScaling::trapezoid(length, v_max, a_max),
        }
    }
}

/// One piece of a [`HandPath`] (Σ0 axes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HandSegment {
    /// Straight line p(s) = p0 + s (p1 − p0) with the orientation turning
    /// about one fixed axis: R(s) = R0 Rot(k, s φ), R0ᵀ R1 = Rot(k, φ)
    /// (k in Σ(R0) axes), so ω = R0 k φ ṡ.
    Line {
        /// Start position \[m\].
        p0: Vector3<f64>,
        /// End position \[m\].
        p1: Vector3<f64>,
        /// Start orientation.
        r0: Matrix3<f64>,
        /// Rotation axis k in R0's axes (unit).
        axis: Vector3<f64>,
        /// Rotation angle φ ∈ [0, π] \[rad\].
        angle: f64,
    },
    /// Circular arc about `center` in the plane spanned by the unit vectors
    /// `u` (centre → start) and `w` (start direction of travel), radius r:
    /// p(θ) = c + r (cos θ u + sin θ w), θ = s · sweep; orientation constant.
    Circle {
        /// Centre c \[m\].
        center: Vector3<f64>,
        /// Unit vector from the centre to the start point.
        u: Vector3<f64>,
        /// Unit vector along the start direction of travel (⊥ u).
        w: Vector3<f64>,
        /// Radius r \[m\].
        radius: f64,
        /// Swept angle \[rad\] (> 0; the sense is given by `w`).
        sweep: f64,
        /// Constant orientation.
        rotation: Matrix3<f64>,
    },
    /// Hold a pose at rest.
    Hold {
        /// Held position \[m\].
        position: Vector3<f64>,
        /// Held orientation.
        rotation: Matrix3<f64>,
    },
}

impl HandSegment {
    /// Pose, twist and acceleration at path parameter (s, ṡ, s̈).
    fn sample(&self, (s, ds, dds): (f64, f64, f64), out: &mut HandReference) {
        match *self {
            HandSegment::Line { p0, p1, r0, axis, angle } => {
                let d = p1 - p0;
                out.position = p0 + d * s;
                let w_axis = r0 * axis;
                out.rotation = if angle == 0.0 {
                    r0
                } else {
                    r0 * rot_from_angle_axis(&Unit::new_unchecked(axis), s * angle)
                };
                let v = d * ds;
                let w = w_axis * (angle * ds);
                let a = d * dds;
                let wd = w_axis * (angle * dds);
                out.velocity = Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z);
                out.acceleration = Vector6::new(a.x, a.y, a.z, wd.x, wd.y, wd.z);
            }
            HandSegment::Circle { center, u, w, radius, sweep, rotation } => {
                let th = s * sweep;
                let (thd, thdd) = (ds * sweep, dds * sweep);
                let (sn, cs) = th.sin_cos();
                let radial = u * cs + w * sn; // unit, centre → point
                let tangent = w * cs - u * sn;
                out.position = center + radial * radius;
                out.rotation = rotation;
                let v = tangent * (radius * thd);
                let a = tangent * (radius * thdd) - radial * (radius * thd * thd);
                out.velocity = Vector6::new(v.x, v.y, v.z, 0.0, 0.0, 0.0);
                out.acceleration = Vector6::new(a.x, a.y, a.z, 0.0, 0.0, 0.0);
            }
            HandSegment::Hold { position, rotation } => {
                out.position = position;
                out.rotation = rotation;
                out.velocity = Vector6::zeros();
                out.acceleration = Vector6::zeros();
            }
        }
    }

    /// End pose of the segment.
    fn end(&self) -> (Vector3<f64>, Matrix3<f64>) {
        let mut r = HandReference::default();
        self.sample((1.0, 0.0, 0.0), &mut r);
        (r.position, r.rotation)
    }
}

/// §9 hand trajectory: consecutive [`HandSegment`]s (lines, circles, holds),
/// each rest-to-rest on its own [`TimeScaling`], built from a start pose.
/// Before t = 0 it holds the start pose; after the last segment, the end pose.
///
/// ```
/// # use mechanics::trajectory::{HandPath, Timing};
/// # use mechanics::transforms::Transform;
/// # use nalgebra::Vector3;
/// let start = Transform::translation(0.5, 0.0, 0.0);
/// let path = HandPath::starting_at(&start)
///     .line_to(&Transform::translation(0.5, 0.2, 0.0), Timing::Trapezoid { v_max: 0.1, a_max: 0.5 }).unwrap()
///     .hold(1.0).unwrap()
///     .circle(Vector3::new(0.4, 0.2, 0.0), Vector3::z(), std::f64::consts::PI, Timing::Quintic(2.0)).unwrap();
/// assert!(path.duration() > 5.0);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct HandPath {
    start_pose: Transform,
    segments: Vec<(f64, TimeScaling, HandSegment)>,
    end: f64,
}

impl HandPath {
    /// An empty path at `start` (holds it forever until segments are added).
    pub fn starting_at(start: &Transform) -> Self {
        HandPath { start_pose: *start, segments: Vec::new(), end: 0.0 }
    }

    /// End pose of the path so far.
    pub fn end_pose(&self) -> Transform {
        match self.segments.last() {
            Some((_, _, seg)) => {
                let (p, r) = seg.end();
                Transform::new(r, p)
            }
            None => self.start_pose,
        }
    }

    fn push(mut self, scaling: TimeScaling, seg: HandSegment) -> Self {
        self.segments.push((self.end, scaling, seg));
        self.end += scaling.duration();
        self
    }

    /// Appends a straight line (and orientation interpolation about one axis)
    /// from the current end pose to `target`.
    pub fn line_to(self, target: &Transform, timing: Timing) -> Result<Self, ModelError> {
        for v in target.pos.iter().chain(target.rot.iter()) {
            crate::error::finite("line target", *v)?;
        }
        let from = self.end_pose();
        let rel = from.rot.transpose() * target.rot;
        let (axis, angle) = match angle_axis_from_rot(&rel) {
            Some((k, a)) => (k.into_inner(), a),
            None => (Vector3::z(), 0.0),
        };
        let length = (target.pos - from.pos).norm();
        let scaling = timing.scaling(if length > 0.0 { length } else { angle })?;
        Ok(self.push(scaling, HandSegment::Line { p0: from.pos, p1: target.pos, r0: from.rot, axis, angle }))
    }

    /// Appends a circular arc from the current end position about `center`
    /// \[m\], turning by `sweep` \[rad\] (≠ 0) right-handedly about `normal`
    /// (a negative sweep turns the other way); the orientation stays the
    /// current one. `normal` must be non-zero and the start point must not lie
    /// on the axis through `center` along `normal`.
    pub fn circle(self, center: Vector3<f64>, normal: Vector3<f64>, sweep: f64, timing: Timing) -> Result<Self, ModelError> {
        crate::error::finite("sweep", sweep)?;
        if sweep == 0.0 {
            return Err(ModelError::InvalidParameter { name: "sweep".into(), value: 0.0, rule: "must be non-zero" });
        }
        let nn = normal.norm();
        crate::error::positive("circle normal length", nn)?;
        let from = self.end_pose();
        let k = normal / nn;
        let r_vec = from.pos - center;
        let radial = r_vec - k * k.dot(&r_vec);
        let radius = radial.norm();
        crate::error::positive("circle radius (start point off the axis)", radius)?;
        let u = radial / radius;
        let w = k.cross(&u) * sweep.signum();
        // Put the start point exactly on the circle's plane through `center`.
        let center = center + k * k.dot(&r_vec);
        let scaling = timing.scaling(radius * sweep.abs())?;
        Ok(self.push(
            scaling,
            HandSegment::Circle { center, u, w, radius, sweep: sweep.abs(), rotation: from.rot },
        ))
    }

    /// Appends a hold of the current end pose for `duration` ≥ 0 \[s\].
    pub fn hold(self, duration: f64) -> Result<Self, ModelError> {
        crate::error::non_negative("hold duration", duration)?;
        let from = self.end_pose();
        let scaling = if duration > 0.0 {
            TimeScaling::quintic(duration)?
        } else {
            TimeScaling::Trapezoid { rate: 0.0, accel: 0.0, t_acc: 0.0, duration: 0.0 }
        };
        Ok(self.push(scaling, HandSegment::Hold { position: from.pos, rotation: from.rot }))
    }

    /// The segments with their start times \[s\].
    pub fn segments(&self) -> impl Iterator<Item = (f64, &HandSegment)> {
        self.segments.iter().map(|(t, _, s)| (*t, s))
    }

    /// Time at which the last segment ends \[s\].
    pub fn duration(&self) -> f64 {
        self.end
    }

    /// Samples the path at time `t` \[s\] into `out` (no allocation).
    pub fn sample_into(&self, t: f64, out: &mut HandReference) {
        if self.segments.is_empty() || t < 0.0 {
            *out = HandReference::hold(&self.start_pose);
            return;
        }
        // Last segment that starts at or before t.
        let k = self.segments.partition_point(|(t0, _, _)| *t0 <= t).saturating_sub(1);
        let (t0, scaling, seg) = &self.segments[k];
        seg.sample(scaling.sample(t - t0), out);
    }
}

// ---------------------------------------------------------------------------
// Force reference and guarded move.
// ---------------------------------------------------------------------------

/// §9 desired hand wrench ramped from zero to `target` ([N; N·m], exerted by
/// the hand on the environment, Σ0) with a quintic blend over `ramp` seconds
/// starting at `start`, then held.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceProfile {
    /// Final wrench [N; N·m].
    pub target: Vector6<f64>,
    /// Ramp start \[s\].
    pub start: f64,
    /// Ramp duration \[s\] (0 = step).
    pub ramp: f64,
}

impl ForceProfile {
    /// The wrench at time `t` \[s\].
    pub fn sample(&self, t: f64) -> Vector6<f64> {
        let tt = t - self.start;
        if tt < 0.0 {
            Vector6::zeros()
        } else if self.ramp <= 0.0 || tt >= self.ramp {
            self.target
        } else {
            self.target * quintic_blend(tt / self.ramp).0
        }
    }
}

/// Phase of a [`GuardedMove`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GuardPhase {
    /// Moving along the approach direction, no contact yet.
    Approach,
    /// Contact detected at time `t` \[s\] with the reference at `position` \[m\]:
    /// the reference now holds there (plus the press depth) and ramps the force.
    Contact {
        /// Time of the switch \[s\].
        t: f64,
        /// Reference position latched at the switch \[m\].
        position: Vector3<f64>,
    },
    /// Travelled `max_travel` without contact: holding at the end of travel.
    Missed {
        /// Time at which the travel ended \[s\].
        t: f64,
    },
}

/// §9 guarded move (move until contact, then hold): the hand reference
/// approaches from `start` along the unit direction `d` with a trapezoidal
/// speed profile (`speed` [m/s], `accel` [m/s²]) for at most `max_travel` \[m\].
/// At the first tick at which the sensed force along d, fᵀd (the force the
/// hand exerts on the environment, Σ0), reaches `threshold` \[N\], it
/// **switches**: the hand reference holds the position it had at that tick,
/// moved by `press_depth` \[m\] along d (a reference penetration for impedance
/// or stiffness control; 0 to hold), and the force reference ramps from 0 to
/// `hold_force` · d \[N\] over `force_ramp` \[s\] (for force or hybrid control).
/// Orientation stays `rotation`. Stateful: [`GuardedMove::reset`] restarts it.
#[derive(Debug, Clone, PartialEq)]
pub struct GuardedMove {
    start: Vector3<f64>,
    rotation: Matrix3<f64>,
    direction: Vector3<f64>,
    travel: TimeScaling,
    max_travel: f64,
    /// Contact threshold on fᵀd \[N\] (> 0).
    pub threshold: f64,
    /// Hold position offset along d after contact \[m\].
    pub press_depth: f64,
    /// Force held along d after contact \[N\].
    pub hold_force: f64,
    /// Duration of the force ramp after contact \[s\].
    pub force_ramp: f64,
    phase: GuardPhase,
}

impl GuardedMove {
    /// A guarded move from `start` (pose: position and the held orientation)
    /// along `direction` (non-zero; normalised) at `speed` [m/s] with
    /// acceleration `accel` [m/s²] for at most `max_travel` \[m\], switching when
    /// fᵀd ≥ `threshold` \[N\]. Press depth, hold force and ramp start at 0;
    /// set the public fields to change them.
    pub fn new(
        start: &Transform,
        direction: Vector3<f64>,
        speed: f64,
        accel: f64,
        max_travel: f64,
        threshold: f64,
    ) -> Result<Self, ModelError> {
        let n = direction.norm();
        crate::error::positive("direction length", n)?;
        crate::error::positive("threshold", threshold)?;
        crate::error::positive("max_travel", max_travel)?;
        Ok(GuardedMove {
            start: start.pos,
            rotation: start.rot,
            direction: direction / n,
            travel: TimeScaling::trapezoid(max_travel, speed, accel)?,
            max_travel,
            threshold,
            press_depth: 0.0,
            hold_force: 0.0,
            force_ramp: 0.0,
            phase: GuardPhase::Approach,
        })
    }

    /// Unit approach direction d (Σ0).
    pub fn direction(&self) -> Vector3<f64> {
        self.direction
    }

    /// Current phase.
    pub fn phase(&self) -> GuardPhase {
        self.phase
    }

    /// Back to the approach phase.
    pub fn reset(&mut self) {
        self.phase = GuardPhase::Approach;
    }

    /// One tick at time `t` \[s\] with the sensed wrench `wrench` (hand on the
    /// environment, Σ0; `None` = no sensor, never switches): first checks the
    /// contact condition fᵀd ≥ threshold (switching at this tick), then writes
    /// the hand and force parts of `out` (the joint part is left alone).
    /// Returns the phase after the check.
    pub fn update(&mut self, t: f64, wrench: Option<&Vector6<f64>>, out: &mut Reference) -> GuardPhase {
        let d = self.direction;
        if let GuardPhase::Approach = self.phase {
            let f_along = wrench.map_or(0.0, |w| w.fixed_rows::<3>(0).dot(&d));
            if f_along >= self.threshold {
                let (s, _, _) = self.travel.sample(t);
                self.phase = GuardPhase::Contact { t, position: self.start + d * (s * self.max_travel) };
            } else if t >= self.travel.duration() {
                self.phase = GuardPhase::Missed { t: self.travel.duration() };
            }
        }
        out.hand.rotation = self.rotation;
        match self.phase {
            GuardPhase::Approach | GuardPhase::Missed { .. } => {
                let (s, ds, dds) = self.travel.sample(t);
                let l = self.max_travel;
                out.hand.position = self.start + d * (s * l);
                let (v, a) = (d * (ds * l), d * (dds * l));
                out.hand.velocity = Vector6::new(v.x, v.y, v.z, 0.0, 0.0, 0.0);
                out.hand.acceleration = Vector6::new(a.x, a.y, a.z, 0.0, 0.0, 0.0);
                out.force = Vector6::zeros();
            }
            GuardPhase::Contact { t: tc, position } => {
                out.hand.position = position + d * self.press_depth;
                out.hand.velocity = Vector6::zeros();
                out.hand.acceleration = Vector6::zeros();
                let f = d * self.hold_force;
                let profile = ForceProfile { target: Vector6::new(f.x, f.y, f.z, 0.0, 0.0, 0.0), start: tc, ramp: self.force_ramp };
                out.force = profile.sample(t);
            }
        }
        self.phase
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quintic_derivatives_match_finite_differences() {
        let path = QuinticPath::new(vec![vec![0.1, -0.4], vec![1.2, 0.7], vec![0.0, 0.0]], 0.8).unwrap();
        let (mut a, mut b, mut c) = (JointReference::zeros(2), JointReference::zeros(2), JointReference::zeros(2));
        let h = 1e-6;
        for &t in &[0.13, 0.4, 0.79, 1.1, 1.55] {
            path.sample_into(t - h, &mut a);
            path.sample_into(t, &mut b);
            path.sample_into(t + h, &mut c);
            for i in 0..2 {
                assert!(((c.q[i] - a.q[i]) / (2.0 * h) - b.qd[i]).abs() < 1e-6);
                assert!(((c.qd[i] - a.qd[i]) / (2.0 * h) - b.qdd[i]).abs() < 1e-4);
            }
        }
        path.sample_into(0.8, &mut b);
        assert!((b.q[0] - 1.2).abs() < 1e-15 && b.qd[0].abs() < 1e-12 && b.qdd[0].abs() < 1e-9);
        path.sample_into(5.0, &mut b);
        assert_eq!(b.q, vec![0.0, 0.0]);
    }
}
