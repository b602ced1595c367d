//! Mesh files read for their vertices (the plant's convex hulls): binary and ASCII STL,
//! Wavefront OBJ and COLLADA. Bounded: a file claiming more triangles than it holds is refused.

use nalgebra::{Point3, Vector3};
use std::path::{Path, PathBuf};

/// A mesh file that cannot be read for its vertices.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum MeshError {
    /// The file cannot be read.
    #[error("cannot read {}: {reason}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The system's reason.
        reason: String,
    },
    /// Its content is not a mesh this reader takes.
    #[error("{}: {reason}", path.display())]
    Content {
        /// The file.
        path: PathBuf,
        /// What is wrong (the format, a count, a number, a vertex).
        reason: String,
    },
}

/// Most vertices read from one mesh file (a 50 MB binary STL holds about 3 million).
pub const MAX_MESH_VERTICES: usize = 3_000_000;

/// The vertices of the mesh file at `path`, each scaled per axis by `scale`. The format comes
/// from the extension (`.stl`, `.obj`, any case); an error names what is wrong.
pub fn mesh_vertices(path: &Path, scale: &Vector3<f64>) -> Result<Vec<Point3<f64>>, MeshError> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    let bytes = std::fs::read(path).map_err(|e| MeshError::Read {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    let content = |reason: String| MeshError::Content {
        path: path.to_path_buf(),
        reason,
    };
    let mut points = match ext.as_str() {
        "stl" => stl(&bytes),
        "obj" => obj(&bytes),
        "dae" => std::str::from_utf8(&bytes)
            .map_err(|_| "a COLLADA file is text, this is not UTF-8".to_string())
            .and_then(|text| crate::collada::collada_parts(text).map_err(|e| e.0))
            .map(|parts| parts.into_iter().flat_map(|p| p.positions).collect()),
        _ => Err(format!("mesh format `.{ext}` is not read (STL, OBJ and COLLADA are)")),
    }
    .map_err(content)?;
    for p in &mut points {
        *p = Point3::from(p.coords.component_mul(scale));
    }
    if points.iter().any(|p| !p.coords.iter().all(|v| v.is_finite())) {
        return Err(content("a vertex is not finite".into()));
    }
    Ok(points)
}

/// Binary STL (80-byte header, triangle count, 50 bytes per triangle) or, if it starts with
/// `solid` and is not exactly a binary file's length, ASCII STL.
fn stl(bytes: &[u8]) -> Result<Vec<Point3<f64>>, String> {
    if bytes.len() >= 84 {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
        if bytes.len() == 84 + 50 * n {
            if 3 * n > MAX_MESH_VERTICES {
                return Err(format!("{n} triangles, beyond {MAX_MESH_VERTICES} vertices"));
            }
            let f = |o: usize| f32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]) as f64;
            let mut out = Vec::with_capacity(3 * n);
            for t in 0..n {
                // Skip the normal (12 bytes); three vertices of 12 bytes each.
                let base = 84 + 50 * t + 12;
                for v in 0..3 {
                    let o = base + 12 * v;
                    out.push(Point3::new(f(o), f(o + 4), f(o + 8)));
                }
            }
            return Ok(out);
        }
    }
    let text = std::str::from_utf8(bytes).map_err(|_| {
        "neither a binary STL (its length does not match its triangle count) nor ASCII text".to_string()
    })?;
    if !text.trim_start().starts_with("solid") {
        return Err("neither a binary STL (its length does not match its triangle count) nor ASCII STL".into());
    }
    tagged_vertices(text, "vertex")
}

/// The `v x y z` lines of an OBJ file.
fn obj(bytes: &[u8]) -> Result<Vec<Point3<f64>>, String> {
    let text = std::str::from_utf8(bytes).map_err(|_| "an OBJ file is text, this is not UTF-8".to_string())?;
    tagged_vertices(text, "v")
}

/// The coordinates of every line of `text` that starts with the word `tag` (ASCII STL's
/// `vertex`, OBJ's `v`), bounded by [`MAX_MESH_VERTICES`].
fn tagged_vertices(text: &str, tag: &str) -> Result<Vec<Point3<f64>>, String> {
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        if words.next() == Some(tag) {
            out.push(coordinates(words, i + 1)?);
            if out.len() > MAX_MESH_VERTICES {
                return Err(format!("more than {MAX_MESH_VERTICES} vertices"));
            }
        }
    }
    Ok(out)
}

fn coordinates<'a>(mut words: impl Iterator<Item = &'a str>, line: usize) -> Result<Point3<f64>, String> {
    let mut c = [0.0; 3];
    for v in &mut c {
        let w = words
            .next()
            .ok_or_else(|| format!("line {line}: a vertex needs three coordinates"))?;
        *v = w.parse().map_err(|_| format!("line {line}: `{w}` is not a number"))?;
    }
    Ok(Point3::new(c[0], c[1], c[2]))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn binary_stl(triangles: &[[[f32; 3]; 3]]) -> Vec<u8> {
        let mut b = vec![0u8; 80];
        b.extend_from_slice(&(triangles.len() as u32).to_le_bytes());
        for t in triangles {
            b.extend_from_slice(&[0u8; 12]);
            for v in t {
                for c in v {
                    b.extend_from_slice(&c.to_le_bytes());
                }
            }
            b.extend_from_slice(&[0u8; 2]);
        }
        b
    }

    #[test]
    fn binary_ascii_and_obj_give_the_same_vertices() {
        let tri = [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 2.0, 0.5]];
        let b = stl(&binary_stl(&[tri])).unwrap();
        let a = stl(b"solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 2 0.5\nendloop\nendfacet\nendsolid t\n").unwrap();
        let o = obj(b"# t\nv 0 0 0\nv 1 0 0\nv 0 2 0.5\nf 1 2 3\n").unwrap();
        assert_eq!(b, a);
        assert_eq!(a, o);
        assert_eq!(b[2], Point3::new(0.0, 2.0, 0.5));
        // A binary file whose header starts with "solid" is still binary when its length fits.
        let mut tricky = binary_stl(&[tri]);
        tricky[..5].copy_from_slice(b"solid");
        assert_eq!(stl(&tricky).unwrap(), b);
    }

    #[test]
    fn bad_files_are_refused_with_a_reason() {
        let mut short = binary_stl(&[[[0.0; 3]; 3]]);
        short[80] = 200; // claims 200 triangles, holds one
        assert!(stl(&short).unwrap_err().contains("length does not match"));
        assert!(stl(b"solid x\nvertex 1 2\n").unwrap_err().contains("line 2"));
        assert!(obj(b"v 1 two 3\n").unwrap_err().contains("`two` is not a number"));
        let e = mesh_vertices(Path::new("x.ply"), &Vector3::repeat(1.0)).unwrap_err();
        assert!(
            matches!(&e, MeshError::Read { path, .. } if path == Path::new("x.ply")),
            "{e}"
        );
        assert!(e.to_string().starts_with("cannot read x.ply"), "{e}");
    }
}
