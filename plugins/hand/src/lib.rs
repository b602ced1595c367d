//! `hand`: a simulated operator. The hand follows a scripted path p_h(t) (timed waypoints, a
//! clamped cubic spline) and is coupled to the tool by a spring-damper, so the force on the tool
//! is f = k (p_h − x) + d (ṗ_h − ẋ), saturated at `max_force`.
//!
//! ```toml
//! [plugins.config]
//! stiffness = 300.0     # N/m
//! damping = 10.0        # N·s/m
//! max_force = 40.0      # N
//! waypoints = [[0.0, 0.35, 0.12, 0.40], [1.0, 0.35, 0.12, 0.27]]
//! time_scale = 1.0      # multiplies the waypoints' times (default 1): < 1 presses faster
//! ```

use invar_sdk::spline::Path3;
use invar_sdk::{Context, Frame, Operator, OperatorPlugin, fields};

/// The hand model.
pub struct Hand {
    path: Path3,
    stiffness: f64,
    damping: f64,
    max_force: f64,
}

/// The plugin's TOML table.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// Spring stiffness (N/m).
    pub stiffness: f64,
    /// Damping (N·s/m).
    pub damping: f64,
    /// Largest force magnitude the hand exerts (N).
    pub max_force: f64,
    /// The hand's path, [t, x, y, z].
    pub waypoints: Vec<[f64; 4]>,
    /// Multiplies every waypoint's time (default 1): below 1 the same path, faster.
    pub time_scale: Option<f64>,
}

impl Operator for Hand {
    invar_sdk::stateless!();

    type Config = Config;
    const NAME: &'static core::ffi::CStr = c"hand";
    const READS: u64 = fields::TIME | fields::ROBOT;

    fn create(c: Config, _: &Context) -> Result<Self, invar_sdk::Error> {
        for (name, v) in [
            ("stiffness", c.stiffness),
            ("damping", c.damping),
            ("max_force", c.max_force),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(invar_sdk::error!("{name} = {v} must be finite and non-negative"));
            }
        }
        let scale = c.time_scale.unwrap_or(1.0);
        if !(scale.is_finite() && scale > 0.0) {
            return Err(invar_sdk::Error::at_key(
                "time_scale",
                format!("{scale} must be positive"),
            ));
        }
        let waypoints: Vec<[f64; 4]> = c.waypoints.iter().map(|w| [w[0] * scale, w[1], w[2], w[3]]).collect();
        let path = Path3::through(&waypoints).map_err(|e| format!("waypoints: {e}"))?;
        Ok(Hand {
            path,
            stiffness: c.stiffness,
            damping: c.damping,
            max_force: c.max_force,
        })
    }

    fn force(&mut self, f: &Frame) -> Result<[f64; 3], invar_sdk::Error> {
        let [p, v, _] = self.path.eval(f.time);
        let mut force = [0.0; 3];
        for i in 0..3 {
            force[i] = self.stiffness * (p[i] - f.tool_position[i]) + self.damping * (v[i] - f.tool_velocity[i]);
        }
        let norm = (force[0] * force[0] + force[1] * force[1] + force[2] * force[2]).sqrt();
        if norm > self.max_force {
            for v in &mut force {
                *v *= self.max_force / norm;
            }
        }
        Ok(force)
    }
}

invar_sdk::export_plugin!(OperatorPlugin<Hand>);
