//! STL triangle meshes (binary and ASCII) for link geometry read from URDF
//! `<collision>` meshes: vertices [file units, metres in URDF] and triangles.
//! Vertices are not merged (three per facet); facet normals are ignored.

use nalgebra::Point3;
use thiserror::Error;

/// Why an STL file could not be read.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum StlError {
    /// Neither a complete binary STL nor an ASCII one (`solid … facet … vertex …`).
    #[error("not an STL mesh ({0})")]
    Format(String),
    /// A coordinate is not a finite number.
    #[error("vertex {0} is not finite")]
    NotFinite(usize),
    /// No triangles.
    #[error("the mesh has no triangles")]
    Empty,
}

/// A triangle mesh: vertices and triangles (indices into the vertices).
pub type TriangleMesh = (Vec<Point3<f64>>, Vec<[u32; 3]>);

/// Parses STL bytes into (vertices, triangles).
pub fn parse(bytes: &[u8]) -> Result<TriangleMesh, StlError> {
    let binary_len = |n: usize| 84 + 50 * n;
    let vertices = if bytes.len() >= 84 && {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
        binary_len(n) == bytes.len()
    } {
        parse_binary(bytes)
    } else if bytes.trim_ascii_start().starts_with(b"solid") {
        parse_ascii(bytes)?
    } else {
        return Err(StlError::Format(format!("{} bytes, no binary facet count matches and no `solid` header", bytes.len())));
    };
    if let Some(i) = vertices.iter().position(|v| !v.coords.iter().all(|c| c.is_finite())) {
        return Err(StlError::NotFinite(i));
    }
    if vertices.is_empty() {
        return Err(StlError::Empty);
    }
    let triangles = (0..vertices.len() as u32 / 3).map(|t| [3 * t, 3 * t + 1, 3 * t + 2]).collect();
    Ok((vertices, triangles))
}

fn parse_binary(bytes: &[u8]) -> Vec<Point3<f64>> {
    let f = |o: usize| f32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]) as f64;
    let n = (bytes.len() - 84) / 50;
    let mut v = Vec::with_capacity(3 * n);
    for t in 0..n {
        let base = 84 + 50 * t + 12; // skip the facet normal
        for k in 0..3 {
            let o = base + 12 * k;
            v.push(Point3::new(f(o), f(o + 4), f(o + 8)));
        }
    }
    v
}

fn parse_ascii(bytes: &[u8]) -> Result<Vec<Point3<f64>>, StlError> {
    let text = std::str::from_utf8(bytes).map_err(|e| StlError::Format(format!("ASCII STL is not UTF-8: {e}")))?;
    let mut v = Vec::new();
    for (line_no, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        if words.next() != Some("vertex") {
            continue;
        }
        let xyz: Vec<f64> = words.map(str::parse).collect::<Result<_, _>>().map_err(|e| StlError::Format(format!("line {}: {e}", line_no + 1)))?;
        if xyz.len() != 3 {
            return Err(StlError::Format(format!("line {}: a vertex needs 3 coordinates", line_no + 1)));
        }
        v.push(Point3::new(xyz[0], xyz[1], xyz[2]));
    }
    if v.len() % 3 != 0 {
        return Err(StlError::Format(format!("{} vertices is not a whole number of facets", v.len())));
    }
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Binary STL of the given triangles.
    pub(crate) fn binary(tris: &[[[f32; 3]; 3]]) -> Vec<u8> {
        let mut b = vec![0u8; 80];
        b.extend_from_slice(&(tris.len() as u32).to_le_bytes());
        for t in tris {
            b.extend_from_slice(&[0u8; 12]);
            for p in t {
                for c in p {
                    b.extend_from_slice(&c.to_le_bytes());
                }
            }
            b.extend_from_slice(&[0u8; 2]);
        }
        b
    }

    #[test]
    fn binary_and_ascii_give_the_same_triangles() {
        let tris = [[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], [[0.0, 0.0, 0.5], [1.0, 0.0, 0.5], [0.0, 1.0, 0.5]]];
        let (vb, tb) = parse(&binary(&tris)).unwrap();
        let ascii = "solid t\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 0 0\n   vertex 0 1 0\n  endloop\n endfacet\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0.5\n   vertex 1 0 0.5\n   vertex 0 1 0.5\n  endloop\n endfacet\nendsolid t\n";
        let (va, ta) = parse(ascii.as_bytes()).unwrap();
        assert_eq!(vb, va);
        assert_eq!(tb, ta);
        assert_eq!(tb, vec![[0, 1, 2], [3, 4, 5]]);
        assert_eq!(vb[4], Point3::new(1.0, 0.0, 0.5));
    }

    #[test]
    fn broken_files_are_refused_with_a_reason() {
        assert!(matches!(parse(b"hello"), Err(StlError::Format(_))));
        assert!(matches!(parse(b"solid x\nvertex 1 2\n"), Err(StlError::Format(_))));
        assert!(matches!(parse(b"solid x\nendsolid x\n"), Err(StlError::Empty)));
        let mut b = binary(&[[[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]]);
        b.truncate(b.len() - 1);
        assert!(parse(&b).is_err());
    }
}
