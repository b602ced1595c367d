//! Compiles `pd.c` into a shared library in `OUT_DIR` with the system C compiler (`$CC`, else
//! `cc`). A missing or failing compiler does not fail the build: the library's path or the
//! reason is passed to `src/lib.rs`, and the tests that load it say why it is missing.

use std::path::PathBuf;
use std::process::Command;

fn main() {
    let dir = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"));
    let include = dir.join("../../crates/invar-abi/include");
    for f in [
        "pd.c",
        "../../crates/invar-abi/include/invar_plugin.h",
        "../../crates/invar-abi/include/invar_config.h",
    ] {
        println!("cargo:rerun-if-changed={f}");
    }
    println!("cargo:rerun-if-env-changed=CC");
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    let (prefix, suffix) = match std::env::var("CARGO_CFG_TARGET_OS").as_deref() {
        Ok("windows") => ("", ".dll"),
        Ok("macos") | Ok("ios") => ("lib", ".dylib"),
        _ => ("lib", ".so"),
    };
    let library = out.join(format!("{prefix}invar_plugin_c_pd{suffix}"));
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let result = Command::new(&cc)
        .args([
            "-O2",
            "-std=c11",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-fPIC",
            "-shared",
            "-fvisibility=hidden",
        ])
        .arg(format!("-I{}", include.display()))
        .arg("-o")
        .arg(&library)
        .arg(dir.join("pd.c"))
        .arg("-lm")
        .output();
    match result {
        Ok(o) if o.status.success() => {
            println!("cargo:rustc-env=INVAR_C_PD_LIBRARY={}", library.display());
        }
        Ok(o) => {
            let stderr = String::from_utf8_lossy(&o.stderr).replace('\n', " ");
            println!("cargo:warning=plugins/c-pd: `{cc}` failed on pd.c: {stderr}");
            println!(
                "cargo:rustc-env=INVAR_C_PD_ERROR=`{cc}` failed on plugins/c-pd/pd.c ({}): {stderr}",
                o.status
            );
        }
        Err(e) => {
            println!("cargo:warning=plugins/c-pd: no C compiler (`{cc}`: {e}); the C plugin is not built");
            println!(
                "cargo:rustc-env=INVAR_C_PD_ERROR=no C compiler to build plugins/c-pd/pd.c (`{cc}`: {e}); \
                 install one (cc, gcc or clang) or set CC"
            );
        }
    }
}
