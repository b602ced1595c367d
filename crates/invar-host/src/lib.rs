//! The Invar host: scene files, plugin loading through the C ABI, the deterministic tick loop
//! with its fault policy, and the run report.
//!
//! Headless scene tests use this crate directly:
//!
//! ```no_run
//! let report = invar_host::run_scene("scenes/trajectory_supervision.toml", &Default::default()).unwrap();
//! assert!(report.max_violation_m <= 1e-6);
//! ```

mod actuation;
mod build;
mod clearance;
mod config_text;
mod delay;
mod error;
mod fault;
mod fidelity;
mod guard;
mod histogram;
mod isolation;
mod limits;
mod measure;
mod overrides;
mod pacing;
mod paper;
mod plugin;
mod report;
mod run;
mod scene;
mod snapshot;
mod stats;
mod tick;
mod validate;
mod watchdog;

pub use config_text::flat_toml;
pub use error::{HostError, Location};
pub use guard::group_names;
pub use histogram::Histogram;
pub use isolation::serve as serve_plugin_worker;
pub use overrides::Override;
pub use pacing::Granted;
pub use plugin::{Declaration, Instance, Isolated, load_declaration};
pub use report::{
    ClearanceReport, ConstraintReport, CorrectiveWork, Fault, Fidelity, JointLimitReport, LatenessBin, PaperComparison,
    Percentiles, PluginReport, RealtimeReport, Report, Unmeasured,
};
pub use run::{
    BRAKE_TIME_CONSTANT, ConstraintSet, PLUGIN_PATH_VAR, RunOptions, Simulation, check_scene, check_scene_with,
    default_plugin_dirs, run_scene,
};
pub use scene::{
    ChainSection, ConstraintFault, ControlSection, FaultsSection, Isolation, Kind, Limits, ModelSection, PaperSection,
    PlantSection, PluginEntry, RecordingSection, Scene, SceneFile, SceneKind, SensorSection, Supervised,
    VelocitySensing, library_file_name, plugin_candidates,
};
pub use snapshot::Snapshot;
pub use stats::in_metres;
pub use validate::{MAX_DELAY_TICKS, MAX_DT, MAX_LIMIT, MAX_SOLVER_ITERATIONS, MAX_SUBSTEPS, MAX_TICKS};
pub use watchdog::{Call, Hang, Watchdog};
