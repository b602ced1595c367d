//! Test plugin: a declaration with a wrong ABI version, which the host must refuse before
//! calling it.

invar_sdk::export_refused_declaration!(abi_version: invar_sdk::abi::ABI_VERSION + 41);
