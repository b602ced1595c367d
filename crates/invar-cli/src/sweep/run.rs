//! Running variants: each in its own `invar run` process (a plugin that crashes takes only its
//! variant down), `jobs` at a time, with a progress bar; one JSON line per variant.

use super::spec::{Sweep, Variant};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// Report keys that differ from run to run of one variant (wall-clock time): left out of the
/// variant lines, so that a sweep repeats bit for bit.
const TIMING_KEYS: [&str; 5] = ["wall_time_s", "realtime_factor", "tick_us", "supervisor_us", "realtime"];

/// How to run the variants.
pub struct Runner<'a> {
    /// The `invar` binary.
    pub exe: PathBuf,
    /// Extra plugin directories.
    pub plugin_dirs: &'a [PathBuf],
    /// Parallel processes.
    pub jobs: usize,
    /// Where per-variant reports go while they run.
    pub scratch: PathBuf,
    /// A variant's wall-clock limit.
    pub timeout: Duration,
}

/// A shell word for `s` (quoted when needed).
pub fn shell_word(s: &str) -> String {
    if !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || "/._-+=:,".contains(c)) {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

impl Runner<'_> {
    /// The `invar run` arguments of `v`.
    fn args(&self, sweep: &Sweep, v: &Variant, report: &Path) -> Vec<String> {
        let mut a = vec![
            "run".into(),
            v.scene.display().to_string(),
            "--headless".into(),
            "--quiet".into(),
        ];
        if let Some(d) = sweep.file.duration {
            a.extend(["--duration".into(), d.to_string()]);
        }
        for s in &v.sets {
            a.extend(["--set".into(), s.to_string()]);
        }
        for d in self.plugin_dirs {
            a.extend(["--plugin-dir".into(), d.display().to_string()]);
        }
        a.extend(["--report".into(), report.display().to_string()]);
        a
    }

    /// The command that reruns `v` alone (its report on stdout's summary, no file).
    pub fn rerun(&self, sweep: &Sweep, v: &Variant) -> String {
        let mut a = vec![
            "invar".to_string(),
            "run".into(),
            shell_word(&v.scene.display().to_string()),
        ];
        if let Some(d) = sweep.file.duration {
            a.extend(["--duration".into(), d.to_string()]);
        }
        for s in &v.sets {
            a.extend(["--set".into(), shell_word(&s.to_string())]);
        }
        a.join(" ")
    }

    /// Runs one variant: its JSON line.
    fn one(&self, sweep: &Sweep, v: &Variant) -> Value {
        let report = self.scratch.join(format!("variant-{}.json", v.index));
        let _ = std::fs::remove_file(&report);
        let started = Command::new(&self.exe)
            .args(self.args(sweep, v, &report))
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn();
        let values: serde_json::Map<String, Value> =
            v.values.iter().map(|(p, x)| (p.clone(), toml_to_json(x))).collect();
        let mut line = json!({
            "index": v.index,
            "values": values,
            "sets": v.sets.iter().map(|s| s.to_string()).collect::<Vec<_>>(),
            "rerun": self.rerun(sweep, v),
            "report": Value::Null,
            "error": Value::Null,
        });
        let error = match started {
            Err(e) => Some(format!("cannot start {}: {e}", self.exe.display())),
            Ok(mut child) => {
                let t0 = Instant::now();
                let status = loop {
                    match child.try_wait() {
                        Ok(Some(s)) => break Some(s),
                        Ok(None) if t0.elapsed() > self.timeout => {
                            let _ = child.kill();
                            let _ = child.wait();
                            break None;
                        }
                        Ok(None) => std::thread::sleep(Duration::from_millis(5)),
                        Err(_) => break None,
                    }
                };
                let mut stderr = String::new();
                if let Some(mut e) = child.stderr.take() {
                    use std::io::Read;
                    let _ = e.read_to_string(&mut stderr);
                }
                match status {
                    None => Some(format!("timed out after {:.0} s (killed)", self.timeout.as_secs_f64())),
                    Some(s) if s.success() => None,
                    Some(s) => {
                        let last = stderr.lines().rev().find(|l| !l.trim().is_empty()).unwrap_or("");
                        Some(match s.code() {
                            Some(c) => format!("exit status {c}: {}", last.trim_start_matches("error: ")),
                            None => format!("the variant's process died ({s}): {last}"),
                        })
                    }
                }
            }
        };
        match error {
            Some(e) => line["error"] = Value::String(e),
            None => match std::fs::read_to_string(&report)
                .ok()
                .and_then(|t| serde_json::from_str::<Value>(&t).ok())
            {
                Some(mut r) => {
                    if let Some(o) = r.as_object_mut() {
                        for k in TIMING_KEYS {
                            o.remove(k);
                        }
                    }
                    line["report"] = r;
                }
                None => line["error"] = Value::String("the run wrote no report".into()),
            },
        }
        let _ = std::fs::remove_file(&report);
        line
    }

    /// Runs the variants `indices` of `sweep`, `jobs` at a time; their lines in index order.
    /// `progress(done, failures, line)` after each.
    pub fn run(&self, sweep: &Sweep, indices: &[usize], progress: impl Fn(usize, usize, &Value) + Sync) -> Vec<Value> {
        let next = AtomicUsize::new(0);
        let failures = AtomicUsize::new(0);
        let done = AtomicUsize::new(0);
        let lines = Mutex::new(Vec::with_capacity(indices.len()));
        std::thread::scope(|s| {
            for _ in 0..self.jobs.max(1) {
                s.spawn(|| {
                    loop {
                        let k = next.fetch_add(1, Ordering::Relaxed);
                        let Some(&index) = indices.get(k) else { break };
                        let line = self.one(sweep, &sweep.variant(index));
                        if !line["error"].is_null() {
                            failures.fetch_add(1, Ordering::Relaxed);
                        }
                        let d = done.fetch_add(1, Ordering::Relaxed) + 1;
                        progress(d, failures.load(Ordering::Relaxed), &line);
                        lines.lock().expect("no worker panics holding it").push(line);
                    }
                });
            }
        });
        let mut lines = lines.into_inner().expect("workers joined");
        lines.sort_by_key(|l| l["index"].as_u64());
        lines
    }
}

/// A TOML value's text as JSON (numbers as numbers, the rest as strings).
fn toml_to_json(text: &str) -> Value {
    match toml::from_str::<toml::Table>(&format!("v = {text}"))
        .ok()
        .and_then(|t| t.get("v").cloned())
    {
        Some(toml::Value::Float(f)) => json!(f),
        Some(toml::Value::Integer(i)) => json!(i),
        Some(toml::Value::Boolean(b)) => json!(b),
        Some(toml::Value::String(s)) => json!(s),
        _ => json!(text),
    }
}
