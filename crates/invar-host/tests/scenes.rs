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
}
