//! The scene catalog: every `*.toml` in `scenes/catalog/`, in name order.

use std::path::{Path, PathBuf};

use crate::error::SceneError;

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
