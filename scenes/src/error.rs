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
    /// Another run holds the scene's output lock ([`crate::output`]).
    #[error("{path}: {message}")]
    Busy {
        /// The scene folder asked for.
        path: PathBuf,
        /// Who holds it and what to do.
        message: String,
    },
    /// The run stopped; what it wrote is kept in `<scene>.failed/`.
    #[error("{error}; what the run wrote is kept in {}", kept.display())]
    Failed {
        /// The `<out>/<scene>.failed/` folder.
        kept: PathBuf,
        /// Why the run stopped.
        error: Box<SceneError>,
    },
    /// The simulation diverged or produced a non-finite value
    /// ([`crate::guard::Guard`]): tick, time, quantity and a likely cause.
    #[error("{scene}: {message}")]
    Diverged {
        /// Scene name.
        scene: String,
        /// What diverged, when, and the likely cause with a fix.
        message: String,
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
        let value = value.to_string();
        SceneError::Invalid { path: path.into(), field: field.into(), value: shorten(&value, 80).into_owned(), rule: rule.into() }
    }
}

/// Reads the text file `path` ([`SceneError::Io`] naming it); text that is
/// not UTF-8 is a [`SceneError::Parse`] naming the byte offset, line and column.
pub fn read_text(path: &Path) -> Result<String, SceneError> {
    let bytes = std::fs::read(path).map_err(|source| SceneError::Io { path: path.into(), source })?;
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let before = &e.as_bytes()[..at];
        let line = 1 + before.iter().filter(|b| **b == b'\n').count();
        let column = 1 + before.iter().rev().take_while(|b| **b != b'\n').count();
        SceneError::Parse {
            path: path.into(),
            message: format!("invalid UTF-8 at byte {at} (line {line}, column {column}): scene files must be UTF-8 text"),
        }
    })
}

/// Parses TOML `text` (from `path`) into `T`; syntax errors, unknown keys
/// and wrong types become [`SceneError::Parse`] with toml's line, column and
/// key (each line of the message cut to 160 characters: no huge echoes).
pub fn parse_toml<T: serde::de::DeserializeOwned>(text: &str, path: &Path) -> Result<T, SceneError> {
    toml::from_str(text).map_err(|e| {
        let message: Vec<String> = e.to_string().trim_end().lines().map(|l| shorten(l, 160).into_owned()).collect();
        SceneError::Parse { path: path.into(), message: message.join("\n") }
    })
}

/// Longest scene name in bytes (the name is a folder name under `--out`).
pub const MAX_NAME_BYTES: usize = 100;

/// Checks that the scene `name` (of the file `path`) is one safe file-name
/// component, so that `<out>/<name>/` can never point outside `--out` or at
/// `--out` itself: 1 to [`MAX_NAME_BYTES`] ASCII letters, digits, `_` or `-`,
/// not starting with `-`. That rules out `""`, `.`, `..`, `/`, `\\`, NUL and
/// control characters, option look-alikes, and clashes with the run's own
/// `<name>.partial-…`, `<name>.failed` and `<name>.lock` entries (no `.`).
/// The same rule holds for every scene kind: [`SceneFile::parse`] calls it.
pub fn check_name(path: &Path, name: &str) -> Result<(), SceneError> {
    let ok_char = |c: char| c.is_ascii_alphanumeric() || c == '_' || c == '-';
    if name.is_empty() || name.len() > MAX_NAME_BYTES || name.starts_with('-') || !name.chars().all(ok_char) {
        let fix = format!(
            "the name is the output folder: use 1 to {MAX_NAME_BYTES} ASCII letters, digits, '_' or '-', not starting with '-' (e.g. name = \"my_scene\")"
        );
        return Err(SceneError::invalid(path, "name", format!("{:?}", shorten(name, 80)), fix));
    }
    Ok(())
}

/// Checks that every number of the scene's `[checks]` table (in any scene
/// kind) is finite and ≥ 0: a NaN or infinite limit would silently pass or
/// fail every run. The error names the key, e.g. `checks.max_slip`.
pub fn check_thresholds(text: &str, path: &Path) -> Result<(), SceneError> {
    fn walk(path: &Path, field: &str, v: &toml::Value) -> Result<(), SceneError> {
        let bad = |x: f64| SceneError::invalid(path, field, x, "thresholds must be finite numbers >= 0");
        match v {
            toml::Value::Float(x) if !(x.is_finite() && *x >= 0.0) => Err(bad(*x)),
            toml::Value::Integer(i) if *i < 0 => Err(bad(*i as f64)),
            toml::Value::Table(t) => t.iter().try_for_each(|(k, v)| walk(path, &format!("{field}.{k}"), v)),
            toml::Value::Array(a) => a.iter().enumerate().try_for_each(|(i, v)| walk(path, &format!("{field}[{i}]"), v)),
            _ => Ok(()),
        }
    }
    match text.parse::<toml::Table>() {
        Ok(t) => t.get("checks").map_or(Ok(()), |c| walk(path, "checks", c)),
        Err(_) => Ok(()), // syntax errors are reported by the typed parse
    }
}

/// Most physics steps one run may take (at 1 µs–1 ms steps this is 10 s to
/// 3 h of simulated time); a scene may raise it with its `max_steps` key.
pub const MAX_STEPS: u64 = 10_000_000;

static STEP_CAP: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(u64::MAX);

/// Caps the step limit of every scene loaded afterwards in this process at
/// `cap`, whatever its `max_steps` says (the fuzz harness bounds each
/// mutant's run time this way).
pub fn set_step_cap(cap: u64) {
    STEP_CAP.store(cap, std::sync::atomic::Ordering::Relaxed);
}

/// Most rapier substeps per step.
pub const MAX_SUBSTEPS: usize = 1000;

/// Most frames one run may render.
pub const MAX_FRAMES: f64 = 100_000.0;

/// Largest frame side \[px\].
pub const MAX_FRAME_SIDE: u32 = 8192;

/// Checks a physics step `dt` \[s\] against the sane range [1 µs, 1 s]
/// (before anything is allocated from it).
pub fn check_dt(path: &Path, field: &str, dt: f64) -> Result<(), SceneError> {
    if !(dt.is_finite() && (1e-6..=1.0).contains(&dt)) {
        return Err(SceneError::invalid(path, field, dt, "must be a step in [1e-6, 1] s (e.g. 1e-3)"));
    }
    Ok(())
}

/// Checks that `duration` / `dt` physics steps stay within `max_steps`
/// (default [`MAX_STEPS`]): no run allocates or loops for ever on a typo.
pub fn check_steps(path: &Path, field: &str, duration: f64, dt: f64, max_steps: Option<u64>) -> Result<(), SceneError> {
    let limit = max_steps.unwrap_or(MAX_STEPS).min(STEP_CAP.load(std::sync::atomic::Ordering::Relaxed));
    let steps = duration / dt;
    if !(steps.is_finite() && steps <= limit as f64) {
        return Err(SceneError::invalid(
            path,
            field,
            dt,
            format!("duration / dt = {steps:.3e} physics steps is over the limit {limit}; use a larger dt or a shorter duration, or raise the limit with max_steps = …"),
        ));
    }
    Ok(())
}

/// Checks `[output]`: frame rate ≥ 0 and finite, at most [`MAX_FRAMES`]
/// frames over `duration` \[s\], sides in 1..=[`MAX_FRAME_SIDE`] px.
pub fn check_output(path: &Path, frame_rate: f64, width: u32, height: u32, duration: f64) -> Result<(), SceneError> {
    if !(frame_rate.is_finite() && frame_rate >= 0.0) {
        return Err(SceneError::invalid(path, "output.frame_rate", frame_rate, "must be >= 0 (0: no frames)"));
    }
    if frame_rate * duration > MAX_FRAMES {
        return Err(SceneError::invalid(
            path,
            "output.frame_rate",
            frame_rate,
            format!("{:.3e} frames over the run is over the limit {MAX_FRAMES}; lower the frame rate", frame_rate * duration),
        ));
    }
    if width == 0 || height == 0 || width > MAX_FRAME_SIDE || height > MAX_FRAME_SIDE {
        return Err(SceneError::invalid(path, "output.width/height", format!("{width}x{height}"), format!("sides must be in 1..={MAX_FRAME_SIDE} px")));
    }
    Ok(())
}

/// Checks that the initial joint values `q` (the key `field`) lie within
/// the joint limits of `model`, the same rule in every scene kind; the error
/// names the entry, e.g. `initial.q[2]`.
pub fn check_within_limits(path: &Path, field: &str, q: &[f64], model: &mechanics::chain::Model) -> Result<(), SceneError> {
    for (i, (j, &v)) in model.joints().iter().zip(q).enumerate() {
        if v < j.limits.lower || v > j.limits.upper {
            return Err(SceneError::invalid(
                path,
                &format!("{field}[{i}]"),
                v,
                format!("must lie within the joint limits [{}, {}] [rad or m]", j.limits.lower, j.limits.upper),
            ));
        }
    }
    Ok(())
}

/// `s` cut to at most `max` characters, with "…" where it was cut (values
/// echoed in messages stay readable even when the input is huge).
pub fn shorten(s: &str, max: usize) -> std::borrow::Cow<'_, str> {
    match s.char_indices().nth(max) {
        None => std::borrow::Cow::Borrowed(s),
        Some((end, _)) => std::borrow::Cow::Owned(format!("{}…", &s[..end])),
    }
}

/// One kind of scene file ([`crate::Scene`], chapter-7, hand, redundancy):
/// TOML that deserialises into `Self`, then records the file it came from
/// and checks its fields (errors name the file and the field).
pub trait SceneFile: serde::de::DeserializeOwned {
    /// Records the file the scene came from (messages, relative paths).
    fn set_path(&mut self, path: &Path);
    /// The scene's `name` (its output folder under `--out`).
    fn name(&self) -> &str;
    /// Checks every field.
    fn check(&self) -> Result<(), SceneError>;

    /// Parses and checks scene text; `path` names it in errors. The `name`
    /// is checked first ([`check_name`]), the same way for every kind.
    fn parse(text: &str, path: &Path) -> Result<Self, SceneError> {
        let mut s: Self = parse_toml(text, path)?;
        s.set_path(path);
        check_name(path, s.name())?;
        check_thresholds(text, path)?;
        s.check()?;
        Ok(s)
    }

    /// Reads, parses and checks a scene file.
    fn load(path: &Path) -> Result<Self, SceneError> {
        Self::parse(&read_text(path)?, path)
    }
}
