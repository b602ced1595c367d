//! `{{name}}`: an operator acting on the world. A soft spring pulling the tool toward a point,
//! f = stiffness · (point − x_tool), its magnitude capped at max_force; in N, world frame,
//! applied at the tool during the next plant step.
//!
//! ```toml
//! [plugins.config]
//! point = [0.3, 0.25, 0.4]   # m
//! stiffness = 20.0           # N/m, non-negative
//! max_force = 2.0            # N, non-negative
//! ```

use invar_sdk::{Context, Frame, Operator, OperatorPlugin, fields};

/// The operator.
pub struct {{Type}} {
    point: [f64; 3],
    stiffness: f64,
    max_force: f64,
}

/// The scene's `[plugins.config]` table.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// Where the spring pulls (m).
    pub point: [f64; 3],
    /// Spring constant (N/m).
    pub stiffness: f64,
    /// Largest force (N).
    pub max_force: f64,
}

impl Operator for {{Type}} {
    invar_sdk::stateless!();

    type Config = Config;
    const NAME: &'static core::ffi::CStr = c"{{name}}";
    const READS: u64 = fields::ROBOT;

    fn create(c: Config, _ctx: &Context) -> Result<Self, invar_sdk::Error> {
        if !(c.stiffness.is_finite() && c.stiffness >= 0.0) {
            return Err(invar_sdk::Error::at_key("stiffness", format!("{} must be non-negative", c.stiffness)));
        }
        if !(c.max_force.is_finite() && c.max_force >= 0.0) {
            return Err(invar_sdk::Error::at_key("max_force", format!("{} must be non-negative", c.max_force)));
        }
        Ok({{Type}} {
            point: c.point,
            stiffness: c.stiffness,
            max_force: c.max_force,
        })
    }

    fn force(&mut self, f: &Frame) -> Result<[f64; 3], invar_sdk::Error> {
        let mut force = [0.0; 3];
        for (i, v) in force.iter_mut().enumerate() {
            *v = self.stiffness * (self.point[i] - f.tool_position[i]);
        }
        let norm = force.iter().map(|v| v * v).sum::<f64>().sqrt();
        if norm > self.max_force {
            force = force.map(|v| v * self.max_force / norm);
        }
        Ok(force)
    }
}

invar_sdk::export_plugin!(OperatorPlugin<{{Type}}>);
