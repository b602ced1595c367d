//! Running the `invar` binary from tests.

use std::path::{Path, PathBuf};
use std::process::Command;

/// This test process's own directory under cargo's `CARGO_TARGET_TMPDIR`, created.
#[allow(dead_code)]
pub fn scratch_dir() -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("invar-cli-tests-{}", std::process::id()));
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
