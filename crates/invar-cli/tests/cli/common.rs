//! Running the `invar` binary from tests.

use std::path::{Path, PathBuf};
use std::process::Command;

/// This test's own directory under cargo's `CARGO_TARGET_TMPDIR`, created: per process and
/// per test (the harness runs each test on a thread named after it), so that the tests of the
/// one binary, running in parallel, never share a file.
pub fn scratch_dir() -> PathBuf {
    let test = std::thread::current().name().unwrap_or("main").replace("::", "-");
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("invar-cli-tests-{}", std::process::id()))
        .join(test);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs `invar ARGS`: (success, stdout, stderr).
pub fn invar(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_invar"))
        .args(args)
        .output()
        .expect("invar runs");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

/// Writes a ViSHaRD3 scene `name.toml` in the scratch directory: the robot, dt = 0.5 ms, the
/// standard initial pose, then `head` (duration and sections), the spline reference rising
/// through 0.40 m, then `plugins` (entries after the reference). Returns its path.
pub fn vishard3_scene(name: &str, head: &str, plugins: &str) -> PathBuf {
    let urdf = format!("{}/../../robots/vishard3/vishard3.urdf", env!("CARGO_MANIFEST_DIR"));
    let path = scratch_dir().join(format!("{name}.toml"));
    let text = format!(
        "robot = \"{urdf}\"\ndt = 0.0005\ninitial_q = [0.7, 0.8, -1.8]\n{head}\n\
         [[plugins]]\nkind = \"reference\"\npath = \"invar_plugin_spline\"\n[plugins.config]\n\
         waypoints = [[0.0, 0.288, 0.242, 0.374], [0.3, 0.288, 0.242, 0.45]]\n{plugins}"
    );
    std::fs::write(&path, text).unwrap();
    path
}
