//! The [`Report`] of a run, from the statistics the ticks gathered.

use crate::measure::rows::RowStats;
use crate::measure::unit::RowUnit;
use crate::report::{
    ConstraintReport, CorrectiveWork, ExternalPlantReport, RealtimeReport, Report, SENSED, TRUE_STATE, UNMEASURED,
};
use crate::scene::Supervised;
use crate::sim::Simulation;

/// The bounds of the report's lateness histogram (µs).
const LATENESS_BOUNDS_US: [f64; 13] = [1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0, 1e3, 2e3, 5e3, 1e4];

impl Simulation {
    /// Per row, where its figure comes from ([`ConstraintReport::measured_on`]).
    fn rows_measured_on(&self) -> [&'static str; invar_abi::MAX_ROWS] {
        let mut on = [TRUE_STATE; invar_abi::MAX_ROWS];
        for (s, slot) in self.slots.iter().enumerate() {
            let (o, c) = (slot.instance.slot.offset as usize, slot.instance.slot.count as usize);
            if slot.kind != crate::scene::Kind::Constraint || c == 0 {
                continue;
            }
            for (i, v) in on.iter_mut().enumerate().skip(o).take(c) {
                *v = if self.run.unmeasured[s].is_some() {
                    UNMEASURED
                } else if self.measures_truth && !self.run.row_measured[i] {
                    SENSED
                } else {
                    TRUE_STATE
                };
            }
        }
        on
    }

    /// The sets not measured from some tick on.
    fn unmeasured_report(&self) -> Vec<crate::report::Unmeasured> {
        self.slots
            .iter()
            .zip(&self.run.unmeasured)
            .filter_map(|(slot, u)| {
                u.as_ref().map(|(tick, reason)| crate::report::Unmeasured {
                    set: slot.name.clone(),
                    since_tick: *tick,
                    reason: reason.clone(),
                })
            })
            .collect()
    }

    /// Statistics on the rows the supervisor saw this tick: which bind, and, where they are
    /// on the true state (exact sensing, one plant step per tick) or a set cannot be
    /// evaluated, their values (in Fig. 6 scenes also the same rows on the robot's real
    /// coordinates). Otherwise the values come from [`Simulation::measure`].
    pub(crate) fn record_rows(&mut self) {
        let fr = &*self.frame;
        let count = fr.row_count as usize;
        let binding = fr.supervisor.binding;
        self.run.infeasible_ticks += (fr.supervisor.feasible == 0) as u64;
        self.run.unsettled_ticks += (fr.supervisor.unsettled != 0) as u64;
        self.run.max_active = self.run.max_active.max(binding.count_ones());
        let reference_mode = self.supervised == Supervised::Reference;
        let cartesian = self.supervised != Supervised::Joints;
        for i in 0..count {
            let r = &fr.rows[i];
            self.run.row_unit[i] = RowUnit::of(r);
            let st = &mut self.run.rows[i];
            if !self.run.row_measured[i] {
                if reference_mode {
                    st.count(r, r.y[0], cartesian, |s| &mut s.max_y_reference);
                } else {
                    st.count(r, r.y[0], cartesian, |s| &mut s.max_y);
                }
            }
            let bit = 1u64 << i;
            if binding & bit != 0 {
                st.active_ticks += 1;
                if self.run.prev_binding & bit == 0 {
                    st.activations += 1;
                }
            }
        }
        self.run.prev_binding = binding;
        if reference_mode && !self.measures_truth {
            self.record_real_rows();
        }
    }

    /// Fig. 6 scenes: the same constraints on the robot's real coordinates. Every constraint set
    /// is evaluated (its pure `evaluate`, no state advances) on a copy of the frame whose
    /// supervised state is the tool's; control is unaffected.
    fn record_real_rows(&mut self) {
        let fr = &*self.frame;
        let sc = &mut *self.scratch;
        // Everything but the rows, so that no field can be forgotten.
        sc.clone_from_head(fr);
        sc.state_position[..3].copy_from_slice(&fr.tool_position);
        sc.state_velocity[..3].copy_from_slice(&fr.tool_velocity);
        self.evaluate_rows(crate::sim::truth::Stat::Sample, false);
    }

    /// The report of the ticks run so far.
    pub fn report(&self, wall_time_s: f64) -> Report {
        let ticks = self.frame.tick;
        // An external plant's time is its steps: more than the host's ticks when states went
        // unanswered.
        let steps = self.plant.external().map_or(ticks, |e| e.seq());
        let sim = steps as f64 * self.dt;
        let reference_mode = self.supervised == Supervised::Reference;
        let between = self.substeps > 1;
        let (constraints, sensed_rows) = self.constraint_reports();
        let inner_loop_rmse_m =
            (reference_mode && ticks > 0).then(|| (self.run.reference.inner_sq / ticks as f64).sqrt());
        let max_active = self.run.max_active;
        let max_reference = (0..self.row_names.len())
            .map(|i| self.run.rows[i].max_y_reference)
            .fold(0.0f64, f64::max);
        let max_violation = |unit: RowUnit, of: fn(&RowStats) -> f64| {
            (0..self.row_names.len())
                .filter(|&i| self.run.row_unit[i] == unit)
                .map(|i| of(&self.run.rows[i]))
                .fold(0.0f64, f64::max)
        };
        let at_samples_m = max_violation(RowUnit::Metre, |s| s.max_y);
        let between_m = max_violation(RowUnit::Metre, |s| s.max_y_between);
        let rows_m = at_samples_m.max(between_m);
        let rows_rad = max_violation(RowUnit::Radian, |s| s.max_y.max(s.max_y_between));
        let other = max_violation(RowUnit::Other, |s| s.max_y.max(s.max_y_between));
        let min_clearance_m = self
            .clearance
            .as_ref()
            .and_then(|c| c.min_obstacle(&self.run.clearance));
        let min_self_distance_m = self.clearance.as_ref().and_then(|c| c.min_self(&self.run.clearance));
        let penetration = [min_clearance_m, min_self_distance_m]
            .into_iter()
            .flatten()
            .fold(0.0f64, |p, d| p.max(-d));
        let joint_rad = self.joint_meter.worst_excess(&self.run.joints, false);
        let joint_m = self.joint_meter.worst_excess(&self.run.joints, true);
        let max_violation_m = rows_m.max(penetration).max(joint_m);
        let max_violation_rad = rows_rad.max(joint_rad);
        Report {
            overrides: self.overrides.clone(),
            scene: self.name.clone(),
            dt_s: self.dt,
            ticks,
            sim_time_s: sim,
            wall_time_s,
            realtime_factor: if wall_time_s > 0.0 { sim / wall_time_s } else { 0.0 },
            tick_us: self.tick_us.percentiles(),
            supervisor_us: self.supervisor_us.percentiles(),
            plugins: self.plugin_reports(),
            constraints,
            max_violation_m,
            max_violation_rows_m: rows_m,
            max_violation_at_samples_m: at_samples_m,
            max_violation_between_samples_m: between.then_some(between_m),
            max_violation_rad,
            max_violation_rows_rad: rows_rad,
            max_violation_other: other,
            unmeasured: self.unmeasured_report(),
            sensed_rows,
            joint_limits: self.joint_meter.report(&self.joint_names, &self.run.joints),
            max_joint_excess_rad: joint_rad,
            max_joint_excess_m: joint_m,
            max_joint_speed_fraction: self.run.joints.iter().map(|w| w.speed_fraction).fold(0.0, f64::max),
            min_clearance_m,
            min_self_distance_m,
            fidelity: self.fidelity.clone(),
            tracking_rmse_m: (self.run.tracking_n > 0)
                .then(|| (self.run.tracking_sq / self.run.tracking_n as f64).sqrt()),
            infeasible_ticks: self.run.infeasible_ticks,
            unsettled_ticks: self.run.unsettled_ticks,
            saturated_ticks: self.run.saturated_ticks,
            max_input_rate: self.run.command.input_rate,
            max_torque_rate: self.run.command.torque_rate,
            singular_ticks: self.run.singular_ticks,
            max_active_constraints: self.run.max_active,
            faulted: !self.run.faults.is_empty(),
            faults: self.run.faults.clone(),
            inner_loop_rmse_m,
            paper_source: self.paper.as_ref().and_then(|p| p.source.clone()),
            paper: self.paper.as_ref().map_or_else(Vec::new, |p| {
                crate::measure::paper::compare(
                    p,
                    &crate::measure::paper::Ours {
                        overshoot_m: max_violation_m,
                        reference_chatter_m: reference_mode.then_some(max_reference),
                        inner_loop_rmse_m,
                        max_active: max_active as f64,
                    },
                )
            }),
            corrective_work: reference_mode.then_some(CorrectiveWork {
                net_j: self.run.reference.work_net,
                positive_j: self.run.reference.work_positive,
            }),
            realtime: self.realtime.then(|| self.realtime_report()),
            plant: self.plant.external().map(|e| ExternalPlantReport {
                address: e.address().to_string(),
                command: format!("{:?}", e.mode()).to_lowercase(),
                carries: e.carries().into_iter().map(String::from).collect(),
                states: e.states(),
                missed_states: e.missed(),
                waits: e.waits(),
                stale_states: e.stale(),
                deadline_ms: e.deadline().as_secs_f64() * 1e3,
                round_trip_us: e.round_trip_us().percentiles(),
                response_us: e.response_us().percentiles(),
                start_offset: e.start_offset(),
                clamped_commands: e.clamped(),
                braked_from_tick: self.run.plant_braking,
                ended: e.ended().map(String::from),
            }),
            clearance: self
                .clearance
                .as_ref()
                .map_or_else(Vec::new, |c| c.report(&self.run.clearance)),
            self_clearance: self
                .clearance
                .as_ref()
                .map_or_else(Vec::new, |c| c.self_report(&self.run.clearance)),
            contact_steps: self.run.clearance.contact_steps,
            max_penetration_m: self.run.clearance.max_penetration,
        }
    }
}

impl Simulation {
    /// Every row's figures, and the rows counted on the sensed state.
    fn constraint_reports(&self) -> (Vec<ConstraintReport>, Vec<String>) {
        let reference_mode = self.supervised == Supervised::Reference;
        let between = self.substeps > 1;
        let on = self.rows_measured_on();
        let constraints = self
            .row_names
            .iter()
            .enumerate()
            .map(|(i, name)| ConstraintReport {
                name: name.clone(),
                max_y: self.run.rows[i].max_y.max(self.run.rows[i].max_y_between),
                max_y_between_samples: between.then_some(self.run.rows[i].max_y_between),
                max_y_reference: reference_mode.then_some(self.run.rows[i].max_y_reference),
                unit: self.run.row_unit[i].name().into(),
                measured_on: on[i].into(),
                scale_disagreement: self.run.rows[i].scale_disagreement,
                active_ticks: self.run.rows[i].active_ticks,
                activations: self.run.rows[i].activations,
            })
            .collect();
        let sensed_rows = (0..self.row_names.len())
            .filter(|&i| on[i] == SENSED)
            .map(|i| self.row_names[i].clone())
            .collect();
        (constraints, sensed_rows)
    }

    /// The pacing of a `--realtime` run.
    fn realtime_report(&self) -> RealtimeReport {
        RealtimeReport {
            deadline_misses: self.deadline_misses,
            jitter_us: self.lateness_us.percentiles(),
            lateness_histogram: LATENESS_BOUNDS_US
                .iter()
                .map(|&le_us| crate::report::LatenessBin {
                    le_us,
                    count: self.lateness_us.count_at_most(le_us),
                })
                .collect(),
            granted: self.granted.clone().unwrap_or_default(),
        }
    }
}
