//! Faster distance queries for the shapes collision rows use: a convex hull whose support
//! point is found by hill climbing over its vertex graph (parry's visits every vertex), within
//! one query from where the previous support point was, and a direct GJK call for each pair of
//! supported kinds, started along the normal the caller's previous query of the pair found, or
//! else along the line between the shapes' centres.

use crate::convert::{pose_to_parry, vec_from_parry};
use crate::distance::Witness;
use nalgebra::Isometry3;
use parry3d_f64::math::{Pose, Vector};
use parry3d_f64::query::Contact;
use parry3d_f64::query::contact::{contact_halfspace_support_map, contact_support_map_support_map_with_params};
use parry3d_f64::query::gjk::{GJKResult, VoronoiSimplex};
use parry3d_f64::shape::{ConvexPolyhedron, HalfSpace, Shape, SupportMap};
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
    centre: Vector,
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

    /// The vertex best along `dir` among `from` (if any) and the six extremes.
    fn start(&self, dir: Vector, from: Option<u32>) -> (usize, f64) {
        let mut best = self.starts[0] as usize;
        let mut best_dot = self.points[best].dot(dir);
        for &s in self.starts[1..].iter().chain(from.as_ref()) {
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

/// A hull's support map for one query: each walk may start where the previous one ended (the
/// directions GJK asks for turn little from one iteration to the next).
struct Walk<'a> {
    hull: &'a Hull,
    last: Cell<Option<u32>>,
}

impl SupportMap for Walk<'_> {
    fn local_support_point(&self, dir: Vector) -> Vector {
        let best = self.hull.climb(dir, self.hull.start(dir, self.last.get()));
        self.last.set(Some(best as u32));
        self.hull.points[best]
    }
}

impl SupportMap for Hull {
    fn local_support_point(&self, dir: Vector) -> Vector {
        self.points[self.climb(dir, self.start(dir, None))]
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

    /// A point inside the shape (local), if it is bounded: the origin of a query's first
    /// direction.
    fn centre(&self) -> Vector {
        match self {
            Convex::Hull(h) => h.centre,
            Convex::HalfSpace(_) => Vector::ZERO,
            Convex::Other(s) => s.compute_local_bounding_sphere().center(),
        }
    }
}

/// `c`'s support map for one query.
enum Support<'a> {
    Walk(Walk<'a>),
    Map(&'a dyn SupportMap),
}

impl<'a> Support<'a> {
    fn of(c: &'a Convex) -> Option<Support<'a>> {
        match c {
            Convex::Hull(hull) => Some(Support::Walk(Walk {
                hull,
                last: Cell::new(None),
            })),
            Convex::HalfSpace(_) => None,
            Convex::Other(s) => s.as_support_map().map(Support::Map),
        }
    }
}

impl SupportMap for Support<'_> {
    fn local_support_point(&self, dir: Vector) -> Vector {
        match self {
            Support::Walk(w) => w.local_support_point(dir),
            Support::Map(m) => m.local_support_point(dir),
        }
    }
}

/// As [`crate::closest`], for two [`Convex`] shapes: GJK (EPA when they penetrate) on their
/// support maps, or the half-space formula. GJK starts along `normal` (world, from `b` toward
/// `a`: a previous [`Witness::normal`] of the pair), else along the line between the shapes'
/// centres.
pub fn closest_convex(
    a: &Convex,
    pa: &Isometry3<f64>,
    b: &Convex,
    pb: &Isometry3<f64>,
    max_distance: f64,
    normal: Option<&nalgebra::Vector3<f64>>,
) -> Option<Witness> {
    let (pa_, pb_) = (pose_to_parry(pa), pose_to_parry(pb));
    let witness = |c: Contact, p1: &Pose, p2: &Pose| Witness {
        distance: c.dist,
        point1: vec_from_parry(p1 * c.point1),
        point2: vec_from_parry(p2 * c.point2),
        normal: -vec_from_parry(p1.rotation * c.normal1),
    };
    match (a, b) {
        (Convex::HalfSpace(h), other) => {
            let g = Support::of(other)?;
            let c = contact_halfspace_support_map(&pa_.inv_mul(&pb_), h, &g, max_distance)?;
            Some(witness(c, &pa_, &pb_))
        }
        (other, Convex::HalfSpace(h)) => {
            let g = Support::of(other)?;
            let c = contact_halfspace_support_map(&pb_.inv_mul(&pa_), h, &g, max_distance)?;
            let w = witness(c, &pb_, &pa_);
            Some(Witness {
                distance: w.distance,
                point1: w.point2,
                point2: w.point1,
                normal: -w.normal,
            })
        }
        (x, y) => {
            let pos12 = pa_.inv_mul(&pb_);
            let (g1, g2) = (Support::of(x)?, Support::of(y)?);
            let dir = match normal {
                Some(n) => crate::convert::vec_to_parry(&(pa.rotation.inverse() * -n)).try_normalize(),
                None => (pos12 * y.centre() - x.centre()).try_normalize(),
            };
            let c = support_maps(&pos12, &g1, &g2, max_distance, dir)?;
            Some(witness(c, &pa_, &pb_))
        }
    }
}

/// parry's `contact_support_map_support_map` with a first direction (`None`: parry's own).
fn support_maps(
    pos12: &Pose,
    g1: &dyn SupportMap,
    g2: &dyn SupportMap,
    prediction: f64,
    dir: Option<Vector>,
) -> Option<Contact> {
    let mut simplex = VoronoiSimplex::new();
    match contact_support_map_support_map_with_params(pos12, g1, g2, prediction, &mut simplex, dir) {
        GJKResult::ClosestPoints(point1, point2_1, normal1) => {
            let dist = (point2_1 - point1).dot(normal1);
            let point2 = pos12.inverse_transform_point(point2_1);
            let normal2 = pos12.rotation.inverse() * -normal1;
            Some(Contact::new(point1, point2, normal1, normal2, dist))
        }
        _ => None,
    }
}

/// Whether `shape` is one [`Convex::of`] accepts.
pub fn is_convex(shape: &dyn Shape) -> bool {
    shape.as_convex_polyhedron().is_some() || shape.as_halfspace().is_some() || shape.as_support_map().is_some()
}
