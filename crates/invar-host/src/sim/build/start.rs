//! The state a run starts from: everything a tick changes besides the plant, the frames and
//! the plugins, at the initial state.

use super::plugins::Plugins;
use super::state::Start;
use crate::error::{HostError, Location};
use crate::measure::rows::RowStats;
use crate::measure::unit::RowUnit;
use crate::scene::{Kind, Scene};
use crate::sim::RunState;
use crate::sim::actuation::ReferenceState;
use invar_abi::check::FrameGuard;
use invar_abi::{Frame, MAX_INPUTS, MAX_ROWS, fields};
use invar_model::rac::RacOutput;
use invar_model::{Dynamics, Model};
use nalgebra::Vector3;

/// The run state at `start` (the sensors and the clearance statistics left at their defaults
/// for the caller to fill); `measures_truth`: the rows are measured on the true state after
/// every plant step.
pub(super) fn run_state(
    scene: &Scene,
    start: &Start,
    model: &Model,
    plugins: &Plugins,
    frame: &Frame,
    measures_truth: bool,
) -> Result<RunState, HostError> {
    let f = &scene.file;
    let mut dynamics = Dynamics::default();
    model.evaluate(&start.q, &start.qd, &mut dynamics);
    let slots = &plugins.slots;
    let mut row_measured = [false; MAX_ROWS];
    for s in slots.iter().filter(|s| s.kind == Kind::Constraint) {
        let (o, c) = (s.instance.slot.offset as usize, s.instance.slot.count as usize);
        row_measured[o..o + c].fill(measures_truth && s.instance.has_evaluate());
        if measures_truth && !s.instance.has_evaluate() {
            tracing::warn!(
                plugin = %s.name,
                "its rows cannot be evaluated on the plant's true state (it offers no \
                 evaluate): their figures are on the sensed state, at the samples only \
                 (marked `sensed` in the report)"
            );
        }
    }
    let kinds: Vec<_> = slots.iter().map(|s| (s.kind, s.instance.reads)).collect();
    let inputs = frame.inputs as usize;
    let substeps = f.plant.substeps.unwrap_or(1);
    let fallback = crate::sim::fault::Fallback::new(inputs, f.dt, substeps).map_err(|e| HostError::Scene {
        at: Location::file(&scene.path),
        message: format!("the host's built-in supervisor: {e}"),
    })?;
    Ok(RunState {
        clearance: Default::default(),
        reference: ReferenceState {
            x_d: dynamics.position,
            v_d: Vector3::zeros(),
            inner_sq: 0.0,
            work_net: 0.0,
            work_positive: 0.0,
        },
        dynamics,
        rac_out: RacOutput::default(),
        force_sensor: None,
        velocity: None,
        delay: crate::sim::delay::Delay::new(f.control.delay_ticks.unwrap_or(0)),
        guard: FrameGuard::new(frame, &kinds),
        row_unit: [RowUnit::Other; MAX_ROWS],
        rows: [RowStats::EMPTY; MAX_ROWS],
        prev_binding: 0,
        tracking_sq: 0.0,
        tracking_n: 0,
        last_supervisor_us: 0.0,
        infeasible_ticks: 0,
        unsettled_ticks: 0,
        saturated_ticks: 0,
        singular_ticks: 0,
        max_active: 0,
        faults: Vec::new(),
        unattributed_reported: false,
        plant_braking: None,
        plant_ended: false,
        braking: false,
        // The actuation bounds cost a torque map per tick: only for a plugin that reads them.
        writes_actuation: slots.iter().any(|s| s.instance.reads & fields::ACTUATION != 0),
        row_measured,
        measuring: measures_truth,
        unmeasured: vec![None; slots.len()],
        joints: crate::measure::joints::EMPTY,
        rows_state: [[0.0; MAX_INPUTS]; 2],
        fallback,
        command: Default::default(),
    })
}
