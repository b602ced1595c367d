//! How far a shape may have moved between two poses, or a body's shapes between two of its
//! placements: the most any distance to it can have changed, so that a distance known at the
//! first pose bounds the distance at the second from below without a query.

use crate::bound::Bound;
use nalgebra::{Isometry3, Point3, UnitQuaternion};

/// How far from its body's origin a shape of bound `bound` at pose `local` in the body's frame
/// reaches (m): its bounding sphere's farthest point; infinite for a half-space.
pub fn reach_from_origin(bound: &Bound, local: &Isometry3<f64>) -> f64 {
    match bound.sphere() {
        Some((centre, radius)) => (local * Point3::from(centre)).coords.norm() + radius,
        None => f64::INFINITY,
    }
}

/// Added to a body's turn in [`body_moved`]: room for rotation matrices off orthonormality
/// (a frame's come from forward kinematics, off by about 1e-15).
const TURN_MARGIN: f64 = 1e-9;

/// How a body moved between two placements given as a frame gives them (origin, rotation matrix
/// row by row): the origin's displacement (m) and a bound on ‖R₁ − R₀‖₂, so that a point of the
/// body within `r` of its origin moved at most `translation + r · turn`. For rotations,
/// R₁ − R₀ = R₀(R₀ᵀR₁ − I) has singular values 2 sin(θ/2) twice and 0, so its spectral norm is
/// its Frobenius norm over √2; computed from the entries' differences (no 1 − cos to lose
/// digits), plus a margin of 1e-9 for matrices that are rotations only to rounding.
///
/// ```
/// use invar_geometry::body_moved;
/// let (o0, o1) = ([0.0; 3], [0.3, 0.4, 0.0]);
/// let r0 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
/// let (c, s) = (0.1f64.cos(), 0.1f64.sin());
/// let r1 = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]];
/// let (translation, turn) = body_moved(&o0, &r0, &o1, &r1);
/// assert!((translation - 0.5).abs() < 1e-12);
/// // A turn by 0.1 rad moves a point at 1 m by 2 sin(0.05) ≈ 0.09996 m.
/// assert!(turn >= 2.0 * 0.05f64.sin() && turn < 2.0 * 0.05f64.sin() + 2e-9);
/// ```
#[inline]
pub fn body_moved(o0: &[f64; 3], r0: &[[f64; 3]; 3], o1: &[f64; 3], r1: &[[f64; 3]; 3]) -> (f64, f64) {
    let mut t = 0.0;
    let mut f = 0.0;
    for i in 0..3 {
        let d = o1[i] - o0[i];
        t += d * d;
        for j in 0..3 {
            let e = r1[i][j] - r0[i][j];
            f += e * e;
        }
    }
    (t.sqrt(), f.sqrt() * core::f64::consts::FRAC_1_SQRT_2 + TURN_MARGIN)
}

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
