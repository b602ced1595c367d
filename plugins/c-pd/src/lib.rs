//! The C example plugin (`pd.c`, the paper's PD law (19) written against
//! `crates/invar-abi/include/invar_plugin.h`), compiled by this crate's build script with the
//! system C compiler. The crate holds no Rust plugin: it tells tests where the library is.

/// The compiled C plugin library, or why there is none (no C compiler, or it failed).
pub fn library() -> Result<&'static str, &'static str> {
    match (option_env!("INVAR_C_PD_LIBRARY"), option_env!("INVAR_C_PD_ERROR")) {
        (Some(path), _) => Ok(path),
        (None, Some(why)) => Err(why),
        (None, None) => Err("plugins/c-pd's build script did not run"),
    }
}
