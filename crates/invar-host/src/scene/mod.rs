//! Scene files: the TOML schema, loading with file:line:column errors, and path resolution.
//! Its parts: `overrides` (`--set`), `validate` (the checks of values serde cannot express),
//! `limits` (`[limits]`), `config_text` (a plugin's config table as text).

pub(crate) mod config_text;
pub(crate) mod limits;
pub(crate) mod overrides;
pub(crate) mod validate;

use crate::error::{HostError, Location};
use invar_abi::PluginKind;
pub use limits::Limits;
use serde::Deserialize;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// A scene as written in its TOML file. Unknown keys anywhere are errors.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// Display name (default: the file stem).
    pub name: Option<String>,
    /// URDF path, relative to the scene file.
    pub robot: Spanned<String>,
    /// The tool link (default: the deepest leaf); `[chain] tool` says the same.
    pub tool_frame: Option<String>,
    /// Which part of the robot is the simulated chain, its tool point and its mounting.
    #[serde(default)]
    pub chain: ChainSection,
    /// Tick length (s).
    pub dt: f64,
    /// Run length (s).
    pub duration: f64,
    /// Initial joint positions.
    pub initial_q: Spanned<Vec<f64>>,
    /// Initial joint velocities (default zero).
    pub initial_qd: Option<Vec<f64>>,
    /// Per-joint torque saturation (default: the URDF efforts).
    pub torque_limits: Option<Spanned<Vec<f64>>>,
    /// Per-joint torque-rate limits (N·m/s; default none): from the second tick on, each
    /// commanded torque moves by at most this · dt from the last (libfranka: 1000).
    pub torque_rate_limits: Option<Spanned<Vec<f64>>>,
    /// Plant options.
    #[serde(default)]
    pub plant: PlantSection,
    /// The controller's model (deliberate model error goes here).
    #[serde(default)]
    pub model: ModelSection,
    /// Sensor models.
    #[serde(default)]
    pub sensors: SensorSection,
    /// Which system is supervised and what runs after the supervisor.
    #[serde(default)]
    pub control: ControlSection,
    /// The plugins, in order within each kind.
    #[serde(default)]
    pub plugins: Vec<PluginEntry>,
    /// Obstacles in the world (`invar_geometry::ObstacleSpec`): colliders in the plant, and
    /// the robot's distance to them measured after every step.
    #[serde(default)]
    pub obstacles: Vec<invar_geometry::ObstacleSpec>,
    /// The arm's own pairs of links to keep apart (`invar_geometry::SelfCollisionSpec`): the
    /// host measures their distance after every step, a `collision` set with
    /// `self_collision = true` supervises them.
    pub self_collision: Option<invar_geometry::SelfCollisionSpec>,
    /// Published figures to print beside the run's own (`invar run` summary, report `paper`).
    pub paper: Option<PaperSection>,
    /// What a recording adds (the Rerun recorder reads it; runs without recording ignore it).
    #[serde(default)]
    pub recording: RecordingSection,
    /// Bounds on plugin outputs: beyond them an output is a fault of its writer.
    #[serde(default)]
    pub limits: Limits,
    /// The host's safe states where the scene may choose.
    #[serde(default)]
    pub faults: FaultsSection,
}

/// `[chain]`: which part of the robot is the simulated chain (`invar_robot::ChainTable`).
pub type ChainSection = invar_robot::ChainTable;

/// `[faults]`: what the host does when a plugin fails (the other kinds' safe outputs are fixed:
/// see ARCHITECTURE.md).
#[derive(Debug, Clone, Copy, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultsSection {
    /// After a constraint set fails.
    #[serde(default)]
    pub constraint: ConstraintFault,
}

/// The host's answer to a failed constraint set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ConstraintFault {
    /// Brake the arm to rest within the rows: the supervisor gets the braking nominal
    /// −ṡ/0.1 s, on every set's rows, the failed set's last valid ones carried along the state.
    #[default]
    Brake,
    /// Carry the set's last valid rows along the state and go on under the nominal (the run is
    /// marked faulted).
    Hold,
}

/// `[recording]`: extras for the recorder.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecordingSection {
    /// A companion scene (relative to this file) run beforehand, whose tool path is drawn as a
    /// ghost beside this run's, e.g. the unsupervised run (the paper's Fig. 3).
    pub ghost: Option<Spanned<String>>,
}

/// `[paper]`: the figures a scene reproduces, as published. Every key is optional.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PaperSection {
    /// Where the figures come from (e.g. "Fig. 5").
    pub source: Option<String>,
    /// Worst overshoot beyond a constraint on the robot's real coordinates (m).
    pub overshoot_m: Option<f64>,
    /// Largest excursion beyond a constraint on the supervised reference (m): the chattering.
    pub reference_chatter_m: Option<f64>,
    /// Tool-to-reference position error of the inner loop during contact (m).
    pub steady_state_error_m: Option<f64>,
    /// Most constraints active at once.
    pub max_active_constraints: Option<u32>,
}

/// `[plant]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantSection {
    /// Viscous damping per joint (default: URDF `<dynamics damping>`).
    pub damping: Option<Vec<f64>>,
    /// Dry friction per joint (default: URDF `<dynamics friction>`).
    pub friction: Option<Vec<f64>>,
    /// Armature per joint (default zero).
    pub armature: Option<Vec<f64>>,
    /// rapier solver iterations (default 1).
    pub solver_iterations: Option<usize>,
    /// Hard stops at the URDF limits (default true).
    pub joint_limits: Option<bool>,
    /// rapier steps per control tick, each of dt / substeps, with the tick's torques and force
    /// held (zero-order hold); violations are measured on the true state after every one
    /// (default 1).
    pub substeps: Option<u32>,
    /// Which plant the run drives: rapier in the host's process (the default), or a plant in
    /// another process reached over the external-plant protocol at `address`
    /// (`docs/external-plant.md`). The rapier keys above then describe the plant only to
    /// `invar plant-server`.
    #[serde(default)]
    pub kind: PlantKind,
    /// The external plant's address: `unix:PATH` or `udp:HOST:PORT` (with `kind = "external"`).
    pub address: Option<String>,
    /// How long the host waits for the external plant's next state before counting it missed
    /// (ms; default 10 ticks).
    pub deadline_ms: Option<f64>,
    /// Missed states in a row after which the host brakes the arm for the rest of the run
    /// (default 3).
    pub max_missed: Option<u32>,
    /// Silence after which the run ends (s; default 1): the plant stopped answering.
    pub timeout_s: Option<f64>,
    /// What the host sends an external plant (default torques): for an arm that takes joint
    /// positions or velocities, the tick's torques integrated over one tick through the
    /// controller's model.
    pub command: Option<PlantCommand>,
}

/// `[plant] command`: what the host sends an external plant each tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlantCommand {
    /// Joint torques, held over the step.
    Torque,
    /// Joint positions to reach by the next state.
    Position,
    /// Joint velocities to hold until the next state.
    Velocity,
}

/// `[plant] kind`: the plant a run drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlantKind {
    /// The scene's arm simulated in rapier, in the host's process.
    #[default]
    Rapier,
    /// A plant in another process or a real arm, over the external-plant protocol.
    External,
}

/// `[model]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelSection {
    /// Factor on every link mass (and inertia).
    pub mass_scale: Option<f64>,
    /// Extra factor on every link inertia.
    pub inertia_scale: Option<f64>,
    /// Factor on the URDF damping the model assumes.
    pub damping_scale: Option<f64>,
    /// Armature the model assumes (default: the plant's).
    pub armature: Option<Vec<f64>>,
}

/// Default cut-off of the filtered joint-velocity estimate (`[sensors] velocity_cutoff_hz`).
pub const VELOCITY_CUTOFF_HZ: f64 = 200.0;

/// Default model-acceleration error the velocity observer assumes (`[sensors]
/// observer_accel_error`, rad/s²).
pub const OBSERVER_ACCEL_ERROR: f64 = 1.0;

/// `[sensors]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorSection {
    /// Encoder counts per joint revolution (ViSHaRD3: 200000); none = exact angles.
    pub encoder_counts_per_rev: Option<f64>,
    /// F/T sensor noise standard deviation per axis (N).
    pub force_noise_std: Option<f64>,
    /// F/T sensor bias (N).
    pub force_bias: Option<[f64; 3]>,
    /// F/T sensor bandwidth: a first-order low-pass at this cut-off (Hz); none: unlimited.
    pub force_cutoff_hz: Option<f64>,
    /// Mass of the handle between the F/T sensor and the operator's hand (kg, default 0): the
    /// sensor sees the hand's force minus the handle's inertial force.
    pub force_handle_mass: Option<f64>,
    /// Seed of the noise.
    pub seed: Option<u64>,
    /// The joint velocity the controller sees: `"exact"` (the plant's own; the default without
    /// encoders), `"difference"`, `"filtered"` (estimated from the encoder readings; with
    /// encoders the default is `"filtered"`) or `"observer"` (the readings and the
    /// acceleration the applied torques give through the controller's model; needs encoders).
    pub velocity: Option<VelocitySensing>,
    /// Cut-off of the `"filtered"` estimate's first-order low-pass (Hz, default 200).
    pub velocity_cutoff_hz: Option<f64>,
    /// The `"observer"`'s assumed error of the model's joint acceleration, a standard deviation
    /// (rad/s², default 1): larger trusts the readings more.
    pub observer_accel_error: Option<f64>,
}

/// How the controller's joint velocity is obtained (`[sensors] velocity`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VelocitySensing {
    /// The plant's true q̇ (an idealisation when encoders quantise q).
    Exact,
    /// (qₖ − qₖ₋₁)/dt of the encoder readings.
    Difference,
    /// The difference through a first-order low-pass at `velocity_cutoff_hz`.
    Filtered,
    /// A per-joint steady-state Kalman filter whose prediction carries the acceleration the
    /// applied torques give through the controller's model (`invar_plant::sensors::VelocityObserver`).
    Observer,
}

pub use invar_abi::Supervised;

/// `[control] supervised` by name ([`Supervised::from_name`]).
fn supervised_by_name<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Supervised, D::Error> {
    let name = String::deserialize(d)?;
    Supervised::from_name(&name).ok_or_else(|| {
        const NAMES: [&str; 3] = [
            Supervised::Tool.name(),
            Supervised::Reference.name(),
            Supervised::Joints.name(),
        ];
        serde::de::Error::unknown_variant(&name, &NAMES)
    })
}

/// `[control]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControlSection {
    /// The supervised system.
    #[serde(default, deserialize_with = "supervised_by_name")]
    pub supervised: Supervised,
    /// Inner loop stiffness k_p (reference mode; 1/s²).
    pub inner_kp: Option<f64>,
    /// Inner loop damping (default 2√k_p).
    pub inner_kd: Option<f64>,
    /// Add −Jᵀf̂ (measured force) to the torque (eq. 23).
    #[serde(default)]
    pub force_compensation: bool,
    /// Mass of the supervised reference (kg, reference mode) for the report's corrective work;
    /// default 1 (the work is then per kg).
    pub reference_mass: Option<f64>,
    /// Actuation delay in ticks: the torque computed from the samples of tick k acts from
    /// tick k + delay_ticks on (default 0).
    pub delay_ticks: Option<u32>,
    /// With a delay, hand the plugins the supervised state predicted over the delay: the
    /// tool's, by the model's forward dynamics at the sensed state under the torques still in
    /// flight (saturation included; `sim/delay.rs`), so that the supervisor decides for the state
    /// its input will act on (tool supervision only; default false).
    #[serde(default)]
    pub predict_delay: bool,
}

/// A plugin kind as written in scenes (`kind = "nominal"`): the ABI's [`PluginKind`], whose
/// table holds the names, phases and outputs.
pub type Kind = PluginKind;

/// [`Kind`] read from a scene by its name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SceneKind(pub PluginKind);

impl<'de> Deserialize<'de> for SceneKind {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let name = String::deserialize(d)?;
        PluginKind::from_name(&name).map(SceneKind).ok_or_else(|| {
            let names: Vec<_> = PluginKind::ALL.iter().map(|k| format!("`{}`", k.name())).collect();
            serde::de::Error::custom(format!(
                "unknown plugin kind `{name}`, expected one of {}",
                names.join(", ")
            ))
        })
    }
}

/// One `[[plugins]]` entry.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PluginEntry {
    /// The entry's name in logs and reports (default: the plugin's own name).
    pub name: Option<String>,
    /// The expected kind (checked against the library's declaration).
    pub kind: Spanned<SceneKind>,
    /// Library file, or a bare library name (`invar_plugin_pd` → `libinvar_plugin_pd.so`).
    pub path: Spanned<String>,
    /// The plugin's own configuration table.
    #[serde(default)]
    pub config: Option<Spanned<toml::Table>>,
    /// Where the plugin runs: in the host's process (default) or in a worker process of its own.
    #[serde(default)]
    pub isolation: Isolation,
}

/// Where a plugin runs (`isolation = "in_process" | "process"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Isolation {
    /// In the host's process: a call costs nanoseconds, but a hang, `abort()` or segfault in
    /// the plugin takes the host with it.
    #[default]
    InProcess,
    /// In a worker process: a hang, `abort()`, segfault or `exit()` is a fault of the plugin and
    /// the host goes on to its safe state; a call costs a round trip between processes.
    Process,
}

/// A scene file read from disk: its text (for error locations) and parsed content.
#[derive(Debug, Clone)]
pub struct Scene {
    /// The file.
    pub path: PathBuf,
    /// Its text.
    pub text: String,
    /// The parsed scene.
    pub file: SceneFile,
    /// The file's own text and the `--set` edits that made `text` from it (none without).
    pub(crate) patched: Option<crate::scene::overrides::Patched>,
}

impl Scene {
    /// Reads and parses a scene file; errors carry file:line:column.
    pub fn load(path: impl AsRef<Path>) -> Result<Scene, HostError> {
        Scene::load_with(path, &[])
    }

    /// Reads a scene file and applies `--set` overrides to it before parsing (see
    /// [`crate::Override`]): their values are checked as the file's own, errors in them name
    /// the `--set`, and every other location stays the file's.
    pub fn load_with(path: impl AsRef<Path>, overrides: &[crate::Override]) -> Result<Scene, HostError> {
        let path = path.as_ref().to_path_buf();
        let bytes = std::fs::read(&path).map_err(|e| HostError::Io {
            path: path.clone(),
            message: e.to_string(),
        })?;
        let text = String::from_utf8(bytes).map_err(|e| {
            // Located at the first byte that is not UTF-8.
            let valid = e.utf8_error().valid_up_to();
            let prefix = String::from_utf8_lossy(&e.as_bytes()[..valid]).into_owned();
            HostError::Scene {
                at: Location::at(&path, &prefix, valid),
                message: "the scene is not UTF-8 text (TOML files are UTF-8)".into(),
            }
        })?;
        if overrides.is_empty() {
            return Scene::parse(path, text);
        }
        let (patched_text, patched) =
            crate::scene::overrides::apply(&text, overrides).map_err(|e| HostError::Scene {
                at: Location::file(&path),
                message: e.to_string(),
            })?;
        Scene::parse_patched(path, patched_text, Some(patched))
    }

    /// Parses scene text that came from `path`.
    pub fn parse(path: PathBuf, text: String) -> Result<Scene, HostError> {
        Scene::parse_patched(path, text, None)
    }

    /// The `--set` overrides applied, as given (empty without).
    pub fn overrides(&self) -> Vec<String> {
        self.patched.as_ref().map_or_else(Vec::new, |p| p.given.clone())
    }

    fn parse_patched(
        path: PathBuf,
        text: String,
        patched: Option<crate::scene::overrides::Patched>,
    ) -> Result<Scene, HostError> {
        let locate = |offset: usize| match &patched {
            None => Location::at(&path, &text, offset),
            Some(p) => {
                let (o, via) = p.original_offset(offset);
                Location {
                    via: via.map(|q| q.label.clone()),
                    ..Location::at(&path, &p.original, o)
                }
            }
        };
        let file: SceneFile = toml::from_str(&text).map_err(|e| {
            let at = e
                .span()
                .map(|s| locate(s.start))
                .unwrap_or_else(|| Location::file(&path));
            // Quote the offending line of the file under the message (not for a --set value).
            let source = patched.as_ref().map_or(text.as_str(), |p| p.original.as_str());
            let line = source
                .lines()
                .nth(at.line.saturating_sub(1))
                .filter(|_| at.line > 0 && at.via.is_none());
            let quoted = line.map_or(String::new(), |l| format!("\n    | {l}"));
            HostError::Scene {
                at,
                message: format!("{}{quoted}", e.message()),
            }
        })?;
        let scene = Scene {
            path,
            text,
            file,
            patched,
        };
        scene.check_values()?;
        Ok(scene)
    }

    /// Location of a byte offset in the scene text: in the file, or in the `--set` it came from.
    pub fn location(&self, offset: usize) -> Location {
        match &self.patched {
            None => Location::at(&self.path, &self.text, offset),
            Some(p) => {
                let (o, via) = p.original_offset(offset);
                Location {
                    via: via.map(|q| q.label.clone()),
                    ..Location::at(&self.path, &p.original, o)
                }
            }
        }
    }

    /// The scene's display name.
    pub fn name(&self) -> String {
        self.file.name.clone().unwrap_or_else(|| {
            self.path
                .file_stem()
                .map_or("scene".into(), |s| s.to_string_lossy().into_owned())
        })
    }

    /// The ghost scene's file (`[recording] ghost`), resolved against the scene's directory;
    /// an error at its line if the file is missing. Only recordings and `invar check` ask:
    /// a headless run does not need the ghost.
    pub fn ghost(&self) -> Result<Option<PathBuf>, HostError> {
        let Some(g) = &self.file.recording.ghost else {
            return Ok(None);
        };
        let path = self.dir().join(g.get_ref());
        if !path.is_file() {
            return Err(HostError::Scene {
                at: self.location(g.span().start),
                message: format!("ghost scene {} not found next to the scene", g.get_ref()),
            });
        }
        Ok(Some(path))
    }

    /// The scene file's directory.
    pub fn dir(&self) -> PathBuf {
        self.path.parent().map_or_else(|| PathBuf::from("."), Path::to_path_buf)
    }
}

/// The platform file name of a library called `name` (`libname.so`, `libname.dylib`, `name.dll`).
pub fn library_file_name(name: &str) -> String {
    format!("{}{name}{}", std::env::consts::DLL_PREFIX, std::env::consts::DLL_SUFFIX)
}

/// Candidate files for a plugin `path`: relative to the scene directory, then in each plugin
/// directory. A bare name without extension or directory is a library name.
pub fn plugin_candidates(path: &str, scene_dir: &Path, plugin_dirs: &[PathBuf]) -> Vec<PathBuf> {
    let p = Path::new(path);
    let file = if p.extension().is_none() && p.parent().is_none_or(|d| d.as_os_str().is_empty()) {
        PathBuf::from(library_file_name(path))
    } else {
        p.to_path_buf()
    };
    if file.is_absolute() {
        return vec![file];
    }
    let mut out = vec![scene_dir.join(&file)];
    out.extend(plugin_dirs.iter().map(|d| d.join(&file)));
    out
}
