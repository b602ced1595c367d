//! Violations measured on the plant's true state after every plant step, when the rows the
//! supervisor sees are not already that: encoders, an estimated velocity, a predicted state
//! or plant substeps (`Simulation::measures_truth`). The constraint sets are evaluated with
//! their pure `evaluate` (no state advances) on a scratch frame holding the true state; the
//! controller never sees it.

use crate::run::Simulation;
use crate::scene::{Kind, Supervised};
use crate::stats::report_y;
use crate::tick::write_robot;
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
    /// Measures the true state after plant step `j` of `k` in this tick (`j == k`: the next
    /// sampling instant). Allocation-free.
    pub(crate) fn measure(&mut self, j: u32, k: u32) {
        let n = self.model.dof();
        let mut q = [0.0; MAX_DOF];
        let mut qd = [0.0; MAX_DOF];
        q[..n].copy_from_slice(self.plant.q());
        qd[..n].copy_from_slice(self.plant.qd());
        self.model.evaluate(&q[..n], &qd[..n], &mut self.truth);
        let sc = &mut *self.scratch;
        // Everything but the rows, so that no field can be forgotten; then the true state.
        sc.clone_from_head(&self.frame);
        sc.time = self.plant.time();
        write_robot(sc, &self.truth, &q, &qd, n);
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
                self.evaluate_rows(Stat::Reference);
                let sc = &mut *self.scratch;
                let (p, w) = (sc.tool_position, sc.tool_velocity);
                sc.state_position = [0.0; MAX_INPUTS];
                sc.state_velocity = [0.0; MAX_INPUTS];
                sc.state_position[..3].copy_from_slice(&p);
                sc.state_velocity[..3].copy_from_slice(&w);
            }
        }
        self.evaluate_rows(into);
    }

    /// Every healthy constraint set's rows on the scratch frame, into the statistic `into`.
    pub(crate) fn evaluate_rows(&mut self, into: Stat) {
        let sc = &mut *self.scratch;
        for slot in self
            .slots
            .iter_mut()
            .filter(|s| s.kind == Kind::Constraint && !s.faulted)
        {
            if let Some(Ok(())) = slot.instance.evaluate(sc) {
                let (o, c) = (slot.instance.slot.offset as usize, slot.instance.slot.count as usize);
                for i in o..o + c {
                    let y = report_y(&sc.rows[i]);
                    let st = &mut self.run.rows[i];
                    let stat = match into {
                        Stat::Sample => &mut st.max_y,
                        Stat::Between => &mut st.max_y_between,
                        Stat::Reference => &mut st.max_y_reference,
                    };
                    *stat = stat.max(y);
                }
            }
        }
    }
}
