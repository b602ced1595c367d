//! The Invar host: scene files, plugin loading through the C ABI, the deterministic tick loop
//! with its fault policy, and the run report.
//!
//! Headless scene tests use this crate directly:
//!
//! ```no_run
//! let report = invar_host::run_scene("scenes/trajectory_supervision.toml", &Default::default()).unwrap();
//! assert!(report.max_violation_m <= 1e-6);
//! ```

// The folders, lowest first; each imports only those above it in this list (ARCHITECTURE.md,
// "The host's folders"; `tests/host/imports.rs` checks it).
mod error;
mod measure;
mod plant;
mod plugin;
mod report;
mod scene;
mod sim;

pub use error::{HostError, Location};
pub use invar_abi::check::group_names;
pub use measure::histogram::Histogram;
pub use measure::unit::in_units;
pub use plant::{External, Plant};
pub use plugin::isolation::worker::serve as serve_plugin_worker;
pub use plugin::watchdog::{Call, Hang, Watchdog};
pub use plugin::{CallError, CreateError, Declaration, Instance, Isolated, LoadError, load_declaration};
pub use report::Granted;
pub use report::{
    ClearanceReport, ConstraintReport, CorrectiveWork, ExternalPlantReport, Fault, Fidelity, JointLimitReport,
    LatenessBin, PaperComparison, Percentiles, PluginReport, RealtimeReport, Report, Unmeasured,
};
pub use scene::config_text::flat_toml;
pub use scene::overrides::{Override, OverrideError};
pub use scene::validate::{MAX_DELAY_TICKS, MAX_DT, MAX_LIMIT, MAX_SOLVER_ITERATIONS, MAX_SUBSTEPS, MAX_TICKS};
pub use scene::{
    ChainSection, ConstraintFault, ControlSection, FaultsSection, Isolation, Kind, Limits, ModelSection, PaperSection,
    PlantCommand, PlantKind, PlantSection, PluginEntry, RecordingSection, Scene, SceneFile, SceneKind, SensorSection,
    Supervised, VelocitySensing, library_file_name, plugin_candidates,
};
pub use sim::braking::{Braking, RowBraking};
pub use sim::plant_server::{ServeOptions, Served, serve_plant};
pub use sim::snapshot::Snapshot;
pub use sim::{
    BRAKE_TIME_CONSTANT, ConstraintSet, PLUGIN_PATH_VAR, RunOptions, Simulation, check_scene, check_scene_with,
    default_plugin_dirs, run_scene,
};
