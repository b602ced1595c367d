//! Resolved acceleration control (paper eq. 15–17, 23): a commanded tool acceleration ẍ_c becomes
//! joint torques τ = M(q) q̈_c + n(q, q̇) [+ D q̇] [− Jᵀ f̂], saturated per joint.
//!
//! q̈_c solves J q̈_c = ẍ_c − J̇q̇: by LU for a well-conditioned square J, by damped least squares
//! near a singularity (and for non-square J), where the result is flagged.

use crate::{Dynamics, MAX_DOF, Model};
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

/// Settings of the resolved acceleration controller.
#[derive(Debug, Clone, PartialEq)]
pub struct RacOptions {
    /// Per-joint torque saturation (N·m); `inf` for none.
    pub torque_limits: [f64; MAX_DOF],
    /// Smallest singular value of J (m/rad) below which damping starts and `singular` is set.
    pub singular_threshold: f64,
    /// Damping factor λ reached at σ_min = 0 (m/rad).
    pub max_damping: f64,
    /// Add the model's viscous joint damping D q̇ to the torque.
    pub compensate_damping: bool,
    /// For redundant chains: joint-velocity damping gain in the null space of J (1/s).
    pub null_space_damping: f64,
}

impl Default for RacOptions {
    fn default() -> Self {
        RacOptions {
            torque_limits: [f64::INFINITY; MAX_DOF],
            singular_threshold: 0.02,
            max_damping: 0.05,
            compensate_damping: true,
            null_space_damping: 10.0,
        }
    }
}

/// What [`resolve`] produced for one tick. Entries beyond the model's joints are never written
/// (zero from `Default`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RacOutput {
    /// Saturated joint torques (N·m).
    pub tau: [f64; MAX_DOF],
    /// Torques before saturation.
    pub tau_unsaturated: [f64; MAX_DOF],
    /// Commanded joint accelerations q̈_c.
    pub qdd: [f64; MAX_DOF],
    /// At least one joint hit its torque limit.
    pub saturated: bool,
    /// J was near singular and damped least squares was used.
    pub singular: bool,
    /// Smallest singular value of J (m/rad).
    pub sigma_min: f64,
}

/// Computes saturated joint torques for the commanded tool acceleration `xdd` at the state
/// evaluated in `dynamics`. `force` is the measured tool force to compensate (eq. 23: the
/// operator's force acts on the arm as Jᵀ f, so −Jᵀ f̂ is added); `qd` is the joint velocity.
pub fn resolve(
    model: &Model,
    dynamics: &Dynamics,
    qd: &[f64],
    xdd: &Vector3<f64>,
    force: Option<&Vector3<f64>>,
    options: &RacOptions,
    out: &mut RacOutput,
) {
    let n = model.dof();
    let j = &dynamics.jacobian;
    let e = xdd - dynamics.jdot_qdot;
    // Over the joints in use only (the matrices' capacity is MAX_DOF columns).
    let jjt: Matrix3<f64> = (0..n).fold(Matrix3::zeros(), |acc, k| {
        let c = j.fixed_columns::<1>(k);
        acc + c * c.transpose()
    });
    let sigma_min = min_eigenvalue(&jjt).max(0.0).sqrt();
    let eps = options.singular_threshold;
    out.sigma_min = sigma_min;
    out.singular = sigma_min < eps;
    let mut qdd = SVector::<f64, MAX_DOF>::zeros();
    let mut solved = false;
    if n == 3 && !out.singular {
        let square = j.fixed_columns::<3>(0).into_owned();
        if let Some(x) = square.lu().solve(&e) {
            qdd.fixed_rows_mut::<3>(0).copy_from(&x);
            solved = true;
        }
    }
    if !solved {
        let lambda2 = if out.singular {
            (1.0 - (sigma_min / eps).powi(2)) * options.max_damping.powi(2)
        } else {
            0.0
        };
        let reg = jjt + Matrix3::identity() * lambda2.max(1e-12);
        let inv = reg.try_inverse().unwrap_or_else(Matrix3::zeros);
        let w = inv * e;
        for k in 0..n {
            qdd[k] = j.fixed_columns::<1>(k).dot(&w);
        }
        if n > 3 && options.null_space_damping > 0.0 {
            // v − Jᵀ (J Jᵀ + λ²)⁻¹ J v for v = −k_null q̇.
            let mut jv = Vector3::zeros();
            for k in 0..n {
                jv += j.fixed_columns::<1>(k) * (-options.null_space_damping * qd[k]);
            }
            let w = inv * jv;
            for k in 0..n {
                qdd[k] += -options.null_space_damping * qd[k] - j.fixed_columns::<1>(k).dot(&w);
            }
        }
    }
    torques(model, dynamics, qd, &qdd, force, options, out);
}

/// Computed torque for commanded joint accelerations `qdd` (the joints' double integrator
/// q̈ = u): τ = M(q) q̈ + n(q, q̇) [+ D q̇] [− Jᵀ f̂], saturated per joint. `singular` and
/// `sigma_min` are left as they are (no Jacobian is inverted).
pub fn computed_torque(
    model: &Model,
    dynamics: &Dynamics,
    qd: &[f64],
    qdd: &[f64],
    force: Option<&Vector3<f64>>,
    options: &RacOptions,
    out: &mut RacOutput,
) {
    let mut a = SVector::<f64, MAX_DOF>::zeros();
    for k in 0..model.dof().min(qdd.len()) {
        a[k] = qdd[k];
    }
    out.singular = false;
    torques(model, dynamics, qd, &a, force, options, out);
}

/// The model's forward dynamics at one state: the joint acceleration q̈ = M⁻¹(τ − n − D q̇)
/// that a torque τ gives at the state evaluated in `dynamics`, with the model's viscous damping
/// D where the options compensate it (so that the torques of [`resolve`] and
/// [`computed_torque`] give back their q̈ unless they saturated). M is factorised once, M = L Lᵀ
/// (Cholesky over the joints in use, allocation-free: nalgebra's fixed-size factorisation would
/// cost by the capacity, its dynamic one allocates); each torque is then two triangular solves.
pub struct ForwardDynamics {
    /// L, lower triangular (`dof` × `dof` used).
    factor: [[f64; MAX_DOF]; MAX_DOF],
    /// n (zero beyond the joint count).
    bias: SVector<f64, MAX_DOF>,
    /// D q̇ where compensated, else zero.
    damping: SVector<f64, MAX_DOF>,
    dof: usize,
}

impl ForwardDynamics {
    /// At the state evaluated in `dynamics` with velocity `qd`; `None` if M is not positive
    /// definite.
    pub fn new(model: &Model, dynamics: &Dynamics, qd: &[f64], options: &RacOptions) -> Option<ForwardDynamics> {
        let n = model.dof();
        let (mut bias, mut damping) = (SVector::<f64, MAX_DOF>::zeros(), SVector::<f64, MAX_DOF>::zeros());
        for k in 0..n {
            bias[k] = dynamics.bias[k];
            if options.compensate_damping {
                damping[k] = model.damping()[k] * qd[k];
            }
        }
        Some(ForwardDynamics {
            factor: cholesky(&dynamics.mass_matrix, n)?,
            bias,
            damping,
            dof: n,
        })
    }

    /// q̈ for the torques `tau` (the joint count used); `None` if it is not finite.
    pub fn acceleration(&self, tau: &[f64]) -> Option<SVector<f64, MAX_DOF>> {
        let (n, l) = (self.dof, &self.factor);
        let mut x = SVector::<f64, MAX_DOF>::zeros();
        // L y = τ − n − D q̇, then Lᵀ q̈ = y.
        for i in 0..n {
            let s = (0..i).fold(tau[i] - self.bias[i] - self.damping[i], |s, k| s - l[i][k] * x[k]);
            x[i] = s / l[i][i];
        }
        for i in (0..n).rev() {
            // The dot product first, then one subtraction (nalgebra's order: the same bits).
            let dot = (i + 1..n).fold(0.0, |s, k| s + l[k][i] * x[k]);
            x[i] = (x[i] - dot) / l[i][i];
        }
        x.as_slice()[..n].iter().all(|v| v.is_finite()).then_some(x)
    }
}

/// The lower Cholesky factor L of the leading `n` × `n` block of `m` (M = L Lᵀ), or `None` if
/// that block is not positive definite.
fn cholesky(m: &SMatrix<f64, MAX_DOF, MAX_DOF>, n: usize) -> Option<[[f64; MAX_DOF]; MAX_DOF]> {
    let mut l = [[0.0; MAX_DOF]; MAX_DOF];
    for j in 0..n {
        let d = (0..j).fold(m[(j, j)], |s, k| s - l[j][k] * l[j][k]);
        if !(d > 0.0 && d.is_finite()) {
            return None;
        }
        let djj = d.sqrt();
        l[j][j] = djj;
        for i in j + 1..n {
            l[i][j] = (0..j).fold(m[(i, j)], |s, k| s - l[i][k] * l[j][k]) / djj;
        }
    }
    Some(l)
}

/// Relative excess over a torque limit below which [`RacOutput::saturated`] is not set (the
/// torque is still clamped): rounding, not saturation.
pub const SATURATION_TOLERANCE: f64 = 1e-9;

/// Joint `k`'s unsaturated torque τₖ = (M q̈)ₖ + nₖ [− (Jᵀ f̂)ₖ] [+ Dₖ q̇ₖ] given (M q̈)ₖ = `mq`,
/// as [`computed_torque`] and [`resolve`] compute it (the same operations in the same order).
#[inline]
pub fn torque_from(
    model: &Model,
    dynamics: &Dynamics,
    qd: &[f64],
    k: usize,
    mq: f64,
    force: Option<&Vector3<f64>>,
    options: &RacOptions,
) -> f64 {
    // M q̈ + n − Jᵀ f
    let mut t = mq + dynamics.bias[k];
    if let Some(f) = force {
        t -= dynamics.jacobian.fixed_columns::<1>(k).dot(f);
    }
    if options.compensate_damping {
        t += model.damping()[k] * qd[k];
    }
    t
}

/// τ = M q̈ + n [+ D q̇] [− Jᵀ f̂], saturated, into `out`.
fn torques(
    model: &Model,
    dynamics: &Dynamics,
    qd: &[f64],
    qdd: &SVector<f64, MAX_DOF>,
    force: Option<&Vector3<f64>>,
    options: &RacOptions,
    out: &mut RacOutput,
) {
    let n = model.dof();
    out.saturated = false;
    // M q̈ over the joints in use (the capacity is MAX_DOF), column by column as nalgebra's
    // product sums (the same bits), so that it vectorises over the rows.
    let mut mq = [0.0; MAX_DOF];
    if n <= 8 {
        // Up to 8 joints: the leading 8 × 8 block at a constant size (unrolled; the entries
        // beyond n are zero and add nothing).
        let p = dynamics.mass_matrix.fixed_view::<8, 8>(0, 0) * qdd.fixed_rows::<8>(0);
        mq[..8].copy_from_slice(p.as_slice());
    } else {
        let m = dynamics.mass_matrix.as_slice();
        for i in 0..n {
            // Column i, contiguous (nalgebra stores by columns).
            let (col, qi) = (&m[i * MAX_DOF..i * MAX_DOF + n], qdd[i]);
            for (acc, mk) in mq[..n].iter_mut().zip(col) {
                *acc += mk * qi;
            }
        }
    }
    // The entries beyond the joints in use stay as they are.
    for k in 0..n {
        let t = torque_from(model, dynamics, qd, k, mq[k], force, options);
        out.tau_unsaturated[k] = t;
        out.qdd[k] = qdd[k];
        let lim = options.torque_limits[k];
        let clamped = t.clamp(-lim, lim);
        // A torque asked for at its limit to rounding (a supervisor that keeps within the
        // limits puts it exactly there) is not saturation.
        out.saturated |= (clamped - t).abs() > SATURATION_TOLERANCE * (1.0 + lim.min(t.abs()));
        out.tau[k] = if t.is_nan() { 0.0 } else { clamped };
    }
}

/// The smallest eigenvalue of a symmetric 3 × 3 matrix, in closed form (Smith 1961: the
/// characteristic cubic solved trigonometrically), a fraction of the cost of an iterative
/// decomposition: this runs every tick. The absolute error is about 1e-12·max|λ| or better,
/// except near a repeated smallest eigenvalue, where the cubic's double root costs up to about
/// √ε·max|λ| (1e-8): harmless for the damping threshold it serves (σ_min against 0.02 m/rad).
pub fn min_eigenvalue(a: &Matrix3<f64>) -> f64 {
    let off = a[(0, 1)].powi(2) + a[(0, 2)].powi(2) + a[(1, 2)].powi(2);
    let q = a.trace() / 3.0;
    let d = [a[(0, 0)] - q, a[(1, 1)] - q, a[(2, 2)] - q];
    let p2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2] + 2.0 * off;
    if p2 == 0.0 {
        // A multiple of the identity.
        return q;
    }
    let p = (p2 / 6.0).sqrt();
    // B = (A − qI)/p has eigenvalues 2 cos(φ + 2πk/3) with cos 3φ = det(B)/2.
    let b = (a - Matrix3::identity() * q) / p;
    let r = (b.determinant() / 2.0).clamp(-1.0, 1.0);
    let phi = r.acos() / 3.0;
    q + 2.0 * p * (phi + 2.0 * std::f64::consts::FRAC_PI_3).cos()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The factorisation over the joints in use solves M q̈ = b as nalgebra's own Cholesky of
    /// the same block does, for blocks of every size up to the capacity (the entries beyond it
    /// left arbitrary), and refuses a block that is not positive definite.
    #[test]
    fn cholesky_of_the_used_block_agrees_with_nalgebra() {
        let mut seed = 0x2545_F491_4F6C_DD1Du64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for n in 1..=MAX_DOF {
            let a = SMatrix::<f64, MAX_DOF, MAX_DOF>::from_fn(|_, _| next());
            // Positive definite in its leading block, garbage beyond it.
            let mut m = a * a.transpose();
            for i in 0..n {
                m[(i, i)] += 0.5;
            }
            let l = cholesky(&m, n).expect("positive definite");
            let block = nalgebra::DMatrix::from_fn(n, n, |i, j| m[(i, j)]);
            let b = nalgebra::DVector::from_fn(n, |_, _| next());
            let want = block.clone().cholesky().unwrap().solve(&b);
            let f = ForwardDynamics {
                factor: l,
                bias: SVector::zeros(),
                damping: SVector::zeros(),
                dof: n,
            };
            let got = f.acceleration(b.as_slice()).unwrap();
            for i in 0..n {
                assert!(
                    (got[i] - want[i]).abs() <= 1e-10 * (1.0 + want[i].abs()),
                    "n = {n}, row {i}"
                );
            }
            assert!(got.as_slice()[n..].iter().all(|&x| x == 0.0));
            // Not positive definite: a negative pivot.
            let mut bad = m;
            bad[(n - 1, n - 1)] = -1.0 - m.row(n - 1).norm_squared();
            assert!(cholesky(&bad, n).is_none(), "n = {n}");
        }
    }

    /// Agrees with nalgebra's iterative decomposition on random symmetric matrices (PSD ones
    /// like J Jᵀ, indefinite ones, and near-singular and repeated-eigenvalue ones).
    #[test]
    fn min_eigenvalue_matches_the_decomposition() {
        let mut seed = 0x9E37_79B9_7F4A_7C15u64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for k in 0..20_000 {
            let m = Matrix3::from_fn(|_, _| next());
            let a = match k % 4 {
                0 => m * m.transpose(),
                1 => m + m.transpose(),
                // Rank 2 (a singular J Jᵀ).
                2 => {
                    let mut j = m;
                    j.set_column(2, &(j.column(0) * 0.3 - j.column(1) * 1.7));
                    j * j.transpose()
                }
                // Two equal eigenvalues.
                _ => {
                    let qr = m.qr();
                    let q = qr.q();
                    q * Matrix3::from_diagonal(&Vector3::new(0.5, 0.5, next())) * q.transpose()
                }
            };
            let exact = a.symmetric_eigenvalues().min();
            let scale = a.symmetric_eigenvalues().abs().max();
            let got = min_eigenvalue(&a);
            let tol = if k % 4 == 3 { 1e-7 } else { 1e-12 };
            assert!((got - exact).abs() <= tol * (1.0 + scale), "case {k}: {got} vs {exact}");
        }
        assert_eq!(min_eigenvalue(&(Matrix3::identity() * 2.5)), 2.5);
        assert_eq!(min_eigenvalue(&Matrix3::zeros()), 0.0);
    }
}
