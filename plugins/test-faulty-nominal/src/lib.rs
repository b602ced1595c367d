//! Test plugin: a nominal controller (u_nom = 0) with injectable faults.

use invar_sdk::testing::Faults;
use invar_sdk::{Context, Frame, Plugin, PluginKind, RowSlot, fields};

/// The plugin.
pub struct Faulty(Faults);

impl Plugin for Faulty {
    type Config = Faults;
    const NAME: &'static core::ffi::CStr = c"test-faulty-nominal";
    const KIND: PluginKind = PluginKind::Nominal;
    const READS: u64 = fields::TIME;
    const WRITES: u64 = fields::U_NOMINAL;

    fn create(c: Faults, _: &Context) -> Result<Self, invar_sdk::Error> {
        c.at_create()?;
        Ok(Faulty(c))
    }

    fn tick(&mut self, f: &mut Frame, _: RowSlot, _: &Context) -> Result<(), invar_sdk::Error> {
        f.u_nominal = match self.0.at_tick(f.tick)? {
            Some(x) => [x; invar_sdk::MAX_INPUTS],
            None => [0.0; invar_sdk::MAX_INPUTS],
        };
        Ok(())
    }
}

invar_sdk::export_plugin!(Faulty);
