//! A convex hull whose support point is found by hill climbing over its vertex graph (parry's
//! visits every vertex), from where the previous support point was.

use parry3d_f64::math::Vector;
use parry3d_f64::shape::{ConvexPolyhedron, SupportMap};
use std::cell::Cell;

/// A convex hull with its vertex adjacency: the support point in a direction is found by
/// walking to a better neighbour until none is (on a convex polytope a local maximum of a
/// linear function over the vertices is the global one), from the best of six extreme
/// vertices.
#[derive(Debug, Clone)]
pub struct Hull {
    points: Vec<Vector>,
    /// Neighbours of vertex i: `neighbours[offsets[i]..offsets[i + 1]]`.
    offsets: Vec<u32>,
    neighbours: Vec<u32>,
    /// The vertices extreme along ±x, ±y, ±z: the walk's starting candidates.
    starts: [u32; 6],
    /// The centre of its bounding box (local): where a query's first direction starts from.
    pub(crate) centre: Vector,
}

impl Hull {
    /// The hull of parry's convex polyhedron, with its edges as the graph.
    pub fn new(poly: &ConvexPolyhedron) -> Hull {
        let points = poly.points().to_vec();
        let mut adjacent = vec![Vec::new(); points.len()];
        for e in poly.edges() {
            let [a, b] = e.vertices;
            if !adjacent[a as usize].contains(&b) {
                adjacent[a as usize].push(b);
                adjacent[b as usize].push(a);
            }
        }
        let mut offsets = vec![0u32];
        let mut neighbours = Vec::new();
        for a in &adjacent {
            neighbours.extend_from_slice(a);
            offsets.push(neighbours.len() as u32);
        }
        let extreme = |d: Vector| {
            (0..points.len())
                .max_by(|&i, &j| points[i].dot(d).total_cmp(&points[j].dot(d)))
                .unwrap_or(0) as u32
        };
        let starts = [
            extreme(Vector::X),
            extreme(-Vector::X),
            extreme(Vector::Y),
            extreme(-Vector::Y),
            extreme(Vector::Z),
            extreme(-Vector::Z),
        ];
        let centre = 0.5 * (points[starts[0] as usize].x + points[starts[1] as usize].x) * Vector::X
            + 0.5 * (points[starts[2] as usize].y + points[starts[3] as usize].y) * Vector::Y
            + 0.5 * (points[starts[4] as usize].z + points[starts[5] as usize].z) * Vector::Z;
        Hull {
            points,
            offsets,
            neighbours,
            starts,
            centre,
        }
    }

    /// The vertex best along `dir` among the six extremes.
    fn start(&self, dir: Vector) -> (usize, f64) {
        let mut best = self.starts[0] as usize;
        let mut best_dot = self.points[best].dot(dir);
        for &s in &self.starts[1..] {
            let d = self.points[s as usize].dot(dir);
            if d > best_dot {
                (best, best_dot) = (s as usize, d);
            }
        }
        (best, best_dot)
    }

    /// The vertex farthest along `dir`, climbing from a vertex and its dot product.
    fn climb(&self, dir: Vector, (mut best, mut best_dot): (usize, f64)) -> usize {
        loop {
            let mut moved = false;
            let (a, b) = (self.offsets[best] as usize, self.offsets[best + 1] as usize);
            for &n in &self.neighbours[a..b] {
                let d = self.points[n as usize].dot(dir);
                if d > best_dot {
                    (best, best_dot, moved) = (n as usize, d, true);
                }
            }
            if !moved {
                return best;
            }
        }
    }
}

/// A hull's support map for one query: each walk starts where the previous one ended (the
/// directions GJK asks for turn little from one iteration, or one tick, to the next), the
/// first from a given vertex or else from the best extreme. Climbing from any vertex ends at
/// the support point, so the start only shortens the walk.
pub(crate) struct Walk<'a> {
    hull: &'a Hull,
    last: Cell<Option<u32>>,
}

impl<'a> Walk<'a> {
    /// A walk over `hull` whose first climb starts at vertex `from` ([`NO_VERTEX`] or a vertex
    /// the hull does not have: from the extremes).
    pub(crate) fn new(hull: &'a Hull, from: u32) -> Walk<'a> {
        Walk {
            hull,
            last: Cell::new(((from as usize) < hull.points.len()).then_some(from)),
        }
    }

    /// The vertex the last climb ended at ([`NO_VERTEX`] before the first).
    pub(crate) fn last(&self) -> u32 {
        self.last.get().unwrap_or(NO_VERTEX)
    }
}

/// No vertex: a walk with nowhere to start from.
pub(crate) const NO_VERTEX: u32 = u32::MAX;

impl SupportMap for Walk<'_> {
    fn local_support_point(&self, dir: Vector) -> Vector {
        let from = match self.last.get() {
            Some(v) => (v as usize, self.hull.points[v as usize].dot(dir)),
            None => self.hull.start(dir),
        };
        let best = self.hull.climb(dir, from);
        self.last.set(Some(best as u32));
        self.hull.points[best]
    }
}

impl SupportMap for Hull {
    fn local_support_point(&self, dir: Vector) -> Vector {
        self.points[self.climb(dir, self.start(dir))]
    }
}
