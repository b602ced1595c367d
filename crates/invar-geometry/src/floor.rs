//! A lower bound on the distance between two shapes that follows them as they move, so that
//! a pair known to be far apart need not be queried again until it may have come near: the
//! last measured distance less how far each shape may have moved since ([`crate::moved`]).

use crate::{BodyShape, Bound, Obstacle, moved};
use nalgebra::Isometry3;
use parry3d_f64::shape::Shape;

/// A shape where it is now: its parry shape, its bound and its pose.
pub struct Placed<'a> {
    /// The shape.
    pub shape: &'a dyn Shape,
    /// Its bounding sphere (or half-space).
    pub bound: &'a Bound,
    /// Its pose in the world.
    pub at: Isometry3<f64>,
}

impl Placed<'_> {
    /// A body's shape `s` with the body at `body`.
    pub fn of<'a>(s: &'a BodyShape, body: &Isometry3<f64>) -> Placed<'a> {
        Placed {
            shape: &*s.shape.0,
            bound: &s.bound,
            at: body * s.local,
        }
    }

    /// Obstacle `o` where it is at time `t`.
    pub fn obstacle(o: &Obstacle, t: f64) -> Placed<'_> {
        Placed {
            shape: &*o.shape.0,
            bound: &o.bound,
            at: o.at(t).0,
        }
    }
}

/// A pair of shapes' last measured distance and the poses it was measured at: the distance
/// now is at least that less how far each shape may have moved since (a signed distance
/// between convex shapes changes by no more than their points move), less [`FLOOR_MARGIN`].
///
/// ```
/// use invar_geometry::{Bound, Floor, Placed};
/// use invar_geometry::parry::shape::Ball;
/// use nalgebra::{Isometry3, Vector3};
/// let (ball, bound) = (Ball::new(0.1), Bound::Sphere(Vector3::zeros(), 0.1));
/// let at = |x: f64| Placed { shape: &ball, bound: &bound, at: Isometry3::translation(x, 0.0, 0.0) };
/// let mut floor = Floor::none();
/// assert_eq!(floor.bound(&at(0.0), &at(1.0)), f64::NEG_INFINITY);
/// floor.renew(0.8, &at(0.0), &at(1.0));
/// // The second ball came 0.3 m nearer: the distance is at least 0.5 m.
/// assert!((floor.bound(&at(0.0), &at(0.7)) - 0.5).abs() < 1e-8);
/// ```
#[derive(Debug, Clone, Copy)]
pub struct Floor {
    /// The last distance measured (m); −∞ before the first query.
    distance: f64,
    /// The first shape's pose then.
    first: Isometry3<f64>,
    /// The second shape's pose then.
    second: Isometry3<f64>,
}

/// Taken off every [`Floor`] (m): far above the queries' rounding, far below any figure
/// reported, so that a query skipped by a floor could not have come out below it.
pub const FLOOR_MARGIN: f64 = 1e-9;

impl Floor {
    /// Not measured yet: no bound.
    pub fn none() -> Floor {
        Floor {
            distance: f64::NEG_INFINITY,
            first: Isometry3::identity(),
            second: Isometry3::identity(),
        }
    }

    /// A lower bound on the distance between `a` and `b` where they are now (−∞ before the
    /// first [`Floor::renew`]).
    pub fn bound(&self, a: &Placed, b: &Placed) -> f64 {
        if self.distance == f64::NEG_INFINITY {
            return f64::NEG_INFINITY;
        }
        self.distance - moved(a.bound, &self.first, &a.at) - moved(b.bound, &self.second, &b.at) - FLOOR_MARGIN
    }

    /// Records `distance`, just measured between `a` and `b` where they are now.
    pub fn renew(&mut self, distance: f64, a: &Placed, b: &Placed) {
        *self = Floor {
            distance,
            first: a.at,
            second: b.at,
        };
    }
}
