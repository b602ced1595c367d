//! `supervised = "joints"`: the arm's joint-space double integrator under computed torque, with
//! Cartesian workspace rows mapped through the tool Jacobian and joint-limit rows, on the
//! shipped scene `scenes/joints_supervision.toml` (the trajectory experiment's reference, which
//! leaves the workspace on purpose). Exact model; rows measured at the ticks on the sensed
//! state, which without encoders is the plant's true state.

use invar_host::{RunOptions, run_scene};

fn shipped() -> String {
    format!("{}/../../scenes/joints_supervision.toml", env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn joint_space_supervision_keeps_workspace_and_joint_limit_rows() {
    let report = run_scene(
        shipped(),
        // The whole 15 s run, as documented.
        &RunOptions::default(),
    )
    .unwrap();
    assert!(!report.faulted, "{:?}", report.faults);
    assert_eq!(report.constraints.len(), 6 + 12);
    // Every row, Cartesian (m) and joint (rad, rad/s), stays within 1e-6.
    for c in &report.constraints {
        assert!(c.max_y <= 1e-6, "{}: {}", c.name, c.max_y);
    }
    // Documented (README): 7.4e-10 m over the whole 15 s run; within 3×.
    assert!(report.max_violation_m <= 2.2e-9, "{}", report.max_violation_m);
    // The reference leaves the sector: the workspace rows bind.
    let sector_active: u64 = report.constraints[..6].iter().map(|c| c.active_ticks).sum();
    assert!(
        sector_active > 1000,
        "the workspace rows never bound ({sector_active} ticks)"
    );
    assert_eq!(report.infeasible_ticks, 0);
    eprintln!(
        "joints: max violation {:.3e} m, tracking rmse {:?}, saturated {}",
        report.max_violation_m, report.tracking_rmse_m, report.saturated_ticks
    );
}

#[test]
fn unconstrained_joint_space_tracking_follows_the_tool_reference() {
    // The same scene with the passthrough supervisor over its first 2 s, where the reference
    // stays inside the sector: the operational-space tracker under computed torque.
    let text = std::fs::read_to_string(shipped())
        .unwrap()
        .replace("path = \"invar_plugin_invariance\"\n[plugins.config]\nmode = \"sampled\"\ndiscretization = \"semi_implicit_euler\"", "path = \"invar_plugin_passthrough\"");
    let path = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("joints-passthrough-{}.toml", std::process::id()));
    let scenes = format!("{}/../../scenes", env!("CARGO_MANIFEST_DIR"));
    std::fs::write(&path, text.replace("../robots/", &format!("{scenes}/../robots/"))).unwrap();
    let report = run_scene(
        &path,
        &RunOptions {
            duration: Some(1.0),
            ..Default::default()
        },
    )
    .unwrap();
    std::fs::remove_file(&path).ok();
    assert!(!report.faulted, "{:?}", report.faults);
    let rmse = report.tracking_rmse_m.expect("a reference is tracked");
    eprintln!("joints passthrough: tracking rmse {rmse:.3e} m");
    // The bound is 1e-3 m; measured 2.2e-4 m, asserted within 3×.
    assert!(rmse <= 6.6e-4, "tracking rmse {rmse}");
}
