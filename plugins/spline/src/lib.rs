//! `spline`: a reference trajectory x_d(t) through waypoints, a C² cubic spline per axis with
//! zero velocity at both ends (clamped); held at the first/last waypoint outside their times.
//!
//! ```toml
//! [plugins.config]
//! waypoints = [      # [t (s), x, y, z (m)], strictly increasing t
//!   [0.0, 0.30, 0.20, 0.50],
//!   [2.0, 0.45, 0.05, 0.55],
//! ]
//! offset = [0.0, 0.0, 0.01]   # m, added to every waypoint (default none): a shifted reference
//! ```

use invar_sdk::spline::Path3;
use invar_sdk::{Context, MAX_INPUTS, Reference as ReferenceKind, ReferencePlugin};

/// The reference path.
pub struct Reference {
    path: Path3,
}

/// The plugin's TOML table.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// Waypoints [t, x, y, z].
    pub waypoints: Vec<[f64; 4]>,
    /// Added to every waypoint's position (m).
    pub offset: Option<[f64; 3]>,
}

impl ReferenceKind for Reference {
    invar_sdk::stateless!();

    type Config = Config;
    const NAME: &'static core::ffi::CStr = c"spline";

    fn create(c: Config, _: &Context) -> Result<Self, invar_sdk::Error> {
        let [dx, dy, dz] = c.offset.unwrap_or([0.0; 3]);
        if ![dx, dy, dz].iter().all(|v| v.is_finite()) {
            return Err(invar_sdk::Error::at_key("offset", "must be finite (m)"));
        }
        let waypoints: Vec<[f64; 4]> = c
            .waypoints
            .iter()
            .map(|w| [w[0], w[1] + dx, w[2] + dy, w[3] + dz])
            .collect();
        Ok(Reference {
            path: Path3::through(&waypoints).map_err(|e| format!("waypoints: {e}"))?,
        })
    }

    fn reference(&mut self, t: f64, out: &mut [[f64; MAX_INPUTS]; 3]) -> Result<(), invar_sdk::Error> {
        for (o, v) in out.iter_mut().zip(self.path.eval(t)) {
            o[..3].copy_from_slice(&v);
        }
        Ok(())
    }
}

invar_sdk::export_plugin!(ReferencePlugin<Reference>);
