//! Resolved acceleration control (paper eq. 15–17, 23): a commanded tool acceleration ẍ_c becomes
//! joint torques τ = M(q) q̈_c + n(q, q̇) [+ D q̇] [− Jᵀ f̂], saturated per joint.
//!
//! q̈_c solves J q̈_c = ẍ_c − J̇q̇: by LU for a well-conditioned square J, by damped least squares
//! near a singularity (and for non-square J), where the result is flagged.

use crate::{Dynamics, MAX_DOF, Model};
use nalgebra::{Matrix3, SVector, Vector3};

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
    let eig = jjt.symmetric_eigenvalues();
    let sigma_min = eig.min().max(0.0).sqrt();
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
        out.saturated |= clamped != t;
        out.tau[k] = if t.is_nan() { 0.0 } else { clamped };
    }
}
