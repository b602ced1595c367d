//! Writes the convex hull of a mesh (STL or OBJ) as a binary STL: the plant uses only a mesh's
//! convex hull, so a vendored robot's large collision meshes can be replaced by their hulls
//! (how `robots/example-robot-data`'s SO-101 meshes were made; see its README).
//!
//! cargo run -p invar-plant --release --example convex_hull_stl -- IN.stl OUT.stl

use nalgebra::Vector3;
use rapier3d_f64::math::Vector;
use rapier3d_f64::parry::transformation::try_convex_hull;
use std::io::Write;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [input, output] = args.as_slice() else {
        return Err("usage: convex_hull_stl IN.stl OUT.stl".into());
    };
    let points: Vec<Vector> = invar_robot::mesh_vertices(input.as_ref(), &Vector3::repeat(1.0))?
        .iter()
        .map(|p| Vector::new(p.x, p.y, p.z))
        .collect();
    let (vertices, faces) = try_convex_hull(&points).map_err(|e| format!("{input}: no convex hull: {e:?}"))?;
    let mut out = Vec::with_capacity(84 + 50 * faces.len());
    let mut header = [0u8; 80];
    let note = b"convex hull (invar-plant example convex_hull_stl)";
    header[..note.len()].copy_from_slice(note);
    out.extend_from_slice(&header);
    out.extend_from_slice(&(faces.len() as u32).to_le_bytes());
    for f in &faces {
        let [a, b, c] = f.map(|i| vertices[i as usize]);
        let n = (b - a).cross(c - a).normalize();
        for v in [n, a, b, c] {
            for x in [v.x, v.y, v.z] {
                out.extend_from_slice(&(x as f32).to_le_bytes());
            }
        }
        out.extend_from_slice(&[0u8; 2]);
    }
    std::fs::File::create(output)?.write_all(&out)?;
    eprintln!(
        "{input}: {} points → hull of {} vertices, {} faces",
        points.len(),
        vertices.len(),
        faces.len()
    );
    Ok(())
}
