//! How far a shape may have moved between two poses: the most any distance to it can have
//! changed, so that a distance known at the first pose bounds the distance at the second from
//! below without a query.

use crate::bound::Bound;
use nalgebra::{Isometry3, Point3, UnitQuaternion};

/// An upper bound (m) on how far any point of a shape with bound `bound` moved from pose
/// `from` to pose `to`: its bounding sphere's centre's displacement plus the radius times
/// ‖R₁ − R₀‖ (2 sin(θ/2) for a turn by θ). A half-space that turned is unbounded (infinite);
/// one that only translated moved by its translation.
///
/// ```
/// use invar_geometry::{Bound, moved};
/// use nalgebra::{Isometry3, Vector3};
/// let ball = Bound::Sphere(Vector3::zeros(), 0.1);
/// let from = Isometry3::translation(0.0, 0.0, 0.0);
/// let to = Isometry3::translation(0.3, 0.4, 0.0);
/// assert!((moved(&ball, &from, &to) - 0.5).abs() < 1e-12);
/// ```
#[inline]
pub fn moved(bound: &Bound, from: &Isometry3<f64>, to: &Isometry3<f64>) -> f64 {
    let turn = chord(&from.rotation, &to.rotation);
    match bound.sphere() {
        Some((centre, radius)) => {
            let c = Point3::from(centre);
            (to * c - from * c).norm() + if turn == 0.0 { 0.0 } else { radius * turn }
        }
        None if turn == 0.0 => (to.translation.vector - from.translation.vector).norm(),
        None => f64::INFINITY,
    }
}

/// ‖R₁ − R₀‖₂ = 2 sin(θ/2), θ the angle of R₀ᵀR₁, from the quaternions' difference (accurate for
/// small turns, where 1 − cos loses the digits).
fn chord(q0: &UnitQuaternion<f64>, q1: &UnitQuaternion<f64>) -> f64 {
    let (a, b) = (q0.coords, q1.coords);
    // q and −q are the same turn: take the nearer.
    let d = if a.dot(&b) >= 0.0 { b - a } else { b + a };
    // |Δq|² / 2 = 1 − cos(θ/2); sin(θ/2) = √((1 − c)(1 + c)).
    let one_minus_cos = 0.5 * d.norm_squared();
    2.0 * (one_minus_cos * (2.0 - one_minus_cos)).max(0.0).sqrt()
}
