//! `invar new plugin` from an empty directory outside the repository: the printed next steps,
//! run as printed, build the plugin, run its scene with the shipped plugins and pass its
//! test, with no file edited. For Rust and C, and every kind.

use std::path::{Path, PathBuf};
use std::process::Command;

const INVAR: &str = env!("CARGO_BIN_EXE_invar");

/// A fresh empty directory under the system's temporary directory (outside the repository).
fn empty_dir(label: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("invar-new-{label}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    assert!(!dir.starts_with(env!("CARGO_MANIFEST_DIR").trim_end_matches("crates/invar-cli")));
    dir
}

/// A command with the outer cargo's per-build variables removed, as in a user's own shell.
fn clean(mut c: Command) -> Command {
    for var in [
        "CARGO_TARGET_DIR",
        "CARGO_BUILD_TARGET_DIR",
        "CARGO_MANIFEST_DIR",
        "CARGO_PRIMARY_PACKAGE",
    ] {
        c.env_remove(var);
    }
    c
}

/// Runs `invar new plugin …` in `dir` and returns its printed next steps.
fn scaffold(dir: &Path, args: &[&str]) -> Vec<String> {
    let out = Command::new(INVAR)
        .current_dir(dir)
        .args(["new", "plugin"])
        .args(args)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "{text}{}", String::from_utf8_lossy(&out.stderr));
    let steps: Vec<String> = text
        .split_once("Next:\n")
        .unwrap_or_else(|| panic!("no next steps printed:\n{text}"))
        .1
        .lines()
        .filter_map(|l| l.strip_prefix("  "))
        .map(str::to_string)
        .collect();
    assert!(steps.len() >= 3, "{text}");
    steps
}

/// Runs `steps` in one shell from `dir`, as a user would type them; panics with the output.
fn run_steps(dir: &Path, steps: &[String]) -> String {
    let script = format!("set -e\n{}\n", steps.join("\n"));
    let mut c = Command::new("sh");
    c.current_dir(dir).arg("-c").arg(&script);
    let out = clean(c).output().unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "the printed steps failed:\n{script}\n{text}");
    text
}

/// Whether the C tests can run; without a C compiler they fail saying so, unless skipped.
fn c_compiler() -> bool {
    match Command::new("cc").arg("--version").output() {
        Ok(o) if o.status.success() => true,
        _ if std::env::var_os("INVAR_SKIP_C").is_some() => {
            eprintln!("SKIPPED (INVAR_SKIP_C): no C compiler (`cc`)");
            false
        }
        _ => panic!("no C compiler (`cc`) for the C scaffold: install one, or set INVAR_SKIP_C=1 to skip the C tests"),
    }
}

#[test]
fn a_rust_nominal_plugin_from_an_empty_directory() {
    let dir = empty_dir("rust");
    let steps = scaffold(&dir, &["my_ctl", "--kind", "nominal"]);
    assert_eq!(steps[0], "cd my_ctl");
    let text = run_steps(&dir, &steps);
    // The run's summary (its scene, with the sector held) and both tests passed.
    assert!(text.contains("scene my_ctl:"), "{text}");
    assert!(
        text.contains("test the_scene_runs_headless_without_faults ... ok"),
        "{text}"
    );
    assert!(
        text.contains("test pulls_the_state_toward_the_reference ... ok"),
        "{text}"
    );
    assert!(dir.join("my_ctl/my_ctl.rrd").is_file(), "the run writes its recording");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_c_nominal_plugin_from_an_empty_directory() {
    if !c_compiler() {
        return;
    }
    let dir = empty_dir("c");
    let steps = scaffold(&dir, &["my_ctl", "--kind", "nominal", "--lang", "c"]);
    let text = run_steps(&dir, &steps);
    assert!(text.contains("scene my_ctl:"), "{text}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn every_kind_builds_and_passes_its_test_in_both_languages() {
    let dir = empty_dir("kinds");
    let c = c_compiler();
    // The Rust crates share one target directory here, so that the SDK builds once; each
    // crate's test finds its library where cargo put it, wherever that is.
    let target = dir.join("shared-target");
    for kind in ["reference", "constraint", "supervisor", "operator"] {
        let name = format!("my_{kind}");
        let path = dir.join(&name);
        scaffold(&dir, &[&name, "--kind", kind]);
        let mut test = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
        test.current_dir(&path).arg("test");
        let mut test = clean(test);
        let out = test.env("CARGO_TARGET_DIR", &target).output().unwrap();
        assert!(
            out.status.success(),
            "{kind} (Rust): {}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        if c {
            let c_name = format!("c_{kind}");
            scaffold(&dir, &[&c_name, "--kind", kind, "--lang", "c"]);
            let out = Command::new("make")
                .current_dir(dir.join(&c_name))
                .arg("test")
                .output()
                .unwrap();
            assert!(
                out.status.success(),
                "{kind} (C): {}{}",
                String::from_utf8_lossy(&out.stdout),
                String::from_utf8_lossy(&out.stderr)
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn refusals_say_what_was_expected() {
    let dir = empty_dir("refusals");
    let fails = |args: &[&str]| {
        let out = Command::new(INVAR)
            .current_dir(&dir)
            .args(["new", "plugin"])
            .args(args)
            .output()
            .unwrap();
        assert!(!out.status.success(), "{args:?} should fail");
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    let e = fails(&["My Ctl", "--kind", "nominal"]);
    assert!(e.contains("expected lower case letters"), "{e}");
    std::fs::create_dir_all(dir.join("taken")).unwrap();
    std::fs::write(dir.join("taken/file"), "").unwrap();
    let e = fails(&["taken", "--kind", "nominal"]);
    assert!(e.contains("exists and is not empty"), "{e}");
    let e = fails(&["ok", "--kind", "observer"]);
    assert!(e.contains("possible values"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}
