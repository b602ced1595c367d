//! A built scene: the [`Simulation`], its options and accessors, and the run loop. Its parts,
//! each one phase or concern: `build` (a scene into a simulation), `tick` (sense, the plugin
//! phases, actuate, the plant phase), `actuation` (the command into torques, the actuators'
//! limits), `delay`, `truth` (the rows on the true state after every plant step), `fault` (the
//! fault policy and its safe outputs), `summary` (the report), `snapshot`, `pacing`
//! (`--realtime`), `braking` (what each row can count on from the torque limits: `invar gamma`).

pub(crate) mod actuation;
pub(crate) mod braking;
pub(crate) mod build;
pub(crate) mod delay;
pub(crate) mod fault;
pub(crate) mod pacing;
pub(crate) mod plant_server;
pub(crate) mod snapshot;
pub(crate) mod summary;
pub(crate) mod tick;
pub(crate) mod truth;

use crate::error::HostError;
use crate::measure::rows::RowStats;
use crate::plant::Plant;
use crate::plugin::Instance;
use crate::report::Fidelity;
use crate::report::{PluginReport, Report};
use crate::scene::{ConstraintFault, Kind, Limits, PaperSection, Scene, Supervised};
use crate::sim::actuation::{Actuation, ReferenceState};
use crate::sim::delay::Delay;
use invar_abi::check::FrameGuard;
use invar_abi::{AbiRow, Frame, MAX_ROWS};
use invar_model::rac::{RacOptions, RacOutput};
use invar_model::{Dynamics, Model};
use invar_plant::sensors::{Encoder, ForceSensor, JointVelocity};
use invar_robot::Robot;
use nalgebra::Vector3;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// Time constant of the host's safe braking (s): ẍ = −ẋ / τ.
pub const BRAKE_TIME_CONSTANT: f64 = 0.1;

/// How to run a scene.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Override the scene's duration (s).
    pub duration: Option<f64>,
    /// Directories searched for plugin libraries after the scene's own directory and before
    /// [`default_plugin_dirs`] ([`PLUGIN_PATH_VAR`], then the executable's directory), which
    /// are always searched last. A test crate outside this workspace sets
    /// `INVAR_PLUGIN_PATH` to find the shipped plugins.
    pub plugin_dirs: Vec<PathBuf>,
    /// Pace ticks to wall-clock time and record deadline misses and jitter.
    pub realtime: bool,
    /// The program and arguments that run a process-isolated plugin (empty: find
    /// `invar-plugin-worker` in the plugin directories; the `invar` binary passes itself).
    pub plugin_worker: Vec<String>,
    /// Watches every in-process plugin call (`create`, `tick`, `evaluate`) against its budget:
    /// a call that never returns is handed to the watchdog's handler instead of hanging the
    /// run. `None`: no watchdog (a hanging call hangs the caller).
    pub watchdog: Option<crate::Watchdog>,
}

/// The environment variable naming more plugin directories, separated as `PATH` is (`:` on
/// Unix): searched after the scene's directory and any `--plugin-dir`, before the executable's
/// own directory. Point it at a build of this repository (`…/invar/target/release/deps`) to run
/// scenes with the shipped plugins from a test crate outside the workspace.
pub const PLUGIN_PATH_VAR: &str = "INVAR_PLUGIN_PATH";

/// The directories of [`PLUGIN_PATH_VAR`], then the running executable's `deps/`
/// subdirectory, its own directory (and its parent, for a test binary in `deps/`): where cargo
/// places the workspace's plugin libraries.
pub fn default_plugin_dirs() -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = std::env::var_os(PLUGIN_PATH_VAR)
        .map(|v| {
            std::env::split_paths(&v)
                .filter(|p| !p.as_os_str().is_empty())
                .collect()
        })
        .unwrap_or_default();
    if let Some(dir) = std::env::current_exe()
        .ok()
        .and_then(|e| e.parent().map(|p| p.to_path_buf()))
    {
        // `deps/` first: cargo rebuilds the libraries there with the binary that depends on
        // them, while the copies next to the binary are only refreshed when a plugin package
        // is built on its own, and may be stale.
        out.push(dir.join("deps"));
        out.push(dir.clone());
        if dir.file_name().is_some_and(|n| n == "deps")
            && let Some(parent) = dir.parent()
        {
            out.push(parent.to_path_buf());
        }
    }
    out
}

/// A plugin in the tick, with its fault state.
pub(crate) struct Slot {
    pub(crate) name: String,
    pub(crate) kind: Kind,
    pub(crate) path: PathBuf,
    /// The scene's config table for the plugin (empty if none).
    pub(crate) config: toml::Table,
    pub(crate) instance: Instance,
    pub(crate) faulted: bool,
    /// Last valid reference (reference plugins; a constraint set's last valid rows are the
    /// guard's).
    pub(crate) backup_reference: [[f64; invar_abi::MAX_INPUTS]; 3],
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

/// The host's state that ticks change, besides the plant, the frames and the plugins.
#[derive(Clone)]
pub(crate) struct RunState {
    /// The distances to the obstacles measured so far (`measure/clearance.rs`).
    pub(crate) clearance: crate::measure::clearance::ClearanceStats,
    pub(crate) dynamics: Dynamics,
    pub(crate) rac_out: RacOutput,
    pub(crate) reference: ReferenceState,
    pub(crate) force_sensor: Option<ForceSensor>,
    /// The joint-velocity estimator, when the controller does not see the plant's q̇.
    pub(crate) velocity: Option<JointVelocity>,
    /// Torques (and their inputs) in flight under an actuation delay.
    pub(crate) delay: Delay,
    pub(crate) guard: FrameGuard,
    pub(crate) row_unit: [crate::measure::unit::RowUnit; MAX_ROWS],
    pub(crate) rows: [RowStats; MAX_ROWS],
    pub(crate) prev_binding: u64,
    pub(crate) tracking_sq: f64,
    pub(crate) tracking_n: u64,
    pub(crate) last_supervisor_us: f32,
    pub(crate) infeasible_ticks: u64,
    /// Ticks whose supervisor status said `unsettled` (a predicted row left above 0).
    pub(crate) unsettled_ticks: u64,
    pub(crate) saturated_ticks: u64,
    pub(crate) singular_ticks: u64,
    pub(crate) max_active: u32,
    pub(crate) faults: Vec<crate::report::Fault>,
    /// Whether a write no per-call check covered was reported (once per run).
    pub(crate) unattributed_reported: bool,
    /// The host brakes the arm (a constraint set failed under [`ConstraintFault::Brake`], or
    /// an external plant's states were missed).
    pub(crate) braking: bool,
    /// The tick from which the host brakes for an external plant's missed states.
    pub(crate) plant_braking: Option<u64>,
    /// The external plant's session ended (reported once).
    pub(crate) plant_ended: bool,
    /// The sense phase writes the actuators' bounds on u: some plugin reads
    /// [`invar_abi::fields::ACTUATION`], or the built-in supervisor stands in. Run state, so
    /// that a snapshot from before a supervisor's fault restores it.
    pub(crate) writes_actuation: bool,
    /// Per row: its values come from the true-state measurement (`truth.rs`): every row of a
    /// set with `evaluate` when the tick's rows are not on the true state, and a faulted set's.
    pub(crate) row_measured: [bool; MAX_ROWS],
    /// Whether the rows are measured after every plant step (some `row_measured`).
    pub(crate) measuring: bool,
    /// Per slot: the tick from which a constraint set is not measured, and why.
    pub(crate) unmeasured: Vec<Option<(u64, String)>>,
    /// The URDF joint limits measured so far (`measure/joints.rs`).
    pub(crate) joints: crate::measure::joints::JointLimitStats,
    /// The supervised state the guard's rows (every set's last accepted) hold at: the last
    /// tick's, from which a faulted set's rows are carried (`fault/held.rs`).
    pub(crate) rows_state: crate::sim::fault::State,
    /// The built-in supervisor that replaces a faulted one (`fault/fallback.rs`).
    pub(crate) fallback: crate::sim::fault::Fallback,
    /// How fast the command changes (`measure/command.rs`).
    pub(crate) command: crate::measure::command::CommandStats,
}

/// A scene, built and ready to tick.
pub struct Simulation {
    /// Everything else a tick changes (saved whole in a [`crate::Snapshot`]).
    pub(crate) run: RunState,
    pub(crate) name: String,
    pub(crate) robot: Robot,
    pub(crate) dt: f64,
    pub(crate) ticks_total: u64,
    pub(crate) model: Model,
    pub(crate) plant: Plant,
    pub(crate) rac: RacOptions,
    pub(crate) frame: Box<Frame>,
    /// The frame the constraint sets are evaluated on for the real coordinates (Fig. 6) and
    /// the true state (`truth.rs`).
    pub(crate) scratch: Box<Frame>,
    /// The model at the plant's true state (`truth.rs`).
    pub(crate) truth: Dynamics,
    /// Plant steps per tick (`[plant] substeps`).
    pub(crate) substeps: u32,
    /// Whether the rows are measured on the true state after every plant step, because the
    /// tick's own rows are not on it (encoders, estimated velocity, prediction, substeps).
    pub(crate) measures_truth: bool,
    /// The chain's URDF joint limits, measured by the host after every plant step.
    pub(crate) joint_meter: crate::measure::joints::JointLimitMeter,
    /// The chain's joint names, for the report.
    pub(crate) joint_names: Vec<String>,
    /// The supervised state handed to the plugins is predicted over the actuation delay.
    pub(crate) predict_delay: bool,
    /// What the loop idealises (the report's label).
    pub(crate) fidelity: Fidelity,
    pub(crate) slots: Vec<Slot>,
    pub(crate) supervised: Supervised,
    pub(crate) actuation: Actuation,
    pub(crate) force_compensation: bool,
    /// Torque and torque-rate limits (`actuation/limits.rs`).
    pub(crate) actuator_limits: crate::sim::actuation::ActuatorLimits,
    pub(crate) encoder: Option<Encoder>,
    pub(crate) row_names: Vec<String>,
    pub(crate) has_reference: bool,
    /// Some plugin is an operator (called before every plant step, `tick.rs`).
    pub(crate) has_operator: bool,
    /// Whole-tick and supervisor-call durations (µs).
    pub(crate) tick_us: crate::measure::histogram::Histogram,
    pub(crate) supervisor_us: crate::measure::histogram::Histogram,
    pub(crate) paper: Option<PaperSection>,
    pub(crate) realtime: bool,
    /// Tick-start lateness under `--realtime` (µs).
    pub(crate) lateness_us: crate::measure::histogram::Histogram,
    pub(crate) deadline_misses: u64,
    /// What the system granted the paced loop (`--realtime`).
    pub(crate) granted: Option<crate::report::Granted>,
    /// Bounds on plugin outputs (`[limits]`).
    pub(crate) limits: Limits,
    /// The longest a plugin's tick may take (`[limits] call_budget_ms`).
    pub(crate) call_budget: Duration,
    /// The answer to a failed constraint set (`[faults] constraint`).
    pub(crate) constraint_fault: ConstraintFault,
    /// The robot's distance to the obstacles, measured after every plant step (scenes with
    /// `[[obstacles]]`).
    pub(crate) clearance: Option<crate::measure::clearance::Clearance>,
    /// The scene's `--set` overrides, for the report.
    pub(crate) overrides: Vec<String>,
}

impl Simulation {
    /// What the scene's loop idealises and models (the report's `fidelity`).
    pub fn fidelity(&self) -> &Fidelity {
        &self.fidelity
    }

    /// The scene's obstacles and the robot's collision shapes per body (scenes with
    /// `[[obstacles]]` or `[self_collision]`; the obstacles may be none), for drawing.
    pub fn obstacle_geometry(&self) -> Option<(&invar_geometry::BodyShapes, &[invar_geometry::Obstacle])> {
        self.clearance.as_ref().map(|c| (c.bodies(), c.obstacles()))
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

    /// Joint torques commanded in the last tick (saturated), N·m; under `[control]
    /// delay_ticks = d` the plant is driven by the ones commanded d ticks earlier.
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
            kind: s.kind.name().into(),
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

    /// The plant the run drives (rapier in this process, or an external plant's last state).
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

    /// The constraint rows on the robot's real coordinates and true state, where they differ
    /// from the rows the supervisor saw ([`Frame::rows`]): in Fig. 6 scenes (evaluated on the
    /// tool's state instead of the reference's) and wherever the host measures the true state
    /// (encoders, estimated velocity, prediction, substeps: then at the end of the tick's last
    /// plant step). `None` otherwise, where [`Frame::rows`] already are. Updated each tick.
    pub fn real_rows(&self) -> Option<&[AbiRow]> {
        (self.supervised == Supervised::Reference || self.measures_truth)
            .then(|| &self.scratch.rows[..self.frame.row_count as usize])
    }

    /// The supervisor call's time in the last tick (µs).
    pub fn last_supervisor_us(&self) -> f32 {
        self.run.last_supervisor_us
    }

    /// The supervised reference state (x_d, ẋ_d) in reference mode.
    pub fn reference_state(&self) -> (Vector3<f64>, Vector3<f64>) {
        (self.run.reference.x_d, self.run.reference.v_d)
    }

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
        let mut pacer = self.realtime.then(|| crate::sim::pacing::Pacer::start(dt));
        if let Some(p) = &pacer {
            self.granted = Some(p.granted().clone());
        }
        let dt_ns = dt.as_nanos() as u64;
        for k in 0..self.ticks_total {
            if let Some(p) = &mut pacer {
                let late_ns = p.wait(k);
                if late_ns > dt_ns {
                    self.deadline_misses += 1;
                }
                self.lateness_us.record(late_ns as f64 * 1e-3);
            }
            self.step();
            observe(&self);
            if k % 1000 == 999 {
                progress(k + 1, self.ticks_total);
            }
            if self.plant_done() {
                break;
            }
        }
        self.plant.finish();
        let wall = start.elapsed().as_secs_f64();
        drop(pacer);
        self.report(wall)
    }
}

impl Simulation {
    /// Whether an external plant has ended the run: its session ended, or its time (its
    /// states' count) reached the scene's duration, ahead of the host's ticks when states were
    /// missed. Never for rapier, whose ticks are the run's.
    fn plant_done(&self) -> bool {
        self.plant
            .external()
            .is_some_and(|e| e.ended().is_some() || e.seq() >= self.ticks_total)
    }
}

/// Loads, builds and runs a scene file headless; the report as a typed struct.
pub fn run_scene(path: impl AsRef<std::path::Path>, options: &RunOptions) -> Result<Report, HostError> {
    let scene = Scene::load(path)?;
    let sim = Simulation::new(&scene, options)?;
    Ok(sim.run(|_, _| {}))
}

/// Validates a scene and its wiring (loads and creates every plugin) without running it.
pub fn check_scene(path: impl AsRef<std::path::Path>, options: &RunOptions) -> Result<Vec<PluginReport>, HostError> {
    check_scene_with(path, &[], options)
}

/// [`check_scene`] with `--set` overrides (not applied to the ghost scene).
pub fn check_scene_with(
    path: impl AsRef<std::path::Path>,
    overrides: &[crate::Override],
    options: &RunOptions,
) -> Result<Vec<PluginReport>, HostError> {
    let scene = Scene::load_with(path, overrides)?;
    let sim = Simulation::new(&scene, options)?;
    if let Some(ghost) = scene.ghost()? {
        // The ghost scene must build too.
        Simulation::new(&Scene::load(ghost)?, options)?;
    }
    Ok(sim.plugin_reports())
}
