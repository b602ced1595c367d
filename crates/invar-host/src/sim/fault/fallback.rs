//! The host's own supervisor, standing in for a faulted supervisor plugin: the library's exact
//! sampled-mode QP (`invar-supervisor`, linked into the host) on the frame's rows, with the
//! braking nominal. The arm then comes to rest inside the rows instead of braking blind
//! through them. Its prediction holds u over [`HORIZON`] ticks, so that on coarse sensing
//! (the usual reason a supervisor plugin fails) it does not amplify the noise; an answer
//! beyond `[limits] acceleration` is replaced by blind braking for that tick. It keeps within
//! what the actuators deliver (the frame's `input_limits`, which the host writes from the tick
//! after the fault on). Built at start-up; a step allocates nothing.

use invar_abi::{Frame, MAX_INPUTS, SupervisorStatus};
use invar_supervisor::{Discretization, InputLimit, MAX_LIMITS, MAX_ROWS, Mode, Row, Supervisor, SupervisorConfig};

/// Ticks over which the built-in supervisor's prediction holds u (`docs/robustness.md`).
pub(crate) const HORIZON: u32 = 10;

/// The built-in supervisor and its row buffer.
#[derive(Clone)]
pub(crate) struct Fallback {
    supervisor: Supervisor,
    rows: Box<[Row; MAX_ROWS]>,
}

impl Fallback {
    /// The built-in supervisor for `inputs` inputs at tick `dt`. The prediction integrates as
    /// the plant does: semi-implicit Euler with one plant step per tick, the zero-order hold
    /// (its limit) with several.
    pub fn new(inputs: usize, dt: f64, substeps: u32) -> Result<Fallback, invar_supervisor::SupervisorError> {
        let discretization = if substeps == 1 {
            Discretization::SemiImplicitEuler
        } else {
            Discretization::ZeroOrderHold
        };
        let config = SupervisorConfig {
            inputs,
            mode: Mode::Sampled {
                dt,
                discretization,
                horizon: HORIZON,
            },
            input_bounds: None,
            input_step: None,
        };
        Ok(Fallback {
            supervisor: Supervisor::new(config)?,
            rows: Box::new([Row::new1(-1.0, &[0.0], 0.0); MAX_ROWS]),
        })
    }

    /// u_corrected from `u_nominal` (the braking input) on the frame's rows, and the step's
    /// status; `None` (and `u_corrected` untouched) when the rows are malformed or the answer
    /// exceeds `limit` (the scene's `[limits] acceleration`) in some entry.
    pub fn supervise(
        &mut self,
        frame: &mut Frame,
        u_nominal: &[f64; MAX_INPUTS],
        limit: f64,
    ) -> Option<SupervisorStatus> {
        let n = invar_supervisor::abi::rows_from_frame(frame, &mut self.rows);
        let mut limits = [InputLimit::NONE; MAX_LIMITS];
        let l = invar_supervisor::abi::input_limits_from_frame(frame, &mut limits);
        let m = (frame.inputs as usize).min(MAX_INPUTS);
        let mut u = [0.0; MAX_INPUTS];
        let report = self
            .supervisor
            .step_within(&u_nominal[..m], &self.rows[..n], &limits[..l], &mut u[..m])
            .ok()?;
        if u[..m].iter().any(|v| v.is_nan() || v.abs() > limit) {
            return None;
        }
        frame.u_corrected = u;
        Some(invar_supervisor::abi::status(&report))
    }
}
