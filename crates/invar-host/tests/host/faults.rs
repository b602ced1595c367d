//! The fault policy with deliberately broken plugins: every case completes, reports the fault
//! with tick and plugin, and keeps the arm safe.

use crate::common::*;
use invar_host::{RunOptions, Scene, Simulation, run_scene};

fn run(name: &str, body: &str) -> invar_host::Report {
    run_scene(scene(name, body), &RunOptions::default()).unwrap()
}

#[test]
fn healthy_chain_has_no_faults_and_respects_the_ceiling() {
    let r = run("healthy", &standard(&pd(), &ceiling(""), &invariance()));
    assert!(r.faults.is_empty(), "{:?}", r.faults);
    assert!(
        r.constraints[0].active_ticks > 100,
        "the reference rises above the ceiling: {:?}",
        r.constraints
    );
    assert!(r.max_violation_m < 1e-6, "{}", r.max_violation_m);
}

#[test]
fn panicking_nominal_is_isolated_and_the_supervisor_still_acts() {
    let faulty = plugin(
        "nominal",
        "invar_plugin_test_faulty_nominal",
        "fault = \"panic_tick\"\nfrom_tick = 100",
    );
    let r = run("nominal-panic", &standard(&faulty, &ceiling(""), &invariance()));
    assert_eq!(r.faults.len(), 1, "{:?}", r.faults);
    let f = &r.faults[0];
    assert_eq!(f.tick, 100);
    assert!(
        f.plugin.contains("test-faulty-nominal") && f.message.contains("panicked") && f.message.contains("braking"),
        "{f:?}"
    );
    assert_eq!(r.ticks, 1000);
    assert!(r.max_violation_m < 1e-6);
}

#[test]
fn nan_from_a_nominal_is_a_fault() {
    let faulty = plugin(
        "nominal",
        "invar_plugin_test_faulty_nominal",
        "fault = \"nan\"\nfrom_tick = 10",
    );
    let r = run("nominal-nan", &standard(&faulty, &ceiling(""), &invariance()));
    assert_eq!(r.faults.len(), 1);
    assert!(
        r.faults[0].message.contains("u_nominal[0] = NaN is not finite") && r.faults[0].tick == 10,
        "{:?}",
        r.faults
    );
}

#[test]
fn failing_constraint_set_keeps_its_last_rows_and_the_host_brakes() {
    let r = run(
        "constraint-error",
        &standard(&pd(), &ceiling("fault = \"error_tick\"\nfrom_tick = 50"), &invariance()),
    );
    assert!(
        r.faulted && r.faults[0].tick == 50 && r.faults[0].message.contains("injected error"),
        "{:?}",
        r.faults
    );
    assert!(
        r.faults[0]
            .message
            .contains("last valid rows carried along the state; the host brakes")
    );
    // The run completes (braked within the rows; tests/host/limits.rs measures the arm at rest).
    assert_eq!(r.ticks, 1000);
}

#[test]
fn panicking_supervisor_makes_the_host_brake_to_rest() {
    let sup = plugin(
        "supervisor",
        "invar_plugin_test_faulty_supervisor",
        "fault = \"panic_tick\"\nfrom_tick = 200",
    );
    let path = scene("supervisor-panic", &standard(&pd(), &ceiling(""), &sup));
    let scene = Scene::load(&path).unwrap();
    let mut sim = Simulation::new(&scene, &RunOptions::default()).unwrap();
    for _ in 0..2000 {
        sim.step();
    }
    let speed: f64 = sim.frame().tool_velocity.iter().map(|v| v * v).sum::<f64>().sqrt();
    assert!(speed < 1e-3, "the arm should be at rest, tool speed {speed} m/s");
    let r = sim.report(0.0);
    assert_eq!(r.faults.len(), 1);
    assert!(
        r.faults[0].message.contains("brakes") && r.faults[0].tick == 200,
        "{:?}",
        r.faults
    );
}

#[test]
fn panicking_and_failing_create_are_load_errors() {
    let sup = plugin(
        "supervisor",
        "invar_plugin_test_faulty_supervisor",
        "fault = \"panic_create\"",
    );
    let e = Scene::load(scene("create-panic", &standard(&pd(), &ceiling(""), &sup)))
        .and_then(|s| Simulation::new(&s, &RunOptions::default()).map(|_| ()))
        .unwrap_err()
        .to_string();
    assert!(e.contains("panicked in create") && e.contains("injected panic"), "{e}");
    assert!(e.contains(".toml:"), "names the scene location: {e}");
    let sup = plugin(
        "supervisor",
        "invar_plugin_test_faulty_supervisor",
        "fault = \"error_create\"",
    );
    let e = Scene::load(scene("create-error", &standard(&pd(), &ceiling(""), &sup)))
        .and_then(|s| Simulation::new(&s, &RunOptions::default()).map(|_| ()))
        .unwrap_err()
        .to_string();
    assert!(e.contains("injected error in create"), "{e}");
}

fn load_error(name: &str, supervisor_path: &str) -> String {
    let sup = format!("\n[[plugins]]\nkind = \"supervisor\"\npath = \"{supervisor_path}\"\n");
    let s = Scene::load(scene(name, &standard(&pd(), &ceiling(""), &sup))).unwrap();
    match Simulation::new(&s, &RunOptions::default()) {
        Ok(_) => panic!("{name} should not load"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn wrong_abi_version_is_refused() {
    let e = load_error("bad-version", "invar_plugin_test_bad_version");
    let (theirs, ours) = (invar_abi::ABI_VERSION + 41, invar_abi::ABI_VERSION);
    assert!(
        e.contains(&format!("ABI version {theirs}")) && e.contains(&format!("speaks version {ours}")),
        "{e}"
    );
}

#[test]
fn wrong_declaration_size_is_refused() {
    let e = load_error("bad-size", "invar_plugin_test_bad_size");
    assert!(e.contains("declaration size 24"), "{e}");
}

#[test]
fn missing_symbol_is_refused() {
    let e = load_error("no-symbol", "invar_plugin_test_no_symbol");
    assert!(
        e.contains("not an Invar plugin") && e.contains("invar_plugin_declaration"),
        "{e}"
    );
}

/// The SDK's harness runs the host's own output checks: each misbehaviour of a constraint set
/// that faults it in the host also fails the harness, with the same message.
#[test]
fn what_faults_a_plugin_in_the_host_fails_the_sdk_harness_too() {
    use invar_plugin_test_faulty_constraint::Faulty;
    use invar_sdk::harness::Harness;
    // Finite values, all but the last invisible to a check of finiteness alone.
    let cases = [
        ("fault = \"value\"\nvalue = 1e300", "is beyond the scene's limit"),
        ("gamma = 5.0", "a braking γ < 0 expected"),
        ("degree = 7", "relative degree 7"),
        ("unit = 99", "unknown unit"),
        ("spoil_row = 0", "another plugin's rows"),
    ];
    for (config, want) in cases {
        let bad = plugin(
            "constraint",
            "invar_plugin_test_faulty_constraint",
            &format!("height = 0.5\n{config}"),
        );
        let body = standard(&pd(), &format!("{}{bad}", ceiling("")), &invariance());
        let options = RunOptions {
            duration: Some(0.01),
            ..RunOptions::default()
        };
        let host = run_scene(scene("harness-agrees", &body), &options).unwrap();
        let fault = host
            .faults
            .first()
            .unwrap_or_else(|| panic!("{config}: the host did not fault it"));
        assert_eq!(fault.tick, 0, "{config}");
        assert!(fault.message.contains(want), "{config}: {}", fault.message);

        let mut h = Harness::of::<Faulty>()
            .row_offset(1)
            .create(&format!("height = 0.5\n{config}"))
            .unwrap();
        let e = h
            .tick()
            .err()
            .unwrap_or_else(|| panic!("{config}: the harness passed it"))
            .to_string();
        assert!(e.contains(want), "{config}: {e}");
        assert!(
            fault.message.contains(&e),
            "{config}: host {:?}, harness {e:?}",
            fault.message
        );
    }
}
