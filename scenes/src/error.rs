//! Typed errors of scene loading and running; each names the file and field.

use std::path::{Path, PathBuf};
use thiserror::Error;

/// Why a scene could not be loaded or run.
#[derive(Debug, Error)]
pub enum SceneError {
    /// The file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// TOML syntax error or a key that is unknown / of the wrong type
    /// (the message carries line and column).
    #[error("{path}: {message}")]
    Parse {
        /// The scene file.
        path: PathBuf,
        /// toml's message, with line/column and the offending key.
        message: String,
    },
    /// A value breaks a rule, e.g. `mechanism.m2 = -1: must be a finite number > 0`.
    #[error("{path}: {field} = {value}: {rule}")]
    Invalid {
        /// The scene file.
        path: PathBuf,
        /// Dotted field path, e.g. `mechanism.m2`.
        field: String,
        /// The value as written.
        value: String,
        /// The rule broken, phrased as the fix.
        rule: String,
    },
    /// The simulation failed (diverged, refused the model, …).
    #[error("{scene}: simulation: {source}")]
    Sim {
        /// Scene name.
        scene: String,
        /// The simulation error.
        source: sim::SimError,
    },
    /// The analytic model failed (e.g. a singular inertia matrix).
    #[error("{scene}: model: {source}")]
    Model {
        /// Scene name.
        scene: String,
        /// The model error.
        source: mechanics::ModelError,
    },
    /// A plot could not be drawn (e.g. a NaN series).
    #[error("{scene}: plot {plot}: {source}")]
    Plot {
        /// Scene name.
        scene: String,
        /// Plot file name.
        plot: String,
        /// The plotting error.
        source: renders::plot::PlotError,
    },
    /// Rendering failed (no adapter, size too large, …).
    #[error("{scene}: rendering: {source}")]
    Render {
        /// Scene name.
        scene: String,
        /// The renderer's error.
        source: renders::RenderError,
    },
}

impl SceneError {
    /// [`SceneError::Invalid`] for `field` of the file `path`: `value` as
    /// written and the rule it breaks, phrased as the fix.
    pub fn invalid(path: &Path, field: &str, value: impl std::fmt::Display, rule: impl Into<String>) -> SceneError {
        SceneError::Invalid { path: path.into(), field: field.into(), value: value.to_string(), rule: rule.into() }
    }
}

/// Reads the text file `path` ([`SceneError::Io`] naming it).
pub fn read_text(path: &Path) -> Result<String, SceneError> {
    std::fs::read_to_string(path).map_err(|source| SceneError::Io { path: path.into(), source })
}

/// Parses TOML `text` (from `path`) into `T`; syntax errors, unknown keys
/// and wrong types become [`SceneError::Parse`] with toml's line, column and key.
pub fn parse_toml<T: serde::de::DeserializeOwned>(text: &str, path: &Path) -> Result<T, SceneError> {
    toml::from_str(text).map_err(|e| SceneError::Parse { path: path.into(), message: e.to_string().trim_end().to_string() })
}

/// One kind of scene file ([`crate::Scene`], chapter-7, hand, redundancy):
/// TOML that deserialises into `Self`, then records the file it came from
/// and checks its fields (errors name the file and the field).
pub trait SceneFile: serde::de::DeserializeOwned {
    /// Records the file the scene came from (messages, relative paths).
    fn set_path(&mut self, path: &Path);
    /// Checks every field.
    fn check(&self) -> Result<(), SceneError>;

    /// Parses and checks scene text; `path` names it in errors.
    fn parse(text: &str, path: &Path) -> Result<Self, SceneError> {
        let mut s: Self = parse_toml(text, path)?;
        s.set_path(path);
        s.check()?;
        Ok(s)
    }

    /// Reads, parses and checks a scene file.
    fn load(path: &Path) -> Result<Self, SceneError> {
        Self::parse(&read_text(path)?, path)
    }
}
