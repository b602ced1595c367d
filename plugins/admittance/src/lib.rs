//! `admittance`: free space for the haptic display, the mass-damper M_VE ẍ_d + K_VE ẋ_d = f
//! driven by the measured force (paper eq. 21), as the nominal input of the supervised reference
//! double integrator: u_nom = M_VE⁻¹ (f − K_VE ẋ_d).
//!
//! ```toml
//! [plugins.config]
//! mass = 3.0        # M_VE per axis (kg)
//! damping = 5.0     # K_VE per axis (kg/s)
//! ```

use invar_sdk::{Context, Frame, Nominal, NominalPlugin, fields};

/// The admittance.
pub struct Admittance {
    mass: f64,
    damping: f64,
}

/// The plugin's TOML table.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// Virtual mass per axis (kg), positive.
    pub mass: f64,
    /// Virtual damping per axis (kg/s), non-negative.
    pub damping: f64,
}

impl Nominal for Admittance {
    invar_sdk::stateless!();

    type Config = Config;
    const NAME: &'static core::ffi::CStr = c"admittance";
    const READS: u64 = fields::FORCE | fields::STATE;

    fn create(c: Config, _: &Context) -> Result<Self, invar_sdk::Error> {
        if !(c.mass.is_finite() && c.mass > 0.0) {
            return Err(invar_sdk::error!("mass = {} must be positive", c.mass));
        }
        if !(c.damping.is_finite() && c.damping >= 0.0) {
            return Err(invar_sdk::error!("damping = {} must be non-negative", c.damping));
        }
        Ok(Admittance {
            mass: c.mass,
            damping: c.damping,
        })
    }

    fn nominal(&mut self, f: &Frame, u: &mut [f64]) -> Result<(), invar_sdk::Error> {
        if u.len() != 3 {
            return Err(invar_sdk::error!(
                "admittance drives a Cartesian reference (3 inputs), not {}",
                u.len()
            ));
        }
        for (i, u) in u.iter_mut().enumerate() {
            *u = (f.measured_force[i] - self.damping * f.state_velocity[i]) / self.mass;
        }
        Ok(())
    }
}

invar_sdk::export_plugin!(NominalPlugin<Admittance>);
