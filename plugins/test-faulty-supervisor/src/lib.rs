//! Test plugin: the sampled invariance supervisor (semi-implicit Euler prediction, as the
//! plant integrates with one substep) with injectable faults: until its fault it supervises the
//! frame's rows, so that what a test measures after the fault is the host's answer to it.
//!
//! ```toml
//! [plugins.config]
//! fault = "value"     # see invar_sdk::testing::FaultKind
//! value = 1e300
//! from_tick = 100
//! ```

use invar_sdk::testing::Faults;
use invar_sdk::{Context, Frame, Plugin, PluginKind, RowSlot, fields};
use invar_supervisor::{Discretization, MAX_ROWS, Mode, Row, Supervisor, SupervisorConfig};

/// The plugin.
pub struct Faulty {
    faults: Faults,
    supervisor: Supervisor,
    rows: Box<[Row; MAX_ROWS]>,
}

impl Plugin for Faulty {
    type Config = Faults;
    const NAME: &'static core::ffi::CStr = c"test-faulty-supervisor";
    const KIND: PluginKind = PluginKind::Supervisor;
    const READS: u64 = fields::TIME | fields::STATE | fields::U_NOMINAL | fields::ROWS;
    const WRITES: u64 = fields::U_CORRECTED;

    fn create(faults: Faults, ctx: &Context) -> Result<Self, invar_sdk::Error> {
        faults.at_create()?;
        let mode = Mode::Sampled {
            dt: ctx.info().dt,
            discretization: Discretization::SemiImplicitEuler,
            horizon: 1,
        };
        let supervisor = Supervisor::new(SupervisorConfig {
            inputs: ctx.inputs(),
            mode,
            input_bounds: None,
            input_step: None,
        })
        .map_err(|e| e.to_string())?;
        Ok(Faulty {
            faults,
            supervisor,
            rows: invar_sdk::array_on_heap(Row::new1(-1.0, &[0.0], 0.0)),
        })
    }

    fn tick(&mut self, f: &mut Frame, _: RowSlot, ctx: &Context) -> Result<(), invar_sdk::Error> {
        if let Some(x) = self.faults.at_tick(f.tick)? {
            f.u_corrected = [x; invar_sdk::MAX_INPUTS];
            return Ok(());
        }
        let n = invar_supervisor::abi::rows_from_frame(f, &mut self.rows);
        let m = ctx.inputs();
        let mut u = [0.0; invar_sdk::MAX_INPUTS];
        let report = self
            .supervisor
            .step(&f.u_nominal[..m], &self.rows[..n], &mut u[..m])
            .map_err(|e| e.to_string())?;
        f.u_corrected = u;
        f.supervisor = invar_supervisor::abi::status(&report);
        Ok(())
    }
}

invar_sdk::export_plugin!(Faulty);
