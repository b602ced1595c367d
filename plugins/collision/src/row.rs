//! A pair's row from its witness: y = d_safe − d, with ẏ and ÿ = a·u + b through the Jacobians
//! of the witness points taken as material points for the instant.

use invar_geometry::Witness;
use invar_sdk::kinematics::{ChainMotion, PointRates, dot};
use invar_sdk::{AbiRow, Frame};
use nalgebra::Vector3;

/// How the other side of a pair moves at its witness point.
pub(crate) enum Motion {
    /// An obstacle's velocity and acceleration (it does not depend on u).
    Given(Vector3<f64>, Vector3<f64>),
    /// A point of the arm's body `body`: its velocity and acceleration come from the joints.
    Body(usize),
}

/// Writes the row of a pair at `distance` `w` into `row` (whose degree, unit, γ and scale are
/// set, and whose `a` is zero): the link is chain body `body`, the other side moves as `other`;
/// `motion` is the chain's at `f`.
pub(crate) fn write(
    row: &mut AbiRow,
    f: &Frame,
    motion: &ChainMotion,
    d_safe: f64,
    w: &Witness,
    body: usize,
    other: Motion,
) {
    let normal: [f64; 3] = w.normal.into();
    let (p, n) = (w.point1.into(), row.a.len());
    let link = motion.point(f, body, &p);
    motion.add_projected_jacobian(f, body, &p, &normal, -1.0, &mut row.a[..n]);
    let other = match other {
        Motion::Given(v, a) => PointRates {
            velocity: v.into(),
            jdot_qdot: a.into(),
        },
        Motion::Body(b) => {
            let p = w.point2.into();
            motion.add_projected_jacobian(f, b, &p, &normal, 1.0, &mut row.a[..n]);
            motion.point(f, b, &p)
        }
    };
    let relative = |p: [f64; 3], o: [f64; 3]| [p[0] - o[0], p[1] - o[1], p[2] - o[2]];
    row.y = [
        d_safe - w.distance,
        -dot(&normal, &relative(link.velocity, other.velocity)),
        0.0,
    ];
    row.b = -dot(&normal, &relative(link.jdot_qdot, other.jdot_qdot));
}
