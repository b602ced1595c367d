//! `{{name}}`: a reference generator. A circle in the x–z plane,
//! x_d(t) = c + r (cos ωt, 0, sin ωt) with ω = 2π / period, and its velocity (m/s) and
//! acceleration (m/s²), for a supervised tool point (3 inputs).
//!
//! ```toml
//! [plugins.config]
//! center = [0.2, 0.24, 0.37]   # m
//! radius = 0.08                # m, positive
//! period = 4.0                 # s, positive
//! ```

use invar_sdk::{Context, MAX_INPUTS, Reference, ReferencePlugin};

/// The generator.
pub struct {{Type}} {
    center: [f64; 3],
    radius: f64,
    omega: f64,
}

/// The scene's `[plugins.config]` table.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// Centre (m).
    pub center: [f64; 3],
    /// Radius (m).
    pub radius: f64,
    /// Period of one turn (s).
    pub period: f64,
}

impl Reference for {{Type}} {
    invar_sdk::stateless!();

    type Config = Config;
    const NAME: &'static core::ffi::CStr = c"{{name}}";

    fn create(c: Config, ctx: &Context) -> Result<Self, invar_sdk::Error> {
        if ctx.inputs() != 3 {
            return Err(invar_sdk::error!("a circle is a 3-D path; the supervised system has {} inputs", ctx.inputs()));
        }
        if !(c.radius.is_finite() && c.radius > 0.0) {
            return Err(invar_sdk::Error::at_key("radius", format!("{} must be positive", c.radius)));
        }
        if !(c.period.is_finite() && c.period > 0.0) {
            return Err(invar_sdk::Error::at_key("period", format!("{} must be positive", c.period)));
        }
        Ok({{Type}} {
            center: c.center,
            radius: c.radius,
            omega: 2.0 * std::f64::consts::PI / c.period,
        })
    }

    fn reference(&mut self, t: f64, out: &mut [[f64; MAX_INPUTS]; 3]) -> Result<(), invar_sdk::Error> {
        let (s, c) = (self.omega * t).sin_cos();
        let (r, w) = (self.radius, self.omega);
        out[0][..3].copy_from_slice(&[self.center[0] + r * c, self.center[1], self.center[2] + r * s]);
        out[1][..3].copy_from_slice(&[-r * w * s, 0.0, r * w * c]);
        out[2][..3].copy_from_slice(&[-r * w * w * c, 0.0, -r * w * w * s]);
        Ok(())
    }
}

invar_sdk::export_plugin!(ReferencePlugin<{{Type}}>);
