//! §3.1 model files: a serial chain written as a DH table in TOML, for
//! `mechlab eval MODEL.toml` and scenes (a scene's mechanism is a builtin, a
//! DH table or a URDF path). Example: `scenes/models/puma560.toml`.
//!
//! ```toml
//! name = "my_arm"
//! convention = "standard_dh"        # or "modified_dh"
//! gravity = [0.0, 0.0, -9.81]       # m/s², in Σ0 (default: z up)
//! tool = { xyz = [0.0, 0.0, 0.1], rpy = [0.0, 0.0, 0.0] }   # optional, also `base`
//!
//! [[joints]]
//! kind = "revolute"                 # or "prismatic"
//! a = 0.0                           # m      (a_i, or a_{i-1} for modified DH)
//! alpha = 1.5707963267948966        # rad    (α_i, or α_{i-1})
//! d = 0.67                          # m
//! theta = 0.0                       # rad
//! limits = [-2.79, 2.79]            # optional, rad or m
//! mass = 1.0                        # kg
//! com = [0.0, 0.0, 0.0]             # m, link frame
//! inertia = [0.1, 0.1, 0.1]         # kg·m² about the COM: [Ixx, Iyy, Izz] or a 3×3 row list
//! ```
//!
//! Unknown keys are rejected; errors name the file and the field
//! (`joints[2].mass = -1: ...`).

use std::path::Path;

use mechanics::chain::{Inertial, Joint, JointKind, Limits, Model, Placement};
use mechanics::transforms::{Rpy, Transform};
use nalgebra::{Matrix3, Vector3};
use serde::Deserialize;

use crate::error::SceneError;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ModelFile {
    name: String,
    convention: Convention,
    #[serde(default = "z_up_gravity")]
    gravity: [f64; 3],
    base: Option<Pose>,
    tool: Option<Pose>,
    joints: Vec<JointRow>,
}

fn z_up_gravity() -> [f64; 3] {
    [0.0, 0.0, -mechanics::conventions::STANDARD_GRAVITY]
}

#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(rename_all = "snake_case")]
enum Convention {
    StandardDh,
    ModifiedDh,
}

#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(rename_all = "snake_case")]
enum Kind {
    Revolute,
    Prismatic,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Pose {
    #[serde(default)]
    xyz: [f64; 3],
    #[serde(default)]
    rpy: [f64; 3],
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum InertiaSpec {
    Diagonal([f64; 3]),
    Full([[f64; 3]; 3]),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct JointRow {
    name: Option<String>,
    kind: Kind,
    a: f64,
    alpha: f64,
    d: f64,
    #[serde(default)]
    theta: f64,
    #[serde(default)]
    offset: f64,
    limits: Option<[f64; 2]>,
    velocity_limit: Option<f64>,
    effort_limit: Option<f64>,
    #[serde(default)]
    mass: f64,
    #[serde(default)]
    com: [f64; 3],
    inertia: Option<InertiaSpec>,
}

impl Pose {
    fn transform(&self) -> Transform {
        let [roll, pitch, yaw] = self.rpy;
        Transform::from_xyz_rpy(Vector3::from(self.xyz), Rpy { roll, pitch, yaw })
    }
}

/// Reads a TOML model file into a chain [`Model`].
pub fn load_model(path: &Path) -> Result<Model, SceneError> {
    let text = crate::error::read_text(path)?;
    parse_model(&text, path)
}

/// Parses TOML model text (`path` is used in messages).
pub fn parse_model(text: &str, path: &Path) -> Result<Model, SceneError> {
    let file: ModelFile = crate::error::parse_toml(text, path)?;
    let invalid = |field: String, value: String, rule: &str| SceneError::invalid(path, &field, value, rule);
    if file.joints.is_empty() {
        return Err(invalid("joints".into(), "[]".into(), "a model needs at least one [[joints]] row"));
    }
    let mut builder = Model::builder(file.name.clone()).gravity(Vector3::from(file.gravity));
    if let Some(b) = &file.base {
        builder = builder.base(b.transform());
    }
    if let Some(t) = &file.tool {
        builder = builder.tool(t.transform());
    }
    for (i, row) in file.joints.iter().enumerate() {
        if !(row.mass.is_finite() && (0.0..=1e6).contains(&row.mass)) {
            return Err(invalid(format!("joints[{i}].mass"), row.mass.to_string(), "must be a finite number in [0, 1e6] kg"));
        }
        for (key, v) in [("a", row.a), ("alpha", row.alpha), ("d", row.d), ("theta", row.theta), ("offset", row.offset)]
            .into_iter()
            .chain(row.com.iter().map(|c| ("com", *c)))
        {
            if !(v.is_finite() && v.abs() <= 1e3) {
                return Err(invalid(format!("joints[{i}].{key}"), v.to_string(), "must be finite, within ±1000 (m or rad)"));
            }
        }
        let inertia_ok = match &row.inertia {
            None => true,
            Some(InertiaSpec::Diagonal(d)) => d.iter().all(|x| x.is_finite() && *x >= 0.0),
            Some(InertiaSpec::Full(m)) => m.iter().flatten().all(|x| x.is_finite()),
        };
        if !inertia_ok {
            return Err(invalid(format!("joints[{i}].inertia"), format!("{:?}", row.inertia), "entries must be finite (diagonal >= 0)"));
        }
        if let Some(n) = &row.name {
            if file.joints[..i].iter().any(|o| o.name.as_ref() == Some(n)) {
                return Err(invalid(format!("joints[{i}].name"), format!("{n:?}"), "joint names must be unique"));
            }
        }
        let placement = match file.convention {
            Convention::StandardDh => Placement::standard_dh(row.a, row.alpha, row.d, row.theta),
            Convention::ModifiedDh => Placement::modified_dh(row.a, row.alpha, row.d, row.theta),
        };
        let kind = match row.kind {
            Kind::Revolute => JointKind::Revolute,
            Kind::Prismatic => JointKind::Prismatic,
        };
        let name = row.name.clone().unwrap_or_else(|| format!("joint{}", i + 1));
        let inertia = match &row.inertia {
            None => Matrix3::zeros(),
            Some(InertiaSpec::Diagonal(d)) => Matrix3::from_diagonal(&Vector3::from(*d)),
            Some(InertiaSpec::Full(m)) => Matrix3::from_fn(|r, c| m[r][c]),
        };
        let mut limits = Limits::default();
        if let Some([lo, hi]) = row.limits {
            limits.lower = lo;
            limits.upper = hi;
        }
        if let Some(v) = row.velocity_limit {
            limits.velocity = v;
        }
        if let Some(e) = row.effort_limit {
            limits.effort = e;
        }
        let joint = Joint::new(name, kind, placement)
            .with_offset(row.offset)
            .with_limits(limits)
            .with_inertial(Inertial::new(row.mass, Vector3::from(row.com), inertia));
        builder = builder.joint(joint);
    }
    builder.build().map_err(|e| invalid("model".into(), file.name.clone(), &e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use mechanics::chain::{builtins, Data};
    use mechanics::kinematics::fk::fk_hand;
    use mechanics::statics::gravity_torques;

    fn shipped_puma() -> Model {
        load_model(&Path::new(env!("CARGO_MANIFEST_DIR")).join("models/puma560.toml")).unwrap()
    }

    #[test]
    fn toml_puma560_equals_builtin_fk_and_gravity_torques() {
        let (file, builtin) = (shipped_puma(), builtins::puma560());
        assert_eq!(file.dof(), 6);
        let (mut d1, mut d2) = (Data::new(&file), Data::new(&builtin));
        let (mut g1, mut g2) = ([0.0; 6], [0.0; 6]);
        for k in 0..50 {
            let q: Vec<f64> = (0..6).map(|i| ((k * 7 + i * 3) as f64 * 0.731).sin() * 2.0).collect();
            let (a, b) = (fk_hand(&file, &q).unwrap(), fk_hand(&builtin, &q).unwrap());
            assert!(a.max_abs_diff(&b) < 1e-14, "FK differs at {q:?}");
            gravity_torques(&file, &mut d1, &q, &mut g1).unwrap();
            gravity_torques(&builtin, &mut d2, &q, &mut g2).unwrap();
            for i in 0..6 {
                assert!((g1[i] - g2[i]).abs() < 1e-12, "g{i} differs at {q:?}");
            }
        }
    }

    #[test]
    fn model_file_errors_name_the_field() {
        let p = Path::new("m.toml");
        let base = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("models/puma560.toml")).unwrap();
        let e = parse_model(&base.replacen("mass = 17.4", "mass = -17.4", 1), p).unwrap_err().to_string();
        assert!(e.contains("joints[1].mass = -17.4"), "{e}");
        let e = parse_model(&base.replacen("kind = \"revolute\"", "kind = \"spherical\"", 1), p).unwrap_err().to_string();
        assert!(e.contains("m.toml") && e.contains("spherical"), "{e}");
        let e = parse_model(&base.replacen("alpha =", "alfa =", 1), p).unwrap_err().to_string();
        assert!(e.contains("alfa"), "{e}");
    }
}
