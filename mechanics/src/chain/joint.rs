//! §3.1 joint and link descriptions of a serial chain: joint type, placement
//! (standard DH, modified DH or a general origin + axis), offset, limits,
//! friction and the inertial parameters of the link the joint moves.

use nalgebra::{Matrix3, Point3, Unit, Vector3};

use crate::transforms::Transform;

/// Joint type (§3.1): the joint variable q is an angle \[rad\] or a displacement \[m\].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the joint axis; q in rad.
    Revolute,
    /// Translation along the joint axis; q in m.
    Prismatic,
}

/// Where a joint sits relative to the previous link frame Σ_{i−1}, and which
/// frame Σ_i it produces (§3.1). The joint variable (q_i + offset) is added to
/// θ (revolute) or d (prismatic) in the DH forms, or applied about/along
/// `axis` after `origin` in the general form.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Placement {
    /// Standard (distal) DH, A_i = Rz(θ_i) Tz(d_i) Tx(a_i) Rx(α_i); the joint
    /// axis is z_{i−1}. Lengths in m, angles in rad.
    StandardDh {
        /// Link length a_i \[m\].
        a: f64,
        /// Link twist α_i \[rad\].
        alpha: f64,
        /// Link offset d_i \[m\] (constant part for a prismatic joint).
        d: f64,
        /// Joint angle θ_i \[rad\] (constant part for a revolute joint).
        theta: f64,
    },
    /// Modified (proximal, Craig) DH, A_i = Rx(α_{i−1}) Tx(a_{i−1}) Rz(θ_i) Tz(d_i);
    /// the joint axis is z_i.
    ModifiedDh {
        /// Previous link length a_{i−1} \[m\].
        a: f64,
        /// Previous link twist α_{i−1} \[rad\].
        alpha: f64,
        /// Link offset d_i \[m\] (constant part for a prismatic joint).
        d: f64,
        /// Joint angle θ_i \[rad\] (constant part for a revolute joint).
        theta: f64,
    },
    /// General placement (as URDF): A_i = origin · Rot(axis, q) or
    /// origin · Trans(axis · q); `axis` is a unit vector in the joint frame
    /// (= Σ_i's axes).
    Origin {
        /// Fixed transform from Σ_{i−1} to the joint frame.
        origin: Transform,
        /// Joint axis in the joint frame (unit).
        axis: Unit<Vector3<f64>>,
    },
}

impl Placement {
    /// Standard DH row (a \[m\], α \[rad\], d \[m\], θ \[rad\]).
    pub fn standard_dh(a: f64, alpha: f64, d: f64, theta: f64) -> Self {
        Placement::StandardDh { a, alpha, d, theta }
    }

    /// Modified DH row (a_{i−1} \[m\], α_{i−1} \[rad\], d_i \[m\], θ_i \[rad\]).
    pub fn modified_dh(a: f64, alpha: f64, d: f64, theta: f64) -> Self {
        Placement::ModifiedDh { a, alpha, d, theta }
    }

    /// General origin transform + axis (normalised here).
    pub fn origin_axis(origin: Transform, axis: Vector3<f64>) -> Self {
        Placement::Origin { origin, axis: Unit::new_normalize(axis) }
    }
}

/// Joint limits (§3, SPEC conventions); ±∞ where a joint has none.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Lowest q [rad or m].
    pub lower: f64,
    /// Highest q [rad or m].
    pub upper: f64,
    /// Largest |q̇| [rad/s or m/s].
    pub velocity: f64,
    /// Largest |τ| [N·m or N].
    pub effort: f64,
}

impl Limits {
    /// Whether the position range [lower, upper] is finite at both ends.
    pub fn is_bounded(&self) -> bool {
        self.lower.is_finite() && self.upper.is_finite()
    }
}

impl Default for Limits {
    /// No limits.
    fn default() -> Self {
        Limits { lower: f64::NEG_INFINITY, upper: f64::INFINITY, velocity: f64::INFINITY, effort: f64::INFINITY }
    }
}

impl Limits {
    /// Position limits only [rad or m].
    pub fn position(lower: f64, upper: f64) -> Self {
        Limits { lower, upper, ..Limits::default() }
    }

    /// Whether `q` lies in [lower, upper] up to `tol`.
    pub fn contains(&self, q: f64, tol: f64) -> bool {
        q >= self.lower - tol && q <= self.upper + tol
    }
}

/// §6 joint friction τ_f = b q̇ + f_c sign(q̇).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Friction {
    /// Viscous coefficient b [N·m·s/rad or N·s/m].
    pub viscous: f64,
    /// Coulomb friction magnitude f_c [N·m or N].
    pub coulomb: f64,
}

/// §6.1 inertial parameters of one link, in its link frame Σ_i: mass, centre of
/// mass, and the inertia tensor about the COM in Σ_i's axes. Any symmetric
/// positive semi-definite tensor is accepted (lumped rotor inertias included).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertial {
    /// Mass m \[kg\] (≥ 0).
    pub mass: f64,
    /// Centre of mass in Σ_i \[m\].
    pub com: Vector3<f64>,
    /// Inertia about the COM, Σ_i axes [kg·m²] (symmetric PSD).
    pub inertia: Matrix3<f64>,
}

impl Default for Inertial {
    /// A massless link.
    fn default() -> Self {
        Inertial { mass: 0.0, com: Vector3::zeros(), inertia: Matrix3::zeros() }
    }
}

impl Inertial {
    /// Mass \[kg\], COM in Σ_i \[m\], inertia about the COM [kg·m²].
    pub fn new(mass: f64, com: Vector3<f64>, inertia: Matrix3<f64>) -> Self {
        Inertial { mass, com, inertia }
    }

    /// Diagonal inertia (Ixx, Iyy, Izz) about the COM [kg·m²].
    pub fn diagonal(mass: f64, com: Vector3<f64>, ixx: f64, iyy: f64, izz: f64) -> Self {
        Inertial { mass, com, inertia: Matrix3::from_diagonal(&Vector3::new(ixx, iyy, izz)) }
    }
}

/// Shape of a link's collision/drawing geometry (URDF `<collision>`
/// conventions), in its own frame [`LinkGeometry::origin`], metres.
#[derive(Debug, Clone, PartialEq)]
pub enum Geometry {
    /// Box with full side lengths along the frame's x, y, z \[m\], centred.
    Box {
        /// Side lengths \[m\].
        size: Vector3<f64>,
    },
    /// Cylinder along the frame's z axis, centred \[m\].
    Cylinder {
        /// Radius \[m\].
        radius: f64,
        /// Length along z \[m\].
        length: f64,
    },
    /// Capsule along z: a cylinder of `length` with hemispherical ends \[m\], centred.
    Capsule {
        /// Radius \[m\].
        radius: f64,
        /// Length of the cylindrical part along z \[m\].
        length: f64,
    },
    /// Sphere at the frame's origin \[m\].
    Sphere {
        /// Radius \[m\].
        radius: f64,
    },
    /// Triangle mesh (vertices in the frame \[m\], triangles as vertex indices).
    Mesh {
        /// Vertices \[m\].
        vertices: Vec<Point3<f64>>,
        /// Triangles (indices into `vertices`).
        triangles: Vec<[u32; 3]>,
    },
}

/// One piece of a link's collision/drawing geometry: a [`Geometry`] placed
/// at `origin` in the link frame Σ_i. Not used by the dynamics (that is
/// [`Inertial`]); the simulation builds its colliders and the frames draw
/// the link from it, falling back to a capsule along the link when a link has none.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkGeometry {
    /// Pose of the shape's frame in Σ_i.
    pub origin: Transform,
    /// The shape.
    pub geometry: Geometry,
}

/// One piece of a link's drawing (URDF `<visual>`, an MJCF visual-only geom;
/// §3.1 model import): a shape placed in the link frame Σ_i and its colour.
/// Drawing only: the simulation collides the link's [`LinkGeometry`], and the
/// dynamics uses its [`Inertial`].
#[derive(Debug, Clone, PartialEq)]
pub struct Visual {
    /// The shape and its pose in Σ_i \[m\].
    pub shape: LinkGeometry,
    /// Colour as red, green, blue, alpha, each in \[0, 1\] (`None`: the
    /// drawing's own colour for the link).
    pub rgba: Option<[f64; 4]>,
}

/// One joint of a serial chain and the link it moves (§3.1): joint i moves
/// link i, whose frame Σ_i it produces from Σ_{i−1}.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Joint name (used in error messages and printouts).
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// DH row or general origin + axis.
    pub placement: Placement,
    /// Offset added to q: θ_i (or d_i) = constant + offset + q_i [rad or m].
    pub offset: f64,
    /// Position, velocity and effort limits.
    pub limits: Limits,
    /// Viscous and Coulomb friction.
    pub friction: Friction,
    /// Inertial parameters of link i in Σ_i.
    pub inertial: Inertial,
    /// Collision/drawing geometry of link i in Σ_i (empty: a capsule along
    /// the link is used).
    pub geometry: Vec<LinkGeometry>,
    /// Visual shapes of link i in Σ_i, with colours: drawn instead of
    /// `geometry` when there are any (drawing only).
    pub visuals: Vec<Visual>,
}

impl Joint {
    /// A revolute joint with no offset, limits, friction or mass.
    pub fn revolute(name: impl Into<String>, placement: Placement) -> Self {
        Joint::new(name, JointKind::Revolute, placement)
    }

    /// A prismatic joint with no offset, limits, friction or mass.
    pub fn prismatic(name: impl Into<String>, placement: Placement) -> Self {
        Joint::new(name, JointKind::Prismatic, placement)
    }

    /// A joint of the given kind with no offset, limits, friction or mass.
    pub fn new(name: impl Into<String>, kind: JointKind, placement: Placement) -> Self {
        Joint {
            name: name.into(),
            kind,
            placement,
            offset: 0.0,
            limits: Limits::default(),
            friction: Friction::default(),
            inertial: Inertial::default(),
            geometry: Vec::new(),
            visuals: Vec::new(),
        }
    }

    /// Sets the joint offset [rad or m].
    pub fn with_offset(mut self, offset: f64) -> Self {
        self.offset = offset;
        self
    }

    /// Sets the position limits [rad or m].
    pub fn with_position_limits(mut self, lower: f64, upper: f64) -> Self {
        self.limits.lower = lower;
        self.limits.upper = upper;
        self
    }

    /// Sets all limits.
    pub fn with_limits(mut self, limits: Limits) -> Self {
        self.limits = limits;
        self
    }

    /// Sets the friction coefficients.
    pub fn with_friction(mut self, friction: Friction) -> Self {
        self.friction = friction;
        self
    }

    /// Sets the inertial parameters of the link this joint moves.
    pub fn with_inertial(mut self, inertial: Inertial) -> Self {
        self.inertial = inertial;
        self
    }

    /// Sets the collision/drawing geometry of the link this joint moves.
    pub fn with_geometry(mut self, geometry: Vec<LinkGeometry>) -> Self {
        self.geometry = geometry;
        self
    }
}

/// A named frame fixed in one link of a chain (URDF links folded by fixed
/// joints, e.g. `tool0`, `flange`, or links behind a locked joint): its pose
/// in the frame Σ_link of the link it is fixed to (§3.1); `link` = 0 for
/// frames fixed to the base Σ0.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Frame (URDF link) name.
    pub name: String,
    /// Index of the chain link it is fixed to: 0 = Σ0, i = Σ_i.
    pub link: usize,
    /// Pose of the frame in Σ_link.
    pub pose: Transform,
}

/// A joint of the source description held at a fixed position (an off-chain
/// branch such as a gripper finger, or a mimic joint following one): its
/// link's mass is folded into chain link `link`; listed for summaries.
#[derive(Debug, Clone, PartialEq)]
pub struct LockedJoint {
    /// Joint name in the source description.
    pub name: String,
    /// Kind of the locked joint.
    pub kind: JointKind,
    /// Position it is held at [rad or m].
    pub position: f64,
    /// Index of the chain link its branch is folded into (0 = Σ0).
    pub link: usize,
    /// Mass of the links moved by this joint (its whole branch) \[kg\].
    pub mass: f64,
}
