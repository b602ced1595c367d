//! Runs one process-isolated plugin for a host (`isolation = "process"`), talking over stdin and
//! stdout; see `invar_host::serve_plugin_worker`.

fn main() {
    std::process::exit(invar_host::serve_plugin_worker());
}
