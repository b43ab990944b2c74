//! Crash-safe output: a scene writes into `out/<scene>.partial/`, which is
//! renamed to `out/<scene>/` only when everything is written, so a crash or an
//! error never leaves a half-written scene folder (and never a stale mix of
//! old and new frames).

use std::path::{Path, PathBuf};

use crate::error::SceneError;

pub(crate) fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> SceneError + '_ {
    move |source| SceneError::Io { path: path.into(), source }
}

/// A scene's output folder under construction.
pub(crate) struct Staging {
    pub(crate) dir: PathBuf,
    final_dir: PathBuf,
    committed: bool,
}

impl Staging {
    /// Creates an empty `<root>/<name>.partial/` (with `frames/`).
    pub(crate) fn new(root: &Path, name: &str, with_frames: bool) -> Result<Staging, SceneError> {
        let dir = root.join(format!("{name}.partial"));
        if dir.exists() {
            std::fs::remove_dir_all(&dir).map_err(io_err(&dir))?;
        }
        std::fs::create_dir_all(&dir).map_err(io_err(&dir))?;
        if with_frames {
            let f = dir.join("frames");
            std::fs::create_dir_all(&f).map_err(io_err(&f))?;
        }
        Ok(Staging { dir, final_dir: root.join(name), committed: false })
    }

    /// Writes `summary` as the folder's `summary.json` (pretty JSON, newline
    /// at the end), then [`Staging::commit`]s the folder.
    pub(crate) fn finish<T: serde::Serialize>(self, summary: &T) -> Result<PathBuf, SceneError> {
        let json = serde_json::to_string_pretty(summary).expect("summary serialises");
        write_atomic(&self.dir.join("summary.json"), format!("{json}\n").as_bytes())?;
        self.commit()
    }

    /// Replaces `<root>/<name>/` by the finished folder.
    fn commit(mut self) -> Result<PathBuf, SceneError> {
        if self.final_dir.exists() {
            std::fs::remove_dir_all(&self.final_dir).map_err(io_err(&self.final_dir))?;
        }
        std::fs::rename(&self.dir, &self.final_dir).map_err(io_err(&self.final_dir))?;
        self.committed = true;
        Ok(self.final_dir.clone())
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.dir);
        }
    }
}

/// Writes `bytes` to `path` via a temporary sibling and a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), SceneError> {
    let tmp = path.with_extension(format!(
        "{}.tmp",
        path.extension().and_then(|e| e.to_str()).unwrap_or("")
    ));
    std::fs::write(&tmp, bytes).map_err(io_err(&tmp))?;
    std::fs::rename(&tmp, path).map_err(io_err(path))
}
