//! Bad scene files: every error names file, line and column.

mod common;

use common::*;
use invar_host::{RunOptions, Scene, Simulation};

fn error(name: &str, text: &str) -> String {
    let path = scene(name, "");
    let full = format!("{}{text}", std::fs::read_to_string(&path).unwrap());
    std::fs::write(&path, &full).unwrap();
    match Scene::load(&path).and_then(|s| Simulation::new(&s, &RunOptions::default()).map(|_| ())) {
        Ok(()) => panic!("{name} should fail"),
        Err(e) => e.to_string(),
    }
}

fn at_line(e: &str, line: usize) -> bool {
    e.contains(&format!(".toml:{line}:"))
}

#[test]
fn unknown_key_names_its_line() {
    // Header is 6 lines; the typo is on line 7.
    let e = error("unknown-key", "duraton = 3.0\n");
    assert!(e.contains("unknown field `duraton`") && at_line(&e, 7), "{e}");
}

#[test]
fn wrong_type_names_its_line() {
    let e = error("wrong-type", &format!("{}\n[control]\nsupervised = 3\n", invariance()));
    assert!(at_line(&e, 16) && e.contains("| supervised = 3"), "{e}");
}

#[test]
fn missing_plugin_file_names_the_path_entry() {
    let e = error("missing-plugin", &plugin("supervisor", "no_such_plugin", ""));
    assert!(
        e.contains("library not found") && e.contains("libno_such_plugin"),
        "{e}"
    );
    assert!(at_line(&e, 10), "{e}");
}

#[test]
fn wiring_gap_is_an_error() {
    // A PD controller reads the reference, but no reference plugin is in the scene.
    let e = error("wiring-gap", &format!("{}{}", pd(), invariance()));
    assert!(
        e.contains("reads reference") && e.contains("no earlier phase writes it"),
        "{e}"
    );
    assert!(at_line(&e, 10), "{e}");
}

#[test]
fn kind_mismatch_and_missing_supervisor() {
    let e = error("kind-mismatch", &plugin("nominal", "invar_plugin_invariance", ""));
    assert!(
        e.contains("kind `nominal`") && e.contains("declares `supervisor`"),
        "{e}"
    );
    let e = error(
        "no-supervisor",
        &pd()
            .replace("invar_plugin_pd", "invar_plugin_test_faulty_nominal")
            .replace("kp = 200.0", ""),
    );
    assert!(e.contains("no supervisor"), "{e}");
}

#[test]
fn bad_plugin_config_names_plugin_and_key() {
    let e = error(
        "bad-config",
        &format!(
            "{}{}",
            plugin("nominal", "invar_plugin_test_faulty_nominal", "falt = \"nan\""),
            invariance()
        ),
    );
    assert!(
        e.contains("test-faulty-nominal") && e.contains("unknown field `falt`"),
        "{e}"
    );
    assert!(at_line(&e, 11), "points at the config table: {e}");
}

#[test]
fn bad_values_are_errors() {
    let path = scene("bad-q", &invariance());
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace("initial_q = [0.7, 0.8, -1.8]", "initial_q = [0.7, 0.8]");
    std::fs::write(&path, text).unwrap();
    let e = Scene::load(&path)
        .and_then(|s| Simulation::new(&s, &RunOptions::default()).map(|_| ()))
        .unwrap_err()
        .to_string();
    assert!(e.contains("initial_q has 2 values") && at_line(&e, 4), "{e}");
}

#[test]
fn missing_ghost_scene_names_its_line() {
    let shipped = format!(
        "{}/../../scenes/trajectory_supervision.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let robots = format!("{}/../../robots", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(shipped)
        .unwrap()
        .replace("../robots", &robots)
        .replace(
            "ghost = \"trajectory_passthrough.toml\"",
            "ghost = \"no_such_scene.toml\"",
        );
    let line = 1 + text.lines().position(|l| l.starts_with("ghost =")).unwrap();
    let path = scene("missing-ghost", "");
    std::fs::write(&path, text).unwrap();
    // A headless run does not need the ghost; a check (and a recording) does.
    assert!(Simulation::new(&Scene::load(&path).unwrap(), &RunOptions::default()).is_ok());
    let e = invar_host::check_scene(&path, &RunOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("ghost scene no_such_scene.toml not found") && at_line(&e, line),
        "{e}"
    );
}
