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

/// What [`resolve`] produced for one tick.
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
    let jjt: Matrix3<f64> = j * j.transpose();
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
        qdd = j.transpose() * (inv * e);
        if n > 3 && options.null_space_damping > 0.0 {
            let mut v = SVector::<f64, MAX_DOF>::zeros();
            for k in 0..n {
                v[k] = -options.null_space_damping * qd[k];
            }
            let projected = v - j.transpose() * (inv * (j * v));
            qdd += projected;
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
/// [`computed_torque`] give back their q̈ unless they saturated). M is factorised once (Cholesky
/// on the fixed-size matrix, allocation-free); each torque is then one solve.
pub struct ForwardDynamics {
    factor: nalgebra::Cholesky<f64, nalgebra::Const<MAX_DOF>>,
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
        let mut m = SMatrix::<f64, MAX_DOF, MAX_DOF>::identity();
        m.view_mut((0, 0), (n, n))
            .copy_from(&dynamics.mass_matrix.view((0, 0), (n, n)));
        let (mut bias, mut damping) = (SVector::<f64, MAX_DOF>::zeros(), SVector::<f64, MAX_DOF>::zeros());
        for k in 0..n {
            bias[k] = dynamics.bias[k];
            if options.compensate_damping {
                damping[k] = model.damping()[k] * qd[k];
            }
        }
        Some(ForwardDynamics {
            factor: m.cholesky()?,
            bias,
            damping,
            dof: n,
        })
    }

    /// q̈ for the torques `tau` (the joint count used); `None` if it is not finite.
    pub fn acceleration(&self, tau: &[f64]) -> Option<SVector<f64, MAX_DOF>> {
        let mut rhs = SVector::<f64, MAX_DOF>::zeros();
        for k in 0..self.dof {
            rhs[k] = tau[k] - self.bias[k] - self.damping[k];
        }
        let qdd = self.factor.solve(&rhs);
        qdd.iter().all(|v| v.is_finite()).then_some(qdd)
    }
}

/// Relative excess over a torque limit below which [`RacOutput::saturated`] is not set (the
/// torque is still clamped): rounding, not saturation.
pub const SATURATION_TOLERANCE: f64 = 1e-9;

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
    let j = &dynamics.jacobian;
    let mut tau = dynamics.mass_matrix * qdd + dynamics.bias;
    if let Some(f) = force {
        tau -= j.transpose() * f;
    }
    out.saturated = false;
    for k in 0..MAX_DOF {
        if k >= n {
            out.tau[k] = 0.0;
            out.tau_unsaturated[k] = 0.0;
            out.qdd[k] = 0.0;
            continue;
        }
        let mut t = tau[k];
        if options.compensate_damping {
            t += model.damping()[k] * qd[k];
        }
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
