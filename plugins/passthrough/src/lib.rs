//! `passthrough`: a supervisor that leaves the nominal input alone, u_cor = u_nom.

use invar_sdk::{Context, Frame, Supervisor, SupervisorPlugin, fields};

/// The passthrough supervisor.
pub struct Passthrough;

/// No options.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {}

impl Supervisor for Passthrough {
    invar_sdk::stateless!();

    type Config = Config;
    const NAME: &'static core::ffi::CStr = c"passthrough";
    const READS: u64 = fields::U_NOMINAL;

    fn create(_: Config, _: &Context) -> Result<Self, invar_sdk::Error> {
        Ok(Passthrough)
    }

    fn supervise(&mut self, f: &Frame, u: &mut [f64]) -> Result<invar_sdk::abi::SupervisorStatus, invar_sdk::Error> {
        u.copy_from_slice(&f.u_nominal[..u.len()]);
        let status = invar_sdk::abi::SupervisorStatus {
            feasible: 1,
            proposition1: 1,
            phi_max: f64::NEG_INFINITY,
            ..Default::default()
        };
        Ok(status)
    }
}

invar_sdk::export_plugin!(SupervisorPlugin<Passthrough>);
