//! Helpers shared by the integration tests: the catalog's scene files and
//! edited copies of their text.

use std::path::{Path, PathBuf};

/// The catalog scene file `file` (e.g. `rr_press_wall.toml`).
pub fn catalog(file: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/catalog").join(file)
}

/// The catalog scene's text with each `(from, to)` replaced once (each
/// `from` must be there: a catalog edit that no longer applies fails loudly).
pub fn edited_text(file: &str, edits: &[(&str, &str)]) -> String {
    let mut text = std::fs::read_to_string(catalog(file)).unwrap();
    for (from, to) in edits {
        assert!(text.contains(from), "{file}: no {from:?}");
        text = text.replacen(from, to, 1);
    }
    text
}
