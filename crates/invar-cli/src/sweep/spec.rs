//! A sweep file: the base scene, what to vary (grids and random draws over any scene path),
//! how many samples, and which report figures to summarise; expanded into variants, each a
//! list of `--set` overrides, deterministically (a variant's draws depend on the seed and its
//! index only, so any slice of the variants can run anywhere).

use anyhow::{Context, Result, bail, ensure};
use invar_host::Override;
use invar_plant::sensors::NoiseSource;
use std::path::{Path, PathBuf};

/// The most variants one sweep file may expand to (their indices are listed in memory).
const MAX_VARIANTS: usize = 10_000_000;

/// The reserved vary path whose values are scene files (relative to the sweep file): a sweep
/// over several scenes, e.g. the same sensing on three arms.
pub const SCENE_PATH: &str = "scene";

/// `sweeps/NAME.toml` as written.
#[derive(Debug, Clone, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepFile {
    /// The base scene, relative to the sweep file (a `[[vary]]` of path `scene` replaces it
    /// per variant).
    pub scene: String,
    /// Random draws per grid point (default 1).
    pub samples: Option<usize>,
    /// The seed of the random draws (default 1).
    pub seed: Option<u64>,
    /// Override the scene's duration (s).
    pub duration: Option<f64>,
    /// Report figures to summarise, by key (`max_violation_m`, `corrective_work.positive_j`,
    /// `clearance.min_distance_m` takes the minimum over an array's entries).
    pub figures: Vec<Figure>,
    /// What to vary.
    #[serde(default)]
    pub vary: Vec<Vary>,
    /// Fixed overrides applied to every variant, `PATH=VALUE`.
    #[serde(default)]
    pub set: Vec<String>,
}

/// A summarised figure: its report key and whether larger is worse (default) or better.
#[derive(Debug, Clone, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Figure {
    /// The report key (dotted for nested objects).
    pub key: String,
    /// `"max"` (default: the worst is the largest) or `"min"`.
    pub worst: Option<String>,
}

/// One varied path: exactly one of `values`, `range` + `steps`, `uniform` or `normal`.
#[derive(Debug, Clone, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vary {
    /// The scene path, as for `--set`.
    pub path: String,
    /// Grid: these TOML values.
    pub values: Option<Vec<toml::Value>>,
    /// Grid: `steps` evenly spaced numbers over [lo, hi].
    pub range: Option<[f64; 2]>,
    /// The number of grid points over `range` (≥ 2).
    pub steps: Option<usize>,
    /// Random: uniform over [lo, hi].
    pub uniform: Option<[f64; 2]>,
    /// Random: normal with [mean, standard deviation].
    pub normal: Option<[f64; 2]>,
}

/// A parsed sweep, ready to expand.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The base scene file.
    pub scene: PathBuf,
    /// Its table.
    pub file: SweepFile,
    grids: Vec<(String, Vec<String>)>,
    draws: Vec<(String, Draw)>,
    /// The files of a varied `scene`, in its grid's order (empty if the scene is not varied).
    scenes: Vec<PathBuf>,
}

#[derive(Debug, Clone, Copy)]
enum Draw {
    Uniform(f64, f64),
    Normal(f64, f64),
}

/// One variant: its index, its scene and its overrides (fixed ones first).
#[derive(Debug, Clone, PartialEq)]
pub struct Variant {
    /// Its index in the sweep (0-based).
    pub index: usize,
    /// Its scene file (the sweep's, unless `scene` is varied).
    pub scene: PathBuf,
    /// Its overrides.
    pub sets: Vec<Override>,
    /// The varied paths' values, for the summary and the plots (numbers where they are).
    pub values: Vec<(String, String)>,
}

impl Sweep {
    /// Reads and checks a sweep file.
    pub fn load(path: &Path) -> Result<Sweep> {
        let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        let file: SweepFile = toml::from_str(&text).map_err(|e| {
            let line = e.span().map_or(0, |s| text[..s.start].matches('\n').count() + 1);
            anyhow::anyhow!("{}:{line}: {}", path.display(), e.message())
        })?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let scene = dir.join(&file.scene);
        ensure!(
            scene.is_file(),
            "{}: scene {} not found",
            path.display(),
            scene.display()
        );
        ensure!(
            !file.figures.is_empty(),
            "{}: `figures` names no report figure to summarise",
            path.display()
        );
        check_figures(&file.figures, path)?;
        let mut grids: Vec<(String, Vec<String>)> = Vec::new();
        let mut draws = Vec::new();
        let mut scenes = Vec::new();
        for (i, v) in file.vary.iter().enumerate() {
            let at = || format!("{}: vary[{i}] ({})", path.display(), v.path);
            let given = [
                v.values.is_some(),
                v.range.is_some(),
                v.uniform.is_some(),
                v.normal.is_some(),
            ];
            ensure!(
                given.iter().filter(|g| **g).count() == 1,
                "{}: give exactly one of values, range (with steps), uniform, normal",
                at()
            );
            ensure!(
                v.steps.is_none() || v.range.is_some(),
                "{}: `steps` goes with `range`",
                at()
            );
            if v.path == SCENE_PATH {
                let files = scene_files(v, dir, &at())?;
                grids.push((
                    v.path.clone(),
                    files
                        .iter()
                        .map(|f| toml::Value::String(f.display().to_string()).to_string())
                        .collect(),
                ));
                scenes = files;
            } else if let Some(values) = &v.values {
                ensure!(!values.is_empty(), "{}: `values` is empty", at());
                grids.push((v.path.clone(), values.iter().map(|x| x.to_string()).collect()));
            } else if let Some([lo, hi]) = v.range {
                let n = v.steps.with_context(|| format!("{}: `range` needs `steps`", at()))?;
                ensure!(
                    n >= 2 && lo.is_finite() && hi.is_finite(),
                    "{}: steps ≥ 2 over a finite range",
                    at()
                );
                let values = (0..n).map(|k| lo + (hi - lo) * k as f64 / (n - 1) as f64);
                grids.push((
                    v.path.clone(),
                    values.map(|x| toml::Value::Float(x).to_string()).collect(),
                ));
            } else if let Some([lo, hi]) = v.uniform {
                ensure!(
                    lo.is_finite() && hi.is_finite() && lo <= hi,
                    "{}: uniform = [lo, hi] with lo ≤ hi",
                    at()
                );
                draws.push((v.path.clone(), Draw::Uniform(lo, hi)));
            } else if let Some([m, s]) = v.normal {
                ensure!(
                    m.is_finite() && s.is_finite() && s >= 0.0,
                    "{}: normal = [mean, std ≥ 0]",
                    at()
                );
                draws.push((v.path.clone(), Draw::Normal(m, s)));
            }
        }
        if file.samples.is_some_and(|s| s == 0) {
            bail!("{}: samples = 0", path.display());
        }
        let total = grids
            .iter()
            .try_fold(file.samples.unwrap_or(1), |n: usize, (_, g)| n.checked_mul(g.len()))
            .filter(|&n| n <= MAX_VARIANTS);
        ensure!(
            total.is_some(),
            "{}: more than {MAX_VARIANTS} variants (grid points × samples): split the sweep",
            path.display()
        );
        for s in &file.set {
            s.parse::<Override>()
                .map_err(|e| anyhow::anyhow!("{}: set: {e}", path.display()))?;
        }
        Ok(Sweep {
            scene,
            file,
            grids,
            draws,
            scenes,
        })
    }

    /// The number of variants: the grid's points times the samples.
    pub fn len(&self) -> usize {
        self.grids.iter().map(|(_, v)| v.len()).product::<usize>() * self.file.samples.unwrap_or(1)
    }

    /// Variant `index`: its grid point (the last varied path fastest) and its draws.
    pub fn variant(&self, index: usize) -> Variant {
        let samples = self.file.samples.unwrap_or(1);
        let mut rest = index / samples;
        let mut values = Vec::new();
        let mut scene = self.scene.clone();
        for (path, grid) in self.grids.iter().rev() {
            let k = rest % grid.len();
            if path == SCENE_PATH {
                scene = self.scenes[k].clone();
            }
            values.push((path.clone(), grid[k].clone()));
            rest /= grid.len();
        }
        values.reverse();
        // The draws of this variant only: a generator seeded by the sweep's seed and the index.
        let seed = self.file.seed.unwrap_or(1);
        let mut rng = NoiseSource::new(seed ^ (index as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15));
        for (path, d) in &self.draws {
            let x = match *d {
                Draw::Uniform(lo, hi) => lo + (hi - lo) * rng.uniform(),
                Draw::Normal(m, s) => m + s * rng.gaussian(),
            };
            values.push((path.clone(), toml::Value::Float(x).to_string()));
        }
        let mut sets: Vec<Override> = self
            .file
            .set
            .iter()
            .map(|s| s.parse().expect("checked at load"))
            .collect();
        sets.extend(values.iter().filter(|(p, _)| p != SCENE_PATH).map(|(p, v)| Override {
            path: p.clone(),
            value: v.clone(),
        }));
        Variant {
            index,
            scene,
            sets,
            values,
        }
    }
}

/// Each figure's `worst` is `max` or `min`.
fn check_figures(figures: &[Figure], path: &Path) -> Result<()> {
    for f in figures {
        if let Some(w) = &f.worst {
            ensure!(
                w == "max" || w == "min",
                "{}: figure `{}`: worst = \"{w}\": expected \"max\" or \"min\"",
                path.display(),
                f.key
            );
        }
    }
    Ok(())
}

/// The scene files a `vary` of the scene lists (`values`, relative to the sweep's `dir`), each
/// present; `at` names the entry in errors.
fn scene_files(v: &Vary, dir: &Path, at: &str) -> Result<Vec<PathBuf>> {
    let values = v
        .values
        .as_ref()
        .with_context(|| format!("{at}: the scene is varied by `values`, a list of files"))?;
    let mut files = Vec::new();
    for x in values {
        let name = x
            .as_str()
            .with_context(|| format!("{at}: {x} is not a file name (a string)"))?;
        let file = dir.join(name);
        ensure!(file.is_file(), "{at}: scene {} not found", file.display());
        files.push(file);
    }
    ensure!(!files.is_empty(), "{at}: `values` is empty");
    Ok(files)
}
