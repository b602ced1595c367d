//! `cbf-qp`: the high-order control-barrier-function baseline, y⁽ʳ⁾ ≤ −Σ eₖ(α) y⁽ʳ⁻ᵏ⁾ on every
//! row, solved by the same exact QP as the invariance supervisor.
//!
//! ```toml
//! [plugins.config]
//! alpha = [20.0, 20.0, 20.0]   # class-K gains α₁…α₃ (1/s)
//! ```

use invar_sdk::{Context, Frame, Supervisor as SupervisorKind, SupervisorPlugin, fields};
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

impl SupervisorKind for CbfQp {
    type Config = Config;
    const NAME: &'static core::ffi::CStr = c"cbf-qp";
    const READS: u64 = fields::STATE | fields::U_NOMINAL | fields::ROWS;

    fn create(config: Config, ctx: &Context) -> Result<Self, invar_sdk::Error> {
        let supervisor = Supervisor::new(SupervisorConfig {
            inputs: ctx.inputs(),
            mode: Mode::CbfQp { alpha: config.alpha },
            input_bounds: None,
            input_step: None,
        })
        .map_err(|e| format!("alpha: {e}"))?;
        Ok(CbfQp {
            supervisor,
            rows: invar_sdk::array_on_heap(Row::new1(0.0, &[0.0], 0.0)),
        })
    }

    fn supervise(&mut self, f: &Frame, u: &mut [f64]) -> Result<invar_sdk::abi::SupervisorStatus, invar_sdk::Error> {
        let n = invar_supervisor::abi::rows_from_frame(f, &mut self.rows);
        let m = u.len();
        let report = self
            .supervisor
            .step(&f.u_nominal[..m], &self.rows[..n], u)
            .map_err(|e| e.to_string())?;
        Ok(invar_supervisor::abi::status(&report))
    }

    fn save_state(&self, out: &mut Vec<u8>) -> Result<(), Option<String>> {
        out.extend_from_slice(&self.supervisor.save_state());
        Ok(())
    }

    fn load_state(&mut self, bytes: &[u8]) -> Result<(), Option<String>> {
        self.supervisor.load_state(bytes).map_err(|e| Some(e.to_string()))
    }
}

invar_sdk::export_plugin!(SupervisorPlugin<CbfQp>);
