//! `mechlab eval MODEL --q Q [--qd QD] [--qdd QDD] [--what LIST]
//! [--tip NAME] [--root NAME] [--package-path DIR] [--lock JOINT=POS]`:
//! evaluates kinematic quantities of a model at one configuration and returns
//! them as one JSON object (keys = the requested names) on stdout; import
//! warnings (skipped meshes, joints without limits) go to stderr. Parsing and
//! JSON only; the mechanics live in the `mechanics` crate.

use anyhow::{bail, Context, Result};
use mechanics::chain::{builtins, Data, Model};
use mechanics::kinematics::jacobian::jacobian;
use mechanics::kinematics::singularity::manipulability_at;
use mechanics::transforms::Transform;
use serde_json::{json, Map, Value};

/// Quantities `--what` accepts.
pub const WHAT: &[&str] = &[
    "fk",
    "frames",
    "jacobian",
    "jacobian_hand",
    "ik",
    "manipulability",
    "rne",
    "inertia",
    "gravity",
    "coriolis",
    "fd",
    "energy",
];

/// Arguments of `mechlab eval`.
#[derive(clap::Args, Debug, Clone)]
pub struct EvalArgs {
    /// Builtin model name (one_link, planar_pp, planar_rp, planar_rr, spatial_rrr,
    /// planar_rrr, puma560, panda) or a path to a `.urdf`, MuJoCo MJCF `.xml` or
    /// TOML DH model file (see `scenes/models/puma560.toml`).
    pub model: String,
    /// Joint positions q, comma-separated [rad or m], one per joint.
    #[arg(long, allow_hyphen_values = true)]
    pub q: String,
    /// Joint velocities q̇, comma-separated [rad/s or m/s] (dynamics quantities).
    #[arg(long, allow_hyphen_values = true)]
    pub qd: Option<String>,
    /// Joint accelerations q̈, comma-separated [rad/s² or m/s²] (dynamics quantities).
    #[arg(long, allow_hyphen_values = true)]
    pub qdd: Option<String>,
    /// Joint torques/forces τ, comma-separated [N·m or N] (for `fd`).
    #[arg(long, allow_hyphen_values = true)]
    pub tau: Option<String>,
    /// Comma-separated quantities: fk, frames, jacobian, jacobian_hand, ik,
    /// manipulability, rne (τ for q, q̇, q̈ with gravity), inertia (M(q), n×n rows),
    /// gravity (g(q), the torque that holds the arm still), coriolis (C(q, q̇) q̇),
    /// fd (q̈ for --tau, by the articulated-body algorithm), energy (kinetic,
    /// potential, total \[J\]). Missing --qd/--qdd default to zeros.
    #[arg(long, default_value = "fk")]
    pub what: String,
    /// URDF/MJCF: tip link (URDF) or body or site (MJCF) of the chain (its
    /// frame is the hand), required when the tree branches.
    #[arg(long)]
    pub tip: Option<String>,
    /// URDF/MJCF: root link or body of the chain (default: the tree's root;
    /// MJCF: the world body).
    #[arg(long)]
    pub root: Option<String>,
    /// URDF: folder searched for `package://` packages before ROS_PACKAGE_PATH
    /// and AMENT_PREFIX_PATH (repeatable).
    #[arg(long = "package-path")]
    pub package_path: Vec<std::path::PathBuf>,
    /// URDF/MJCF: position of an off-chain moving joint, `JOINT=POS` [rad or m]
    /// (repeatable; default 0).
    #[arg(long, allow_hyphen_values = true)]
    pub lock: Vec<String>,
}

/// The `--lock JOINT=POS` positions of `args`.
fn locked_positions(args: &EvalArgs) -> Result<Vec<(String, f64)>> {
    args.lock
        .iter()
        .map(|s| {
            let (name, q) = s.split_once('=').with_context(|| format!("--lock `{s}`: expected JOINT=POSITION"))?;
            let q: f64 = q.trim().parse().with_context(|| format!("--lock `{s}`: `{q}` is not a number"))?;
            Ok((name.trim().to_string(), q))
        })
        .collect()
}

/// The URDF import options of `args`, with `ROS_PACKAGE_PATH` and
/// `AMENT_PREFIX_PATH` read from the environment here (the library reads none).
fn urdf_options(args: &EvalArgs) -> Result<mechanics::urdf::UrdfOptions> {
    let env = |k: &str| std::env::var(k).ok();
    Ok(mechanics::urdf::UrdfOptions {
        root: args.root.clone(),
        tip: args.tip.clone(),
        locked: locked_positions(args)?,
        packages: mechanics::package::PackagePaths::explicit(args.package_path.clone())
            .with_env(env("ROS_PACKAGE_PATH").as_deref(), env("AMENT_PREFIX_PATH").as_deref()),
    })
}

/// Loads a builtin by name, or a model file by path (`.urdf`, MJCF `.xml`,
/// `.toml`); import warnings are printed on stderr.
fn load_model(args: &EvalArgs) -> Result<Model> {
    let spec = args.model.as_str();
    let lower = spec.to_ascii_lowercase();
    let (is_urdf, is_mjcf) = (lower.ends_with(".urdf"), lower.ends_with(".xml"));
    let tree_only = args.tip.is_some() || args.root.is_some() || !args.lock.is_empty();
    if tree_only && !(is_urdf || is_mjcf) {
        bail!("--tip, --root and --lock apply to a .urdf or MJCF .xml MODEL only (got `{spec}`)");
    }
    if !args.package_path.is_empty() && !is_urdf {
        bail!("--package-path applies to a .urdf MODEL only (got `{spec}`)");
    }
    if let Some(m) = builtins::by_name(spec) {
        return Ok(m);
    }
    if is_urdf {
        let imp = mechanics::urdf::load_urdf(spec, &urdf_options(args)?).with_context(|| format!("MODEL `{spec}`"))?;
        for w in &imp.warnings {
            eprintln!("mechlab eval: warning: {w}");
        }
        return Ok(imp.model);
    }
    if is_mjcf {
        let opts = mechanics::mjcf::MjcfOptions { root: args.root.clone(), tip: args.tip.clone(), locked: locked_positions(args)? };
        let imp = mechanics::mjcf::load_mjcf(spec, &opts).with_context(|| format!("MODEL `{spec}`"))?;
        for w in &imp.warnings {
            eprintln!("mechlab eval: warning: {w}");
        }
        return Ok(imp.model);
    }
    if lower.ends_with(".toml") {
        return scenes::model_file::load_model(std::path::Path::new(spec)).with_context(|| format!("MODEL `{spec}`"));
    }
    bail!("MODEL `{spec}` is neither a builtin ({}) nor a .urdf, MJCF .xml or .toml path", builtins::BUILTIN_NAMES.join(", "))
}

/// Parses a comma-separated list of finite numbers with exactly `n` entries.
fn parse_vector(flag: &str, text: &str, n: usize) -> Result<Vec<f64>> {
    let values: Vec<f64> = text
        .split(',')
        .map(|s| {
            let s = s.trim();
            let v: f64 = s.parse().with_context(|| format!("{flag}: `{s}` is not a number"))?;
            if !v.is_finite() {
                bail!("{flag}: `{s}` is not a finite number");
            }
            Ok(v)
        })
        .collect::<Result<_>>()?;
    if values.len() != n {
        bail!("{flag} has {} entries, the model has {n} joints", values.len());
    }
    Ok(values)
}

/// True when every number in `v` is finite (serde_json writes NaN and ±∞
/// as `null`, so a `null` is a non-finite result).
fn all_finite(v: &Value) -> bool {
    match v {
        Value::Null => false,
        Value::Number(x) => x.as_f64().is_some_and(f64::is_finite),
        Value::Array(a) => a.iter().all(all_finite),
        Value::Object(o) => o.values().all(all_finite),
        Value::Bool(_) | Value::String(_) => true,
    }
}

/// True when the inertia matrix at q = 0 is not positive definite (e.g. every link massless).
fn model_is_massless(model: &Model) -> bool {
    let q = vec![0.0; model.dof()];
    match model.inertia(&q) {
        Ok(m) => m.cholesky().is_none(),
        Err(_) => true,
    }
}

fn matrix4(t: &Transform) -> Value {
    let h = t.to_homogeneous();
    Value::from((0..4).map(|r| (0..4).map(|c| h[(r, c)]).collect::<Vec<f64>>()).collect::<Vec<_>>())
}

/// A 6×n matrix as nested rows.
fn rows<J: std::ops::Index<(usize, usize), Output = f64>>(j: &J, ncols: usize) -> Value {
    Value::from((0..6).map(|r| (0..ncols).map(|c| j[(r, c)]).collect::<Vec<f64>>()).collect::<Vec<_>>())
}

/// Runs `mechlab eval`: the JSON object with one key per `--what` entry, or
/// an error naming the bad input (the caller prints it on stderr, exit 2).
pub fn run(args: &EvalArgs) -> Result<Value> {
    let model = load_model(args)?;
    let n = model.dof();
    let q = parse_vector("--q", &args.q, n)?;
    // q̇ and q̈ are checked now so that bad input fails early, whatever is asked.
    let qd = args.qd.as_deref().map(|s| parse_vector("--qd", s, n)).transpose()?.unwrap_or_else(|| vec![0.0; n]);
    let qdd = args.qdd.as_deref().map(|s| parse_vector("--qdd", s, n)).transpose()?.unwrap_or_else(|| vec![0.0; n]);
    let tau = args.tau.as_deref().map(|s| parse_vector("--tau", s, n)).transpose()?;
    let what: Vec<&str> = args.what.split(',').map(str::trim).filter(|s| !s.is_empty()).collect();
    if what.is_empty() {
        bail!("--what is empty; choose from {}", WHAT.join(", "));
    }
    let mut data = Data::new(&model);
    let mut out = Map::new();
    for &w in &what {
        let value = match w {
            "fk" => matrix4(&model.fkine(&q)?),
            "frames" => {
                mechanics::kinematics::fk_all(&model, &mut data, &q)?;
                Value::from(data.frames.iter().map(matrix4).collect::<Vec<_>>())
            }
            "jacobian" => rows(jacobian(&model, &mut data, &q)?, n),
            "jacobian_hand" => rows(&model.jacobe(&q)?, n),
            "ik" => {
                let target = model.fkine(&q)?;
                let (_, sols) = mechanics::ik::solve_all(&model, &target).context("ik")?;
                json!(sols)
            }
            "manipulability" => json!(manipulability_at(&model, &mut data, &q)?),
            "rne" => json!(model.rne(&q, &qd, &qdd)?.as_slice()),
            "inertia" => {
                let m = model.inertia(&q)?;
                Value::from((0..n).map(|r| (0..n).map(|c| m[(r, c)]).collect::<Vec<f64>>()).collect::<Vec<_>>())
            }
            "gravity" => json!(model.gravload(&q)?.as_slice()),
            "coriolis" => json!((model.coriolis(&q, &qd)? * nalgebra::DVector::from_column_slice(&qd)).as_slice()),
            "fd" => {
                let tau = tau.as_deref().context("--what fd needs --tau (one torque per joint)")?;
                json!(model.accel(&q, &qd, tau)?.as_slice())
            }
            "energy" => {
                use mechanics::dynamics::Dynamics;
                let mut dd = model.make_data();
                let mut work = mechanics::energy::EnergyWork::new(n);
                let kinetic = mechanics::energy::kinetic_energy(&model, &mut dd, &mut work, &q, &qd)?;
                let potential = mechanics::energy::potential_energy(&model, &mut dd, &q)?;
                json!({ "kinetic": kinetic, "potential": potential, "total": kinetic + potential })
            }
            other => bail!("--what: unknown quantity `{other}`; choose from {}", WHAT.join(", ")),
        };
        if !all_finite(&value) {
            let hint = if matches!(w, "fd" | "inertia") || model_is_massless(&model) {
                "; the joint-space inertia matrix is singular (a zero-mass chain?): give the links mass and inertia"
            } else {
                ""
            };
            bail!("--what {w}: the result is not finite at this configuration{hint}");
        }
        out.insert(w.to_string(), value);
    }
    Ok(Value::Object(out))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(model: &str, q: &str, what: &str) -> EvalArgs {
        EvalArgs {
            model: model.into(),
            q: q.into(),
            qd: None,
            qdd: None,
            tau: None,
            what: what.into(),
            tip: None,
            root: None,
            package_path: Vec::new(),
            lock: Vec::new(),
        }
    }

    #[test]
    fn eval_puma560_fk_jacobian_ik_manipulability() {
        let v = run(&args("puma560", "0.1,0.7,-2.5,0.3,0.6,-0.2", "fk,frames,jacobian,jacobian_hand,ik,manipulability"))
            .unwrap();
        let fk = &v["fk"];
        assert_eq!(fk.as_array().unwrap().len(), 4);
        assert_eq!(fk[3], json!([0.0, 0.0, 0.0, 1.0]));
        assert_eq!(v["frames"].as_array().unwrap().len(), 7);
        assert_eq!(v["jacobian"].as_array().unwrap().len(), 6);
        assert_eq!(v["jacobian"][0].as_array().unwrap().len(), 6);
        assert_eq!(v["jacobian_hand"].as_array().unwrap().len(), 6);
        assert_eq!(v["ik"].as_array().unwrap().len(), 8);
        assert!(v["manipulability"].as_f64().unwrap() > 0.0);
    }

    #[test]
    fn eval_planar_rr_manipulability_is_l1_l2_sin_q2() {
        let v = run(&args("planar_rr", "0.3,0.9", "manipulability,ik")).unwrap();
        assert!((v["manipulability"].as_f64().unwrap() - 0.4 * 0.3 * 0.9f64.sin()).abs() < 1e-12);
        assert_eq!(v["ik"].as_array().unwrap().len(), 2);
        let v = run(&args("panda", "0,-0.3,0,-2.2,0,2.0,0.7853981633974483", "ik")).unwrap();
        assert_eq!(v["ik"].as_array().unwrap().len(), 1);
    }

    #[test]
    fn eval_dynamics_of_planar_rr_equal_the_lagrange_closed_forms() {
        let arm = mechanics::arms::PlanarRr::default();
        let (q, qd, qdd) = ([0.3, -0.8], [1.1, -0.4], [0.5, 2.0]);
        let mut a = args("planar_rr", "0.3,-0.8", "rne,inertia,gravity,coriolis,fd,energy");
        a.qd = Some("1.1,-0.4".into());
        a.qdd = Some("0.5,2.0".into());
        let m = arm.mass_matrix(&q);
        let (h, g) = (arm.coriolis_centrifugal(&q, &qd), arm.gravity_torque(&q));
        let tau = m * nalgebra::Vector2::from(qdd) + h + g;
        a.tau = Some(format!("{},{}", tau[0], tau[1]));
        let v = run(&a).unwrap();
        let close = |x: &Value, y: f64| (x.as_f64().unwrap() - y).abs() <= 1e-12 * (1.0 + y.abs());
        for i in 0..2 {
            assert!(close(&v["rne"][i], tau[i]), "rne {v}");
            assert!(close(&v["gravity"][i], g[i]));
            assert!(close(&v["coriolis"][i], h[i]));
            assert!((v["fd"][i].as_f64().unwrap() - qdd[i]).abs() < 1e-9, "fd {v}");
            for j in 0..2 {
                assert!(close(&v["inertia"][i][j], m[(i, j)]));
            }
        }
        assert!(close(&v["energy"]["kinetic"], arm.kinetic_energy(&q, &qd)));
        let e = format!("{:#}", run(&args("planar_rr", "0,0", "fd")).unwrap_err());
        assert!(e.contains("--tau"), "{e}");
    }

    #[test]
    fn eval_rejects_bad_input_by_name() {
        for (m, q, w, needle) in [
            ("puma560", "0,0,0", "fk", "--q has 3 entries"),
            ("puma560", "0,0,0,0,0,NaN", "fk", "finite"),
            ("puma560", "0,0,0,0,0,x", "fk", "not a number"),
            ("nosuch", "0", "fk", "MODEL `nosuch`"),
            ("planar_rr", "0,0", "bogus", "unknown quantity `bogus`"),
        ] {
            let e = format!("{:#}", run(&args(m, q, w)).unwrap_err());
            assert!(e.contains(needle), "{e}");
        }
    }
}
