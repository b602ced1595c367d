//! `invar`: the command-line front end of Invar.

/// `print!` for this binary: when stdout has been closed (`invar plugins | head`), the process
/// ends quietly, as Unix tools do, instead of panicking as std's `print!` does. Defined before
/// the modules, so that it is the `print!` they see.
macro_rules! print {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        if write!(std::io::stdout(), $($arg)*).is_err() {
            std::process::exit(0);
        }
    }};
}

/// `println!` for this binary, as [`print!`].
macro_rules! println {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        if writeln!(std::io::stdout(), $($arg)*).is_err() {
            std::process::exit(0);
        }
    }};
}

mod new_cmd;

/// Where the binary looks for plugins after any `--plugin-dir`: the host's default lookup
/// (`INVAR_PLUGIN_PATH`, then next to the binary), then the directory where cargo's build of
/// `plugins/c-pd` put the C example plugin (a build script's output directory).
fn shipped_plugin_dirs() -> Vec<std::path::PathBuf> {
    let mut dirs = invar_host::default_plugin_dirs();
    if let Some(dir) = invar_plugin_c_pd::library()
        .ok()
        .and_then(|p| std::path::Path::new(p).parent().map(|d| d.to_path_buf()))
    {
        dirs.push(dir);
    }
    dirs
}
mod gamma_cmd;
mod plant_server_cmd;
mod plugin_cmd;
mod robot_cmd;
mod run_cmd;
mod sweep;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Invar: constrained robot control with invariance control, simulated in rapier.
#[derive(Parser)]
#[command(name = "invar", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// More log output: -v shows plugin and host info lines, -vv debug, -vvv trace
    /// (`RUST_LOG`, when set, decides instead).
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    verbose: u8,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene and print its summary (`--report FILE` for JSON); records `<scene>.rrd`
    /// unless told otherwise (`--no-record`, `--spawn`, `--connect`), and needs no viewer.
    Run(run_cmd::RunArgs),
    /// Validate a scene and its plugin wiring without running it.
    Check(run_cmd::CheckArgs),
    /// The braking (|γ|) each row of a scene can count on from the arm's torque limits.
    Gamma(gamma_cmd::GammaArgs),
    /// Inspect a robot description.
    #[command(subcommand)]
    Robot(robot_cmd::RobotCommand),
    /// List the plugin libraries the lookup finds, with their declarations.
    Plugins(plugin_cmd::ListArgs),
    /// Inspect one plugin library.
    #[command(subcommand)]
    Plugin(plugin_cmd::PluginCommand),
    /// Run many variants of a scene (a sweep file), in parallel; `sweep collect` merges shards.
    Sweep(sweep::SweepArgs),
    /// Create a plugin of your own (Rust or C) with a scene and a test: `invar new plugin NAME --kind KIND`.
    #[command(subcommand)]
    New(new_cmd::NewCommand),
    /// Serve a scene's plant to one host over the external-plant protocol
    /// (`docs/external-plant.md`): `invar plant-server SCENE --listen unix:PATH`.
    PlantServer(plant_server_cmd::PlantServerArgs),
    /// Serve one process-isolated plugin to a host over stdin/stdout (started by the host).
    #[command(hide = true)]
    PluginWorker,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if matches!(cli.command, Command::PluginWorker) {
        // Before any logging is set up: the worker's stdout is its channel to the host.
        return ExitCode::from(invar_host::serve_plugin_worker().clamp(0, 255) as u8);
    }
    let quiet = matches!(&cli.command, Command::Run(a) if a.quiet);
    let level = match (quiet, cli.verbose) {
        (true, 0) => "error",
        (_, 0) => "warn",
        (_, 1) => "info",
        (_, 2) => "debug",
        _ => "trace",
    };
    tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_env_filter(tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| level.into()))
        .init();
    let result = match cli.command {
        Command::Run(args) => run_cmd::run(args),
        Command::Check(args) => run_cmd::check(args),
        Command::Gamma(args) => gamma_cmd::gamma(args),
        Command::Robot(cmd) => robot_cmd::run(cmd),
        Command::Plugins(args) => plugin_cmd::list(args),
        Command::Plugin(cmd) => plugin_cmd::run(cmd),
        Command::New(cmd) => new_cmd::run(cmd),
        Command::Sweep(args) => sweep::run(args),
        Command::PlantServer(args) => plant_server_cmd::run(args),
        Command::PluginWorker => Ok(()), // served above, before logging
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
