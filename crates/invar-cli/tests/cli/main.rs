//! The `invar` binary's integration tests, one test binary: each module one command.

mod common;
mod new_plugin;
mod plant_server_cli;
mod plugin_cli;
mod robot_cli;
mod run_cli;
mod sweep_cli;
mod watchdog_cli;
