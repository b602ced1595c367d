//! `passthrough`: a supervisor that leaves the nominal input alone, u_cor = u_nom.

use invar_sdk::{Context, Frame, Plugin, PluginKind, RowSlot, fields};

/// The passthrough supervisor.
pub struct Passthrough;

/// No options.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {}

impl Plugin for Passthrough {
    type Config = Config;
    const NAME: &'static core::ffi::CStr = c"passthrough";
    const KIND: PluginKind = PluginKind::Supervisor;
    const READS: u64 = fields::U_NOMINAL;
    const WRITES: u64 = fields::U_CORRECTED;

    fn create(_: Config, _: &Context) -> Result<Self, String> {
        Ok(Passthrough)
    }

    fn tick(&mut self, f: &mut Frame, _: RowSlot, _: &Context) -> Result<(), String> {
        f.u_corrected = f.u_nominal;
        f.supervisor = invar_sdk::abi::SupervisorStatus {
            feasible: 1,
            proposition1: 1,
            phi_max: f64::NEG_INFINITY,
            ..Default::default()
        };
        Ok(())
    }
}

invar_sdk::export_plugin!(Passthrough);
