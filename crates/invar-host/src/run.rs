//! Building a simulation from a scene, the tick loop, the fault policy and the statistics.

use crate::error::{HostError, Location};
use crate::plugin::{Instance, load_declaration};
use crate::report::{
    ConstraintReport, CorrectiveWork, Fault, PaperComparison, Percentiles, PluginReport, RealtimeReport, Report,
};
use crate::scene::{Kind, PaperSection, Scene, Supervised, plugin_candidates};
use invar_abi::{AbiRow, CreateInfo, Frame, MAX_DOF, MAX_ROWS, fields};
use invar_model::rac::{RacOptions, RacOutput, resolve};
use invar_model::{Dynamics, Model, ModelOptions};
use invar_plant::sensors::{Encoder, ForceSensor};
use invar_plant::{Plant, PlantOptions};
use invar_robot::Robot;
use nalgebra::Vector3;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// Ticks whose timings are kept for the report's percentiles (the buffers never grow in the
/// tick loop): the first 4 million, about 33 minutes at 2 kHz.
pub const TIMING_SAMPLES: usize = 4_000_000;

/// Time constant of the host's safe braking (s): ẍ = −ẋ / τ.
pub const BRAKE_TIME_CONSTANT: f64 = 0.1;

/// How to run a scene.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Override the scene's duration (s).
    pub duration: Option<f64>,
    /// Directories searched for plugin libraries after the scene's own directory; empty means
    /// [`default_plugin_dirs`].
    pub plugin_dirs: Vec<PathBuf>,
    /// Pace ticks to wall-clock time and record deadline misses and jitter.
    pub realtime: bool,
}

/// The directory of the running executable and its `deps/` subdirectory, where cargo places
/// the workspace's plugin libraries.
pub fn default_plugin_dirs() -> Vec<PathBuf> {
    let mut out = Vec::new();
    if let Some(dir) = std::env::current_exe()
        .ok()
        .and_then(|e| e.parent().map(|p| p.to_path_buf()))
    {
        out.push(dir.join("deps"));
        if dir.file_name().is_some_and(|n| n == "deps")
            && let Some(parent) = dir.parent()
        {
            out.push(parent.to_path_buf());
        }
        out.insert(0, dir);
    }
    out
}

/// A plugin in the tick, with its fault state.
struct Slot {
    name: String,
    kind: Kind,
    path: PathBuf,
    /// The scene's config table for the plugin (empty if none).
    config: toml::Table,
    instance: Instance,
    faulted: bool,
    /// Last valid rows (constraint sets) or reference (reference plugins).
    backup_rows: [AbiRow; MAX_ROWS],
    backup_reference: [[f64; 3]; 3],
}

/// A constraint-set plugin of a running scene (see [`Simulation::constraint_sets`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ConstraintSet {
    /// Scene entry name (the prefix of its row names).
    pub name: String,
    /// The library's declared plugin name, e.g. `cylinder-sector`.
    pub plugin: String,
    /// Its config table from the scene.
    pub config: toml::Table,
    /// Index of its first row in [`Frame::rows`].
    pub first_row: usize,
    /// Its number of rows.
    pub row_count: usize,
}

/// A saved [`Simulation`] state ([`Simulation::snapshot`]): restoring it makes the following
/// ticks repeat bit for bit. Timing samples and realtime pacing are not part of it.
#[derive(Clone)]
pub struct Snapshot {
    plant: invar_plant::PlantState,
    frame: Frame,
    scratch: Frame,
    run: RunState,
    slots: Vec<SlotState>,
}

impl Snapshot {
    /// The tick the snapshot was taken after (the next tick to run).
    pub fn tick(&self) -> u64 {
        self.frame.tick
    }
}

/// A plugin's part of a [`Snapshot`].
#[derive(Clone)]
struct SlotState {
    faulted: bool,
    backup_rows: [AbiRow; MAX_ROWS],
    backup_reference: [[f64; 3]; 3],
    /// The plugin's own state; `None` for a faulted plugin (never called again).
    plugin: Option<Vec<u8>>,
}

/// Per-row statistics.
#[derive(Clone, Copy)]
struct RowStats {
    max_y: f64,
    max_y_reference: f64,
    active_ticks: u64,
    activations: u64,
}

/// The host's state that ticks change, besides the plant, the frames and the plugins.
#[derive(Clone)]
struct RunState {
    dynamics: Dynamics,
    rac_out: RacOutput,
    x_d: Vector3<f64>,
    v_d: Vector3<f64>,
    force_sensor: Option<ForceSensor>,
    row_position: [bool; MAX_ROWS],
    rows: [RowStats; MAX_ROWS],
    prev_binding: u64,
    tracking_sq: f64,
    tracking_n: u64,
    last_supervisor_us: f32,
    infeasible_ticks: u64,
    saturated_ticks: u64,
    singular_ticks: u64,
    max_active: u32,
    faults: Vec<Fault>,
    inner_sq: f64,
    work_net: f64,
    work_positive: f64,
}

/// A scene, built and ready to tick.
pub struct Simulation {
    /// Everything else a tick changes (saved whole in a [`Snapshot`]).
    run: RunState,
    name: String,
    robot: Robot,
    dt: f64,
    ticks_total: u64,
    model: Model,
    plant: Plant,
    rac: RacOptions,
    frame: Box<Frame>,
    scratch: Box<Frame>,
    slots: Vec<Slot>,
    supervised: Supervised,
    inner_kp: f64,
    inner_kd: f64,
    force_compensation: bool,
    encoder: Option<Encoder>,
    row_names: Vec<String>,
    has_reference: bool,
    tick_us: Vec<f32>,
    supervisor_us: Vec<f32>,
    reference_mass: f64,
    paper: Option<PaperSection>,
    realtime: bool,
    lateness_us: Vec<f32>,
    deadline_misses: u64,
}

fn kind_writes(kind: Kind) -> u64 {
    match kind {
        Kind::Reference => fields::REFERENCE,
        Kind::Nominal => fields::U_NOMINAL,
        Kind::Constraint => fields::ROWS,
        Kind::Supervisor => fields::U_CORRECTED,
        Kind::Operator => fields::OPERATOR_FORCE,
    }
}

fn field_names(bits: u64) -> String {
    let names = [
        (fields::TIME, "time"),
        (fields::ROBOT, "robot"),
        (fields::FORCE, "force"),
        (fields::STATE, "state"),
        (fields::REFERENCE, "reference"),
        (fields::U_NOMINAL, "u_nominal"),
        (fields::ROWS, "rows"),
        (fields::U_CORRECTED, "u_corrected"),
        (fields::OPERATOR_FORCE, "operator_force"),
    ];
    names
        .iter()
        .filter(|(b, _)| bits & b != 0)
        .map(|(_, n)| *n)
        .collect::<Vec<_>>()
        .join(", ")
}

fn phase(kind: Kind) -> u8 {
    match kind {
        Kind::Reference => 0,
        Kind::Nominal => 1,
        Kind::Constraint => 2,
        Kind::Supervisor => 3,
        Kind::Operator => 4,
    }
}

fn finite3(v: &[f64; 3]) -> bool {
    v.iter().all(|x| x.is_finite())
}

fn row_finite(r: &AbiRow) -> bool {
    let d = (r.degree as usize).clamp(1, 3);
    r.y[..d]
        .iter()
        .chain(&r.a)
        .chain(r.hessian.iter().flatten())
        .all(|x| x.is_finite())
        && r.b.is_finite()
        && r.gamma.is_finite()
}

/// A row's value `v` (its y, or Φ) in reporting units: for position rows (with a Hessian)
/// v/‖∇hᵢ‖, a first-order distance in metres; other rows as they are. The report and the
/// recorder both scale with this.
pub fn in_metres(r: &AbiRow, v: f64) -> f64 {
    if r.has_hessian == 1 {
        let n = (r.a[0] * r.a[0] + r.a[1] * r.a[1] + r.a[2] * r.a[2]).sqrt();
        if n > 0.0 {
            return v / n;
        }
    }
    v
}

/// y of a row in reporting units ([`in_metres`]).
fn report_y(r: &AbiRow) -> f64 {
    in_metres(r, r.y[0])
}

impl Simulation {
    /// Builds robot, model, plant and plugins from a scene, checking the wiring.
    pub fn new(scene: &Scene, options: &RunOptions) -> Result<Simulation, HostError> {
        let f = &scene.file;
        let robot_at = scene.location(f.robot.span().start);
        let robot_path = scene.dir().join(f.robot.get_ref());
        let robot = Robot::from_urdf_file(&robot_path).map_err(|e| HostError::Robot {
            at: robot_at.clone(),
            message: e.to_string(),
        })?;
        let chain = robot
            .serial_chain(f.tool_frame.as_deref())
            .map_err(|e| HostError::Robot {
                at: robot_at.clone(),
                message: e.to_string(),
            })?;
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
                at: Location::file(&scene.path),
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
        let plant_options = PlantOptions {
            dt: f.dt,
            damping: f.plant.damping.clone(),
            friction: f.plant.friction.clone(),
            armature: f.plant.armature.clone().unwrap_or_default(),
            solver_iterations: f.plant.solver_iterations.unwrap_or(1),
            joint_limits: f.plant.joint_limits.unwrap_or(true),
            ..PlantOptions::default()
        };
        let mut plant = Plant::from_chain(&robot, &chain, &plant_options).map_err(|e| HostError::Scene {
            at: Location::file(&scene.path),
            message: format!("[plant]: {e}"),
        })?;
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
            at: Location::file(&scene.path),
            message: format!("[model]: {e}"),
        })?;
        let mut rac = RacOptions::default();
        rac.torque_limits[..n].copy_from_slice(&torque_limits[..n]);
        // The model assumes the URDF's damping (× [model] damping_scale) even where [plant]
        // overrides the plant's: what the controller knows is the URDF.
        let encoder = f.sensors.encoder_counts_per_rev.map(|c| Encoder { counts_per_rev: c });
        let force_sensor = if f.sensors.force_noise_std.is_some() || f.sensors.force_bias.is_some() {
            Some(ForceSensor::new(
                Vector3::from(f.sensors.force_bias.unwrap_or([0.0; 3])),
                f.sensors.force_noise_std.unwrap_or(0.0),
                f.sensors.seed.unwrap_or(1),
            ))
        } else {
            None
        };

        // Plugins: phase order, stable within a phase.
        let mut entries: Vec<_> = f.plugins.iter().collect();
        entries.sort_by_key(|e| phase(*e.kind.get_ref()));
        let dirs = if options.plugin_dirs.is_empty() {
            default_plugin_dirs()
        } else {
            options.plugin_dirs.clone()
        };
        let mut info = CreateInfo {
            dt: f.dt,
            dof: n as u32,
            row_offset: 0,
            joint_lower: [f64::NEG_INFINITY; MAX_DOF],
            joint_upper: [f64::INFINITY; MAX_DOF],
            joint_velocity: [f64::INFINITY; MAX_DOF],
            joint_effort: [f64::INFINITY; MAX_DOF],
            log: dummy_log,
            log_context: std::ptr::null_mut(),
        };
        for (k, j) in joints.iter().enumerate() {
            info.joint_lower[k] = j.limits.lower;
            info.joint_upper[k] = j.limits.upper;
            info.joint_velocity[k] = j.limits.velocity;
            info.joint_effort[k] = torque_limits[k];
        }
        let mut available = fields::HOST;
        let mut slots = Vec::with_capacity(entries.len());
        let mut row_names = Vec::new();
        let mut row_offset = 0u32;
        let mut supervisors = 0;
        for entry in entries {
            let kind = *entry.kind.get_ref();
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
                    "library not found; looked for {}",
                    candidates
                        .iter()
                        .map(|p| p.display().to_string())
                        .collect::<Vec<_>>()
                        .join(", ")
                ))
            })?;
            let decl = load_declaration(&path).map_err(&err)?;
            let name = entry.name.clone().unwrap_or_else(|| decl.name());
            let err = |message: String| HostError::Plugin {
                at: at.clone(),
                plugin: name.clone(),
                message,
            };
            if decl.kind() != kind.abi() {
                return Err(err(format!(
                    "the scene says kind `{}` but the library declares {:?}",
                    kind.as_str(),
                    decl.kind()
                )));
            }
            let extra = decl.writes() & !kind_writes(kind);
            if extra != 0 {
                return Err(err(format!(
                    "a {} plugin may write only {}, but it declares writing {}",
                    kind.as_str(),
                    field_names(kind_writes(kind)),
                    field_names(extra)
                )));
            }
            let missing = decl.reads() & !available;
            if missing != 0 {
                return Err(err(format!(
                    "reads {} but no earlier phase writes it (tick order: reference, nominal, constraint, supervisor, operator)",
                    field_names(missing)
                )));
            }
            available |= decl.writes();
            if kind == Kind::Supervisor {
                supervisors += 1;
                if supervisors > 1 {
                    return Err(err("a scene has exactly one supervisor".into()));
                }
            }
            let config = match &entry.config {
                Some(t) => toml::to_string(t.get_ref()).map_err(|e| err(e.to_string()))?,
                None => String::new(),
            };
            let config_at = entry
                .config
                .as_ref()
                .map_or(at.clone(), |c| scene.location(c.span().start));
            let instance =
                Instance::create(decl, &name, &config, info, row_offset).map_err(|message| HostError::Plugin {
                    at: config_at,
                    plugin: name.clone(),
                    message,
                })?;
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
                backup_rows: [AbiRow::EMPTY; MAX_ROWS],
                backup_reference: [[0.0; 3]; 3],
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

        let supervised = f.control.supervised;
        let inner_kp = f.control.inner_kp.unwrap_or(500.0);
        let inner_kd = f.control.inner_kd.unwrap_or(2.0 * inner_kp.sqrt());
        let duration = options.duration.unwrap_or(f.duration);
        let ticks_total = (duration / f.dt).round() as u64;
        let mut dynamics = Dynamics::default();
        model.evaluate(&q0, &qd0, &mut dynamics);
        let has_reference = slots.iter().any(|s| s.kind == Kind::Reference);
        let mut frame = Box::new(Frame::new(n as u32, f.dt));
        frame.row_count = row_offset;
        let scratch = frame.clone();
        let x_d = dynamics.position;
        Ok(Simulation {
            run: RunState {
                dynamics,
                rac_out: RacOutput::default(),
                x_d,
                v_d: Vector3::zeros(),
                force_sensor,
                row_position: [false; MAX_ROWS],
                rows: [RowStats {
                    max_y: f64::NEG_INFINITY,
                    max_y_reference: f64::NEG_INFINITY,
                    active_ticks: 0,
                    activations: 0,
                }; MAX_ROWS],
                prev_binding: 0,
                tracking_sq: 0.0,
                tracking_n: 0,
                last_supervisor_us: 0.0,
                infeasible_ticks: 0,
                saturated_ticks: 0,
                singular_ticks: 0,
                max_active: 0,
                faults: Vec::new(),
                inner_sq: 0.0,
                work_net: 0.0,
                work_positive: 0.0,
            },
            robot,
            name: scene.name(),
            dt: f.dt,
            ticks_total,
            model,
            plant,
            rac,
            frame,
            scratch,
            slots,
            supervised,
            inner_kp,
            inner_kd,
            force_compensation: f.control.force_compensation,
            encoder,
            row_names,
            has_reference,
            tick_us: Vec::with_capacity((ticks_total as usize).min(TIMING_SAMPLES)),
            supervisor_us: Vec::with_capacity((ticks_total as usize).min(TIMING_SAMPLES)),
            reference_mass: f.control.reference_mass.unwrap_or(1.0),
            paper: f.paper.clone(),
            realtime: options.realtime,
            lateness_us: Vec::with_capacity(if options.realtime {
                (ticks_total as usize).min(TIMING_SAMPLES)
            } else {
                0
            }),
            deadline_misses: 0,
        })
    }

    /// The scene's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The robot description the plant and the model were built from.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// Names of the movable joints, root to tool.
    pub fn joint_names(&self) -> &[String] {
        self.model.joint_names()
    }

    /// Joint torques commanded in the last tick (saturated), N·m.
    pub fn torques(&self) -> &[f64] {
        &self.run.rac_out.tau[..self.model.dof()]
    }

    /// Whether the supervised system is a reference (Fig. 6) rather than the robot (Fig. 1).
    pub fn supervises_reference(&self) -> bool {
        self.supervised == Supervised::Reference
    }

    /// Tick length (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The loaded plugins in tick order.
    pub fn plugin_reports(&self) -> Vec<PluginReport> {
        let report = |s: &Slot| PluginReport {
            name: s.name.clone(),
            kind: s.kind.as_str().into(),
            path: s.path.display().to_string(),
        };
        self.slots.iter().map(report).collect()
    }

    /// Torque limits per joint (N·m), as the actuation saturates.
    pub fn torque_limits(&self) -> &[f64] {
        &self.rac.torque_limits[..self.model.dof()]
    }

    /// Ticks the run will take.
    pub fn total_ticks(&self) -> u64 {
        self.ticks_total
    }

    /// The frame as of the last tick.
    pub fn frame(&self) -> &Frame {
        &self.frame
    }

    /// The plant.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// Names of the constraint rows, `plugin/row`, in frame order.
    pub fn row_names(&self) -> &[String] {
        &self.row_names
    }

    /// The constraint-set plugins, in frame order, with their rows' place in the frame.
    pub fn constraint_sets(&self) -> Vec<ConstraintSet> {
        self.slots
            .iter()
            .filter(|s| s.kind == Kind::Constraint)
            .map(|s| ConstraintSet {
                name: s.name.clone(),
                plugin: s.instance.declaration().name(),
                config: s.config.clone(),
                first_row: s.instance.slot.offset as usize,
                row_count: s.instance.slot.count as usize,
            })
            .collect()
    }

    /// The constraint rows evaluated on the robot's real coordinates (tool position and
    /// velocity) when the supervised system is a reference (Fig. 6); `None` in Fig. 1 scenes,
    /// where [`Frame::rows`] already are. Updated each tick.
    pub fn real_rows(&self) -> Option<&[AbiRow]> {
        (self.supervised == Supervised::Reference).then(|| &self.scratch.rows[..self.frame.row_count as usize])
    }

    /// The supervisor call's time in the last tick (µs).
    pub fn last_supervisor_us(&self) -> f32 {
        self.run.last_supervisor_us
    }

    /// Saves the whole state between two ticks: plant, host, and every plugin's own state
    /// (through its `save_state`). Fails, naming the plugin, if a plugin cannot save its state.
    pub fn snapshot(&mut self) -> Result<Snapshot, HostError> {
        let mut slots = Vec::with_capacity(self.slots.len());
        for s in &mut self.slots {
            let plugin = if s.faulted {
                None
            } else {
                Some(s.instance.save_state().map_err(|message| HostError::Snapshot {
                    plugin: s.name.clone(),
                    message,
                })?)
            };
            slots.push(SlotState {
                faulted: s.faulted,
                backup_rows: s.backup_rows,
                backup_reference: s.backup_reference,
                plugin,
            });
        }
        Ok(Snapshot {
            plant: self.plant.state(),
            frame: *self.frame,
            scratch: *self.scratch,
            run: self.run.clone(),
            slots,
        })
    }

    /// Restores a [`Simulation::snapshot`] of this simulation (the same scene): the ticks that
    /// follow repeat those after the snapshot bit for bit.
    pub fn restore(&mut self, snap: &Snapshot) -> Result<(), HostError> {
        if snap.slots.len() != self.slots.len() || snap.frame.size != self.frame.size {
            return Err(HostError::Snapshot {
                plugin: String::new(),
                message: "the snapshot is of another scene".into(),
            });
        }
        for (s, saved) in self.slots.iter_mut().zip(&snap.slots) {
            if let Some(state) = &saved.plugin {
                s.instance.load_state(state).map_err(|message| HostError::Snapshot {
                    plugin: s.name.clone(),
                    message,
                })?;
            }
            s.faulted = saved.faulted;
            s.backup_rows = saved.backup_rows;
            s.backup_reference = saved.backup_reference;
        }
        self.plant.restore(&snap.plant).map_err(|e| HostError::Snapshot {
            plugin: String::new(),
            message: e.to_string(),
        })?;
        *self.frame = snap.frame;
        *self.scratch = snap.scratch;
        self.run.clone_from(&snap.run);
        Ok(())
    }

    /// The supervised reference state (x_d, ẋ_d) in reference mode.
    pub fn reference_state(&self) -> (Vector3<f64>, Vector3<f64>) {
        (self.run.x_d, self.run.v_d)
    }

    fn fault(&mut self, s: usize, message: String) {
        let slot = &mut self.slots[s];
        slot.faulted = true;
        let action = match slot.kind {
            Kind::Reference => "holding its last reference",
            Kind::Nominal => "nominal input replaced by braking",
            Kind::Constraint => "keeping its last valid rows; run marked faulted",
            Kind::Supervisor => "the host brakes the arm to rest",
            Kind::Operator => "operator force set to zero",
        };
        tracing::error!(plugin = %slot.name, tick = self.frame.tick, "{message}; {action}");
        self.run.faults.push(Fault {
            tick: self.frame.tick,
            plugin: slot.name.clone(),
            message: format!("{message}; {action}"),
        });
    }

    /// The safe output of a faulted plugin of `kind`.
    fn safe_output(frame: &mut Frame, slot: &Slot) {
        let brake = |v: &[f64; 3]| {
            [
                -v[0] / BRAKE_TIME_CONSTANT,
                -v[1] / BRAKE_TIME_CONSTANT,
                -v[2] / BRAKE_TIME_CONSTANT,
            ]
        };
        match slot.kind {
            Kind::Reference => {
                frame.reference_position = slot.backup_reference[0];
                frame.reference_velocity = [0.0; 3];
                frame.reference_acceleration = [0.0; 3];
            }
            Kind::Nominal => frame.u_nominal = brake(&frame.state_velocity),
            Kind::Constraint => {
                let (o, c) = (slot.instance.slot.offset as usize, slot.instance.slot.count as usize);
                frame.rows[o..o + c].copy_from_slice(&slot.backup_rows[..c]);
            }
            Kind::Supervisor => {
                frame.u_corrected = brake(&frame.state_velocity);
                frame.supervisor.feasible = 0;
            }
            Kind::Operator => frame.operator_force = [0.0; 3],
        }
    }

    fn outputs_finite(frame: &Frame, slot: &Slot) -> bool {
        match slot.kind {
            Kind::Reference => {
                finite3(&frame.reference_position)
                    && finite3(&frame.reference_velocity)
                    && finite3(&frame.reference_acceleration)
            }
            Kind::Nominal => finite3(&frame.u_nominal),
            Kind::Constraint => {
                let (o, c) = (slot.instance.slot.offset as usize, slot.instance.slot.count as usize);
                frame.rows[o..o + c].iter().all(row_finite)
            }
            Kind::Supervisor => finite3(&frame.u_corrected),
            Kind::Operator => finite3(&frame.operator_force),
        }
    }

    /// One tick: [`Simulation::control_phase`] then [`Simulation::plant_phase`].
    pub fn step(&mut self) {
        let start = Instant::now();
        let supervisor_time = self.control_phase();
        self.plant_phase();
        self.run.last_supervisor_us = supervisor_time;
        // Never beyond the preallocated capacity: no allocation in the loop.
        if self.tick_us.len() < self.tick_us.capacity() {
            self.tick_us.push(start.elapsed().as_secs_f32() * 1e6);
            self.supervisor_us.push(supervisor_time);
        }
    }

    /// Heap allocations made so far inside the loaded plugin libraries (each library's SDK
    /// counter, once per library), or `None` if a library does not count.
    pub fn plugin_allocations(&self) -> Option<u64> {
        let mut total = 0;
        for (i, s) in self.slots.iter().enumerate() {
            let d = s.instance.declaration();
            // Count each library once (instances of one library share its allocator).
            if self.slots[..i]
                .iter()
                .all(|o| o.instance.declaration().identity() != d.identity())
            {
                total += d.allocations()?;
            }
        }
        Some(total)
    }

    /// The control part of a tick: sense, plugins by phase, actuation (torques and operator
    /// force set on the plant). Returns the supervisor call's time (µs).
    pub fn control_phase(&mut self) -> f32 {
        let n = self.model.dof();
        // Sense.
        let mut q = [0.0; MAX_DOF];
        let mut qd = [0.0; MAX_DOF];
        q[..n].copy_from_slice(self.plant.q());
        qd[..n].copy_from_slice(self.plant.qd());
        if let Some(e) = &self.encoder {
            for v in q[..n].iter_mut() {
                *v = e.quantize(*v);
            }
        }
        self.model.evaluate(&q[..n], &qd[..n], &mut self.run.dynamics);
        let d = &self.run.dynamics;
        let fr = &mut *self.frame;
        fr.time = self.plant.time();
        fr.q = q;
        fr.qd = qd;
        fr.tool_position = d.position.into();
        fr.tool_velocity = d.velocity.into();
        for r in 0..3 {
            for c in 0..MAX_DOF {
                fr.jacobian[r][c] = d.jacobian[(r, c)];
            }
        }
        fr.jdot_qdot = d.jdot_qdot.into();
        let true_force = self.plant.tool_force();
        let measured = match &mut self.run.force_sensor {
            Some(s) => s.measure(&true_force),
            None => true_force,
        };
        fr.measured_force = measured.into();
        match self.supervised {
            Supervised::Robot => {
                fr.state_position = fr.tool_position;
                fr.state_velocity = fr.tool_velocity;
            }
            Supervised::Reference => {
                fr.state_position = self.run.x_d.into();
                fr.state_velocity = self.run.v_d.into();
            }
        }

        // Plugins, in phase order.
        let mut supervisor_time = 0.0f32;
        for s in 0..self.slots.len() {
            let slot = &mut self.slots[s];
            if slot.faulted {
                Simulation::safe_output(&mut self.frame, slot);
                continue;
            }
            let t0 = Instant::now();
            let result = slot.instance.tick(&mut self.frame);
            if slot.kind == Kind::Supervisor {
                supervisor_time = t0.elapsed().as_secs_f32() * 1e6;
            }
            let failure = match result {
                Err(e) => Some(e),
                Ok(()) if !Simulation::outputs_finite(&self.frame, slot) => Some("non-finite output".to_string()),
                Ok(()) => None,
            };
            match failure {
                Some(message) => {
                    self.fault(s, message);
                    Simulation::safe_output(&mut self.frame, &self.slots[s]);
                }
                None => {
                    let fr = &*self.frame;
                    match slot.kind {
                        Kind::Constraint => {
                            let (o, c) = (slot.instance.slot.offset as usize, slot.instance.slot.count as usize);
                            slot.backup_rows[..c].copy_from_slice(&fr.rows[o..o + c]);
                        }
                        Kind::Reference => {
                            slot.backup_reference =
                                [fr.reference_position, fr.reference_velocity, fr.reference_acceleration]
                        }
                        _ => {}
                    }
                }
            }
        }

        // Statistics on the rows the supervisor saw.
        self.record_rows();

        // Actuation.
        let fr = &*self.frame;
        let u = Vector3::from(fr.u_corrected);
        let x = self.run.dynamics.position;
        let v = self.run.dynamics.velocity;
        let xdd = match self.supervised {
            Supervised::Robot => u,
            Supervised::Reference => {
                let cmd = (self.run.x_d - x) * self.inner_kp + (self.run.v_d - v) * self.inner_kd + u;
                self.run.inner_sq += (self.run.x_d - x).norm_squared();
                // The reference integrates exactly as the sampled supervisor predicts (ZOH).
                let step = self.run.v_d * self.dt + u * (0.5 * self.dt * self.dt);
                let work = self.reference_mass * (u - Vector3::from(fr.u_nominal)).dot(&step);
                self.run.work_net += work;
                self.run.work_positive += work.max(0.0);
                self.run.x_d += step;
                self.run.v_d += u * self.dt;
                cmd
            }
        };
        let comp = Vector3::from(fr.measured_force);
        let force = self.force_compensation.then_some(&comp);
        resolve(
            &self.model,
            &self.run.dynamics,
            &qd[..n],
            &xdd,
            force,
            &self.rac,
            &mut self.run.rac_out,
        );
        self.run.saturated_ticks += self.run.rac_out.saturated as u64;
        self.run.singular_ticks += self.run.rac_out.singular as u64;
        if self.has_reference {
            let e = Vector3::from(fr.reference_position) - x;
            self.run.tracking_sq += e.norm_squared();
            self.run.tracking_n += 1;
        }
        self.plant.set_torques(&self.run.rac_out.tau[..n]);
        self.plant.set_tool_force(Vector3::from(fr.operator_force));
        supervisor_time
    }

    /// The plant part of a tick: one rapier step under the torques and force set by
    /// [`Simulation::control_phase`].
    pub fn plant_phase(&mut self) {
        self.plant.step();
        self.frame.tick += 1;
    }

    fn record_rows(&mut self) {
        let fr = &*self.frame;
        let count = fr.row_count as usize;
        let binding = fr.supervisor.binding;
        self.run.infeasible_ticks += (fr.supervisor.feasible == 0) as u64;
        self.run.max_active = self.run.max_active.max(binding.count_ones());
        let reference_mode = self.supervised == Supervised::Reference;
        for i in 0..count {
            let r = &fr.rows[i];
            self.run.row_position[i] = r.has_hessian == 1;
            let y = report_y(r);
            let st = &mut self.run.rows[i];
            if reference_mode {
                st.max_y_reference = st.max_y_reference.max(y);
            } else {
                st.max_y = st.max_y.max(y);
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
        if reference_mode {
            // The same constraints on the robot's real coordinates: re-evaluate the constraint
            // plugins on the tool state (a scratch frame; control is unaffected).
            let sc = &mut *self.scratch;
            sc.time = fr.time;
            sc.tick = fr.tick;
            sc.q = fr.q;
            sc.qd = fr.qd;
            sc.tool_position = fr.tool_position;
            sc.tool_velocity = fr.tool_velocity;
            sc.jacobian = fr.jacobian;
            sc.jdot_qdot = fr.jdot_qdot;
            sc.measured_force = fr.measured_force;
            sc.state_position = fr.tool_position;
            sc.state_velocity = fr.tool_velocity;
            sc.reference_position = fr.reference_position;
            sc.reference_velocity = fr.reference_velocity;
            sc.reference_acceleration = fr.reference_acceleration;
            for slot in self
                .slots
                .iter_mut()
                .filter(|s| s.kind == Kind::Constraint && !s.faulted)
            {
                if slot.instance.tick(sc).is_ok() {
                    let (o, c) = (slot.instance.slot.offset as usize, slot.instance.slot.count as usize);
                    for i in o..o + c {
                        self.run.rows[i].max_y = self.run.rows[i].max_y.max(report_y(&sc.rows[i]));
                    }
                }
            }
        }
    }

    /// Runs every tick (pacing to wall-clock when asked) and reports. `progress` is called
    /// every 1000 ticks with (done, total).
    pub fn run(self, progress: impl FnMut(u64, u64)) -> Report {
        self.run_observed(progress, |_| {})
    }

    /// [`Simulation::run`] with `observe` called after every tick (outside the control phase),
    /// e.g. to record; its cost counts in the report's wall time and realtime factor.
    pub fn run_observed(mut self, mut progress: impl FnMut(u64, u64), mut observe: impl FnMut(&Simulation)) -> Report {
        let start = Instant::now();
        let dt = Duration::from_secs_f64(self.dt);
        for k in 0..self.ticks_total {
            if self.realtime {
                let due = start + dt * k as u32;
                let now = Instant::now();
                if now < due {
                    std::thread::sleep(due - now);
                }
                let late = Instant::now().saturating_duration_since(due);
                if late > dt {
                    self.deadline_misses += 1;
                }
                if self.lateness_us.len() < self.lateness_us.capacity() {
                    self.lateness_us.push(late.as_secs_f32() * 1e6);
                }
            }
            self.step();
            observe(&self);
            if k % 1000 == 999 {
                progress(k + 1, self.ticks_total);
            }
        }
        let wall = start.elapsed().as_secs_f64();
        self.report(wall)
    }

    /// The report of the ticks run so far.
    pub fn report(&mut self, wall_time_s: f64) -> Report {
        let ticks = self.frame.tick;
        let sim = ticks as f64 * self.dt;
        let reference_mode = self.supervised == Supervised::Reference;
        let constraints: Vec<ConstraintReport> = self
            .row_names
            .iter()
            .enumerate()
            .map(|(i, name)| ConstraintReport {
                name: name.clone(),
                max_y: self.run.rows[i].max_y,
                max_y_reference: reference_mode.then_some(self.run.rows[i].max_y_reference),
                active_ticks: self.run.rows[i].active_ticks,
                activations: self.run.rows[i].activations,
            })
            .collect();
        let inner_loop_rmse_m = (reference_mode && ticks > 0).then(|| (self.run.inner_sq / ticks as f64).sqrt());
        let max_active = self.run.max_active;
        let max_reference = (0..self.row_names.len())
            .map(|i| self.run.rows[i].max_y_reference)
            .fold(0.0f64, f64::max);
        let max_violation_m = (0..self.row_names.len())
            .filter(|&i| self.run.row_position[i])
            .map(|i| self.run.rows[i].max_y)
            .fold(0.0f64, f64::max);
        Report {
            scene: self.name.clone(),
            dt_s: self.dt,
            ticks,
            sim_time_s: sim,
            wall_time_s,
            realtime_factor: if wall_time_s > 0.0 { sim / wall_time_s } else { 0.0 },
            tick_us: Percentiles::of(&mut self.tick_us.clone()),
            supervisor_us: Percentiles::of(&mut self.supervisor_us.clone()),
            plugins: self.plugin_reports(),
            constraints,
            max_violation_m,
            tracking_rmse_m: (self.run.tracking_n > 0)
                .then(|| (self.run.tracking_sq / self.run.tracking_n as f64).sqrt()),
            infeasible_ticks: self.run.infeasible_ticks,
            saturated_ticks: self.run.saturated_ticks,
            singular_ticks: self.run.singular_ticks,
            max_active_constraints: self.run.max_active,
            faulted: !self.run.faults.is_empty(),
            faults: self.run.faults.clone(),
            inner_loop_rmse_m,
            paper_source: self.paper.as_ref().and_then(|p| p.source.clone()),
            paper: self.paper.as_ref().map_or_else(Vec::new, |p| {
                let mut out = Vec::new();
                let mut add = |quantity: &str, paper: Option<f64>, ours: Option<f64>| {
                    if let (Some(paper), Some(ours)) = (paper, ours) {
                        out.push(PaperComparison {
                            quantity: quantity.into(),
                            paper,
                            ours,
                        });
                    }
                };
                add(
                    "overshoot on the real coordinates (m)",
                    p.overshoot_m,
                    Some(max_violation_m),
                );
                add(
                    "chattering on the reference coordinates (m)",
                    p.reference_chatter_m,
                    reference_mode.then_some(max_reference),
                );
                add(
                    "inner-loop position error (m, RMS)",
                    p.steady_state_error_m,
                    inner_loop_rmse_m,
                );
                add(
                    "constraints active at once",
                    p.max_active_constraints.map(f64::from),
                    Some(max_active as f64),
                );
                out
            }),
            corrective_work: reference_mode.then_some(CorrectiveWork {
                net_j: self.run.work_net,
                positive_j: self.run.work_positive,
            }),
            realtime: self.realtime.then(|| RealtimeReport {
                deadline_misses: self.deadline_misses,
                jitter_us: Percentiles::of(&mut self.lateness_us.clone()),
            }),
        }
    }
}

/// Placeholder until [`Instance::create`] installs the host's callback.
unsafe extern "C" fn dummy_log(_: *mut std::ffi::c_void, _: u32, _: *const u8, _: usize) {}

/// Loads, builds and runs a scene file headless; the report as a typed struct.
pub fn run_scene(path: impl AsRef<std::path::Path>, options: &RunOptions) -> Result<Report, HostError> {
    let scene = Scene::load(path)?;
    let sim = Simulation::new(&scene, options)?;
    Ok(sim.run(|_, _| {}))
}

/// Validates a scene and its wiring (loads and creates every plugin) without running it.
pub fn check_scene(path: impl AsRef<std::path::Path>, options: &RunOptions) -> Result<Vec<PluginReport>, HostError> {
    let scene = Scene::load(path)?;
    let sim = Simulation::new(&scene, options)?;
    if let Some(ghost) = scene.ghost()? {
        // The ghost scene must build too.
        Simulation::new(&Scene::load(ghost)?, options)?;
    }
    Ok(sim.plugin_reports())
}
