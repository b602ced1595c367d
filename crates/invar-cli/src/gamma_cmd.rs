//! `invar gamma`: the braking each row of a scene can count on from the arm's torque limits.

use anyhow::{Context, Result, bail};
use clap::Args;
use invar_host::{Scene, Simulation};
use std::path::PathBuf;

/// Options of `invar gamma`.
#[derive(Args)]
pub struct GammaArgs {
    /// The scene file.
    pub scene: PathBuf,
    /// Configurations to draw around the initial pose.
    #[arg(long, default_value_t = 20_000)]
    pub samples: usize,
    /// Half-width of the draw around each initial joint position (rad or m).
    #[arg(long, default_value_t = 1.0)]
    pub spread: f64,
    /// The fraction of each torque limit braking may use (the rest is for the velocity terms).
    #[arg(long, default_value_t = 0.9)]
    pub fraction: f64,
    /// Override a scene value, as for `invar run`.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub set: Vec<invar_host::Override>,
    /// Also look for plugin libraries here.
    #[arg(long)]
    pub plugin_dir: Vec<PathBuf>,
}

/// Prints, per row of relative degree 2, its |γ| beside the braking the torque limits give it
/// everywhere sampled inside the rows; exits with status 1 if some |γ| exceeds it.
pub fn gamma(args: GammaArgs) -> Result<()> {
    if !(args.fraction > 0.0 && args.fraction <= 1.0) {
        bail!("--fraction {} must be in (0, 1]", args.fraction);
    }
    if !(args.spread.is_finite() && args.spread >= 0.0) || args.samples == 0 {
        bail!("--spread must be finite and non-negative, --samples positive");
    }
    let mut scene = Scene::load_with(&args.scene, &args.set)?;
    // The samples are the model's and an in-process plant's: never a session with a real arm.
    scene.file.plant.kind = invar_host::PlantKind::Rapier;
    let mut sim = Simulation::new(&scene, &crate::run_cmd::options(&args.plugin_dir, None, false))
        .with_context(|| format!("building {}", args.scene.display()))?;
    let Some(b) = sim.braking(args.samples, args.spread, args.fraction) else {
        bail!("the scene supervises a reference (the host's double integrator): its braking is not the arm's");
    };
    println!(
        "{}: {} of {} configurations within ±{} of initial_q inside every row, at rest, torques within {:.0} % of their limits",
        args.scene.display(),
        b.inside,
        b.drawn,
        args.spread,
        100.0 * b.fraction
    );
    if b.inside == 0 {
        bail!("no sampled configuration lies inside every row: narrow --spread or check initial_q");
    }
    println!("  {:<36} {:>10} {:>12}", "row (relative degree 2)", "|γ|", "reachable");
    let mut exceeded = 0;
    for r in &b.rows {
        let over = r.gamma > r.reachable;
        exceeded += usize::from(over);
        println!(
            "  {:<36} {:>10.3} {:>12.3}{}",
            r.row,
            r.gamma,
            r.reachable,
            if over { "  exceeds" } else { "" }
        );
    }
    if exceeded > 0 {
        bail!("{exceeded} rows ask for more braking than the torque limits give everywhere sampled");
    }
    Ok(())
}
