//! Faster distance queries for the shapes collision rows use: a convex hull whose support
//! point is found by hill climbing over its vertex graph (parry's visits every vertex), and a
//! direct GJK call for each pair of supported kinds.

use crate::convert::{pose_to_parry, vec_from_parry};
use crate::distance::Witness;
use nalgebra::Isometry3;
use parry3d_f64::math::{Pose, Vector};
use parry3d_f64::query::contact::{contact_halfspace_support_map, contact_support_map_support_map};
use parry3d_f64::shape::{ConvexPolyhedron, HalfSpace, Shape, SupportMap};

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
        Hull {
            points,
            offsets,
            neighbours,
            starts,
        }
    }
}

impl SupportMap for Hull {
    fn local_support_point(&self, dir: Vector) -> Vector {
        let mut best = self.starts[0] as usize;
        let mut best_dot = self.points[best].dot(dir);
        for &s in &self.starts[1..] {
            let d = self.points[s as usize].dot(dir);
            if d > best_dot {
                (best, best_dot) = (s as usize, d);
            }
        }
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
                return self.points[best];
            }
        }
    }
}

/// A shape for the fast queries: a support map (a hull, a ball, a box, …) or a half-space.
#[derive(Clone)]
pub enum Convex {
    /// A hull with hill-climbing support.
    Hull(Hull),
    /// A half-space.
    HalfSpace(HalfSpace),
    /// Any other convex shape parry gives a support map for.
    Other(parry3d_f64::shape::SharedShape),
}

impl Convex {
    /// The fast form of `shape`, if it is convex.
    pub fn of(shape: &parry3d_f64::shape::SharedShape) -> Option<Convex> {
        if let Some(p) = shape.as_convex_polyhedron() {
            Some(Convex::Hull(Hull::new(p)))
        } else if let Some(h) = shape.as_halfspace() {
            Some(Convex::HalfSpace(*h))
        } else {
            shape.as_support_map().map(|_| Convex::Other(shape.clone()))
        }
    }

    fn support(&self) -> Option<&dyn SupportMap> {
        match self {
            Convex::Hull(h) => Some(h),
            Convex::HalfSpace(_) => None,
            Convex::Other(s) => s.as_support_map(),
        }
    }
}

/// As [`crate::closest`], for two [`Convex`] shapes: GJK (EPA when they penetrate) on their
/// support maps, or the half-space formula.
pub fn closest_convex(
    a: &Convex,
    pa: &Isometry3<f64>,
    b: &Convex,
    pb: &Isometry3<f64>,
    max_distance: f64,
) -> Option<Witness> {
    let (pa_, pb_) = (pose_to_parry(pa), pose_to_parry(pb));
    let witness = |c: parry3d_f64::query::Contact, p1: &Pose, p2: &Pose| Witness {
        distance: c.dist,
        point1: vec_from_parry(p1 * c.point1),
        point2: vec_from_parry(p2 * c.point2),
        normal: -vec_from_parry(p1.rotation * c.normal1),
    };
    match (a, b) {
        (Convex::HalfSpace(h), other) => {
            let g = other.support()?;
            let c = contact_halfspace_support_map(&pa_.inv_mul(&pb_), h, g, max_distance)?;
            Some(witness(c, &pa_, &pb_))
        }
        (other, Convex::HalfSpace(h)) => {
            let g = other.support()?;
            let c = contact_halfspace_support_map(&pb_.inv_mul(&pa_), h, g, max_distance)?;
            let w = witness(c, &pb_, &pa_);
            Some(Witness {
                distance: w.distance,
                point1: w.point2,
                point2: w.point1,
                normal: -w.normal,
            })
        }
        (x, y) => {
            let c = contact_support_map_support_map(&pa_.inv_mul(&pb_), x.support()?, y.support()?, max_distance)?;
            Some(witness(c, &pa_, &pb_))
        }
    }
}

/// Whether `shape` is one [`Convex::of`] accepts.
pub fn is_convex(shape: &dyn Shape) -> bool {
    shape.as_convex_polyhedron().is_some() || shape.as_halfspace().is_some() || shape.as_support_map().is_some()
}
