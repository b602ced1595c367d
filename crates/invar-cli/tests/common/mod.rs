//! Running the `invar` binary from tests.

use std::process::Command;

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
