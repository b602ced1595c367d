//! `pd`: the paper's tracking controller (19) on the supervised double integrator,
//! u_nom = K_P (x_d − x) + K_D (ẋ_d − ẋ) + ẍ_d with K_P = k_p I, K_D = k_d I.
//!
//! ```toml
//! [plugins.config]
//! kp = 200.0      # 1/s²
//! kd = 28.28      # 1/s; default 2·√kp (critical damping)
//! ```

use invar_sdk::{Context, Error, Frame, Nominal, NominalPlugin, fields};

/// The PD controller.
pub struct Pd {
    kp: f64,
    kd: f64,
}

/// The plugin's TOML table.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// Stiffness k_p (1/s²), positive.
    pub kp: f64,
    /// Damping k_d (1/s); default 2√k_p.
    pub kd: Option<f64>,
}

impl Nominal for Pd {
    invar_sdk::stateless!();

    type Config = Config;
    const NAME: &'static core::ffi::CStr = c"pd";
    const READS: u64 = fields::STATE | fields::REFERENCE;

    fn create(c: Config, _: &Context) -> Result<Self, Error> {
        if !(c.kp.is_finite() && c.kp > 0.0) {
            return Err(Error::at_key("kp", format!("{} must be positive", c.kp)));
        }
        let kd = c.kd.unwrap_or(2.0 * c.kp.sqrt());
        if !(kd.is_finite() && kd >= 0.0) {
            return Err(Error::at_key("kd", format!("{kd} must be non-negative")));
        }
        Ok(Pd { kp: c.kp, kd })
    }

    fn nominal(&mut self, f: &Frame, u: &mut [f64]) -> Result<(), Error> {
        for (i, u) in u.iter_mut().enumerate() {
            *u = self.kp * (f.reference_position[i] - f.state_position[i])
                + self.kd * (f.reference_velocity[i] - f.state_velocity[i])
                + f.reference_acceleration[i];
        }
        Ok(())
    }
}

invar_sdk::export_plugin!(NominalPlugin<Pd>);
