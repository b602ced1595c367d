//! Rows on the tool point as rows on the joints (feature `plugin`): for q̈ = u and ẍ = J q̈ + J̇q̇,
//! a row with y⁽ʳ⁾ = aₓᵀẍ + bₓ has y⁽ʳ⁾ = (Jᵀaₓ)ᵀq̈ + aₓᵀJ̇q̇ + bₓ. A position row h(x) keeps its
//! exact sampled prediction: its Hessian in q is Jᵀ∇²h J + Σₖ ∂ₖh ∂²xₖ/∂q∂q, to second order in
//! the step (the kinematics are not quadratic in q).
//!
//! [`ToolOnJoints`] holds what every row of a tick shares (the tool's Jacobian columns, J̇q̇, the
//! joint axes), computed once; mapping a row then costs O(n) for its gain and drift and one pass
//! over the n × n Hessian it writes (3 products per entry, 3 more when ∇²h ≠ 0), not the O(9n²)
//! of a Hessian built as Jᵀ∇²h J with the curvature rebuilt per row.

use invar_sdk::kinematics::{cross, dot};
use invar_sdk::{AbiRow, Frame, MAX_DOF, fields};
use invar_supervisor::{MAX_INPUTS, Row};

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

/// The tool point's kinematics on the joints at one frame, shared by every row a set maps in
/// that tick.
#[derive(Debug, Clone, Copy)]
pub struct ToolOnJoints {
    /// Joints used (the frame's dof, at most the supervisor's inputs).
    n: usize,
    /// Column j of the tool's Jacobian, as a 3-vector.
    columns: [[f64; 3]; MAX_INPUTS],
    /// J̇q̇ at the tool.
    jdot_qdot: [f64; 3],
    /// Joint i's world axis, zero for a prismatic joint (it does not turn the columns).
    turning_axes: [[f64; 3]; MAX_INPUTS],
}

impl ToolOnJoints {
    /// The tool's kinematics at frame `f`: its Jacobian (the frame's own, which the host computes
    /// from the model) and J̇q̇, the joint axes for the curvature.
    pub fn new(f: &Frame, prismatic: &[bool; MAX_DOF]) -> ToolOnJoints {
        let n = (f.dof as usize).min(MAX_INPUTS).min(MAX_DOF);
        let mut columns = [[0.0; 3]; MAX_INPUTS];
        let mut turning_axes = [[0.0; 3]; MAX_INPUTS];
        for j in 0..n {
            columns[j] = [f.jacobian[0][j], f.jacobian[1][j], f.jacobian[2][j]];
            if !prismatic[j] {
                turning_axes[j] = f.joint_axis[j];
            }
        }
        ToolOnJoints {
            n,
            columns,
            jdot_qdot: [f.jdot_qdot[0], f.jdot_qdot[1], f.jdot_qdot[2]],
            turning_axes,
        }
    }

    /// Writes `row`, a row on the tool point's Cartesian double integrator at the frame's tool
    /// state, into `out` as a row on the joints' double integrator, for a supervisor of `inputs`
    /// inputs (as [`invar_supervisor::abi::row_into_abi`] would write the mapped row; `unit` and
    /// `scale` are left for the caller).
    pub fn write_row(&self, row: &Row, out: &mut AbiRow, inputs: usize) {
        let w = [row.a[0], row.a[1], row.a[2]];
        out.y = row.y;
        out.degree = u32::from(row.degree);
        out.gamma = row.gamma;
        self.write_gain(&w, row.b, out);
        let Some(di) = &row.double_integrator else {
            out.has_hessian = 0;
            return;
        };
        // ∇²h J, when h is curved in x (a plane's rows skip the product).
        let curved = di.hessian[..3].iter().any(|r| r[..3].iter().any(|&e| e != 0.0));
        let hj = curved.then(|| {
            let mut hj = [[0.0; 3]; MAX_INPUTS];
            for j in 0..self.n {
                for r in 0..3 {
                    hj[j][r] = (0..3).map(|c| di.hessian[r][c] * self.columns[j][c]).sum();
                }
            }
            hj
        });
        self.write_hessian(&w, hj.as_ref(), out, inputs);
    }

    /// Writes the plane row nᵀx − d ≤ 0 at the tool (`y` its value nᵀx − d, `velocity` the
    /// tool's, braking `gamma`) into `out` as a row on the joints' double integrator: the
    /// same bits as [`ToolOnJoints::write_row`] of the plane's Cartesian row
    /// ([`Row::set_plane`]), without building that row.
    pub fn write_plane(
        &self,
        normal: &[f64; 3],
        y: f64,
        velocity: &[f64; 3],
        gamma: f64,
        out: &mut AbiRow,
        inputs: usize,
    ) {
        out.y = [y, dot(normal, velocity), 0.0];
        out.degree = 2;
        out.gamma = gamma;
        self.write_gain(normal, 0.0, out);
        self.write_hessian(normal, None, out, inputs);
    }

    /// a = Jᵀw and b = b_x + wᵀJ̇q̇ of a row whose Cartesian gradient is `w`.
    #[inline(always)]
    fn write_gain(&self, w: &[f64; 3], b: f64, out: &mut AbiRow) {
        out.a = [0.0; invar_sdk::abi::MAX_INPUTS];
        for j in 0..self.n {
            out.a[j] = dot(w, &self.columns[j]);
        }
        out.b = b + dot(w, &self.jdot_qdot);
    }

    /// The Hessian in q of a row whose Cartesian gradient is `w`, with ∇²h J (`hj`) when h is
    /// curved in x, to the width a reader's copy takes (`AbiRow::hessian_width`), not the
    /// capacity, each row a loop of known length.
    #[inline(always)]
    fn write_hessian(&self, w: &[f64; 3], hj: Option<&[[f64; 3]; MAX_INPUTS]>, out: &mut AbiRow, inputs: usize) {
        out.has_hessian = 1;
        let k = inputs.min(self.n);
        let terms = HessianTerms {
            axes: &self.turning_axes,
            columns: &self.columns,
            hj,
        };
        match AbiRow::hessian_width(k) {
            4 => terms.write::<4>(w, out, k),
            8 => terms.write::<8>(w, out, k),
            _ => terms.write::<MAX_INPUTS>(w, out, k),
        }
    }
}

/// What a mapped row's Hessian in q is made of: zᵢ · (Jⱼ × w), plus Jᵢ · (∇²h Jⱼ) when h is
/// curved in x.
struct HessianTerms<'a> {
    axes: &'a [[f64; 3]; MAX_INPUTS],
    columns: &'a [[f64; 3]; MAX_INPUTS],
    hj: Option<&'a [[f64; 3]; MAX_INPUTS]>,
}

impl HessianTerms<'_> {
    /// Rows 0..k of `out`'s Hessian over a width of `W` ≥ k: zeros first (rows of known length,
    /// plain stores), then the symmetric k × k block, each entry computed once (j ≥ i).
    #[inline(always)]
    fn write<const W: usize>(&self, w: &[f64; 3], out: &mut AbiRow, k: usize) {
        // Curvature: wᵀ ∂Jⱼ/∂qᵢ = wᵀ(zᵢ × Jⱼ) = zᵢ · (Jⱼ × w) for i ≤ j (zᵢ = 0 for a prismatic
        // i). Held over the width W, not the capacity: a few stores, no `memset` per row.
        let mut turned = [[0.0; 3]; W];
        for (t, c) in turned.iter_mut().zip(self.columns).take(k) {
            *t = cross(c, w);
        }
        for h in &mut out.hessian[..k] {
            let h: &mut [f64; W] = (&mut h[..W]).try_into().expect("W ≤ MAX_INPUTS");
            *h = [0.0; W];
        }
        for i in 0..k {
            let zi = &self.axes[i];
            for j in i..k {
                let mut v = dot(zi, &turned[j]);
                if let Some(hj) = self.hj {
                    v += dot(&self.columns[i], &hj[j]);
                }
                out.hessian[i][j] = v;
                out.hessian[j][i] = v;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Unit, Vector3};

    /// A spatial arm: joint k turns about local axis `AXES[k]` (slides along it for a prismatic
    /// joint) at `OFFSETS[k]` from the previous joint; the tool is `TOOL` beyond the last.
    const AXES: [[f64; 3]; 5] = [
        [0.0, 0.0, 1.0],
        [0.0, 1.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 0.6, 0.8],
        [0.0, 1.0, 0.0],
    ];
    const OFFSETS: [[f64; 3]; 5] = [
        [0.0, 0.0, 0.3],
        [0.1, 0.0, 0.2],
        [0.0, 0.25, 0.0],
        [0.2, 0.0, 0.1],
        [0.0, 0.1, 0.15],
    ];
    const TOOL: [f64; 3] = [0.05, 0.0, 0.12];
    const PRISMATIC: [bool; 5] = [false, false, true, false, false];

    /// The joints' world axes and origins and the tool point at q.
    fn kinematics(q: &[f64; 5]) -> ([[f64; 3]; 5], [[f64; 3]; 5], Vector3<f64>) {
        let (mut r, mut p) = (Rotation3::identity(), Vector3::zeros());
        let (mut axes, mut origins) = ([[0.0; 3]; 5], [[0.0; 3]; 5]);
        for k in 0..5 {
            p += r * Vector3::from(OFFSETS[k]);
            let axis = Unit::new_normalize(Vector3::from(AXES[k]));
            axes[k] = (r * axis.into_inner()).into();
            origins[k] = p.into();
            if PRISMATIC[k] {
                p += r * axis.into_inner() * q[k];
            } else {
                r *= Rotation3::from_axis_angle(&axis, q[k]);
            }
        }
        (axes, origins, p + r * Vector3::from(TOOL))
    }

    /// The frame at q, q̇ with the tool's Jacobian and J̇q̇ by central differences (not by the
    /// formulas `ToolOnJoints` uses).
    fn frame(q: &[f64; 5], qd: &[f64; 5]) -> Frame {
        let mut f = Frame::new(5, 5, invar_sdk::Supervised::Joints, 1e-3);
        let (axes, origins, p) = kinematics(q);
        f.q[..5].copy_from_slice(q);
        f.qd[..5].copy_from_slice(qd);
        f.joint_axis[..5].copy_from_slice(&axes);
        f.joint_origin[..5].copy_from_slice(&origins);
        f.tool_position = p.into();
        let e = 1e-6;
        let jac = |q: &[f64; 5]| -> [Vector3<f64>; 5] {
            std::array::from_fn(|k| {
                let (mut a, mut b) = (*q, *q);
                a[k] += e;
                b[k] -= e;
                (kinematics(&a).2 - kinematics(&b).2) / (2.0 * e)
            })
        };
        let j = jac(q);
        for k in 0..5 {
            for r in 0..3 {
                f.jacobian[r][k] = j[k][r];
            }
        }
        // J̇q̇ = d/ds J(q + s q̇) q̇ at s = 0.
        let (mut a, mut b) = (*q, *q);
        for k in 0..5 {
            a[k] += e * qd[k];
            b[k] -= e * qd[k];
        }
        let (ja, jb) = (jac(&a), jac(&b));
        let jdqd: Vector3<f64> = (0..5).map(|k| (ja[k] - jb[k]) * qd[k] / (2.0 * e)).sum();
        f.jdot_qdot[..3].copy_from_slice(jdqd.as_slice());
        f
    }

    /// h(p) = |p − c|² − r² and its row on the tool's double integrator.
    fn sphere_row(p: &Vector3<f64>, v: &Vector3<f64>) -> Row {
        let c = Vector3::new(0.1, 0.2, 0.5);
        let d = p - c;
        let mut hessian = [[0.0; MAX_INPUTS]; MAX_INPUTS];
        for (i, row) in hessian.iter_mut().take(3).enumerate() {
            row[i] = 2.0;
        }
        Row::position(
            d.norm_squared() - 0.04,
            &(2.0 * d).as_slice()[..3],
            &hessian,
            v.as_slice(),
            -10.0,
        )
    }

    fn h_of_q(q: &[f64; 5]) -> f64 {
        let p = kinematics(q).2;
        (p - Vector3::new(0.1, 0.2, 0.5)).norm_squared() - 0.04
    }

    /// `out`'s gradient and Hessian against central differences of `h` itself at `q`.
    fn assert_gradient_and_hessian(out: &AbiRow, q: &[f64; 5], h: impl Fn(&[f64; 5]) -> f64) {
        let e = 1e-4;
        for i in 0..5 {
            let (mut a, mut b) = (*q, *q);
            a[i] += e;
            b[i] -= e;
            let grad = (h(&a) - h(&b)) / (2.0 * e);
            assert!((out.a[i] - grad).abs() < 1e-6, "∂h/∂q{i}: {} against {grad}", out.a[i]);
            for j in 0..5 {
                let at = |si: f64, sj: f64| {
                    let mut x = *q;
                    x[i] += si * e;
                    x[j] += sj * e;
                    h(&x)
                };
                let hess = (at(1.0, 1.0) - at(1.0, -1.0) - at(-1.0, 1.0) + at(-1.0, -1.0)) / (4.0 * e * e);
                assert!(
                    (out.hessian[i][j] - hess).abs() < 1e-5,
                    "∂²h/∂q{i}∂q{j}: {} against {hess}",
                    out.hessian[i][j]
                );
            }
        }
    }

    #[test]
    fn a_mapped_row_has_the_gradient_hessian_and_drift_of_h_of_q() {
        let (q, qd) = ([0.4, -0.6, 0.07, 1.1, -0.3], [0.5, -0.8, 0.2, 0.9, -1.3]);
        let f = frame(&q, &qd);
        let p = Vector3::from(f.tool_position);
        let v: Vector3<f64> = (0..5)
            .map(|k| Vector3::new(f.jacobian[0][k], f.jacobian[1][k], f.jacobian[2][k]) * qd[k])
            .sum();
        let row = sphere_row(&p, &v);
        let mut out = AbiRow::EMPTY;
        ToolOnJoints::new(&f, &std::array::from_fn(|k| k < 5 && PRISMATIC[k])).write_row(&row, &mut out, 5);
        assert_eq!(out.has_hessian, 1);
        // The gradient and Hessian of h(q) by central differences of h itself.
        assert_gradient_and_hessian(&out, &q, h_of_q);
        // At q̈ = 0, ÿ = d²/ds² h(q + s q̇) = q̇ᵀ H_q q̇ (J̇q̇ is the second derivative of x along that
        // line): the drift b must equal it.
        let qhq: f64 = (0..5)
            .flat_map(|i| (0..5).map(move |j| (i, j)))
            .map(|(i, j)| qd[i] * out.hessian[i][j] * qd[j])
            .sum();
        assert!((out.b - qhq).abs() < 1e-5, "b {} against q̇ᵀHq̇ {qhq}", out.b);
    }

    #[test]
    fn a_mapped_plane_has_the_value_rate_gradient_hessian_and_drift_of_h_of_q() {
        let (q, qd) = ([-0.2, 0.9, -0.04, 0.3, 1.2], [-0.7, 0.4, 0.3, -1.1, 0.6]);
        let f = frame(&q, &qd);
        let v: Vector3<f64> = (0..5)
            .map(|k| Vector3::new(f.jacobian[0][k], f.jacobian[1][k], f.jacobian[2][k]) * qd[k])
            .sum();
        let n = Vector3::new(0.3, -0.5, 0.8).normalize();
        let h = |q: &[f64; 5]| n.dot(&kinematics(q).2) - 0.4;
        let mut out = AbiRow::EMPTY;
        let tool = ToolOnJoints::new(&f, &std::array::from_fn(|k| k < 5 && PRISMATIC[k]));
        tool.write_plane(&n.into(), h(&q), &v.into(), -7.0, &mut out, 5);
        assert_eq!((out.degree, out.has_hessian, out.gamma), (2, 1, -7.0));
        assert_eq!(out.y[0], h(&q));
        // ẏ = d/ds h(q + s q̇) at s = 0, by central differences.
        let e = 1e-4;
        let along = |s: f64| h(&std::array::from_fn(|k| q[k] + s * qd[k]));
        let rate = (along(e) - along(-e)) / (2.0 * e);
        assert!((out.y[1] - rate).abs() < 1e-7, "ẏ {} against {rate}", out.y[1]);
        assert_gradient_and_hessian(&out, &q, h);
        // A plane is linear in x: ÿ at q̈ = 0 is d²/ds² h(q + s q̇).
        let curvature = (along(e) - 2.0 * along(0.0) + along(-e)) / (e * e);
        assert!((out.b - curvature).abs() < 1e-4, "b {} against {curvature}", out.b);
    }
}
