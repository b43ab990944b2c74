//! The scene catalog: every `*.toml` in `scenes/catalog/`, in name order.

use std::path::{Path, PathBuf};

use crate::error::{SceneError, SceneFile};

/// The catalog folder shipped with the source tree.
pub fn default_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("catalog")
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

/// Any catalog entry: a serial-arm scene ([`crate::Scene`]), a chapter-7
/// mechanism scene ([`crate::chapter7::Chapter7Scene`], top-level `structure` key;
/// [`crate::hand::HandScene`] for `structure = "hand_two_finger"`) or a §8
/// redundancy scene ([`crate::redundancy::RedundancyScene`]).
#[derive(Debug, Clone)]
#[allow(clippy::large_enum_variant)] // one per scene file, built once: boxing buys nothing
pub enum AnyScene {
    /// Serial arm (joint-space or contact task).
    Arm(crate::Scene),
    /// 3-RRR parallel link or wire-driven body.
    Chapter7(crate::chapter7::Chapter7Scene),
    /// §8 redundancy resolutions side by side ([`crate::redundancy::RedundancyScene`],
    /// top-level `[redundancy]` table).
    Redundancy(crate::redundancy::RedundancyScene),
    /// §7.2 two-finger hand (`structure = "hand_two_finger"`).
    Hand(crate::hand::HandScene),
}

impl AnyScene {
    /// Reads and validates a scene file of any kind.
    pub fn load(path: &Path) -> Result<AnyScene, SceneError> {
        crate::output::set_current_scene(path);
        AnyScene::parse(&crate::error::read_text(path)?, path)
    }

    /// Parses and validates scene text of any kind; `path` names it in
    /// errors and anchors its relative paths.
    pub fn parse(text: &str, path: &Path) -> Result<AnyScene, SceneError> {
        if crate::redundancy::RedundancyScene::is_redundancy(text) {
            crate::redundancy::RedundancyScene::parse(text, path).map(AnyScene::Redundancy)
        } else if crate::hand::HandScene::is_hand(text) {
            crate::hand::HandScene::parse(text, path).map(AnyScene::Hand)
        } else if crate::chapter7::Chapter7Scene::is_chapter7(text) {
            crate::chapter7::Chapter7Scene::parse(text, path).map(AnyScene::Chapter7)
        } else {
            crate::Scene::parse(text, path).map(AnyScene::Arm)
        }
    }

    /// Runs the scene of any kind into `out` (frames when `frames`), as
    /// `mechlab run` does; `Ok(true)` when every check passed.
    pub fn run(&self, out: &Path, frames: bool, renderer: &mut crate::runner::FrameRenderer) -> Result<bool, SceneError> {
        Ok(match self {
            AnyScene::Arm(s) => crate::run_scene(s, &crate::RunOptions { out: out.into(), frames }, renderer, &mut |_| {})?.passed,
            AnyScene::Chapter7(s) => crate::chapter7::run_chapter7(s, out, frames, renderer)?.passed,
            AnyScene::Hand(s) => crate::hand::run_hand(s, out, frames, renderer)?.passed,
            AnyScene::Redundancy(s) => crate::redundancy::run_redundancy(s, out, frames, renderer)?.passed,
        })
    }

    /// Scene name.
    pub fn name(&self) -> &str {
        match self {
            AnyScene::Arm(s) => &s.name,
            AnyScene::Chapter7(s) => &s.name,
            AnyScene::Redundancy(s) => &s.name,
            AnyScene::Hand(s) => &s.name,
        }
    }

    /// One-line description.
    pub fn description(&self) -> &str {
        match self {
            AnyScene::Arm(s) => &s.description,
            AnyScene::Chapter7(s) => &s.description,
            AnyScene::Redundancy(s) => &s.description,
            AnyScene::Hand(s) => &s.description,
        }
    }

    /// The file it came from.
    pub fn path(&self) -> &Path {
        match self {
            AnyScene::Arm(s) => &s.path,
            AnyScene::Chapter7(s) => &s.path,
            AnyScene::Redundancy(s) => &s.path,
            AnyScene::Hand(s) => &s.path,
        }
    }
}
