//! MuJoCo MJCF import (§3.1 general joint placement, §6.1 link inertia): a
//! MuJoCo `<mujoco>` model file becomes the serial chain from a root body to
//! a chosen tip body or site, the way [`crate::urdf`] reads URDF.
//!
//! - **Bodies and joints.** Each `<body>` is placed in its parent by `pos`
//!   and one orientation (`quat` = w x y z, `axisangle`, `euler`, `xyaxes`,
//!   `zaxis`); `<frame>` elements add their pose to what they hold. A
//!   `hinge` or `slide` `<joint>` (`axis`, `pos` in the body frame) becomes a
//!   [`Placement::Origin`] joint whose frame sits at the joint's `pos` with the
//!   body's axes; a body with several joints gives one chain joint each (the
//!   intermediate links are massless); a body without joints is welded to its
//!   parent and folded into it (inertial, geometry, frames). The joint
//!   coordinate is MuJoCo's `qpos`: the body is in its drawn pose at q = `ref`
//!   ([`Joint::offset`] = −ref).
//! - **Refused.** `ball` and `free` joints (`<freejoint>`) below the root
//!   ([`MjcfError::UnsupportedJoint`]: choose a root or tip that leaves them
//!   out), `<include>` ([`MjcfError::Include`]), bodies whose mass MuJoCo would
//!   compute from their geoms (no `<inertial>`, or
//!   `<compiler inertiafromgeom="true">`; [`MjcfError::InertiaFromGeom`]),
//!   `<compiler coordinate="global">`, and elements that generate bodies
//!   (`<replicate>`, `<composite>`, `<flexcomp>`, `<attach>`).
//! - **Chain.** As in URDF: the path root → tip ([`MjcfOptions::root`], default
//!   the world body; [`MjcfOptions::tip`], a body or a `<site>`). Without a tip,
//!   the one leaf (a named site, or a body without child bodies and sites) with
//!   a moving joint on its path is the tip; if there are several, the error
//!   lists them ([`MjcfError::NoTip`]). The tip's frame is the hand Σe.
//! - **Off-chain branches** (fingers) are folded into the chain link they hang
//!   from, their joints locked at [`MjcfOptions::locked`] (default q = 0); an
//!   off-chain joint that is `joint1` of an `<equality><joint>` coupling
//!   follows its `joint2` (MuJoCo's `polycoef`, about the `ref` positions).
//!   Locked joints are listed in [`Model::locked_joints`]. Branches fixed to
//!   the root carry no mass into the chain (the base holds them).
//! - **Named frames.** Every body of the used tree and every named `<site>` is
//!   a [`Model::frames`] entry (its pose in the chain link it is fixed to), so a
//!   `attachment_site` or a `hand` body can be asked for by name.
//! - **Defaults.** `<default>` classes (nested, inheriting attribute by
//!   attribute) apply to `<joint>`, `<geom>`, `<site>` and the actuators
//!   through `class` and the `childclass` of enclosing bodies and frames; an
//!   unknown class is an error ([`MjcfError::UnknownClass`]).
//! - **Units.** `<compiler angle>` (MuJoCo's default is `degree`) converts
//!   `euler`, `axisangle` and hinge `range`/`ref`; `eulerseq` (default `xyz`,
//!   lower case = rotating axes, upper case = fixed axes) orders the Euler
//!   angles. `autolimits` (default true): a joint is limited when it has a
//!   `range`, else only with `limited="true"`.
//! - **Dynamics.** `<inertial pos quat mass diaginertia|fullinertia>` gives the
//!   link inertial (§6.1); `damping` and `frictionloss` become [`Friction`];
//!   an actuator `forcerange` (× |gear|) or a joint `actuatorfrcrange` becomes
//!   the effort limit. Joint `armature` (rotor inertia that MuJoCo adds to the
//!   diagonal of M(q)) has no place in the chain's link inertias: it is
//!   reported in [`MjcfImport::armature`], one entry per chain joint, and
//!   M(q) + diag(armature) is MuJoCo's `mj_fullM`. Gravity is `<option
//!   gravity>` (MuJoCo's default (0, 0, −9.81) m/s²) in the world frame.
//! - **Base.** Poses are in the world frame of the file: with a root body
//!   other than the world, [`Model::base`] is that body's world pose at
//!   q = 0 (its own joints, if any, are ignored with a warning).
//! - **Geometry.** Colliding geoms (`contype` or `conaffinity` ≠ 0) of type
//!   box, sphere, capsule, cylinder (also by `fromto`) and mesh become
//!   [`crate::chain::LinkGeometry`]; mesh files are looked for under
//!   `<compiler meshdir|assetdir>` next to the file, and a missing one is
//!   skipped (one summary warning): geometry never blocks the kinematics and
//!   dynamics. Visual-only geoms (`contype` = `conaffinity` = 0) of the same
//!   types become [`crate::chain::Visual`]s for drawing, coloured by their
//!   `rgba` (own or from a default class), else their `material`'s `rgba`;
//!   missing visual meshes are skipped the same way (their links are drawn
//!   from the collision shapes). Other shapes are skipped with a warning.
//! - **Ignored.** `<actuator>` gains, `<tendon>`, `<contact>`, `<sensor>`,
//!   `<keyframe>`, `<asset>` textures (materials give only their `rgba`),
//!   cameras and lights.

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

use nalgebra::{Matrix3, Point3, Quaternion, UnitQuaternion, Vector3};
use thiserror::Error;

use crate::chain::{
    Frame, Friction, Geometry, Inertial, Joint, JointKind, LinkGeometry, Limits, LockedJoint, Model, Placement, Visual,
};
use crate::error::ModelError;
use crate::transforms::{rot_from_angle_axis, Transform};
use crate::urdf::merge_inertial;

/// Why an MJCF file could not be turned into a serial-chain [`Model`].
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MjcfError {
    /// The file could not be read or parsed as XML, or is not `<mujoco>`.
    #[error("cannot parse MJCF {source_name}: {message}")]
    Parse {
        /// File path or `<string>`.
        source_name: String,
        /// The parser's message.
        message: String,
    },
    /// An attribute has a value that cannot be used.
    #[error("{element}: {attribute}=\"{value}\" {reason}")]
    BadAttribute {
        /// The element, e.g. ``joint `joint1` ``.
        element: String,
        /// The attribute name.
        attribute: String,
        /// The value as written.
        value: String,
        /// What is wrong and what is expected.
        reason: String,
    },
    /// An element names a `<default>` class that is not defined.
    #[error("{element}: class `{class}` is not defined in <default>; defined classes: {}", classes.join(", "))]
    UnknownClass {
        /// The element, e.g. ``joint `joint1` ``.
        element: String,
        /// The class name given.
        class: String,
        /// The classes defined (`main` is the top-level `<default>`).
        classes: Vec<String>,
    },
    /// An MJCF feature this loader does not read.
    #[error("{what} is not supported: {fix}")]
    Unsupported {
        /// The feature, e.g. `<composite>` in body `b`.
        what: String,
        /// What to do instead.
        fix: String,
    },
    /// `<include file>`: the included file is not read.
    #[error("<include file=\"{file}\"> is not supported: load the included model file itself (a scene file that includes an arm: give the arm's file)")]
    Include {
        /// The file named.
        file: String,
    },
    /// A ball or free joint below the root.
    #[error("joint `{joint}` of body `{body}` is a {kind} joint: a serial chain has hinge and slide joints only; choose --root BODY (scene: mechanism.root) or --tip NAME so that body `{body}` is outside the chain's tree, or weld it (remove the joint)")]
    UnsupportedJoint {
        /// The joint.
        joint: String,
        /// Its body.
        body: String,
        /// `ball` or `free`.
        kind: String,
    },
    /// A moving body's inertia would be computed by MuJoCo from its geoms.
    #[error("body `{body}`: {reason}; mechlab does not compute inertia from geoms: give the body an <inertial pos mass diaginertia|fullinertia> (or, to treat geom-only bodies as massless, set <compiler inertiafromgeom=\"false\">)")]
    InertiaFromGeom {
        /// The body.
        body: String,
        /// Why MuJoCo would use its geoms.
        reason: String,
    },
    /// Two bodies, joints or sites share a name.
    #[error("{what} name `{name}` is used {count} times: MJCF {what} names must be unique; rename all but one")]
    Duplicate {
        /// `body`, `joint` or `site`.
        what: &'static str,
        /// The repeated name.
        name: String,
        /// How many elements carry it.
        count: usize,
    },
    /// The tree has several leaves with moving joints and no tip was chosen.
    #[error("the body tree branches below `{root}`: choose the tip body or site with --tip NAME (scene: mechanism.tip = \"NAME\"); candidate tips: {}", candidates.join(", "))]
    NoTip {
        /// The chain's root body.
        root: String,
        /// Candidate tips, each as `name (n joints)`.
        candidates: Vec<String>,
    },
    /// `root` or `tip` names no body (or site).
    #[error("{option} `{name}` is not a body{} of the model; {}: {}", if *option == "tip" { " or site" } else { "" }, if *option == "tip" { "bodies and sites" } else { "bodies" }, names.join(", "))]
    UnknownOption {
        /// `root` or `tip`.
        option: &'static str,
        /// The name given.
        name: String,
        /// The names that would do.
        names: Vec<String>,
    },
    /// The tip is not below the root, or the path holds no moving joint.
    #[error("no serial chain from `{root}` to `{tip}`: {reason}")]
    NoChain {
        /// Root body.
        root: String,
        /// Tip body or site.
        tip: String,
        /// Why.
        reason: String,
    },
    /// A locked position names no off-chain moving joint.
    #[error("locked joint `{joint}`: {reason}")]
    BadLock {
        /// The name given.
        joint: String,
        /// Why.
        reason: String,
    },
    /// The chain's parameters are invalid (the error names the joint and field).
    #[error(transparent)]
    Model(#[from] ModelError),
}

/// Choices for turning an MJCF body tree into a chain (all optional).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MjcfOptions {
    /// Root body of the chain, its frame Σ0 (default: the world body `world`).
    pub root: Option<String>,
    /// Tip body or site of the chain, its frame the hand Σe (default: the
    /// only leaf with a moving joint on its path).
    pub tip: Option<String>,
    /// Positions [rad or m, MuJoCo's qpos] of off-chain moving joints
    /// (default 0; `<equality><joint>` followers follow their leader).
    pub locked: Vec<(String, f64)>,
}

/// An MJCF model imported as a chain, with what the import could not use.
#[derive(Debug, Clone, PartialEq)]
pub struct MjcfImport {
    /// The chain.
    pub model: Model,
    /// Joint armature per chain joint [kg·m² or kg], base to tip: the rotor
    /// inertia MuJoCo adds to the diagonal of M(q) (§6.1); not in `model`.
    pub armature: Vec<f64>,
    /// One line per thing skipped, ignored or assumed.
    pub warnings: Vec<String>,
}

/// Reads an MJCF file and builds its serial chain with `opts`; mesh files
/// are looked for relative to the file's folder.
pub fn load_mjcf(path: impl AsRef<Path>, opts: &MjcfOptions) -> Result<MjcfImport, MjcfError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path)
        .map_err(|e| MjcfError::Parse { source_name: path.display().to_string(), message: e.to_string() })?;
    build(&text, &path.display().to_string(), Some(path.parent().unwrap_or(Path::new("."))), opts)
}

/// Parses MJCF text and builds its serial chain with `opts`; mesh files are
/// looked for relative to `dir` (without one, mesh geoms are skipped).
pub fn parse_mjcf(text: &str, dir: Option<&Path>, opts: &MjcfOptions) -> Result<MjcfImport, MjcfError> {
    build(text, "<string>", dir, opts)
}

/// Reads an MJCF file and builds its serial chain with default options
/// (warnings and armature dropped: use [`load_mjcf`] to see them).
pub fn from_mjcf_file(path: impl AsRef<Path>) -> Result<Model, MjcfError> {
    load_mjcf(path, &MjcfOptions::default()).map(|i| i.model)
}

/// Parses MJCF text and builds its serial chain with default options.
pub fn from_mjcf_str(text: &str) -> Result<Model, MjcfError> {
    parse_mjcf(text, None, &MjcfOptions::default()).map(|i| i.model)
}

// ---------------------------------------------------------------- parsing

type Attrs = HashMap<String, String>;

/// Attribute groups that `<default>` classes hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum Group {
    Joint,
    Geom,
    Site,
    Actuator,
}

const ACTUATOR_TAGS: &[&str] =
    &["general", "motor", "position", "velocity", "intvelocity", "damper", "cylinder", "muscle", "adhesion"];

fn group_of(tag: &str) -> Option<Group> {
    match tag {
        "joint" | "freejoint" => Some(Group::Joint),
        "geom" => Some(Group::Geom),
        "site" => Some(Group::Site),
        t if ACTUATOR_TAGS.contains(&t) => Some(Group::Actuator),
        _ => None,
    }
}

const ORIENTATIONS: &[&str] = &["quat", "axisangle", "euler", "xyaxes", "zaxis"];

/// Every class, fully resolved (a class holds its parents' attributes).
struct Defaults {
    classes: HashMap<String, HashMap<Group, Attrs>>,
    order: Vec<String>,
}

impl Defaults {
    fn parse(root: roxmltree::Node) -> Result<Self, MjcfError> {
        let mut d = Defaults { classes: HashMap::new(), order: vec!["main".into()] };
        d.classes.insert("main".into(), HashMap::new());
        // Every top-level <default> adds to the class `main`.
        for top in root.children().filter(|n| n.has_tag_name("default")) {
            let base = d.classes["main"].clone();
            d.add(top, "main".into(), base)?;
        }
        Ok(d)
    }

    /// Adds class `name` (its parent's attributes `attrs` overridden by its
    /// own elements) and its nested classes.
    fn add(&mut self, node: roxmltree::Node, name: String, mut attrs: HashMap<Group, Attrs>) -> Result<(), MjcfError> {
        for c in node.children().filter(|n| n.is_element()) {
            let Some(g) = group_of(c.tag_name().name()) else { continue };
            let slot = attrs.entry(g).or_default();
            if c.attributes().any(|a| ORIENTATIONS.contains(&a.name())) {
                slot.retain(|k, _| !ORIENTATIONS.contains(&k.as_str()));
            }
            for a in c.attributes() {
                slot.insert(a.name().to_string(), a.value().to_string());
            }
        }
        if name != "main" {
            if self.classes.contains_key(&name) {
                return Err(MjcfError::Duplicate { what: "default class", name, count: 2 });
            }
            self.order.push(name.clone());
        }
        self.classes.insert(name.clone(), attrs.clone());
        for c in node.children().filter(|n| n.has_tag_name("default")) {
            let Some(child) = c.attribute("class") else {
                return Err(MjcfError::BadAttribute {
                    element: format!("<default> inside class `{name}`"),
                    attribute: "class".into(),
                    value: String::new(),
                    reason: "is missing: a nested <default> needs a class name".into(),
                });
            };
            self.add(c, child.to_string(), attrs.clone())?;
        }
        Ok(())
    }

    fn check(&self, element: &str, class: &str) -> Result<(), MjcfError> {
        if self.classes.contains_key(class) {
            Ok(())
        } else {
            Err(MjcfError::UnknownClass { element: element.into(), class: class.into(), classes: self.order.clone() })
        }
    }
}

/// An element with its resolved default class.
struct El<'a, 'i> {
    node: roxmltree::Node<'a, 'i>,
    defaults: Option<&'a Attrs>,
    label: String,
}

impl<'a, 'i> El<'a, 'i> {
    fn get(&self, name: &str) -> Option<&'a str> {
        self.node.attribute(name).or_else(|| self.defaults.and_then(|d| d.get(name)).map(String::as_str))
    }

    fn bad(&self, attribute: &str, value: &str, reason: impl Into<String>) -> MjcfError {
        MjcfError::BadAttribute {
            element: self.label.clone(),
            attribute: attribute.into(),
            value: value.into(),
            reason: reason.into(),
        }
    }

    /// The numbers of attribute `name` (count in `counts`), if present.
    fn floats(&self, name: &str, counts: &[usize]) -> Result<Option<Vec<f64>>, MjcfError> {
        let Some(s) = self.get(name) else { return Ok(None) };
        let v: Result<Vec<f64>, _> = s.split_whitespace().map(str::parse::<f64>).collect();
        let v = v.map_err(|_| self.bad(name, s, "is not a list of numbers"))?;
        if v.iter().any(|x| !x.is_finite()) {
            return Err(self.bad(name, s, "must hold finite numbers"));
        }
        if !counts.contains(&v.len()) {
            let want: Vec<String> = counts.iter().map(|c| c.to_string()).collect();
            return Err(self.bad(name, s, format!("has {} numbers, expected {}", v.len(), want.join(" or "))));
        }
        Ok(Some(v))
    }

    fn vec3(&self, name: &str) -> Result<Option<Vector3<f64>>, MjcfError> {
        Ok(self.floats(name, &[3])?.map(|v| Vector3::new(v[0], v[1], v[2])))
    }

    fn real(&self, name: &str, default: f64) -> Result<f64, MjcfError> {
        Ok(self.floats(name, &[1])?.map_or(default, |v| v[0]))
    }

    fn flag(&self, name: &str) -> Result<Option<bool>, MjcfError> {
        match self.get(name) {
            None | Some("auto") => Ok(None),
            Some("true") => Ok(Some(true)),
            Some("false") => Ok(Some(false)),
            Some(other) => Err(self.bad(name, other, "must be true, false or auto")),
        }
    }

    /// `pos` and the orientation, as the element's pose in its parent frame.
    fn pose(&self, c: &Compiler) -> Result<Transform, MjcfError> {
        let pos = self.vec3("pos")?.unwrap_or_else(Vector3::zeros);
        Ok(Transform::new(self.rotation(c)?, pos))
    }

    /// The element's orientation (identity if none): its own attribute, else the class's.
    fn rotation(&self, c: &Compiler) -> Result<Matrix3<f64>, MjcfError> {
        let own: Vec<&str> = ORIENTATIONS.iter().copied().filter(|o| self.node.attribute(*o).is_some()).collect();
        if own.len() > 1 {
            return Err(self.bad(own[1], self.node.attribute(own[1]).unwrap_or(""), format!("conflicts with {}: give one orientation", own[0])));
        }
        let which = own.first().copied().or_else(|| ORIENTATIONS.iter().copied().find(|o| self.get(o).is_some()));
        let Some(which) = which else { return Ok(Matrix3::identity()) };
        let raw = self.get(which).unwrap_or("");
        let angle = |a: f64| if c.degree { a.to_radians() } else { a };
        match which {
            "quat" => {
                let v = self.floats("quat", &[4])?.unwrap_or_default();
                let q = Quaternion::new(v[0], v[1], v[2], v[3]);
                if !(q.norm() > 1e-12) {
                    return Err(self.bad("quat", raw, "must be a non-zero quaternion (w x y z)"));
                }
                Ok(*UnitQuaternion::from_quaternion(q).to_rotation_matrix().matrix())
            }
            "axisangle" => {
                let v = self.floats("axisangle", &[4])?.unwrap_or_default();
                let axis = Vector3::new(v[0], v[1], v[2]);
                if !(axis.norm() > 1e-12) {
                    return Err(self.bad("axisangle", raw, "must have a non-zero axis (x y z angle)"));
                }
                Ok(rot_from_angle_axis(&nalgebra::Unit::new_normalize(axis), angle(v[3])))
            }
            "euler" => {
                let v = self.floats("euler", &[3])?.unwrap_or_default();
                let mut q = UnitQuaternion::identity();
                for (k, ch) in c.eulerseq.iter().enumerate() {
                    let axis = match ch.to_ascii_lowercase() {
                        b'x' => Vector3::x_axis(),
                        b'y' => Vector3::y_axis(),
                        _ => Vector3::z_axis(),
                    };
                    let r = UnitQuaternion::from_axis_angle(&axis, angle(v[k]));
                    // Lower case: rotating (intrinsic) axes; upper case: fixed axes.
                    q = if ch.is_ascii_lowercase() { q * r } else { r * q };
                }
                Ok(*q.to_rotation_matrix().matrix())
            }
            "xyaxes" => {
                let v = self.floats("xyaxes", &[6])?.unwrap_or_default();
                let x = Vector3::new(v[0], v[1], v[2]);
                let y = Vector3::new(v[3], v[4], v[5]);
                if !(x.norm() > 1e-12) {
                    return Err(self.bad("xyaxes", raw, "must have a non-zero x axis"));
                }
                let x = x.normalize();
                let y = y - x * x.dot(&y);
                if !(y.norm() > 1e-12) {
                    return Err(self.bad("xyaxes", raw, "must have a y axis not parallel to x"));
                }
                let y = y.normalize();
                Ok(Matrix3::from_columns(&[x, y, x.cross(&y)]))
            }
            _ => {
                let z = self.vec3("zaxis")?.unwrap_or_default();
                if !(z.norm() > 1e-12) {
                    return Err(self.bad("zaxis", raw, "must be a non-zero vector"));
                }
                Ok(z_to(&z))
            }
        }
    }
}

/// MuJoCo's `zaxis` rotation: the smallest rotation taking (0, 0, 1) to
/// `v` (180° about x when `v` points down).
fn z_to(v: &Vector3<f64>) -> Matrix3<f64> {
    let v = v.normalize();
    let axis = Vector3::z().cross(&v);
    let s = axis.norm();
    let ang = s.atan2(v.z);
    let axis = if s < 1e-10 { Vector3::x_axis() } else { nalgebra::Unit::new_normalize(axis) };
    rot_from_angle_axis(&axis, ang)
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum FromGeom {
    False,
    True,
    Auto,
}

/// `<compiler>` settings that change the numbers read.
struct Compiler {
    degree: bool,
    eulerseq: [u8; 3],
    autolimits: bool,
    inertiafromgeom: FromGeom,
    group_range: (i64, i64),
    meshdir: Option<String>,
}

impl Compiler {
    fn parse(root: roxmltree::Node, warnings: &mut Vec<String>) -> Result<Self, MjcfError> {
        let mut c = Compiler {
            degree: true,
            eulerseq: *b"xyz",
            autolimits: true,
            inertiafromgeom: FromGeom::Auto,
            group_range: (0, 5),
            meshdir: None,
        };
        let mut assetdir = None;
        for node in root.children().filter(|n| n.has_tag_name("compiler")) {
            let el = El { node, defaults: None, label: "<compiler>".into() };
            if let Some(a) = el.get("angle") {
                c.degree = match a {
                    "degree" => true,
                    "radian" => false,
                    _ => return Err(el.bad("angle", a, "must be degree or radian")),
                };
            }
            if let Some(s) = el.get("eulerseq") {
                let b = s.as_bytes();
                if b.len() != 3 || !b.iter().all(|ch| b"xyzXYZ".contains(ch)) {
                    return Err(el.bad("eulerseq", s, "must be three of x, y, z (rotating axes) or X, Y, Z (fixed axes)"));
                }
                c.eulerseq = [b[0], b[1], b[2]];
            }
            if let Some(v) = el.flag("autolimits")? {
                c.autolimits = v;
            }
            if let Some(s) = el.get("inertiafromgeom") {
                c.inertiafromgeom = match s {
                    "false" => FromGeom::False,
                    "true" => FromGeom::True,
                    "auto" => FromGeom::Auto,
                    _ => return Err(el.bad("inertiafromgeom", s, "must be false, true or auto")),
                };
            }
            if let Some(v) = el.floats("inertiagrouprange", &[2])? {
                c.group_range = (v[0] as i64, v[1] as i64);
            }
            if let Some(s) = el.get("coordinate") {
                if s != "local" {
                    return Err(MjcfError::Unsupported {
                        what: format!("<compiler coordinate=\"{s}\">"),
                        fix: "give body poses in local coordinates (MuJoCo itself no longer reads global ones)".into(),
                    });
                }
            }
            if let Some(s) = el.get("meshdir") {
                c.meshdir = Some(s.to_string());
            }
            if let Some(s) = el.get("assetdir") {
                assetdir = Some(s.to_string());
            }
            for key in ["boundmass", "boundinertia", "settotalmass"] {
                if let Some(v) = el.get(key) {
                    if v.trim().parse::<f64>().map_or(true, |x| x > 0.0) {
                        warnings.push(format!("<compiler {key}=\"{v}\"> is not applied: masses and inertias are as written"));
                    }
                }
            }
            if el.get("balanceinertia") == Some("true") {
                warnings.push("<compiler balanceinertia=\"true\"> is not applied: inertias are as written".into());
            }
        }
        if c.meshdir.is_none() {
            c.meshdir = assetdir;
        }
        Ok(c)
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum MjKind {
    Hinge,
    Slide,
    Ball,
    Free,
}

impl MjKind {
    fn moving(self) -> Option<JointKind> {
        match self {
            MjKind::Hinge => Some(JointKind::Revolute),
            MjKind::Slide => Some(JointKind::Prismatic),
            _ => None,
        }
    }
}

/// One `<joint>` after defaults, in its body's frame.
#[derive(Debug, Clone)]
struct MjJoint {
    name: String,
    kind: MjKind,
    pos: Vector3<f64>,
    axis: Vector3<f64>,
    range: Option<(f64, f64)>,
    reference: f64,
    damping: f64,
    frictionloss: f64,
    armature: f64,
    stiffness: f64,
    effort: f64,
}

/// Why one geom is not in the geometry.
enum Skip {
    /// A mesh file that is not there (path as looked for).
    MissingMesh(String),
    /// Anything else (the warning text).
    Other(String),
}

/// One `<body>` (index 0: the world body).
struct Body {
    name: String,
    parent: Option<usize>,
    /// Pose in the parent body's frame.
    pose: Transform,
    joints: Vec<usize>,
    inertial: Option<Inertial>,
    /// Geoms that carry mass in MuJoCo (for the inertia-from-geom check).
    mass_geoms: usize,
    shapes: Vec<Result<LinkGeometry, Skip>>,
    /// Visual-only geoms (contype = conaffinity = 0): shape and colour.
    visuals: Vec<Result<Visual, Skip>>,
    /// Named sites: name and pose in the body frame.
    sites: Vec<(String, Transform)>,
    children: Vec<usize>,
    gravcomp: bool,
}

impl Body {
    /// A body at `pose` in its `parent` with nothing in it yet.
    fn new(name: String, parent: Option<usize>, pose: Transform, gravcomp: bool) -> Body {
        Body { name, parent, pose, joints: Vec::new(), inertial: None, mass_geoms: 0, shapes: Vec::new(), visuals: Vec::new(), sites: Vec::new(), children: Vec::new(), gravcomp }
    }
}

/// The parsed file.
struct Tree {
    name: String,
    bodies: Vec<Body>,
    joints: Vec<MjJoint>,
    gravity: Vector3<f64>,
    /// Effort limit per joint name from actuators [N·m or N].
    actuator_effort: HashMap<String, f64>,
    /// Active `<equality><joint>`: (joint1, joint2 or none, polycoef).
    couplings: Vec<(String, Option<String>, [f64; 5])>,
    other_equalities: usize,
    inertiafromgeom: FromGeom,
}

struct Parser<'a> {
    c: Compiler,
    d: Defaults,
    dir: Option<&'a Path>,
    meshes: HashMap<String, (String, Vector3<f64>)>,
    /// `<asset> <material name rgba>` colours.
    materials: HashMap<String, [f64; 4]>,
    bodies: Vec<Body>,
    joints: Vec<MjJoint>,
}

impl<'a> Parser<'a> {
    /// `node`'s default attributes for `group`, its class being its own
    /// `class`, else `childclass`.
    fn el<'n, 'i>(&'n self, node: roxmltree::Node<'n, 'i>, group: Group, childclass: &str, label: String) -> Result<El<'n, 'i>, MjcfError> {
        let class = node.attribute("class").unwrap_or(childclass);
        self.d.check(&label, class)?;
        Ok(El { node, defaults: self.d.classes[class].get(&group), label })
    }

    /// Reads what `node` (a body or a frame, at `tf` in body `body`) holds.
    fn children(&mut self, node: roxmltree::Node, body: usize, tf: &Transform, childclass: &str) -> Result<(), MjcfError> {
        for c in node.children().filter(|n| n.is_element()) {
            let tag = c.tag_name().name();
            match tag {
                "body" => self.body(c, body, tf, childclass)?,
                "frame" => {
                    let label = format!("frame `{}` in body `{}`", c.attribute("name").unwrap_or("(unnamed)"), self.bodies[body].name);
                    let cc = c.attribute("childclass").unwrap_or(childclass).to_string();
                    self.d.check(&label, &cc)?;
                    let el = El { node: c, defaults: None, label };
                    let ftf = *tf * el.pose(&self.c)?;
                    self.children(c, body, &ftf, &cc)?;
                }
                "joint" | "freejoint" => self.joint(c, body, tf, childclass)?,
                "inertial" => {
                    let el = El { node: c, defaults: None, label: format!("inertial of body `{}`", self.bodies[body].name) };
                    let inertial = self.inertial(&el)?;
                    let i = Inertial::new(inertial.mass, tf.transform_point(&inertial.com), tf.rot * inertial.inertia * tf.rot.transpose());
                    self.bodies[body].inertial = Some(i);
                }
                "geom" => self.geom(c, body, tf, childclass)?,
                "site" => {
                    let Some(name) = c.attribute("name") else { continue };
                    let el = self.el(c, Group::Site, childclass, format!("site `{name}`"))?;
                    let pose = *tf * el.pose(&self.c)?;
                    self.bodies[body].sites.push((name.to_string(), pose));
                }
                "include" => return Err(MjcfError::Include { file: c.attribute("file").unwrap_or("").into() }),
                "replicate" | "composite" | "flexcomp" | "attach" => {
                    return Err(MjcfError::Unsupported {
                        what: format!("<{tag}> in body `{}`", self.bodies[body].name),
                        fix: "it generates bodies at compile time: save the compiled model from MuJoCo (mj_saveLastXML) and load that".into(),
                    })
                }
                _ => {}
            }
        }
        Ok(())
    }

    fn body(&mut self, node: roxmltree::Node, parent: usize, tf: &Transform, childclass: &str) -> Result<(), MjcfError> {
        let idx = self.bodies.len();
        let name = node.attribute("name").map_or_else(|| format!("body#{idx}"), str::to_string);
        let label = format!("body `{name}`");
        let cc = node.attribute("childclass").unwrap_or(childclass).to_string();
        self.d.check(&label, &cc)?;
        let el = El { node, defaults: None, label };
        let pose = *tf * el.pose(&self.c)?;
        let gravcomp = el.real("gravcomp", 0.0)? != 0.0;
        self.bodies.push(Body::new(name, Some(parent), pose, gravcomp));
        self.bodies[parent].children.push(idx);
        self.children(node, idx, &Transform::identity(), &cc)
    }

    fn joint(&mut self, node: roxmltree::Node, body: usize, tf: &Transform, childclass: &str) -> Result<(), MjcfError> {
        let id = self.joints.len();
        let name = node.attribute("name").map_or_else(|| format!("joint#{id}"), str::to_string);
        let el = self.el(node, Group::Joint, childclass, format!("joint `{name}`"))?;
        let kind = if node.has_tag_name("freejoint") {
            MjKind::Free
        } else {
            match el.get("type").unwrap_or("hinge") {
                "hinge" => MjKind::Hinge,
                "slide" => MjKind::Slide,
                "ball" => MjKind::Ball,
                "free" => MjKind::Free,
                other => return Err(el.bad("type", other, "must be hinge, slide, ball or free")),
            }
        };
        let angle = |v: f64| if kind == MjKind::Hinge && self.c.degree { v.to_radians() } else { v };
        let pos = el.vec3("pos")?.unwrap_or_else(Vector3::zeros);
        let axis = el.vec3("axis")?.unwrap_or_else(Vector3::z);
        if matches!(kind, MjKind::Hinge | MjKind::Slide) && !(axis.norm() > 1e-12) {
            return Err(el.bad("axis", el.get("axis").unwrap_or(""), "must be a non-zero vector"));
        }
        let range = el.floats("range", &[2])?;
        let limited = match el.flag("limited")? {
            Some(v) => v,
            None => self.c.autolimits && range.is_some(),
        };
        let range = match (limited, range) {
            (true, Some(r)) => {
                let (lo, hi) = (angle(r[0]), angle(r[1]));
                if !(lo < hi) {
                    return Err(el.bad("range", el.get("range").unwrap_or(""), "must have lower < upper for a limited joint"));
                }
                Some((lo, hi))
            }
            (true, None) => return Err(el.bad("limited", "true", "needs a range=\"lower upper\"")),
            (false, _) => None,
        };
        let frc = el.floats("actuatorfrcrange", &[2])?;
        let frc_limited = match el.flag("actuatorfrclimited")? {
            Some(v) => v,
            None => self.c.autolimits && frc.is_some(),
        };
        let effort = match (frc_limited, frc) {
            (true, Some(r)) if r[0] != 0.0 || r[1] != 0.0 => r[0].abs().max(r[1].abs()),
            _ => f64::INFINITY,
        };
        let non_negative = |key: &str, v: f64| if v >= 0.0 { Ok(v) } else { Err(el.bad(key, el.get(key).unwrap_or(""), "must be >= 0")) };
        let j = MjJoint {
            name,
            kind,
            pos: tf.transform_point(&pos),
            axis: tf.rot * axis,
            range,
            reference: angle(el.real("ref", 0.0)?),
            damping: non_negative("damping", el.real("damping", 0.0)?)?,
            frictionloss: non_negative("frictionloss", el.real("frictionloss", 0.0)?)?,
            armature: non_negative("armature", el.real("armature", 0.0)?)?,
            stiffness: el.real("stiffness", 0.0)?,
            effort,
        };
        self.joints.push(j);
        self.bodies[body].joints.push(id);
        Ok(())
    }

    fn inertial(&self, el: &El) -> Result<Inertial, MjcfError> {
        let mass = el.floats("mass", &[1])?.ok_or_else(|| el.bad("mass", "", "is missing: <inertial> needs mass [kg]"))?[0];
        if mass < 0.0 {
            return Err(el.bad("mass", el.get("mass").unwrap_or(""), "must be >= 0 kg"));
        }
        let com = el.vec3("pos")?.unwrap_or_else(Vector3::zeros);
        let inertia = match (el.floats("diaginertia", &[3])?, el.floats("fullinertia", &[6])?) {
            (Some(d), None) => {
                let r = el.rotation(&self.c)?;
                r * Matrix3::from_diagonal(&Vector3::new(d[0], d[1], d[2])) * r.transpose()
            }
            (None, Some(f)) => {
                if let Some(o) = ORIENTATIONS.iter().find(|o| el.node.attribute(**o).is_some()) {
                    return Err(el.bad(o, el.get(o).unwrap_or(""), "cannot go with fullinertia (the full tensor is in the body axes)"));
                }
                // fullinertia = Ixx Iyy Izz Ixy Ixz Iyz.
                Matrix3::new(f[0], f[3], f[4], f[3], f[1], f[5], f[4], f[5], f[2])
            }
            (Some(_), Some(_)) => return Err(el.bad("fullinertia", el.get("fullinertia").unwrap_or(""), "cannot go with diaginertia: give one")),
            (None, None) => return Err(el.bad("diaginertia", "", "is missing: <inertial> needs diaginertia or fullinertia [kg·m²]")),
        };
        Ok(Inertial::new(mass, com, inertia))
    }

    fn geom(&mut self, node: roxmltree::Node, body: usize, tf: &Transform, childclass: &str) -> Result<(), MjcfError> {
        let bname = self.bodies[body].name.clone();
        let name = node.attribute("name").map_or_else(|| format!("(unnamed) in body `{bname}`"), |n| format!("`{n}` in body `{bname}`"));
        let el = self.el(node, Group::Geom, childclass, format!("geom {name}"))?;
        let group = el.real("group", 0.0)? as i64;
        let mass = el.floats("mass", &[1])?.map(|v| v[0]);
        let density = el.real("density", 1000.0)?;
        let kind = el.get("type").unwrap_or("sphere").to_string();
        let in_range = group >= self.c.group_range.0 && group <= self.c.group_range.1;
        let carries_mass = in_range && mass.map_or(density > 0.0, |m| m > 0.0) && kind != "plane";
        let contype = el.real("contype", 1.0)?;
        let conaffinity = el.real("conaffinity", 1.0)?;
        let shape = self.shape(&el, &kind, &name, tf)?;
        // A visual-only geom is drawn in its `rgba`, else its material's colour.
        let rgba = match el.floats("rgba", &[4])? {
            Some(c) => Some([c[0], c[1], c[2], c[3]]),
            None => el.get("material").and_then(|m| self.materials.get(m).copied()),
        };
        let b = &mut self.bodies[body];
        b.mass_geoms += usize::from(carries_mass);
        if contype == 0.0 && conaffinity == 0.0 {
            b.visuals.push(shape.map(|shape| Visual { shape, rgba }));
        } else {
            b.shapes.push(shape);
        }
        Ok(())
    }

    /// The collision shape of a geom, placed in its body frame.
    fn shape(&self, el: &El, kind: &str, name: &str, tf: &Transform) -> Result<Result<LinkGeometry, Skip>, MjcfError> {
        let size = el.floats("size", &[1, 2, 3])?.unwrap_or_default();
        let s = |k: usize| size.get(k).copied().unwrap_or(0.0);
        let fromto = el.floats("fromto", &[6])?;
        let (pose, half_len) = match &fromto {
            Some(f) if matches!(kind, "capsule" | "cylinder" | "box" | "ellipsoid") => {
                let (a, b) = (Vector3::new(f[0], f[1], f[2]), Vector3::new(f[3], f[4], f[5]));
                let d = b - a;
                if !(d.norm() > 0.0) {
                    return Ok(Err(Skip::Other(format!("geom {name}: fromto of zero length: shape skipped"))));
                }
                (Transform::new(z_to(&d), (a + b) / 2.0), d.norm() / 2.0)
            }
            _ => (el.pose(&self.c)?, s(1)),
        };
        let origin = *tf * pose;
        let bad = |what: &str, v: f64| Skip::Other(format!("geom {name}: {what} = {v} is not > 0: shape skipped"));
        let geometry = match kind {
            "sphere" => {
                if !(s(0) > 0.0) {
                    return Ok(Err(bad("sphere radius", s(0))));
                }
                Geometry::Sphere { radius: s(0) }
            }
            "capsule" | "cylinder" => {
                if !(s(0) > 0.0) {
                    return Ok(Err(bad(&format!("{kind} radius"), s(0))));
                }
                if !(half_len > 0.0) {
                    return Ok(Err(bad(&format!("{kind} half-length"), half_len)));
                }
                if kind == "capsule" {
                    Geometry::Capsule { radius: s(0), length: 2.0 * half_len }
                } else {
                    Geometry::Cylinder { radius: s(0), length: 2.0 * half_len }
                }
            }
            "box" => {
                let half = if fromto.is_some() { Vector3::new(s(0), s(1), half_len) } else { Vector3::new(s(0), s(1), s(2)) };
                if let Some(v) = half.iter().find(|v| !(**v > 0.0)) {
                    return Ok(Err(bad("box half-size", *v)));
                }
                Geometry::Box { size: half * 2.0 }
            }
            "mesh" => {
                let Some(mesh) = el.get("mesh") else {
                    return Ok(Err(Skip::Other(format!("geom {name}: type mesh without a mesh: shape skipped"))));
                };
                let Some((file, scale)) = self.meshes.get(mesh) else {
                    return Ok(Err(Skip::Other(format!("geom {name}: mesh `{mesh}` is not an <asset> <mesh file>: shape skipped"))));
                };
                let Some(dir) = self.dir else {
                    return Ok(Err(Skip::MissingMesh(format!("{file} (a model read from a string has no folder)"))));
                };
                let path: PathBuf = if Path::new(file).is_absolute() {
                    PathBuf::from(file)
                } else {
                    match &self.c.meshdir {
                        Some(m) => dir.join(m).join(file),
                        None => dir.join(file),
                    }
                };
                if !path.is_file() {
                    return Ok(Err(Skip::MissingMesh(path.display().to_string())));
                }
                match crate::mesh::read_mesh(&path) {
                    Ok((mut vertices, triangles)) => {
                        for v in &mut vertices {
                            *v = Point3::from(v.coords.component_mul(scale));
                        }
                        Geometry::Mesh { vertices, triangles }
                    }
                    Err(e) => return Ok(Err(Skip::Other(format!("geom {name}: {e}: shape skipped")))),
                }
            }
            other => return Ok(Err(Skip::Other(format!("geom {name}: type {other} is not drawn or collided by mechlab: shape skipped")))),
        };
        Ok(Ok(LinkGeometry { origin, geometry }))
    }
}

fn parse_tree(text: &str, source_name: &str, dir: Option<&Path>, warnings: &mut Vec<String>) -> Result<Tree, MjcfError> {
    let doc = roxmltree::Document::parse(text)
        .map_err(|e| MjcfError::Parse { source_name: source_name.into(), message: e.to_string() })?;
    let root = doc.root_element();
    if !root.has_tag_name("mujoco") {
        return Err(MjcfError::Parse {
            source_name: source_name.into(),
            message: format!("the root element is <{}>, not <mujoco> (a URDF file must end in .urdf)", root.tag_name().name()),
        });
    }
    if let Some(inc) = root.descendants().find(|n| n.has_tag_name("include")) {
        return Err(MjcfError::Include { file: inc.attribute("file").unwrap_or("").into() });
    }
    let c = Compiler::parse(root, warnings)?;
    let d = Defaults::parse(root)?;
    let mut meshes = HashMap::new();
    for asset in root.children().filter(|n| n.has_tag_name("asset")) {
        for m in asset.children().filter(|n| n.has_tag_name("mesh")) {
            let Some(file) = m.attribute("file") else { continue };
            let name = m.attribute("name").map(str::to_string).unwrap_or_else(|| {
                Path::new(file).file_stem().map_or_else(|| file.to_string(), |s| s.to_string_lossy().into_owned())
            });
            let el = El { node: m, defaults: None, label: format!("mesh `{name}`") };
            let scale = el.vec3("scale")?.unwrap_or_else(|| Vector3::repeat(1.0));
            meshes.insert(name, (file.to_string(), scale));
        }
    }
    let mut materials = HashMap::new();
    for asset in root.children().filter(|n| n.has_tag_name("asset")) {
        for m in asset.children().filter(|n| n.has_tag_name("material")) {
            let Some(name) = m.attribute("name") else { continue };
            let el = El { node: m, defaults: None, label: format!("material `{name}`") };
            let c = el.floats("rgba", &[4])?.unwrap_or_else(|| vec![1.0; 4]);
            materials.insert(name.to_string(), [c[0], c[1], c[2], c[3]]);
        }
    }
    let mut gravity = Vector3::new(0.0, 0.0, -9.81);
    for o in root.children().filter(|n| n.has_tag_name("option")) {
        let el = El { node: o, defaults: None, label: "<option>".into() };
        if let Some(g) = el.vec3("gravity")? {
            gravity = g;
        }
    }
    let world = Body::new("world".into(), None, Transform::identity(), false);
    let mut p = Parser { c, d, dir, meshes, materials, bodies: vec![world], joints: Vec::new() };
    for wb in root.children().filter(|n| n.has_tag_name("worldbody")) {
        p.children(wb, 0, &Transform::identity(), "main")?;
    }

    let mut actuator_effort: HashMap<String, f64> = HashMap::new();
    for act in root.children().filter(|n| n.has_tag_name("actuator")) {
        for a in act.children().filter(|n| n.is_element() && ACTUATOR_TAGS.contains(&n.tag_name().name())) {
            let Some(joint) = a.attribute("joint") else { continue };
            let label = format!("actuator `{}`", a.attribute("name").unwrap_or(joint));
            let el = p.el(a, Group::Actuator, "main", label)?;
            let range = el.floats("forcerange", &[2])?;
            let limited = match el.flag("forcelimited")? {
                Some(v) => v,
                None => p.c.autolimits && range.is_some(),
            };
            if let (true, Some(r)) = (limited, range) {
                let gear = el.floats("gear", &[1, 2, 3, 4, 5, 6])?.map_or(1.0, |g| g[0]).abs();
                let e = gear * r[0].abs().max(r[1].abs());
                if e > 0.0 {
                    let slot = actuator_effort.entry(joint.to_string()).or_insert(f64::INFINITY);
                    *slot = slot.min(e);
                }
            }
        }
    }
    let mut couplings = Vec::new();
    let mut other_equalities = 0;
    for eq in root.children().filter(|n| n.has_tag_name("equality")) {
        for e in eq.children().filter(|n| n.is_element()) {
            let el = El { node: e, defaults: None, label: format!("<equality><{}>", e.tag_name().name()) };
            if el.flag("active")? == Some(false) {
                continue;
            }
            if e.has_tag_name("joint") {
                let Some(j1) = e.attribute("joint1") else { continue };
                let mut poly = [0.0, 1.0, 0.0, 0.0, 0.0];
                if let Some(v) = el.floats("polycoef", &[1, 2, 3, 4, 5])? {
                    poly = [0.0; 5];
                    poly[..v.len()].copy_from_slice(&v);
                }
                couplings.push((j1.to_string(), e.attribute("joint2").map(str::to_string), poly));
            } else {
                other_equalities += 1;
            }
        }
    }
    let name = root.attribute("model").unwrap_or("MuJoCo Model").to_string();
    let inertiafromgeom = p.c.inertiafromgeom;
    Ok(Tree { name, bodies: p.bodies, joints: p.joints, gravity, actuator_effort, couplings, other_equalities, inertiafromgeom })
}

// ---------------------------------------------------------------- chain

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

/// The motion of joint `j` at q: about/along its axis through its `pos`,
/// by q − ref (MuJoCo's body is in its drawn pose at q = ref).
fn motion(j: &MjJoint, kind: JointKind, q: f64) -> Transform {
    let to = Transform::new(Matrix3::identity(), j.pos);
    let back = Transform::new(Matrix3::identity(), -j.pos);
    let axis = nalgebra::Unit::new_normalize(j.axis);
    let m = match kind {
        JointKind::Revolute => Transform::rotation(rot_from_angle_axis(&axis, q - j.reference)),
        JointKind::Prismatic => Transform::new(Matrix3::identity(), axis.into_inner() * (q - j.reference)),
    };
    to * m * back
}

/// Working state of the chain assembly.
struct Builder<'a> {
    tree: &'a Tree,
    joints: Vec<Joint>,
    armature: Vec<f64>,
    base_geometry: Vec<LinkGeometry>,
    base_visuals: Vec<Visual>,
    frames: Vec<Frame>,
    locked: Vec<LockedJoint>,
    warnings: Vec<String>,
    missing_meshes: Vec<String>,
    missing_visual_meshes: Vec<String>,
}

impl Builder<'_> {
    /// Folds body `b` (its frame at `t` in chain link `idx`) into that link:
    /// a named frame, its sites, inertial and shapes.
    fn fold(&mut self, b: usize, idx: usize, t: &Transform) {
        let body = &self.tree.bodies[b];
        self.frames.push(Frame { name: body.name.clone(), link: idx, pose: *t });
        for (name, pose) in &body.sites {
            self.frames.push(Frame { name: name.clone(), link: idx, pose: *t * *pose });
        }
        let mut shapes = Vec::new();
        for s in &body.shapes {
            match s {
                Ok(g) => shapes.push(LinkGeometry { origin: *t * g.origin, geometry: g.geometry.clone() }),
                Err(Skip::MissingMesh(p)) => self.missing_meshes.push(p.clone()),
                Err(Skip::Other(w)) => self.warnings.push(w.clone()),
            }
        }
        let mut visuals = Vec::new();
        for v in &body.visuals {
            match v {
                Ok(v) => visuals.push(Visual { shape: LinkGeometry { origin: *t * v.shape.origin, geometry: v.shape.geometry.clone() }, rgba: v.rgba }),
                Err(Skip::MissingMesh(p)) => self.missing_visual_meshes.push(p.clone()),
                Err(Skip::Other(w)) => self.warnings.push(w.clone()),
            }
        }
        if idx == 0 {
            self.base_geometry.extend(shapes);
            self.base_visuals.extend(visuals);
        } else {
            let j = &mut self.joints[idx - 1];
            if let Some(i) = &body.inertial {
                j.inertial = merge_inertial(&j.inertial, t, i);
            }
            j.geometry.extend(shapes);
            j.visuals.extend(visuals);
        }
    }

    /// Total mass of body `b` and every body below it \[kg\].
    fn subtree_mass(&self, b: usize) -> f64 {
        let body = &self.tree.bodies[b];
        body.inertial.map_or(0.0, |i| i.mass) + body.children.iter().map(|&c| self.subtree_mass(c)).sum::<f64>()
    }

    /// Folds the branch from body `b` (its parent's frame at `t_parent` in
    /// chain link `idx`), its joints locked at `positions`.
    fn fold_branch(&mut self, b: usize, idx: usize, t_parent: &Transform, positions: &HashMap<usize, f64>) {
        let body = &self.tree.bodies[b];
        let mut t = *t_parent * body.pose;
        for &k in &body.joints {
            let j = &self.tree.joints[k];
            if let Some(kind) = j.kind.moving() {
                let q = positions[&k];
                t = t * motion(j, kind, q);
                let mass = self.subtree_mass(b);
                self.locked.push(LockedJoint { name: j.name.clone(), kind, position: q, link: idx, mass });
            }
        }
        self.fold(b, idx, &t);
        for &c in &body.children {
            self.fold_branch(c, idx, &t, positions);
        }
    }
}

/// The position of off-chain joint `k`: given, else following its
/// `<equality><joint>` leader, else 0.
fn lock_position(tree: &Tree, k: usize, given: &HashMap<usize, f64>, by_name: &HashMap<&str, usize>, hops: usize) -> f64 {
    if let Some(&q) = given.get(&k) {
        return q;
    }
    let j = &tree.joints[k];
    let Some((_, leader, poly)) = tree.couplings.iter().find(|(j1, _, _)| *j1 == j.name) else { return 0.0 };
    let dif = match leader.as_deref().and_then(|l| by_name.get(l)) {
        Some(&l) if hops < tree.joints.len() => lock_position(tree, l, given, by_name, hops + 1) - tree.joints[l].reference,
        _ => 0.0,
    };
    let follow = poly.iter().rev().fold(0.0, |acc, c| acc * dif + c);
    j.reference + follow
}

fn build(text: &str, source_name: &str, dir: Option<&Path>, opts: &MjcfOptions) -> Result<MjcfImport, MjcfError> {
    let mut warnings = Vec::new();
    let tree = parse_tree(text, source_name, dir, &mut warnings)?;
    let bodies = &tree.bodies;
    for (what, dup) in [
        ("body", first_duplicate(bodies.iter().map(|b| b.name.as_str()))),
        ("joint", first_duplicate(tree.joints.iter().map(|j| j.name.as_str()))),
        ("site", first_duplicate(bodies.iter().flat_map(|b| b.sites.iter().map(|s| s.0.as_str())))),
    ] {
        if let Some((name, count)) = dup {
            return Err(MjcfError::Duplicate { what, name, count });
        }
    }
    let body_id: HashMap<&str, usize> = bodies.iter().enumerate().map(|(i, b)| (b.name.as_str(), i)).collect();
    let site_of: HashMap<&str, (usize, Transform)> =
        bodies.iter().enumerate().flat_map(|(i, b)| b.sites.iter().map(move |(n, p)| (n.as_str(), (i, *p)))).collect();
    let body_names = || bodies.iter().map(|b| b.name.clone()).collect::<Vec<_>>();

    let root = match &opts.root {
        Some(r) => *body_id
            .get(r.as_str())
            .ok_or_else(|| MjcfError::UnknownOption { option: "root", name: r.clone(), names: body_names() })?,
        None => 0,
    };
    let root_name = bodies[root].name.clone();
    if !bodies[root].joints.is_empty() {
        let names: Vec<&str> = bodies[root].joints.iter().map(|&k| tree.joints[k].name.as_str()).collect();
        warnings.push(format!("joints of the root body `{root_name}` are ignored (the root is the fixed base): {}", names.join(", ")));
    }

    // The subtree below the root, with the moving-joint depth of each body.
    let mut subtree = vec![root];
    let mut depth: HashMap<usize, usize> = [(root, 0)].into_iter().collect();
    let mut i = 0;
    while i < subtree.len() {
        let b = subtree[i];
        for &c in &bodies[b].children {
            let own = bodies[c].joints.iter().filter(|&&k| tree.joints[k].kind.moving().is_some()).count();
            depth.insert(c, depth[&b] + own);
            subtree.push(c);
        }
        i += 1;
    }
    if root != 0 {
        warnings.push(format!("bodies outside the subtree of root `{root_name}` are ignored"));
    }
    for &b in subtree.iter().skip(1) {
        let body = &bodies[b];
        for &k in &body.joints {
            let j = &tree.joints[k];
            if j.kind.moving().is_none() {
                let kind = if j.kind == MjKind::Ball { "ball" } else { "free" };
                return Err(MjcfError::UnsupportedJoint { joint: j.name.clone(), body: body.name.clone(), kind: kind.into() });
            }
        }
        if depth[&b] == 0 {
            continue; // fixed to the base: its mass is carried by the base
        }
        // MuJoCo computes the inertia from the geoms where this loader cannot.
        match tree.inertiafromgeom {
            FromGeom::True if body.mass_geoms > 0 => {
                return Err(MjcfError::InertiaFromGeom {
                    body: body.name.clone(),
                    reason: "<compiler inertiafromgeom=\"true\"> makes MuJoCo compute its inertia from its geoms".into(),
                })
            }
            FromGeom::Auto if body.inertial.is_none() && body.mass_geoms > 0 => {
                return Err(MjcfError::InertiaFromGeom {
                    body: body.name.clone(),
                    reason: format!("it has no <inertial>, so MuJoCo computes its mass from its {} geom(s)", body.mass_geoms),
                })
            }
            _ => {}
        }
    }

    // The tip: a body or a site.
    let (tip_body, tip_site, tip_name) = match &opts.tip {
        Some(t) => {
            let (b, s) = match (body_id.get(t.as_str()), site_of.get(t.as_str())) {
                (Some(_), Some(_)) => {
                    return Err(MjcfError::NoChain {
                        root: root_name,
                        tip: t.clone(),
                        reason: "the name is both a body and a site: rename one".into(),
                    })
                }
                (Some(&b), None) => (b, None),
                (None, Some(&(b, pose))) => (b, Some(pose)),
                (None, None) => {
                    let mut names = body_names();
                    names.extend(site_of.keys().map(|s| s.to_string()));
                    return Err(MjcfError::UnknownOption { option: "tip", name: t.clone(), names });
                }
            };
            if !depth.contains_key(&b) {
                return Err(MjcfError::NoChain { root: root_name, tip: t.clone(), reason: "the tip is not below the root".into() });
            }
            (b, s, t.clone())
        }
        None => {
            // Leaves: named sites, and bodies without child bodies or sites.
            let mut leaves: Vec<(usize, Option<Transform>, String)> = Vec::new();
            for &b in &subtree {
                if depth[&b] == 0 {
                    continue;
                }
                let body = &bodies[b];
                for (n, p) in &body.sites {
                    leaves.push((b, Some(*p), n.clone()));
                }
                if body.children.is_empty() && body.sites.is_empty() {
                    leaves.push((b, None, body.name.clone()));
                }
            }
            match leaves.len() {
                1 => leaves.pop().expect("one leaf"),
                0 => {
                    return Err(MjcfError::NoChain {
                        root: root_name,
                        tip: "-".into(),
                        reason: "no hinge or slide joint below the root".into(),
                    })
                }
                _ => {
                    let candidates = leaves.iter().map(|(b, _, n)| format!("{n} ({} joints)", depth[b])).collect();
                    return Err(MjcfError::NoTip { root: root_name, candidates });
                }
            }
        }
    };
    if depth[&tip_body] == 0 {
        return Err(MjcfError::NoChain { root: root_name, tip: tip_name, reason: "the path has no hinge or slide joint".into() });
    }

    // The path root → tip body (root excluded).
    let mut path = Vec::new();
    let mut b = tip_body;
    while b != root {
        path.push(b);
        b = bodies[b].parent.expect("a body below the root has a parent");
    }
    path.reverse();
    let on_path: HashSet<usize> = path.iter().copied().collect();
    let chain_joints: HashSet<usize> = path.iter().flat_map(|&b| bodies[b].joints.iter().copied()).collect();

    // Lock positions of the off-chain moving joints.
    let off_moving: Vec<usize> = subtree
        .iter()
        .skip(1)
        .filter(|b| !on_path.contains(b))
        .flat_map(|&b| bodies[b].joints.iter().copied())
        .filter(|&k| tree.joints[k].kind.moving().is_some())
        .collect();
    let by_name: HashMap<&str, usize> = tree.joints.iter().enumerate().map(|(k, j)| (j.name.as_str(), k)).collect();
    let mut given: HashMap<usize, f64> = HashMap::new();
    for (name, q) in &opts.locked {
        let k = by_name.get(name.as_str()).copied();
        if k.is_some_and(|k| chain_joints.contains(&k)) {
            return Err(MjcfError::BadLock { joint: name.clone(), reason: "is a joint of the chain (it moves)".into() });
        }
        let Some(k) = k.filter(|k| off_moving.contains(k)) else {
            let avail: Vec<&str> = off_moving.iter().map(|&k| tree.joints[k].name.as_str()).collect();
            return Err(MjcfError::BadLock {
                joint: name.clone(),
                reason: format!("not an off-chain moving joint; those are: [{}]", avail.join(", ")),
            });
        };
        if !q.is_finite() {
            return Err(MjcfError::BadLock { joint: name.clone(), reason: format!("position {q} is not finite") });
        }
        given.insert(k, *q);
    }
    let positions: HashMap<usize, f64> =
        off_moving.iter().map(|&k| (k, lock_position(&tree, k, &given, &by_name, 0))).collect();
    for (j1, j2, _) in &tree.couplings {
        let (a, b) = (by_name.get(j1.as_str()), j2.as_deref().and_then(|n| by_name.get(n)));
        let chain_a = a.is_some_and(|k| chain_joints.contains(k));
        let chain_b = b.is_some_and(|k| chain_joints.contains(k));
        if chain_a || chain_b {
            warnings.push(format!(
                "<equality><joint joint1=\"{j1}\" joint2=\"{}\"> is not enforced: a chain joint cannot be coupled (off-chain joints stay locked)",
                j2.as_deref().unwrap_or("")
            ));
        }
    }
    if tree.other_equalities > 0 {
        warnings.push(format!("{} <equality> constraints other than joint couplings are ignored: the chain is an open tree", tree.other_equalities));
    }

    let mut bld = Builder {
        tree: &tree,
        joints: Vec::new(),
        armature: Vec::new(),
        base_geometry: Vec::new(),
        base_visuals: Vec::new(),
        frames: Vec::new(),
        locked: Vec::new(),
        warnings,
        missing_meshes: Vec::new(),
        missing_visual_meshes: Vec::new(),
    };
    bld.fold(root, 0, &Transform::identity());
    let mut pending = Transform::identity(); // the current body's frame in the last chain link frame
    let mut current = root;
    let mut step = 0;
    loop {
        let idx = bld.joints.len();
        for &c in &bodies[current].children {
            if !on_path.contains(&c) {
                bld.fold_branch(c, idx, &pending, &positions);
            }
        }
        let Some(&next) = path.get(step) else { break };
        step += 1;
        let body = &bodies[next];
        let mut base = pending * body.pose;
        let moving: Vec<usize> = body.joints.iter().copied().filter(|&k| tree.joints[k].kind.moving().is_some()).collect();
        for &k in &moving {
            let j = &tree.joints[k];
            let kind = j.kind.moving().expect("moving joint");
            let origin = base * Transform::new(Matrix3::identity(), j.pos);
            let mut limits = Limits::default();
            if let Some((lo, hi)) = j.range {
                limits.lower = lo;
                limits.upper = hi;
            } else if kind == JointKind::Prismatic {
                bld.warnings.push(format!("joint `{}`: slide joint without a range: no position limits", j.name));
            }
            limits.effort = j.effort.min(tree.actuator_effort.get(&j.name).copied().unwrap_or(f64::INFINITY));
            if j.stiffness != 0.0 {
                bld.warnings.push(format!("joint `{}`: spring stiffness {} is ignored (no joint springs in the chain model)", j.name, j.stiffness));
            }
            bld.joints.push(
                Joint::new(j.name.clone(), kind, Placement::origin_axis(origin, j.axis))
                    .with_offset(-j.reference)
                    .with_limits(limits)
                    .with_friction(Friction { viscous: j.damping, coulomb: j.frictionloss }),
            );
            bld.armature.push(j.armature);
            base = Transform::new(Matrix3::identity(), -j.pos);
        }
        pending = base;
        if body.gravcomp {
            bld.warnings.push(format!("body `{}`: gravcomp is ignored (the chain's gravity acts on every link)", body.name));
        }
        bld.fold(next, bld.joints.len(), &pending);
        current = next;
    }
    let tool = match tip_site {
        Some(p) => pending * p,
        None => pending,
    };

    if bld.armature.iter().any(|&a| a != 0.0) {
        bld.warnings.push(format!(
            "joint armature (rotor inertia MuJoCo adds to the diagonal of M) is not in the chain's link inertias: {:?} (MjcfImport::armature)",
            bld.armature
        ));
    }
    if let Some(first) = bld.missing_meshes.first() {
        let n = bld.missing_meshes.len();
        bld.warnings.push(format!("{n} collision mesh geom(s) skipped: mesh file not found (e.g. {first}); the dynamics do not use them"));
    }
    if let Some(first) = bld.missing_visual_meshes.first() {
        let n = bld.missing_visual_meshes.len();
        bld.warnings.push(format!("{n} visual mesh geom(s) skipped: mesh file not found (e.g. {first}); those links are drawn from their collision shapes (or a capsule)"));
    }
    // Σ0 is the root body: its world pose at q = 0 is the base.
    let mut base = Transform::identity();
    let mut b = root;
    while let Some(parent) = bodies[b].parent {
        let mut t = bodies[b].pose;
        for &k in &bodies[b].joints {
            let j = &tree.joints[k];
            if let Some(kind) = j.kind.moving() {
                t = t * motion(j, kind, 0.0);
            }
        }
        base = t * base;
        b = parent;
    }
    let mut builder = Model::builder(tree.name.clone()).base(base).gravity(tree.gravity).tool(tool).base_geometry(bld.base_geometry).base_visuals(bld.base_visuals);
    for j in bld.joints {
        builder = builder.joint(j);
    }
    for f in bld.frames {
        builder = builder.frame(f);
    }
    for l in bld.locked {
        builder = builder.locked(l);
    }
    Ok(MjcfImport { model: builder.build()?, armature: bld.armature, warnings: bld.warnings })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The pose of body `a` (a hinge below the world) in a one-body model.
    fn body_rot(compiler: &str, orientation: &str) -> Matrix3<f64> {
        let xml = format!(
            r#"<mujoco><compiler {compiler}/><worldbody><body name="a" {orientation}><joint name="j"/>
               <inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/></body></worldbody></mujoco>"#
        );
        let m = from_mjcf_str(&xml).unwrap();
        let Placement::Origin { origin, .. } = m.joints()[0].placement else { panic!("origin placement") };
        origin.rot
    }

    #[test]
    fn euler_sequences_with_fixed_and_rotating_axes_match_mujoco() {
        // MuJoCo 4.0.1, mju_quat2Mat(body_quat) of euler="10 20 30" (degrees), rounded to 1e-12.
        let cases = [
            ("XYZ", [[0.813797681349, -0.44096961053, 0.37852230637], [0.469846310393, 0.882564119259, 0.018028311236], [-0.342020143326, 0.163175911167, 0.925416578398]]),
            ("xYz", [[0.843493268656, -0.418412044417, 0.336824088833], [0.492403876506, 0.852868531952, -0.173648177667], [-0.214610177143, 0.312324556019, 0.925416578398]]),
        ];
        for (seq, want) in cases {
            let r = body_rot(&format!(r#"angle="degree" eulerseq="{seq}""#), r#"euler="10 20 30""#);
            for i in 0..3 {
                for k in 0..3 {
                    assert!((r[(i, k)] - want[i][k]).abs() < 1e-11, "{seq} [{i}][{k}]: {} vs {}", r[(i, k)], want[i][k]);
                }
            }
        }
    }

    #[test]
    fn zaxis_down_is_a_half_turn_about_x_and_quaternions_are_normalised() {
        let r = body_rot(r#"angle="radian""#, r#"zaxis="0 0 -2""#);
        assert!((r - Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0)).abs().max() < 1e-15);
        let r = body_rot(r#"angle="radian""#, r#"quat="1 0 0 1""#);
        assert!((r - crate::transforms::rot_z(std::f64::consts::FRAC_PI_2)).abs().max() < 1e-15);
        let e = from_mjcf_str(r#"<mujoco><worldbody><body name="a" quat="1 0 0 0" euler="0 0 1"><joint/></body></worldbody></mujoco>"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("body `a`: euler=\"0 0 1\" conflicts with quat"), "{e}");
    }

    #[test]
    fn nested_classes_inherit_attribute_by_attribute_and_a_joint_pos_moves_the_joint_frame() {
        let xml = r#"<mujoco><compiler angle="radian"/>
            <default><joint damping="2" range="-1 1"/>
              <default class="a"><joint frictionloss="0.5"/>
                <default class="b"><joint range="-2 3" armature="0.3"/></default></default></default>
            <worldbody><body name="l1" pos="0 0 1" childclass="b"><joint name="j" pos="0.1 0 0" axis="0 1 0"/>
              <inertial pos="0.2 0 0" mass="1" diaginertia="1 1 1"/></body></worldbody></mujoco>"#;
        let imp = parse_mjcf(xml, None, &MjcfOptions::default()).unwrap();
        let j = &imp.model.joints()[0];
        assert_eq!((j.limits.lower, j.limits.upper), (-2.0, 3.0));
        assert_eq!((j.friction.viscous, j.friction.coulomb), (2.0, 0.5));
        assert_eq!(imp.armature, [0.3]);
        let Placement::Origin { origin, axis } = j.placement else { panic!("origin placement") };
        assert_eq!(origin.pos, Vector3::new(0.1, 0.0, 1.0));
        assert_eq!(axis.into_inner(), Vector3::y());
        // The link frame is the joint frame: the COM moves by −pos, the hand (the body frame) too.
        assert!((j.inertial.com - Vector3::new(0.1, 0.0, 0.0)).norm() < 1e-15);
        assert!((imp.model.tool().pos - Vector3::new(-0.1, 0.0, 0.0)).norm() < 1e-15);
    }

    #[test]
    fn visual_geoms_become_coloured_visuals_and_a_missing_visual_mesh_is_one_note() {
        let dir = std::env::temp_dir().join(format!("mechlab-mjcf-visual-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("tetra.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n").unwrap();
        let xml = r#"<mujoco><compiler angle="radian"/>
            <default><default class="visual"><geom contype="0" conaffinity="0" group="2" rgba="0.1 0.2 0.3 1"/></default></default>
            <asset><material name="paint" rgba="0.9 0.4 0.1 1"/><mesh name="tetra" file="tetra.obj" scale="0.5 0.5 0.5"/><mesh name="gone" file="gone.obj"/></asset>
            <worldbody><geom class="visual" type="box" size="0.1 0.1 0.05"/>
              <body name="l1"><joint name="j" axis="0 0 1"/><inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/>
                <geom type="capsule" fromto="0 0 0 0.5 0 0" size="0.05"/>
                <geom class="visual" type="mesh" mesh="tetra" pos="0.2 0 0"/>
                <geom type="sphere" size="0.06" contype="0" conaffinity="0" material="paint"/>
                <geom class="visual" type="mesh" mesh="gone"/>
              </body></worldbody></mujoco>"#;
        let imp = parse_mjcf(xml, Some(&dir), &MjcfOptions::default()).unwrap();
        let j = &imp.model.joints()[0];
        assert_eq!(j.geometry.len(), 1, "the capsule collides; visual geoms do not");
        assert_eq!(j.visuals.len(), 2);
        // The class's rgba; the mesh scaled and placed.
        assert_eq!(j.visuals[0].rgba, Some([0.1, 0.2, 0.3, 1.0]));
        let Geometry::Mesh { vertices, .. } = &j.visuals[0].shape.geometry else { panic!("mesh") };
        assert_eq!(vertices.iter().map(|v| v.x).fold(0.0, f64::max), 0.5);
        assert!((j.visuals[0].shape.origin.pos.x - 0.2).abs() < 1e-15);
        // No rgba of its own or from a class: the material's.
        assert_eq!(j.visuals[1].rgba, Some([0.9, 0.4, 0.1, 1.0]));
        assert_eq!(j.visuals[1].shape.geometry, Geometry::Sphere { radius: 0.06 });
        // The world's visual box is the base's.
        assert_eq!(imp.model.base_visuals().len(), 1);
        assert!(imp.model.base_geometry().is_empty());
        // The missing visual mesh: one note; the model loads.
        assert_eq!(imp.warnings.len(), 1, "{:?}", imp.warnings);
        assert!(imp.warnings[0].starts_with("1 visual mesh geom(s) skipped") && imp.warnings[0].contains("gone.obj"), "{}", imp.warnings[0]);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
