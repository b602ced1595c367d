//! A constraint-set plugin for any [`PositionSet`] (feature `plugin`): the set's rows on the
//! supervised position, written into the plugin's slot of the frame.

use crate::PositionSet;
use invar_sdk::{AbiRow, Constraint, Context, Frame, fields};
use invar_supervisor::Row;

/// The constraint set `S` as a plugin: export it with
/// `invar_sdk::export_plugin!(invar_sdk::ConstraintPlugin<SetPlugin<S>>)`.
pub struct SetPlugin<S: PositionSet> {
    set: S,
    gamma: [f64; 6],
    rows: [Row; 6],
}

impl<S: PositionSet> Constraint for SetPlugin<S> {
    invar_sdk::stateless!();

    type Config = S;
    const NAME: &'static core::ffi::CStr = S::PLUGIN;
    const READS: u64 = fields::STATE;

    fn create(set: S, _: &Context) -> Result<Self, String> {
        let gamma = set.checked_gamma().map_err(|e| e.to_string())?;
        Ok(SetPlugin {
            set,
            gamma,
            rows: [Row::new1(0.0, &[0.0], 0.0); 6],
        })
    }

    fn row_names(&self) -> Vec<String> {
        S::names().iter().map(|s| s.to_string()).collect()
    }

    fn rows(&mut self, f: &Frame, out: &mut [AbiRow]) -> Result<(), String> {
        self.set
            .write_rows(&self.gamma, f.state_position, f.state_velocity, &mut self.rows);
        for (o, r) in out.iter_mut().zip(&self.rows) {
            *o = invar_supervisor::abi::row_to_abi(r);
        }
        Ok(())
    }
}
