//! `invar run` and `invar check`: scenes from the command line.

use anyhow::{Context, Result};
use clap::Args;
use invar_host::{Hang, Report, RunOptions, Scene, Simulation, Watchdog, check_scene_with};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

/// Ticks between the report checkpoints a watchdog writes out if a plugin call hangs.
const CHECKPOINT_TICKS: u64 = 1000;

/// Options of `invar run`.
#[derive(Args)]
pub struct RunArgs {
    /// The scene file.
    pub scene: PathBuf,
    /// No viewer and no recording, unless `--save` names a file (the default writes
    /// `<scene name>.rrd`).
    #[arg(long)]
    pub headless: bool,
    /// Record nothing (what tests and benchmarks use).
    #[arg(long)]
    pub no_record: bool,
    /// Write the recording here (default: `<scene name>.rrd` in the current directory).
    #[arg(long, value_name = "PATH")]
    pub save: Option<PathBuf>,
    /// Start a Rerun viewer (`rerun` on PATH) and stream to it.
    #[arg(long, conflicts_with_all = ["headless", "connect"])]
    pub spawn: bool,
    /// Stream to a running Rerun viewer (default: its loopback address).
    #[arg(long, value_name = "URL", num_args = 0..=1, default_missing_value = "")]
    pub connect: Option<String>,
    /// 3D frames per second of simulated time in the recording.
    #[arg(long, default_value_t = 60.0)]
    pub rate_3d: f64,
    /// Override the scene's duration (s).
    #[arg(long)]
    pub duration: Option<f64>,
    /// Write the JSON run report here.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Pace ticks to wall-clock time; the report records deadline misses and jitter.
    #[arg(long)]
    pub realtime: bool,
    /// Also look for plugin libraries here (after the scene's directory).
    #[arg(long)]
    pub plugin_dir: Vec<PathBuf>,
    /// No progress bar and no warnings (errors and the summary still print).
    #[arg(long, short)]
    pub quiet: bool,
    /// Override a scene value: `--set plugins.pd.config.kp=150`, `--set initial_q=[0.7,0.8,-1.7]`
    /// (a plugin by its `name` or index; VALUE is TOML, else a string). Repeatable.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub set: Vec<invar_host::Override>,
    /// Exit with status 1 when any plugin faulted (for tests and CI).
    #[arg(long)]
    pub fail_on_fault: bool,
    /// Exit with status 1 when the report's `max_violation_m` exceeds this many metres: the
    /// metre rows, the obstacle penetration and prismatic joints past their URDF limits, on
    /// the true state (for tests and CI).
    #[arg(long, value_name = "METRES")]
    pub max_violation: Option<f64>,
    /// Exit with status 1 when the report's `max_violation_rad` exceeds this many radians: the
    /// radian rows (joint limits, cones) and revolute joints past their URDF limits.
    #[arg(long, value_name = "RADIANS")]
    pub max_violation_rad: Option<f64>,
}

/// Options of `invar check`.
#[derive(Args)]
pub struct CheckArgs {
    /// The scene file.
    pub scene: PathBuf,
    /// Override a scene value, as for `invar run`.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub set: Vec<invar_host::Override>,
    /// Also look for plugin libraries here.
    #[arg(long)]
    pub plugin_dir: Vec<PathBuf>,
}

/// A watchdog that ends the process when an in-process plugin call hangs: the error on stderr
/// and, once the scene is built, the last checkpoint's report with the hang as a fault (to
/// `report`, if given, and as the summary), exit status 1.
fn watchdog(report: Option<PathBuf>, checkpoint: Arc<Mutex<Option<Report>>>) -> Result<Watchdog> {
    let on_hang = move |hang: Hang| {
        eprintln!("error: plugin '{}': {}", hang.plugin, hang.message());
        let last = checkpoint.lock().unwrap_or_else(|e| e.into_inner()).take();
        if let Some(r) = last.map(|r| r.ended_by_watchdog(&hang)) {
            if let Some(path) = &report
                && let Err(e) = std::fs::write(path, r.to_json())
            {
                eprintln!("error: writing the report to {}: {e}", path.display());
            }
            print!("{}", r.summary());
        }
        std::process::exit(1);
    };
    Watchdog::start(on_hang).context("starting the watchdog thread")
}

pub(crate) fn options(plugin_dir: &[PathBuf], duration: Option<f64>, realtime: bool) -> RunOptions {
    let mut dirs = plugin_dir.to_vec();
    dirs.extend(crate::shipped_plugin_dirs());
    // Process-isolated plugins run in this same executable (`invar plugin-worker`).
    let plugin_worker = std::env::current_exe()
        .map(|exe| vec![exe.display().to_string(), "plugin-worker".into()])
        .unwrap_or_default();
    RunOptions {
        duration,
        plugin_dirs: dirs,
        realtime,
        plugin_worker,
        watchdog: None,
    }
}

/// Runs a scene and prints its summary.
pub fn run(args: RunArgs) -> Result<()> {
    if let Some(d) = args.duration {
        anyhow::ensure!(d.is_finite() && d > 0.0, "--duration must be positive, got {d}");
    }
    for (flag, v, unit) in [
        ("--max-violation", args.max_violation, "length in metres"),
        ("--max-violation-rad", args.max_violation_rad, "angle in radians"),
    ] {
        if let Some(m) = v {
            anyhow::ensure!(
                m.is_finite() && m >= 0.0,
                "{flag} must be a non-negative {unit}, got {m}"
            );
        }
    }
    let scene = Scene::load_with(&args.scene, &args.set)?;
    let mut opts = options(&args.plugin_dir, args.duration, args.realtime);
    let checkpoint = Arc::new(Mutex::new(None));
    opts.watchdog = Some(watchdog(args.report.clone(), Arc::clone(&checkpoint))?);
    let sim = Simulation::new(&scene, &opts)?;
    let started = std::time::Instant::now();
    let save = |sim: &Simulation| {
        let report = sim.report(started.elapsed().as_secs_f64());
        *checkpoint.lock().unwrap_or_else(|e| e.into_inner()) = Some(report);
    };
    let mut recorder = recorder(&args, &sim)?;
    if let Some(r) = recorder.as_mut()
        && let Some(ghost) = scene.ghost()?
    {
        // The companion run (e.g. unsupervised) first, headless, for its path.
        let samples = invar_rerun::ghost_samples(&ghost, &opts, args.rate_3d)
            .with_context(|| format!("running the ghost scene {}", ghost.display()))?;
        r.set_ghost(samples)?;
    }
    // From here a hang writes this run's report (a hang in the ghost scene only its error).
    save(&sim);
    let show = !args.quiet && std::io::stderr().is_terminal();
    let bar = if show {
        indicatif::ProgressBar::new(sim.total_ticks())
    } else {
        indicatif::ProgressBar::hidden()
    };
    let report = sim.run_observed(
        |done, _| bar.set_position(done),
        |sim| {
            // Recording must never stop the control loop: on an error, warn once and stop recording.
            if let Some(r) = recorder.as_mut()
                && let Err(e) = r.tick(sim)
            {
                tracing::warn!("recording stopped: {e}");
                recorder = None;
            }
            // Between ticks, outside the control phase (it allocates).
            if sim.frame().tick % CHECKPOINT_TICKS == 0 {
                save(sim);
            }
        },
    );
    bar.finish_and_clear();
    // The run's results come first: a recording that fails to finish (a viewer that never
    // answers) is reported after them, as the command's error.
    let recorded = recorder.map(|r| r.finish());
    if let Some(path) = &args.report {
        std::fs::write(path, report.to_json()).with_context(|| format!("writing the report to {}", path.display()))?;
    }
    print!("{}", report.summary());
    if let Some(Err(e)) = recorded {
        return Err(e).context("recording");
    }
    if args.fail_on_fault && report.faulted {
        let first = report.faults.first().map_or(String::new(), |f| {
            format!("; the first at tick {}, plugin '{}': {}", f.tick, f.plugin, f.message)
        });
        anyhow::bail!("--fail-on-fault: {} fault(s){first}", report.faults.len());
    }
    if let Some(m) = args.max_violation {
        anyhow::ensure!(
            report.max_violation_m <= m,
            "--max-violation: the run's max violation {:.3e} m exceeds {m:.3e} m",
            report.max_violation_m
        );
    }
    if let Some(r) = args.max_violation_rad {
        anyhow::ensure!(
            report.max_violation_rad <= r,
            "--max-violation-rad: the run's max violation {:.3e} rad exceeds {r:.3e} rad",
            report.max_violation_rad
        );
    }
    // A gate on a figure that was not measured everywhere would pass what it did not see.
    if (args.max_violation.is_some() || args.max_violation_rad.is_some()) && !report.unmeasured.is_empty() {
        let u = &report.unmeasured[0];
        anyhow::bail!(
            "--max-violation: the rows of {} are unmeasured since tick {} ({})",
            u.set,
            u.since_tick,
            u.reason
        );
    }
    Ok(())
}

/// The recording sink the flags ask for, if any.
fn recorder(args: &RunArgs, sim: &Simulation) -> Result<Option<invar_rerun::Recorder>> {
    use invar_rerun::{Recorder, Sink};
    if args.no_record || (args.headless && args.save.is_none()) {
        return Ok(None);
    }
    let file = args
        .save
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("{}.rrd", sim.name())));
    let sink = if args.spawn {
        if which("rerun") {
            Sink::Spawn
        } else {
            eprintln!(
                "no `rerun` viewer on PATH (install it with `pip install rerun-sdk==0.36.3`); writing {} instead",
                file.display()
            );
            Sink::File(file)
        }
    } else if let Some(url) = &args.connect {
        Sink::Connect((!url.is_empty()).then(|| url.clone()))
    } else {
        Sink::File(file)
    };
    Ok(Some(Recorder::new(sim, &sink, args.rate_3d)?))
}

/// Whether an executable is on PATH.
fn which(name: &str) -> bool {
    std::env::var_os("PATH").is_some_and(|paths| std::env::split_paths(&paths).any(|d| d.join(name).is_file()))
}

/// Validates a scene and its wiring without running it.
pub fn check(args: CheckArgs) -> Result<()> {
    let mut opts = options(&args.plugin_dir, None, false);
    opts.watchdog = Some(watchdog(None, Arc::new(Mutex::new(None)))?);
    let plugins = check_scene_with(&args.scene, &args.set, &opts)?;
    println!("{}: ok ({} plugins)", args.scene.display(), plugins.len());
    for p in plugins {
        println!("  {:<12} {:<16} {}", p.kind, p.name, p.path);
    }
    Ok(())
}
