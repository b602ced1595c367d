//! Test plugin: one plane x₃ ≤ height (relative degree 2, γ = −10) with injectable faults.

use invar_sdk::testing::Faults;
use invar_sdk::{AbiRow, Context, Frame, Plugin, PluginKind, RowSlot, fields};

/// The plugin.
pub struct Faulty {
    faults: Faults,
    height: f64,
}

/// Config: the plane's height and the faults.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// Plane height (m).
    pub height: f64,
    /// Injected faults.
    #[serde(flatten)]
    pub faults: Faults,
}

impl Plugin for Faulty {
    type Config = Config;
    const NAME: &'static core::ffi::CStr = c"test-faulty-constraint";
    const KIND: PluginKind = PluginKind::Constraint;
    const READS: u64 = fields::STATE;
    const WRITES: u64 = fields::ROWS;

    fn create(c: Config, _: &Context) -> Result<Self, String> {
        c.faults.at_create()?;
        Ok(Faulty {
            faults: c.faults,
            height: c.height,
        })
    }

    fn row_names(&self) -> Vec<String> {
        vec!["ceiling".into()]
    }

    fn tick(&mut self, f: &mut Frame, slot: RowSlot, _: &Context) -> Result<(), String> {
        let nan = self.faults.at_tick(f.tick)?;
        let mut row = AbiRow {
            y: [f.state_position[2] - self.height, f.state_velocity[2], 0.0],
            degree: 2,
            has_hessian: 1,
            gamma: -10.0,
            ..AbiRow::EMPTY
        };
        row.a[2] = 1.0;
        if nan {
            row.y[0] = f64::NAN;
        }
        f.rows[slot.offset as usize] = row;
        Ok(())
    }
}

invar_sdk::export_plugin!(Faulty);
