//! URDF import of serial chains (§3.1 general joint placement): revolute,
//! continuous and prismatic joints become [`Placement::Origin`] joints; fixed
//! joints are merged into their parent (transforms folded into the next
//! joint's origin or the tool, inertials lumped into the parent link); a
//! branching tree or a closed loop is refused with the link it happens at.
//!
//! The root link's frame is the reference frame (base = identity); links fixed
//! to the root carry no dynamics and their inertials are dropped.
//!
//! Each link's `<collision>` shapes (box, cylinder, capsule, sphere, and STL
//! meshes, binary or ASCII, with their scale) become its
//! [`crate::chain::LinkGeometry`] in the link frame; those of
//! fixed child links move into the parent with the fixed transform. Mesh
//! files are found relative to the URDF file (`file://` accepted); a
//! `package://` path, a mesh read from a string, or a non-STL mesh is an error
//! that names the link and file.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Matrix3, Point3, Vector3};
use thiserror::Error;

use crate::chain::{Friction, Geometry, Inertial, Joint, JointKind, Limits, LinkGeometry, Model, Placement};
use crate::error::ModelError;
use crate::transforms::{rot_from_rpy, Rpy, Transform};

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
    /// A link has more than one child joint: the robot is a tree, not a chain.
    #[error("link `{link}` has {} child joints ({}): a branching tree is not a serial chain", joints.len(), joints.join(", "))]
    Branching {
        /// The link where the tree branches.
        link: String,
        /// Its child joints.
        joints: Vec<String>,
    },
    /// A link is the child of several joints, or the joints form a cycle.
    #[error("closed loop at link `{link}` (joints {}): only open serial chains are supported", joints.join(", "))]
    ClosedLoop {
        /// A link on the loop.
        link: String,
        /// The joints involved.
        joints: Vec<String>,
    },
    /// Not exactly one root link (a link that is no joint's child).
    #[error("expected exactly one root link, found {}: [{}]", roots.len(), roots.join(", "))]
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
    /// Floating, planar or spherical joints are not serial-chain joints here.
    #[error("joint `{joint}` has unsupported type {kind}: use revolute, continuous, prismatic or fixed")]
    UnsupportedJoint {
        /// The joint.
        joint: String,
        /// Its URDF type.
        kind: String,
    },
    /// A `<collision>` mesh could not be read.
    #[error("link `{link}`: collision mesh `{file}`: {reason}")]
    Mesh {
        /// The link.
        link: String,
        /// The mesh file name as written in the URDF.
        file: String,
        /// Why, and what to do.
        reason: String,
    },
    /// The chain's parameters are invalid (the error names the joint and field).
    #[error(transparent)]
    Model(#[from] ModelError),
}

/// Reads a URDF file and builds its serial chain.
pub fn from_urdf_file(path: impl AsRef<Path>) -> Result<Model, UrdfError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path)
        .map_err(|e| UrdfError::Parse { source_name: path.display().to_string(), message: e.to_string() })?;
    let robot = urdf_rs::read_from_string(&text)
        .map_err(|e| UrdfError::Parse { source_name: path.display().to_string(), message: e.to_string() })?;
    build(&robot, Some(path.parent().unwrap_or(Path::new("."))))
}

/// Parses URDF text and builds its serial chain (meshes cannot be resolved:
/// use [`from_urdf_file`] for a URDF with mesh collisions).
pub fn from_urdf_str(text: &str) -> Result<Model, UrdfError> {
    let robot = urdf_rs::read_from_string(text)
        .map_err(|e| UrdfError::Parse { source_name: "<string>".into(), message: e.to_string() })?;
    from_robot(&robot)
}

/// The `<collision>` shapes of `link` in its frame; meshes are read relative
/// to `dir` (the URDF file's folder).
fn link_geometry(link: &urdf_rs::Link, dir: Option<&Path>) -> Result<Vec<LinkGeometry>, UrdfError> {
    let mut out = Vec::with_capacity(link.collision.len());
    for c in &link.collision {
        let geometry = match &c.geometry {
            urdf_rs::Geometry::Box { size } => Geometry::Box { size: Vector3::from(size.0) },
            urdf_rs::Geometry::Cylinder { radius, length } => Geometry::Cylinder { radius: *radius, length: *length },
            urdf_rs::Geometry::Capsule { radius, length } => Geometry::Capsule { radius: *radius, length: *length },
            urdf_rs::Geometry::Sphere { radius } => Geometry::Sphere { radius: *radius },
            urdf_rs::Geometry::Mesh { filename, scale } => {
                let err = |reason: String| UrdfError::Mesh { link: link.name.clone(), file: filename.clone(), reason };
                if filename.starts_with("package://") {
                    return Err(err("package:// paths cannot be resolved here: give the path relative to the URDF file".into()));
                }
                let Some(dir) = dir else {
                    return Err(err("a URDF read from a string has no folder to find meshes in: read it from its file".into()));
                };
                let rel = filename.strip_prefix("file://").unwrap_or(filename);
                if !rel.to_ascii_lowercase().ends_with(".stl") {
                    return Err(err("only STL meshes are read: convert it to STL or give primitive <collision> shapes".into()));
                }
                let bytes = std::fs::read(dir.join(rel)).map_err(|e| err(format!("cannot read {}: {e}", dir.join(rel).display())))?;
                let (mut vertices, triangles) = crate::stl::parse(&bytes).map_err(|e| err(e.to_string()))?;
                let k = scale.map(|v| Vector3::from(v.0)).unwrap_or(Vector3::repeat(1.0));
                for v in &mut vertices {
                    *v = Point3::from(v.coords.component_mul(&k));
                }
                Geometry::Mesh { vertices, triangles }
            }
        };
        let bad = |name: &str, v: f64| -> Result<(), UrdfError> {
            if v > 0.0 && v.is_finite() {
                Ok(())
            } else {
                Err(ModelError::InvalidParameter { name: format!("link {} collision {name}", link.name), value: v, rule: "must be > 0" }.into())
            }
        };
        match &geometry {
            Geometry::Box { size } => size.iter().try_for_each(|&v| bad("box size", v))?,
            Geometry::Cylinder { radius, length } | Geometry::Capsule { radius, length } => {
                bad("radius", *radius)?;
                bad("length", *length)?;
            }
            Geometry::Sphere { radius } => bad("radius", *radius)?,
            Geometry::Mesh { .. } => {}
        }
        out.push(LinkGeometry { origin: pose(&c.origin), geometry });
    }
    Ok(out)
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
fn merge_inertial(acc: &Inertial, t: &Transform, other: &Inertial) -> Inertial {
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

/// Builds the serial chain of a parsed URDF robot (see the module doc for
/// the rules; mesh collisions cannot be resolved without the file's folder:
/// use [`from_urdf_file`]).
pub fn from_robot(robot: &urdf_rs::Robot) -> Result<Model, UrdfError> {
    build(robot, None)
}

#[allow(clippy::neg_cmp_op_on_partial_ord)] // `!(n > 0)` also rejects NaN
fn build(robot: &urdf_rs::Robot, dir: Option<&Path>) -> Result<Model, UrdfError> {
    let links: HashMap<&str, &urdf_rs::Link> = robot.links.iter().map(|l| (l.name.as_str(), l)).collect();
    let mut parent_joint: HashMap<&str, Vec<usize>> = HashMap::new();
    let mut child_joints: HashMap<&str, Vec<usize>> = HashMap::new();
    for (k, j) in robot.joints.iter().enumerate() {
        for l in [&j.parent.link, &j.child.link] {
            if !links.contains_key(l.as_str()) {
                return Err(UrdfError::UnknownLink { joint: j.name.clone(), link: l.clone() });
            }
        }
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
    let roots: Vec<&str> =
        robot.links.iter().map(|l| l.name.as_str()).filter(|n| !parent_joint.contains_key(n)).collect();
    if roots.len() != 1 {
        if roots.is_empty() {
            let l = &robot.links[0].name;
            return Err(UrdfError::ClosedLoop { link: l.clone(), joints: names(&parent_joint[l.as_str()]) });
        }
        return Err(UrdfError::Roots { roots: roots.iter().map(|s| s.to_string()).collect() });
    }

    let mut builder = Model::builder(robot.name.clone());
    let mut joints: Vec<Joint> = Vec::new();
    let mut pending = Transform::identity(); // fixed transform since the last movable link frame
    let mut current = roots[0];
    let mut visited: std::collections::HashSet<&str> = [current].into_iter().collect();
    loop {
        let ks = child_joints.get(current).map(Vec::as_slice).unwrap_or(&[]);
        if ks.len() > 1 {
            return Err(UrdfError::Branching { link: current.to_string(), joints: names(ks) });
        }
        let Some(&k) = ks.first() else { break };
        let uj = &robot.joints[k];
        if !visited.insert(uj.child.link.as_str()) {
            return Err(UrdfError::ClosedLoop { link: current.to_string(), joints: vec![uj.name.clone()] });
        }
        let child = links[uj.child.link.as_str()];
        let origin = pending * pose(&uj.origin);
        let kind = match uj.joint_type {
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => Some(JointKind::Revolute),
            urdf_rs::JointType::Prismatic => Some(JointKind::Prismatic),
            urdf_rs::JointType::Fixed => None,
            ref other => {
                return Err(UrdfError::UnsupportedJoint { joint: uj.name.clone(), kind: format!("{other:?}").to_lowercase() })
            }
        };
        match kind {
            None => {
                pending = origin;
                if let Some(last) = joints.last_mut() {
                    last.inertial = merge_inertial(&last.inertial, &pending, &link_inertial(child));
                    for g in link_geometry(child, dir)? {
                        last.geometry.push(LinkGeometry { origin: pending * g.origin, geometry: g.geometry });
                    }
                }
            }
            Some(kind) => {
                let axis = Vector3::from(uj.axis.xyz.0);
                if !(axis.norm() > 0.0) {
                    return Err(ModelError::InvalidParameter {
                        name: format!("joint {} axis", uj.name),
                        value: axis.norm(),
                        rule: "must be a non-zero vector",
                    }
                    .into());
                }
                let l = &uj.limit;
                let mut limits = Limits { velocity: limit_or_inf(l.velocity), effort: limit_or_inf(l.effort), ..Limits::default() };
                if uj.joint_type != urdf_rs::JointType::Continuous && (l.lower != 0.0 || l.upper != 0.0) {
                    limits.lower = l.lower;
                    limits.upper = l.upper;
                }
                let friction = uj
                    .dynamics
                    .as_ref()
                    .map(|d| Friction { viscous: d.damping, coulomb: d.friction })
                    .unwrap_or_default();
                joints.push(
                    Joint::new(uj.name.clone(), kind, Placement::origin_axis(origin, axis))
                        .with_limits(limits)
                        .with_friction(friction)
                        .with_inertial(link_inertial(child))
                        .with_geometry(link_geometry(child, dir)?),
                );
                pending = Transform::identity();
            }
        }
        current = uj.child.link.as_str();
    }
    if let Some(stray) = robot.links.iter().find(|l| !visited.contains(l.name.as_str())) {
        // Every link has one parent and the root reaches none of these: they form a cycle.
        let joints = parent_joint.get(stray.name.as_str()).map(|ks| names(ks)).unwrap_or_default();
        return Err(UrdfError::ClosedLoop { link: stray.name.clone(), joints });
    }
    for j in joints {
        builder = builder.joint(j);
    }
    Ok(builder.tool(pending).build()?)
}
