//! The distance of a pair at one tick: its nearest two shapes, found with lower bounds first
//! and GJK started where the same shapes' last query ended.

use crate::pairs::{Other, Pair};
use invar_geometry::parry::shape::SharedShape;
use invar_geometry::{BodyShape, BodyShapes, Bound, Convex, Obstacle, Witness, closest, closest_convex, gap};
use invar_sdk::Frame;
use invar_sdk::abi::MAX_BODIES;
use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};

/// An obstacle at the frame's time: pose, velocity and acceleration.
pub(crate) type ObstacleState = (Isometry3<f64>, Vector3<f64>, Vector3<f64>);

/// What a tick computes once and every pair reads, and what one tick leaves for the next.
pub(crate) struct Scratch {
    /// Per chain body, whether its shapes' poses are this tick's (computed when a pair first
    /// needs them).
    fresh: [bool; MAX_BODIES],
    /// Per chain body, its shapes' world poses.
    shapes: Vec<Vec<Isometry3<f64>>>,
    /// Per obstacle the set uses, its state at the frame's time.
    pub(crate) obstacles: Vec<ObstacleState>,
    /// Per pair, per combination of its shapes (row-major, the link's first), the normal of
    /// its last witness: where the next query's GJK starts. The set's state.
    pub(crate) normals: Vec<Vec<Option<Vector3<f64>>>>,
    /// Per combination of the pair at hand, the lower bound on its distance.
    gaps: Vec<f64>,
}

/// A shape at its world pose this tick.
#[derive(Clone, Copy)]
struct Placed<'a> {
    shape: &'a SharedShape,
    bound: &'a Bound,
    convex: Option<&'a Convex>,
    at: &'a Isometry3<f64>,
}

impl<'a> Placed<'a> {
    /// A body shape at `at`.
    fn body(s: &'a BodyShape, at: &'a Isometry3<f64>) -> Placed<'a> {
        Placed {
            shape: &s.shape,
            bound: &s.bound,
            convex: s.convex.as_ref(),
            at,
        }
    }
}

/// The world pose of body `b` from the frame.
fn body_pose(f: &Frame, b: usize) -> Isometry3<f64> {
    let r = f.body_rotation[b];
    let m = Matrix3::new(
        r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2],
    );
    Isometry3::from_parts(
        Translation3::from(Vector3::from(f.body_position[b])),
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m)),
    )
}

impl Scratch {
    /// Room for `pairs` over `shapes` and `obstacles`.
    pub(crate) fn new(shapes: &BodyShapes, obstacles: usize, pairs: &[Pair]) -> Scratch {
        let combinations = |p: &Pair| p.shapes.len() * p.other_shapes();
        Scratch {
            fresh: [false; MAX_BODIES],
            shapes: shapes
                .bodies
                .iter()
                .map(|b| vec![Isometry3::identity(); b.len()])
                .collect(),
            obstacles: vec![(Isometry3::identity(), Vector3::zeros(), Vector3::zeros()); obstacles],
            normals: pairs.iter().map(|p| vec![None; combinations(p)]).collect(),
            gaps: vec![0.0; pairs.iter().map(combinations).max().unwrap_or(0)],
        }
    }

    /// Starts a tick at frame `f`: every obstacle's state; the bodies' poses as pairs need them.
    pub(crate) fn start(&mut self, f: &Frame, obstacles: &[Obstacle]) {
        self.fresh = [false; MAX_BODIES];
        for (state, obstacle) in self.obstacles.iter_mut().zip(obstacles) {
            *state = obstacle.at(f.time);
        }
    }

    /// Makes body `b`'s shape poses this tick's.
    fn place(&mut self, f: &Frame, shapes: &BodyShapes, b: usize) {
        if !self.fresh[b] {
            let body = body_pose(f, b);
            for (at, shape) in self.shapes[b].iter_mut().zip(&shapes.bodies[b]) {
                *at = body * shape.local;
            }
            self.fresh[b] = true;
        }
    }

    /// The witness of pair `p` (`pairs[p]`) closer than `reach` (m): point1 on the pair's link,
    /// point2 on the other side, the normal from the other side toward the link; `None` when
    /// every combination of shapes is beyond reach. The combination whose bounds are nearest is
    /// queried first; one whose bounds are no nearer than the best distance found is not
    /// queried at all.
    pub(crate) fn nearest(
        &mut self,
        f: &Frame,
        shapes: &BodyShapes,
        obstacles: &[Obstacle],
        pair: &Pair,
        p: usize,
        reach: f64,
    ) -> Option<Witness> {
        self.place(f, shapes, pair.body);
        if let Other::Link { body, .. } = &pair.other {
            self.place(f, shapes, *body);
        }
        let Scratch {
            shapes: placed,
            obstacles: states,
            normals,
            gaps,
            ..
        } = self;
        let normals = &mut normals[p];
        let (link_shapes, link_at) = (&shapes.bodies[pair.body], &placed[pair.body]);
        let link = |i: usize| Placed::body(&link_shapes[pair.shapes[i]], &link_at[pair.shapes[i]]);
        let other = |j: usize| match &pair.other {
            Other::Obstacle(o) => Placed {
                shape: &obstacles[*o].shape,
                bound: &obstacles[*o].bound,
                convex: obstacles[*o].convex.as_ref(),
                at: &states[*o].0,
            },
            Other::Link { body, shapes: idx } => Placed::body(&shapes.bodies[*body][idx[j]], &placed[*body][idx[j]]),
        };
        let (na, nb) = (pair.shapes.len(), pair.other_shapes());
        // Combination k = i · nb + j: link shape i against the other side's shape j.
        let mut first = None;
        let mut k = 0;
        for i in 0..na {
            let a = link(i);
            for j in 0..nb {
                let b = other(j);
                gaps[k] = gap(a.bound, a.at, b.bound, b.at);
                if gaps[k] <= reach && first.is_none_or(|(_, _, best)| gaps[k] < best) {
                    first = Some((i, j, gaps[k]));
                }
                k += 1;
            }
        }
        let (fi, fj, _) = first?;
        let mut nearest: Option<Witness> = None;
        let all = (0..na).flat_map(|i| (0..nb).map(move |j| (i, j)));
        for (i, j) in std::iter::once((fi, fj)).chain(all.filter(|&c| c != (fi, fj))) {
            let k = i * nb + j;
            if gaps[k] > nearest.map_or(reach, |w| w.distance.min(reach)) {
                continue;
            }
            let (a, b) = (link(i), other(j));
            let w = match (a.convex, b.convex) {
                (Some(ca), Some(cb)) => closest_convex(ca, a.at, cb, b.at, reach, normals[k].as_ref()),
                _ => closest(&*a.shape.0, a.at, &*b.shape.0, b.at, reach),
            };
            if let Some(w) = w {
                normals[k] = Some(w.normal);
                if nearest.is_none_or(|n| w.distance < n.distance) {
                    nearest = Some(w);
                }
            }
        }
        nearest
    }
}
