//! The C example plugin (`plugins/c-pd/pd.c`, compiled by its crate's build script) loads,
//! reads its config through `invar_config.h`, and computes the same PD law as the Rust
//! `plugins/pd`: the two runs agree bit for bit. Its config errors are located at the key.

use crate::common::{ceiling, invariance, plugin, scene, standard};
use invar_host::{RunOptions, Scene, Simulation, load_declaration, run_scene};

/// The C library; without a C compiler the test fails saying so (`INVAR_SKIP_C=1` skips it).
fn c_library() -> Option<&'static str> {
    match invar_plugin_c_pd::library() {
        Ok(path) => Some(path),
        Err(why) if std::env::var_os("INVAR_SKIP_C").is_some() => {
            eprintln!("SKIPPED (INVAR_SKIP_C): {why}");
            None
        }
        Err(why) => panic!("{why} (set INVAR_SKIP_C=1 to skip the C tests)"),
    }
}

#[test]
fn the_c_plugin_declares_itself() {
    let Some(lib) = c_library() else { return };
    let d = load_declaration(std::path::Path::new(lib)).unwrap();
    assert_eq!(d.name(), "c-pd");
    assert_eq!(d.kind(), invar_sdk::PluginKind::Nominal);
}

#[test]
fn the_c_pd_runs_bit_for_bit_as_the_rust_pd() {
    let Some(lib) = c_library() else { return };
    let run = |name: &str, nominal: &str| {
        let options = RunOptions {
            duration: Some(1.0),
            ..RunOptions::default()
        };
        run_scene(scene(name, &standard(nominal, &ceiling(""), &invariance())), &options).unwrap()
    };
    let rust = run("pd-rust", &plugin("nominal", "invar_plugin_pd", "kp = 200.0"));
    let c = run("pd-c", &plugin("nominal", lib, "kp = 200.0"));
    assert!(!c.faulted, "{:?}", c.faults);
    assert_eq!(c.plugins[1].name, "c-pd");
    // The reference leaves the ceiling: the run exercises the supervisor, not only the PD.
    assert!(rust.max_active_constraints >= 1);
    assert_eq!(c.constraints, rust.constraints);
    assert_eq!(c.max_violation_m.to_bits(), rust.max_violation_m.to_bits());
    assert_eq!(
        c.tracking_rmse_m.map(f64::to_bits),
        rust.tracking_rmse_m.map(f64::to_bits)
    );
}

/// The scene's error for a C pd with `config`.
fn config_error(name: &str, config: &str) -> String {
    let lib = c_library().unwrap();
    let path = scene(
        name,
        &standard(&plugin("nominal", lib, config), &ceiling(""), &invariance()),
    );
    match Scene::load(&path).and_then(|s| Simulation::new(&s, &RunOptions::default()).map(|_| ())) {
        Ok(()) => panic!("{name} should fail"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn c_config_errors_name_and_locate_their_key() {
    if c_library().is_none() {
        return;
    }
    // Line 18 of the scene is the C plugin's first config line (common::scene's header, the
    // reference, then this entry).
    let e = config_error("c-bad-type", "kp = \"200\"");
    assert!(
        e.contains(".toml:18:6: plugin 'c-pd': key 'kp': wrong type, expected a positive number"),
        "{e}"
    );
    let e = config_error("c-unknown", "kp = 200.0\nkpp = 1.0");
    assert!(e.contains(".toml:19:7: plugin 'c-pd': key 'kpp': unknown key"), "{e}");
    let e = config_error("c-missing", "kd = 1.0");
    assert!(e.contains("key 'kp': missing"), "{e}");
}
