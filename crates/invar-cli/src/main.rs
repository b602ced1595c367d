//! `invar`: the command-line front end of Invar.

mod robot_cmd;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Invar: constrained robot control with invariance control, simulated in rapier.
#[derive(Parser)]
#[command(name = "invar", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Inspect a robot description.
    #[command(subcommand)]
    Robot(robot_cmd::RobotCommand),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Robot(cmd) => robot_cmd::run(cmd),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
