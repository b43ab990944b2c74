//! `package://` and `file://` resolution of the mesh URLs of robot
//! descriptions (URDF, §3.1 model import), the way ROS tools find packages.
//!
//! A `package://PKG/rest` URL names a ROS package; [`PackagePaths`] holds the
//! places to look for it, in this order:
//! 1. explicit folders (`--package-path DIR`, a scene's `package_path`),
//!    searched like `ROS_PACKAGE_PATH` roots;
//! 2. `ROS_PACKAGE_PATH` roots: the root and the folders below it are
//!    searched for a `package.xml` whose `<name>` is PKG (not descending into
//!    a package or a hidden folder), or else a folder named PKG;
//! 3. `AMENT_PREFIX_PATH` prefixes: `PREFIX/share/PKG`.
//!
//! The library never reads environment variables: the CLI or scene layer
//! reads `ROS_PACKAGE_PATH` / `AMENT_PREFIX_PATH` and passes their values to
//! [`PackagePaths::with_env`].

use std::path::{Path, PathBuf};

use thiserror::Error;

/// How deep below a `ROS_PACKAGE_PATH` root packages are searched for.
const MAX_DEPTH: usize = 6;

/// Why a mesh URL could not be turned into a file path.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ResolveError {
    /// No search place holds the package.
    #[error("package `{package}` not found; searched: {}; give its folder with --package-path DIR (scene: package_path) or set ROS_PACKAGE_PATH / AMENT_PREFIX_PATH", if searched.is_empty() { "nothing (no --package-path, ROS_PACKAGE_PATH or AMENT_PREFIX_PATH given)".to_string() } else { searched.join(", ") })]
    PackageNotFound {
        /// The package name of the URL.
        package: String,
        /// Every place searched, as `what: path`.
        searched: Vec<String>,
    },
    /// A `package://` URL without a package name.
    #[error("`{0}` names no package (expected package://PACKAGE/path)")]
    Malformed(String),
}

/// Search places for `package://` URLs (see the module doc for the order).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct PackagePaths {
    /// Explicit folders (`--package-path`, scene `package_path`), searched like ROS_PACKAGE_PATH roots.
    pub explicit: Vec<PathBuf>,
    /// `ROS_PACKAGE_PATH` roots.
    pub ros_package_path: Vec<PathBuf>,
    /// `AMENT_PREFIX_PATH` prefixes.
    pub ament_prefix_path: Vec<PathBuf>,
}

/// Splits a `:`-separated path list (empty entries dropped).
fn split_list(value: Option<&str>) -> Vec<PathBuf> {
    value.map(|v| v.split(':').filter(|s| !s.is_empty()).map(PathBuf::from).collect()).unwrap_or_default()
}

/// The `<name>` of a `package.xml` file, if it has one.
fn package_xml_name(dir: &Path) -> Option<String> {
    let text = std::fs::read_to_string(dir.join("package.xml")).ok()?;
    let start = text.find("<name>")? + "<name>".len();
    let end = text[start..].find("</name>")? + start;
    Some(text[start..end].trim().to_string())
}

/// Searches `dir` and below for the package `name` (a `package.xml` naming
/// it wins; otherwise the first folder called `name`).
fn search_root(dir: &Path, name: &str, depth: usize, by_dir_name: &mut Option<PathBuf>) -> Option<PathBuf> {
    if let Some(n) = package_xml_name(dir) {
        // A package: its subfolders are not other packages (as rospack).
        return (n == name).then(|| dir.to_path_buf());
    }
    if depth == MAX_DEPTH {
        return None;
    }
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .ok()?
        .filter_map(|e| e.ok())
        .filter(|e| e.file_type().map(|t| t.is_dir()).unwrap_or(false))
        .filter(|e| !e.file_name().to_string_lossy().starts_with('.'))
        .map(|e| e.path())
        .collect();
    entries.sort(); // deterministic whatever the file system's order
    for sub in entries {
        if by_dir_name.is_none() && sub.file_name().is_some_and(|f| f == name) {
            *by_dir_name = Some(sub.clone());
        }
        if let Some(found) = search_root(&sub, name, depth + 1, by_dir_name) {
            return Some(found);
        }
    }
    None
}

impl PackagePaths {
    /// Search places with explicit folders only.
    pub fn explicit(dirs: Vec<PathBuf>) -> Self {
        PackagePaths { explicit: dirs, ..Default::default() }
    }

    /// Adds the values of `ROS_PACKAGE_PATH` and `AMENT_PREFIX_PATH`
    /// (`:`-separated lists, as read by the caller from the environment).
    pub fn with_env(mut self, ros_package_path: Option<&str>, ament_prefix_path: Option<&str>) -> Self {
        self.ros_package_path = split_list(ros_package_path);
        self.ament_prefix_path = split_list(ament_prefix_path);
        self
    }

    /// The folder of package `name`, or the list of places searched.
    pub fn find_package(&self, name: &str) -> Result<PathBuf, ResolveError> {
        let mut searched = Vec::new();
        for (what, roots) in [("package path", &self.explicit), ("ROS_PACKAGE_PATH", &self.ros_package_path)] {
            for root in roots {
                let mut by_dir_name = None;
                if let Some(found) = search_root(root, name, 0, &mut by_dir_name) {
                    return Ok(found);
                }
                if let Some(found) = by_dir_name {
                    return Ok(found);
                }
                searched.push(format!("{what} {}", root.display()));
            }
        }
        for prefix in &self.ament_prefix_path {
            let dir = prefix.join("share").join(name);
            if dir.is_dir() {
                return Ok(dir);
            }
            searched.push(format!("AMENT_PREFIX_PATH {}", dir.display()));
        }
        Err(ResolveError::PackageNotFound { package: name.to_string(), searched })
    }

    /// The file a mesh URL names: `package://PKG/rest` through
    /// [`PackagePaths::find_package`], `file://PATH` as PATH, and a plain
    /// path relative to `base_dir` (the description's folder) unless absolute.
    pub fn resolve(&self, url: &str, base_dir: &Path) -> Result<PathBuf, ResolveError> {
        if let Some(rest) = url.strip_prefix("package://") {
            let (package, path) = rest.split_once('/').unwrap_or((rest, ""));
            if package.is_empty() {
                return Err(ResolveError::Malformed(url.to_string()));
            }
            return Ok(self.find_package(package)?.join(path));
        }
        let path = Path::new(url.strip_prefix("file://").unwrap_or(url));
        Ok(if path.is_absolute() { path.to_path_buf() } else { base_dir.join(path) })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn list_splitting_drops_empty_entries() {
        assert_eq!(split_list(Some("/a::/b:")), vec![PathBuf::from("/a"), PathBuf::from("/b")]);
        assert!(split_list(None).is_empty());
    }

    #[test]
    fn plain_and_file_urls_resolve_without_search() {
        let p = PackagePaths::default();
        assert_eq!(p.resolve("meshes/a.stl", Path::new("/r")).unwrap(), PathBuf::from("/r/meshes/a.stl"));
        assert_eq!(p.resolve("file:///abs/a.stl", Path::new("/r")).unwrap(), PathBuf::from("/abs/a.stl"));
        assert_eq!(p.resolve("file://rel/a.stl", Path::new("/r")).unwrap(), PathBuf::from("/r/rel/a.stl"));
        assert!(matches!(p.resolve("package:///x", Path::new("/r")), Err(ResolveError::Malformed(_))));
    }
}
