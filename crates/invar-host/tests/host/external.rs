//! Invar as a library: a crate outside this workspace (in the system's temporary directory,
//! with a `[workspace]` of its own and no `[patch]`) that depends on `invar-host` by path
//! builds and runs a shipped scene through `invar_host::run_scene`. The patched rapier travels
//! with `invar-plant` (a package of its own name, taken by path), so nothing else is needed.
//!
//! The crate builds into this workspace's target directory with this workspace's lock file and
//! dev profile, so that cargo reuses what `cargo test` already built; a user's crate needs
//! neither (it only builds more).

use std::path::{Path, PathBuf};
use std::process::Command;

/// The workspace root.
fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .unwrap()
}

/// The dev profile sections of the workspace's `Cargo.toml`, verbatim.
fn dev_profiles(manifest: &str) -> String {
    let mut out = String::new();
    let mut keep = false;
    for line in manifest.lines() {
        if line.starts_with('[') {
            keep = line.starts_with("[profile.dev");
        }
        if keep {
            out.push_str(line);
            out.push('\n');
        }
    }
    out
}

#[test]
fn a_crate_outside_the_workspace_runs_a_scene_with_invar_host_by_path() {
    let root = root();
    let dir = std::env::temp_dir().join(format!("invar-external-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("src")).unwrap();
    assert!(!dir.starts_with(&root), "outside the workspace");
    let manifest = std::fs::read_to_string(root.join("Cargo.toml")).unwrap();
    let host = root.join("crates/invar-host");
    std::fs::write(
        dir.join("Cargo.toml"),
        format!(
            "[package]\nname = \"invar-external-user\"\nversion = \"0.1.0\"\nedition = \"2024\"\n\n\
             [dependencies]\ninvar-host = {{ path = {:?} }}\n\n[workspace]\n\n{}",
            host.display().to_string(),
            dev_profiles(&manifest)
        ),
    )
    .unwrap();
    std::fs::copy(root.join("Cargo.lock"), dir.join("Cargo.lock")).unwrap();
    std::fs::write(
        dir.join("src/main.rs"),
        r#"fn main() {
    let scene = std::env::args().nth(1).expect("a scene path");
    let report = invar_host::run_scene(&scene, &Default::default()).unwrap_or_else(|e| panic!("{e}"));
    println!("{} {} {:?}", report.ticks, report.faulted, report.max_violation_m);
}
"#,
    )
    .unwrap();
    // This test binary is `target/debug/deps/…`: the target directory is two levels up.
    let exe = std::env::current_exe().unwrap();
    let target = exe.parent().and_then(Path::parent).and_then(Path::parent).unwrap();
    let scene = root.join("scenes/trajectory_supervision.toml");
    let mut run = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    run.current_dir(&dir)
        .args(["run", "--offline", "--quiet", "--"])
        .arg(&scene)
        .env("CARGO_TARGET_DIR", target);
    for var in ["CARGO_MANIFEST_DIR", "CARGO_PRIMARY_PACKAGE", "CARGO_PKG_NAME"] {
        run.env_remove(var);
    }
    let out = run.output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    let fields: Vec<&str> = stdout.split_whitespace().collect();
    // The same run as in this process, to the last bit of its violation.
    let here = invar_host::run_scene(&scene, &Default::default()).unwrap();
    assert!(!here.faulted && here.ticks > 0, "{:?}", here.faults);
    let want = [
        here.ticks.to_string(),
        "false".into(),
        format!("{:?}", here.max_violation_m),
    ];
    assert_eq!(fields, want, "{stdout}");
    let _ = std::fs::remove_dir_all(&dir);
}
