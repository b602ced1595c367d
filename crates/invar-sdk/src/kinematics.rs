//! Kinematics of any point of any body from the frame's per-link data (joint axes and origins),
//! for rows on the joints (`supervised = "joints"`): a point's Jacobian, J̇q̇, and the curvature
//! Σₖ wₖ ∂²pₖ/∂q∂q that a Cartesian row h(p) needs for its Hessian in q.
//!
//! Body `b` is moved by joints `0 … b − 1` (body 0 is the base). For a revolute joint k with
//! world axis zₖ through oₖ, column k of a point's Jacobian is zₖ × (p − oₖ); for a prismatic
//! one it is zₖ. The second derivatives follow from ∂Jⱼ/∂qᵢ = zᵢ × Jⱼ (i ≤ j, i revolute) and
//! zⱼ × Jᵢ (i > j, j revolute), zero otherwise. Nothing here allocates.

use crate::{Frame, MAX_BODIES, MAX_DOF, MAX_INPUTS};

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

/// Joint k's Jacobian column for the world point `p`: zₖ × (p − oₖ), or zₖ if prismatic.
#[inline]
fn column(frame: &Frame, k: usize, p: &[f64; 3], prismatic: &[bool; MAX_DOF]) -> [f64; 3] {
    let z = &frame.joint_axis[k];
    if prismatic[k] {
        *z
    } else {
        let o = &frame.joint_origin[k];
        cross(z, &[p[0] - o[0], p[1] - o[1], p[2] - o[2]])
    }
}

/// The Jacobian columns for the world point `p` fixed to body `body` (one per joint; zero for
/// joints that do not move it).
fn columns(frame: &Frame, body: usize, p: &[f64; 3], prismatic: &[bool; MAX_DOF]) -> [[f64; 3]; MAX_DOF] {
    let mut out = [[0.0; 3]; MAX_DOF];
    for (k, c) in out.iter_mut().enumerate().take(moving(frame, body)) {
        *c = column(frame, k, p, prismatic);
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

/// A point fixed to a body, moving with the chain: its velocity and J̇q̇.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointRates {
    /// Its velocity J q̇.
    pub velocity: [f64; 3],
    /// J̇q̇: its acceleration at q̈ = 0.
    pub jdot_qdot: [f64; 3],
}

/// The chain's motion at one frame, per body b (moved by joints 0 … b − 1): its angular
/// velocity ω, the term c with v(p) = ω × p + c for every world point p fixed to it, and their
/// rates at q̈ = 0, from one pass over the joints. A point's velocity and J̇q̇ then cost a few
/// cross products: a(p) = ω̇ × p + ω × v(p) + ċ.
///
/// With joint k's world axis zₖ through oₖ, both fixed to body k: ω and c gain q̇ₖ zₖ and
/// q̇ₖ (oₖ × zₖ) across a revolute joint, c gains q̇ₖ zₖ across a prismatic one; żₖ = ωₖ × zₖ and
/// ȯₖ = ωₖ × oₖ + cₖ give the rates.
#[derive(Debug, Clone, Copy)]
pub struct ChainMotion {
    /// Per body, ω.
    omega: [[f64; 3]; MAX_BODIES],
    /// Per body, c.
    offset: [[f64; 3]; MAX_BODIES],
    /// Per body, ω̇ at q̈ = 0.
    omega_rate: [[f64; 3]; MAX_BODIES],
    /// Per body, ċ at q̈ = 0.
    offset_rate: [[f64; 3]; MAX_BODIES],
    /// Per joint, oₖ × zₖ (revolute) or zero (prismatic).
    moment: [[f64; 3]; MAX_DOF],
    /// Per joint, whether it is prismatic.
    prismatic: [bool; MAX_DOF],
}

/// a + s b.
fn add_scaled(a: &[f64; 3], s: f64, b: &[f64; 3]) -> [f64; 3] {
    [a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2]]
}

/// a + b.
fn add(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    add_scaled(a, 1.0, b)
}

impl ChainMotion {
    /// The motion of `frame`'s chain (its joint axes, origins and q̇).
    pub fn new(frame: &Frame, prismatic: &[bool; MAX_DOF]) -> ChainMotion {
        let mut m = ChainMotion {
            omega: [[0.0; 3]; MAX_BODIES],
            offset: [[0.0; 3]; MAX_BODIES],
            omega_rate: [[0.0; 3]; MAX_BODIES],
            offset_rate: [[0.0; 3]; MAX_BODIES],
            moment: [[0.0; 3]; MAX_DOF],
            prismatic: *prismatic,
        };
        let n = (frame.dof as usize).min(MAX_DOF);
        for k in 0..n {
            let (z, o, q) = (&frame.joint_axis[k], &frame.joint_origin[k], frame.qd[k]);
            let (w, c) = (m.omega[k], m.offset[k]);
            let z_rate = cross(&w, z);
            if prismatic[k] {
                m.omega[k + 1] = w;
                m.omega_rate[k + 1] = m.omega_rate[k];
                m.offset[k + 1] = add_scaled(&c, q, z);
                m.offset_rate[k + 1] = add_scaled(&m.offset_rate[k], q, &z_rate);
            } else {
                let o_rate = add(&cross(&w, o), &c);
                m.omega[k + 1] = add_scaled(&w, q, z);
                m.omega_rate[k + 1] = add_scaled(&m.omega_rate[k], q, &z_rate);
                m.moment[k] = cross(o, z);
                m.offset[k + 1] = add_scaled(&c, q, &m.moment[k]);
                let rate = add(&cross(&o_rate, z), &cross(o, &z_rate));
                m.offset_rate[k + 1] = add_scaled(&m.offset_rate[k], q, &rate);
            }
        }
        m
    }

    /// The velocity and J̇q̇ of the world point `p` fixed to body `body` of `frame` (the frame
    /// this motion is of).
    #[inline]
    pub fn point(&self, frame: &Frame, body: usize, p: &[f64; 3]) -> PointRates {
        let b = moving(frame, body);
        let velocity = add(&cross(&self.omega[b], p), &self.offset[b]);
        let jdot_qdot = add(
            &add(&cross(&self.omega_rate[b], p), &cross(&self.omega[b], &velocity)),
            &self.offset_rate[b],
        );
        PointRates { velocity, jdot_qdot }
    }

    /// Adds `s` nᵀJ of the world point `p` fixed to body `body` to `a` (one entry per joint
    /// that moves the body; the rest are left): the row a distance along the unit `n` gets
    /// from `p`, without storing J. For a revolute joint nᵀ(zₖ × (p − oₖ)) = zₖ · (p × n) +
    /// n · (oₖ × zₖ), two dot products with p × n formed once.
    pub fn add_projected_jacobian(
        &self,
        frame: &Frame,
        body: usize,
        p: &[f64; 3],
        n: &[f64; 3],
        s: f64,
        a: &mut [f64],
    ) {
        let m = cross(p, n);
        for (k, a) in a.iter_mut().enumerate().take(moving(frame, body)) {
            let z = &frame.joint_axis[k];
            let along = if self.prismatic[k] {
                dot(z, n)
            } else {
                dot(z, &m) + dot(n, &self.moment[k])
            };
            *a += s * along;
        }
    }
}

/// J̇ₚq̇ of the world point `p` fixed to body `body`: its acceleration at q̈ = 0.
/// (For many points of one frame, make one [`ChainMotion`] and ask it.)
pub fn point_jdot_qdot(frame: &Frame, body: usize, p: &[f64; 3], prismatic: &[bool; MAX_DOF]) -> [f64; 3] {
    ChainMotion::new(frame, prismatic).point(frame, body, p).jdot_qdot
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

    /// R v for a rotation by `angle` about the unit `axis` (Rodrigues).
    fn turn(axis: &[f64; 3], angle: f64, v: &[f64; 3]) -> [f64; 3] {
        let (c, s) = (angle.cos(), angle.sin());
        let k = cross(axis, v);
        let d = dot(axis, v) * (1.0 - c);
        std::array::from_fn(|r| v[r] * c + k[r] * s + axis[r] * d)
    }

    /// A spatial chain of four joints (the third prismatic): joint k turns about, or slides
    /// along, `AXES[k]` of its parent link; each link then reaches out by `REACH[k]`. Returns
    /// the frame and the world point at (0.02, 0.03, 0.05) of body `body`'s link.
    fn spatial(q: [f64; 4], qd: [f64; 4], body: usize) -> (Frame, [f64; 3]) {
        const AXES: [[f64; 3]; 4] = [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [0.6, 0.0, 0.8], [1.0, 0.0, 0.0]];
        const REACH: [[f64; 3]; 4] = [[0.0, 0.0, 0.3], [0.25, 0.0, 0.1], [0.0, 0.2, 0.0], [0.1, 0.05, 0.0]];
        let mut f = Frame::new(4, 4, crate::Supervised::Joints, 1e-3);
        // The link's frame as its three axes in world coordinates.
        let mut frame = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let to_world = |fr: &[[f64; 3]; 3], v: &[f64; 3]| -> [f64; 3] {
            std::array::from_fn(|r| fr[0][r] * v[0] + fr[1][r] * v[1] + fr[2][r] * v[2])
        };
        let mut pos = [0.0, 0.0, 0.1];
        let mut point = add(&pos, &to_world(&frame, &[0.02, 0.03, 0.05]));
        for k in 0..4 {
            let z = to_world(&frame, &AXES[k]);
            (f.joint_axis[k], f.joint_origin[k], f.q[k], f.qd[k]) = (z, pos, q[k], qd[k]);
            if k == 2 {
                pos = add_scaled(&pos, q[k], &z);
            } else {
                frame = frame.map(|e| turn(&z, q[k], &e));
            }
            pos = add(&pos, &to_world(&frame, &REACH[k]));
            if k + 1 == body {
                point = add(&pos, &to_world(&frame, &[0.02, 0.03, 0.05]));
            }
        }
        (f, point)
    }

    #[test]
    fn a_spatial_chain_s_point_motion_matches_finite_differences() {
        let mut prismatic = [false; MAX_DOF];
        prismatic[2] = true;
        let (q, qd) = ([0.4, -0.9, 0.15, 1.3], [0.7, -1.1, 0.4, 1.6]);
        for body in 1..=4 {
            let (f, p) = spatial(q, qd, body);
            let motion = ChainMotion::new(&f, &prismatic);
            let m = motion.point(&f, body, &p);
            let n = [0.48, -0.6, 0.64];
            let mut projected = [0.5; 6];
            motion.add_projected_jacobian(&f, body, &p, &n, -2.0, &mut projected);
            assert!(
                projected[body..].iter().all(|&x| x == 0.5),
                "joints that do not move the body: {projected:?}"
            );
            let at = |t: f64| spatial(std::array::from_fn(|k| q[k] + qd[k] * t), qd, body).1;
            let h = 1e-4;
            let (a, b, c) = (at(h), at(0.0), at(-h));
            for r in 0..3 {
                let v = (a[r] - c[r]) / (2.0 * h);
                let acc = (a[r] - 2.0 * b[r] + c[r]) / (h * h);
                assert!(
                    (m.velocity[r] - v).abs() < 1e-7,
                    "body {body}: v[{r}] {} vs {v}",
                    m.velocity[r]
                );
                assert!(
                    (m.jdot_qdot[r] - acc).abs() < 1e-5,
                    "body {body}: J̇q̇[{r}] {} vs {acc}",
                    m.jdot_qdot[r]
                );
            }
            for k in 0..4 {
                let moved = |d: f64| {
                    let mut qk = q;
                    qk[k] += d;
                    spatial(qk, qd, body).1
                };
                let (plus, minus) = (moved(1e-6), moved(-1e-6));
                let column: [f64; 3] = std::array::from_fn(|r| (plus[r] - minus[r]) / 2e-6);
                if k < body {
                    let want = 0.5 - 2.0 * dot(&n, &column);
                    assert!(
                        (projected[k] - want).abs() < 1e-8,
                        "body {body}: −2 nᵀJ[{k}] {} vs {want}",
                        projected[k]
                    );
                } else {
                    assert!(dot(&column, &column) < 1e-16, "joint {k} moves body {body}");
                }
            }
        }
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
