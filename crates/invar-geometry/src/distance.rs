//! The distance between two convex shapes and its witness points (parry's `contact` query,
//! which also answers for penetrating shapes: a negative distance).

use crate::convert::{pose_to_parry, vec_from_parry};
use nalgebra::{Isometry3, Vector3};
use parry3d_f64::query;
use parry3d_f64::shape::Shape;

/// The closest points of two shapes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Witness {
    /// Signed distance (m): negative when they penetrate.
    pub distance: f64,
    /// The closest point on the first shape (world).
    pub point1: Vector3<f64>,
    /// The closest point on the second shape (world).
    pub point2: Vector3<f64>,
    /// Unit normal from the second shape toward the first: d grows when the first moves along
    /// it.
    pub normal: Vector3<f64>,
}

/// The witness of shapes `s1` at `p1` and `s2` at `p2`, if they are closer than `max_distance`
/// (m); `None` beyond it, or for a pair parry does not support.
pub fn closest(
    s1: &dyn Shape,
    p1: &Isometry3<f64>,
    s2: &dyn Shape,
    p2: &Isometry3<f64>,
    max_distance: f64,
) -> Option<Witness> {
    // parry 0.31's contact of a support map with a half-space *second* uses the wrong relative
    // pose (the distance comes out with the half-space's offset reversed); with the half-space
    // first it is right, so ask in that order and swap back (`tests/geometry/halfspace.rs`).
    if s2.as_halfspace().is_some() && s1.as_halfspace().is_none() {
        return closest(s2, p2, s1, p1, max_distance).map(|w| Witness {
            distance: w.distance,
            point1: w.point2,
            point2: w.point1,
            normal: -w.normal,
        });
    }
    let c = query::contact(&pose_to_parry(p1), s1, &pose_to_parry(p2), s2, max_distance).ok()??;
    Some(Witness {
        distance: c.dist,
        point1: vec_from_parry(c.point1),
        point2: vec_from_parry(c.point2),
        normal: -vec_from_parry(c.normal1),
    })
}
