//! A pair's row from its witness: y = d_safe − d, with ẏ and ÿ = a·u + b through the Jacobians
//! of the witness points taken as material points for the instant.

use invar_geometry::Witness;
use invar_sdk::kinematics::{PointMotion, dot, point_motion};
use invar_sdk::{AbiRow, Frame, MAX_DOF};
use nalgebra::Vector3;

/// How the other side of a pair moves at its witness point.
pub(crate) enum Motion {
    /// An obstacle's velocity and acceleration (it does not depend on u).
    Given(Vector3<f64>, Vector3<f64>),
    /// A point of the arm's body `body`: its velocity and acceleration come from the joints.
    Body(usize),
}

/// Writes the row of a pair at `distance` `w` into `row` (whose degree, unit, γ and scale are
/// set, and whose `a` is zero): the link is chain body `body`, the other side moves as `other`.
pub(crate) fn write(
    row: &mut AbiRow,
    f: &Frame,
    d_safe: f64,
    w: &Witness,
    body: usize,
    other: Motion,
    prismatic: &[bool; MAX_DOF],
) {
    let normal: [f64; 3] = w.normal.into();
    let link = point_motion(f, body, &w.point1.into(), prismatic);
    let (v_o, acc_o) = match other {
        Motion::Given(v, a) => (v.into(), a.into()),
        Motion::Body(b) => {
            let o = point_motion(f, b, &w.point2.into(), prismatic);
            add_columns(row, &normal, &o, 1.0);
            (o.velocity, o.jdot_qdot)
        }
    };
    add_columns(row, &normal, &link, -1.0);
    let relative = |p: [f64; 3], o: [f64; 3]| [p[0] - o[0], p[1] - o[1], p[2] - o[2]];
    row.y = [d_safe - w.distance, -dot(&normal, &relative(link.velocity, v_o)), 0.0];
    row.b = -dot(&normal, &relative(link.jdot_qdot, acc_o));
}

/// Adds `sign` nᵀJ of the point `p` to the row's `a`, over the joints that move it.
fn add_columns(row: &mut AbiRow, n: &[f64; 3], p: &PointMotion, sign: f64) {
    for (a, c) in row.a.iter_mut().zip(&p.columns).take(p.moving) {
        *a += sign * dot(n, c);
    }
}
