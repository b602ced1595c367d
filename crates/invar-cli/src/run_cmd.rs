//! `invar run` and `invar check`: scenes from the command line.

use anyhow::{Context, Result};
use clap::Args;
use invar_host::{RunOptions, Scene, Simulation, check_scene};
use std::io::IsTerminal;
use std::path::PathBuf;

/// Options of `invar run`.
#[derive(Args)]
pub struct RunArgs {
    /// The scene file.
    pub scene: PathBuf,
    /// Start no viewer (runs are headless until recording lands; accepted now).
    #[arg(long)]
    pub headless: bool,
    /// Log nothing to a recording (accepted now; recording is not implemented yet).
    #[arg(long)]
    pub no_record: bool,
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
    /// No progress bar and no summary.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Options of `invar check`.
#[derive(Args)]
pub struct CheckArgs {
    /// The scene file.
    pub scene: PathBuf,
    /// Also look for plugin libraries here.
    #[arg(long)]
    pub plugin_dir: Vec<PathBuf>,
}

fn options(plugin_dir: &[PathBuf], duration: Option<f64>, realtime: bool) -> RunOptions {
    let mut dirs = plugin_dir.to_vec();
    dirs.extend(invar_host::default_plugin_dirs());
    RunOptions {
        duration,
        plugin_dirs: dirs,
        realtime,
    }
}

/// Runs a scene and prints its summary.
pub fn run(args: RunArgs) -> Result<()> {
    if let Some(d) = args.duration {
        anyhow::ensure!(d.is_finite() && d > 0.0, "--duration must be positive, got {d}");
    }
    let scene = Scene::load(&args.scene)?;
    let sim = Simulation::new(&scene, &options(&args.plugin_dir, args.duration, args.realtime))?;
    let show = !args.quiet && std::io::stderr().is_terminal();
    let bar = if show {
        indicatif::ProgressBar::new(sim.total_ticks())
    } else {
        indicatif::ProgressBar::hidden()
    };
    let report = sim.run(|done, _| bar.set_position(done));
    bar.finish_and_clear();
    if let Some(path) = &args.report {
        std::fs::write(path, report.to_json()).with_context(|| format!("writing the report to {}", path.display()))?;
    }
    if !args.quiet {
        print!("{}", report.summary());
    }
    Ok(())
}

/// Validates a scene and its wiring without running it.
pub fn check(args: CheckArgs) -> Result<()> {
    let plugins = check_scene(&args.scene, &options(&args.plugin_dir, None, false))?;
    println!("{}: ok ({} plugins)", args.scene.display(), plugins.len());
    for p in plugins {
        println!("  {:<12} {:<16} {}", p.kind, p.name, p.path);
    }
    Ok(())
}
