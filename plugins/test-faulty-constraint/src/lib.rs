//! Test plugin: one plane x₃ ≤ height (relative degree 2, γ = −10) with injectable faults: NaN
//! or a value in y, a wrong degree or γ, NaN in another set's row.

use invar_sdk::testing::Faults;
use invar_sdk::{AbiRow, Context, Frame, Plugin, PluginKind, RowSlot, fields};

/// The plugin.
pub struct Faulty {
    faults: Faults,
    height: f64,
    degree: Option<u32>,
    gamma: Option<f64>,
    spoil_row: Option<usize>,
}

/// Config: the plane's height and the faults.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// Plane height (m).
    pub height: f64,
    /// Injected faults (NaN or `value` go into y).
    #[serde(flatten)]
    pub faults: Faults,
    /// A relative degree to write instead of 2 (from the faults' tick on).
    pub degree: Option<u32>,
    /// A γ to write instead of −10 (from the faults' tick on).
    pub gamma: Option<f64>,
    /// A frame row (another set's) to write NaN into (from the faults' tick on).
    pub spoil_row: Option<usize>,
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
            degree: c.degree,
            gamma: c.gamma,
            spoil_row: c.spoil_row,
        })
    }

    fn row_names(&self) -> Vec<String> {
        vec!["ceiling".into()]
    }

    fn tick(&mut self, f: &mut Frame, slot: RowSlot, _: &Context) -> Result<(), String> {
        let value = self.faults.at_tick(f.tick)?;
        let now = f.tick >= self.faults.from_tick;
        let mut row = AbiRow {
            y: [f.state_position[2] - self.height, f.state_velocity[2], 0.0],
            degree: 2,
            has_hessian: 1,
            gamma: -10.0,
            ..AbiRow::EMPTY
        };
        row.a[2] = 1.0;
        if let Some(x) = value {
            row.y[0] = x;
        }
        if now {
            row.degree = self.degree.unwrap_or(row.degree);
            row.gamma = self.gamma.unwrap_or(row.gamma);
            if let Some(r) = self.spoil_row {
                f.rows[r].y[0] = f64::NAN;
            }
        }
        f.rows[slot.offset as usize] = row;
        Ok(())
    }
}

invar_sdk::export_plugin!(Faulty);
