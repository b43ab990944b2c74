//! Triangle meshes of robot descriptions (URDF `<collision>` meshes, §3.1
//! model import): STL (binary and ASCII), Wavefront OBJ and COLLADA (DAE),
//! read by the `mesh-loader` crate. All sub-meshes of a file are merged into
//! one vertex/triangle list in the file's units (metres in URDF before
//! `scale`); COLLADA `<unit meter>` and node transforms are applied by the
//! loader.

use std::path::Path;

use nalgebra::Point3;
use thiserror::Error;

/// A triangle mesh: vertices and triangles (indices into the vertices).
pub type TriangleMesh = (Vec<Point3<f64>>, Vec<[u32; 3]>);

/// Why a mesh file could not be read.
#[derive(Debug, Error)]
pub enum MeshError {
    /// The extension is not one this reader knows.
    #[error("unsupported mesh format `{0}`: use STL, OBJ or DAE")]
    Format(String),
    /// The file could not be read or parsed.
    #[error("cannot read {path}: {reason}")]
    Read {
        /// The file.
        path: String,
        /// The reader's message.
        reason: String,
    },
    /// A coordinate is not a finite number.
    #[error("{0}: vertex {1} is not finite")]
    NotFinite(String, usize),
    /// No triangles.
    #[error("{0}: the mesh has no triangles")]
    Empty(String),
}

/// Reads a mesh file (format from its extension: `.stl`, `.obj`, `.dae`)
/// into one triangle list in the file's units.
pub fn read_mesh(path: &Path) -> Result<TriangleMesh, MeshError> {
    let name = path.display().to_string();
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    if !matches!(ext.as_str(), "stl" | "obj" | "dae") {
        return Err(MeshError::Format(ext));
    }
    let bytes = std::fs::read(path).map_err(|e| MeshError::Read { path: name.clone(), reason: e.to_string() })?;
    let scene = mesh_loader::Loader::default()
        .load_from_slice(&bytes, path)
        .map_err(|e| MeshError::Read { path: name.clone(), reason: e.to_string() })?;
    let mut vertices = Vec::new();
    let mut triangles = Vec::new();
    for m in &scene.meshes {
        let first = vertices.len() as u32;
        for (k, v) in m.vertices.iter().enumerate() {
            let p = Point3::new(f64::from(v[0]), f64::from(v[1]), f64::from(v[2]));
            if !p.iter().all(|c| c.is_finite()) {
                return Err(MeshError::NotFinite(name, vertices.len() + k));
            }
            vertices.push(p);
        }
        triangles.extend(m.faces.iter().map(|f| [f[0] + first, f[1] + first, f[2] + first]));
    }
    if triangles.is_empty() {
        return Err(MeshError::Empty(name));
    }
    Ok((vertices, triangles))
}
