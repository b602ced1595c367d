//! Building a [`Simulation`] from a scene, in stages that each take what they work on and are
//! called in this order: the robot and its chain (`robot.rs`), the initial state and the
//! actuators' limits (`state.rs`), the plant with its obstacles and the model (`bodies.rs`),
//! the sensors (`sensors.rs`), the plugins in phase order with the wiring checks
//! (`plugins.rs`), and the state a run starts from (`start.rs`).

mod bodies;
mod plugins;
mod robot;
mod sensors;
mod start;
mod state;

use crate::error::{HostError, Location};
use crate::plant::Plant;
use crate::scene::{Kind, PlantKind, Scene, Supervised};
use crate::sim::actuation::Actuation;
use crate::sim::{RunOptions, Simulation};
use invar_abi::Frame;
use invar_model::rac::RacOptions;

/// The plant alone, at the scene's initial state, with its steps per tick and joint count: the
/// first three stages of a run, for a plant served to a host elsewhere (`plant_server.rs`).
pub(super) fn plant(scene: &Scene) -> Result<(invar_plant::Plant, u32, usize), HostError> {
    scene.check_values()?;
    let arm = robot::load(scene)?;
    let initial = state::initial(scene, &arm.joints)?;
    let bodies = bodies::build(scene, &arm, &initial, PlantKind::Rapier)?;
    let plant = bodies.rapier.expect("a rapier plant asked for");
    Ok((plant, bodies.substeps, arm.joints.len()))
}

impl Simulation {
    /// Builds robot, model, plant and plugins from a scene, checking the wiring.
    pub fn new(scene: &Scene, options: &RunOptions) -> Result<Simulation, HostError> {
        let f = &scene.file;
        // The scene's values were checked at load; a caller may have changed them since, and
        // the run may override the duration.
        scene.check_values()?;
        let duration = duration(scene, options)?;
        let arm = robot::load(scene)?;
        let n = arm.joints.len();
        let mut initial = state::initial(scene, &arm.joints)?;
        let (torque_limits, actuator_limits) = state::actuators(scene, &arm.joints)?;
        check_external(scene, options)?;
        let mut bodies = bodies::build(scene, &arm, &initial, f.plant.kind)?;
        let mut rac = RacOptions::default();
        rac.torque_limits[..n].copy_from_slice(&torque_limits[..n]);
        let mut sensors = sensors::build(scene, &initial)?;
        check_prediction(scene)?;
        let urdf_friction: Vec<f64> = arm.joints.iter().map(|j| j.friction).collect();
        let urdf_damping: Vec<f64> = arm.joints.iter().map(|j| j.damping).collect();
        let fidelity = crate::measure::fidelity::fidelity(
            f,
            sensors.velocity_sensing,
            &crate::measure::fidelity::UrdfJoints {
                friction: &urdf_friction,
                damping: &urdf_damping,
            },
            f.plugins.iter().any(|p| p.kind.get_ref().0 == Kind::Operator),
        );
        let plugins = plugins::load(scene, options, &arm.joints, &torque_limits)?;
        let plant = match bodies.rapier.take() {
            Some(p) => Plant::Rapier(p),
            None => {
                // Last before the first tick: a plant on its own clock starts it with its
                // first state, and the run starts where the plant is.
                let mut e = bodies::connect(scene, &arm)?;
                let offset = e.started_from(&initial.q);
                if offset > 1e-6 {
                    tracing::warn!(
                        "the plant at {} starts {offset:.3e} (rad or m) from the scene's initial_q; the run starts from the plant's state",
                        e.address()
                    );
                }
                initial.q = e.q().to_vec();
                initial.qd = e.qd().to_vec();
                sensors = sensors::build(scene, &initial)?;
                Plant::External(Box::new(e))
            }
        };

        let supervised = f.control.supervised;
        let inputs = supervised.inputs(n);
        let inner_kp = f.control.inner_kp.unwrap_or(500.0);
        let inner_kd = f.control.inner_kd.unwrap_or(2.0 * inner_kp.sqrt());
        let actuation = Actuation::new(supervised, inner_kp, inner_kd, f.control.reference_mass.unwrap_or(1.0));
        let mut frame = Box::new(Frame::new(n as u32, inputs as u32, supervised, f.dt));
        frame.row_count = plugins.row_count;
        let delay_ticks = f.control.delay_ticks.unwrap_or(0);
        // An external plant's substeps are its own: the host sees its states only.
        let substeps = match f.plant.kind {
            PlantKind::Rapier => bodies.substeps,
            PlantKind::External => 1,
        };
        let measures_truth = sensors.encoder.is_some()
            || sensors.velocity.is_some()
            || substeps > 1
            || (f.control.predict_delay && delay_ticks > 0);
        let mut run = start::run_state(scene, &initial, &bodies.model, &plugins, &frame, measures_truth)?;
        run.force_sensor = sensors.force;
        run.velocity = sensors.velocity;
        run.clearance = bodies.clearance_stats;
        Ok(Simulation {
            run,
            joint_meter: crate::measure::joints::JointLimitMeter::new(&arm.joints),
            joint_names: arm.joints.iter().map(|j| j.name.clone()).collect(),
            name: scene.name(),
            dt: f.dt,
            ticks_total: (duration / f.dt).round() as u64,
            model: bodies.model,
            plant,
            rac,
            scratch: frame.clone(),
            frame,
            truth: Default::default(),
            substeps,
            measures_truth,
            predict_delay: f.control.predict_delay && delay_ticks > 0,
            fidelity,
            has_reference: plugins.slots.iter().any(|s| s.kind == Kind::Reference),
            has_operator: plugins.slots.iter().any(|s| s.kind == Kind::Operator),
            slots: plugins.slots,
            supervised,
            actuation,
            force_compensation: f.control.force_compensation,
            actuator_limits,
            encoder: sensors.encoder,
            row_names: plugins.row_names,
            tick_us: Default::default(),
            supervisor_us: Default::default(),
            paper: f.paper.clone(),
            realtime: options.realtime,
            lateness_us: Default::default(),
            deadline_misses: 0,
            granted: None,
            limits: f.limits,
            call_budget: std::time::Duration::from_secs_f64(f.limits.call_budget_ms / 1e3),
            constraint_fault: f.faults.constraint,
            clearance: bodies.clearance,
            overrides: scene.overrides(),
            robot: arm.robot,
        })
    }
}

/// The run's duration: the scene's, or the run's override (checked like the scene's).
fn duration(scene: &Scene, options: &RunOptions) -> Result<f64, HostError> {
    let f = &scene.file;
    let Some(duration) = options.duration else {
        return Ok(f.duration);
    };
    let at = Location::file(&scene.path);
    crate::scene::validate::check_duration(duration, f.dt, at).map_err(|e| match e {
        HostError::Scene { at, message } => HostError::Scene {
            at,
            message: format!("{message} (the run's duration override)"),
        },
        e => e,
    })?;
    Ok(duration)
}

/// `predict_delay` is for a supervised tool only.
fn check_prediction(scene: &Scene) -> Result<(), HostError> {
    let c = &scene.file.control;
    if !c.predict_delay || c.supervised == Supervised::Tool {
        return Ok(());
    }
    let (name, why) = match c.supervised {
        Supervised::Reference => (
            "reference",
            "the reference is integrated without delay; the delay acts on the arm's torques",
        ),
        _ => (
            "joints",
            "a joint-space prediction would need the model at the predicted state; not built yet",
        ),
    };
    Err(HostError::Scene {
        at: scene.locate(&["control", "predict_delay"]),
        message: format!("predict_delay works on supervised = \"tool\" only (here \"{name}\": {why})"),
    })
}

/// What an external plant cannot take: `--realtime` (the plant paces the loop).
fn check_external(scene: &Scene, options: &RunOptions) -> Result<(), HostError> {
    let f = &scene.file;
    let p = &f.plant;
    if p.kind != PlantKind::External {
        let unused = [
            ("address", p.address.is_some()),
            ("deadline_ms", p.deadline_ms.is_some()),
            ("max_missed", p.max_missed.is_some()),
            ("timeout_s", p.timeout_s.is_some()),
            ("command", p.command.is_some()),
        ];
        for (key, _) in unused.iter().filter(|(_, given)| *given) {
            tracing::warn!(
                "{}: plant.{key} is for an external plant; not used with plant.kind = \"rapier\"",
                scene.locate(&["plant", key])
            );
        }
        return Ok(());
    }
    if options.realtime {
        return Err(HostError::Scene {
            at: scene.locate(&["plant", "kind"]),
            message: "--realtime paces the in-process plant; an external plant paces the loop itself".into(),
        });
    }
    Ok(())
}
