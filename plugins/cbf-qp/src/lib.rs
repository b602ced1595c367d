//! `cbf-qp`: the high-order control-barrier-function baseline, y⁽ʳ⁾ ≤ −Σ eₖ(α) y⁽ʳ⁻ᵏ⁾ on every
//! row, solved by the same exact QP as the invariance supervisor.
//!
//! ```toml
//! [plugins.config]
//! alpha = [20.0, 20.0, 20.0]   # class-K gains α₁…α₃ (1/s)
//! ```

use invar_sdk::{Context, Frame, Plugin, PluginKind, RowSlot, fields};
use invar_supervisor::{MAX_ROWS, Mode, Row, Supervisor, SupervisorConfig};

/// The CBF-QP supervisor.
pub struct CbfQp {
    supervisor: Supervisor,
    rows: Box<[Row; MAX_ROWS]>,
}

/// The plugin's TOML table.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// Gains α₁, α₂, α₃ (1/s), positive.
    pub alpha: [f64; 3],
}

impl Plugin for CbfQp {
    type Config = Config;
    const NAME: &'static core::ffi::CStr = c"cbf-qp";
    const KIND: PluginKind = PluginKind::Supervisor;
    const READS: u64 = fields::STATE | fields::U_NOMINAL | fields::ROWS;
    const WRITES: u64 = fields::U_CORRECTED;

    fn create(config: Config, _: &Context) -> Result<Self, String> {
        let supervisor = Supervisor::new(SupervisorConfig {
            inputs: 3,
            mode: Mode::CbfQp { alpha: config.alpha },
            input_bounds: None,
        })
        .map_err(|e| format!("alpha: {e}"))?;
        Ok(CbfQp {
            supervisor,
            rows: Box::new([Row::new1(0.0, &[0.0], 0.0); MAX_ROWS]),
        })
    }

    fn tick(&mut self, f: &mut Frame, _: RowSlot, _: &Context) -> Result<(), String> {
        let n = invar_supervisor::abi::rows_from_frame(f, &mut self.rows);
        let mut u = [0.0; 3];
        let report = self
            .supervisor
            .step(&f.u_nominal, &self.rows[..n], &mut u)
            .map_err(|e| e.to_string())?;
        f.u_corrected = u;
        f.supervisor = invar_supervisor::abi::status(&report);
        Ok(())
    }
}

invar_sdk::export_plugin!(CbfQp);
