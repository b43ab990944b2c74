//! §3.1 the immutable serial-chain [`Model`], its [`ModelBuilder`] and the
//! per-call workspace [`Data`].
//!
//! At build time each joint is specialised into a `Step`: its DH constants
//! (cos α, sin α, …) are precomputed so that forward kinematics is a plain loop
//! of fixed-size 3×3 column operations, one `sin_cos` per joint.

use std::fmt;

use nalgebra::{Matrix3, Matrix6xX, Vector3};

use super::joint::{Frame, Joint, JointKind, LinkGeometry, LockedJoint, Placement, Visual};
use crate::error::ModelError;
use crate::transforms::Transform;

/// Joint placement specialised at model build (private to the crate): the
/// operations that take Σ_{i−1} to Σ_i, with constants precomputed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Step {
    /// Standard DH, revolute: Rz(θ0 + q) Tz(d) Tx(a) Rx(α).
    StdRevolute { theta0: f64, d: f64, a: f64, ca: f64, sa: f64 },
    /// Standard DH, prismatic: Rz(θ) Tz(d0 + q) Tx(a) Rx(α), cos/sin θ precomputed.
    StdPrismatic { ct: f64, st: f64, d0: f64, a: f64, ca: f64, sa: f64 },
    /// Modified DH, revolute: Rx(α) Tx(a) Rz(θ0 + q) Tz(d).
    ModRevolute { ca: f64, sa: f64, a: f64, theta0: f64, d: f64 },
    /// Modified DH, prismatic: Rx(α) Tx(a) Rz(θ) Tz(d0 + q).
    ModPrismatic { ca: f64, sa: f64, a: f64, ct: f64, st: f64, d0: f64 },
    /// General: origin · Rot(axis, q0 + q).
    OriginRevolute { origin: Transform, axis: Vector3<f64>, q0: f64 },
    /// General: origin · Trans(axis (q0 + q)).
    OriginPrismatic { origin: Transform, axis: Vector3<f64>, q0: f64 },
}

/// Right-multiplies `t` by Rz(θ) given (cos θ, sin θ): only the x, y columns change.
#[inline(always)]
fn post_rz(t: &mut Transform, c: f64, s: f64) {
    let x = t.rot.column(0).into_owned();
    let y = t.rot.column(1).into_owned();
    t.rot.set_column(0, &(x * c + y * s));
    t.rot.set_column(1, &(y * c - x * s));
}

/// Right-multiplies `t` by Rx(α) given (cos α, sin α): only the y, z columns change.
#[inline(always)]
fn post_rx(t: &mut Transform, c: f64, s: f64) {
    let y = t.rot.column(1).into_owned();
    let z = t.rot.column(2).into_owned();
    t.rot.set_column(1, &(y * c + z * s));
    t.rot.set_column(2, &(z * c - y * s));
}

/// Right-multiplies `t` by a translation along its own x axis by `a`.
#[inline(always)]
fn post_tx(t: &mut Transform, a: f64) {
    t.pos += t.rot.column(0) * a;
}

/// Right-multiplies `t` by a translation along its own z axis by `d`.
#[inline(always)]
fn post_tz(t: &mut Transform, d: f64) {
    t.pos += t.rot.column(2) * d;
}

/// Rodrigues rotation about a unit axis by (cos, sin).
#[inline(always)]
fn axis_rotation(k: &Vector3<f64>, c: f64, s: f64) -> Matrix3<f64> {
    let v = 1.0 - c;
    let (x, y, z) = (k.x, k.y, k.z);
    Matrix3::new(
        c + x * x * v,
        x * y * v - z * s,
        x * z * v + y * s,
        y * x * v + z * s,
        c + y * y * v,
        y * z * v - x * s,
        z * x * v - y * s,
        z * y * v + x * s,
        c + z * z * v,
    )
}

impl Step {
    /// Takes `t` = pose of Σ_{i−1} to the pose of Σ_i for joint variable `q`;
    /// returns the joint axis (unit, in the frame of `t`) and a point on it.
    #[inline(always)]
    pub(crate) fn apply(&self, t: &mut Transform, q: f64) -> (Vector3<f64>, Vector3<f64>) {
        match *self {
            Step::StdRevolute { theta0, d, a, ca, sa } => {
                let axis = t.rot.column(2).into_owned();
                let point = t.pos;
                let (s, c) = (theta0 + q).sin_cos();
                post_rz(t, c, s);
                post_tz(t, d);
                post_tx(t, a);
                post_rx(t, ca, sa);
                (axis, point)
            }
            Step::StdPrismatic { ct, st, d0, a, ca, sa } => {
                let axis = t.rot.column(2).into_owned();
                let point = t.pos;
                post_rz(t, ct, st);
                post_tz(t, d0 + q);
                post_tx(t, a);
                post_rx(t, ca, sa);
                (axis, point)
            }
            Step::ModRevolute { ca, sa, a, theta0, d } => {
                post_rx(t, ca, sa);
                post_tx(t, a);
                let axis = t.rot.column(2).into_owned();
                let point = t.pos;
                let (s, c) = (theta0 + q).sin_cos();
                post_rz(t, c, s);
                post_tz(t, d);
                (axis, point)
            }
            Step::ModPrismatic { ca, sa, a, ct, st, d0 } => {
                post_rx(t, ca, sa);
                post_tx(t, a);
                let axis = t.rot.column(2).into_owned();
                let point = t.pos;
                post_rz(t, ct, st);
                post_tz(t, d0 + q);
                (axis, point)
            }
            Step::OriginRevolute { origin, axis, q0 } => {
                *t = *t * origin;
                let (s, c) = (q0 + q).sin_cos();
                let world_axis = t.rot * axis;
                t.rot *= axis_rotation(&axis, c, s);
                (world_axis, t.pos)
            }
            Step::OriginPrismatic { origin, axis, q0 } => {
                *t = *t * origin;
                let world_axis = t.rot * axis;
                let point = t.pos;
                t.pos += world_axis * (q0 + q);
                (world_axis, point)
            }
        }
    }

    fn compile(joint: &Joint) -> Step {
        let rev = joint.kind == JointKind::Revolute;
        match joint.placement {
            Placement::StandardDh { a, alpha, d, theta } => {
                let (sa, ca) = alpha.sin_cos();
                if rev {
                    Step::StdRevolute { theta0: theta + joint.offset, d, a, ca, sa }
                } else {
                    let (st, ct) = theta.sin_cos();
                    Step::StdPrismatic { ct, st, d0: d + joint.offset, a, ca, sa }
                }
            }
            Placement::ModifiedDh { a, alpha, d, theta } => {
                let (sa, ca) = alpha.sin_cos();
                if rev {
                    Step::ModRevolute { ca, sa, a, theta0: theta + joint.offset, d }
                } else {
                    let (st, ct) = theta.sin_cos();
                    Step::ModPrismatic { ca, sa, a, ct, st, d0: d + joint.offset }
                }
            }
            Placement::Origin { origin, axis } => {
                if rev {
                    Step::OriginRevolute { origin, axis: axis.into_inner(), q0: joint.offset }
                } else {
                    Step::OriginPrismatic { origin, axis: axis.into_inner(), q0: joint.offset }
                }
            }
        }
    }
}

/// §3.1 an immutable serial chain Σ0 → Σ1 → … → Σn → Σe: joints with their
/// placements, limits, friction and link inertial parameters, plus the base
/// transform (pose of Σ0 in the world/reference frame), the tool transform
/// (pose of the hand Σe in Σn) and gravity. Built by [`ModelBuilder`].
///
/// All poses computed from a model are in the reference frame (the base
/// transform applied), called "Σ0 axes" in the docs when the base is identity.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    name: String,
    joints: Vec<Joint>,
    pub(crate) steps: Vec<Step>,
    base: Transform,
    tool: Transform,
    gravity: Vector3<f64>,
    extras: Extras,
}

/// What a model carries besides its dynamics: named frames, locked joints
/// and the base's geometry and visuals (URDF and MJCF imports fill them;
/// empty otherwise).
#[derive(Debug, Clone, PartialEq, Default)]
struct Extras {
    frames: Vec<Frame>,
    locked: Vec<LockedJoint>,
    base_geometry: Vec<LinkGeometry>,
    base_visuals: Vec<Visual>,
}

/// Builder of a [`Model`] (§3.1): add joints base to tip, set base/tool
/// transforms and gravity, then [`ModelBuilder::build`] checks everything.
#[derive(Debug, Clone)]
pub struct ModelBuilder {
    name: String,
    joints: Vec<Joint>,
    base: Transform,
    tool: Transform,
    gravity: Vector3<f64>,
    extras: Extras,
}

impl ModelBuilder {
    /// An empty chain named `name`, base and tool identity, gravity (0, 0, −9.81) m/s².
    pub fn new(name: impl Into<String>) -> Self {
        ModelBuilder {
            name: name.into(),
            joints: Vec::new(),
            base: Transform::identity(),
            tool: Transform::identity(),
            gravity: Vector3::new(0.0, 0.0, -crate::conventions::STANDARD_GRAVITY),
            extras: Extras::default(),
        }
    }

    /// Appends the next joint (and the link it moves).
    pub fn joint(mut self, joint: Joint) -> Self {
        self.joints.push(joint);
        self
    }

    /// Replaces all joints (e.g. the same chain with adjusted inertials;
    /// frames and locked joints must still refer to valid links).
    pub fn with_joints(mut self, joints: Vec<Joint>) -> Self {
        self.joints = joints;
        self
    }

    /// Sets the base transform: pose of Σ0 in the reference frame.
    pub fn base(mut self, base: Transform) -> Self {
        self.base = base;
        self
    }

    /// Sets the tool transform: pose of the hand Σe in Σn.
    pub fn tool(mut self, tool: Transform) -> Self {
        self.tool = tool;
        self
    }

    /// Sets gravity in the reference frame [m/s²].
    pub fn gravity(mut self, gravity: Vector3<f64>) -> Self {
        self.gravity = gravity;
        self
    }

    /// Adds a named frame fixed in a link (see [`Frame`]).
    pub fn frame(mut self, frame: Frame) -> Self {
        self.extras.frames.push(frame);
        self
    }

    /// Records a joint of the source description held at a fixed position
    /// (see [`LockedJoint`]; its mass must already be in the link's inertial).
    pub fn locked(mut self, locked: LockedJoint) -> Self {
        self.extras.locked.push(locked);
        self
    }

    /// Sets the collision/drawing geometry fixed to the base Σ0.
    pub fn base_geometry(mut self, geometry: Vec<LinkGeometry>) -> Self {
        self.extras.base_geometry = geometry;
        self
    }

    /// Sets the visual shapes fixed to the base Σ0 (drawing only).
    pub fn base_visuals(mut self, visuals: Vec<Visual>) -> Self {
        self.extras.base_visuals = visuals;
        self
    }

    /// Checks every parameter (finite numbers, unit axes, orthonormal
    /// rotations, lower ≤ upper limits, velocity/effort limits > 0, friction ≥ 0,
    /// mass ≥ 0, symmetric PSD inertia) and builds the model. Errors name the
    /// joint and the field.
    pub fn build(self) -> Result<Model, ModelError> {
        if self.joints.is_empty() {
            return Err(ModelError::WrongLength { what: "joints", got: 0, expected: 1 });
        }
        check_transform("base", &self.base)?;
        check_transform("tool", &self.tool)?;
        for (k, &g) in self.gravity.iter().enumerate() {
            crate::error::finite(&format!("gravity[{k}]"), g)?;
        }
        for (i, j) in self.joints.iter().enumerate() {
            check_joint(i + 1, j)?;
        }
        for f in &self.extras.frames {
            if f.link > self.joints.len() {
                return Err(invalid(format!("frame {} link", f.name), f.link as f64, "must be <= the number of joints"));
            }
            check_transform(&format!("frame {} pose", f.name), &f.pose)?;
        }
        let steps = self.joints.iter().map(Step::compile).collect();
        Ok(Model {
            name: self.name,
            joints: self.joints,
            steps,
            base: self.base,
            tool: self.tool,
            gravity: self.gravity,
            extras: self.extras,
        })
    }
}

fn invalid(name: String, value: f64, rule: &'static str) -> ModelError {
    ModelError::InvalidParameter { name, value, rule }
}

fn check_transform(what: &str, t: &Transform) -> Result<(), ModelError> {
    for v in t.rot.iter().chain(t.pos.iter()) {
        crate::error::finite(what, *v)?;
    }
    let err = (t.rot.transpose() * t.rot - Matrix3::identity()).abs().max();
    if err > 1e-9 || t.rot.determinant() < 0.0 {
        return Err(invalid(format!("{what} rotation"), err, "must be orthonormal with det +1"));
    }
    Ok(())
}

#[allow(clippy::neg_cmp_op_on_partial_ord)] // `!(x > 0)` also rejects NaN
fn check_joint(i: usize, j: &Joint) -> Result<(), ModelError> {
    let field = |f: &str| format!("joint {i} ({}) {f}", j.name);
    let fin = |f: &str, v: f64| crate::error::finite(&field(f), v);
    match j.placement {
        Placement::StandardDh { a, alpha, d, theta } | Placement::ModifiedDh { a, alpha, d, theta } => {
            fin("a", a)?;
            fin("alpha", alpha)?;
            fin("d", d)?;
            fin("theta", theta)?;
        }
        Placement::Origin { origin, axis } => {
            check_transform(&field("origin"), &origin)?;
            let n = axis.norm();
            if !n.is_finite() || (n - 1.0).abs() > 1e-9 {
                return Err(invalid(field("axis"), n, "must be a non-zero finite vector"));
            }
        }
    }
    fin("offset", j.offset)?;
    let l = &j.limits;
    if l.lower.is_nan() || l.upper.is_nan() || l.lower > l.upper {
        return Err(invalid(field("limits.lower"), l.lower, "must be <= limits.upper"));
    }
    if !(l.velocity > 0.0) {
        return Err(invalid(field("limits.velocity"), l.velocity, "must be > 0 (infinity for none)"));
    }
    if !(l.effort > 0.0) {
        return Err(invalid(field("limits.effort"), l.effort, "must be > 0 (infinity for none)"));
    }
    crate::error::non_negative(&field("friction.viscous"), j.friction.viscous)?;
    crate::error::non_negative(&field("friction.coulomb"), j.friction.coulomb)?;
    let m = &j.inertial;
    crate::error::non_negative(&field("mass"), m.mass)?;
    for (k, c) in m.com.iter().enumerate() {
        fin(&format!("com[{k}]"), *c)?;
    }
    for v in m.inertia.iter() {
        fin("inertia", *v)?;
    }
    let scale = m.inertia.abs().max().max(1e-300);
    let asym = (m.inertia - m.inertia.transpose()).abs().max();
    if asym > 1e-9 * scale.max(1.0) {
        return Err(invalid(field("inertia"), asym, "must be symmetric"));
    }
    let eig = m.inertia.symmetric_eigenvalues();
    let min = eig.min();
    if min < -1e-12 * scale.max(1.0) {
        return Err(invalid(field("inertia"), min, "must be positive semi-definite (smallest eigenvalue >= 0)"));
    }
    Ok(())
}

impl Model {
    /// Starts a [`ModelBuilder`].
    pub fn builder(name: impl Into<String>) -> ModelBuilder {
        ModelBuilder::new(name)
    }

    /// Model name (e.g. `puma560`).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Number of joints n (= degrees of freedom).
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The joints, base to tip (joint i is `joints()[i − 1]`).
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// Base transform: pose of Σ0 in the reference frame.
    pub fn base(&self) -> &Transform {
        &self.base
    }

    /// Tool transform: pose of the hand Σe in Σn.
    pub fn tool(&self) -> &Transform {
        &self.tool
    }

    /// Gravity in the reference frame [m/s²].
    pub fn gravity(&self) -> &Vector3<f64> {
        &self.gravity
    }

    /// A builder holding this model's parameters, to override some and rebuild.
    pub fn to_builder(&self) -> ModelBuilder {
        ModelBuilder {
            name: self.name.clone(),
            joints: self.joints.clone(),
            base: self.base,
            tool: self.tool,
            gravity: self.gravity,
            extras: self.extras.clone(),
        }
    }

    /// Named frames fixed in the links (URDF links other than the moving
    /// ones, e.g. `tool0`; every link of an imported URDF is one).
    pub fn frames(&self) -> &[Frame] {
        &self.extras.frames
    }

    /// The named frame `name`, if any.
    pub fn frame(&self, name: &str) -> Option<&Frame> {
        self.extras.frames.iter().find(|f| f.name == name)
    }

    /// Joints of the source description held at fixed positions, their mass
    /// folded into the chain (gripper fingers off the chosen path).
    pub fn locked_joints(&self) -> &[LockedJoint] {
        &self.extras.locked
    }

    /// Collision/drawing geometry fixed to the base, in Σ0.
    pub fn base_geometry(&self) -> &[LinkGeometry] {
        &self.extras.base_geometry
    }

    /// Visual shapes fixed to the base, in Σ0, with their colours (drawing only).
    pub fn base_visuals(&self) -> &[Visual] {
        &self.extras.base_visuals
    }

    /// Pose of the named frame in the reference frame for the link frames
    /// of `data` (filled by forward kinematics at the same q).
    pub fn frame_pose(&self, data: &Data, name: &str) -> Option<Transform> {
        self.frame(name).map(|f| data.frames[f.link] * f.pose)
    }

    /// Lower position limits per joint [rad or m].
    pub fn lower_limits(&self) -> Vec<f64> {
        self.joints.iter().map(|j| j.limits.lower).collect()
    }

    /// Upper position limits per joint [rad or m].
    pub fn upper_limits(&self) -> Vec<f64> {
        self.joints.iter().map(|j| j.limits.upper).collect()
    }

    /// Whether every q_i lies within its position limits (up to `tol`).
    pub fn within_limits(&self, q: &[f64], tol: f64) -> bool {
        q.len() == self.dof() && self.joints.iter().zip(q).all(|(j, &qi)| j.limits.contains(qi, tol))
    }

    /// Checks that `q` has n entries (the entry check of every per-call function).
    #[inline]
    pub fn check_q(&self, what: &'static str, q: &[f64]) -> Result<(), ModelError> {
        if q.len() == self.dof() {
            Ok(())
        } else {
            Err(ModelError::WrongLength { what, got: q.len(), expected: self.dof() })
        }
    }

    /// A fresh workspace for this model (same as [`Data::new`]).
    pub fn create_data(&self) -> Data {
        Data::new(self)
    }
}

impl fmt::Display for Model {
    /// Prints the model as its joint table (DH rows or origin + axis).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "{} ({} joints)", self.name, self.dof())?;
        for (i, j) in self.joints.iter().enumerate() {
            let kind = match j.kind {
                JointKind::Revolute => "R",
                JointKind::Prismatic => "P",
            };
            let place = match j.placement {
                Placement::StandardDh { a, alpha, d, theta } => {
                    format!("std DH  a={a:.6} alpha={alpha:.6} d={d:.6} theta={theta:.6}")
                }
                Placement::ModifiedDh { a, alpha, d, theta } => {
                    format!("mod DH  a={a:.6} alpha={alpha:.6} d={d:.6} theta={theta:.6}")
                }
                Placement::Origin { origin, axis } => format!(
                    "origin xyz=({:.6}, {:.6}, {:.6}) axis=({:.4}, {:.4}, {:.4})",
                    origin.pos.x, origin.pos.y, origin.pos.z, axis.x, axis.y, axis.z
                ),
            };
            writeln!(
                f,
                "{:>2} {kind} {:<10} {place} offset={:.6} q∈[{:.4}, {:.4}] m={:.4}",
                i + 1,
                j.name,
                j.offset,
                j.limits.lower,
                j.limits.upper,
                j.inertial.mass
            )?;
        }
        Ok(())
    }
}

/// Per-call workspace of a [`Model`] (Pinocchio's `Data`): created once with
/// [`Data::new`], reused by every call; forward kinematics and Jacobians
/// write here and allocate nothing. Every pose/vector is in the reference
/// frame (base applied).
#[derive(Debug, Clone, PartialEq)]
pub struct Data {
    /// §3.1 link frames: `frames[0]` = Σ0 (the base), `frames[i]` = Σi, i = 1..n.
    pub frames: Vec<Transform>,
    /// Hand frame Σe = base · A1 ⋯ An · tool.
    pub hand: Transform,
    /// Unit axis of joint i (index i − 1), reference-frame axes.
    pub joint_axes: Vec<Vector3<f64>>,
    /// A point on the axis of joint i (index i − 1) \[m\].
    pub joint_points: Vec<Vector3<f64>>,
    /// §4.1 geometric Jacobian of the hand origin, rows [v; ω], reference axes.
    pub jacobian: Matrix6xX<f64>,
    /// §4.3.1 time derivative J̇ of [`Data::jacobian`].
    pub jacobian_dot: Matrix6xX<f64>,
}

impl Data {
    /// Buffers sized for `model`.
    pub fn new(model: &Model) -> Self {
        let n = model.dof();
        Data {
            frames: vec![Transform::identity(); n + 1],
            hand: Transform::identity(),
            joint_axes: vec![Vector3::zeros(); n],
            joint_points: vec![Vector3::zeros(); n],
            jacobian: Matrix6xX::zeros(n),
            jacobian_dot: Matrix6xX::zeros(n),
        }
    }
}
