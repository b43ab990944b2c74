//! Triangle meshes of robot descriptions (URDF `<collision>` and `<visual>`
//! meshes, MJCF mesh assets; §3.1 model import): STL (binary and ASCII),
//! Wavefront OBJ and COLLADA (DAE) read by the `mesh-loader` crate, glTF 2.0
//! (`.gltf` with its buffers, `.glb`) by the `gltf` crate. [`read_mesh`]
//! merges all sub-meshes of a file into one vertex/triangle list (collision);
//! [`read_mesh_parts`] keeps them apart with the file's own colour for each
//! (drawing). Coordinates are in the file's units (metres in URDF and glTF,
//! before a description's `scale`); COLLADA `<unit meter>` and node
//! transforms are applied by the loader, glTF node transforms here. glTF is
//! +Y up (glTF 2.0 §3.4) and robot descriptions are +Z up, so glTF
//! coordinates are turned by +90° about x, (x, y, z) ↦ (x, −z, y), as Drake
//! does for the glTF visuals of its models.

use std::path::Path;

use nalgebra::{Matrix4, Point3};
use thiserror::Error;

/// A triangle mesh: vertices and triangles (indices into the vertices).
pub type TriangleMesh = (Vec<Point3<f64>>, Vec<[u32; 3]>);

/// One sub-mesh of a mesh file and the colour its file gives it.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshPart {
    /// Vertices and triangles, in the file's units.
    pub mesh: TriangleMesh,
    /// The part's diffuse (OBJ `Kd`, COLLADA `<diffuse>`) or base colour
    /// (glTF `baseColorFactor`) as RGBA in \[0, 1\], sRGB-encoded like
    /// URDF and MJCF colours (glTF's linear factor is encoded here); `None`
    /// when the file gives none.
    pub rgba: Option<[f64; 4]>,
}

/// Why a mesh file could not be read.
#[derive(Debug, Error)]
pub enum MeshError {
    /// The extension is not one this reader knows.
    #[error("unsupported mesh format `{0}`: use STL, OBJ, DAE, glTF or GLB")]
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

/// Reads a mesh file (format from its extension: `.stl`, `.obj`, `.dae`,
/// `.gltf`, `.glb`) into one triangle list in the file's units.
pub fn read_mesh(path: &Path) -> Result<TriangleMesh, MeshError> {
    let mut vertices = Vec::new();
    let mut triangles = Vec::new();
    for part in read_mesh_parts(path)? {
        let first = vertices.len() as u32;
        vertices.extend(part.mesh.0);
        triangles.extend(part.mesh.1.iter().map(|t| [t[0] + first, t[1] + first, t[2] + first]));
    }
    Ok((vertices, triangles))
}

/// Reads a mesh file's sub-meshes (parts without triangles left out), each
/// with the colour the file gives it. At least one part has a triangle.
pub fn read_mesh_parts(path: &Path) -> Result<Vec<MeshPart>, MeshError> {
    let name = path.display().to_string();
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    let parts = match ext.as_str() {
        "stl" | "obj" | "dae" => loader_parts(path, &name)?,
        "gltf" | "glb" => gltf_parts(path, &name)?,
        _ => return Err(MeshError::Format(ext)),
    };
    for p in &parts {
        if let Some(k) = p.mesh.0.iter().position(|v| !v.iter().all(|c| c.is_finite())) {
            return Err(MeshError::NotFinite(name, k));
        }
    }
    if parts.is_empty() {
        return Err(MeshError::Empty(name));
    }
    Ok(parts)
}

/// STL, OBJ and COLLADA through `mesh-loader` (its materials are one per mesh).
fn loader_parts(path: &Path, name: &str) -> Result<Vec<MeshPart>, MeshError> {
    let read_err = |reason: String| MeshError::Read { path: name.to_string(), reason };
    let bytes = std::fs::read(path).map_err(|e| read_err(e.to_string()))?;
    let scene = mesh_loader::Loader::default().load_from_slice(&bytes, path).map_err(|e| read_err(e.to_string()))?;
    let mut parts = Vec::new();
    for (k, m) in scene.meshes.iter().enumerate() {
        if m.faces.is_empty() {
            continue;
        }
        let vertices = m.vertices.iter().map(|v| Point3::new(f64::from(v[0]), f64::from(v[1]), f64::from(v[2]))).collect();
        let rgba = scene.materials.get(k).and_then(|mat| mat.color.diffuse).map(|c| c.map(f64::from));
        parts.push(MeshPart { mesh: (vertices, m.faces.clone()), rgba });
    }
    Ok(parts)
}

/// glTF 2.0: the default scene's nodes (or every root node) with their
/// transforms, triangle primitives only, turned from +Y up to +Z up.
fn gltf_parts(path: &Path, name: &str) -> Result<Vec<MeshPart>, MeshError> {
    let read_err = |reason: String| MeshError::Read { path: name.to_string(), reason };
    // Geometry only: buffers are read, images (textures) are not.
    let gltf::Gltf { document: doc, blob } = gltf::Gltf::open(path).map_err(|e| read_err(e.to_string()))?;
    let buffers = gltf::import_buffers(&doc, path.parent(), blob).map_err(|e| read_err(e.to_string()))?;
    let y_up_to_z_up = Matrix4::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0);
    let roots: Vec<gltf::Node> = match doc.default_scene().or_else(|| doc.scenes().next()) {
        Some(scene) => scene.nodes().collect(),
        None => doc.nodes().collect(),
    };
    let mut parts = Vec::new();
    let mut stack: Vec<(gltf::Node, Matrix4<f64>)> = roots.into_iter().map(|n| (n, y_up_to_z_up)).collect();
    while let Some((node, parent)) = stack.pop() {
        let local = Matrix4::from_fn(|r, c| f64::from(node.transform().matrix()[c][r]));
        let world = parent * local;
        if let Some(mesh) = node.mesh() {
            for prim in mesh.primitives().filter(|p| p.mode() == gltf::mesh::Mode::Triangles) {
                let reader = prim.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
                let Some(positions) = reader.read_positions() else { continue };
                let vertices: Vec<Point3<f64>> = positions
                    .map(|p| world.transform_point(&Point3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]))))
                    .collect();
                let indices: Vec<u32> = match reader.read_indices() {
                    Some(i) => i.into_u32().collect(),
                    None => (0..vertices.len() as u32).collect(),
                };
                if indices.iter().any(|&i| i as usize >= vertices.len()) {
                    return Err(read_err(format!("mesh {}: an index is past the {} vertices", mesh.index(), vertices.len())));
                }
                let triangles: Vec<[u32; 3]> = indices.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect();
                if triangles.is_empty() {
                    continue;
                }
                let material = prim.material();
                let rgba = material.index().map(|_| {
                    let [r, g, b, a] = material.pbr_metallic_roughness().base_color_factor().map(f64::from);
                    [linear_to_srgb(r), linear_to_srgb(g), linear_to_srgb(b), a]
                });
                parts.push(MeshPart { mesh: (vertices, triangles), rgba });
            }
        }
        stack.extend(node.children().map(|c| (c, world)));
    }
    Ok(parts)
}

/// The sRGB encoding of a linear-light component in \[0, 1\] (IEC 61966-2-1).
fn linear_to_srgb(c: f64) -> f64 {
    let c = c.clamp(0.0, 1.0);
    if c <= 0.0031308 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}
