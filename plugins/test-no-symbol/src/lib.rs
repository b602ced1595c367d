//! Test plugin: a shared library that is not an Invar plugin (no declaration symbol).

/// Some unrelated export.
#[unsafe(no_mangle)]
pub extern "C" fn not_an_invar_plugin() -> i32 {
    7
}
