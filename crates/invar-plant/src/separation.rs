//! Whether any of the robot's moving links can touch an obstacle in the next step: rapier's
//! narrow phase makes a contact only between shapes nearer than its prediction distance, so
//! while every link shape is farther than that from every obstacle, the step has no contact
//! constraint and the multibody's own step is the pipeline's. Each pair of a link shape and an
//! obstacle keeps a [`Floor`] and is queried (parry's `distance`) only when its floor and its
//! bounds' gap do not already show it to be out of reach; and while nothing has moved further
//! than the pairs' room beyond their reach at the last check, no pair is looked at.

use invar_geometry::parry::query;
use invar_geometry::{
    BodyShape, BodyShapes, Bound, Floor, Obstacle, Placed, gap, moved, pose_to_parry, reach_from_origin,
};
use invar_robot::MAX_DOF;
use nalgebra::{Isometry3, Vector3};

/// Added to rapier's prediction distance (m) for a pair's contact reach: far above the
/// queries' rounding (a distance computed by parry's GJK here and by rapier's contact
/// manifolds there), far below the distances a supervised arm keeps.
pub(crate) const REACH_MARGIN: f64 = 1e-4;

/// How much farther than its contact reach every pair must be for a direct step (m): room for
/// the step after it, so that the pipeline step that follows direct ones finds every pair
/// still out of reach wherever a shape moves less than this in one step (see
/// `Plant::sync_colliders`).
pub(crate) const LOOKAHEAD: f64 = 5e-3;

/// The moving links' shapes, the obstacles, and a [`Floor`] per pair of them.
pub(crate) struct Separation {
    /// Per shape, its chain body (a moving one) and the shape.
    shapes: Vec<(usize, BodyShape)>,
    /// Per chain body with shapes in [`Separation::shapes`]: the body, and a sphere about its
    /// origin holding all its shapes.
    spans: Vec<(usize, Bound)>,
    obstacles: Vec<Obstacle>,
    /// The obstacles' poses at the time asked (kept, so that asking allocates nothing).
    placed: Vec<Isometry3<f64>>,
    /// `floors[s * obstacles.len() + o]`: shape s against obstacle o.
    floors: Vec<Floor>,
    /// The last check that went through every pair: a lower bound on every pair's distance
    /// then (m; −∞ when that check found a pair within reach), and where the bodies and the
    /// obstacles were.
    checked: f64,
    checked_bodies: [Isometry3<f64>; MAX_DOF + 1],
    checked_obstacles: Vec<Isometry3<f64>>,
}

impl Separation {
    /// The shapes of the bodies for which `moving(b)` holds, against every obstacle.
    pub(crate) fn new(bodies: &BodyShapes, moving: impl Fn(usize) -> bool, obstacles: &[Obstacle]) -> Separation {
        let shapes: Vec<(usize, BodyShape)> = bodies
            .bodies
            .iter()
            .enumerate()
            .filter(|(b, _)| moving(*b))
            .flat_map(|(b, shapes)| shapes.iter().map(move |s| (b, s.clone())))
            .collect();
        let mut spans: Vec<(usize, Bound)> = Vec::new();
        for (b, s) in &shapes {
            let r = reach_from_origin(&s.bound, &s.local);
            match spans.iter_mut().find(|(c, _)| c == b) {
                Some((_, Bound::Sphere(_, radius))) => *radius = radius.max(r),
                _ => spans.push((*b, Bound::Sphere(Vector3::zeros(), r))),
            }
        }
        Separation {
            floors: vec![Floor::none(); shapes.len() * obstacles.len()],
            spans,
            shapes,
            obstacles: obstacles.to_vec(),
            placed: vec![Isometry3::identity(); obstacles.len()],
            checked: f64::NEG_INFINITY,
            checked_bodies: [Isometry3::identity(); MAX_DOF + 1],
            checked_obstacles: vec![Isometry3::identity(); obstacles.len()],
        }
    }

    /// Whether every moving shape is at least `reach` (m) from every obstacle with chain body
    /// b at `poses[b]` and the obstacles where they are at time `t`. A pair that cannot be
    /// shown that far apart (nearer, or a pair of shapes parry cannot measure) answers `false`.
    /// While the bodies and the obstacles have moved less since the last check through every
    /// pair than every pair's distance then exceeded `reach`, no pair is looked at.
    pub(crate) fn apart(&mut self, reach: f64, t: f64, poses: &[Isometry3<f64>; MAX_DOF + 1]) -> bool {
        for (at, o) in self.placed.iter_mut().zip(&self.obstacles) {
            *at = o.at(t).0;
        }
        if self.checked > f64::NEG_INFINITY {
            let bodies = (self.spans.iter())
                .map(|(b, span)| moved(span, &self.checked_bodies[*b], &poses[*b]))
                .fold(0.0, f64::max);
            let obstacles = (self.obstacles.iter().zip(&self.checked_obstacles).zip(&self.placed))
                .map(|((o, then), now)| moved(&o.bound, then, now))
                .fold(0.0, f64::max);
            if self.checked - bodies - obstacles >= reach {
                return true;
            }
        }
        self.checked = self.check(reach, poses);
        self.checked_bodies = *poses;
        self.checked_obstacles.copy_from_slice(&self.placed);
        self.checked >= reach
    }

    /// Every pair at the obstacles' `placed` poses: a lower bound on the smallest distance
    /// (m), −∞ as soon as a pair is found within `reach`.
    fn check(&mut self, reach: f64, poses: &[Isometry3<f64>; MAX_DOF + 1]) -> f64 {
        let m = self.obstacles.len();
        let mut least = f64::INFINITY;
        for (s, (b, shape)) in self.shapes.iter().enumerate() {
            let link = Placed::of(shape, &poses[*b]);
            for (o, (obstacle, at)) in self.obstacles.iter().zip(&self.placed).enumerate() {
                let other = Placed {
                    shape: &*obstacle.shape.0,
                    bound: &obstacle.bound,
                    at: *at,
                };
                let floor = &mut self.floors[s * m + o];
                let mut bound = gap(link.bound, &link.at, other.bound, &other.at);
                if bound < reach {
                    bound = bound.max(floor.bound(&link, &other));
                }
                if bound < reach {
                    let Ok(query::ShapeDistance { distance, .. }) = query::distance(
                        &pose_to_parry(&link.at),
                        link.shape,
                        &pose_to_parry(&other.at),
                        other.shape,
                    ) else {
                        return f64::NEG_INFINITY;
                    };
                    floor.renew(distance, &link, &other);
                    if distance < reach {
                        return f64::NEG_INFINITY;
                    }
                    bound = distance;
                }
                least = least.min(bound);
            }
        }
        least
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use invar_geometry::World;
    use invar_robot::{ChainSpec, Robot};

    /// Along a motion of the Panda that sweeps its hand over and into a box, past a ball and
    /// above the table, `apart` answers what querying every pair with parry at every step
    /// answers, though it looks at the pairs at only some of the steps.
    #[test]
    fn apart_is_every_pair_queried_at_every_step() {
        let robot = Robot::from_urdf_file(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../robots/example-robot-data/robots/panda_description/urdf/panda.urdf"
        ))
        .unwrap();
        let chain = robot
            .chain(&ChainSpec {
                tool: Some("panda_hand".into()),
                ..ChainSpec::default()
            })
            .unwrap();
        let shapes = BodyShapes::new(&robot, &chain).unwrap();
        // The obstacles of `scenes/panda_obstacles.toml`, the ball's path lowered to the hand's.
        let path = std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../scenes/panda_obstacles.toml"
        ));
        let mut obstacles = World::from_scene(&std::fs::read_to_string(path).unwrap(), path)
            .unwrap()
            .obstacles;
        let ball = obstacles.iter_mut().find(|o| o.name == "ball").unwrap();
        ball.pose.translation.vector = Vector3::new(0.42, -0.90, 0.50);
        let mut separation = Separation::new(&shapes, |b| b > 0, &obstacles);
        let (ready, low) = (
            [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785],
            [0.0, 0.35, 0.0, -1.75, 0.0, 2.1, 0.785],
        );
        let reach = 0.0201 + LOOKAHEAD;
        let (steps, dt) = (8000, 0.0005);
        let (mut near, mut looked) = (0, 0);
        for step in 0..steps {
            let t = step as f64 * dt;
            // Down to below the box's top and back, twice, with a turn of the base.
            let s = 0.5 - 0.5 * (std::f64::consts::PI * t / 2.0).cos();
            let mut q: Vec<f64> = (0..7).map(|k| ready[k] + s * (low[k] - ready[k])).collect();
            q[0] = 0.4 * (0.7 * t).sin();
            let mut poses = [Isometry3::identity(); MAX_DOF + 1];
            chain.body_poses(&robot, &q, &mut poses);
            let least = (shapes.bodies.iter().enumerate().skip(1))
                .flat_map(|(b, list)| list.iter().map(move |s| (b, s)))
                .flat_map(|(b, s)| obstacles.iter().map(move |o| (b, s, o)))
                .map(|(b, s, o)| {
                    let (link, other) = (Placed::of(s, &poses[b]), Placed::obstacle(o, t));
                    query::distance(
                        &pose_to_parry(&link.at),
                        link.shape,
                        &pose_to_parry(&other.at),
                        other.shape,
                    )
                    .unwrap()
                    .distance
                })
                .fold(f64::INFINITY, f64::min);
            let before = separation.checked_bodies;
            let apart = separation.apart(reach, t, &poses);
            looked += usize::from(separation.checked_bodies != before);
            near += usize::from(least < reach);
            if (least - reach).abs() > 1e-9 {
                assert_eq!(apart, least >= reach, "step {step}: nearest pair {least} m");
            }
        }
        eprintln!("{near} of {steps} steps within reach; every pair looked at in {looked}");
        assert!(near > steps / 10 && near < steps * 9 / 10, "{near}");
        assert!(looked < steps - near, "{looked}");
    }
}
