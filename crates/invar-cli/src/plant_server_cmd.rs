//! `invar plant-server SCENE --listen ADDR`: the scene's plant (rapier, with its obstacles)
//! served to one host over the external-plant protocol (`docs/external-plant.md`).

use anyhow::{Context, Result};
use invar_plant_link::{Endpoint, EndpointAddress};
use std::path::PathBuf;
use std::time::Duration;

/// Arguments of `invar plant-server`.
#[derive(clap::Args)]
pub struct PlantServerArgs {
    /// The scene whose plant to serve (its robot, chain, initial state, `[plant]` and
    /// obstacles; its plugins are the host's).
    pub scene: PathBuf,
    /// Where to listen: `unix:PATH` (same machine, lowest latency) or `udp:HOST:PORT`.
    #[arg(long, value_name = "ADDRESS")]
    pub listen: EndpointAddress,
    /// Seconds to wait for the host's hello, and then for each command, before giving up.
    #[arg(long, default_value_t = 30.0, value_name = "SECONDS")]
    pub idle: f64,
    /// Send no state from number FROM for COUNT states, stepping through them under the last
    /// command held, one per tick of wall-clock time: a plant that stops answering, to test
    /// a host's deadline and braking.
    #[arg(long, value_name = "FROM:COUNT", value_parser = silent_range)]
    pub silent: Option<(u64, u64)>,
    /// Step on the plant's own clock, one step per tick of wall-clock time, as a real arm: a
    /// command not there by its step is late and the last one is held (default: each step
    /// waits for its command).
    #[arg(long)]
    pub paced: bool,
    /// Override a scene value, as for `invar run`.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub set: Vec<invar_host::Override>,
}

/// Serves one session, then prints what it served.
pub fn run(args: PlantServerArgs) -> Result<()> {
    if !(args.idle.is_finite() && args.idle > 0.0) {
        anyhow::bail!("--idle {} must be a positive number of seconds", args.idle);
    }
    let scene = invar_host::Scene::load_with(&args.scene, &args.set)?;
    let mut endpoint = Endpoint::bind(&args.listen).with_context(|| format!("listening on {}", args.listen))?;
    eprintln!(
        "serving the plant of {} on {}",
        args.scene.display(),
        endpoint.address()
    );
    let options = invar_host::ServeOptions {
        idle: Duration::from_secs_f64(args.idle),
        silent: args.silent,
        paced: args.paced,
    };
    let served = invar_host::serve_plant(&scene, &mut endpoint, &options)?;
    println!(
        "served {} ticks to t = {:.6} s ({} stale commands dropped, {} states not sent, {} commands late)",
        served.ticks, served.time, served.stale_commands, served.silent_states, served.late_commands
    );
    Ok(())
}

/// `FROM:COUNT`, two integers.
fn silent_range(s: &str) -> Result<(u64, u64), String> {
    let expected = || format!("`{s}`: `FROM:COUNT` expected (two integers, e.g. 2000:400)");
    let (from, count) = s.split_once(':').ok_or_else(expected)?;
    let int = |v: &str| v.trim().parse::<u64>().map_err(|_| expected());
    Ok((int(from)?, int(count)?))
}
