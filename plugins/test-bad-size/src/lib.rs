//! Test plugin: a declaration with a wrong size, which the host must refuse before calling it.

invar_sdk::export_refused_declaration!(declaration_size: 24);
