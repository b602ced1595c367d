//! `joint-pd`: a joint-space nominal controller for `supervised = "joints"` (q̈ = u):
//! u = q̈_d + k_d (q̇_d − q̇) + k_p (q_d − q), towards a fixed `target` posture or, without one,
//! the joint reference of a reference plugin (its first `dof` entries).
//!
//! ```toml
//! [plugins.config]
//! kp = 100.0                  # 1/s²
//! kd = 20.0                   # 1/s; default 2·√kp
//! target = [0.5, 0.8, -1.6]   # optional q_d (rad or m); else the reference plugin's
//! ```

use invar_sdk::{Context, Frame, MAX_DOF, Nominal, NominalPlugin, Supervised, fields};

/// The controller.
pub struct JointPd {
    kp: f64,
    kd: f64,
    target: Option<[f64; MAX_DOF]>,
}

/// The plugin's TOML table.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// Stiffness (1/s²), positive.
    pub kp: f64,
    /// Damping (1/s); default 2√k_p.
    pub kd: Option<f64>,
    /// A fixed target posture, one value per joint.
    pub target: Option<Vec<f64>>,
}

impl Nominal for JointPd {
    invar_sdk::stateless!();

    type Config = Config;
    const NAME: &'static core::ffi::CStr = c"joint-pd";
    // The reference is read only without a target (`reads` below).
    const READS: u64 = fields::STATE | fields::REFERENCE;

    fn reads(&self) -> u64 {
        if self.target.is_some() {
            fields::STATE
        } else {
            fields::STATE | fields::REFERENCE
        }
    }

    fn create(c: Config, ctx: &Context) -> Result<Self, invar_sdk::Error> {
        if ctx.supervised() != Supervised::Joints {
            return Err("joint-pd outputs joint accelerations: use it with `supervised = \"joints\"`".into());
        }
        if !(c.kp.is_finite() && c.kp > 0.0) {
            return Err(invar_sdk::error!("kp = {} must be positive", c.kp));
        }
        let kd = c.kd.unwrap_or(2.0 * c.kp.sqrt());
        if !(kd.is_finite() && kd >= 0.0) {
            return Err(invar_sdk::error!("kd = {kd} must be non-negative"));
        }
        let dof = ctx.dof();
        let target = match c.target {
            Some(t) if t.len() != dof => {
                return Err(invar_sdk::error!(
                    "target has {} values; the robot has {dof} joints",
                    t.len()
                ));
            }
            Some(t) if t.iter().any(|v| !v.is_finite()) => return Err("target must be finite".into()),
            Some(t) => {
                let mut out = [0.0; MAX_DOF];
                out[..dof].copy_from_slice(&t);
                Some(out)
            }
            None => None,
        };
        Ok(JointPd { kp: c.kp, kd, target })
    }

    fn nominal(&mut self, f: &Frame, u: &mut [f64]) -> Result<(), invar_sdk::Error> {
        for (k, u) in u.iter_mut().enumerate() {
            let (qd, vd, ad) = match &self.target {
                Some(t) => (t[k], 0.0, 0.0),
                None => (
                    f.reference_position[k],
                    f.reference_velocity[k],
                    f.reference_acceleration[k],
                ),
            };
            *u = ad + self.kd * (vd - f.state_velocity[k]) + self.kp * (qd - f.state_position[k]);
        }
        Ok(())
    }
}

invar_sdk::export_plugin!(NominalPlugin<JointPd>);
