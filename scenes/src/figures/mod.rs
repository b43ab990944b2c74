//! The figure book: one slide-ready figure (or a few) for every section of
//! the book, each made by a figure file under `scenes/figures/` and checked.
//!
//! A figure file is TOML: `name`, `title`, optional `subtitle`, the book
//! `sections` it illustrates (numbers as in `scenes/figures/SECTIONS.txt`),
//! an optional `[mechanism]` (`builtin` or `file`), a `[figure]` table whose
//! `kind` tag says what is drawn (one module per family: [`kinematics`],
//! [`statics`], [`dynamics`], [`parallel`], [`runs`]), an optional
//! `[camera]`, `[output]` (`width`, `height`; 1920×1080 by default) and
//! `[checks]`: thresholds on figures the kind computes from an independent
//! path (e.g. DH frames recomputed from the table vs the chain's FK), names
//! `max_*` (upper bounds) or `min_*` (lower bounds). A figure whose check
//! fails, or whose check name its kind does not compute, fails the run.
//!
//! Outputs: `<out>/<name>/figure.png` (plots also `figure.svg`), any extra
//! files the kind writes, and `summary.json`; [`book`] writes the index
//! (`index.html`, `index.md`) by chapter and section.

pub mod book;
pub mod draw;
pub mod dynamics;
pub mod kinematics;
pub mod parallel;
pub mod runs;
pub mod statics;

pub use crate::draw::CameraSpec;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use mechanics::chain::{builtins, Model};
use serde::{Deserialize, Serialize};

use crate::error::SceneError;
use crate::runner::{CheckResult, FrameRenderer};

/// A figure file (see the module docs).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FigureScene {
    /// Output folder name (one safe file-name component).
    pub name: String,
    /// Title drawn on the figure (textbook notation, e.g. `Σ₀ … Σ₆`).
    pub title: String,
    /// Optional second line under the title.
    #[serde(default)]
    pub subtitle: Option<String>,
    /// Book sections this figure illustrates, e.g. `["3.4.1", "3.4.2"]`.
    pub sections: Vec<String>,
    /// One sentence for the index: what the figure shows.
    #[serde(default)]
    pub description: String,
    /// The arm, for kinds that draw or evaluate one.
    #[serde(default)]
    pub mechanism: Option<FigureMechanism>,
    /// What is drawn.
    pub figure: Figure,
    /// Camera overrides (default: automatic fit).
    #[serde(default)]
    pub camera: CameraSpec,
    /// Image size.
    #[serde(default)]
    pub output: FigureOutput,
    /// Thresholds on the kind's check figures (`max_*` / `min_*`).
    #[serde(default)]
    pub checks: BTreeMap<String, f64>,
    /// The file this figure was read from.
    #[serde(skip)]
    pub path: PathBuf,
}

/// `[mechanism]` of a figure: a builtin (`mechanics::chain::builtins::BUILTIN_NAMES`)
/// or a model file (`.toml` DH table, `.urdf` or MuJoCo MJCF `.xml`, relative
/// to the figure file; URDF and MJCF with their default root and tip).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FigureMechanism {
    /// Builtin name, e.g. `puma560`.
    #[serde(default)]
    pub builtin: Option<String>,
    /// Model file relative to the figure file.
    #[serde(default)]
    pub file: Option<PathBuf>,
    /// Drawn link radius \[m\] (default: 2 % of the arm's reach).
    #[serde(default)]
    pub link_radius: Option<f64>,
}

/// `[output]`: image size in px (16:9 at 1920×1080 by default).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FigureOutput {
    /// Width \[px\].
    #[serde(default = "default_width")]
    pub width: u32,
    /// Height \[px\].
    #[serde(default = "default_height")]
    pub height: u32,
}

impl Default for FigureOutput {
    fn default() -> Self {
        FigureOutput { width: default_width(), height: default_height() }
    }
}

fn default_width() -> u32 {
    1920
}

fn default_height() -> u32 {
    1080
}

/// `[figure]`: what is drawn, by its `kind` tag.
#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Figure {
    /// §2 frames placed by rotations and translations ([`kinematics::Frames`]).
    Frames(kinematics::Frames),
    /// §1.2, §3 the arm in one or more poses with its frames and parameters ([`kinematics::ArmPose`]).
    ArmPose(kinematics::ArmPose),
    /// §3.3 every IK branch for one hand pose, overlaid ([`kinematics::IkBranches`]).
    IkBranches(kinematics::IkBranches),
    /// §3.1 the reachable workspace of a planar arm ([`kinematics::Workspace`]).
    Workspace(kinematics::Workspace),
    /// §4.2, §5.2 velocity or force ellipses/ellipsoids along a path ([`kinematics::Ellipses`]).
    Ellipses(kinematics::Ellipses),
    /// §4.3.2, §5.3.2 twist or wrench carried between two frames of one body ([`kinematics::Transfer`]).
    Transfer(kinematics::Transfer),
    /// §5 τ = Jᵀf as joint-torque bars beside the arm and its hand force ([`statics::Statics`]).
    Statics(statics::Statics),
    /// §6 joint torques along a trajectory split into inertial, Coriolis/centrifugal and gravity parts ([`dynamics::TorqueSplit`]).
    TorqueSplit(dynamics::TorqueSplit),
    /// §6.4.2 M(q) as a heat map ([`dynamics::MassMatrix`]).
    MassMatrix(dynamics::MassMatrix),
    /// §6.1 moment of inertia of a uniform rod about a moving pivot ([`dynamics::RodInertia`]).
    RodInertia(dynamics::RodInertia),
    /// §7.2 every assembly mode of the 3-RRR for one set of active angles ([`parallel::Assembly`]).
    ParallelAssembly(parallel::Assembly),
    /// §7.3 the Delta robot in perspective along a short path, and its workspace slice ([`parallel::DeltaPoses`]).
    Delta(parallel::DeltaPoses),
    /// A catalog scene run through the runner, with some of its outputs picked ([`runs::Run`]).
    Run(runs::Run),
    /// §9 one scene run with several controllers, their force curves overlaid ([`runs::Compare`]).
    Compare(runs::Compare),
}

impl Figure {
    /// The `kind` tag as written in the file.
    pub fn kind(&self) -> &'static str {
        match self {
            Figure::Frames(_) => "frames",
            Figure::ArmPose(_) => "arm_pose",
            Figure::IkBranches(_) => "ik_branches",
            Figure::Workspace(_) => "workspace",
            Figure::Ellipses(_) => "ellipses",
            Figure::Transfer(_) => "transfer",
            Figure::Statics(_) => "statics",
            Figure::TorqueSplit(_) => "torque_split",
            Figure::MassMatrix(_) => "mass_matrix",
            Figure::RodInertia(_) => "rod_inertia",
            Figure::ParallelAssembly(_) => "parallel_assembly",
            Figure::Delta(_) => "delta",
            Figure::Run(_) => "run",
            Figure::Compare(_) => "compare",
        }
    }
}

/// What one figure run produced: files (relative to the figure folder) and
/// the kind's check figures (name → value, in the unit the name says).
#[derive(Debug, Default)]
pub struct Made {
    /// Files written into the figure folder, the main figure first.
    pub files: Vec<String>,
    /// Check figures by name (`max_*` / `min_*`).
    pub figures: BTreeMap<String, f64>,
}

/// `summary.json` of one figure.
#[derive(Debug, Clone, Serialize)]
pub struct FigureSummary {
    /// Figure name.
    pub scene: String,
    /// Title (written once in `summary.json`, by [`crate::output::Staging::finish`]).
    #[serde(skip)]
    pub title: String,
    /// Book sections.
    pub sections: Vec<String>,
    /// The `kind` tag.
    pub kind: String,
    /// One sentence on what it shows.
    pub description: String,
    /// Files in the folder (the main figure first).
    pub files: Vec<String>,
    /// Every check: figure, threshold, verdict.
    pub checks: Vec<CheckResult>,
    /// True when every check passed.
    pub passed: bool,
    /// Where the outputs are (not serialised).
    #[serde(skip)]
    pub out_dir: PathBuf,
}

/// Everything a kind needs to draw: the figure file, the output folder
/// (staging) and the shared renderer.
pub struct Ctx<'a> {
    /// The figure file.
    pub scene: &'a FigureScene,
    /// Folder to write into.
    pub dir: &'a Path,
    /// The process's renderer (one GPU device for all figures).
    pub renderer: &'a mut FrameRenderer,
}

impl Ctx<'_> {
    /// An invalid-field error of this figure's file.
    pub fn invalid(&self, field: &str, value: impl std::fmt::Display, rule: impl Into<String>) -> SceneError {
        SceneError::invalid(&self.scene.path, field, value, rule)
    }

    /// The figure's arm (error when `[mechanism]` is missing).
    pub fn model(&self) -> Result<Model, SceneError> {
        self.scene.model()
    }

    /// Text sizes for this image: (title, label, small) \[px\], ≥ 2 % of the height.
    pub fn text_sizes(&self) -> (f32, f32, f32) {
        let t = crate::draw::TextSizes::for_height(self.scene.output.height);
        (t.title, t.label, t.small)
    }
}

impl FigureScene {
    /// Reads and validates a figure file.
    pub fn load(path: &Path) -> Result<FigureScene, SceneError> {
        let text = crate::error::read_text(path)?;
        FigureScene::parse(&text, path)
    }

    /// Parses and validates figure TOML `text` read from `path`.
    pub fn parse(text: &str, path: &Path) -> Result<FigureScene, SceneError> {
        let mut f: FigureScene = crate::error::parse_toml(text, path)?;
        f.path = path.to_path_buf();
        f.validate()?;
        Ok(f)
    }

    fn invalid(&self, field: &str, value: impl std::fmt::Display, rule: impl Into<String>) -> SceneError {
        SceneError::invalid(&self.path, field, value, rule)
    }

    fn validate(&self) -> Result<(), SceneError> {
        crate::error::check_name(&self.path, &self.name)?;
        if self.sections.is_empty() {
            return Err(self.invalid("sections", "[]", "list the book sections the figure illustrates, e.g. [\"3.4.1\"]"));
        }
        let known = book::sections();
        for s in &self.sections {
            if !known.iter().any(|k| k.number == *s) {
                return Err(self.invalid("sections", format!("{s:?}"), "use a section number of scenes/figures/SECTIONS.txt (e.g. \"4.2.1\")"));
            }
        }
        let (w, h) = (self.output.width, self.output.height);
        if !(64..=7680).contains(&w) || !(64..=4320).contains(&h) {
            return Err(self.invalid("output", format!("{w}×{h}"), "width 64..=7680 and height 64..=4320 px"));
        }
        for (name, &v) in &self.checks {
            if !(name.starts_with("max_") || name.starts_with("min_")) {
                return Err(self.invalid(&format!("checks.{name}"), v, "check names start with max_ (upper bound) or min_ (lower bound)"));
            }
            if !(v.is_finite() && v >= 0.0) {
                return Err(self.invalid(&format!("checks.{name}"), v, "a threshold must be a finite number ≥ 0"));
            }
        }
        self.camera.validate().map_err(|(field, value, rule)| self.invalid(&field, value, rule))?;
        if let Some(fit) = &self.camera.fit {
            return Err(self.invalid("camera.fit", format!("{fit:?}"), "a figure always fits what it draws; `fit` is a scene key (remove it)"));
        }
        Ok(())
    }

    /// The arm of `[mechanism]`.
    pub fn model(&self) -> Result<Model, SceneError> {
        let Some(m) = &self.mechanism else {
            return Err(self.invalid("mechanism", "(missing)", format!("kind = \"{}\" needs a [mechanism] with builtin or file", self.figure.kind())));
        };
        match (&m.builtin, &m.file) {
            (Some(name), None) => builtins::by_name(name).ok_or_else(|| {
                self.invalid("mechanism.builtin", format!("{name:?}"), format!("unknown mechanism; available: {}", builtins::BUILTIN_NAMES.join(", ")))
            }),
            (None, Some(file)) => {
                let path = self.path.parent().unwrap_or(Path::new(".")).join(file);
                match path.extension().and_then(|e| e.to_str()) {
                    Some("toml") => crate::model_file::load_model(&path),
                    Some("urdf") => mechanics::urdf::from_urdf_file(&path).map_err(|e| self.invalid("mechanism.file", path.display(), e.to_string())),
                    Some("xml") => mechanics::mjcf::from_mjcf_file(&path).map_err(|e| self.invalid("mechanism.file", path.display(), e.to_string())),
                    _ => Err(self.invalid("mechanism.file", file.display(), "must end in .toml (DH table), .urdf or .xml (MJCF)")),
                }
            }
            _ => Err(self.invalid("mechanism", "builtin/file", "give exactly one of `builtin = \"…\"` or `file = \"…\"`")),
        }
    }
}

/// Runs one figure into `<out>/<name>/` (staged, committed only when
/// complete) and returns its summary.
pub fn run_figure(scene: &FigureScene, out: &Path, renderer: &mut FrameRenderer) -> Result<FigureSummary, SceneError> {
    let staging = crate::output::Staging::new(out, &scene.name, false)?;
    let made = {
        let mut ctx = Ctx { scene, dir: &staging.dir, renderer };
        match &scene.figure {
            Figure::Frames(f) => f.make(&mut ctx)?,
            Figure::ArmPose(f) => f.make(&mut ctx)?,
            Figure::IkBranches(f) => f.make(&mut ctx)?,
            Figure::Workspace(f) => f.make(&mut ctx)?,
            Figure::Ellipses(f) => f.make(&mut ctx)?,
            Figure::Transfer(f) => f.make(&mut ctx)?,
            Figure::Statics(f) => f.make(&mut ctx)?,
            Figure::TorqueSplit(f) => f.make(&mut ctx)?,
            Figure::MassMatrix(f) => f.make(&mut ctx)?,
            Figure::RodInertia(f) => f.make(&mut ctx)?,
            Figure::ParallelAssembly(f) => f.make(&mut ctx)?,
            Figure::Delta(f) => f.make(&mut ctx)?,
            Figure::Run(f) => f.make(&mut ctx)?,
            Figure::Compare(f) => f.make(&mut ctx)?,
        }
    };
    let mut checks = Vec::new();
    for (name, &threshold) in &scene.checks {
        let Some(&value) = made.figures.get(name) else {
            let available: Vec<&str> = made.figures.keys().map(String::as_str).collect();
            return Err(scene.invalid(&format!("checks.{name}"), threshold, format!("kind {} computes: {}", scene.figure.kind(), available.join(", "))));
        };
        // NaN or ±inf never passes.
        let upper = name.starts_with("max_");
        let mut c = CheckResult::new(name.clone(), value, threshold, upper);
        c.pass &= value.is_finite();
        checks.push(c);
    }
    let passed = checks.iter().all(|c| c.pass);
    let mut summary = FigureSummary {
        scene: scene.name.clone(),
        title: scene.title.clone(),
        sections: scene.sections.clone(),
        kind: scene.figure.kind().into(),
        description: scene.description.clone(),
        files: made.files,
        checks,
        passed,
        out_dir: PathBuf::new(),
    };
    summary.out_dir = staging.finish(&summary.title, &summary)?;
    Ok(summary)
}

/// The figure files in `dir` (`*.toml`, sorted by name).
pub fn figure_files(dir: &Path) -> Result<Vec<PathBuf>, SceneError> {
    crate::catalog::scene_files(dir)
}

/// The figure folder shipped with the source tree (`scenes/figures/`).
pub fn default_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("figures")
}
