//! One tick, top to bottom: sense, the controller's plugins in phase order (each call checked,
//! faulty plugins isolated), statistics, actuation, then the plant steps, each after the
//! operators' force on the true state (they act on the world). Nothing here allocates.

use crate::plant::Exchange;
use crate::scene::{Kind, Supervised};
use crate::sim::Simulation;
use crate::sim::actuation::Command;
use invar_abi::check::group_names;
use invar_abi::{Frame, MAX_DOF, MAX_INPUTS};
use invar_model::Dynamics;
use invar_model::rac::ForwardDynamics;
use invar_plant_link::CommandMode;
use nalgebra::Vector3;
use std::time::{Duration, Instant};

impl Simulation {
    /// One tick: [`Simulation::control_phase`] then [`Simulation::plant_phase`].
    /// The tick's time in the report leaves out the measurement on the true state
    /// (`sim/truth.rs`), which is instrumentation, not control.
    pub fn step(&mut self) {
        let start = Instant::now();
        let supervisor_time = self.control_phase();
        let measuring = self.plant_phase();
        self.run.last_supervisor_us = supervisor_time;
        // Fixed histograms: no allocation, and no growth with the run's length.
        let took = start.elapsed().saturating_sub(measuring);
        self.tick_us.record(took.as_secs_f64() * 1e6);
        self.supervisor_us.record(supervisor_time as f64);
    }

    /// The control part of a tick: sense, the controller's plugins by phase, actuation (torques
    /// set on the plant). Returns the supervisor call's time (µs).
    pub fn control_phase(&mut self) -> f32 {
        let qd = self.sense();
        let supervisor_time = self.plugins();
        self.record_rows();
        self.actuate(&qd);
        supervisor_time
    }

    /// The plant part of a tick: `[plant] substeps` rapier steps under the torques and force
    /// set by [`Simulation::control_phase`] (held: zero-order hold), the operators' force on the
    /// plant's true state before each (`Simulation::operators_on_truth`), or an external
    /// plant's next state in exchange for the torques (a late or missing one goes to the fault
    /// policy, `Simulation::plant_missed`); after each, the host's own figures on the true
    /// state: the obstacle clearance, the URDF joint limits, and the rows when the tick's are
    /// not on the true state or a set has faulted (`Simulation::measure`). Returns the time
    /// the measurement took.
    pub fn plant_phase(&mut self) -> Duration {
        let k = self.substeps;
        let mut measuring = Duration::ZERO;
        for j in 1..=k {
            if self.has_operator {
                self.operators_on_truth(j == 1);
            }
            let exchange = self.plant.step();
            if exchange != Exchange::ON_TIME {
                self.plant_missed(exchange);
            }
            if exchange == Exchange::Ended {
                return measuring;
            }
            if let Some(c) = &self.clearance {
                let t = Instant::now();
                let p = &self.plant;
                c.measure(p.time(), |b| p.body_pose(b), p.penetration(), &mut self.run.clearance);
                measuring += t.elapsed();
            }
            let t = Instant::now();
            let p = &self.plant;
            self.joint_meter.measure(p.q(), p.qd(), p.time(), &mut self.run.joints);
            if self.run.measuring {
                self.measure(j, k);
            }
            measuring += t.elapsed();
        }
        self.frame.tick += 1;
        measuring
    }

    /// The operators act on the world, not on the controller's view of it: before every plant
    /// step, each operator plugin is called on a frame holding the plant's true state (the
    /// model at the plant's q, q̇, at the plant's time), its output checked as in the control
    /// phase, and its force applied and held over that step. The first step's force is the
    /// tick's `operator_force` in the frame (for observers).
    fn operators_on_truth(&mut self, first: bool) {
        self.truth_frame();
        self.scratch.operator_force = [0.0; 3];
        for s in 0..self.slots.len() {
            let slot = &mut self.slots[s];
            if slot.kind != Kind::Operator || slot.faulted {
                continue;
            }
            let start = Instant::now();
            let result = slot.instance.tick(&mut self.scratch);
            let took = start.elapsed();
            let failure = match result {
                Err(e) => Some(e.0),
                Ok(()) if took > self.call_budget => Some(format!(
                    "its tick took {:.1} ms, beyond the budget of {} ms ([limits] call_budget_ms); its output is discarded",
                    took.as_secs_f64() * 1e3,
                    self.call_budget.as_millis()
                )),
                Ok(()) => {
                    invar_abi::check::output_fault(&self.scratch, slot.kind, slot.instance.slot, &self.limits.output())
                }
            };
            if let Some(message) = failure {
                self.fault(s, message);
                self.scratch.operator_force = [0.0; 3];
            }
        }
        let force = self.scratch.operator_force;
        self.plant.set_tool_force(Vector3::from(force));
        if first {
            self.frame.operator_force = force;
        }
    }

    /// Plant → frame: q (through the encoder model), q̇ (the plant's, or estimated from the
    /// readings), the model once (tool pose, twist, Jacobian, J̇q̇, per-link kinematics), the
    /// measured force and the supervised state (predicted over the actuation delay when the
    /// scene asks).
    fn sense(&mut self) -> [f64; MAX_DOF] {
        let n = self.model.dof();
        let mut q = [0.0; MAX_DOF];
        let mut qd = [0.0; MAX_DOF];
        q[..n].copy_from_slice(self.plant.q());
        if let Some(e) = &self.encoder {
            for v in q[..n].iter_mut() {
                *v = e.quantize(*v);
            }
        }
        match &mut self.run.velocity {
            Some(estimator) => qd[..n].copy_from_slice(estimator.update(&q[..n])),
            None => qd[..n].copy_from_slice(self.plant.qd()),
        }
        self.model.evaluate(&q[..n], &qd[..n], &mut self.run.dynamics);
        let fr = &mut *self.frame;
        fr.time = self.plant.time();
        write_robot(fr, &self.run.dynamics, &q, &qd, n);
        let true_force = self.plant.tool_force();
        let measured = match &mut self.run.force_sensor {
            Some(s) => s.read(&true_force, &self.plant.tool_position(), self.dt),
            None => true_force,
        };
        fr.measured_force = measured.into();
        match self.supervised {
            Supervised::Tool => {
                fr.state_position[..3].copy_from_slice(&fr.tool_position);
                fr.state_velocity[..3].copy_from_slice(&fr.tool_velocity);
            }
            Supervised::Reference => {
                let r = &self.run.reference;
                fr.state_position[..3].copy_from_slice(r.x_d.as_slice());
                fr.state_velocity[..3].copy_from_slice(r.v_d.as_slice());
            }
            Supervised::Joints => {
                fr.state_position[..n].copy_from_slice(&q[..n]);
                fr.state_velocity[..n].copy_from_slice(&qd[..n]);
            }
        }
        if self.run.writes_actuation {
            // What the actuators deliver, through the map the actuation applies at this state.
            let m = fr.inputs as usize;
            let comp = Vector3::from(fr.measured_force);
            let probe = Command {
                u: &fr.u_corrected[..m],
                u_nominal: &fr.u_nominal[..m],
                qd: &qd[..n],
                force: self.force_compensation.then_some(&comp),
                dt: self.dt,
            };
            let d = &self.run.dynamics;
            let map = self
                .actuation
                .torque_map(&self.model, d, &probe, &self.rac, &self.run.reference);
            let last = (fr.tick > 0).then_some(&self.run.rac_out.tau);
            self.actuator_limits.sensed(&map, last, m, fr);
        }
        if self.predict_delay {
            // The tool's acceleration under each torque in flight, by the model at the sensed
            // state (saturation included: the torques are the applied ones); M factorised once.
            let d = &self.run.dynamics;
            let forward = ForwardDynamics::new(&self.model, d, &qd[..n], &self.rac);
            let accel = |tau: &[f64; MAX_DOF]| {
                let mut a = [0.0; MAX_INPUTS];
                if let Some(qdd) = forward.as_ref().and_then(|f| f.acceleration(&tau[..n])) {
                    let x = d.jacobian * qdd + d.jdot_qdot;
                    a[..3].copy_from_slice(x.as_slice());
                }
                a
            };
            let m = fr.inputs as usize;
            self.run
                .delay
                .predict(&mut fr.state_position, &mut fr.state_velocity, m, self.dt, accel);
        }
        self.run.guard.sensed(fr);
        qd
    }

    /// The plugins in phase order. After every call the host checks the plugin's status, that
    /// it wrote nothing outside its output (the guard restores it otherwise) and that its
    /// output is finite and sane; a failing plugin is isolated and replaced by its safe output.
    fn plugins(&mut self) -> f32 {
        let mut supervisor_time = 0.0f32;
        // One clock read after each call: a call's time is from the previous read (so it holds
        // the host's checks of the call before; the supervisor's is read just before it).
        let mut last = Instant::now();
        for s in 0..self.slots.len() {
            let slot = &mut self.slots[s];
            // Operators act on the world, in the plant phase.
            if slot.kind == Kind::Operator {
                continue;
            }
            if slot.faulted {
                self.safe_output(s);
                let slot = &self.slots[s];
                self.run.guard.accept(&self.frame, slot.kind, slot.instance.slot);
                continue;
            }
            if slot.kind == Kind::Supervisor {
                // A constraint set failed earlier and the scene brakes on that: the supervisor
                // gets the braking nominal, so that the arm comes to rest within the rows.
                if self.run.braking {
                    let fr = &mut *self.frame;
                    fr.u_nominal = crate::sim::fault::brake(&fr.state_velocity, fr.inputs as usize);
                    self.run.guard.accept(fr, Kind::Nominal, slot.instance.slot);
                }
                last = Instant::now();
            }
            let result = slot.instance.tick(&mut self.frame);
            let now = Instant::now();
            let took = now.saturating_duration_since(last);
            last = now;
            if slot.kind == Kind::Supervisor {
                supervisor_time = took.as_secs_f32() * 1e6;
            }
            let trespass = self.run.guard.check(&mut self.frame, s, slot.kind, slot.instance.slot);
            let failure = match (result, trespass) {
                (Err(e), _) => Some(e.0),
                (Ok(()), Some(t)) => Some(t),
                (Ok(()), None) if took > self.call_budget => Some(format!(
                    "its tick took {:.1} ms, beyond the budget of {} ms ([limits] call_budget_ms); its output is discarded",
                    took.as_secs_f64() * 1e3,
                    self.call_budget.as_millis()
                )),
                (Ok(()), None) => {
                    invar_abi::check::output_fault(&self.frame, slot.kind, slot.instance.slot, &self.limits.output())
                }
            };
            match failure {
                Some(message) => {
                    self.fault(s, message);
                    self.safe_output(s);
                }
                None if slot.kind == Kind::Reference => {
                    let fr = &*self.frame;
                    slot.backup_reference = [fr.reference_position, fr.reference_velocity, fr.reference_acceleration];
                }
                None => {}
            }
            let slot = &self.slots[s];
            self.run.guard.accept(&self.frame, slot.kind, slot.instance.slot);
        }
        if let Some(changed) = self.run.guard.finish(&mut self.frame)
            && !self.run.unattributed_reported
        {
            // Reported once (the writer is not known, so nothing is isolated and it may repeat
            // every tick); every later one is restored the same way.
            self.run.unattributed_reported = true;
            let message = format!(
                "a plugin wrote {} outside its output, which no later plugin reads; restored \
                 (reported once; later ones are restored silently)",
                group_names(changed)
            );
            tracing::error!(tick = self.frame.tick, "{message}");
            self.run.faults.push(crate::report::Fault {
                tick: self.frame.tick,
                plugin: "(unattributed)".into(),
                message,
            });
        }
        // The state this tick's rows hold at, from which a set that fails next tick carries
        // them (`sim/fault/held.rs`).
        self.run.rows_state = [self.frame.state_position, self.frame.state_velocity];
        supervisor_time
    }

    /// u_cor → torques (the scene's [`crate::sim::actuation::Actuation`]).
    fn actuate(&mut self, qd: &[f64; MAX_DOF]) {
        let n = self.model.dof();
        let m = self.frame.inputs as usize;
        let fr = &*self.frame;
        let comp = Vector3::from(fr.measured_force);
        let cmd = Command {
            u: &fr.u_corrected[..m],
            u_nominal: &fr.u_nominal[..m],
            qd: &qd[..n],
            force: self.force_compensation.then_some(&comp),
            dt: self.dt,
        };
        // The last tick's commanded torques, for the rate limit (none before the first).
        let last = (fr.tick > 0).then_some(self.run.rac_out.tau);
        self.actuation.actuate(
            &self.model,
            &self.run.dynamics,
            &cmd,
            &self.rac,
            &mut self.run.reference,
            &mut self.run.rac_out,
        );
        let held = self.actuator_limits.commanded(&mut self.run.rac_out.tau, last.as_ref());
        self.run.rac_out.saturated |= held;
        self.run.saturated_ticks += self.run.rac_out.saturated as u64;
        self.run.singular_ticks += self.run.rac_out.singular as u64;
        if self.has_reference {
            let x = self.run.dynamics.position;
            let e = Vector3::new(
                fr.reference_position[0],
                fr.reference_position[1],
                fr.reference_position[2],
            ) - x;
            self.run.tracking_sq += e.norm_squared();
            self.run.tracking_n += 1;
        }
        let applied = self.run.delay.pass(&self.run.rac_out.tau);
        self.run.command.record(&fr.u_corrected[..m], &applied[..n], self.dt);
        // The velocity observer's prediction: the acceleration these torques give through the
        // controller's model at the sensed state (its own friction and damping included).
        if let Some(observer) = self.run.velocity.as_mut().and_then(|v| v.observer()) {
            let forward = ForwardDynamics::new(&self.model, &self.run.dynamics, &qd[..n], &self.rac);
            if let Some(a) = forward.as_ref().and_then(|f| f.acceleration(&applied[..n])) {
                observer.expect(&a.as_slice()[..n]);
            }
        }
        match self.plant.command_mode() {
            CommandMode::Torque => self.plant.set_torques(&applied[..n]),
            _ => {
                // An arm that takes positions or velocities: the torques integrated over one
                // tick through the controller's model at the sensed state.
                let forward = ForwardDynamics::new(&self.model, &self.run.dynamics, &qd[..n], &self.rac);
                let qdd = forward
                    .as_ref()
                    .and_then(|f| f.acceleration(&applied[..n]))
                    .unwrap_or_default();
                let q = self.frame.q;
                self.plant.set_motion(&q[..n], &qd[..n], &qdd.as_slice()[..n], self.dt);
            }
        }
    }
}

/// The robot's fields of a frame from the model evaluated at (`q`, `q̇`): joints, the tool's
/// pose, twist, Jacobian and J̇q̇, every body's pose, every joint's axis and origin. Columns and
/// bodies beyond `n` stay as they are (zero from the start; the guard restores any write).
pub(crate) fn write_robot(fr: &mut Frame, d: &Dynamics, q: &[f64; MAX_DOF], qd: &[f64; MAX_DOF], n: usize) {
    fr.q = *q;
    fr.qd = *qd;
    fr.tool_position = d.position.into();
    fr.tool_velocity = d.velocity.into();
    fr.tool_angular_velocity = d.angular_velocity.into();
    for r in 0..3 {
        for c in 0..3 {
            fr.tool_rotation[r][c] = d.rotation[(r, c)];
        }
        for c in 0..n {
            fr.jacobian[r][c] = d.jacobian[(r, c)];
            fr.jacobian[r + 3][c] = d.angular_jacobian[(r, c)];
        }
        fr.jdot_qdot[r] = d.jdot_qdot[r];
        fr.jdot_qdot[r + 3] = d.angular_jdot_qdot[r];
    }
    for b in 0..=n {
        fr.body_position[b] = d.body_position(b).into();
        let rot = d.body_rotation(b);
        for r in 0..3 {
            for c in 0..3 {
                fr.body_rotation[b][r][c] = rot[(r, c)];
            }
        }
    }
    for k in 0..n {
        fr.joint_axis[k] = d.joint_axis(k).into();
        fr.joint_origin[k] = d.joint_origin(k).into();
    }
}
