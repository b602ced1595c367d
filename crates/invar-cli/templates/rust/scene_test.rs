//! Runs `scenes/{{name}}.toml` headless with the `invar` binary: this crate's library (the one
//! `cargo test` has just built) next to the shipped plugins. Fails when a plugin faulted{{violation_doc}}.
//!
//! `INVAR` names another `invar` binary than the one that created this crate.

use std::path::PathBuf;
use std::process::Command;

fn invar() -> PathBuf {
    std::env::var_os("INVAR").map_or_else(|| PathBuf::from("{{invar}}"), PathBuf::from)
}

#[test]
fn the_scene_runs_headless_without_faults() {
    // This test runs from target/<profile>/deps, where cargo has just built the library.
    let deps = std::env::current_exe().unwrap().parent().unwrap().to_path_buf();
    let out = Command::new(invar())
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["run", "scenes/{{name}}.toml", "--headless", "--quiet", "--fail-on-fault"])
        {{violation_args}}
        .arg("--plugin-dir")
        .arg(&deps)
        .output()
        .unwrap_or_else(|e| panic!("cannot run {} ({e}); set INVAR to the invar binary", invar().display()));
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "invar run failed:\n{text}");
    assert!(text.contains("max violation"), "no summary:\n{text}");
    // The summary, for `cargo test -- --nocapture`.
    println!("{text}");
}
