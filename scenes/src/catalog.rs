//! The scene catalog: every `*.toml` in a catalog folder, in name order,
//! and how a command line selects scenes from it.
//!
//! The catalog is found by `--catalog DIR`, then the `MECHLAB_CATALOG`
//! environment variable, then the copy of `scenes/catalog/` (and the
//! `scenes/models/` its scenes may reference by relative path) embedded in
//! the binary, extracted once into a temporary folder — never by the
//! working directory.

use std::path::{Path, PathBuf};

use include_dir::{include_dir, Dir};

use crate::error::{SceneError, SceneFile};

/// `scenes/catalog/` as it was when the binary was built.
static EMBEDDED_CATALOG: Dir = include_dir!("$CARGO_MANIFEST_DIR/catalog");
/// `scenes/models/`: model files catalog scenes reference as `../models/…`.
static EMBEDDED_MODELS: Dir = include_dir!("$CARGO_MANIFEST_DIR/models");
/// `scenes/robots/`: the published robot descriptions catalog scenes reference as `../robots/…`.
static EMBEDDED_ROBOTS: Dir = include_dir!("$CARGO_MANIFEST_DIR/robots");

/// The catalog folder shipped with the source tree (tests and tools that
/// run inside it; the CLI uses [`locate`]).
pub fn default_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("catalog")
}

/// The catalog folder: `flag` (`--catalog`) when given, else
/// `MECHLAB_CATALOG` when set and not empty, else the embedded catalog
/// ([`extract_embedded`]).
pub fn locate(flag: Option<&Path>) -> Result<PathBuf, SceneError> {
    if let Some(dir) = flag {
        return Ok(dir.to_path_buf());
    }
    match std::env::var_os("MECHLAB_CATALOG") {
        Some(dir) if !dir.is_empty() => Ok(PathBuf::from(dir)),
        _ => extract_embedded(),
    }
}

/// Every file of an embedded folder and its subfolders (paths relative to the folder).
fn files_below<'a>(dir: &'a Dir<'a>) -> Vec<&'a include_dir::File<'a>> {
    let mut out: Vec<&include_dir::File> = dir.files().collect();
    for d in dir.dirs() {
        out.extend(files_below(d));
    }
    out
}

/// Writes the embedded catalog, models and robot descriptions to
/// `<temp>/mechlab-catalog-<hash>/{catalog,models,robots}/` (once per content:
/// the hash covers every embedded file) and returns the catalog folder.
pub fn extract_embedded() -> Result<PathBuf, SceneError> {
    let mut all = Vec::new();
    for (sub, dir) in [("catalog", &EMBEDDED_CATALOG), ("models", &EMBEDDED_MODELS), ("robots", &EMBEDDED_ROBOTS)] {
        for f in files_below(dir) {
            all.push((Path::new(sub).join(f.path()), f.contents()));
        }
    }
    all.sort();
    let mut bytes = Vec::new();
    for (p, c) in &all {
        bytes.extend_from_slice(p.to_string_lossy().as_bytes());
        bytes.push(0);
        bytes.extend_from_slice(c);
        bytes.push(0);
    }
    let root = std::env::temp_dir().join(format!("mechlab-catalog-{}", crate::results::fnv1a64(&bytes)));
    let catalog = root.join("catalog");
    if catalog.is_dir() {
        return Ok(catalog);
    }
    // Write a private copy, then move it into place (another process may race us).
    let tmp = root.with_extension(format!("partial-{}", std::process::id()));
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| SceneError::Io { path, source }
    };
    for (p, c) in &all {
        let dest = tmp.join(p);
        std::fs::create_dir_all(dest.parent().expect("has a parent")).map_err(io(&dest))?;
        std::fs::write(&dest, c).map_err(io(&dest))?;
    }
    if std::fs::rename(&tmp, &root).is_err() {
        // Lost the race: the other copy is identical.
        let _ = std::fs::remove_dir_all(&tmp);
    }
    if catalog.is_dir() {
        Ok(catalog)
    } else {
        Err(SceneError::Io { path: catalog, source: std::io::Error::other("could not extract the embedded catalog") })
    }
}

/// How results, listings and progress lines name a scene file: a file of the
/// embedded catalog (extracted by [`extract_embedded`] under the temp folder)
/// by the repository file it was built from, e.g.
/// `scenes/catalog/rr_press_wall.toml` (relative to the repository root); any
/// other file as it was given.
pub fn display_path(path: &Path) -> String {
    if let Ok(rest) = path.strip_prefix(std::env::temp_dir()) {
        let mut parts = rest.components();
        if parts.next().is_some_and(|root| root.as_os_str().to_string_lossy().starts_with("mechlab-catalog-")) {
            return Path::new("scenes").join(parts.as_path()).display().to_string();
        }
    }
    path.display().to_string()
}

/// The scene files `args` name, in order, each once: an existing file; an
/// existing folder (its `*.toml`, sorted); a catalog scene name; or a glob
/// (`*`, `?`, `[..]`) over catalog scene names. No `args`: the whole
/// catalog. Errors name the argument that matches nothing.
pub fn select(args: &[String], catalog: &Path) -> Result<Vec<PathBuf>, SceneError> {
    let catalog_files = || scene_files(catalog);
    if args.is_empty() {
        return catalog_files();
    }
    let mut named: Option<Vec<(String, PathBuf)>> = None;
    let mut out: Vec<PathBuf> = Vec::new();
    let push = |p: PathBuf, out: &mut Vec<PathBuf>| {
        let key = p.canonicalize().unwrap_or_else(|_| p.clone());
        if !out.iter().any(|q| q.canonicalize().unwrap_or_else(|_| q.clone()) == key) {
            out.push(p);
        }
    };
    for arg in args {
        let path = Path::new(arg);
        if path.is_dir() {
            for f in scene_files(path)? {
                push(f, &mut out);
            }
            continue;
        }
        if path.is_file() {
            push(path.to_path_buf(), &mut out);
            continue;
        }
        if named.is_none() {
            let mut v = Vec::new();
            for f in catalog_files()? {
                let scene = AnyScene::load(&f)?;
                v.push((scene.name().to_string(), f));
            }
            named = Some(v);
        }
        let names = named.as_ref().expect("just filled");
        let is_glob = arg.contains(['*', '?', '[']);
        let matched: Vec<&PathBuf> = if is_glob {
            let pattern = glob::Pattern::new(arg)
                .map_err(|e| SceneError::invalid(Path::new("command line"), "scene", arg, format!("not a valid glob: {e}")))?;
            names.iter().filter(|(n, _)| pattern.matches(n)).map(|(_, f)| f).collect()
        } else {
            names.iter().filter(|(n, _)| n == arg).map(|(_, f)| f).collect()
        };
        if matched.is_empty() {
            let all: Vec<&str> = names.iter().map(|(n, _)| n.as_str()).collect();
            return Err(SceneError::invalid(
                Path::new("command line"),
                "scene",
                arg,
                format!(
                    "no such file or folder, and no scene of the catalog {} is called that; give a path, a name or a glob of: {}",
                    catalog.display(),
                    all.join(", ")
                ),
            ));
        }
        for f in matched {
            push(f.clone(), &mut out);
        }
    }
    Ok(out)
}

/// Scene files in `dir`, sorted by file name (a stable run order).
pub fn scene_files(dir: &Path) -> Result<Vec<PathBuf>, SceneError> {
    let io = |source| SceneError::Io { path: dir.into(), source };
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(io)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    Ok(files)
}

/// The `[mechanism] kind` values a scene may give: a serial arm (builtin,
/// DH table or URDF; a joint-space `[reference]`, a §9 contact `[task]`, or
/// a §8 hand-path `[task]` with `[redundancy]` resolutions side by side), the
/// §7 3-RRR (plain or with actuated elbows), the 4-wire body and the
/// two-finger gripper.
pub const MECHANISM_KINDS: [&str; 5] = ["serial", "parallel_3rrr", "parallel_3rrr_redundant", "wire_planar_4", "hand_two_finger"];

/// Any catalog entry: a serial-arm scene ([`crate::Scene`]), a chapter-7
/// mechanism scene ([`crate::chapter7::Chapter7Scene`], top-level `structure` key;
/// [`crate::gripper::GripperScene`] for `kind = "hand_two_finger"`), chosen by
/// the explicit `[mechanism] kind` ([`MECHANISM_KINDS`]); a serial arm whose
/// `[task] kind` is a hand path (`line`, `circle`) is a §8 redundancy scene
/// ([`crate::redundancy::RedundancyScene`]).
#[derive(Debug, Clone)]
#[allow(clippy::large_enum_variant)] // one per scene file, built once: boxing buys nothing
pub enum AnyScene {
    /// Serial arm (joint-space or contact task).
    Arm(crate::Scene),
    /// 3-RRR parallel link or wire-driven body.
    Chapter7(crate::chapter7::Chapter7Scene),
    /// §8 redundancy resolutions side by side on a serial arm
    /// ([`crate::redundancy::RedundancyScene`]: `[task] kind = "line" | "circle"`).
    Redundancy(crate::redundancy::RedundancyScene),
    /// §7.2 two-finger hand (`[mechanism] kind = "hand_two_finger"`).
    Gripper(crate::gripper::GripperScene),
}

/// Refuses the keys that moved into `[simulation]` (every mechanism's step
/// settings live there, as in a serial arm's scene), naming the new place:
/// the top-level `duration`, `dt`, `substeps` and `max_steps` of a §7 or
/// gripper scene and the 3-RRR's `gains.substeps`; `[gains]` (now the keys
/// of `[controller.<law>]`); and the gripper's
/// `[plan]` (now its `[task]`, without `hold_time`: the hold lasts until
/// `simulation.duration`) and `[gripper]` (now `[mechanism]` keys).
fn moved_keys(table: &toml::Table, kind: &str, path: &Path) -> Result<(), SceneError> {
    if kind == "serial" {
        return Ok(());
    }
    let sub = |t: &str, k: &str| table.get(t).and_then(|v| v.get(k)).is_some();
    for key in ["duration", "dt", "substeps", "max_steps"] {
        if table.contains_key(key) {
            return Err(SceneError::invalid(path, key, "top level", format!("moved: write it as `{key}` under [simulation]")));
        }
    }
    if sub("gains", "substeps") {
        return Err(SceneError::invalid(path, "gains.substeps", "given", "moved: write it as `substeps` under [simulation]"));
    }
    if table.contains_key("gains") {
        let own = if sub("gains", "inverse_dynamics") { "; `inverse_dynamics = true` is [controller] kind = \"computed_torque\"" } else { "" };
        return Err(SceneError::invalid(
            path,
            "gains",
            "[gains]",
            format!("moved: a law's gains are the keys of [controller.<law>] (over scenes/presets/{kind}.toml where it exists){own}"),
        ));
    }
    if kind == crate::gripper::STRUCTURE {
        if table.contains_key("plan") {
            let hold = if sub("plan", "hold_time") { "; `hold_time` is gone: the hold lasts until [simulation] duration" } else { "" };
            return Err(SceneError::invalid(
                path,
                "plan",
                "[plan]",
                format!("moved: the plan is the scene's [task] with kind = \"{}\" (same keys){hold}", crate::gripper::TASK_KIND),
            ));
        }
        if sub("task", "hold_time") {
            return Err(SceneError::invalid(path, "task.hold_time", "given", "gone: the hold lasts until [simulation] duration"));
        }
        for old in ["gripper", "hand"] {
            if table.contains_key(old) {
                return Err(SceneError::invalid(path, old, format!("[{old}]"), "moved: tip_radius, link_masses, mu and max_normal_force are [mechanism] keys"));
            }
        }
    }
    Ok(())
}

impl AnyScene {
    /// Reads and validates a scene file of any kind.
    pub fn load(path: &Path) -> Result<AnyScene, SceneError> {
        crate::output::set_current_scene(path);
        AnyScene::parse(&crate::error::read_text(path)?, path)
    }

    /// Parses and validates scene text of any kind (`path` names it in
    /// errors and anchors relative model paths). A top-level `[sweep]`
    /// table ([`crate::sweep`]) is set aside: the scene is the base point.
    pub fn parse(text: &str, path: &Path) -> Result<AnyScene, SceneError> {
        let stripped;
        let text = match text.parse::<toml::Table>() {
            Ok(mut t) if t.contains_key("sweep") => {
                t.remove("sweep");
                stripped = toml::to_string(&t).expect("a TOML table serialises");
                stripped.as_str()
            }
            _ => text,
        };
        let table = match text.parse::<toml::Table>() {
            Ok(t) => t,
            // Not TOML: the serial-arm parser reports the syntax error with its position.
            Err(_) => return crate::Scene::parse(text, path).map(AnyScene::Arm),
        };
        let kind = table.get("mechanism").and_then(|m| m.get("kind"));
        let task_kind = table.get("task").and_then(|t| t.get("kind")).and_then(|k| k.as_str());
        let hand_path = task_kind.is_some_and(|k| crate::redundancy::HAND_PATH_TASKS.contains(&k));
        if kind.and_then(|k| k.as_str()) == Some("serial") && !hand_path && table.contains_key("redundancy") {
            return Err(SceneError::invalid(
                path,
                "task.kind",
                task_kind.map_or("missing".to_string(), |k| format!("{k:?}")),
                format!(
                    "[redundancy] compares null-space resolutions along a hand path: [task] kind = one of {}",
                    crate::redundancy::HAND_PATH_TASKS.join(", ")
                ),
            ));
        }
        if let Some(k) = kind.and_then(|k| k.as_str()) {
            moved_keys(&table, k, path)?;
            // Every missing required key at once, each where it belongs.
            let missing = crate::schema::missing_required(k, task_kind, &table, text);
            if let Some((first, _, _)) = missing.first() {
                let all: Vec<String> = missing.iter().map(|(key, l, c)| format!("{key} (line {l}, column {c})")).collect();
                return Err(SceneError::invalid(
                    path,
                    first,
                    "missing",
                    format!("required keys missing: {} (see schemas/scene-reference.md)", all.join(", ")),
                ));
            }
        }
        match kind.and_then(|k| k.as_str()) {
            Some("serial") if hand_path => crate::redundancy::RedundancyScene::parse(text, path).map(AnyScene::Redundancy),
            Some("serial") => crate::Scene::parse(text, path).map(AnyScene::Arm),
            Some("parallel_3rrr" | "parallel_3rrr_redundant" | "wire_planar_4") => {
                crate::chapter7::Chapter7Scene::parse(text, path).map(AnyScene::Chapter7)
            }
            Some(crate::gripper::STRUCTURE) => crate::gripper::GripperScene::parse(text, path).map(AnyScene::Gripper),
            _ => Err(SceneError::invalid(
                path,
                "mechanism.kind",
                kind.map_or("missing".to_string(), |k| k.to_string()),
                format!("name the mechanism: [mechanism] kind = one of {}", MECHANISM_KINDS.join(", ")),
            )),
        }
    }

    /// Runs the scene of any kind into `out` (frames when `frames`), as
    /// `mechlab run` does; `Ok(true)` when every check passed.
    pub fn run(&self, out: &Path, frames: bool, renderer: &mut crate::runner::FrameRenderer) -> Result<bool, SceneError> {
        Ok(crate::batch::run_any(self, out, frames, renderer, &mut |_| {})?.passed)
    }

    /// Scene name.
    pub fn name(&self) -> &str {
        match self {
            AnyScene::Arm(s) => &s.name,
            AnyScene::Chapter7(s) => &s.name,
            AnyScene::Redundancy(s) => &s.name,
            AnyScene::Gripper(s) => &s.name,
        }
    }

    /// One-line description.
    pub fn description(&self) -> &str {
        match self {
            AnyScene::Arm(s) => &s.description,
            AnyScene::Chapter7(s) => &s.description,
            AnyScene::Redundancy(s) => &s.description,
            AnyScene::Gripper(s) => &s.description,
        }
    }

    /// Its `tags`.
    pub fn tags(&self) -> &[String] {
        match self {
            AnyScene::Arm(s) => &s.tags,
            AnyScene::Chapter7(s) => &s.tags,
            AnyScene::Redundancy(s) => &s.tags,
            AnyScene::Gripper(s) => &s.tags,
        }
    }

    /// The file it came from.
    pub fn path(&self) -> &Path {
        match self {
            AnyScene::Arm(s) => &s.path,
            AnyScene::Chapter7(s) => &s.path,
            AnyScene::Redundancy(s) => &s.path,
            AnyScene::Gripper(s) => &s.path,
        }
    }
}
