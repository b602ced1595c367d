//! Shipped scenes run headless through the library API.

use invar_host::{RunOptions, run_scene};

fn scene(name: &str) -> String {
    format!("{}/../../scenes/{name}", env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn trajectory_scene_runs_on_the_real_plant() {
    let report = run_scene(
        scene("trajectory_supervision.toml"),
        &RunOptions {
            duration: Some(15.0),
            ..Default::default()
        },
    )
    .unwrap();
    eprintln!("{}", report.summary());
    assert_eq!(report.ticks, 30_000);
    assert!(report.faults.is_empty(), "{:?}", report.faults);
    assert!(
        report.max_violation_m <= 1e-6,
        "max violation {}",
        report.max_violation_m
    );
    assert!(
        report.max_active_constraints >= 2,
        "the reference drives the tool into an edge"
    );
}

#[test]
fn runs_are_deterministic() {
    let a = run_scene(
        scene("trajectory_supervision.toml"),
        &RunOptions {
            duration: Some(3.0),
            ..Default::default()
        },
    )
    .unwrap();
    let b = run_scene(
        scene("trajectory_supervision.toml"),
        &RunOptions {
            duration: Some(3.0),
            ..Default::default()
        },
    )
    .unwrap();
    let strip = |r: &invar_host::Report| {
        let mut r = r.clone();
        r.wall_time_s = 0.0;
        r.realtime_factor = 0.0;
        r.tick_us = Default::default();
        r.supervisor_us = Default::default();
        r.to_json()
    };
    assert_eq!(strip(&a), strip(&b));
}

#[test]
fn haptic_scene_renders_the_floor_rigidly_in_reference_coordinates() {
    let r = run_scene(scene("haptic_rendering.toml"), &RunOptions::default()).unwrap();
    eprintln!("{}", r.summary());
    assert!(r.faults.is_empty(), "{:?}", r.faults);
    let floor = r.constraints.iter().find(|c| c.name.ends_with("cosine_floor")).unwrap();
    // The supervised reference x_d never enters the floor (the host integrates it exactly as the
    // sampled supervisor predicts).
    let y_ref = floor.max_y_reference.unwrap();
    assert!(y_ref <= 1e-9, "y6 in reference coordinates {y_ref}");
    assert!(
        floor.active_ticks > 10_000,
        "the hand presses on the floor most of the run"
    );
    // The corner: three constraints at once.
    assert_eq!(r.max_active_constraints, 3);
    // Passivity: the corrective input dissipates on balance.
    let w = r.corrective_work.unwrap();
    assert!(w.net_j < 0.0, "net corrective work {} J", w.net_j);
}
