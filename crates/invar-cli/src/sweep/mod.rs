//! `invar sweep SWEEP.toml`: many variants of a scene, in parallel worker processes, with a
//! summary and plots; `--shard I/N` for one of N disjoint slices (Slurm arrays, Kubernetes
//! Indexed Jobs, GNU parallel); `invar sweep collect DIR…` merges slices into one summary.

mod run;
mod spec;
mod summary;

use anyhow::{Context, Result, bail, ensure};
use clap::{Args, Subcommand};
use serde_json::{Value, json};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use summary::FigureSpec;

/// Options of `invar sweep`.
#[derive(Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct SweepArgs {
    #[command(subcommand)]
    command: Option<SweepCommand>,
    /// The sweep file (`sweeps/NAME.toml`).
    file: Option<PathBuf>,
    /// Parallel variant processes (default: every core).
    #[arg(long)]
    jobs: Option<usize>,
    /// Where the lines, the summary and the plots go (default: `sweep-<name>` here).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Run only the I-th of N disjoint slices of the variants (those with index mod N = I).
    #[arg(long, value_name = "I/N")]
    shard: Option<String>,
    /// Also look for plugin libraries here.
    #[arg(long)]
    plugin_dir: Vec<PathBuf>,
    /// A variant's wall-clock limit (s); a variant over it is killed and recorded as failed.
    #[arg(long, default_value_t = 600.0)]
    timeout: f64,
    /// No progress bar.
    #[arg(long, short)]
    quiet: bool,
}

#[derive(Subcommand)]
enum SweepCommand {
    /// Merge the outputs of several shards (their `--out` directories) into one summary.
    Collect {
        /// The shards' output directories.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Where the merged lines, summary and plots go (default: `sweep-collected` here).
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

/// Runs `invar sweep …`.
pub fn run(args: SweepArgs) -> Result<()> {
    match (&args.command, &args.file) {
        (Some(SweepCommand::Collect { dirs, out }), _) => collect(dirs, out.clone()),
        (None, Some(file)) => sweep(file, &args),
        (None, None) => bail!("invar sweep: give a sweep file (or `collect DIR…`)"),
    }
}

/// `I/N` with I < N.
fn shard(s: &str) -> Result<(usize, usize)> {
    let (i, n) = s.split_once('/').context("--shard I/N, e.g. 0/16")?;
    let (i, n): (usize, usize) = (
        i.trim().parse().context("--shard I/N: I")?,
        n.trim().parse().context("--shard I/N: N")?,
    );
    ensure!(n > 0 && i < n, "--shard {s}: expected 0 ≤ I < N");
    Ok((i, n))
}

fn figures(sweep_figures: &[Value]) -> Vec<FigureSpec> {
    sweep_figures
        .iter()
        .map(|f| FigureSpec {
            key: f["key"].as_str().unwrap_or("").to_string(),
            larger_is_worse: f["worst"].as_str() != Some("min"),
        })
        .collect()
}

fn sweep(file: &Path, args: &SweepArgs) -> Result<()> {
    let sweep = spec::Sweep::load(file)?;
    let total = sweep.len();
    let (i, n) = match &args.shard {
        Some(s) => shard(s)?,
        None => (0, 1),
    };
    let indices: Vec<usize> = (0..total).filter(|k| k % n == i).collect();
    let name = file
        .file_stem()
        .map_or("sweep".into(), |s| s.to_string_lossy().into_owned());
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("sweep-{name}")));
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let scratch = out.join("running");
    std::fs::create_dir_all(&scratch)?;
    let jobs = args
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let runner = run::Runner {
        exe: std::env::current_exe().context("finding the invar binary")?,
        plugin_dirs: &args.plugin_dir,
        jobs,
        scratch: scratch.clone(),
        timeout: std::time::Duration::from_secs_f64(args.timeout.max(0.001)),
    };
    let meta = json!({
        "sweep": file.display().to_string(),
        "scene": sweep.scene.display().to_string(),
        "variants": total,
        "shard": args.shard,
        "figures": sweep.file.figures.iter().map(|f| json!({"key": f.key, "worst": f.worst})).collect::<Vec<_>>(),
        "paths": sweep.file.vary.iter().map(|v| v.path.clone()).collect::<Vec<_>>(),
    });
    std::fs::write(out.join("sweep.json"), serde_json::to_string_pretty(&meta)?)?;
    let specs = figures(meta["figures"].as_array().map_or(&[][..], |v| v));
    let show = !args.quiet && std::io::stderr().is_terminal();
    let bar = if show {
        indicatif::ProgressBar::new(indices.len() as u64)
    } else {
        indicatif::ProgressBar::hidden()
    };
    let first = specs.first();
    let worst = std::sync::Mutex::new(None::<f64>);
    let lines = runner.run(&sweep, &indices, |done, failures, line| {
        bar.set_position(done as u64);
        if let Some(f) = first
            && let Some(x) = summary::figure(&line["report"], &f.key, f.larger_is_worse)
            && let Ok(mut w) = worst.lock()
        {
            let better = w.is_none_or(|w| if f.larger_is_worse { x > w } else { x < w });
            if better {
                *w = Some(x);
            }
            bar.set_message(format!("{failures} failed, worst {} {:.3e}", f.key, w.unwrap_or(x)));
        }
    });
    bar.finish_and_clear();
    let _ = std::fs::remove_dir(&scratch);
    write_outputs(&out, &lines, &meta, &specs, total)
}

/// Writes `variants.jsonl`, `summary.json`, `summary.txt` and one SVG per figure; prints the
/// summary.
fn write_outputs(out: &Path, lines: &[Value], meta: &Value, specs: &[FigureSpec], total: usize) -> Result<()> {
    let mut jsonl = String::new();
    for l in lines {
        jsonl += &serde_json::to_string(l)?;
        jsonl.push('\n');
    }
    std::fs::write(out.join("variants.jsonl"), jsonl)?;
    let s = summary::summarise(lines, specs, total);
    std::fs::write(out.join("summary.json"), serde_json::to_string_pretty(&s)?)?;
    let text = summary::text(&s);
    std::fs::write(out.join("summary.txt"), &text)?;
    let paths: Vec<String> = meta["paths"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(|p| p.as_str().map(str::to_string))
        .collect();
    for f in specs {
        let file = out.join(format!("{}.svg", f.key.replace('.', "_")));
        std::fs::write(&file, summary::svg(lines, f, &paths))?;
    }
    print!("{text}");
    println!("written to {}", out.display());
    Ok(())
}

fn collect(dirs: &[PathBuf], out: Option<PathBuf>) -> Result<()> {
    let read_meta = |d: &PathBuf| -> Result<Value> {
        let t = std::fs::read_to_string(d.join("sweep.json"))
            .with_context(|| format!("{}: no sweep.json (not a sweep's output directory)", d.display()))?;
        Ok(serde_json::from_str(&t)?)
    };
    let meta = read_meta(&dirs[0])?;
    let mut lines: Vec<Value> = Vec::new();
    for d in dirs {
        let m = read_meta(d)?;
        ensure!(
            m["sweep"] == meta["sweep"] && m["variants"] == meta["variants"],
            "{} is from another sweep ({} with {} variants, not {} with {})",
            d.display(),
            m["sweep"],
            m["variants"],
            meta["sweep"],
            meta["variants"]
        );
        let t = std::fs::read_to_string(d.join("variants.jsonl"))
            .with_context(|| format!("{}: no variants.jsonl", d.display()))?;
        for (k, l) in t.lines().enumerate() {
            lines.push(serde_json::from_str(l).with_context(|| format!("{}/variants.jsonl:{}", d.display(), k + 1))?);
        }
    }
    lines.sort_by_key(|l| l["index"].as_u64());
    lines.dedup_by_key(|l| l["index"].as_u64());
    let total = meta["variants"].as_u64().unwrap_or(0) as usize;
    if lines.len() < total {
        eprintln!("warning: {} of {total} variants are in these directories", lines.len());
    }
    let out = out.unwrap_or_else(|| PathBuf::from("sweep-collected"));
    std::fs::create_dir_all(&out)?;
    let mut merged = meta.clone();
    merged["shard"] = Value::Null;
    std::fs::write(out.join("sweep.json"), serde_json::to_string_pretty(&merged)?)?;
    let specs = figures(meta["figures"].as_array().map_or(&[][..], |v| v));
    write_outputs(&out, &lines, &merged, &specs, total)
}
