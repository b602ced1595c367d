//! The scene's plugins, loaded in phase order (stable within a phase), created, and wired:
//! each kind as declared, writes within its kind's output, every field read written by an
//! earlier phase, rows within the frame, exactly one supervisor, something writing
//! `u_corrected`.

use crate::error::{HostError, Location};
use crate::plugin::{Declaration, Instance, Isolated, load_declaration};
use crate::scene::{Isolation, Kind, PluginEntry, Scene, Supervised, plugin_candidates};
use crate::sim::{RunOptions, Slot, default_plugin_dirs};
use invar_abi::check::group_names;
use invar_abi::{CreateInfo, MAX_INPUTS, MAX_ROWS, fields};
use invar_robot::Joint;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// The created plugins in tick order.
pub(super) struct Plugins {
    pub(super) slots: Vec<Slot>,
    /// `entry/row` for every row, in frame order.
    pub(super) row_names: Vec<String>,
    /// The frame's rows.
    pub(super) row_count: u32,
}

/// What every plugin is told at creation, for a supervised system of `inputs` inputs.
fn create_info(scene: &Scene, scene_path: &str, joints: &[Joint], torque_limits: &[f64], inputs: usize) -> CreateInfo {
    let f = &scene.file;
    let mut info = CreateInfo::new(
        f.dt,
        joints.len() as u32,
        inputs as u32,
        f.control.supervised,
        dummy_log,
    );
    // Valid during every create: the caller keeps `scene` and `scene_path` alive.
    info.scene = scene.text.as_ptr();
    info.scene_len = scene.text.len();
    info.scene_path = scene_path.as_ptr();
    info.scene_path_len = scene_path.len();
    for (k, j) in joints.iter().enumerate() {
        info.joint_lower[k] = j.limits.lower;
        info.joint_upper[k] = j.limits.upper;
        info.joint_velocity[k] = j.limits.velocity;
        info.joint_effort[k] = torque_limits[k];
        info.joint_prismatic[k] = u32::from(!j.kind.is_rotational());
    }
    info
}

/// Loads, creates and wires every plugin of the scene.
pub(super) fn load(
    scene: &Scene,
    options: &RunOptions,
    joints: &[Joint],
    torque_limits: &[f64],
) -> Result<Plugins, HostError> {
    let f = &scene.file;
    let n = joints.len();
    let mut entries: Vec<_> = f.plugins.iter().enumerate().collect();
    entries.sort_by_key(|(_, e)| e.kind.get_ref().0.phase());
    // The run's own directories first, then the default lookup (each directory once).
    let mut dirs: Vec<PathBuf> = Vec::new();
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
    let info = create_info(scene, &scene_path, joints, torque_limits, inputs);
    let mut available = fields::HOST;
    let mut out = Plugins {
        slots: Vec::with_capacity(entries.len()),
        row_names: Vec::new(),
        row_count: 0,
    };
    let mut supervisors = 0;
    for (index, entry) in entries {
        let kind = entry.kind.get_ref().0;
        let at = scene.location(entry.path.span().start);
        let label = entry.name.clone().unwrap_or_else(|| entry.path.get_ref().clone());
        let path = find_library(entry, scene, &dirs, |message| HostError::Plugin {
            at: at.clone(),
            plugin: label.clone(),
            message,
        })?;
        let decl = load_declaration(&path).map_err(|e| HostError::Plugin {
            at: at.clone(),
            plugin: label,
            message: e.to_string(),
        })?;
        let name = entry.name.clone().unwrap_or_else(|| decl.name());
        let err = |message: String| HostError::Plugin {
            at: at.clone(),
            plugin: name.clone(),
            message,
        };
        check_declaration(&decl, kind, err)?;
        if kind == Kind::Supervisor {
            supervisors += 1;
            if supervisors > 1 {
                return Err(err("a scene has exactly one supervisor".into()));
            }
        }
        let found = Found {
            index,
            entry,
            name: &name,
            path: &path,
            decl,
        };
        let instance = create(scene, options, &dirs, &found, (info, out.row_count))?;
        if kind == Kind::Constraint && supervised == Supervised::Reference && !instance.has_evaluate() {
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
        if out.row_count as usize + instance.slot.count as usize > MAX_ROWS {
            return Err(err(format!(
                "the scene's constraint rows exceed the frame's capacity of {MAX_ROWS}"
            )));
        }
        out.row_count += instance.slot.count;
        for r in &instance.row_names {
            out.row_names.push(format!("{name}/{r}"));
        }
        out.slots.push(Slot {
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
            message: "the scene has no supervisor plugin (use `invar_plugin_passthrough` to run unsupervised)".into(),
        });
    }
    if available & fields::U_CORRECTED == 0 {
        return Err(HostError::Scene {
            at: Location::file(&scene.path),
            message: "nothing writes u_corrected for the actuation phase".into(),
        });
    }
    Ok(out)
}

/// The first of the entry's candidate files that exists (else `err` of why not).
fn find_library(
    entry: &PluginEntry,
    scene: &Scene,
    dirs: &[PathBuf],
    err: impl Fn(String) -> HostError,
) -> Result<PathBuf, HostError> {
    let candidates = plugin_candidates(entry.path.get_ref(), &scene.dir(), dirs);
    candidates.iter().find(|p| p.is_file()).cloned().ok_or_else(|| {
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
            crate::sim::PLUGIN_PATH_VAR
        ))
    })
}

/// The library declares the kind the scene says and writes only within that kind's output
/// (else `err` of what it declares).
fn check_declaration(decl: &Declaration, kind: Kind, err: impl Fn(String) -> HostError) -> Result<(), HostError> {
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
    Ok(())
}

/// One scene entry (its index in the file), its library found and declaration loaded.
struct Found<'a> {
    index: usize,
    entry: &'a PluginEntry,
    name: &'a str,
    path: &'a Path,
    decl: Declaration,
}

/// Creates the instance with `info` and its first row, in process (its `create` under the
/// watchdog, its later calls under the call budget) or in a worker process; a config error
/// tied to a key is located at it.
fn create(
    scene: &Scene,
    options: &RunOptions,
    dirs: &[PathBuf],
    found: &Found,
    (info, row_offset): (CreateInfo, u32),
) -> Result<Instance, HostError> {
    let Found {
        index,
        entry,
        name,
        path,
        decl,
    } = *found;
    let limits = &scene.file.limits;
    let at = scene.location(entry.path.span().start);
    let config = match &entry.config {
        Some(t) => crate::scene::config_text::flat_toml(t.get_ref()),
        None => String::new(),
    };
    let config_at = entry
        .config
        .as_ref()
        .map_or(at.clone(), |c| scene.location(c.span().start));
    let call_budget = Duration::from_secs_f64(limits.call_budget_ms / 1e3);
    let create_budget = Duration::from_secs_f64(limits.create_budget_ms / 1e3);
    let created = match entry.isolation {
        Isolation::InProcess => match options.watchdog.as_ref().map(|w| (w, w.register(name))) {
            Some((w, id)) => {
                w.enter(id, crate::plugin::watchdog::Call::Create, 0, create_budget);
                let created = Instance::create(decl, name, &config, info, row_offset);
                w.leave();
                created.map(|mut instance| {
                    instance.watch(w, id, call_budget);
                    instance
                })
            }
            None => Instance::create(decl, name, &config, info, row_offset),
        },
        Isolation::Process => {
            let worker = plugin_worker(options, dirs, |message| HostError::Plugin {
                at: at.clone(),
                plugin: name.to_string(),
                message,
            })?;
            let isolated = Isolated {
                worker: &worker,
                library: path,
                budget: call_budget,
                create_budget,
            };
            Instance::create_isolated(decl, &isolated, name, &config, info, row_offset)
        }
    };
    created.map_err(|e| HostError::Plugin {
        // An error the plugin tied to a config key is located at it.
        at: e
            .key_path()
            .and_then(|key| {
                let mut path = vec!["plugins".to_string(), index.to_string(), "config".to_string()];
                path.extend(key);
                let path: Vec<&str> = path.iter().map(String::as_str).collect();
                let at = scene.locate(&path);
                (at.line > 0).then_some(at)
            })
            .unwrap_or(config_at),
        plugin: name.to_string(),
        message: e.to_string(),
    })
}

/// Placeholder until [`Instance::create`] installs the host's callback.
unsafe extern "C" fn dummy_log(_: *mut std::ffi::c_void, _: u32, _: *const u8, _: usize) {}

/// The program (and arguments) that runs a process-isolated plugin: the run's own choice, else
/// `invar-plugin-worker` from the plugin directories (cargo builds it next to the plugins);
/// else `err` of where it looked.
fn plugin_worker(
    options: &RunOptions,
    dirs: &[PathBuf],
    err: impl Fn(String) -> HostError,
) -> Result<Vec<String>, HostError> {
    if !options.plugin_worker.is_empty() {
        return Ok(options.plugin_worker.clone());
    }
    let name = format!("invar-plugin-worker{}", std::env::consts::EXE_SUFFIX);
    dirs.iter()
        .map(|d| d.join(&name))
        .find(|p| p.is_file())
        .map(|p| vec![p.display().to_string()])
        .ok_or_else(|| {
            err(format!(
                "isolation = \"process\" needs the {name} executable (cargo build -p invar-host --bins), \
                 or `invar`, which runs it itself; looked in {}",
                dirs.iter()
                    .map(|d| d.display().to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
        })
}
