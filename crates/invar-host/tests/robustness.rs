//! Supervision on real sensors (issue #28): the trajectory scene on a 12-bit encoder with the
//! filtered velocity estimate, a controller model 10 % light and friction it does not know
//! (the worst 4096-count variant of `sweeps/trajectory_robustness.toml`).

use invar_host::{Override, Report, RunOptions, Scene, Simulation};

/// The trajectory scene with the sweep's variant 12 and the supervisor's horizon.
fn run(horizon: u32) -> Report {
    let path = format!(
        "{}/../../scenes/trajectory_supervision.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let sets: Vec<Override> = [
        format!("plugins.supervisor.config.horizon_ticks={horizon}"),
        "model.mass_scale=0.9".into(),
        "sensors.encoder_counts_per_rev=4096.0".into(),
        "plant.friction=[0.05, 0.05, 0.05]".into(),
        "model.inertia_scale=1.1859870977719178".into(),
        "initial_q.0=0.6873543725412639".into(),
        "initial_q.1=0.8092001878240629".into(),
    ]
    .iter()
    .map(|s| s.parse().unwrap())
    .collect();
    let scene = Scene::load_with(&path, &sets).unwrap();
    Simulation::new(&scene, &RunOptions::default()).unwrap().run(|_, _| {})
}

#[test]
fn on_a_12_bit_encoder_a_ten_tick_horizon_holds_the_sector_where_one_step_faults() {
    let one = run(1);
    let ten = run(10);
    eprintln!("one step:\n{}\nten ticks:\n{}", one.headline(), ten.headline());
    // One step: the correction's gain on quantisation trips `[limits] acceleration`.
    assert!(
        one.faults
            .iter()
            .any(|f| f.plugin == "supervisor" && f.message.contains("[limits] acceleration")),
        "{:?}",
        one.faults
    );
    // Ten ticks: no fault, and the true state within the target of 1e-3 m (measured 7.2e-4 m,
    // the worst of the sweep's 72 variants at 4096 counts).
    assert!(ten.faults.is_empty(), "{:?}", ten.faults);
    assert!(ten.max_violation_m <= 1e-3, "max violation {} m", ten.max_violation_m);
    assert!(
        ten.max_violation_m >= 1e-5,
        "the noise no longer shows: {} m",
        ten.max_violation_m
    );
}
