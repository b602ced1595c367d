//! Kinematics of any point of any body from the frame's per-link data (joint axes and origins),
//! for rows on the joints (`supervised = "joints"`): a point's Jacobian, J̇q̇, and the curvature
//! Σₖ wₖ ∂²pₖ/∂q∂q that a Cartesian row h(p) needs for its Hessian in q.
//!
//! Body `b` is moved by joints `0 … b − 1` (body 0 is the base). For a revolute joint k with
//! world axis zₖ through oₖ, column k of a point's Jacobian is zₖ × (p − oₖ); for a prismatic
//! one it is zₖ. The second derivatives follow from ∂Jⱼ/∂qᵢ = zᵢ × Jⱼ (i ≤ j, i revolute) and
//! zⱼ × Jᵢ (i > j, j revolute), zero otherwise. Nothing here allocates.

use crate::{Frame, MAX_DOF, MAX_INPUTS};

/// Joints that move body `body` (clamped to the frame's `dof`).
fn moving(frame: &Frame, body: usize) -> usize {
    body.min(frame.dof as usize).min(MAX_DOF)
}

/// a × b.
pub fn cross(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// a · b.
pub fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Joint k's Jacobian column for the world point `p` (as 3-vectors, one per joint).
fn columns(frame: &Frame, body: usize, p: &[f64; 3], prismatic: &[bool; MAX_DOF]) -> [[f64; 3]; MAX_DOF] {
    let mut out = [[0.0; 3]; MAX_DOF];
    for k in 0..moving(frame, body) {
        let z = &frame.joint_axis[k];
        out[k] = if prismatic[k] {
            *z
        } else {
            let o = &frame.joint_origin[k];
            cross(z, &[p[0] - o[0], p[1] - o[1], p[2] - o[2]])
        };
    }
    out
}

/// Which joints are prismatic, from the creation info ([`crate::CreateInfo::joint_prismatic`]).
pub fn prismatic_joints(info: &crate::CreateInfo) -> [bool; MAX_DOF] {
    std::array::from_fn(|k| info.joint_prismatic[k] == 1)
}

/// The linear Jacobian of the world point `p` fixed to body `body` (3 × dof used; joints that
/// do not move the body have zero columns).
pub fn point_jacobian(frame: &Frame, body: usize, p: &[f64; 3], prismatic: &[bool; MAX_DOF]) -> [[f64; MAX_DOF]; 3] {
    let cols = columns(frame, body, p, prismatic);
    let mut out = [[0.0; MAX_DOF]; 3];
    for (k, c) in cols.iter().enumerate() {
        for r in 0..3 {
            out[r][k] = c[r];
        }
    }
    out
}

/// A point fixed to a body, to first order in the joints: what a distance row needs of it.
#[derive(Debug, Clone, Copy)]
pub struct PointMotion {
    /// The joints that move it: `columns[..moving]` are in use, the rest are zero.
    pub moving: usize,
    /// Its Jacobian's columns, one per joint.
    pub columns: [[f64; 3]; MAX_DOF],
    /// Its velocity J q̇.
    pub velocity: [f64; 3],
    /// J̇q̇: its acceleration at q̈ = 0.
    pub jdot_qdot: [f64; 3],
}

/// The Jacobian, velocity and J̇q̇ of the world point `p` fixed to body `body`, its columns
/// computed once for all three.
#[inline]
pub fn point_motion(frame: &Frame, body: usize, p: &[f64; 3], prismatic: &[bool; MAX_DOF]) -> PointMotion {
    let n = moving(frame, body);
    let cols = columns(frame, body, p, prismatic);
    let qd = &frame.qd;
    let mut velocity = [0.0; 3];
    for (c, q) in cols.iter().zip(qd).take(n) {
        for r in 0..3 {
            velocity[r] += c[r] * q;
        }
    }
    // Σⱼ q̇ⱼ (ωⱼ × Jⱼ + zⱼ × Σ_{i>j} q̇ᵢ Jᵢ), with ωⱼ = Σ_{i≤j, revolute} q̇ᵢ zᵢ.
    let mut omega = [0.0; 3];
    let mut later = velocity;
    let mut out = [0.0; 3];
    for j in 0..n {
        let z = &frame.joint_axis[j];
        let cj = &cols[j];
        for r in 0..3 {
            later[r] -= qd[j] * cj[r];
        }
        if !prismatic[j] {
            for r in 0..3 {
                omega[r] += qd[j] * z[r];
            }
        }
        let a = cross(&omega, cj);
        let b = if prismatic[j] { [0.0; 3] } else { cross(z, &later) };
        for r in 0..3 {
            out[r] += qd[j] * (a[r] + b[r]);
        }
    }
    PointMotion {
        moving: n,
        columns: cols,
        velocity,
        jdot_qdot: out,
    }
}

/// J̇ₚq̇ of the world point `p` fixed to body `body`: its acceleration at q̈ = 0.
pub fn point_jdot_qdot(frame: &Frame, body: usize, p: &[f64; 3], prismatic: &[bool; MAX_DOF]) -> [f64; 3] {
    point_motion(frame, body, p, prismatic).jdot_qdot
}

/// The curvature Σₖ wₖ ∂²pₖ/∂qᵢ∂qⱼ of wᵀp(q) for the world point `p` fixed to body `body`
/// (dof × dof used, symmetric). For a row y = h(p(q)) with w = ∇h, the row's Hessian in q is
/// Jᵀ∇²h J plus this.
pub fn point_curvature(
    frame: &Frame,
    body: usize,
    p: &[f64; 3],
    w: &[f64; 3],
    prismatic: &[bool; MAX_DOF],
) -> [[f64; MAX_INPUTS]; MAX_INPUTS] {
    let n = moving(frame, body).min(MAX_INPUTS);
    let cols = columns(frame, body, p, prismatic);
    let mut out = [[0.0; MAX_INPUTS]; MAX_INPUTS];
    for i in 0..n {
        if prismatic[i] {
            continue;
        }
        let zi = &frame.joint_axis[i];
        for j in i..n {
            // ∂Jⱼ/∂qᵢ = zᵢ × Jⱼ for revolute i ≤ j (and the same by symmetry for ∂Jᵢ/∂qⱼ).
            let v = dot(w, &cross(zi, &cols[j]));
            out[i][j] = v;
            out[j][i] = v;
        }
    }
    out
}

/// For an axis row y = −dᵀa(q), with `a` a world unit vector fixed to body `body` (e.g. a
/// tool axis) and `d` a fixed world direction: the gradient ∂y/∂qⱼ = −dᵀ(zⱼ × a) and the
/// Hessian ∂²y/∂qᵢ∂qⱼ = −dᵀ(zᵢ × (zⱼ × a)) for i ≤ j (revolute joints; a prismatic joint does
/// not turn the axis), both exact.
pub fn axis_gradient_hessian(
    frame: &Frame,
    body: usize,
    a: &[f64; 3],
    d: &[f64; 3],
    prismatic: &[bool; MAX_DOF],
) -> ([f64; MAX_INPUTS], [[f64; MAX_INPUTS]; MAX_INPUTS]) {
    let n = moving(frame, body).min(MAX_INPUTS);
    let mut grad = [0.0; MAX_INPUTS];
    let mut hess = [[0.0; MAX_INPUTS]; MAX_INPUTS];
    let mut za = [[0.0; 3]; MAX_INPUTS];
    for j in 0..n {
        if !prismatic[j] {
            za[j] = cross(&frame.joint_axis[j], a);
            grad[j] = -dot(d, &za[j]);
        }
    }
    for i in 0..n {
        if prismatic[i] {
            continue;
        }
        for j in i..n {
            if prismatic[j] {
                continue;
            }
            let v = -dot(d, &cross(&frame.joint_axis[i], &za[j]));
            hess[i][j] = v;
            hess[j][i] = v;
        }
    }
    (grad, hess)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A planar 3R arm in the x–z plane (axes along y), links of 0.3 m, as a frame.
    fn arm(q: [f64; 3], qd: [f64; 3]) -> Frame {
        let mut f = Frame::new(3, 3, crate::Supervised::Joints, 1e-3);
        let mut angle = 0.0;
        let mut o = [0.0, 0.0, 0.0];
        for k in 0..3 {
            f.q[k] = q[k];
            f.qd[k] = qd[k];
            f.joint_axis[k] = [0.0, 1.0, 0.0];
            f.joint_origin[k] = o;
            angle += q[k];
            // Rotation about +y takes x to (cos, 0, −sin).
            o = [o[0] + 0.3 * angle.cos(), 0.0, o[2] - 0.3 * angle.sin()];
        }
        f.tool_position = o;
        f
    }

    fn tip(q: [f64; 3]) -> [f64; 3] {
        arm(q, [0.0; 3]).tool_position
    }

    #[test]
    fn jacobian_jdot_and_curvature_match_finite_differences() {
        let prismatic = [false; MAX_DOF];
        let (q, qd) = ([0.3, -0.7, 1.1], [0.5, -1.2, 0.8]);
        let f = arm(q, qd);
        let p = f.tool_position;
        let j = point_jacobian(&f, 3, &p, &prismatic);
        let h = 1e-6;
        for k in 0..3 {
            let (mut qp, mut qm) = (q, q);
            qp[k] += h;
            qm[k] -= h;
            let (a, b) = (tip(qp), tip(qm));
            for r in 0..3 {
                assert!((j[r][k] - (a[r] - b[r]) / (2.0 * h)).abs() < 1e-8, "J[{r}][{k}]");
            }
        }
        // J̇q̇ = d²p/dt² along q(t) = q + q̇ t.
        let at = |t: f64| tip(std::array::from_fn(|k| q[k] + qd[k] * t));
        let (a, b, c) = (at(h * 100.0), at(0.0), at(-h * 100.0));
        let jdq = point_jdot_qdot(&f, 3, &p, &prismatic);
        for r in 0..3 {
            let fd = (a[r] - 2.0 * b[r] + c[r]) / (h * h * 1e4);
            assert!((jdq[r] - fd).abs() < 1e-5, "J̇q̇[{r}]: {} vs {fd}", jdq[r]);
        }
        // q̇ᵀ (Σ wₖ ∂²pₖ) q̇ = wᵀ J̇q̇.
        let w = [0.3, -0.5, 0.8];
        let c = point_curvature(&f, 3, &p, &w, &prismatic);
        let quad: f64 = (0..3)
            .map(|i| (0..3).map(|k| qd[i] * c[i][k] * qd[k]).sum::<f64>())
            .sum();
        assert!((quad - dot(&w, &jdq)).abs() < 1e-12, "{quad} vs {}", dot(&w, &jdq));
    }

    #[test]
    fn axis_gradient_and_hessian_match_finite_differences() {
        // The last body's x axis turns about y by s = Σq: a = (cos s, 0, −sin s).
        let axis = |q: [f64; 3]| {
            let s: f64 = q.iter().sum();
            [s.cos(), 0.0, -s.sin()]
        };
        let d = [0.6, 0.0, -0.8];
        let y = |q: [f64; 3]| -dot(&d, &axis(q));
        let q = [0.3, -0.7, 1.1];
        let f = arm(q, [0.0; 3]);
        let (g, h) = axis_gradient_hessian(&f, 3, &axis(q), &d, &[false; MAX_DOF]);
        let e = 1e-4;
        for i in 0..3 {
            let (mut qp, mut qm) = (q, q);
            qp[i] += e;
            qm[i] -= e;
            assert!((g[i] - (y(qp) - y(qm)) / (2.0 * e)).abs() < 1e-8, "gradient {i}");
            for j in 0..3 {
                let shift = |di: f64, dj: f64| {
                    let mut x = q;
                    x[i] += di;
                    x[j] += dj;
                    y(x)
                };
                let fd = (shift(e, e) - shift(e, -e) - shift(-e, e) + shift(-e, -e)) / (4.0 * e * e);
                assert!((h[i][j] - fd).abs() < 1e-6, "hessian {i} {j}: {} vs {fd}", h[i][j]);
            }
        }
    }
}
