//! `invar new plugin`: a plugin crate (Rust) or source with a Makefile (C) that builds out of
//! tree as it stands, a scene that runs it next to the shipped plugins, and a test that runs
//! that scene headless. The templates are under `crates/invar-cli/templates/`.

use anyhow::{Context, Result, bail, ensure};
use clap::{Args, Subcommand, ValueEnum};
use invar_abi::PluginKind;
use std::path::{Path, PathBuf};

/// What `invar new` creates.
#[derive(Subcommand)]
pub enum NewCommand {
    /// A plugin of your own, with a scene and a test.
    Plugin(PluginArgs),
}

/// Options of `invar new plugin`.
#[derive(Args)]
pub struct PluginArgs {
    /// The plugin's name: lower case letters, digits, `_` and `-`, starting with a letter
    /// (the library is `lib<name with _>.so`).
    pub name: String,
    /// Its kind, which fixes its phase in the tick and the one output it writes.
    #[arg(long, value_parser = kind_parser())]
    pub kind: PluginKind,
    /// The directory to create (default: `./NAME`); it must not exist or be empty.
    #[arg(long)]
    pub path: Option<PathBuf>,
    /// The language.
    #[arg(long, value_enum, default_value_t = Lang::Rust)]
    pub lang: Lang,
}

/// The language of the plugin.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Lang {
    /// A Rust crate on `invar-sdk`.
    Rust,
    /// A C source against `invar_plugin.h`, built by a Makefile.
    C,
}

/// `--kind`: the ABI's own table of kinds (`PluginKind::name`), so that clap lists them.
fn kind_parser() -> impl clap::builder::TypedValueParser<Value = PluginKind> {
    use clap::builder::TypedValueParser as _;
    clap::builder::PossibleValuesParser::new(PluginKind::ALL.map(PluginKind::name))
        .map(|s: String| PluginKind::from_name(&s).expect("one of the possible values"))
}

/// The templates, compiled in (each array in `PluginKind::ALL`'s order).
mod templates {
    macro_rules! t {
        ($f:literal) => {
            include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/templates/", $f))
        };
    }
    pub const SCENE: &str = t!("scene.toml");
    pub const SHIPPED: [&str; 4] = [
        t!("shipped_reference.toml"),
        t!("shipped_nominal.toml"),
        t!("shipped_constraint.toml"),
        t!("shipped_supervisor.toml"),
    ];
    pub const MINE: [&str; 5] = [
        t!("mine_reference.toml"),
        t!("mine_nominal.toml"),
        t!("mine_constraint.toml"),
        t!("mine_supervisor.toml"),
        t!("mine_operator.toml"),
    ];
    pub const RUST_CARGO: &str = t!("rust/Cargo.toml");
    pub const RUST_GITIGNORE: &str = t!("rust/gitignore");
    pub const RUST_SCENE_TEST: &str = t!("rust/scene_test.rs");
    pub const RUST_LIB: [&str; 5] = [
        t!("rust/lib_reference.rs"),
        t!("rust/lib_nominal.rs"),
        t!("rust/lib_constraint.rs"),
        t!("rust/lib_supervisor.rs"),
        t!("rust/lib_operator.rs"),
    ];
    pub const RUST_TICK: [&str; 5] = [
        t!("rust/tick_reference.rs"),
        t!("rust/tick_nominal.rs"),
        t!("rust/tick_constraint.rs"),
        t!("rust/tick_supervisor.rs"),
        t!("rust/tick_operator.rs"),
    ];
    pub const C_MAKEFILE: &str = t!("c/Makefile");
    pub const C_GITIGNORE: &str = t!("c/gitignore");
    pub const C_HEAD: &str = t!("c/common_head.c");
    pub const C_SOURCE: [&str; 5] = [
        t!("c/reference.c"),
        t!("c/nominal.c"),
        t!("c/constraint.c"),
        t!("c/supervisor.c"),
        t!("c/operator.c"),
    ];
}

/// The largest violation (m) the generated test allows where the shipped invariance
/// supervisor runs: `tests/cli/new_plugin.rs` measures each kind's scene far below it.
const MAX_VIOLATION_M: &str = "1e-4";

/// Runs `invar new …`.
pub fn run(cmd: NewCommand) -> Result<()> {
    match cmd {
        NewCommand::Plugin(args) => new_plugin(&args),
    }
}

fn new_plugin(args: &PluginArgs) -> Result<()> {
    let name = args.name.as_str();
    let (lib, dir) = target(args)?;
    let root = source_tree()?;
    let invar = std::env::current_exe()
        .and_then(|p| p.canonicalize())
        .context("finding the running invar binary")?;
    let index = args.kind.phase() as usize;
    let supervised_by_us = args.kind != PluginKind::Supervisor;
    let (violation_flag, violation_doc) = if supervised_by_us {
        (
            format!(" --max-violation {MAX_VIOLATION_M}"),
            format!(" or the tool left the constraints by more than {MAX_VIOLATION_M} m"),
        )
    } else {
        (String::new(), String::new())
    };
    let plugin_dir = match args.lang {
        Lang::Rust => "target/debug",
        Lang::C => ".",
    };
    let run_line = format!(
        "{} run scenes/{name}.toml --plugin-dir {plugin_dir}",
        shell_quote(&invar.display().to_string())
    );
    let fill = |text: &str| {
        text.replace("{{common_head}}", templates::C_HEAD)
            .replace("{{name}}", name)
            .replace("{{lib}}", &lib)
            .replace("{{Type}}", &camel(name))
            .replace("{{kind}}", args.kind.name())
            .replace(
                "{{lang}}",
                match args.lang {
                    Lang::Rust => "Rust",
                    Lang::C => "C",
                },
            )
            .replace("{{sdk}}", &root.join("crates/invar-sdk").display().to_string())
            .replace(
                "{{include}}",
                &root.join("crates/invar-abi/include").display().to_string(),
            )
            .replace(
                "{{robot}}",
                &root.join("robots/vishard3/vishard3.urdf").display().to_string(),
            )
            .replace("{{invar}}", &invar.display().to_string())
            .replace("{{run}}", &run_line)
            .replace("{{libfile}}", &invar_host::library_file_name(&lib))
            .replace("{{violation_flag}}", &violation_flag)
            .replace("{{violation_doc}}", &violation_doc)
            .replace(
                "{{violation_args}}",
                &if supervised_by_us {
                    format!(".args([\"--max-violation\", \"{MAX_VIOLATION_M}\"])")
                } else {
                    "// The template supervisor is not invariance control: no bound on the violation.".into()
                },
            )
    };
    let plugins = scene_plugins(args.kind);
    let scene = fill(&templates::SCENE.replace("{{plugins}}", &plugins));

    let files: Vec<(&str, String)> = match args.lang {
        Lang::Rust => vec![
            ("Cargo.toml", fill(templates::RUST_CARGO)),
            (".gitignore", fill(templates::RUST_GITIGNORE)),
            ("src/lib.rs", fill(templates::RUST_LIB[index])),
            ("tests/tick.rs", fill(templates::RUST_TICK[index])),
            ("tests/scene.rs", fill(templates::RUST_SCENE_TEST)),
        ],
        Lang::C => vec![
            ("Makefile", fill(templates::C_MAKEFILE)),
            (".gitignore", fill(templates::C_GITIGNORE)),
        ],
    };
    let source = format!("{name}.c");
    let mut files = files;
    if args.lang == Lang::C {
        files.push((source.as_str(), fill(templates::C_SOURCE[index])));
    }
    let scene_file = format!("scenes/{name}.toml");
    files.push((scene_file.as_str(), scene));
    for (file, text) in &files {
        let path = dir.join(file);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).with_context(|| format!("creating {}", parent.display()))?;
        }
        std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))?;
    }

    next_steps(args, &dir, &files, &root, &run_line);
    Ok(())
}

/// The plugin's library name and its directory, which must not exist or be empty.
fn target(args: &PluginArgs) -> Result<(String, PathBuf)> {
    let name = args.name.as_str();
    ensure!(
        name.len() <= 40
            && name.starts_with(|c: char| c.is_ascii_lowercase())
            && name
                .chars()
                .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_' || c == '-'),
        "plugin name `{name}`: expected lower case letters, digits, `_` and `-`, starting with a letter, \
         at most 40 characters"
    );
    let lib = name.replace('-', "_");
    let dir = args.path.clone().unwrap_or_else(|| PathBuf::from(name));
    if dir.exists() {
        let empty = std::fs::read_dir(&dir)
            .with_context(|| format!("{} exists and is not a directory", dir.display()))?
            .next()
            .is_none();
        ensure!(
            empty,
            "{} exists and is not empty; choose another --path",
            dir.display()
        );
    }
    Ok((lib, dir))
}

/// The scene's plugin entries: the shipped plugins, with the user's in its kind's place (a
/// constraint set and an operator come in addition).
fn scene_plugins(mine: PluginKind) -> String {
    let mut plugins = String::new();
    for (k, kind) in PluginKind::ALL.iter().enumerate() {
        let shipped = templates::SHIPPED.get(k).copied();
        if *kind == mine {
            if *kind == PluginKind::Constraint {
                plugins.push_str(templates::SHIPPED[k]);
            }
            plugins.push_str(templates::MINE[k]);
        } else if let Some(s) = shipped {
            plugins.push_str(s);
        }
    }
    plugins
}

/// What was created and the commands to run next.
fn next_steps(
    args: &PluginArgs,
    dir: &std::path::Path,
    files: &[(&str, String)],
    root: &std::path::Path,
    run_line: &str,
) {
    let name = args.name.as_str();
    let lang = match args.lang {
        Lang::Rust => "Rust",
        Lang::C => "C",
    };
    println!(
        "Created a {} plugin in {lang}, `{name}`, in {}:",
        args.kind.name(),
        dir.display()
    );
    for (file, _) in files {
        if !file.starts_with('.') {
            println!("    {file}");
        }
    }
    println!("The guide is {}.", root.join("docs/writing-plugins.md").display());
    println!("Next:");
    println!("  cd {}", shell_quote(&dir.display().to_string()));
    match args.lang {
        Lang::Rust => {
            println!("  cargo build");
            println!("  {run_line}");
            println!("  cargo test");
        }
        Lang::C => {
            println!("  make");
            println!("  {run_line}");
            println!("  make test");
        }
    }
}

/// The Invar source tree this binary was built from: the generated crate depends on its SDK
/// by path, and the scene uses its robot.
fn source_tree() -> Result<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let sdk = root.join("crates/invar-sdk/Cargo.toml");
    if !sdk.is_file() {
        bail!(
            "`invar new` needs the Invar source tree it was built from (for the SDK and the robot), \
             and {} is gone; build invar from a checkout and run it from there",
            sdk.display()
        );
    }
    root.canonicalize().context("resolving the Invar source tree")
}

/// `my_ctl` → `MyCtl`.
fn camel(name: &str) -> String {
    name.split(['_', '-'])
        .map(|part| {
            let mut c = part.chars();
            c.next()
                .map(|f| f.to_ascii_uppercase().to_string() + c.as_str())
                .unwrap_or_default()
        })
        .collect()
}

/// A path as a shell word: quoted when it holds anything but safe characters.
fn shell_quote(s: &str) -> String {
    if s.chars().all(|c| c.is_ascii_alphanumeric() || "/._-+=:".contains(c)) {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}
