//! Triangle meshes of the constraint sets' boundaries, one per row, for drawing (the Rerun
//! recorder colours each by whether its row is active).
//!
//! Every surface is the part of its row's zero level set that bounds the admissible set: each
//! vertex has hᵢ = 0 and every other row ≤ 0 (tested).

use crate::{BoxCosineFloor, CylinderSector};

/// A triangle mesh in world coordinates (m).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Mesh {
    /// Vertex positions.
    pub vertices: Vec<[f64; 3]>,
    /// Unit vertex normals (zero where the surface degenerates to a line).
    pub normals: Vec<[f64; 3]>,
    /// Counter-clockwise triangles, indices into `vertices`.
    pub triangles: Vec<[u32; 3]>,
}

impl Mesh {
    /// A parametric patch: `f(u, v)` on an `nu` × `nv` grid of cells over [0, 1]².
    pub fn grid(nu: usize, nv: usize, f: impl Fn(f64, f64) -> [f64; 3]) -> Mesh {
        let (nu, nv) = (nu.max(1), nv.max(1));
        let at = |i: usize, j: usize| f(i as f64 / nu as f64, j as f64 / nv as f64);
        let mut mesh = Mesh::default();
        for i in 0..=nu {
            for j in 0..=nv {
                let p = at(i, j);
                // Partial derivatives by differences to the neighbours inside the grid.
                let du = sub(at((i + 1).min(nu), j), at(i.saturating_sub(1), j));
                let dv = sub(at(i, (j + 1).min(nv)), at(i, j.saturating_sub(1)));
                mesh.vertices.push(p);
                mesh.normals.push(unit(cross(du, dv)));
            }
        }
        let index = |i: usize, j: usize| (i * (nv + 1) + j) as u32;
        for i in 0..nu {
            for j in 0..nv {
                let (a, b, c, d) = (index(i, j), index(i + 1, j), index(i + 1, j + 1), index(i, j + 1));
                mesh.triangles.push([a, b, c]);
                mesh.triangles.push([a, c, d]);
            }
        }
        mesh
    }
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn unit(a: [f64; 3]) -> [f64; 3] {
    let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    if n > 0.0 { a.map(|x| x / n) } else { [0.0; 3] }
}

fn lerp(a: f64, b: f64, t: f64) -> f64 {
    a + (b - a) * t
}

impl CylinderSector {
    /// The angle range [θ_lo, θ_hi] about the axis that lies inside both planes at radius `r`
    /// (the whole set when the planes' corner is not behind the axis, as in the paper).
    fn angles(&self, r: f64) -> (f64, f64) {
        let lo = ((self.x2_min - self.center[1]) / r).clamp(-1.0, 1.0).asin();
        let hi = ((self.x1_min - self.center[0]) / r).clamp(-1.0, 1.0).acos();
        (lo, hi.max(lo))
    }

    /// The six walls in row order ([`CylinderSector::NAMES`]).
    pub fn surfaces(&self) -> [Mesh; 6] {
        let [c1, c2] = self.center;
        let (d1, d2) = (self.x1_min - c1, self.x2_min - c2);
        let (z0, z1) = (self.z_min, self.z_max);
        // Where a plane x_k = const cuts the annulus (offset `d` from the axis along x_k), the
        // other coordinate (offset from the axis) runs over [lo, hi].
        let span = |d: f64, other: f64| {
            let lo = (self.r_min * self.r_min - d * d).max(0.0).sqrt().max(other);
            let hi = (self.r_max * self.r_max - d * d).max(0.0).sqrt();
            (lo, hi.max(lo))
        };
        let (a_lo, a_hi) = span(d1, d2);
        let left = Mesh::grid(8, 4, |u, v| [self.x1_min, c2 + lerp(a_lo, a_hi, u), lerp(z0, z1, v)]);
        let (b_lo, b_hi) = span(d2, d1);
        let right = Mesh::grid(8, 4, |u, v| [c1 + lerp(b_lo, b_hi, u), self.x2_min, lerp(z1, z0, v)]);
        let annulus = |z: f64, up: bool| {
            Mesh::grid(8, 24, move |u, v| {
                let r = lerp(self.r_min, self.r_max, u);
                let (lo, hi) = self.angles(r);
                let t = lerp(lo, hi, if up { v } else { 1.0 - v });
                [c1 + r * t.cos(), c2 + r * t.sin(), z]
            })
        };
        let wall = |r: f64| {
            Mesh::grid(32, 4, move |u, v| {
                let (lo, hi) = self.angles(r);
                let t = lerp(lo, hi, u);
                [c1 + r * t.cos(), c2 + r * t.sin(), lerp(z0, z1, v)]
            })
        };
        [
            left,
            right,
            annulus(z1, true),
            annulus(z0, false),
            wall(self.r_min),
            wall(self.r_max),
        ]
    }
}

impl BoxCosineFloor {
    /// The five walls and the cosine floor in row order ([`BoxCosineFloor::NAMES`]); the side
    /// walls reach from the floor to the lid.
    pub fn surfaces(&self) -> [Mesh; 6] {
        let (x0, x1) = (self.x1_min, self.x1_max);
        let (y0, y1) = (self.x2_min, self.x2_max);
        let top = self.x3_max;
        let side_x = |x: f64| {
            Mesh::grid(32, 2, move |u, v| {
                let y = lerp(y0, y1, u);
                [x, y, lerp(self.floor_height(x, y), top, v)]
            })
        };
        let side_y = |y: f64| {
            Mesh::grid(32, 2, move |u, v| {
                let x = lerp(x0, x1, u);
                [x, y, lerp(self.floor_height(x, y), top, v)]
            })
        };
        [
            side_x(x0),
            side_x(x1),
            side_y(y0),
            side_y(y1),
            Mesh::grid(2, 2, |u, v| [lerp(x0, x1, u), lerp(y0, y1, v), top]),
            Mesh::grid(48, 48, |u, v| {
                let (x, y) = (lerp(x0, x1, u), lerp(y0, y1, v));
                [x, y, self.floor_height(x, y)]
            }),
        ]
    }
}

/// The faces of the polytope {p : nᵢᵀp ≤ dᵢ} (each `[nx, ny, nz, d]`, n not necessarily unit),
/// one mesh per plane in order: the plane's polygon within all the others, clipped to the cube
/// |p|∞ ≤ `clip` where they leave it open. A plane the others cut away entirely gives an empty
/// mesh.
pub fn polytope_faces(planes: &[[f64; 4]], clip: f64) -> Vec<Mesh> {
    use nalgebra::{Matrix3, Vector3};
    let unit: Vec<(Vector3<f64>, f64)> = planes
        .iter()
        .map(|p| {
            let n = Vector3::new(p[0], p[1], p[2]);
            let l = n.norm().max(f64::MIN_POSITIVE);
            (n / l, p[3] / l)
        })
        .collect();
    let mut all = unit.clone();
    for k in 0..3 {
        for s in [1.0, -1.0] {
            let mut n = Vector3::zeros();
            n[k] = s;
            all.push((n, clip));
        }
    }
    let inside = |p: &Vector3<f64>| all.iter().all(|(n, d)| n.dot(p) <= d + 1e-9);
    (0..unit.len())
        .map(|i| {
            let mut corners: Vec<Vector3<f64>> = Vec::new();
            for j in 0..all.len() {
                for k in j + 1..all.len() {
                    if j == i || k == i {
                        continue;
                    }
                    let m = Matrix3::from_rows(&[all[i].0.transpose(), all[j].0.transpose(), all[k].0.transpose()]);
                    let Some(inv) = m.try_inverse() else { continue };
                    let p = inv * Vector3::new(all[i].1, all[j].1, all[k].1);
                    if inside(&p) && !corners.iter().any(|c| (c - p).norm() < 1e-9) {
                        corners.push(p);
                    }
                }
            }
            let n = unit[i].0;
            if corners.len() < 3 {
                return Mesh {
                    vertices: Vec::new(),
                    normals: Vec::new(),
                    triangles: Vec::new(),
                };
            }
            // Order the corners around their centroid in the plane, counter-clockwise about n.
            let c = corners.iter().sum::<Vector3<f64>>() / corners.len() as f64;
            let u = (corners[0] - c).normalize();
            let v = n.cross(&u);
            corners.sort_by(|a, b| {
                let (a, b) = (a - c, b - c);
                v.dot(&a).atan2(u.dot(&a)).total_cmp(&v.dot(&b).atan2(u.dot(&b)))
            });
            let mut vertices = vec![[c.x, c.y, c.z]];
            vertices.extend(corners.iter().map(|p| [p.x, p.y, p.z]));
            let m = corners.len() as u32;
            Mesh {
                normals: vec![[n.x, n.y, n.z]; vertices.len()],
                vertices,
                triangles: (0..m).map(|k| [0, 1 + k, 1 + (k + 1) % m]).collect(),
            }
        })
        .collect()
}

#[cfg(test)]
mod polytope_tests {
    use super::polytope_faces;

    #[test]
    fn a_box_of_six_planes_has_six_square_faces_on_their_planes() {
        let planes = [
            [1.0, 0.0, 0.0, 0.55],
            [-2.0, 0.0, 0.0, -0.5],
            [0.0, 1.0, 0.0, 0.2],
            [0.0, -1.0, 0.0, 0.2],
            [0.0, 0.0, 1.0, 0.65],
            [0.0, 0.0, -1.0, -0.25],
        ];
        let faces = polytope_faces(&planes, 2.0);
        assert_eq!(faces.len(), 6);
        for (f, p) in faces.iter().zip(&planes) {
            // The centre and four corners, two triangles... as a fan of four.
            assert_eq!(f.vertices.len(), 5);
            assert_eq!(f.triangles.len(), 4);
            let l = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
            for v in &f.vertices {
                assert!(((p[0] * v[0] + p[1] * v[1] + p[2] * v[2]) / l - p[3] / l).abs() < 1e-9);
            }
        }
        // The x ≤ 0.55 face spans y ∈ [−0.2, 0.2], z ∈ [0.25, 0.65].
        let ys: Vec<f64> = faces[0].vertices.iter().map(|v| v[1]).collect();
        assert!((ys.iter().cloned().fold(f64::INFINITY, f64::min) + 0.2).abs() < 1e-9);
        // One open plane alone: a square of the clip cube's size.
        let open = polytope_faces(&[[0.0, 0.0, 1.0, 0.3]], 1.0);
        assert_eq!(open[0].vertices.len(), 5);
        // A plane the others cut away: nothing drawn.
        let cut = polytope_faces(&[[0.0, 0.0, 1.0, 0.3], [0.0, 0.0, 1.0, 0.5]], 1.0);
        assert!(cut[1].triangles.is_empty());
    }
}
