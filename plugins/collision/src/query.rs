//! The distance of a pair at one tick: its nearest two shapes, found with lower bounds first
//! and GJK started where the same shapes' last query ended. A combination of shapes keeps a
//! floor, a lower bound on its distance that falls each tick by how far its two shapes may
//! have moved (for a link's shapes, from its body's placement in the frame, before and now):
//! while the floor is beyond reach, the combination costs no query and no bound, and a body
//! none of whose combinations comes within reach is not even placed (its shapes' world poses
//! are made only for the bodies a query or a bound needs).

use crate::pairs::{Other, Pair};
use invar_geometry::parry::shape::SharedShape;
use invar_geometry::{
    BodyShape, BodyShapes, Bound, Convex, Obstacle, Warm, Witness, body_moved, closest, closest_convex, gap, moved,
    reach_from_origin,
};
use invar_sdk::Frame;
use invar_sdk::state::{StateReader, StateWriter};
use nalgebra::{Isometry3, Matrix3, Quaternion, Rotation3, Translation3, UnitQuaternion, Vector3};

/// An obstacle at the frame's time: pose, velocity and acceleration.
pub(crate) type ObstacleState = (Isometry3<f64>, Vector3<f64>, Vector3<f64>);

/// Queries look this far beyond a pair's reach (m): a combination found farther than the
/// reach, but within this, keeps its distance as its floor, and later ticks skip it until it
/// may have come within reach.
const LOOKAHEAD: f64 = 0.1;

/// Taken off every distance a floor is set from (m): GJK's tolerance, with room to spare.
const FLOOR_MARGIN: f64 = 1e-9;

/// What a tick computes once and every pair reads, and what one tick leaves for the next.
pub(crate) struct Scratch {
    /// Whether the placements below are a previous call's (else no shape's motion is known).
    placed: bool,
    /// The calls so far: which call a body's shape poses were made in.
    calls: u64,
    /// Per chain body, its placement in the previous call's frame (origin, rotation row by row):
    /// what its motion is measured from.
    bodies_at: Vec<([f64; 3], [[f64; 3]; 3])>,
    /// Per chain body, per shape, how far from the body's origin it reaches (m).
    reaches: Vec<Vec<f64>>,
    /// Per chain body, its shapes' world poses, made in call `posed[b]` (lazily: only for a
    /// body a bound or a query needs).
    shapes: Vec<Vec<Isometry3<f64>>>,
    posed: Vec<u64>,
    /// Per chain body, per shape, how far it may have moved since the previous call (m).
    shape_moves: Vec<Vec<f64>>,
    /// Per obstacle the set uses, its state at the frame's time.
    pub(crate) obstacles: Vec<ObstacleState>,
    /// Per obstacle, how far it may have moved since the previous call (m).
    obstacle_moves: Vec<f64>,
    /// Per pair, per combination of its shapes (row-major, the link's first), where its last
    /// query ended: where the next one's GJK starts.
    warm: Vec<Vec<Warm>>,
    /// Per pair, per combination, a lower bound on its distance at the latest poses (m; −∞
    /// when none is known).
    floors: Vec<Vec<f64>>,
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
        let bodies = shapes.bodies.len();
        Scratch {
            placed: false,
            calls: 0,
            bodies_at: vec![([0.0; 3], [[0.0; 3]; 3]); bodies],
            reaches: shapes
                .bodies
                .iter()
                .map(|b| b.iter().map(|s| reach_from_origin(&s.bound, &s.local)).collect())
                .collect(),
            shapes: shapes
                .bodies
                .iter()
                .map(|b| vec![Isometry3::identity(); b.len()])
                .collect(),
            posed: vec![0; bodies],
            shape_moves: shapes.bodies.iter().map(|b| vec![f64::INFINITY; b.len()]).collect(),
            obstacles: vec![(Isometry3::identity(), Vector3::zeros(), Vector3::zeros()); obstacles],
            obstacle_moves: vec![f64::INFINITY; obstacles],
            warm: pairs.iter().map(|p| vec![Warm::NONE; combinations(p)]).collect(),
            floors: pairs.iter().map(|p| vec![f64::NEG_INFINITY; combinations(p)]).collect(),
        }
    }

    /// Starts a call at frame `f`: how far each body's shapes and each obstacle moved since
    /// the previous call (from the bodies' placements in the two frames), every obstacle's
    /// state. No shape is posed yet.
    pub(crate) fn start(&mut self, f: &Frame, obstacles: &[Obstacle]) {
        let known = self.placed;
        self.calls += 1;
        for (b, ((at, moves), reaches)) in self
            .bodies_at
            .iter_mut()
            .zip(&mut self.shape_moves)
            .zip(&self.reaches)
            .enumerate()
        {
            if moves.is_empty() {
                continue;
            }
            let now = (f.body_position[b], f.body_rotation[b]);
            let (translation, turn) = if known {
                body_moved(&at.0, &at.1, &now.0, &now.1)
            } else {
                (f64::INFINITY, f64::INFINITY)
            };
            *at = now;
            for (m, r) in moves.iter_mut().zip(reaches) {
                *m = translation + r * turn;
            }
        }
        for ((state, m), obstacle) in self.obstacles.iter_mut().zip(&mut self.obstacle_moves).zip(obstacles) {
            let (at, v, a) = obstacle.at(f.time);
            *m = if known {
                moved(&obstacle.bound, &state.0, &at)
            } else {
                f64::INFINITY
            };
            *state = (at, v, a);
        }
        self.placed = true;
    }

    /// Makes body `b`'s shapes' world poses from frame `f`, once per call.
    fn pose(&mut self, f: &Frame, shapes: &BodyShapes, b: usize) {
        if self.posed[b] == self.calls {
            return;
        }
        self.posed[b] = self.calls;
        let body = body_pose(f, b);
        for (at, shape) in self.shapes[b].iter_mut().zip(&shapes.bodies[b]) {
            *at = body * shape.local;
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
        // Each combination's floor less the two shapes' motion: a pair whose every combination
        // stays beyond reach costs no pose, no bound and no query.
        if !self.lower_floors(pair, p, reach) {
            return None;
        }
        self.pose(f, shapes, pair.body);
        if let Other::Link { body, .. } = &pair.other {
            self.pose(f, shapes, *body);
        }
        let Scratch {
            shapes: poses,
            obstacles: states,
            warm,
            floors,
            ..
        } = self;
        let (warm, floors) = (&mut warm[p], &mut floors[p]);
        let (link_shapes, link_at) = (&shapes.bodies[pair.body], &poses[pair.body]);
        let link = |i: usize| Placed::body(&link_shapes[pair.shapes[i]], &link_at[pair.shapes[i]]);
        let other = |j: usize| match &pair.other {
            Other::Obstacle(o) => Placed {
                shape: &obstacles[*o].shape,
                bound: &obstacles[*o].bound,
                convex: obstacles[*o].convex.as_ref(),
                at: &states[*o].0,
            },
            Other::Link { body, shapes: idx } => Placed::body(&shapes.bodies[*body][idx[j]], &poses[*body][idx[j]]),
        };
        let (na, nb) = (pair.shapes.len(), pair.other_shapes());
        // Combination k = i · nb + j: link shape i against the other side's shape j. Its lower
        // bound: its lowered floor, and, unless that is beyond reach already, the bounds' gap.
        let mut first: Option<(usize, f64)> = None;
        for (k, floor) in floors.iter_mut().enumerate() {
            if *floor <= reach {
                let (a, b) = (link(k / nb), other(k % nb));
                *floor = gap(a.bound, a.at, b.bound, b.at).max(*floor);
            }
            if *floor <= reach && first.is_none_or(|(_, best)| *floor < best) {
                first = Some((k, *floor));
            }
        }
        let (first, _) = first?;
        let mut nearest: Option<Witness> = None;
        for step in 0..na * nb {
            // The combination with the nearest bounds first, then the others in order.
            let k = match step {
                0 => first,
                s if s <= first => s - 1,
                s => s,
            };
            // The floor as the bounds left it: this combination is not raised before its query.
            if floors[k] > nearest.map_or(reach, |w| w.distance.min(reach)) {
                continue;
            }
            let (a, b) = (link(k / nb), other(k % nb));
            let w = match (a.convex, b.convex) {
                (Some(ca), Some(cb)) => closest_convex(ca, a.at, cb, b.at, reach + LOOKAHEAD, &mut warm[k]),
                _ => closest(&*a.shape.0, a.at, &*b.shape.0, b.at, reach + LOOKAHEAD),
            };
            let Some(w) = w else { continue };
            floors[k] = floors[k].max(w.distance - FLOOR_MARGIN);
            if w.distance <= reach && nearest.is_none_or(|n| w.distance < n.distance) {
                nearest = Some(w);
            }
        }
        nearest
    }

    /// Lowers each of pair `p`'s combination floors by how far its two shapes may have moved
    /// since the previous call; whether any is now within `reach`.
    fn lower_floors(&mut self, pair: &Pair, p: usize, reach: f64) -> bool {
        let nb = pair.other_shapes();
        let link_moves = &self.shape_moves[pair.body];
        let mut any = false;
        for (k, floor) in self.floors[p].iter_mut().enumerate() {
            let other = match &pair.other {
                Other::Obstacle(o) => self.obstacle_moves[*o],
                Other::Link { body, shapes: idx } => self.shape_moves[*body][idx[k % nb]],
            };
            *floor -= link_moves[pair.shapes[k / nb]] + other;
            any |= *floor <= reach;
        }
        any
    }

    /// Writes what the next call starts from: each combination's GJK start and floor, and the
    /// placements the bodies' and obstacles' motion is measured from.
    pub(crate) fn save(&self, w: &mut StateWriter) {
        for start in self.warm.iter().flatten() {
            for v in start.values() {
                w.f64(v);
            }
        }
        for &floor in self.floors.iter().flatten() {
            w.f64(floor);
        }
        w.u64(u64::from(self.placed));
        for (o, r) in &self.bodies_at {
            for v in o.iter().chain(r.iter().flatten()) {
                w.f64(*v);
            }
        }
        for at in self.obstacles.iter().map(|s| &s.0) {
            let (t, q) = (at.translation.vector, at.rotation.coords);
            for v in [t.x, t.y, t.z, q.x, q.y, q.z, q.w] {
                w.f64(v);
            }
        }
    }

    /// Reads what [`Scratch::save`] wrote, refusing numbers that are not a start, a floor or a
    /// pose.
    pub(crate) fn load(&mut self, r: &mut StateReader) -> Result<(), Option<String>> {
        for start in self.warm.iter_mut().flatten() {
            let mut v = [0.0; Warm::VALUES];
            for x in &mut v {
                *x = r.f64()?;
            }
            *start = Warm::from_values(&v).ok_or_else(|| Some("a GJK start out of range".to_string()))?;
        }
        for floor in self.floors.iter_mut().flatten() {
            *floor = r.f64()?;
            if floor.is_nan() || *floor == f64::INFINITY {
                return Err(Some(format!("a distance floor of {floor} m")));
            }
        }
        self.placed = match r.u64()? {
            0 => false,
            1 => true,
            n => return Err(Some(format!("a placed flag of {n}"))),
        };
        for (o, rot) in &mut self.bodies_at {
            for v in o.iter_mut().chain(rot.iter_mut().flatten()) {
                *v = r.f64()?;
                if !v.is_finite() {
                    return Err(Some("a body's placement that is not one".to_string()));
                }
            }
        }
        for at in self.obstacles.iter_mut().map(|s| &mut s.0) {
            let mut v = [0.0; 7];
            for x in &mut v {
                *x = r.f64()?;
            }
            let q = Quaternion::new(v[6], v[3], v[4], v[5]);
            if v.iter().any(|x| !x.is_finite()) || (q.norm() - 1.0).abs() > 1e-6 {
                return Err(Some("a shape's pose that is not one".to_string()));
            }
            *at = Isometry3::from_parts(Translation3::new(v[0], v[1], v[2]), UnitQuaternion::new_unchecked(q));
        }
        Ok(())
    }
}
