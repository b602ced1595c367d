//! The fault policy in one place: what the host does from a plugin's fault on, by kind
//! ([`decide`]), and the safe output that takes the plugin's place every tick after
//! ([`Simulation::safe_output`]). Two parts keep the arm inside its rows while it comes to
//! rest: a faulted set's last valid rows are carried along the supervised state by their own
//! local model ([`held`]), and a faulted supervisor is replaced by the host's built-in one
//! ([`fallback`]) on the braking nominal.
//!
//! | kind       | safe output                                   | the arm                        |
//! |------------|-----------------------------------------------|--------------------------------|
//! | reference  | its last valid reference, at rest             | goes on                        |
//! | nominal    | braking, −ṡ/τ                                 | braked, still supervised       |
//! | constraint | its last valid rows, carried                  | braked (`brake`) or goes on (`hold`), supervised |
//! | supervisor | the built-in supervisor on braking            | braked within the rows         |
//! | operator   | zero force                                    | goes on                        |
//!
//! An external plant's states are the host's input: when `[plant] max_missed` of them in a
//! row are missed or late ([`Simulation::plant_missed`]), the host brakes the arm to rest
//! within the rows for the rest of the run, as for a failed constraint set (the supervisor
//! on the braking nominal); when the plant stops answering beyond `[plant] timeout_s` the run
//! ends there. Both are faults of `plant` in the report.

mod fallback;
mod held;

pub(crate) use fallback::Fallback;
pub(crate) use held::State;

use crate::plant::Exchange;
use crate::scene::{ConstraintFault, Kind};
use crate::sim::{BRAKE_TIME_CONSTANT, Simulation};
use invar_abi::MAX_INPUTS;

/// What the host does from a plugin's fault on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Decision {
    /// The nominal input is replaced by braking from now on (the supervisor still acts).
    pub brakes: bool,
    /// What the report says the host does.
    pub action: &'static str,
}

/// The fault policy: the decision for a plugin of `kind` under the scene's `[faults]`.
pub(crate) fn decide(kind: Kind, constraint: ConstraintFault) -> Decision {
    let (brakes, action) = match (kind, constraint) {
        (Kind::Reference, _) => (false, "holding its last reference"),
        (Kind::Nominal, _) => (false, "nominal input replaced by braking, still supervised"),
        (Kind::Constraint, ConstraintFault::Brake) => (
            true,
            "its last valid rows carried along the state; the host brakes the arm to rest within the rows",
        ),
        (Kind::Constraint, ConstraintFault::Hold) => (
            false,
            "its last valid rows carried along the state ([faults] constraint = \"hold\"); run marked faulted",
        ),
        (Kind::Supervisor, _) => (
            true,
            "the host's built-in supervisor brakes the arm to rest within the rows",
        ),
        (Kind::Operator, _) => (false, "operator force set to zero"),
    };
    Decision { brakes, action }
}

impl Simulation {
    /// Plugin `s` failed with `message`: isolated for the rest of the run (its safe output
    /// from now on), the fault in the report. A failed constraint set is measured on the true
    /// state from now on, or unmeasured if it cannot be.
    pub(crate) fn fault(&mut self, s: usize, message: String) {
        let slot = &mut self.slots[s];
        slot.faulted = true;
        if slot.kind == Kind::Constraint {
            let (o, c) = (slot.instance.slot.offset as usize, slot.instance.slot.count as usize);
            if slot.instance.has_evaluate() {
                self.run.row_measured[o..o + c].fill(true);
                self.run.measuring = true;
            } else if self.run.unmeasured[s].is_none() {
                self.run.unmeasured[s] = Some((
                    self.frame.tick,
                    "faulted, and it offers no evaluate: its rows after the fault are not measured".into(),
                ));
            }
        }
        if slot.kind == Kind::Supervisor {
            // The built-in supervisor takes what the actuators deliver from the next tick on.
            self.run.writes_actuation = true;
        }
        let decision = decide(slot.kind, self.constraint_fault);
        self.run.braking |= decision.brakes;
        let action = decision.action;
        tracing::error!(plugin = %slot.name, tick = self.frame.tick, "{message}; {action}");
        self.run.faults.push(crate::report::Fault {
            tick: self.frame.tick,
            plugin: slot.name.clone(),
            message: format!("{message}; {action}"),
        });
    }

    /// An external plant's step brought a late state, missed ones, or none
    /// (`exchange`): from `[plant] max_missed` in a row on, the host brakes the arm to rest
    /// within the rows for the rest of the run; a session that ended ends the run. Each is one
    /// fault of `plant` in the report.
    pub(crate) fn plant_missed(&mut self, exchange: Exchange) {
        let Some(e) = self.plant.external() else {
            return;
        };
        let tick = self.frame.tick;
        let message = match exchange {
            // Said once: a caller that steps on after the end hears nothing more.
            Exchange::Ended if self.run.plant_ended => return,
            Exchange::Ended => format!(
                "{}: the run ends at tick {tick}",
                e.ended().unwrap_or("the session ended")
            ),
            Exchange::Next { missed, waits } if e.in_row() >= e.max_missed() && self.run.plant_braking.is_none() => {
                self.run.plant_braking = Some(tick);
                self.run.braking = true;
                format!(
                    "{} states missed or late in a row (max_missed {}; before state {}: {missed} missed, \
                     {waits} deadlines of {:.3} ms passed); the host brakes the arm to rest within the rows",
                    e.in_row(),
                    e.max_missed(),
                    e.seq(),
                    e.deadline().as_secs_f64() * 1e3
                )
            }
            Exchange::Next { .. } => return,
        };
        self.run.plant_ended |= exchange == Exchange::Ended;
        tracing::error!(tick, "plant: {message}");
        self.run.faults.push(crate::report::Fault {
            tick,
            plugin: "plant".into(),
            message,
        });
    }

    /// The safe output of faulted plugin `s`, in the frame in place of its own.
    pub(crate) fn safe_output(&mut self, s: usize) {
        let slot = &self.slots[s];
        let frame = &mut *self.frame;
        let m = (frame.inputs as usize).min(MAX_INPUTS);
        match slot.kind {
            Kind::Reference => {
                frame.reference_position = slot.backup_reference[0];
                frame.reference_velocity = [0.0; MAX_INPUTS];
                frame.reference_acceleration = [0.0; MAX_INPUTS];
            }
            Kind::Nominal => frame.u_nominal = brake(&frame.state_velocity, m),
            Kind::Constraint => {
                self.run.guard.restore_rows(frame, slot.instance.slot);
                let (o, c) = (slot.instance.slot.offset as usize, slot.instance.slot.count as usize);
                let now = [frame.state_position, frame.state_velocity];
                let c = c.min((frame.row_count as usize).saturating_sub(o));
                held::carry_rows(&mut frame.rows[o..o + c], &self.run.rows_state, &now, self.dt, m);
            }
            Kind::Supervisor => {
                let u_nom = brake(&frame.state_velocity, m);
                match self.run.fallback.supervise(frame, &u_nom, self.limits.acceleration) {
                    Some(status) => frame.supervisor = status,
                    // Rows the library refuses, or an answer beyond the limits: brake blind.
                    None => {
                        frame.u_corrected = u_nom;
                        frame.supervisor.feasible = 0;
                    }
                }
            }
            Kind::Operator => frame.operator_force = [0.0; 3],
        }
    }
}

/// The host's braking input on a supervised state of velocity `v` (`inputs` entries):
/// u = −v / [`BRAKE_TIME_CONSTANT`].
pub(crate) fn brake(v: &[f64; MAX_INPUTS], inputs: usize) -> [f64; MAX_INPUTS] {
    let mut out = [0.0; MAX_INPUTS];
    for i in 0..inputs.min(MAX_INPUTS) {
        out[i] = -v[i] / BRAKE_TIME_CONSTANT;
    }
    out
}
