//! `box-cosine-floor`: the paper's haptic environment (section V-B, typos fixed) as six rows on
//! the supervised position. Parameters: see [`invar_constraints::BoxCosineFloor`].

use invar_constraints::BoxCosineFloor;
use invar_sdk::{Context, Frame, Plugin, PluginKind, RowSlot, fields};
use invar_supervisor::Row;

/// The constraint set with its resolved γ.
pub struct Floor {
    set: BoxCosineFloor,
    gamma: [f64; 6],
    rows: [Row; 6],
}

impl Plugin for Floor {
    type Config = BoxCosineFloor;
    const NAME: &'static core::ffi::CStr = c"box-cosine-floor";
    const KIND: PluginKind = PluginKind::Constraint;
    const READS: u64 = fields::STATE;
    const WRITES: u64 = fields::ROWS;

    fn create(set: BoxCosineFloor, _: &Context) -> Result<Self, String> {
        let gamma = set.validate().map_err(|e| e.to_string())?;
        Ok(Floor {
            set,
            gamma,
            rows: [Row::new1(0.0, &[0.0], 0.0); 6],
        })
    }

    fn row_names(&self) -> Vec<String> {
        BoxCosineFloor::NAMES.iter().map(|s| s.to_string()).collect()
    }

    fn tick(&mut self, f: &mut Frame, slot: RowSlot, _: &Context) -> Result<(), String> {
        self.set
            .rows(&self.gamma, f.state_position, f.state_velocity, &mut self.rows);
        for (k, r) in self.rows.iter().enumerate() {
            f.rows[slot.offset as usize + k] = invar_supervisor::abi::row_to_abi(r);
        }
        Ok(())
    }
}

invar_sdk::export_plugin!(Floor);
