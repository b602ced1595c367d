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
