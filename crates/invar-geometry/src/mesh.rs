//! Triangle meshes of the shapes, for drawing: a half-space as a square of its plane.

use crate::convert::vec_from_parry;
use parry3d_f64::shape::Shape;

/// Half the side of the square drawn for a half-space (m).
pub const HALFSPACE_DRAWN_HALF_SIDE: f64 = 1.0;

/// A triangle mesh: vertices and index triples.
pub type TriMesh = (Vec<[f64; 3]>, Vec<[u32; 3]>);

/// Vertices (in the shape's frame) and triangles of `shape`; `None` for a kind not drawn.
pub fn trimesh(shape: &dyn Shape) -> Option<TriMesh> {
    let (points, triangles) = if let Some(c) = shape.as_cuboid() {
        c.to_trimesh()
    } else if let Some(b) = shape.as_ball() {
        b.to_trimesh(24, 12)
    } else if let Some(c) = shape.as_capsule() {
        c.to_trimesh(24, 12)
    } else if let Some(c) = shape.as_cylinder() {
        c.to_trimesh(24)
    } else if let Some(c) = shape.as_convex_polyhedron() {
        c.to_trimesh()
    } else if let Some(h) = shape.as_halfspace() {
        let n = vec_from_parry(h.normal);
        let u = n
            .cross(&nalgebra::Vector3::x())
            .try_normalize(1e-9)
            .unwrap_or_else(|| n.cross(&nalgebra::Vector3::y()).normalize());
        let v = n.cross(&u);
        let s = HALFSPACE_DRAWN_HALF_SIDE;
        let corners = [u * s + v * s, -u * s + v * s, -u * s - v * s, u * s - v * s];
        return Some((
            corners.iter().map(|c| [c.x, c.y, c.z]).collect(),
            vec![[0, 1, 2], [0, 2, 3]],
        ));
    } else {
        return None;
    };
    Some((points.iter().map(|p| [p.x, p.y, p.z]).collect(), triangles))
}
