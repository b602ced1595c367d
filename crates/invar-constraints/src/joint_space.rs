//! Rows on the tool point as rows on the joints (feature `plugin`): for q̈ = u and ẍ = J q̈ + J̇q̇,
//! a row with y⁽ʳ⁾ = aₓᵀẍ + bₓ has y⁽ʳ⁾ = (Jᵀaₓ)ᵀq̈ + aₓᵀJ̇q̇ + bₓ. A position row h(x) keeps its
//! exact sampled prediction: its Hessian in q is Jᵀ∇²h J + Σₖ ∂ₖh ∂²xₖ/∂q∂q, to second order in
//! the step (the kinematics are not quadratic in q).

use invar_sdk::kinematics::point_curvature;
use invar_sdk::{Frame, MAX_DOF, fields};
use invar_supervisor::{DoubleIntegratorTerms, MAX_INPUTS, Row};

/// The point a tool-point set constrains and its velocity: the supervised state's first three
/// entries (the tool, or a reference), or on the joints the tool itself.
pub fn supervised_point(f: &Frame, on_joints: bool) -> ([f64; 3], [f64; 3]) {
    if on_joints {
        (f.tool_position, f.tool_velocity)
    } else {
        (
            [f.state_position[0], f.state_position[1], f.state_position[2]],
            [f.state_velocity[0], f.state_velocity[1], f.state_velocity[2]],
        )
    }
}

/// The fields a tool-point set reads: the supervised state, and on the joints the tool's
/// kinematics too.
pub fn point_reads(on_joints: bool) -> u64 {
    if on_joints {
        fields::STATE | fields::ROBOT
    } else {
        fields::STATE
    }
}

/// `row`, a row on the tool point's Cartesian double integrator at the frame's tool state, as
/// a row on the joints' double integrator (the frame's `q̇` as its velocity).
pub fn tool_row_on_joints(row: &Row, f: &Frame, prismatic: &[bool; MAX_DOF]) -> Row {
    let n = (f.dof as usize).min(MAX_INPUTS);
    let w = [row.a[0], row.a[1], row.a[2]];
    let mut out = *row;
    out.a = [0.0; MAX_INPUTS];
    for j in 0..n {
        out.a[j] = (0..3).map(|r| w[r] * f.jacobian[r][j]).sum();
    }
    out.b = row.b + (0..3).map(|r| w[r] * f.jdot_qdot[r]).sum::<f64>();
    if let Some(di) = &row.double_integrator {
        let mut h = point_curvature(f, n, &f.tool_position, &w, prismatic);
        for i in 0..n {
            for j in 0..n {
                let mut s = 0.0;
                for r in 0..3 {
                    for c in 0..3 {
                        s += f.jacobian[r][i] * di.hessian[r][c] * f.jacobian[c][j];
                    }
                }
                h[i][j] += s;
            }
        }
        let mut velocity = [0.0; MAX_INPUTS];
        velocity[..n].copy_from_slice(&f.qd[..n]);
        out.double_integrator = Some(DoubleIntegratorTerms { velocity, hessian: h });
    }
    out
}
