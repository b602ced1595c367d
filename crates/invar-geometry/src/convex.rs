//! Faster distance queries for the shapes collision rows use: each shape in the form GJK is
//! quickest on ([`Convex`]: a hill-climbing hull, a ball or capsule as its core grown by a
//! radius, a half-space by formula), and a GJK started from where the same pair's previous
//! query ended ([`Warm`]: its final simplex, re-placed at the new poses).

use crate::convert::{pose_to_parry, vec_from_parry, vec_to_parry};
use crate::distance::Witness;
use crate::hull::{Hull, NO_VERTEX, Walk};
use nalgebra::{Isometry3, Vector3};
use parry3d_f64::math::{Pose, Vector};
use parry3d_f64::query::Contact;
use parry3d_f64::query::contact::contact_halfspace_support_map;
use parry3d_f64::query::epa::EPA;
use parry3d_f64::query::gjk::{self, CsoPoint, GJKResult, VoronoiSimplex};
use parry3d_f64::shape::{HalfSpace, Segment, Shape, SharedShape, SupportMap};

/// Below this distance between two cores (m), the rounded shapes are queried whole: the cores'
/// normal is not defined when they touch, and a ball's centre inside the other shape needs EPA
/// on the ball itself.
const CORE_CONTACT: f64 = 1e-9;

/// A shape for the fast queries.
#[derive(Clone)]
pub enum Convex {
    /// A hull with hill-climbing support.
    Hull(Hull),
    /// A half-space.
    HalfSpace(HalfSpace),
    /// A ball or a capsule: a point or a segment (its core) grown by `radius`. GJK runs on the
    /// cores, whose difference with a polytope is a polytope: it ends in a few steps, where on
    /// the curved shape it converges slowly to its tolerance.
    Rounded {
        /// The whole shape (for half-spaces, and for cores closer than [`CORE_CONTACT`]).
        shape: SharedShape,
        /// The core: `None` a point at the origin, else a segment.
        core: Option<Segment>,
        /// The radius (m).
        radius: f64,
    },
    /// Any other convex shape parry gives a support map for.
    Other(SharedShape),
}

impl Convex {
    /// The fast form of `shape`, if it is convex.
    pub fn of(shape: &SharedShape) -> Option<Convex> {
        if let Some(p) = shape.as_convex_polyhedron() {
            Some(Convex::Hull(Hull::new(p)))
        } else if let Some(h) = shape.as_halfspace() {
            Some(Convex::HalfSpace(*h))
        } else if let Some(b) = shape.as_ball() {
            Some(Convex::Rounded {
                shape: shape.clone(),
                core: None,
                radius: b.radius,
            })
        } else if let Some(c) = shape.as_capsule() {
            Some(Convex::Rounded {
                shape: shape.clone(),
                core: Some(c.segment),
                radius: c.radius,
            })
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
            Convex::Rounded { core, .. } => core.map_or(Vector::ZERO, |s| 0.5 * (s.a + s.b)),
            Convex::Other(s) => s.compute_local_bounding_sphere().center(),
        }
    }

    /// The whole shape's support map for one query (`None` for a half-space), a hull's walk
    /// starting at vertex `from`.
    fn whole(&self, from: u32) -> Option<Support<'_>> {
        match self {
            Convex::Hull(h) => Some(Support::Walk(Walk::new(h, from))),
            Convex::HalfSpace(_) => None,
            Convex::Rounded { shape, .. } | Convex::Other(shape) => shape.as_support_map().map(Support::Map),
        }
    }

    /// The support map GJK runs on and the radius it grows by: a rounded shape's core, else
    /// the whole shape and 0 (a hull's walk starting at vertex `from`).
    fn core(&self, from: u32) -> Option<(Support<'_>, f64)> {
        match self {
            Convex::Rounded { core, radius, .. } => Some((
                match core {
                    Some(s) => Support::Segment(*s),
                    None => Support::Point,
                },
                *radius,
            )),
            other => other.whole(from).map(|s| (s, 0.0)),
        }
    }
}

/// A shape's support map for one query.
enum Support<'a> {
    Walk(Walk<'a>),
    Map(&'a dyn SupportMap),
    Segment(Segment),
    Point,
}

impl Support<'_> {
    /// The hull vertex its last support point was ([`NO_VERTEX`] if not a hull's walk).
    fn vertex(&self) -> u32 {
        match self {
            Support::Walk(w) => w.last(),
            _ => NO_VERTEX,
        }
    }
}

impl SupportMap for Support<'_> {
    fn local_support_point(&self, dir: Vector) -> Vector {
        match self {
            Support::Walk(w) => w.local_support_point(dir),
            Support::Map(m) => m.local_support_point(dir),
            Support::Segment(s) => s.local_support_point(dir),
            Support::Point => Vector::ZERO,
        }
    }
}

/// Where a pair's next query starts: the last witness normal, the final GJK simplex as
/// points of each shape in its own frame (on the next tick they are still points of the same
/// shapes, so the simplex is still one of their difference, and GJK starts next to its answer),
/// and each hull's last support vertex (where its next walk starts).
/// [`Warm::NONE`] starts along the line between the shapes' centres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Warm {
    /// The last witness normal (world, from the second shape toward the first); zero for none.
    normal: Vector3<f64>,
    /// The simplex: per vertex, its point on the first shape and on the second (each local).
    points: [[Vector3<f64>; 2]; 4],
    /// The simplex's vertices in use (0: none).
    len: u8,
    /// Whether the simplex is of the shapes' cores (else of the whole shapes).
    cores: bool,
    /// Per shape, the hull vertex its last support point was ([`NO_VERTEX`]: none).
    vertices: [u32; 2],
}

impl Warm {
    /// No previous query.
    pub const NONE: Warm = Warm {
        normal: Vector3::new(0.0, 0.0, 0.0),
        points: [[Vector3::new(0.0, 0.0, 0.0); 2]; 4],
        len: 0,
        cores: false,
        vertices: [NO_VERTEX; 2],
    };

    /// How many numbers [`Warm::values`] gives.
    pub const VALUES: usize = 31;

    /// Its numbers, to keep in a snapshot.
    pub fn values(&self) -> [f64; Warm::VALUES] {
        let mut v = [0.0; Warm::VALUES];
        v[..3].copy_from_slice(self.normal.as_slice());
        for (k, [a, b]) in self.points.iter().enumerate() {
            v[3 + 6 * k..6 + 6 * k].copy_from_slice(a.as_slice());
            v[6 + 6 * k..9 + 6 * k].copy_from_slice(b.as_slice());
        }
        v[27] = f64::from(self.len);
        v[28] = f64::from(u8::from(self.cores));
        for (x, &i) in v[29..].iter_mut().zip(&self.vertices) {
            *x = if i == NO_VERTEX { -1.0 } else { f64::from(i) };
        }
        v
    }

    /// From [`Warm::values`]; `None` if they are not a start (a count beyond 4, a flag not 0
    /// or 1, a vertex neither −1 nor a whole number below 2³², a number not finite). A vertex a
    /// hull does not have is not refused: its walk starts from the extremes.
    pub fn from_values(v: &[f64; Warm::VALUES]) -> Option<Warm> {
        let whole = |x: f64, top: f64| (0.0..=top).contains(&x) && x.fract() == 0.0;
        if v.iter().any(|x| !x.is_finite())
            || !whole(v[27], 4.0)
            || v[29..]
                .iter()
                .any(|&x| x != -1.0 && !whole(x, f64::from(NO_VERTEX - 1)))
        {
            return None;
        }
        let vertex = |x: f64| if x < 0.0 { NO_VERTEX } else { x as u32 };
        let cores = match v[28] {
            0.0 => false,
            1.0 => true,
            _ => return None,
        };
        let at = |i: usize| Vector3::new(v[i], v[i + 1], v[i + 2]);
        Some(Warm {
            normal: at(0),
            points: std::array::from_fn(|k| [at(3 + 6 * k), at(6 + 6 * k)]),
            len: v[27] as u8,
            cores,
            vertices: [vertex(v[29]), vertex(v[30])],
        })
    }

    /// Whether a query has been made (a normal is known).
    pub fn is_set(&self) -> bool {
        self.normal != Vector3::zeros()
    }
}

/// As [`crate::closest`], for two [`Convex`] shapes: GJK (EPA when they penetrate) on their
/// support maps, on rounded shapes' cores while those stay apart, or the half-space formula.
/// GJK starts from `warm` (the pair's previous query), which it updates when it answers.
pub fn closest_convex(
    a: &Convex,
    pa: &Isometry3<f64>,
    b: &Convex,
    pb: &Isometry3<f64>,
    max_distance: f64,
    warm: &mut Warm,
) -> Option<Witness> {
    let (pa_, pb_) = (pose_to_parry(pa), pose_to_parry(pb));
    let witness = |c: Contact, p1: &Pose, p2: &Pose| Witness {
        distance: c.dist,
        point1: vec_from_parry(p1 * c.point1),
        point2: vec_from_parry(p2 * c.point2),
        normal: -vec_from_parry(p1.rotation * c.normal1),
    };
    let w = match (a, b) {
        (Convex::HalfSpace(h), other) => {
            let g = other.whole(warm.vertices[1])?;
            let c = contact_halfspace_support_map(&pa_.inv_mul(&pb_), h, &g, max_distance)?;
            warm.vertices = [NO_VERTEX, g.vertex()];
            witness(c, &pa_, &pb_)
        }
        (other, Convex::HalfSpace(h)) => {
            let g = other.whole(warm.vertices[0])?;
            let c = contact_halfspace_support_map(&pb_.inv_mul(&pa_), h, &g, max_distance)?;
            warm.vertices = [g.vertex(), NO_VERTEX];
            let w = witness(c, &pb_, &pa_);
            Witness {
                distance: w.distance,
                point1: w.point2,
                point2: w.point1,
                normal: -w.normal,
            }
        }
        (x, y) => {
            let pos12 = pa_.inv_mul(&pb_);
            let [v1, v2] = warm.vertices;
            let ((c1, r1), (c2, r2)) = (x.core(v1)?, y.core(v2)?);
            // One simplex for the query, filled by `gjk_from` (EPA starts from it).
            let mut simplex = VoronoiSimplex::new();
            let on_cores = if r1 > 0.0 || r2 > 0.0 {
                match gjk_from(
                    &pos12,
                    &c1,
                    &c2,
                    max_distance + r1 + r2,
                    warm,
                    true,
                    (x, y),
                    pa,
                    &mut simplex,
                ) {
                    Gjk::Beyond => return None,
                    Gjk::Found(c) if c.dist > CORE_CONTACT => Some(Near {
                        point1: c.point1 + c.normal1 * r1,
                        point2: c.point2 - c.normal1 * r2,
                        normal1: c.normal1,
                        dist: c.dist - r1 - r2,
                    }),
                    Gjk::Found(_) | Gjk::Inside => None,
                }
            } else {
                None
            };
            let cores = on_cores.is_some();
            // Each hull's walk goes on from where the cores' query left it.
            let on = |s: &Support, old: u32| if s.vertex() == NO_VERTEX { old } else { s.vertex() };
            let mut vertices = [on(&c1, v1), on(&c2, v2)];
            let c = match on_cores {
                Some(found) => found,
                None => {
                    let (g1, g2) = (x.whole(vertices[0])?, y.whole(vertices[1])?);
                    match gjk_from(&pos12, &g1, &g2, max_distance, warm, false, (x, y), pa, &mut simplex) {
                        Gjk::Beyond => return None,
                        Gjk::Found(c) => {
                            vertices = [g1.vertex(), g2.vertex()];
                            c
                        }
                        Gjk::Inside => {
                            let (point1, point2_1, normal1) = EPA::new().closest_points(&pos12, &g1, &g2, &simplex)?;
                            vertices = [g1.vertex(), g2.vertex()];
                            Near::new(point1, point2_1, normal1)
                        }
                    }
                }
            };
            let w = Witness {
                distance: c.dist,
                point1: vec_from_parry(pa_ * c.point1),
                point2: vec_from_parry(pa_ * c.point2),
                normal: -vec_from_parry(pa_.rotation * c.normal1),
            };
            keep(warm, &simplex, &pos12, cores, w.normal);
            warm.vertices = vertices;
            return Some(w);
        }
    };
    warm.normal = w.normal;
    warm.len = 0;
    Some(w)
}

/// What GJK found.
enum Gjk {
    /// The shapes are farther apart than asked.
    Beyond,
    /// The closest points (the simplex holds what GJK ended with).
    Found(Near),
    /// The shapes overlap: the simplex encloses the origin (EPA's start).
    Inside,
}

/// GJK between `g1` and `g2` at `pos12`, from `warm`'s simplex when it is of the same kind
/// (`cores`), else along its normal, else along the line between the centres of the shapes
/// `g1` and `g2` are of (the first at `pa`). `simplex` is reset here and left as GJK ends.
#[allow(clippy::too_many_arguments)]
fn gjk_from(
    pos12: &Pose,
    g1: &dyn SupportMap,
    g2: &dyn SupportMap,
    max_distance: f64,
    warm: &Warm,
    cores: bool,
    (x, y): (&Convex, &Convex),
    pa: &Isometry3<f64>,
    simplex: &mut VoronoiSimplex,
) -> Gjk {
    if warm.len > 0 && warm.cores == cores {
        let cso = |[p1, p2]: &[Vector3<f64>; 2]| CsoPoint::new(vec_to_parry(p1), pos12 * vec_to_parry(p2));
        simplex.reset(cso(&warm.points[0]));
        for p in &warm.points[1..warm.len as usize] {
            simplex.add_point(cso(p));
        }
    } else {
        let dir = if warm.is_set() {
            vec_to_parry(&(pa.rotation.inverse() * -warm.normal)).try_normalize()
        } else {
            (pos12 * y.centre() - x.centre()).try_normalize()
        };
        simplex.reset(CsoPoint::from_shapes(pos12, g1, g2, dir.unwrap_or(Vector::X)));
    }
    match gjk::closest_points(pos12, g1, g2, max_distance, true, simplex) {
        GJKResult::ClosestPoints(p1, p2, n) => Gjk::Found(Near::new(p1, p2, n)),
        GJKResult::Intersection => Gjk::Inside,
        _ => Gjk::Beyond,
    }
}

/// GJK's or EPA's closest points, all in the first shape's frame.
struct Near {
    /// On the first shape.
    point1: Vector,
    /// On the second shape.
    point2: Vector,
    /// Out of the first shape, toward the second.
    normal1: Vector,
    /// The signed distance along `normal1`.
    dist: f64,
}

impl Near {
    /// From the points and the normal.
    fn new(point1: Vector, point2: Vector, normal1: Vector) -> Near {
        Near {
            point1,
            point2,
            normal1,
            dist: (point2 - point1).dot(normal1),
        }
    }
}

/// Keeps the answer's `simplex` (of the cores when `cores`) and `normal` in `warm`.
fn keep(warm: &mut Warm, simplex: &VoronoiSimplex, pos12: &Pose, cores: bool, normal: Vector3<f64>) {
    let n = (simplex.dimension() + 1).min(4);
    for k in 0..n {
        let p = simplex.point(k);
        warm.points[k] = [
            vec_from_parry(p.orig1),
            vec_from_parry(pos12.inverse_transform_point(p.orig2)),
        ];
    }
    warm.len = n as u8;
    warm.cores = cores;
    warm.normal = normal;
}

/// Whether `shape` is one [`Convex::of`] accepts.
pub fn is_convex(shape: &dyn Shape) -> bool {
    shape.as_convex_polyhedron().is_some() || shape.as_halfspace().is_some() || shape.as_support_map().is_some()
}
