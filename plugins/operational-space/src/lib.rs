//! `operational-space`: a nominal controller for `supervised = "joints"` (q̈ = u). It tracks a
//! tool position reference x_d(t) from a reference plugin,
//! ẍ* = ẍ_d + k_d (ẋ_d − ẋ) + k_p (x_d − x), and resolves it to joint accelerations
//! q̈ = J⁺(ẍ* − J̇q̇) + (I − J⁺J) (k_n (q_rest − q) − d_n q̇), with J⁺ = Jᵀ(JJᵀ + λ²I)⁻¹.
//! The second term controls the redundancy (the null space of the tool's 3 × n Jacobian) with
//! a posture spring; it vanishes on a non-redundant arm.
//!
//! ```toml
//! [plugins.config]
//! kp = 200.0                 # 1/s²
//! kd = 28.28                 # 1/s; default 2·√kp
//! posture = [0.0, 0.5, …]    # q_rest (default: the joint limits' midpoints, 0 where unlimited)
//! posture_kp = 25.0          # 1/s² (default 25)
//! posture_kd = 10.0          # 1/s (default 2·√posture_kp)
//! damping = 0.01             # λ (m/rad), default 0.01
//! ```

use invar_sdk::{Context, Frame, MAX_DOF, Nominal, NominalPlugin, Supervised, fields};
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

/// The controller.
pub struct OperationalSpace {
    kp: f64,
    kd: f64,
    posture: [f64; MAX_DOF],
    posture_kp: f64,
    posture_kd: f64,
    damping: f64,
    dof: usize,
}

/// The plugin's TOML table.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// Tool stiffness k_p (1/s²), positive.
    pub kp: f64,
    /// Tool damping k_d (1/s); default 2√k_p.
    pub kd: Option<f64>,
    /// Rest posture for the null space (one value per joint).
    pub posture: Option<Vec<f64>>,
    /// Posture stiffness (1/s²), default 25.
    pub posture_kp: Option<f64>,
    /// Posture damping (1/s), default 2√posture_kp.
    pub posture_kd: Option<f64>,
    /// Damping λ of the pseudo-inverse (m/rad), default 0.01.
    pub damping: Option<f64>,
}

fn non_negative(name: &str, v: f64) -> Result<f64, invar_sdk::Error> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(invar_sdk::error!("{name} = {v} must be finite and non-negative"))
    }
}

impl Nominal for OperationalSpace {
    invar_sdk::stateless!();

    type Config = Config;
    const NAME: &'static core::ffi::CStr = c"operational-space";
    const READS: u64 = fields::ROBOT | fields::REFERENCE;

    fn create(c: Config, ctx: &Context) -> Result<Self, invar_sdk::Error> {
        if ctx.supervised() != Supervised::Joints {
            return Err("operational-space outputs joint accelerations: use it with `supervised = \"joints\"`".into());
        }
        if !(c.kp.is_finite() && c.kp > 0.0) {
            return Err(invar_sdk::error!("kp = {} must be positive", c.kp));
        }
        let kd = non_negative("kd", c.kd.unwrap_or(2.0 * c.kp.sqrt()))?;
        let posture_kp = non_negative("posture_kp", c.posture_kp.unwrap_or(25.0))?;
        let posture_kd = non_negative("posture_kd", c.posture_kd.unwrap_or(2.0 * posture_kp.sqrt()))?;
        let damping = non_negative("damping", c.damping.unwrap_or(0.01))?;
        let dof = ctx.dof();
        let info = ctx.info();
        let mut posture = [0.0; MAX_DOF];
        match &c.posture {
            Some(p) if p.len() != dof => {
                return Err(invar_sdk::error!(
                    "posture has {} values; the robot has {dof} joints",
                    p.len()
                ));
            }
            Some(p) if p.iter().any(|v| !v.is_finite()) => return Err("posture must be finite".into()),
            Some(p) => posture[..dof].copy_from_slice(p),
            None => {
                for k in 0..dof {
                    let (lo, hi) = (info.joint_lower[k], info.joint_upper[k]);
                    posture[k] = if lo.is_finite() && hi.is_finite() {
                        0.5 * (lo + hi)
                    } else {
                        0.0
                    };
                }
            }
        }
        Ok(OperationalSpace {
            kp: c.kp,
            kd,
            posture,
            posture_kp,
            posture_kd,
            damping,
            dof,
        })
    }

    fn nominal(&mut self, f: &Frame, u: &mut [f64]) -> Result<(), invar_sdk::Error> {
        let n = self.dof;
        let v3 = |a: &[f64]| Vector3::new(a[0], a[1], a[2]);
        let x = v3(&f.tool_position);
        let xd = v3(&f.tool_velocity);
        let acc = v3(&f.reference_acceleration)
            + (v3(&f.reference_velocity) - xd) * self.kd
            + (v3(&f.reference_position) - x) * self.kp
            - v3(&f.jdot_qdot);
        let mut j = SMatrix::<f64, 3, MAX_DOF>::zeros();
        for r in 0..3 {
            for c in 0..n {
                j[(r, c)] = f.jacobian[r][c];
            }
        }
        let jjt = j * j.transpose() + Matrix3::identity() * (self.damping * self.damping);
        let inv = jjt.try_inverse().ok_or("J Jᵀ + λ²I is singular")?;
        let pinv = j.transpose() * inv;
        let mut qdd = pinv * acc;
        let mut z = SVector::<f64, MAX_DOF>::zeros();
        for k in 0..n {
            z[k] = self.posture_kp * (self.posture[k] - f.q[k]) - self.posture_kd * f.qd[k];
        }
        qdd += z - pinv * (j * z);
        u.copy_from_slice(&qdd.as_slice()[..u.len()]);
        Ok(())
    }
}

invar_sdk::export_plugin!(NominalPlugin<OperationalSpace>);
