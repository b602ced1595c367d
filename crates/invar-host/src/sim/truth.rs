//! Violations measured on the plant's true state after every plant step, when the rows the
//! supervisor sees are not already that (encoders, an estimated velocity, a predicted state
//! or plant substeps: `Simulation::measures_truth`), and for every constraint set that has
//! faulted (its rows in the frame are carried by the fault policy; the plant goes on). The sets are evaluated with
//! their pure `evaluate` (no state advances; over the worker protocol for a process-isolated
//! set) on a scratch frame holding the true state; the controller never sees it. An
//! `evaluate` that fails or gives a non-finite y is a fault of its set, whose rows are then
//! "unmeasured" from that tick on (in the report and the summary's headline).

use crate::measure::rows::RowStats;
use crate::scene::{Kind, Supervised};
use crate::sim::Simulation;
use crate::sim::tick::write_robot;
use invar_abi::{MAX_DOF, MAX_INPUTS};

/// Which statistic a measurement feeds.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum Stat {
    /// The real coordinates at a sampling instant.
    Sample,
    /// The real coordinates between two samples.
    Between,
    /// The supervised reference x_d (Fig. 6 scenes), at and between samples.
    Reference,
}

impl Simulation {
    /// The scratch frame on the plant's true state now: the frame's head (everything but the
    /// rows, so that no field can be forgotten), then the model at the plant's q, q̇ in its
    /// robot fields and the plant's time. Returns the true q, q̇. Allocation-free.
    pub(crate) fn truth_frame(&mut self) -> ([f64; MAX_DOF], [f64; MAX_DOF]) {
        let n = self.model.dof();
        let mut q = [0.0; MAX_DOF];
        let mut qd = [0.0; MAX_DOF];
        q[..n].copy_from_slice(self.plant.q());
        qd[..n].copy_from_slice(self.plant.qd());
        self.model.evaluate(&q[..n], &qd[..n], &mut self.truth);
        let sc = &mut *self.scratch;
        sc.clone_from_head(&self.frame);
        sc.time = self.plant.time();
        write_robot(sc, &self.truth, &q, &qd, n);
        (q, qd)
    }

    /// Measures the true state after plant step `j` of `k` in this tick (`j == k`: the next
    /// sampling instant). Allocation-free.
    pub(crate) fn measure(&mut self, j: u32, k: u32) {
        let n = self.model.dof();
        let (q, qd) = self.truth_frame();
        let sc = &mut *self.scratch;
        let into = if j == k { Stat::Sample } else { Stat::Between };
        match self.supervised {
            Supervised::Tool => {
                sc.state_position[..3].copy_from_slice(&sc.tool_position);
                sc.state_velocity[..3].copy_from_slice(&sc.tool_velocity);
            }
            Supervised::Joints => {
                sc.state_position[..n].copy_from_slice(&q[..n]);
                sc.state_velocity[..n].copy_from_slice(&qd[..n]);
            }
            Supervised::Reference => {
                // x_d between samples: the exact double integrator from this tick's (x_d, ẋ_d)
                // under its held input; at the sample, the host's own x_d.
                let (x, v) = if j == k {
                    (self.run.reference.x_d.into(), self.run.reference.v_d.into())
                } else {
                    let h = self.dt * f64::from(j) / f64::from(k);
                    let (x0, v0, u) = (
                        &self.frame.state_position,
                        &self.frame.state_velocity,
                        &self.frame.u_corrected,
                    );
                    let mut x = [0.0; 3];
                    let mut v = [0.0; 3];
                    for i in 0..3 {
                        x[i] = x0[i] + v0[i] * h + 0.5 * u[i] * h * h;
                        v[i] = v0[i] + u[i] * h;
                    }
                    (x, v)
                };
                sc.state_position[..3].copy_from_slice(&x);
                sc.state_velocity[..3].copy_from_slice(&v);
                self.evaluate_rows(Stat::Reference, true);
                let sc = &mut *self.scratch;
                let (p, w) = (sc.tool_position, sc.tool_velocity);
                sc.state_position = [0.0; MAX_INPUTS];
                sc.state_velocity = [0.0; MAX_INPUTS];
                sc.state_position[..3].copy_from_slice(&p);
                sc.state_velocity[..3].copy_from_slice(&w);
            }
        }
        self.evaluate_rows(into, true);
    }

    /// The rows of the constraint sets whose figures come from the measurement (`measured`:
    /// `row_measured`; else the healthy sets whose figures are the tick's, for the Fig. 6 real
    /// coordinates) on the scratch frame, into the statistic `into`. A failed `evaluate` or a
    /// non-finite y ends the set's measurement and faults it. Allocation-free but for that.
    pub(crate) fn evaluate_rows(&mut self, into: Stat, measured: bool) {
        let cartesian = self.supervised != Supervised::Joints;
        let pick: fn(&mut RowStats) -> &mut f64 = match into {
            Stat::Sample => |s| &mut s.max_y,
            Stat::Between => |s| &mut s.max_y_between,
            Stat::Reference => |s| &mut s.max_y_reference,
        };
        for s in 0..self.slots.len() {
            let slot = &mut self.slots[s];
            let (o, c) = (slot.instance.slot.offset as usize, slot.instance.slot.count as usize);
            if slot.kind != Kind::Constraint
                || c == 0
                || self.run.unmeasured[s].is_some()
                || self.run.row_measured[o] != measured
                || (!measured && slot.faulted)
            {
                continue;
            }
            let failure = match slot.instance.evaluate(&mut self.scratch) {
                None => continue,
                Some(Err(e)) => Some(format!("its evaluate on the plant's true state failed: {e}")),
                Some(Ok(())) => (o..o + c).find(|&i| !self.scratch.rows[i].y[0].is_finite()).map(|i| {
                    format!(
                        "its evaluate on the plant's true state gave y = {} for row {}",
                        self.scratch.rows[i].y[0],
                        i - o
                    )
                }),
            };
            if let Some(message) = failure {
                self.measurement_failed(s, message);
                continue;
            }
            for i in o..o + c {
                let r = &self.scratch.rows[i];
                self.run.rows[i].count(r, r.y[0], cartesian, pick);
            }
        }
    }

    /// Set `s` could not be measured: its rows are unmeasured from this tick on, and the set
    /// is faulted (the fault policy's decision, `Simulation::fault`) unless it already was.
    fn measurement_failed(&mut self, s: usize, message: String) {
        self.run.unmeasured[s] = Some((self.frame.tick, message.clone()));
        if !self.slots[s].faulted {
            self.fault(s, message);
        }
    }
}
