//! Cheap lower bounds on the distance between two shapes, for skipping the exact query: a
//! sphere around a bounded shape, a box's own faces, a half-space's plane.

use crate::convert::vec_from_parry;
use nalgebra::{Isometry3, Point3, Vector3};
use parry3d_f64::shape::Shape;

/// A shape's bound, in the shape's frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Bound {
    /// A bounded shape's sphere: centre (shape frame) and radius (m).
    Sphere(Vector3<f64>, f64),
    /// A box about the shape's origin with these half extents (m): the shape itself.
    Cuboid(Vector3<f64>),
    /// A half-space with this outward normal (shape frame): unbounded.
    HalfSpace(Vector3<f64>),
}

impl Bound {
    /// The bound of `shape`.
    pub fn of(shape: &dyn Shape) -> Bound {
        if let Some(h) = shape.as_halfspace() {
            Bound::HalfSpace(vec_from_parry(h.normal))
        } else if let Some(c) = shape.as_cuboid() {
            Bound::Cuboid(vec_from_parry(c.half_extents))
        } else {
            let s = shape.compute_local_bounding_sphere();
            Bound::Sphere(vec_from_parry(s.center()), s.radius())
        }
    }

    /// The bound's sphere, if it is bounded (a box's circumscribed one).
    pub(crate) fn sphere(&self) -> Option<(Vector3<f64>, f64)> {
        match self {
            Bound::Sphere(c, r) => Some((*c, *r)),
            Bound::Cuboid(h) => Some((Vector3::zeros(), h.norm())),
            Bound::HalfSpace(_) => None,
        }
    }
}

/// A lower bound on the distance (m) between two shapes with bounds `b1` at `p1` and `b2` at
/// `p2`: −∞ where the bounds cannot tell (two half-spaces).
pub fn gap(b1: &Bound, p1: &Isometry3<f64>, b2: &Bound, p2: &Isometry3<f64>) -> f64 {
    match (b1, b2) {
        (Bound::HalfSpace(_), Bound::HalfSpace(_)) => f64::NEG_INFINITY,
        (Bound::HalfSpace(n), other) => plane_gap(n, p1, other, p2),
        (other, Bound::HalfSpace(n)) => plane_gap(n, p2, other, p1),
        (Bound::Cuboid(h), other) => box_gap(h, p1, other, p2),
        (other, Bound::Cuboid(h)) => box_gap(h, p2, other, p1),
        (Bound::Sphere(c1, r1), Bound::Sphere(c2, r2)) => {
            ((p1 * Point3::from(*c1)) - (p2 * Point3::from(*c2))).norm() - r1 - r2
        }
    }
}

/// Whether two shapes may be closer than `reach` (m): `false` proves they are not.
pub fn may_reach(b1: &Bound, p1: &Isometry3<f64>, b2: &Bound, p2: &Isometry3<f64>, reach: f64) -> bool {
    gap(b1, p1, b2, p2) <= reach
}

/// The gap between the half-space of outward normal `n` at `ph` and the bounded `other` at `po`.
fn plane_gap(n: &Vector3<f64>, ph: &Isometry3<f64>, other: &Bound, po: &Isometry3<f64>) -> f64 {
    let normal = ph.rotation * n;
    let offset = |p: Point3<f64>| normal.dot(&(p - Point3::from(ph.translation.vector)));
    match other {
        // The box's corner deepest along −n.
        Bound::Cuboid(h) => {
            let local = po.rotation.inverse() * normal;
            offset(Point3::from(po.translation.vector)) - local.abs().dot(h)
        }
        Bound::Sphere(c, r) => offset(po * Point3::from(*c)) - r,
        Bound::HalfSpace(_) => f64::NEG_INFINITY,
    }
}

/// The gap between the box of half extents `h` at `pb` and `other` at `po` (bounded).
fn box_gap(h: &Vector3<f64>, pb: &Isometry3<f64>, other: &Bound, po: &Isometry3<f64>) -> f64 {
    let Some((c, r)) = other.sphere() else {
        return f64::NEG_INFINITY;
    };
    // The sphere's centre in the box's frame, and its distance to the box.
    let local = pb.inverse_transform_point(&(po * Point3::from(c))).coords;
    let outside = Vector3::new(
        (local.x.abs() - h.x).max(0.0),
        (local.y.abs() - h.y).max(0.0),
        (local.z.abs() - h.z).max(0.0),
    );
    outside.norm() - r
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::closest;
    use parry3d_f64::shape::{Ball, Cuboid, HalfSpace};

    /// Every bound is below the exact distance parry computes, over shapes placed around one
    /// another, and within a few centimetres of it somewhere (a bound that is always −∞ or
    /// always far below would pass the first check alone).
    #[test]
    fn a_gap_never_exceeds_the_distance() {
        let cuboid = Cuboid::new(parry3d_f64::math::Vector::new(0.1, 0.05, 0.2));
        let ball = Ball::new(0.07);
        let plane = HalfSpace::new(parry3d_f64::math::Vector::Z);
        let shapes: [&dyn Shape; 3] = [&cuboid, &ball, &plane];
        let mut tightest = f64::INFINITY;
        for k in 0..400 {
            let t = k as f64;
            let p1 = Isometry3::new(
                Vector3::new((0.37 * t).sin(), (0.23 * t).cos(), 0.3 + 0.5 * (0.11 * t).sin()),
                Vector3::new(0.3 * t, 0.7, -0.2 * t),
            );
            let p2 = Isometry3::new(Vector3::new(0.1, -0.2, 0.4), Vector3::new(0.1 * t, -0.4, 0.9));
            for (i, a) in shapes.iter().enumerate() {
                for (j, b) in shapes.iter().enumerate() {
                    if i == 2 && j == 2 {
                        continue;
                    }
                    let Some(w) = closest(*a, &p1, *b, &p2, 1e3) else {
                        continue;
                    };
                    let g = gap(&Bound::of(*a), &p1, &Bound::of(*b), &p2);
                    assert!(
                        g <= w.distance + 1e-12,
                        "pair {i}-{j} at {k}: gap {g} > distance {}",
                        w.distance
                    );
                    if w.distance > 0.0 {
                        tightest = tightest.min(w.distance - g);
                    }
                }
            }
        }
        assert!(tightest < 0.02, "no bound within 2 cm of its distance: {tightest}");
    }
}
