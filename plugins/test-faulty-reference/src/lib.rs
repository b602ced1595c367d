//! Test plugin: a reference holding a fixed point at rest, with injectable faults (NaN or a
//! value such as 1e300 in its position).

use invar_sdk::testing::Faults;
use invar_sdk::{Context, Frame, Plugin, PluginKind, RowSlot, fields};

/// The plugin.
pub struct Faulty {
    faults: Faults,
    point: [f64; 3],
}

/// Config: the point and the faults.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// The reference position (m).
    pub point: [f64; 3],
    /// Injected faults (NaN or `value` go into the position).
    #[serde(flatten)]
    pub faults: Faults,
}

impl Plugin for Faulty {
    type Config = Config;
    const NAME: &'static core::ffi::CStr = c"test-faulty-reference";
    const KIND: PluginKind = PluginKind::Reference;
    const READS: u64 = fields::TIME;
    const WRITES: u64 = fields::REFERENCE;

    fn create(c: Config, _: &Context) -> Result<Self, invar_sdk::Error> {
        c.faults.at_create()?;
        Ok(Faulty {
            faults: c.faults,
            point: c.point,
        })
    }

    fn tick(&mut self, f: &mut Frame, _: RowSlot, _: &Context) -> Result<(), invar_sdk::Error> {
        let p = match self.faults.at_tick(f.tick)? {
            Some(x) => [x; 3],
            None => self.point,
        };
        f.reference_position = [0.0; invar_sdk::MAX_INPUTS];
        f.reference_position[..3].copy_from_slice(&p);
        f.reference_velocity = [0.0; invar_sdk::MAX_INPUTS];
        f.reference_acceleration = [0.0; invar_sdk::MAX_INPUTS];
        Ok(())
    }
}

invar_sdk::export_plugin!(Faulty);
