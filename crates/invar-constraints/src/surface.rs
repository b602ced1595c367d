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
