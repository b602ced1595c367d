//! `{{name}}`: a supervisor. A deliberately simple rule to start from, not invariance control
//! (the shipped `invar_plugin_invariance` is): u = u_nominal, except that for every row of
//! relative degree 2 that is at or past its boundary (y ≥ 0) and still moving out (ẏ > 0), u
//! is changed along the row's gradient a so that ÿ = a·u + b = −ẏ / brake_time. The inputs
//! are accelerations of the supervised system (m/s² for the tool).
//!
//! ```toml
//! [plugins.config]
//! brake_time = 0.02   # s, positive
//! ```

use invar_sdk::abi::SupervisorStatus;
use invar_sdk::{Context, Frame, Supervisor, SupervisorPlugin, fields};

/// The supervisor.
pub struct {{Type}} {
    brake_time: f64,
}

/// The scene's `[plugins.config]` table.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// Time constant of the braking at the boundary (s).
    pub brake_time: f64,
}

impl Supervisor for {{Type}} {
    invar_sdk::stateless!();

    type Config = Config;
    const NAME: &'static core::ffi::CStr = c"{{name}}";
    const READS: u64 = fields::U_NOMINAL | fields::ROWS;

    fn create(c: Config, _ctx: &Context) -> Result<Self, invar_sdk::Error> {
        if !(c.brake_time.is_finite() && c.brake_time > 0.0) {
            return Err(invar_sdk::Error::at_key("brake_time", format!("{} must be positive", c.brake_time)));
        }
        Ok({{Type}} { brake_time: c.brake_time })
    }

    fn supervise(&mut self, f: &Frame, u: &mut [f64]) -> Result<SupervisorStatus, invar_sdk::Error> {
        let k = u.len();
        u.copy_from_slice(&f.u_nominal[..k]);
        let mut status = SupervisorStatus {
            feasible: 1,
            proposition1: 1,
            ..SupervisorStatus::default()
        };
        for (i, row) in f.rows[..f.row_count as usize].iter().enumerate() {
            let a = &row.a[..k];
            let norm2: f64 = a.iter().map(|v| v * v).sum();
            if row.degree != 2 || norm2 == 0.0 {
                continue;
            }
            status.considered |= 1 << i.min(63);
            if row.y[0] >= 0.0 && row.y[1] > 0.0 {
                let now: f64 = a.iter().zip(u.iter()).map(|(a, u)| a * u).sum::<f64>() + row.b;
                let want = -row.y[1] / self.brake_time;
                if now > want {
                    let step = (want - now) / norm2;
                    for (u, a) in u.iter_mut().zip(a) {
                        *u += step * a;
                    }
                    status.binding |= 1 << i.min(63);
                }
            }
        }
        Ok(status)
    }
}

invar_sdk::export_plugin!(SupervisorPlugin<{{Type}}>);
