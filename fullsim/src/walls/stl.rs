//! STL reader: triangle meshes for accretions, wear profiles and any other
//! wall shape.
//!
//! Owns: parsing ASCII and binary STL into triangles, with errors that name
//! the file and the place. Must not: panic on any input.

use crate::Vec3;
use std::path::Path;

/// Why an STL file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum StlError {
    #[error("{path}: cannot read the file: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("{path}: {what}")]
    Format { path: String, what: String },
}

/// Reads the triangles of an ASCII or binary STL file, scaled by `scale`
/// (e.g. 0.001 for a mesh drawn in millimetres).
pub fn read_stl(path: &Path, scale: f64) -> Result<Vec<[Vec3; 3]>, StlError> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| StlError::Io {
        path: name.clone(),
        source,
    })?;
    parse_stl(&bytes, scale).map_err(|what| StlError::Format { path: name, what })
}

/// Parses STL bytes; the error says what is wrong and where.
pub fn parse_stl(bytes: &[u8], scale: f64) -> Result<Vec<[Vec3; 3]>, String> {
    if bytes.len() >= 84 {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
        if n.checked_mul(50).and_then(|b| b.checked_add(84)) == Some(bytes.len()) {
            return parse_binary(bytes, n, scale);
        }
    }
    let text = std::str::from_utf8(bytes).map_err(|_| {
        "neither a binary STL (size does not match the triangle count) nor ASCII text".to_string()
    })?;
    parse_ascii(text, scale)
}

fn parse_binary(bytes: &[u8], n: usize, scale: f64) -> Result<Vec<[Vec3; 3]>, String> {
    if n == 0 {
        return Err("binary STL with no triangles (its header counts 0)".into());
    }
    let f = |o: usize| {
        f32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]) as f64 * scale
    };
    (0..n)
        .map(|t| {
            let base = 84 + 50 * t + 12;
            let v =
                |k: usize| Vec3::new(f(base + 12 * k), f(base + 12 * k + 4), f(base + 12 * k + 8));
            let tri = [v(0), v(1), v(2)];
            if tri.iter().all(|p| p.iter().all(|c| c.is_finite())) {
                Ok(tri)
            } else {
                Err(format!(
                    "triangle {t} (binary): vertex coordinates must be finite, found {:?}",
                    tri.map(|p| [p.x, p.y, p.z])
                ))
            }
        })
        .collect()
}

fn parse_ascii(text: &str, scale: f64) -> Result<Vec<[Vec3; 3]>, String> {
    let mut tris = Vec::new();
    let mut current: Vec<Vec3> = Vec::with_capacity(3);
    for (ln, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        match words.next() {
            Some("vertex") => {
                let mut c = [0.0; 3];
                for (k, slot) in c.iter_mut().enumerate() {
                    let w = words.next().ok_or_else(|| {
                        format!("line {}: vertex needs 3 coordinates, found {k}", ln + 1)
                    })?;
                    *slot = w.parse::<f64>().map_err(|_| {
                        format!("line {}: vertex coordinate '{w}' is not a number", ln + 1)
                    })?;
                }
                if !c.iter().all(|v| v.is_finite()) {
                    return Err(format!(
                        "line {}: vertex coordinates must be finite",
                        ln + 1
                    ));
                }
                current.push(Vec3::new(c[0], c[1], c[2]) * scale);
            }
            Some("endfacet") => {
                if current.len() != 3 {
                    return Err(format!(
                        "line {}: a facet needs 3 vertices, found {}",
                        ln + 1,
                        current.len()
                    ));
                }
                tris.push([current[0], current[1], current[2]]);
                current.clear();
            }
            _ => {}
        }
    }
    if tris.is_empty() {
        return Err(
            "no facets found (expected 'facet normal ... outer loop vertex ... endfacet')".into(),
        );
    }
    Ok(tris)
}
