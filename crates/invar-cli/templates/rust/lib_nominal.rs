//! `{{name}}`: a nominal controller. It tracks the reference on the supervised double
//! integrator, u = kp (x_d − x) + kd (ẋ_d − ẋ) + ẍ_d: an acceleration, m/s² when the tool
//! (or a reference) is supervised, rad/s² per revolute joint when the joints are.
//!
//! ```toml
//! [plugins.config]
//! kp = 200.0   # 1/s², positive
//! kd = 28.28   # 1/s, default 2·√kp
//! ```

use invar_sdk::{Context, Frame, Nominal, NominalPlugin, fields};

/// The controller.
pub struct {{Type}} {
    kp: f64,
    kd: f64,
}

/// The scene's `[plugins.config]` table.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// Stiffness (1/s²).
    pub kp: f64,
    /// Damping (1/s); default 2√kp.
    pub kd: Option<f64>,
}

impl Nominal for {{Type}} {
    invar_sdk::stateless!();

    type Config = Config;
    const NAME: &'static core::ffi::CStr = c"{{name}}";
    const READS: u64 = fields::STATE | fields::REFERENCE;

    fn create(c: Config, _ctx: &Context) -> Result<Self, invar_sdk::Error> {
        if !(c.kp.is_finite() && c.kp > 0.0) {
            return Err(invar_sdk::Error::at_key("kp", format!("{} must be positive", c.kp)));
        }
        let kd = c.kd.unwrap_or(2.0 * c.kp.sqrt());
        if !(kd.is_finite() && kd >= 0.0) {
            return Err(invar_sdk::Error::at_key("kd", format!("{kd} must be non-negative")));
        }
        Ok({{Type}} { kp: c.kp, kd })
    }

    fn nominal(&mut self, f: &Frame, u: &mut [f64]) -> Result<(), invar_sdk::Error> {
        for (i, u) in u.iter_mut().enumerate() {
            *u = self.kp * (f.reference_position[i] - f.state_position[i])
                + self.kd * (f.reference_velocity[i] - f.state_velocity[i])
                + f.reference_acceleration[i];
        }
        Ok(())
    }
}

invar_sdk::export_plugin!(NominalPlugin<{{Type}}>);
