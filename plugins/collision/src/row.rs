//! A pair's row from its witness: y = d_safe − d, with ẏ and ÿ = a·u + b through the Jacobians
//! of the witness points taken as material points for the instant.

use invar_geometry::Witness;
use invar_sdk::kinematics::{point_jacobian, point_jdot_qdot};
use invar_sdk::{AbiRow, Frame, MAX_DOF};
use nalgebra::Vector3;

/// How the other side of a pair moves at its witness point.
pub(crate) enum Motion {
    /// An obstacle's velocity and acceleration (it does not depend on u).
    Given(Vector3<f64>, Vector3<f64>),
    /// A point of the arm's body `body`: its velocity and acceleration come from the joints.
    Body(usize),
}

/// The velocity (J q̇), Jacobian columns and J̇q̇ of `p` fixed to `body`.
fn point(
    f: &Frame,
    body: usize,
    p: &Vector3<f64>,
    prismatic: &[bool; MAX_DOF],
) -> (Vector3<f64>, [Vector3<f64>; MAX_DOF], Vector3<f64>) {
    let p: [f64; 3] = (*p).into();
    let j = point_jacobian(f, body, &p, prismatic);
    let cols: [Vector3<f64>; MAX_DOF] = std::array::from_fn(|k| Vector3::new(j[0][k], j[1][k], j[2][k]));
    let n = (f.dof as usize).min(MAX_DOF);
    let v = (0..n).map(|k| cols[k] * f.qd[k]).sum();
    (v, cols, Vector3::from(point_jdot_qdot(f, body, &p, prismatic)))
}

/// Writes the row of a pair at `distance` `w` into `row` (whose degree, unit, γ and scale are
/// set): the link is chain body `body`, the other side moves as `other`.
pub(crate) fn write(
    row: &mut AbiRow,
    f: &Frame,
    d_safe: f64,
    w: &Witness,
    body: usize,
    other: Motion,
    prismatic: &[bool; MAX_DOF],
) {
    let n = (f.dof as usize).min(MAX_DOF);
    let (v_p, cols, acc_p) = point(f, body, &w.point1, prismatic);
    let (v_o, acc_o) = match other {
        Motion::Given(v, a) => (v, a),
        Motion::Body(b) => {
            let (v, cols_o, acc) = point(f, b, &w.point2, prismatic);
            for k in 0..n {
                row.a[k] += w.normal.dot(&cols_o[k]);
            }
            (v, acc)
        }
    };
    for k in 0..n {
        row.a[k] -= w.normal.dot(&cols[k]);
    }
    row.y = [d_safe - w.distance, -w.normal.dot(&(v_p - v_o)), 0.0];
    row.b = -w.normal.dot(&(acc_p - acc_o));
}
