//! Test plugin: one plane x₃ ≤ height (relative degree 2, γ = −10) with injectable faults: NaN
//! or a value in y, a wrong degree or γ, NaN in another set's row; and lies for the report: a
//! declared unit or scale, an `evaluate` (the host's measurement on the true state) that fails
//! or gives NaN.

use invar_sdk::testing::Faults;
use invar_sdk::{AbiRow, Context, Frame, Plugin, PluginKind, RowSlot, fields};

/// The plugin.
pub struct Faulty {
    faults: Faults,
    height: f64,
    degree: Option<u32>,
    gamma: Option<f64>,
    spoil_row: Option<usize>,
    unit: u32,
    scale: f64,
    evaluate_fault: Option<String>,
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
    /// The unit to declare (an `invar_abi::units` value; default metres).
    #[serde(default = "metre")]
    pub unit: u32,
    /// The scale to declare (default 1: y is the distance).
    #[serde(default = "one")]
    pub scale: f64,
    /// `evaluate` misbehaves from the faults' tick on: `"error"` or `"nan"`.
    pub evaluate_fault: Option<String>,
}

fn metre() -> u32 {
    invar_sdk::abi::units::METRE
}

fn one() -> f64 {
    1.0
}

impl Plugin for Faulty {
    type Config = Config;
    const NAME: &'static core::ffi::CStr = c"test-faulty-constraint";
    const KIND: PluginKind = PluginKind::Constraint;
    const READS: u64 = fields::STATE;
    const WRITES: u64 = fields::ROWS;

    const EVALUATES: bool = true;

    fn create(c: Config, _: &Context) -> Result<Self, invar_sdk::Error> {
        c.faults.at_create()?;
        if let Some(f) = c.evaluate_fault.as_deref().filter(|f| !["error", "nan"].contains(f)) {
            return Err(invar_sdk::error!("evaluate_fault: `{f}` is not one of error, nan"));
        }
        Ok(Faulty {
            faults: c.faults,
            height: c.height,
            degree: c.degree,
            gamma: c.gamma,
            spoil_row: c.spoil_row,
            unit: c.unit,
            scale: c.scale,
            evaluate_fault: c.evaluate_fault,
        })
    }

    fn row_names(&self) -> Vec<String> {
        vec!["ceiling".into()]
    }

    fn tick(&mut self, f: &mut Frame, slot: RowSlot, _: &Context) -> Result<(), invar_sdk::Error> {
        let value = self.faults.at_tick(f.tick)?;
        let now = f.tick >= self.faults.from_tick;
        let mut row = self.row(f);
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

    fn evaluate(&self, f: &mut Frame, slot: RowSlot, _: &Context) -> Result<(), invar_sdk::Error> {
        let mut row = self.row(f);
        if f.tick >= self.faults.from_tick {
            match self.evaluate_fault.as_deref() {
                Some("error") => return Err("injected error in evaluate".into()),
                Some(_) => row.y[0] = f64::NAN,
                None => {}
            }
        }
        f.rows[slot.offset as usize] = row;
        Ok(())
    }
}

impl Faulty {
    /// The plane's honest row at `f`'s state, with the declared unit and scale.
    fn row(&self, f: &Frame) -> AbiRow {
        let mut row = AbiRow {
            y: [f.state_position[2] - self.height, f.state_velocity[2], 0.0],
            degree: 2,
            has_hessian: 1,
            gamma: -10.0,
            unit: self.unit,
            scale: self.scale,
            ..AbiRow::EMPTY
        };
        row.a[2] = 1.0;
        row
    }
}

invar_sdk::export_plugin!(Faulty);
