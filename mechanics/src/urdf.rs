//! URDF import (§3.1 general joint placement): a robot tree becomes the
//! serial chain from a root link to a chosen tip link.
//!
//! - **Chain.** The chain is the path root → tip ([`UrdfOptions::root`],
//!   [`UrdfOptions::tip`]); revolute, continuous and prismatic joints on it
//!   become [`Placement::Origin`] joints, fixed joints on it are folded (their
//!   transform into the next joint's origin or the tool, their link's inertial
//!   and geometry into the parent link). Without a tip, the one leaf link with
//!   a moving joint on its path is the tip; if there are several, the error
//!   lists them ([`UrdfError::NoTip`]). The tip link's frame is the hand Σe.
//! - **Off-chain branches.** A branch hanging off a chain link (a fixed
//!   `tool0` frame, a camera, a gripper's fingers) is folded into that link:
//!   fixed joints as they are, moving joints locked at a position
//!   ([`UrdfOptions::locked`], default 0; a mimic joint follows its locked
//!   leader, q = multiplier · q_leader + offset). Locked joints are listed in
//!   [`Model::locked_joints`]. Branches fixed to the root move into
//!   [`Model::base_geometry`] (their mass is carried by the fixed base).
//! - **Named frames.** Every link of the used tree is a [`Model::frames`]
//!   entry (its pose in the chain link it is fixed to), so `tool0`, `flange`
//!   or a sensor link can be asked for by name.
//! - **Mimic joints on the chain are refused** ([`UrdfError::MimicOnChain`]):
//!   a coupled joint has no coordinate of its own, which the chain's one
//!   q per joint cannot express; choose a tip whose path avoids it.
//! - **Geometry.** Each link's `<collision>` shapes (box, cylinder, capsule,
//!   sphere, and meshes — STL, OBJ, COLLADA — with their `scale`) become its
//!   [`crate::chain::LinkGeometry`]. Mesh URLs are resolved by
//!   [`crate::package::PackagePaths`] (`package://`, `file://`, relative to the
//!   URDF file). A mesh that cannot be found or read, and a degenerate shape
//!   (zero radius, zero-size box), is skipped with a warning
//!   ([`UrdfImport::warnings`]): geometry never blocks the kinematics and
//!   dynamics. `<visual>` elements (the same shapes, and glTF meshes) become
//!   [`crate::chain::Visual`]s for drawing, coloured by their `<material>`
//!   (inline or robot-level by name), else by the mesh file's own colours; a
//!   visual that cannot be read is skipped (one summary warning) and its
//!   link is drawn from its collision shapes.
//! - **Limits and dynamics.** `<limit lower upper velocity effort>` become
//!   [`Limits`] (a revolute joint without `<limit>` gets a warning);
//!   `<dynamics damping friction>` become [`Friction`] (viscous, Coulomb).

use std::collections::{HashMap, HashSet};
use std::path::Path;

use nalgebra::{Matrix3, Point3, Unit, Vector3};
use thiserror::Error;

use crate::chain::{
    Frame, Friction, Geometry, Inertial, Joint, JointKind, LinkGeometry, Limits, LockedJoint, Model, Placement, Visual,
};
use crate::error::ModelError;
use crate::package::PackagePaths;
use crate::transforms::{rot_from_angle_axis, rot_from_rpy, Rpy, Transform};

/// Why a URDF could not be turned into a serial-chain [`Model`].
#[derive(Debug, Clone, PartialEq, Error)]
pub enum UrdfError {
    /// The file could not be read or parsed as URDF.
    #[error("cannot parse URDF {source_name}: {message}")]
    Parse {
        /// File path or `<string>`.
        source_name: String,
        /// The parser's message.
        message: String,
    },
    /// The tree has several leaf links with moving joints and no tip was chosen.
    #[error("the robot tree branches below `{root}`: choose the tip link with --tip LINK (scene: mechanism.tip = \"LINK\"); candidate tips: {}", candidates.join(", "))]
    NoTip {
        /// The chain's root link.
        root: String,
        /// Candidate tips, each as `link (n joints)`.
        candidates: Vec<String>,
    },
    /// `root` or `tip` names no link of the tree.
    #[error("{option} link `{link}` is not in the robot; links: {}", links.join(", "))]
    UnknownOptionLink {
        /// `root` or `tip`.
        option: &'static str,
        /// The name given.
        link: String,
        /// The robot's links.
        links: Vec<String>,
    },
    /// The tip is not below the root, or the path holds no moving joint.
    #[error("no serial chain from `{root}` to `{tip}`: {reason}")]
    NoChain {
        /// Root link.
        root: String,
        /// Tip link.
        tip: String,
        /// Why.
        reason: String,
    },
    /// A mimic joint lies on the chain.
    #[error("joint `{joint}` on the chain mimics `{leader}`: coupled (mimic) joints on the chain are not supported; choose a tip whose path avoids it")]
    MimicOnChain {
        /// The mimic joint.
        joint: String,
        /// The joint it follows.
        leader: String,
    },
    /// An off-chain mimic joint follows a chain joint (it cannot be locked).
    #[error("off-chain joint `{joint}` mimics chain joint `{leader}`: it cannot be locked while its leader moves; choose a tip whose path includes it or excludes `{leader}`")]
    MimicOfChainJoint {
        /// The mimic joint.
        joint: String,
        /// The chain joint it follows.
        leader: String,
    },
    /// A locked position names no off-chain moving joint.
    #[error("locked joint `{joint}`: {reason}")]
    BadLock {
        /// The name given.
        joint: String,
        /// Why.
        reason: String,
    },
    /// A link is the child of several joints, or the joints form a cycle.
    #[error("closed loop at link `{link}` (joints {}): only open trees are supported", joints.join(", "))]
    ClosedLoop {
        /// A link on the loop.
        link: String,
        /// The joints involved.
        joints: Vec<String>,
    },
    /// Not exactly one root link (a link that is no joint's child) and no root chosen.
    #[error("expected exactly one root link, found {}: [{}]; choose one with --root LINK (scene: mechanism.root)", roots.len(), roots.join(", "))]
    Roots {
        /// The root links found.
        roots: Vec<String>,
    },
    /// A joint names a link that does not exist.
    #[error("joint `{joint}` refers to unknown link `{link}`")]
    UnknownLink {
        /// The joint.
        joint: String,
        /// The missing link.
        link: String,
    },
    /// Two links or two joints share a name (URDF names must be unique:
    /// joints refer to links by name, so the tree would be ambiguous).
    #[error("{what} name `{name}` is used {count} times: URDF {what} names must be unique; rename all but one")]
    Duplicate {
        /// `link` or `joint`.
        what: &'static str,
        /// The repeated name.
        name: String,
        /// How many elements carry it.
        count: usize,
    },
    /// Floating, planar or spherical joints are not serial-chain joints here.
    #[error("joint `{joint}` has unsupported type {kind}: use revolute, continuous, prismatic or fixed")]
    UnsupportedJoint {
        /// The joint.
        joint: String,
        /// Its URDF type.
        kind: String,
    },
    /// The chain's parameters are invalid (the error names the joint and field).
    #[error(transparent)]
    Model(#[from] ModelError),
}

/// Choices for turning a URDF tree into a chain (all optional).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct UrdfOptions {
    /// Root link of the chain (default: the tree's root).
    pub root: Option<String>,
    /// Tip link of the chain, its frame the hand Σe (default: the only leaf
    /// with a moving joint on its path).
    pub tip: Option<String>,
    /// Positions [rad or m] of off-chain moving joints (default 0; mimic
    /// joints follow their leader).
    pub locked: Vec<(String, f64)>,
    /// Where `package://` URLs are looked for.
    pub packages: PackagePaths,
}

/// A URDF imported as a chain, with what the import could not use.
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfImport {
    /// The chain.
    pub model: Model,
    /// One line per thing skipped or assumed (unreadable mesh, degenerate
    /// shape, revolute joint without limits, ignored links).
    pub warnings: Vec<String>,
}

/// Reads a URDF file and builds its serial chain with `opts`.
pub fn load_urdf(path: impl AsRef<Path>, opts: &UrdfOptions) -> Result<UrdfImport, UrdfError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path)
        .map_err(|e| UrdfError::Parse { source_name: path.display().to_string(), message: e.to_string() })?;
    read(&text, &path.display().to_string(), Some(path.parent().unwrap_or(Path::new("."))), opts)
}

/// Parses and builds, with elements of other XML namespaces (Drake's
/// `<drake:declare_convex/>`, `<drake:collision_filter_group>`, …) cut out
/// first and listed in one warning (they extend URDF for one tool, and the
/// URDF parser refuses unknown elements inside `<mesh>`), and `<texture>`
/// elements cut out without a word (textures are not read).
fn read(text: &str, source_name: &str, dir: Option<&Path>, opts: &UrdfOptions) -> Result<UrdfImport, UrdfError> {
    let parse_err = |message: String| UrdfError::Parse { source_name: source_name.into(), message };
    let doc = roxmltree::Document::parse(text).map_err(|e| parse_err(e.to_string()))?;
    let foreign_ns = |n: &roxmltree::Node| n.is_element() && n.tag_name().namespace().is_some();
    let foreign: Vec<roxmltree::Node> =
        doc.descendants().filter(foreign_ns).filter(|n| n.ancestors().skip(1).all(|a| !foreign_ns(&a))).collect();
    // Textures are not read (drawing uses colours); published files hold
    // `<texture/>` without its filename (iCub), which the parser refuses.
    let textures = doc.descendants().filter(|n| n.has_tag_name("texture") && n.ancestors().skip(1).all(|a| !foreign_ns(&a)));
    let mut cut: Vec<std::ops::Range<usize>> = foreign.iter().map(|n| n.range()).chain(textures.map(|n| n.range())).collect();
    cut.sort_by_key(|r| r.start);
    let mut kept = String::with_capacity(text.len());
    let mut at = 0;
    for r in &cut {
        kept.push_str(&text[at..r.start.max(at)]);
        at = at.max(r.end);
    }
    kept.push_str(&text[at..]);
    let robot = urdf_rs::read_from_string(&kept).map_err(|e| parse_err(e.to_string()))?;
    if robot.links.is_empty() {
        return Err(parse_err("the robot declares no <link>: nothing to build a chain from".into()));
    }
    let mut imp = build(&robot, dir, opts)?;
    if !foreign.is_empty() {
        let mut names: Vec<String> = foreign.iter().map(|n| format!("<{}:{}>", n.lookup_prefix(n.tag_name().namespace().unwrap_or("")).unwrap_or("?"), n.tag_name().name())).collect();
        names.sort();
        names.dedup();
        imp.warnings.push(format!("{} element(s) of other XML namespaces ignored: {}", foreign.len(), names.join(", ")));
    }
    Ok(imp)
}

/// Parses URDF text and builds its serial chain with `opts`; meshes are
/// resolved relative to `dir` (without one, relative mesh paths are skipped
/// with a warning).
pub fn parse_urdf(text: &str, dir: Option<&Path>, opts: &UrdfOptions) -> Result<UrdfImport, UrdfError> {
    read(text, "<string>", dir, opts)
}

/// Reads a URDF file and builds its serial chain with default options
/// (warnings dropped: use [`load_urdf`] to see them).
pub fn from_urdf_file(path: impl AsRef<Path>) -> Result<Model, UrdfError> {
    load_urdf(path, &UrdfOptions::default()).map(|i| i.model)
}

/// Parses URDF text and builds its serial chain with default options.
pub fn from_urdf_str(text: &str) -> Result<Model, UrdfError> {
    parse_urdf(text, None, &UrdfOptions::default()).map(|i| i.model)
}

/// Builds the serial chain of a parsed URDF robot with default options.
pub fn from_robot(robot: &urdf_rs::Robot) -> Result<Model, UrdfError> {
    build(robot, None, &UrdfOptions::default()).map(|i| i.model)
}

fn pose(p: &urdf_rs::Pose) -> Transform {
    Transform::from_xyz_rpy(Vector3::from(p.xyz.0), Rpy::new(p.rpy[0], p.rpy[1], p.rpy[2]))
}

/// A URDF link inertial expressed in the link frame (COM, inertia about the COM in link axes).
fn link_inertial(link: &urdf_rs::Link) -> Inertial {
    let i = &link.inertial;
    let r = rot_from_rpy(Rpy::new(i.origin.rpy[0], i.origin.rpy[1], i.origin.rpy[2]));
    let t = &i.inertia;
    let local = Matrix3::new(t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz);
    Inertial::new(i.mass.value, Vector3::from(i.origin.xyz.0), r * local * r.transpose())
}

/// §6.1 lumps `other` (given in a frame placed at `t` in the link frame) into `acc`
/// (parallel-axis theorem about the combined COM).
pub(crate) fn merge_inertial(acc: &Inertial, t: &Transform, other: &Inertial) -> Inertial {
    if acc.mass == 0.0 && acc.inertia == Matrix3::zeros() {
        // Nothing to lump with: the other inertial, moved (exact at t = identity).
        return Inertial::new(other.mass, t.transform_point(&other.com), t.rot * other.inertia * t.rot.transpose());
    }
    let c2 = t.transform_point(&other.com);
    let i2 = t.rot * other.inertia * t.rot.transpose();
    let m = acc.mass + other.mass;
    let c = if m > 0.0 { (acc.com * acc.mass + c2 * other.mass) / m } else { acc.com };
    let shift = |mass: f64, d: Vector3<f64>| (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * mass;
    let inertia = acc.inertia + shift(acc.mass, acc.com - c) + i2 + shift(other.mass, c2 - c);
    Inertial::new(m, c, inertia)
}

fn limit_or_inf(v: f64) -> f64 {
    if v > 0.0 {
        v
    } else {
        f64::INFINITY
    }
}

/// A shape and the colour its mesh file gives it (`None`: none, or a primitive).
type ColouredShape = (Geometry, Option<[f64; 4]>);

/// Reads one `<collision>` (`what` = "collision") or `<visual>` geometry:
/// primitives as one part, a mesh as its file's parts with their colours
/// ([`crate::mesh::read_mesh_parts`], `scale` applied). `Err` is the warning
/// text (shape skipped).
fn geometry(
    link: &str,
    what: &str,
    g: &urdf_rs::Geometry,
    dir: Option<&Path>,
    packages: &PackagePaths,
) -> Result<Vec<ColouredShape>, String> {
    let positive = |field: &str, v: f64| {
        if v > 0.0 && v.is_finite() {
            Ok(())
        } else {
            Err(format!("link `{link}`: {what} {field} = {v} is not > 0: shape skipped"))
        }
    };
    let one = |g: Geometry| Ok(vec![(g, None)]);
    match g {
        urdf_rs::Geometry::Box { size } => {
            size.0.iter().try_for_each(|&v| positive("box size", v))?;
            one(Geometry::Box { size: Vector3::from(size.0) })
        }
        urdf_rs::Geometry::Cylinder { radius, length } => {
            positive("cylinder radius", *radius)?;
            positive("cylinder length", *length)?;
            one(Geometry::Cylinder { radius: *radius, length: *length })
        }
        urdf_rs::Geometry::Capsule { radius, length } => {
            positive("capsule radius", *radius)?;
            positive("capsule length", *length)?;
            one(Geometry::Capsule { radius: *radius, length: *length })
        }
        urdf_rs::Geometry::Sphere { radius } => {
            positive("sphere radius", *radius)?;
            one(Geometry::Sphere { radius: *radius })
        }
        urdf_rs::Geometry::Mesh { filename, scale } => {
            let err = |reason: String| format!("link `{link}`: {what} mesh `{filename}`: {reason}: shape skipped");
            let is_relative = !filename.contains("://") && !Path::new(filename).is_absolute();
            let base = match dir {
                Some(d) => d,
                None if is_relative => return Err(err("a URDF read from a string has no folder to find it in".into())),
                None => Path::new("."),
            };
            let k = scale.map(|v| Vector3::from(v.0)).unwrap_or(Vector3::repeat(1.0));
            for c in k.iter() {
                positive("mesh scale", *c).map_err(|_| err(format!("scale {c} is not > 0")))?;
            }
            let path = packages.resolve(filename, base).map_err(|e| err(e.to_string()))?;
            let parts = if what == "collision" {
                let (vertices, triangles) = crate::mesh::read_mesh(&path).map_err(|e| err(e.to_string()))?;
                vec![crate::mesh::MeshPart { mesh: (vertices, triangles), rgba: None }]
            } else {
                crate::mesh::read_mesh_parts(&path).map_err(|e| err(e.to_string()))?
            };
            Ok(parts
                .into_iter()
                .map(|p| {
                    let (mut vertices, triangles) = p.mesh;
                    for v in &mut vertices {
                        *v = Point3::from(v.coords.component_mul(&k));
                    }
                    (Geometry::Mesh { vertices, triangles }, p.rgba)
                })
                .collect())
        }
    }
}

/// Working state of one import.
struct Builder<'a> {
    robot: &'a urdf_rs::Robot,
    links: HashMap<&'a str, &'a urdf_rs::Link>,
    child_joints: HashMap<&'a str, Vec<usize>>,
    dir: Option<&'a Path>,
    opts: &'a UrdfOptions,
    warnings: Vec<String>,
    /// Chain joints (moving joints on the path), base to tip.
    joints: Vec<Joint>,
    base_geometry: Vec<LinkGeometry>,
    base_visuals: Vec<Visual>,
    frames: Vec<Frame>,
    locked: Vec<LockedJoint>,
    /// Visual shapes skipped: the link and why (one summary warning at the end).
    visuals_skipped: Vec<(String, String)>,
}

impl<'a> Builder<'a> {
    /// The collision shapes of `link` placed by `t` (in the chain link it folds into).
    fn shapes(&mut self, link: &urdf_rs::Link, t: &Transform) -> Vec<LinkGeometry> {
        let mut out = Vec::with_capacity(link.collision.len());
        for c in &link.collision {
            match geometry(&link.name, "collision", &c.geometry, self.dir, &self.opts.packages) {
                Ok(parts) => out.extend(parts.into_iter().map(|(g, _)| LinkGeometry { origin: *t * pose(&c.origin), geometry: g })),
                Err(w) => self.warnings.push(w),
            }
        }
        out
    }

    /// The visual shapes of `link` placed by `t`, coloured by their
    /// `<material>` (inline `<color>` or a robot-level material of that
    /// name), else by their mesh file's own colours.
    fn visuals(&mut self, link: &urdf_rs::Link, t: &Transform) -> Vec<Visual> {
        let mut out = Vec::with_capacity(link.visual.len());
        for v in &link.visual {
            let named = v.material.as_ref().and_then(|m| {
                m.color.as_ref().or_else(|| self.robot.materials.iter().find(|r| r.name == m.name).and_then(|r| r.color.as_ref()))
            });
            let colour = named.map(|c| c.rgba.0);
            match geometry(&link.name, "visual", &v.geometry, self.dir, &self.opts.packages) {
                Ok(parts) => out.extend(parts.into_iter().map(|(g, file_colour)| Visual {
                    shape: LinkGeometry { origin: *t * pose(&v.origin), geometry: g },
                    rgba: colour.or(file_colour),
                })),
                Err(w) => self.visuals_skipped.push((link.name.clone(), w)),
            }
        }
        out
    }

    /// Folds `link` (placed at `t` in chain link `idx`) into that link: a
    /// named frame, its inertial and its shapes.
    fn fold(&mut self, link: &urdf_rs::Link, idx: usize, t: &Transform) {
        self.frames.push(Frame { name: link.name.clone(), link: idx, pose: *t });
        let shapes = self.shapes(link, t);
        let visuals = self.visuals(link, t);
        if idx == 0 {
            self.base_geometry.extend(shapes);
            self.base_visuals.extend(visuals);
        } else {
            let j = &mut self.joints[idx - 1];
            j.inertial = merge_inertial(&j.inertial, t, &link_inertial(link));
            j.geometry.extend(shapes);
            j.visuals.extend(visuals);
        }
    }

    /// Total mass of `link` and every link below it \[kg\].
    fn subtree_mass(&self, link: &str) -> f64 {
        let own = self.links[link].inertial.mass.value;
        own + self.child_joints.get(link).map_or(0.0, |ks| {
            ks.iter().map(|&k| self.subtree_mass(&self.robot.joints[k].child.link)).sum::<f64>()
        })
    }

    /// Folds the branch that joint `k` starts (its parent link at `t_parent`
    /// in chain link `idx`), locking moving joints at `positions`.
    fn fold_branch(&mut self, k: usize, idx: usize, t_parent: &Transform, positions: &HashMap<&str, f64>) -> Result<(), UrdfError> {
        let j = &self.robot.joints[k];
        let mut t = *t_parent * pose(&j.origin);
        if let Some(kind) = moving_kind(j)? {
            let q = positions[j.name.as_str()];
            t = t * motion(j, kind, q)?;
            let mass = self.subtree_mass(&j.child.link);
            self.locked.push(LockedJoint { name: j.name.clone(), kind, position: q, link: idx, mass });
        }
        let child = self.links[j.child.link.as_str()];
        self.fold(child, idx, &t);
        for &c in self.child_joints.get(j.child.link.as_str()).cloned().unwrap_or_default().iter() {
            self.fold_branch(c, idx, &t, positions)?;
        }
        Ok(())
    }
}

/// The chain joint kind of a URDF joint, `None` for fixed.
fn moving_kind(j: &urdf_rs::Joint) -> Result<Option<JointKind>, UrdfError> {
    match j.joint_type {
        urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => Ok(Some(JointKind::Revolute)),
        urdf_rs::JointType::Prismatic => Ok(Some(JointKind::Prismatic)),
        urdf_rs::JointType::Fixed => Ok(None),
        ref other => Err(UrdfError::UnsupportedJoint { joint: j.name.clone(), kind: format!("{other:?}").to_lowercase() }),
    }
}

#[allow(clippy::neg_cmp_op_on_partial_ord)] // `!(n > 0)` also rejects NaN
fn unit_axis(j: &urdf_rs::Joint) -> Result<Unit<Vector3<f64>>, UrdfError> {
    let axis = Vector3::from(j.axis.xyz.0);
    if !(axis.norm() > 0.0) || !axis.norm().is_finite() {
        return Err(ModelError::InvalidParameter {
            name: format!("joint {} axis", j.name),
            value: axis.norm(),
            rule: "must be a non-zero vector",
        }
        .into());
    }
    Ok(Unit::new_normalize(axis))
}

/// The joint's own motion at q: Rot(axis, q) or Trans(axis · q).
fn motion(j: &urdf_rs::Joint, kind: JointKind, q: f64) -> Result<Transform, UrdfError> {
    let axis = unit_axis(j)?;
    Ok(match kind {
        JointKind::Revolute => Transform::rotation(rot_from_angle_axis(&axis, q)),
        JointKind::Prismatic => Transform::new(Matrix3::identity(), axis.into_inner() * q),
    })
}

/// The first name that `names` repeats, with its count.
fn first_duplicate<'a>(names: impl Iterator<Item = &'a str>) -> Option<(String, usize)> {
    let mut count: HashMap<&str, usize> = HashMap::new();
    let mut order = Vec::new();
    for n in names {
        let c = count.entry(n).or_insert(0);
        if *c == 0 {
            order.push(n);
        }
        *c += 1;
    }
    order.into_iter().find(|n| count[n] > 1).map(|n| (n.to_string(), count[n]))
}

fn build(robot: &urdf_rs::Robot, dir: Option<&Path>, opts: &UrdfOptions) -> Result<UrdfImport, UrdfError> {
    if robot.links.is_empty() {
        let source_name = if robot.name.is_empty() { "<robot>".into() } else { format!("robot `{}`", robot.name) };
        return Err(UrdfError::Parse { source_name, message: "the robot declares no <link>: nothing to build a chain from".into() });
    }
    for (what, dup) in [
        ("link", first_duplicate(robot.links.iter().map(|l| l.name.as_str()))),
        ("joint", first_duplicate(robot.joints.iter().map(|j| j.name.as_str()))),
    ] {
        if let Some((name, count)) = dup {
            return Err(UrdfError::Duplicate { what, name, count });
        }
    }
    let links: HashMap<&str, &urdf_rs::Link> = robot.links.iter().map(|l| (l.name.as_str(), l)).collect();
    let mut parent_joint: HashMap<&str, Vec<usize>> = HashMap::new();
    let mut child_joints: HashMap<&str, Vec<usize>> = HashMap::new();
    for (k, j) in robot.joints.iter().enumerate() {
        for l in [&j.parent.link, &j.child.link] {
            if !links.contains_key(l.as_str()) {
                return Err(UrdfError::UnknownLink { joint: j.name.clone(), link: l.clone() });
            }
        }
        moving_kind(j)?;
        parent_joint.entry(j.child.link.as_str()).or_default().push(k);
        child_joints.entry(j.parent.link.as_str()).or_default().push(k);
    }
    let names = |ks: &[usize]| ks.iter().map(|&k| robot.joints[k].name.clone()).collect::<Vec<_>>();
    for l in &robot.links {
        if let Some(ks) = parent_joint.get(l.name.as_str()) {
            if ks.len() > 1 {
                return Err(UrdfError::ClosedLoop { link: l.name.clone(), joints: names(ks) });
            }
        }
    }
    let all_links = || robot.links.iter().map(|l| l.name.clone()).collect::<Vec<_>>();
    let check_link = |option: &'static str, name: &str| {
        if links.contains_key(name) {
            Ok(())
        } else {
            Err(UrdfError::UnknownOptionLink { option, link: name.to_string(), links: all_links() })
        }
    };
    let root: &str = match &opts.root {
        Some(r) => {
            check_link("root", r)?;
            r.as_str()
        }
        None => {
            let roots: Vec<&str> =
                robot.links.iter().map(|l| l.name.as_str()).filter(|n| !parent_joint.contains_key(n)).collect();
            match roots.as_slice() {
                [one] => one,
                [] => {
                    let l = &robot.links[0].name;
                    return Err(UrdfError::ClosedLoop { link: l.clone(), joints: names(&parent_joint[l.as_str()]) });
                }
                _ => return Err(UrdfError::Roots { roots: roots.iter().map(|s| s.to_string()).collect() }),
            }
        }
    };

    // The subtree below the root: every link once (a second visit is a cycle).
    let mut subtree: Vec<&str> = vec![root];
    let mut seen: HashSet<&str> = [root].into_iter().collect();
    let mut moving_depth: HashMap<&str, usize> = [(root, 0)].into_iter().collect();
    let mut i = 0;
    while i < subtree.len() {
        let l = subtree[i];
        for &k in child_joints.get(l).map(Vec::as_slice).unwrap_or(&[]) {
            let j = &robot.joints[k];
            let c = j.child.link.as_str();
            if !seen.insert(c) {
                return Err(UrdfError::ClosedLoop { link: c.to_string(), joints: vec![j.name.clone()] });
            }
            let d = moving_depth[l] + usize::from(moving_kind(j)?.is_some());
            moving_depth.insert(c, d);
            subtree.push(c);
        }
        i += 1;
    }
    let mut warnings = Vec::new();
    if seen.len() < robot.links.len() {
        if opts.root.is_none() {
            // One root reaches not every link: the others form a cycle.
            let stray = robot.links.iter().find(|l| !seen.contains(l.name.as_str())).expect("a link outside the tree");
            let joints = parent_joint.get(stray.name.as_str()).map(|ks| names(ks)).unwrap_or_default();
            return Err(UrdfError::ClosedLoop { link: stray.name.clone(), joints });
        }
        let ignored: Vec<&str> = robot.links.iter().map(|l| l.name.as_str()).filter(|n| !seen.contains(n)).collect();
        warnings.push(format!("links outside the subtree of root `{root}` are ignored: {}", ignored.join(", ")));
    }

    let tip: &str = match &opts.tip {
        Some(t) => {
            check_link("tip", t)?;
            if !seen.contains(t.as_str()) {
                return Err(UrdfError::NoChain {
                    root: root.into(),
                    tip: t.clone(),
                    reason: "the tip is not below the root".into(),
                });
            }
            t.as_str()
        }
        None => {
            let leaves: Vec<&str> = subtree
                .iter()
                .copied()
                .filter(|l| !child_joints.contains_key(l) && moving_depth[l] > 0)
                .collect();
            match leaves.as_slice() {
                [one] => one,
                [] => {
                    return Err(UrdfError::NoChain {
                        root: root.into(),
                        tip: "any link".into(),
                        reason: "no revolute, continuous or prismatic joint below the root: the file describes no arm (a fixed or floating body)".into(),
                    })
                }
                _ => {
                    let candidates = leaves.iter().map(|l| format!("{l} ({} joints)", moving_depth[l])).collect();
                    return Err(UrdfError::NoTip { root: root.into(), candidates });
                }
            }
        }
    };
    if moving_depth[tip] == 0 {
        return Err(UrdfError::NoChain { root: root.into(), tip: tip.into(), reason: "the path has no moving joint".into() });
    }

    // The path root → tip, as joint indices.
    let mut path: Vec<usize> = Vec::new();
    let mut l = tip;
    while l != root {
        let k = parent_joint[l][0];
        path.push(k);
        l = robot.joints[k].parent.link.as_str();
    }
    path.reverse();
    let on_path: HashSet<usize> = path.iter().copied().collect();
    let chain_joint_names: HashSet<&str> =
        path.iter().filter(|&&k| robot.joints[k].joint_type != urdf_rs::JointType::Fixed).map(|&k| robot.joints[k].name.as_str()).collect();

    // Lock positions of the off-chain moving joints.
    let off_moving: Vec<usize> = subtree
        .iter()
        .skip(1)
        .map(|c| parent_joint[c][0])
        .filter(|k| !on_path.contains(k) && robot.joints[*k].joint_type != urdf_rs::JointType::Fixed)
        .collect();
    let mut positions: HashMap<&str, f64> = HashMap::new();
    for (name, q) in &opts.locked {
        if chain_joint_names.contains(name.as_str()) {
            return Err(UrdfError::BadLock { joint: name.clone(), reason: "is a joint of the chain (it moves)".into() });
        }
        if !off_moving.iter().any(|&k| robot.joints[k].name == *name) {
            let avail: Vec<&str> = off_moving.iter().map(|&k| robot.joints[k].name.as_str()).collect();
            return Err(UrdfError::BadLock {
                joint: name.clone(),
                reason: format!("not an off-chain moving joint; those are: [{}]", avail.join(", ")),
            });
        }
        if !q.is_finite() {
            return Err(UrdfError::BadLock { joint: name.clone(), reason: format!("position {q} is not finite") });
        }
        positions.insert(name.as_str(), *q);
    }
    let by_name: HashMap<&str, &urdf_rs::Joint> = robot.joints.iter().map(|j| (j.name.as_str(), j)).collect();
    for &k in &off_moving {
        let j = &robot.joints[k];
        if positions.contains_key(j.name.as_str()) {
            continue;
        }
        // Follow mimic leaders (at most as many hops as joints).
        let (mut scale, mut shift, mut cur) = (1.0, 0.0, j);
        for _ in 0..robot.joints.len() {
            let Some(m) = &cur.mimic else { break };
            let Some(&leader) = by_name.get(m.joint.as_str()) else {
                // A published file's typo (alex_psyonic_hands.urdf: `index_q1` for `Left_index_q1`).
                warnings.push(format!(
                    "off-chain joint `{}` mimics `{}`, which the file does not declare: locked as if that joint were at 0",
                    cur.name, m.joint
                ));
                shift += scale * m.offset.unwrap_or(0.0);
                break;
            };
            if chain_joint_names.contains(leader.name.as_str()) {
                return Err(UrdfError::MimicOfChainJoint { joint: j.name.clone(), leader: leader.name.clone() });
            }
            shift += scale * m.offset.unwrap_or(0.0);
            scale *= m.multiplier.unwrap_or(1.0);
            cur = leader;
            if let Some(&q) = positions.get(cur.name.as_str()) {
                shift += scale * q;
                break;
            }
        }
        positions.insert(j.name.as_str(), shift); // q_leader = 0 unless given
    }

    let mut b = Builder {
        robot,
        links,
        child_joints,
        dir,
        opts,
        warnings,
        joints: Vec::new(),
        base_geometry: Vec::new(),
        base_visuals: Vec::new(),
        frames: Vec::new(),
        locked: Vec::new(),
        visuals_skipped: Vec::new(),
    };
    // Walk the path; after each link, fold its off-path branches.
    let mut pending = Transform::identity(); // pose of the current link in the last chain link frame
    let mut current = root;
    let root_link = b.links[root];
    b.frames.push(Frame { name: root.to_string(), link: 0, pose: Transform::identity() });
    let shapes = b.shapes(root_link, &Transform::identity());
    b.base_geometry.extend(shapes);
    let visuals = b.visuals(root_link, &Transform::identity());
    b.base_visuals.extend(visuals);
    let mut step = 0;
    loop {
        let idx = b.joints.len();
        for &k in b.child_joints.get(current).cloned().unwrap_or_default().iter() {
            if !on_path.contains(&k) {
                b.fold_branch(k, idx, &pending, &positions)?;
            }
        }
        let Some(&k) = path.get(step) else { break };
        step += 1;
        let uj = &robot.joints[k];
        let child = b.links[uj.child.link.as_str()];
        let origin = pending * pose(&uj.origin);
        match moving_kind(uj)? {
            None => {
                pending = origin;
                b.fold(child, idx, &pending);
            }
            Some(kind) => {
                if let Some(m) = &uj.mimic {
                    return Err(UrdfError::MimicOnChain { joint: uj.name.clone(), leader: m.joint.clone() });
                }
                let axis = unit_axis(uj)?;
                let l = &uj.limit;
                let mut limits = Limits { velocity: limit_or_inf(l.velocity), effort: limit_or_inf(l.effort), ..Limits::default() };
                let continuous = uj.joint_type == urdf_rs::JointType::Continuous;
                if !continuous && (l.lower != 0.0 || l.upper != 0.0) {
                    limits.lower = l.lower;
                    limits.upper = l.upper;
                } else if !continuous {
                    let what = if kind == JointKind::Revolute { "revolute" } else { "prismatic" };
                    b.warnings.push(format!("joint `{}`: {what} without <limit lower upper>: no position limits", uj.name));
                }
                let friction =
                    uj.dynamics.as_ref().map(|d| Friction { viscous: d.damping, coulomb: d.friction }).unwrap_or_default();
                b.joints.push(
                    Joint::new(uj.name.clone(), kind, Placement::origin_axis(origin, axis.into_inner()))
                        .with_limits(limits)
                        .with_friction(friction),
                );
                pending = Transform::identity();
                b.fold(child, idx + 1, &pending);
            }
        }
        current = uj.child.link.as_str();
    }

    if let Some((_, first)) = b.visuals_skipped.first() {
        let links: Vec<&str> = b.visuals_skipped.iter().map(|(l, _)| l.as_str()).collect();
        b.warnings.push(format!(
            "{} visual shape(s) skipped (links {}): drawn from their collision shapes or a capsule; first: {first}",
            links.len(),
            links.join(", ")
        ));
    }
    let mut builder =
        Model::builder(robot.name.clone()).tool(pending).base_geometry(b.base_geometry).base_visuals(b.base_visuals);
    for j in b.joints {
        builder = builder.joint(j);
    }
    for f in b.frames {
        builder = builder.frame(f);
    }
    for l in b.locked {
        builder = builder.locked(l);
    }
    Ok(UrdfImport { model: builder.build()?, warnings: b.warnings })
}
