//! Building a [`Simulation`] from a scene: robot, model, plant, sensors, plugins in phase order,
//! and the wiring checks (kinds, fields read before written, one supervisor).

use crate::actuation::{Actuation, ReferenceState};
use crate::error::{HostError, Location};
use crate::guard::{FrameGuard, group_names};
use crate::plugin::{Instance, Isolated, load_declaration};
use crate::run::{RunOptions, RunState, Simulation, Slot, default_plugin_dirs};
use crate::scene::{Isolation, Kind, Scene, Supervised, VelocitySensing, plugin_candidates};
use crate::stats::RowStats;
use invar_abi::{CreateInfo, Frame, MAX_DOF, MAX_INPUTS, MAX_ROWS, fields};
use invar_model::rac::{RacOptions, RacOutput};
use invar_model::{Dynamics, Model, ModelError, ModelOptions};
use invar_plant::sensors::{Encoder, ForceSensor, JointVelocity, VelocityEstimator, VelocityObserver};
use invar_plant::{Plant, PlantError, PlantOptions};
use invar_robot::Robot;
use nalgebra::Vector3;

impl Simulation {
    /// Builds robot, model, plant and plugins from a scene, checking the wiring.
    pub fn new(scene: &Scene, options: &RunOptions) -> Result<Simulation, HostError> {
        let f = &scene.file;
        // The scene's values were checked at load; a caller may have changed them since, and
        // the run may override the duration.
        scene.check_values()?;
        let duration = options.duration.unwrap_or(f.duration);
        if options.duration.is_some() {
            let at = Location::file(&scene.path);
            crate::validate::check_duration(duration, f.dt, at).map_err(|e| match e {
                HostError::Scene { at, message } => HostError::Scene {
                    at,
                    message: format!("{message} (the run's duration override)"),
                },
                e => e,
            })?;
        }
        let robot_at = scene.location(f.robot.span().start);
        let robot_path = scene.dir().join(f.robot.get_ref());
        let robot = Robot::from_urdf_file(&robot_path).map_err(|e| HostError::Robot {
            at: robot_at.clone(),
            message: e.to_string(),
        })?;
        let ch = &f.chain;
        let spec = ch.spec(f.tool_frame.as_deref());
        let chain = robot.chain(&spec).map_err(|e| HostError::Robot {
            at: if ch == &crate::scene::ChainSection::default() {
                robot_at.clone()
            } else {
                scene.locate(&["chain"])
            },
            message: e.to_string(),
        })?;
        for w in chain.warnings(&robot) {
            tracing::warn!("{}", w.located(&robot_path));
        }
        for (j, q) in &chain.locked {
            tracing::info!(
                joint = %robot.joints[*j].name,
                position = q,
                "off the base-to-tool chain: locked ([chain] lock)"
            );
        }
        let n = chain.dof();
        let joints: Vec<_> = chain.joints.iter().map(|&j| robot.joints[j].clone()).collect();
        let q0 = f.initial_q.get_ref().clone();
        let q_at = scene.location(f.initial_q.span().start);
        if q0.len() != n {
            return Err(HostError::Scene {
                at: q_at,
                message: format!("initial_q has {} values; the robot has {n} joints", q0.len()),
            });
        }
        for (k, j) in joints.iter().enumerate() {
            if q0[k] < j.limits.lower || q0[k] > j.limits.upper {
                return Err(HostError::Scene {
                    at: q_at,
                    message: format!(
                        "initial_q[{k}] = {} is outside joint `{}`'s limits [{}, {}]",
                        q0[k], j.name, j.limits.lower, j.limits.upper
                    ),
                });
            }
        }
        let qd0 = f.initial_qd.clone().unwrap_or_else(|| vec![0.0; n]);
        if qd0.len() != n {
            return Err(HostError::Scene {
                at: scene.locate(&["initial_qd"]),
                message: format!("initial_qd has {} values; the robot has {n} joints", qd0.len()),
            });
        }
        let torque_limits: Vec<f64> = match &f.torque_limits {
            Some(t) => {
                if t.get_ref().len() != n || t.get_ref().iter().any(|v| v.is_nan() || *v <= 0.0) {
                    return Err(HostError::Scene {
                        at: scene.location(t.span().start),
                        message: format!("torque_limits needs {n} positive values"),
                    });
                }
                t.get_ref().clone()
            }
            None => joints.iter().map(|j| j.limits.effort).collect(),
        };
        if let Some(t) = &f.torque_rate_limits
            && t.get_ref().len() != n
        {
            return Err(HostError::Scene {
                at: scene.location(t.span().start),
                message: format!("torque_rate_limits needs {n} positive values (N·m/s)"),
            });
        }
        let actuator_limits = crate::actuation::ActuatorLimits::new(
            &torque_limits,
            f.torque_rate_limits.as_ref().map(|t| t.get_ref().as_slice()),
            f.dt,
            n,
        );
        let substeps = f.plant.substeps.unwrap_or(1);
        let plant_options = PlantOptions {
            dt: f.dt / f64::from(substeps),
            damping: f.plant.damping.clone(),
            friction: f.plant.friction.clone(),
            armature: f.plant.armature.clone().unwrap_or_default(),
            solver_iterations: f.plant.solver_iterations.unwrap_or(1),
            joint_limits: f.plant.joint_limits.unwrap_or(true),
            ..PlantOptions::default()
        };
        let mut plant = Plant::from_chain(&robot, &chain, &plant_options).map_err(|e| HostError::Scene {
            at: match &e {
                PlantError::Option { option, .. } => scene.locate(&["plant", option]),
                _ => Location::file(&scene.path),
            },
            message: format!("[plant]: {e}"),
        })?;
        let obstacles = invar_geometry::World::obstacles(&f.obstacles, &scene.dir()).map_err(|e| {
            let key: Vec<&str> = e.key.iter().map(String::as_str).collect();
            HostError::Scene {
                at: scene.locate(&key),
                message: format!("obstacle: {}", e.message),
            }
        })?;
        let body_shapes = if obstacles.is_empty() {
            invar_geometry::BodyShapes::default()
        } else {
            invar_geometry::BodyShapes::new(&robot, &chain).map_err(|message| HostError::Robot {
                at: robot_at.clone(),
                message,
            })?
        };
        plant.add_obstacles(&body_shapes, &obstacles);
        let (clearance, clearance_stats) = match crate::clearance::Clearance::new(body_shapes, obstacles) {
            Some((c, s)) => (Some(c), s),
            None => (None, Default::default()),
        };
        plant.set_state(&q0, &qd0).map_err(|e| HostError::Scene {
            at: q_at.clone(),
            message: e.to_string(),
        })?;
        let model_options = ModelOptions {
            armature: f
                .model
                .armature
                .clone()
                .unwrap_or_else(|| plant_options.armature.clone()),
            mass_scale: f.model.mass_scale.unwrap_or(1.0),
            inertia_scale: f.model.inertia_scale.unwrap_or(1.0),
            damping_scale: f.model.damping_scale.unwrap_or(1.0),
            ..ModelOptions::default()
        };
        let model = Model::from_chain(&robot, &chain, &model_options).map_err(|e| HostError::Scene {
            at: match &e {
                ModelError::Option { option, .. } => scene.locate(&["model", option]),
                _ => Location::file(&scene.path),
            },
            message: format!("[model]: {e}"),
        })?;
        let mut rac = RacOptions::default();
        rac.torque_limits[..n].copy_from_slice(&torque_limits[..n]);
        // The model assumes the URDF's damping (× [model] damping_scale) even where [plant]
        // overrides the plant's: what the controller knows is the URDF.
        let encoder = f.sensors.encoder_counts_per_rev.map(|c| Encoder { counts_per_rev: c });
        // With encoders the controller estimates q̇ from the readings unless told otherwise.
        let velocity_sensing = f.sensors.velocity.unwrap_or(if encoder.is_some() {
            VelocitySensing::Filtered
        } else {
            VelocitySensing::Exact
        });
        let velocity = {
            let read: Vec<f64> = q0.iter().map(|q| encoder.map_or(*q, |e| e.quantize(*q))).collect();
            match velocity_sensing {
                VelocitySensing::Exact => None,
                VelocitySensing::Difference => Some(JointVelocity::Difference(VelocityEstimator::new(
                    f.dt, None, &read, &qd0,
                ))),
                VelocitySensing::Filtered => Some(JointVelocity::Difference(VelocityEstimator::new(
                    f.dt,
                    Some(f.sensors.velocity_cutoff_hz.unwrap_or(crate::run::VELOCITY_CUTOFF_HZ)),
                    &read,
                    &qd0,
                ))),
                VelocitySensing::Observer => {
                    let Some(e) = encoder else {
                        return Err(HostError::Scene {
                            at: scene.locate(&["sensors", "velocity"]),
                            message: "velocity = \"observer\" needs [sensors] encoder_counts_per_rev (its gains \
                                      come from the encoder's resolution)"
                                .into(),
                        });
                    };
                    let error = f
                        .sensors
                        .observer_accel_error
                        .unwrap_or(crate::run::OBSERVER_ACCEL_ERROR);
                    Some(JointVelocity::Observer(VelocityObserver::new(
                        f.dt,
                        e.resolution(),
                        error,
                        &read,
                        &qd0,
                    )))
                }
            }
        };
        let delay_ticks = f.control.delay_ticks.unwrap_or(0);
        if f.control.predict_delay && f.control.supervised != Supervised::Tool {
            return Err(HostError::Scene {
                at: scene.locate(&["control", "predict_delay"]),
                message: format!(
                    "predict_delay works on supervised = \"tool\" only (here \"{}\": {})",
                    match f.control.supervised {
                        Supervised::Reference => "reference",
                        _ => "joints",
                    },
                    match f.control.supervised {
                        Supervised::Reference =>
                            "the reference is integrated without delay; the delay acts on the arm's torques",
                        _ => "a joint-space prediction would need the model at the predicted state; not built yet",
                    }
                ),
            });
        }
        let urdf_friction: Vec<f64> = joints.iter().map(|j| j.friction).collect();
        let fidelity = crate::fidelity::fidelity(
            f,
            velocity_sensing,
            &urdf_friction,
            f.plugins.iter().any(|p| p.kind.get_ref().0 == Kind::Operator),
        );
        let sn = &f.sensors;
        let force_sensor = if sn.force_noise_std.is_some()
            || sn.force_bias.is_some()
            || sn.force_cutoff_hz.is_some()
            || sn.force_handle_mass.is_some()
        {
            Some(
                ForceSensor::new(
                    Vector3::from(sn.force_bias.unwrap_or([0.0; 3])),
                    sn.force_noise_std.unwrap_or(0.0),
                    sn.seed.unwrap_or(1),
                )
                .with_dynamics(sn.force_handle_mass.unwrap_or(0.0), sn.force_cutoff_hz),
            )
        } else {
            None
        };

        // Plugins: phase order, stable within a phase.
        let mut entries: Vec<_> = f.plugins.iter().enumerate().collect();
        entries.sort_by_key(|(_, e)| e.kind.get_ref().0.phase());
        // The run's own directories first, then the default lookup (each directory once).
        let mut dirs: Vec<std::path::PathBuf> = Vec::new();
        for d in options.plugin_dirs.iter().cloned().chain(default_plugin_dirs()) {
            if !dirs.contains(&d) {
                dirs.push(d);
            }
        }
        let supervised = f.control.supervised;
        let inputs = supervised.inputs(n);
        if inputs > MAX_INPUTS {
            return Err(HostError::Scene {
                at: scene.locate(&["control", "supervised"]),
                message: format!(
                    "supervised = \"joints\" on a {n}-joint arm needs {n} inputs; the frame holds {MAX_INPUTS}"
                ),
            });
        }
        let scene_path = scene.path.to_string_lossy().into_owned();
        let mut info = CreateInfo {
            dt: f.dt,
            dof: n as u32,
            inputs: inputs as u32,
            supervised: supervised.abi() as u32,
            row_offset: 0,
            joint_lower: [f64::NEG_INFINITY; MAX_DOF],
            joint_upper: [f64::INFINITY; MAX_DOF],
            joint_velocity: [f64::INFINITY; MAX_DOF],
            joint_effort: [f64::INFINITY; MAX_DOF],
            joint_prismatic: [0; MAX_DOF],
            log: dummy_log,
            log_context: std::ptr::null_mut(),
            // Valid during every create below: `scene` and `scene_path` outlive this function.
            scene: scene.text.as_ptr(),
            scene_len: scene.text.len(),
            scene_path: scene_path.as_ptr(),
            scene_path_len: scene_path.len(),
        };
        for (k, j) in joints.iter().enumerate() {
            info.joint_lower[k] = j.limits.lower;
            info.joint_upper[k] = j.limits.upper;
            info.joint_velocity[k] = j.limits.velocity;
            info.joint_effort[k] = torque_limits[k];
            info.joint_prismatic[k] = u32::from(!j.kind.is_rotational());
        }
        let mut available = fields::HOST;
        let mut slots = Vec::with_capacity(entries.len());
        let mut row_names = Vec::new();
        let mut row_offset = 0u32;
        let mut supervisors = 0;
        for (index, entry) in entries {
            let kind = entry.kind.get_ref().0;
            let at = scene.location(entry.path.span().start);
            let label = entry.name.clone().unwrap_or_else(|| entry.path.get_ref().clone());
            let err = |message: String| HostError::Plugin {
                at: at.clone(),
                plugin: label.clone(),
                message,
            };
            let candidates = plugin_candidates(entry.path.get_ref(), &scene.dir(), &dirs);
            let path = candidates.iter().find(|p| p.is_file()).cloned().ok_or_else(|| {
                err(format!(
                    "library not found; looked for {} (a bare name such as `invar_plugin_pd` means the \
                     file {}; add the directory that holds it with --plugin-dir or to the \
                     {} variable, or give a path relative to the scene)",
                    candidates
                        .iter()
                        .map(|p| p.display().to_string())
                        .collect::<Vec<_>>()
                        .join(", "),
                    crate::scene::library_file_name("invar_plugin_pd"),
                    crate::run::PLUGIN_PATH_VAR
                ))
            })?;
            let decl = load_declaration(&path).map_err(&err)?;
            let name = entry.name.clone().unwrap_or_else(|| decl.name());
            let err = |message: String| HostError::Plugin {
                at: at.clone(),
                plugin: name.clone(),
                message,
            };
            if decl.kind() != kind {
                return Err(err(format!(
                    "the scene says kind `{}` but the library declares `{}`",
                    kind.name(),
                    decl.kind().name()
                )));
            }
            let extra = decl.writes() & !kind.writes();
            if extra != 0 {
                return Err(err(format!(
                    "a {} plugin may write only {}, but it declares writing {}",
                    kind.name(),
                    group_names(kind.writes()),
                    group_names(extra)
                )));
            }
            if kind == Kind::Supervisor {
                supervisors += 1;
                if supervisors > 1 {
                    return Err(err("a scene has exactly one supervisor".into()));
                }
            }
            let config = match &entry.config {
                Some(t) => crate::config_text::flat_toml(t.get_ref()),
                None => String::new(),
            };
            let config_at = entry
                .config
                .as_ref()
                .map_or(at.clone(), |c| scene.location(c.span().start));
            let created = match entry.isolation {
                Isolation::InProcess => {
                    // `create` is watched against its own budget, every later call against the
                    // call budget.
                    let watch = options.watchdog.as_ref().map(|w| (w, w.register(&name)));
                    if let Some((w, id)) = watch {
                        let budget = std::time::Duration::from_secs_f64(f.limits.create_budget_ms / 1e3);
                        w.enter(id, crate::watchdog::Call::Create, 0, budget);
                    }
                    let created = Instance::create(decl, &name, &config, info, row_offset);
                    match watch {
                        Some((w, id)) => {
                            w.leave();
                            let budget = std::time::Duration::from_secs_f64(f.limits.call_budget_ms / 1e3);
                            created.map(|mut instance| {
                                instance.watch(w, id, budget);
                                instance
                            })
                        }
                        None => created,
                    }
                }
                Isolation::Process => {
                    let worker = plugin_worker(options, &dirs).map_err(&err)?;
                    let budget = std::time::Duration::from_secs_f64(f.limits.call_budget_ms / 1e3);
                    let isolated = Isolated {
                        worker: &worker,
                        library: &path,
                        budget,
                        create_budget: std::time::Duration::from_secs_f64(f.limits.create_budget_ms / 1e3),
                    };
                    Instance::create_isolated(decl, &isolated, &name, &config, info, row_offset)
                }
            };
            let instance = created.map_err(|message| HostError::Plugin {
                // An error the SDK tied to a key (`key `waypoints[2]`: …`) is located at it.
                at: config_key(&message)
                    .and_then(|key| {
                        let mut path = vec!["plugins".to_string(), index.to_string(), "config".to_string()];
                        path.extend(key);
                        let path: Vec<&str> = path.iter().map(String::as_str).collect();
                        let at = scene.locate(&path);
                        (at.line > 0).then_some(at)
                    })
                    .unwrap_or(config_at),
                plugin: name.clone(),
                message,
            })?;
            if kind == Kind::Constraint && supervised == crate::scene::Supervised::Reference && !instance.has_evaluate()
            {
                tracing::warn!(
                    plugin = %name,
                    "its rows are not measured on the robot's real coordinates (no evaluate, or \
                     process-isolated): their max_y in the report stays null"
                );
            }
            // The instance's own reads (its config may need less than the declaration says).
            let missing = instance.reads & !available;
            if missing != 0 {
                return Err(err(format!(
                    "reads {} but no earlier phase writes it (tick order: reference, nominal, constraint, supervisor, operator)",
                    group_names(missing)
                )));
            }
            available |= decl.writes();
            if row_offset as usize + instance.slot.count as usize > MAX_ROWS {
                return Err(err(format!(
                    "the scene's constraint rows exceed the frame's capacity of {MAX_ROWS}"
                )));
            }
            row_offset += instance.slot.count;
            for r in &instance.row_names {
                row_names.push(format!("{name}/{r}"));
            }
            slots.push(Slot {
                name,
                kind,
                path,
                config: entry.config.as_ref().map(|c| c.get_ref().clone()).unwrap_or_default(),
                instance,
                faulted: false,
                backup_reference: [[0.0; MAX_INPUTS]; 3],
            });
        }
        if supervisors == 0 {
            return Err(HostError::Scene {
                at: Location::file(&scene.path),
                message: "the scene has no supervisor plugin (use `invar_plugin_passthrough` to run unsupervised)"
                    .into(),
            });
        }
        if available & fields::U_CORRECTED == 0 {
            return Err(HostError::Scene {
                at: Location::file(&scene.path),
                message: "nothing writes u_corrected for the actuation phase".into(),
            });
        }

        let inner_kp = f.control.inner_kp.unwrap_or(500.0);
        let inner_kd = f.control.inner_kd.unwrap_or(2.0 * inner_kp.sqrt());
        let actuation = Actuation::new(supervised, inner_kp, inner_kd, f.control.reference_mass.unwrap_or(1.0));
        let ticks_total = (duration / f.dt).round() as u64;
        let mut dynamics = Dynamics::default();
        model.evaluate(&q0, &qd0, &mut dynamics);
        let has_reference = slots.iter().any(|s| s.kind == Kind::Reference);
        let has_operator = slots.iter().any(|s| s.kind == Kind::Operator);
        let mut frame = Box::new(Frame::new(n as u32, inputs as u32, supervised.abi(), f.dt));
        frame.row_count = row_offset;
        let scratch = frame.clone();
        let measures_truth =
            encoder.is_some() || velocity.is_some() || substeps > 1 || (f.control.predict_delay && delay_ticks > 0);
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
        let guard = FrameGuard::new(&frame, &kinds);
        let fallback = crate::fault::Fallback::new(inputs, f.dt, substeps).map_err(|e| HostError::Scene {
            at: Location::file(&scene.path),
            message: format!("the host's built-in supervisor: {e}"),
        })?;
        // The actuation bounds cost a torque map per tick: only for a plugin that reads them.
        let writes_actuation = slots.iter().any(|s| s.instance.reads & fields::ACTUATION != 0);
        Ok(Simulation {
            run: RunState {
                clearance: clearance_stats,
                reference: ReferenceState {
                    x_d: dynamics.position,
                    v_d: Vector3::zeros(),
                    inner_sq: 0.0,
                    work_net: 0.0,
                    work_positive: 0.0,
                },
                dynamics,
                rac_out: RacOutput::default(),
                force_sensor,
                velocity,
                delay: crate::delay::Delay::new(delay_ticks),
                guard,
                row_unit: [crate::stats::RowUnit::Other; MAX_ROWS],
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
                braking: false,
                writes_actuation,
                row_measured,
                measuring: measures_truth,
                unmeasured: vec![None; slots.len()],
                joints: crate::measure::joints::EMPTY,
                rows_state: [[0.0; MAX_INPUTS]; 2],
                fallback,
                command: Default::default(),
            },
            joint_meter: crate::measure::joints::JointLimitMeter::new(&joints),
            joint_names: joints.iter().map(|j| j.name.clone()).collect(),
            robot,
            name: scene.name(),
            dt: f.dt,
            ticks_total,
            model,
            plant,
            rac,
            frame,
            scratch,
            truth: Dynamics::default(),
            substeps,
            measures_truth,
            predict_delay: f.control.predict_delay && delay_ticks > 0,
            fidelity,
            slots,
            supervised,
            actuation,
            force_compensation: f.control.force_compensation,
            actuator_limits,
            encoder,
            row_names,
            has_reference,
            has_operator,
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
            clearance,
            overrides: scene.overrides(),
        })
    }
}

/// Placeholder until [`Instance::create`] installs the host's callback.
unsafe extern "C" fn dummy_log(_: *mut std::ffi::c_void, _: u32, _: *const u8, _: usize) {}

/// The program (and arguments) that runs a process-isolated plugin: the run's own choice, else
/// `invar-plugin-worker` from the plugin directories (cargo builds it next to the plugins).
fn plugin_worker(options: &RunOptions, dirs: &[std::path::PathBuf]) -> Result<Vec<String>, String> {
    if !options.plugin_worker.is_empty() {
        return Ok(options.plugin_worker.clone());
    }
    let name = format!("invar-plugin-worker{}", std::env::consts::EXE_SUFFIX);
    dirs.iter()
        .map(|d| d.join(&name))
        .find(|p| p.is_file())
        .map(|p| vec![p.display().to_string()])
        .ok_or_else(|| {
            format!(
                "isolation = \"process\" needs the {name} executable (cargo build -p invar-host --bins), \
                 or `invar`, which runs it itself; looked in {}",
                dirs.iter()
                    .map(|d| d.display().to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })
}

/// The key path of a config error tied to a key (`key 'gains.kd': …`, `key 'waypoints[2]': …`),
/// as scene path components (`gains`, `kd`; `waypoints`, `2`).
fn config_key(message: &str) -> Option<Vec<String>> {
    let rest = message.strip_prefix("key '")?;
    let key = &rest[..rest.find("': ")?];
    let mut out = Vec::new();
    for part in key.split('.') {
        let mut pieces = part.split('[');
        out.push(pieces.next()?.to_string());
        for index in pieces {
            out.push(index.strip_suffix(']')?.to_string());
        }
    }
    Some(out)
}
