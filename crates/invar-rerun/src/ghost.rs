//! The ghost: a companion scene (`[recording] ghost`, e.g. the unsupervised run) run headless
//! before the recorded one; its tool path is drawn beside the recorded tool's (Fig. 3).

use invar_host::{HostError, RunOptions, Scene, Simulation};

/// Runs the scene at `path` headless and samples its tool position at `rate_3d_hz` of
/// simulated time: (time, position).
pub fn ghost_samples(
    path: &std::path::Path,
    options: &RunOptions,
    rate_3d_hz: f64,
) -> Result<Vec<(f64, [f32; 3])>, HostError> {
    let scene = Scene::load(path)?;
    let options = RunOptions {
        realtime: false,
        ..options.clone()
    };
    let sim = Simulation::new(&scene, &options)?;
    let every = crate::frames_every(rate_3d_hz, sim.dt());
    let mut samples = Vec::with_capacity((sim.total_ticks() / every + 1) as usize);
    sim.run_observed(
        |_, _| {},
        |s| {
            let f = s.frame();
            if f.tick.is_multiple_of(every) {
                let p = f.tool_position;
                samples.push((f.time, [p[0] as f32, p[1] as f32, p[2] as f32]));
            }
        },
    );
    Ok(samples)
}
