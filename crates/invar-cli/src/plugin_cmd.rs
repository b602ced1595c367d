//! `invar plugins` and `invar plugin inspect`: what the plugin lookup finds, and one library's
//! declaration (or why the host refuses it).

use anyhow::{Result, bail};
use clap::{Args, Subcommand};
use invar_host::{Declaration, group_names, library_file_name, load_declaration, plugin_candidates};
use std::path::{Path, PathBuf};

/// `invar plugins`.
#[derive(Args)]
pub struct ListArgs {
    /// Also look in this directory (searched before the defaults, as `run` does).
    #[arg(long)]
    pub plugin_dir: Vec<PathBuf>,
}

/// `invar plugin …`.
#[derive(Subcommand)]
pub enum PluginCommand {
    /// One library's declaration: kind, name, ABI version, fields read and written; or why the
    /// host refuses it (exits non-zero then).
    Inspect {
        /// A library file, or a bare library name (`invar_plugin_pd`) looked up as `run` does.
        library: String,
        /// Also look in this directory.
        #[arg(long)]
        plugin_dir: Vec<PathBuf>,
    },
}

fn dirs(extra: &[PathBuf]) -> Vec<PathBuf> {
    let mut d = extra.to_vec();
    d.extend(crate::shipped_plugin_dirs());
    d
}

/// What a declaration says: kind, name, ABI version, reads, writes, evaluate.
fn fields(d: &Declaration) -> [String; 6] {
    [
        d.kind().name().to_string(),
        d.name(),
        invar_abi::ABI_VERSION.to_string(),
        group_names(d.reads()),
        group_names(d.writes()),
        if d.evaluates() { "yes" } else { "no" }.to_string(),
    ]
}

fn describe(d: &Declaration) -> String {
    let [kind, name, abi, reads, writes, evaluate] = fields(d);
    let evaluate = if evaluate == "yes" { "; has evaluate" } else { "" };
    format!("{kind:<10} {name:<22} ABI {abi}  reads: {reads}; writes: {writes}{evaluate}")
}

/// Whether a library's file stem ends in cargo's metadata hash (`libserde_derive-0123456789abcdef`):
/// a dependency cargo built (a proc macro, say), never a plugin a scene names.
fn hashed(stem: &str) -> bool {
    stem.rsplit_once('-')
        .is_some_and(|(_, h)| h.len() == 16 && h.bytes().all(|b| b.is_ascii_hexdigit()))
}

/// Whether the library file at `path` names the declaration symbol (its dynamic symbol table
/// holds the name): a plugin, or something built to look like one. Read, not loaded, so that
/// no other library's load-time code runs.
fn names_declaration(path: &Path) -> bool {
    let symbol = &invar_abi::DECLARATION_SYMBOL[..invar_abi::DECLARATION_SYMBOL.len() - 1];
    std::fs::read(path).is_ok_and(|bytes| bytes.windows(symbol.len()).any(|w| w == symbol))
}

/// Lists every plugin library in the lookup directories (the first of each file name, in
/// lookup order): the `invar_plugin_*` files, and any other library that exports the
/// declaration symbol (a user's `libmy_ctl.so`), with its declaration or the reason it is
/// refused.
pub fn list(args: ListArgs) -> Result<()> {
    let prefix = library_file_name("invar_plugin_");
    let prefix = prefix.trim_end_matches(std::env::consts::DLL_SUFFIX);
    let mut seen = std::collections::BTreeSet::new();
    let mut found = 0;
    for dir in dirs(&args.plugin_dir) {
        let Ok(entries) = std::fs::read_dir(&dir) else { continue };
        let mut files: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
        files.sort();
        for path in files {
            let Some(file) = path.file_name().and_then(|f| f.to_str()).map(str::to_string) else {
                continue;
            };
            let library =
                file.starts_with(std::env::consts::DLL_PREFIX) && file.ends_with(std::env::consts::DLL_SUFFIX);
            if !library || seen.contains(&file) {
                continue;
            }
            let stem = &file[..file.len() - std::env::consts::DLL_SUFFIX.len()];
            if !(file.starts_with(prefix) || (!hashed(stem) && names_declaration(&path))) {
                continue;
            }
            seen.insert(file.clone());
            found += 1;
            // The library name a scene's `path` takes (`invar_plugin_pd`).
            let name = &file[std::env::consts::DLL_PREFIX.len()..file.len() - std::env::consts::DLL_SUFFIX.len()];
            match load_declaration(&path) {
                Ok(d) => println!("{name:<34} {}", describe(&d)),
                Err(e) => println!("{name:<34} refused: {e}"),
            }
        }
    }
    if found == 0 {
        bail!(
            "no plugin libraries (`{prefix}*{}`, or any library exporting `invar_plugin_declaration`) in {}; build them with `cargo build --release`, or add --plugin-dir",
            std::env::consts::DLL_SUFFIX,
            dirs(&args.plugin_dir)
                .iter()
                .map(|d| d.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    Ok(())
}

/// Runs a plugin subcommand.
pub fn run(cmd: PluginCommand) -> Result<()> {
    match cmd {
        PluginCommand::Inspect { library, plugin_dir } => {
            let dirs = dirs(&plugin_dir);
            let candidates = plugin_candidates(&library, Path::new("."), &dirs);
            let Some(path) = candidates.iter().find(|p| p.is_file()) else {
                bail!(
                    "library not found; looked for {} (add its directory with --plugin-dir or to {})",
                    candidates
                        .iter()
                        .map(|p| p.display().to_string())
                        .collect::<Vec<_>>()
                        .join(", "),
                    invar_host::PLUGIN_PATH_VAR
                );
            };
            match load_declaration(path) {
                Ok(d) => {
                    let labels = ["kind", "name", "ABI", "reads", "writes", "evaluate"];
                    let mut text = format!("{}\n", path.display());
                    for (label, value) in labels.iter().zip(fields(&d)) {
                        let value = if *label == "ABI" {
                            format!("version {value}")
                        } else {
                            value
                        };
                        text += &format!("  {label:<9} {value}\n");
                    }
                    print!("{text}");
                    Ok(())
                }
                Err(e) => bail!("{} is refused: {e}", path.display()),
            }
        }
    }
}
