//! The controller registry: every control law a serial-arm scene may name in
//! `[controller] kind`, found by name, with its gain table
//! `[controller.<kind>]`, its presets and its derived default gains.
//!
//! One law is one file in this folder (its table type and a `build`
//! function) plus one line in [`standard`]; a program (or a test) may add
//! its own law at run time with [`register`], and every runner finds it —
//! no runner edit. Gains of a table come, key by key, from the scene's
//! `[controller.<kind>]`, else the mechanism's preset (data: one TOML file
//! per mechanism in `scenes/presets/`, embedded in the binary), else a
//! default **derived from the model** at the initial pose with a stated
//! bandwidth ω (`[controller] bandwidth`, default
//! [`DEFAULT_BANDWIDTH`] rad/s): critically damped joint gains
//! K_p = m_i ω², K_d = 2 m_i ω from the diagonal m_i = M_ii(q0) of the mass
//! matrix (§6), task gains from the diagonal Λ_rr(q0) of the task-space
//! inertia Λ = (J M⁻¹ Jᵀ)⁻¹ (§9), servo gains ω², 2ω of the
//! computed-torque laws. Every derived value is listed in the run's
//! `summary.json` (`model_notes`), so a run says where each gain came from.

use std::sync::RwLock;

use include_dir::{include_dir, Dir};
use mechanics::chain::{Data, Model};
use mechanics::control::{CommandKind, Controller, TaskSpace};
use mechanics::dynamics::Dynamics;
use mechanics::kinematics::jacobian;
use nalgebra::{DMatrix, Vector6};

use crate::error::SceneError;
use crate::scene::Scene;

mod computed_torque;
mod force;
mod hybrid;
mod ik_joint_pd;
mod impedance;
mod pd_gravity;
mod resolved_acceleration;
mod restoring_force;
mod stiffness;

pub use computed_torque::ComputedTorqueTable;
pub use force::ForceTable;
pub use hybrid::HybridTable;
pub use ik_joint_pd::IkJointPdTable;
pub use impedance::ImpedanceTable;
pub use pd_gravity::PdGravityTable;
pub use resolved_acceleration::ResolvedTable;
pub use restoring_force::RestoringTable;
pub use stiffness::StiffnessTable;

/// The gain tables of the shipped laws, for the scene format's JSON Schema
/// (`[controller.<law>]`; a law added with [`register`] brings its own).
#[derive(schemars::JsonSchema)]
#[schemars(deny_unknown_fields)]
#[allow(dead_code)] // a schema description only
pub struct Tables {
    /// `[controller.computed_torque]` (§9 (c)).
    computed_torque: Option<ComputedTorqueTable>,
    /// `[controller.pd]` (§9 (a), joint set-points).
    pd: Option<PdGravityTable>,
    /// `[controller.ik_joint_pd]` (§9 (a)).
    ik_joint_pd: Option<IkJointPdTable>,
    /// `[controller.restoring_force]` (§9 (b)).
    restoring_force: Option<RestoringTable>,
    /// `[controller.resolved_acceleration]` (§9 (c), task space).
    resolved_acceleration: Option<ResolvedTable>,
    /// `[controller.force]` (§9 (d)).
    force: Option<ForceTable>,
    /// `[controller.hybrid]` (§9 (e)).
    hybrid: Option<HybridTable>,
    /// `[controller.impedance]` (§9 (f)).
    impedance: Option<ImpedanceTable>,
    /// `[controller.stiffness]` (§9 (g)).
    stiffness: Option<StiffnessTable>,
}

/// Bandwidth ω of derived default gains when a scene gives none \[rad/s\].
pub const DEFAULT_BANDWIDTH: f64 = 20.0;

/// Presets as data: `scenes/presets/<mechanism>.toml`, one table per law.
static PRESETS: Dir = include_dir!("$CARGO_MANIFEST_DIR/presets");

/// One registered law.
#[derive(Clone, Copy)]
pub struct Entry {
    /// Name a scene gives in `[controller] kind` (and the table `[controller.<name>]`).
    pub name: &'static str,
    /// Book section, e.g. `"§9 (c)"`.
    pub section: &'static str,
    /// One line: the law.
    pub summary: &'static str,
    /// Runs a joint-space tracking task (`[reference]`).
    pub joint_space: bool,
    /// Runs a §9 contact task (`[task]`).
    pub contact: bool,
    /// Regulates a commanded hand force in a contact task (by force feedback
    /// or by a stiffness whose set-point penetration asks for it). A law
    /// that is not (position-only) tracks the touching point and cannot
    /// produce the target force; `mechlab compare` marks its row.
    pub force_capable: bool,
    /// Reads the hand reference (pose, twist, acceleration in Σ0) of a
    /// joint-space task; a joint-space law (false) sees only the joint
    /// reference, and the runner skips the per-tick FK + J̇q̇ of the hand
    /// reference for it.
    pub task_space: bool,
    /// Builds the law for one run.
    pub build: fn(&BuildContext) -> Result<BuiltController, SceneError>,
}

impl std::fmt::Debug for Entry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Entry").field("name", &self.name).field("section", &self.section).finish()
    }
}

/// The laws shipped with mechlab, one line each.
pub fn standard() -> Vec<Entry> {
    vec![
        computed_torque::ENTRY,
        pd_gravity::ENTRY,
        ik_joint_pd::ENTRY,
        restoring_force::ENTRY,
        resolved_acceleration::ENTRY,
        force::ENTRY,
        hybrid::ENTRY,
        impedance::ENTRY,
        stiffness::ENTRY,
    ]
}

static EXTRA: RwLock<Vec<Entry>> = RwLock::new(Vec::new());

/// Adds a law to the registry of this process (replacing a registered law
/// of the same name); scenes loaded afterwards may name it.
pub fn register(entry: Entry) {
    let mut extra = EXTRA.write().unwrap_or_else(std::sync::PoisonError::into_inner);
    extra.retain(|e| e.name != entry.name);
    extra.push(entry);
}

/// Every registered law: [`standard`] then those added by [`register`] (a
/// registered name replaces a standard one).
pub fn entries() -> Vec<Entry> {
    let extra = EXTRA.read().unwrap_or_else(std::sync::PoisonError::into_inner);
    let mut all: Vec<Entry> = standard().into_iter().filter(|e| !extra.iter().any(|x| x.name == e.name)).collect();
    all.extend(extra.iter().copied());
    all
}

/// The law called `name`.
pub fn find(name: &str) -> Option<Entry> {
    entries().into_iter().find(|e| e.name == name)
}

/// Names of the laws that run a task of the given kind (`contact` or joint space).
pub fn names_for(contact: bool) -> Vec<&'static str> {
    entries().into_iter().filter(|e| if contact { e.contact } else { e.joint_space }).map(|e| e.name).collect()
}

/// The preset table of law `kind` for mechanism `mechanism` (builtin name),
/// from `scenes/presets/<mechanism>.toml`.
pub fn preset(mechanism: &str, kind: &str) -> Option<toml::Table> {
    let file = PRESETS.get_file(format!("{mechanism}.toml"))?;
    let table: toml::Table = file.contents_utf8()?.parse().ok()?;
    table.get(kind)?.as_table().cloned()
}

/// Mechanisms with a presets file.
pub fn preset_mechanisms() -> Vec<String> {
    let mut v: Vec<String> =
        PRESETS.files().filter_map(|f| f.path().file_stem().map(|s| s.to_string_lossy().into_owned())).collect();
    v.sort();
    v
}

/// A law built for one run.
pub struct BuiltController {
    /// The law.
    pub controller: Box<dyn Controller>,
    /// Its stiffness along the surface normal [N/m] (stiffness, restoring
    /// force, impedance): a contact task's reference penetration is F_d / this.
    pub normal_stiffness: Option<f64>,
}

/// The contact part of a build: which task row is the surface normal.
#[derive(Debug, Clone, Copy)]
pub struct ContactRows {
    /// Task row (0, 1, 2 = x, y, z of Σ0) along the surface normal.
    pub normal_row: usize,
}

/// Everything a law's `build` may read.
pub struct BuildContext<'a> {
    /// The scene (its file names errors).
    pub scene: &'a Scene,
    /// The law's registered name.
    pub kind: &'a str,
    /// The controller's own model of the arm.
    pub model: &'a Model,
    /// The gain table: the preset with the scene's `[controller.<kind>]` keys over it.
    pub table: toml::Table,
    /// Initial joint state q0 (derived gains are taken there) [rad or m].
    pub q0: &'a [f64],
    /// Whether every joint axis is along Σ0's z (a planar x–y arm).
    pub planar: bool,
    /// Contact task rows (`None` in a joint-space task).
    pub contact: Option<ContactRows>,
    /// Command kind the drivers take (`[hardware.driver] type`).
    pub driver: CommandKind,
    /// Bandwidth ω of derived gains \[rad/s\].
    pub bandwidth: f64,
    /// Derived values, for the summary's notes.
    pub notes: std::cell::RefCell<Vec<String>>,
}

impl BuildContext<'_> {
    /// Joint count.
    pub fn dof(&self) -> usize {
        self.model.dof()
    }

    /// The task rows the law acts on: planar arms (x, y); spatial arms with
    /// 6 or more joints the full pose, except `force` (position rows: a ball
    /// hand's force has no moment about its centre); other spatial arms (x, y, z).
    pub fn task(&self) -> TaskSpace {
        if self.planar {
            TaskSpace::planar()
        } else if self.dof() >= 6 && self.kind != "force" {
            TaskSpace::pose()
        } else {
            TaskSpace::position()
        }
    }

    /// A validation error for key `key` of this law's table.
    pub fn error(&self, key: &str, value: impl std::fmt::Display, rule: impl Into<String>) -> SceneError {
        self.scene.error(&format!("controller.{}.{key}", self.kind), value, rule)
    }

    /// The table as the law's typed table `T` (unknown keys are errors naming the table).
    pub fn parse<T: serde::de::DeserializeOwned>(&self) -> Result<T, SceneError> {
        toml::Value::Table(self.table.clone())
            .try_into()
            .map_err(|e: toml::de::Error| self.scene.error(&format!("controller.{}", self.kind), "table", e.message().to_string()))
    }

    /// A task-row gain vector (1 entry for all rows, or one per task row), or
    /// `derived` (full 6-vector) with a note when the key is absent.
    pub fn task_gains(&self, key: &str, given: &Option<Vec<f64>>, derived: impl FnOnce() -> Vector6<f64>, how: &str) -> Result<Vector6<f64>, SceneError> {
        let task = self.task();
        let mut out = Vector6::zeros();
        match given {
            Some(v) => {
                let m = task.dim();
                if v.len() != 1 && v.len() != m {
                    return Err(self.error(key, format!("{v:?}"), format!("needs 1 or {m} entries (task rows {:?})", task.selected())));
                }
                if let Some(&x) = v.iter().find(|x| !(x.is_finite() && **x >= 0.0)) {
                    return Err(self.error(key, x, "gains must be finite and >= 0"));
                }
                out = task_diagonal(task.selected(), v);
            }
            None => {
                let d = derived();
                let rows: Vec<f64> = task.selected().iter().map(|&r| d[r]).collect();
                for &r in task.selected() {
                    out[r] = d[r];
                }
                self.note(key, &rows, how);
            }
        }
        Ok(out)
    }

    /// A per-joint gain vector (1 entry for all joints, or one per joint), or
    /// `derived` with a note when the key is absent.
    pub fn joint_gains(&self, key: &str, given: &Option<Vec<f64>>, derived: impl FnOnce() -> Vec<f64>, how: &str) -> Result<Vec<f64>, SceneError> {
        let n = self.dof();
        match given {
            Some(v) => {
                if v.len() != 1 && v.len() != n {
                    return Err(self.error(key, format!("{v:?}"), format!("needs 1 or {n} entries (one per joint)")));
                }
                if let Some(x) = v.iter().find(|x| !(x.is_finite() && **x >= 0.0)) {
                    return Err(self.error(key, x, "gains must be finite and >= 0"));
                }
                Ok(if v.len() == 1 { vec![v[0]; n] } else { v.clone() })
            }
            None => {
                let d = derived();
                self.note(key, &d, how);
                Ok(d)
            }
        }
    }

    fn note(&self, key: &str, values: &[f64], how: &str) {
        let vals: Vec<String> = values.iter().map(|v| format!("{v:.4e}")).collect();
        self.notes.borrow_mut().push(format!("controller.{}.{key} = [{}] derived: {how}", self.kind, vals.join(", ")));
    }

    /// Diagonal m_i = M_ii(q0) of the controller model's mass matrix [kg·m² or kg].
    pub fn joint_inertia(&self) -> Vec<f64> {
        let n = self.dof();
        let mut m = DMatrix::zeros(n, n);
        let mut data = self.model.make_data();
        self.model.mass_matrix_into(&mut data, self.q0, &mut m);
        (0..n).map(|i| m[(i, i)].max(1e-9)).collect()
    }

    /// Diagonal Λ_rr(q0) of the task-space inertia Λ = (J M⁻¹ Jᵀ)⁻¹ over the
    /// task rows [kg or kg·m²] (zero in unselected rows); at a singular
    /// pose, the diagonal of (J M⁻¹ Jᵀ + 1e-9 I)⁻¹.
    pub fn task_inertia(&self) -> Vector6<f64> {
        let n = self.dof();
        let task = self.task();
        let rows = task.selected();
        let mut m = DMatrix::zeros(n, n);
        let mut data = self.model.make_data();
        let mut kin = Data::new(self.model);
        let mut out = Vector6::zeros();
        self.model.mass_matrix_into(&mut data, self.q0, &mut m);
        let Ok(j) = jacobian(self.model, &mut kin, self.q0) else { return out };
        let jt = DMatrix::from_fn(rows.len(), n, |a, c| j[(rows[a], c)]);
        let Some(minv) = m.clone().try_inverse() else { return out };
        let mut inv = &jt * minv * jt.transpose();
        for a in 0..rows.len() {
            inv[(a, a)] += 1e-9;
        }
        if let Some(lambda) = inv.try_inverse() {
            for (a, &r) in rows.iter().enumerate() {
                out[r] = lambda[(a, a)].max(1e-9);
            }
        }
        out
    }
}

/// Load-time check of a scene's controllers: the law of `controller.kind`
/// and every law with a `[controller.<law>]` table must build on `model`
/// for this task (`contact`: the rows of a `[task]`, `None` for a
/// joint-space task) and drivers `driver`, so a typo in a table that `kind`
/// does not select is an error too (errors name the key).
pub fn check_all(
    scene: &Scene,
    model: &Model,
    planar: bool,
    contact: Option<ContactRows>,
    driver: CommandKind,
) -> Result<(), SceneError> {
    let mut kinds = vec![scene.controller.kind.as_str()];
    kinds.extend(scene.controller.tables.keys().map(String::as_str).filter(|k| *k != scene.controller.kind));
    for k in kinds {
        build(scene, k, model, planar, contact, driver)?;
    }
    Ok(())
}

/// Builds law `kind` for `scene` on the controller model `model`: its table
/// (preset, then the scene's keys), derived defaults, and the notes saying
/// which gains were derived. Errors name `controller.<kind>.<key>`, or
/// `controller.kind` with the laws that run this kind of task.
pub fn build(
    scene: &Scene,
    kind: &str,
    model: &Model,
    planar: bool,
    contact: Option<ContactRows>,
    driver: CommandKind,
) -> Result<(BuiltController, Vec<String>), SceneError> {
    let task_word = if contact.is_some() { "a contact task ([task])" } else { "a joint-space task ([reference])" };
    let available = || format!("laws for {task_word}: {}", names_for(contact.is_some()).join(", "));
    let entry = find(kind).ok_or_else(|| scene.error("controller.kind", format!("{kind:?}"), format!("unknown law; {}", available())))?;
    let fits = if contact.is_some() { entry.contact } else { entry.joint_space };
    if !fits {
        return Err(scene.error("controller.kind", format!("{kind:?}"), format!("{kind} does not run {task_word}; {}", available())));
    }
    let c = &scene.controller;
    let mut table = match c.preset.as_deref() {
        Some("derived") => toml::Table::new(),
        _ => scene.mechanism.builtin.as_deref().and_then(|m| preset(m, kind)).unwrap_or_default(),
    };
    if let Some(toml::Value::Table(own)) = c.tables.get(kind) {
        for (k, v) in own {
            table.insert(k.clone(), v.clone());
        }
    }
    let ctx = BuildContext {
        scene,
        kind: entry.name,
        model,
        table,
        q0: &scene.initial.q,
        planar,
        contact,
        driver,
        bandwidth: c.bandwidth.unwrap_or(DEFAULT_BANDWIDTH),
        notes: Default::default(),
    };
    let built = (entry.build)(&ctx)?;
    let ck = built.controller.command_kind();
    if !(ck == CommandKind::Torque || ck == driver) {
        return Err(scene.error(
            "controller.kind",
            format!("{kind:?}"),
            format!("its output is a {ck:?} command, which needs {ck:?}-type drivers ([hardware.driver] type)"),
        ));
    }
    Ok((built, ctx.notes.into_inner()))
}

/// `[controller]` rules checked at load: `preset`, `bandwidth`, and every
/// `[controller.<name>]` names a registered law.
pub fn validate_tables(scene: &Scene) -> Result<(), SceneError> {
    let c = &scene.controller;
    if let Some(p) = &c.preset {
        if p != "default" && p != "derived" {
            return Err(scene.error(
                "controller.preset",
                format!("{p:?}"),
                "\"default\" (the mechanism's presets, scenes/presets/<builtin>.toml) or \"derived\" (every missing gain derived from the model)",
            ));
        }
    }
    if let Some(w) = c.bandwidth {
        if !(w.is_finite() && w > 0.0 && w <= 1e4) {
            return Err(scene.error("controller.bandwidth", w, "must be in (0, 1e4] rad/s"));
        }
    }
    let names: Vec<&str> = entries().iter().map(|e| e.name).collect();
    for (k, v) in &c.tables {
        if !v.is_table() {
            return Err(scene.error(&format!("controller.{k}"), v, "unknown key; [controller] takes kind, preset, bandwidth and one table per law"));
        }
        if !names.contains(&k.as_str()) {
            return Err(scene.error(&format!("controller.{k}"), "table", format!("no such law; registered: {}", names.join(", "))));
        }
    }
    Ok(())
}

/// A [`TaskSpace`]-layout diagonal (rows of [v; ω]) holding `values` on the
/// task rows `selected`: one value for every row, or one per row (in
/// order); zero on the other rows.
pub fn task_diagonal(selected: &[usize], values: &[f64]) -> Vector6<f64> {
    let mut out = Vector6::zeros();
    for (a, &r) in selected.iter().enumerate() {
        out[r] = if values.len() == 1 { values[0] } else { values[a] };
    }
    out
}

/// Whether every joint axis of `model` at `q` is parallel to Σ0's z (a planar arm in the x–y plane).
pub fn is_planar(model: &Model, q: &[f64]) -> Result<bool, mechanics::ModelError> {
    let mut d = Data::new(model);
    mechanics::kinematics::fk_all(model, &mut d, q)?;
    Ok(d.joint_axes.iter().all(|a| a.x.abs() < 1e-9 && a.y.abs() < 1e-9))
}
