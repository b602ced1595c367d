//! Fuzzing scene files: the shipped scenes, mutated (numbers replaced by extreme values, lines
//! dropped, doubled or cut, bytes changed, keys added with extreme values), are loaded, built
//! and, when they build, run for a few ticks. Property: no panic; a refused scene names its file
//! (and, where the value is in the file, its line and column); a run's report has no NaN.
//!
//! `cargo test` runs a fixed-seed budget of 300 mutants. The long campaign:
//! `INVAR_FUZZ_CASES=10000 cargo test --release -p invar-host --test host fuzz -- --nocapture`.

use invar_host::{RunOptions, Scene, Simulation};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed, TestRunner};
use std::cell::Cell;
use std::panic::{AssertUnwindSafe, catch_unwind};

const SCENES: [&str; 7] = [
    "trajectory_supervision",
    "trajectory_passthrough",
    "trajectory_model_error",
    "trajectory_cbf",
    "haptic_rendering",
    "haptic_model_error",
    "joints_supervision",
];

const EXTREMES: [&str; 16] = [
    "0",
    "-0.0",
    "-1",
    "1e308",
    "-1e308",
    "1e-300",
    "nan",
    "inf",
    "-inf",
    "1.8e19",
    "18446744073709551615",
    "-9223372036854775808",
    "3.5",
    "\"x\"",
    "[]",
    "true",
];

/// Keys a mutant may add, each in its section ("" = top level).
const KEYS: [(&str, &str); 16] = [
    ("", "dt"),
    ("", "duration"),
    ("", "initial_qd"),
    ("", "torque_limits"),
    ("plant", "solver_iterations"),
    ("plant", "damping"),
    ("model", "mass_scale"),
    ("model", "inertia_scale"),
    ("sensors", "encoder_counts_per_rev"),
    ("sensors", "force_noise_std"),
    ("sensors", "force_bias"),
    ("control", "inner_kp"),
    ("control", "inner_kd"),
    ("control", "reference_mass"),
    ("limits", "acceleration"),
    ("limits", "call_budget_ms"),
];

/// Cases to run: `INVAR_FUZZ_CASES`, else `default`.
fn cases(default: u32) -> u32 {
    std::env::var("INVAR_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// A shipped scene's text with its robot path made absolute.
fn shipped(name: &str) -> String {
    let dir = format!("{}/../../scenes", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(format!("{dir}/{name}.toml")).unwrap();
    text.replace("robot = \"../", &format!("robot = \"{dir}/../"))
}

/// Byte ranges of the number literals in `text`.
fn numbers(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts = b[i].is_ascii_digit() && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_'));
        if starts {
            let s = if i > 0 && b[i - 1] == b'-' { i - 1 } else { i };
            let mut e = i;
            while e < b.len() && (b[e].is_ascii_alphanumeric() || b"._+-".contains(&b[e])) {
                e += 1;
            }
            out.push((s, e));
            i = e;
        } else {
            i += 1;
        }
    }
    out
}

/// One mutation of `text`, chosen by `op` with random numbers `r`.
fn mutate(text: &str, op: u8, r: [usize; 3]) -> String {
    let lines: Vec<&str> = text.lines().collect();
    if lines.is_empty() {
        return format!("{text}\n{}", EXTREMES[r[1] % EXTREMES.len()]);
    }
    let line = r[0] % lines.len();
    match op {
        0..=2 => {
            let nums = numbers(text);
            if nums.is_empty() {
                return text.to_string();
            }
            let (s, e) = nums[r[0] % nums.len()];
            format!("{}{}{}", &text[..s], EXTREMES[r[1] % EXTREMES.len()], &text[e..])
        }
        3 => lines
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != line)
            .map(|(_, l)| *l)
            .collect::<Vec<_>>()
            .join("\n"),
        4 => {
            let mut v = lines.clone();
            v.insert(line, lines[line]);
            v.join("\n")
        }
        5 => {
            let mut cut = r[1] % (text.len() + 1);
            while !text.is_char_boundary(cut) {
                cut -= 1;
            }
            text[..cut].to_string()
        }
        6 => {
            let mut bytes = text.as_bytes().to_vec();
            let i = r[1] % bytes.len();
            bytes[i] = b" =[]{}\",.#\n0aZ\\\x01\xff"[r[2] % 16];
            String::from_utf8_lossy(&bytes).into_owned()
        }
        _ => {
            let (section, key) = KEYS[r[1] % KEYS.len()];
            let value = EXTREMES[r[2] % EXTREMES.len()];
            if section.is_empty() {
                format!("{key} = {value}\n{text}")
            } else {
                format!("{text}\n[{section}]\n{key} = {value}\n")
            }
        }
    }
}

#[test]
fn mutated_scenes_never_panic_and_every_refusal_names_its_file() {
    let n = cases(300);
    let mut runner = TestRunner::new(Config {
        cases: n,
        rng_seed: RngSeed::Fixed(0x005C_E9E5),
        failure_persistence: None,
        ..Config::default()
    });
    let dir = crate::common::scratch_dir();
    let counts = [Cell::new(0u64), Cell::new(0u64), Cell::new(0u64), Cell::new(0u64)];
    let strategy = (
        0..SCENES.len(),
        prop::collection::vec((0u8..8, any::<[usize; 3]>()), 1..=3),
    );
    runner
        .run(&strategy, |(scene, ops)| {
            let mut text = shipped(SCENES[scene]);
            for (op, r) in &ops {
                text = mutate(&text, *op, *r);
            }
            let path = dir.join(format!("fuzz-{}.toml", SCENES[scene]));
            let outcome = catch_unwind(AssertUnwindSafe(|| -> Result<Option<f64>, String> {
                let scene = Scene::parse(path.clone(), text.clone()).map_err(|e| e.to_string())?;
                let options = RunOptions {
                    duration: Some(0.01),
                    ..Default::default()
                };
                let mut sim = Simulation::new(&scene, &options).map_err(|e| e.to_string())?;
                if sim.total_ticks() > 1000 {
                    return Ok(None);
                }
                for _ in 0..sim.total_ticks() {
                    sim.step();
                }
                let r = sim.report(0.0);
                Ok(Some(r.max_violation_m))
            }));
            match outcome {
                Err(_) => prop_assert!(false, "panic on mutant:\n{text}"),
                Ok(Err(e)) => {
                    let named = e.contains(&path.display().to_string());
                    prop_assert!(named, "a refusal that does not name the file: {e}\n---\n{text}");
                    let located = e.contains(&format!("{}:", path.display()));
                    counts[located as usize].set(counts[located as usize].get() + 1);
                }
                Ok(Ok(Some(v))) => {
                    prop_assert!(!v.is_nan(), "NaN in the report of:\n{text}");
                    counts[2].set(counts[2].get() + 1);
                }
                Ok(Ok(None)) => counts[3].set(counts[3].get() + 1),
            }
            Ok(())
        })
        .unwrap();
    eprintln!(
        "scene fuzz: {n} mutants: {} refused with line:column, {} refused naming the file only, {} ran, {} built (too many ticks to run here)",
        counts[1].get(),
        counts[0].get(),
        counts[2].get(),
        counts[3].get()
    );
}

#[test]
fn mutated_urdfs_never_panic_and_what_loads_has_finite_dynamics() {
    use invar_model::{Dynamics, Model, ModelOptions};
    use invar_robot::Robot;
    let n = cases(300);
    let mut runner = TestRunner::new(Config {
        cases: n,
        rng_seed: RngSeed::Fixed(0x000D_F022),
        failure_persistence: None,
        ..Config::default()
    });
    let urdf = std::fs::read_to_string(crate::common::urdf()).unwrap();
    let counts = [Cell::new(0u64), Cell::new(0u64), Cell::new(0u64)];
    let strategy = prop::collection::vec((0u8..7, any::<[usize; 3]>()), 1..=3);
    runner
        .run(&strategy, |ops| {
            let mut text = urdf.clone();
            for (op, r) in &ops {
                text = mutate(&text, *op, *r);
            }
            let outcome = catch_unwind(AssertUnwindSafe(|| -> Result<bool, String> {
                let robot = Robot::from_urdf_str(&text, None).map_err(|e| e.to_string())?;
                let Ok(model) = Model::new(&robot, None, &ModelOptions::default()) else {
                    return Ok(false);
                };
                let dof = model.dof();
                let q: Vec<f64> = model
                    .limits()
                    .iter()
                    .map(|l| {
                        if l.lower.is_finite() {
                            0.5 * (l.lower + l.upper)
                        } else {
                            0.3
                        }
                    })
                    .collect();
                let mut d = Dynamics::default();
                model.evaluate(&q, &vec![0.5; dof], &mut d);
                let finite = d
                    .position
                    .iter()
                    .chain(d.mass_matrix.iter())
                    .chain(d.bias.iter())
                    .all(|x| x.is_finite());
                Err(if finite {
                    String::new()
                } else {
                    format!("non-finite dynamics at q = {q:?}")
                })
            }));
            match outcome {
                Err(_) => prop_assert!(false, "panic on URDF mutant:\n{text}"),
                Ok(Err(e)) if e.is_empty() => counts[2].set(counts[2].get() + 1),
                Ok(Err(e)) if e.starts_with("non-finite dynamics") => prop_assert!(false, "{e} for:\n{text}"),
                Ok(Err(_)) => counts[0].set(counts[0].get() + 1),
                Ok(Ok(_)) => counts[1].set(counts[1].get() + 1),
            }
            Ok(())
        })
        .unwrap();
    eprintln!(
        "URDF fuzz: {n} mutants: {} refused, {} loaded but not a model, {} modelled with finite dynamics",
        counts[0].get(),
        counts[1].get(),
        counts[2].get()
    );
}
