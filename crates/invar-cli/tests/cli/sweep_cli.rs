//! `invar sweep`: deterministic (the same sweep twice gives identical lines), shardable (the
//! union of shards, collected, equals the unsharded run variant by variant), a failing
//! variant is recorded and the sweep goes on, and a variant's rerun command reproduces it.

use crate::common::{invar, scratch_dir};
use std::path::{Path, PathBuf};

fn sweep_file(name: &str, vary: &str) -> PathBuf {
    let scene = format!(
        "{}/../../scenes/trajectory_supervision.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let path = scratch_dir().join(format!("{name}.toml"));
    std::fs::write(
        &path,
        format!(
            "scene = \"{scene}\"\nsamples = 2\nseed = 5\nduration = 0.2\nfigures = [{{ key = \"max_violation_m\" }}, {{ key = \"tracking_rmse_m\" }}]\n{vary}"
        ),
    )
    .unwrap();
    path
}

const VARY: &str = "[[vary]]\npath = \"model.mass_scale\"\nvalues = [0.9, 1.1]\n[[vary]]\npath = \"initial_q.0\"\nuniform = [0.65, 0.75]\n";

fn sweep(file: &Path, out: &Path, extra: &[&str]) -> String {
    let mut args = vec![
        "sweep",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--jobs",
        "2",
    ];
    args.extend_from_slice(extra);
    let (ok, stdout, err) = invar(&args);
    assert!(ok, "{stdout}{err}");
    stdout
}

fn lines(dir: &Path) -> String {
    std::fs::read_to_string(dir.join("variants.jsonl")).unwrap()
}

#[test]
fn sweeps_repeat_bit_for_bit_and_shards_collect_to_the_whole() {
    let file = sweep_file("determinism", VARY);
    let d = scratch_dir();
    let (a, b) = (d.join("a"), d.join("b"));
    let out = sweep(&file, &a, &[]);
    assert!(out.contains("4 of 4 variants ran; 0 failed"), "{out}");
    sweep(&file, &b, &[]);
    assert_eq!(lines(&a), lines(&b), "the same sweep twice");
    assert_eq!(lines(&a).lines().count(), 4);
    // The draws differ between variants, the grid values repeat per sample.
    let parsed: Vec<serde_json::Value> = lines(&a).lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    let q: Vec<f64> = parsed
        .iter()
        .map(|l| l["values"]["initial_q.0"].as_f64().unwrap())
        .collect();
    assert!(
        q.windows(2).all(|w| w[0] != w[1]) && q.iter().all(|x| (0.65..=0.75).contains(x)),
        "{q:?}"
    );
    let m: Vec<f64> = parsed
        .iter()
        .map(|l| l["values"]["model.mass_scale"].as_f64().unwrap())
        .collect();
    assert_eq!(m, [0.9, 0.9, 1.1, 1.1]);

    let (s0, s1, c) = (d.join("s0"), d.join("s1"), d.join("collected"));
    sweep(&file, &s0, &["--shard", "0/2"]);
    sweep(&file, &s1, &["--shard", "1/2"]);
    assert_eq!(lines(&s0).lines().count() + lines(&s1).lines().count(), 4);
    let (ok, out, err) = invar(&[
        "sweep",
        "collect",
        s0.to_str().unwrap(),
        s1.to_str().unwrap(),
        "--out",
        c.to_str().unwrap(),
    ]);
    assert!(ok, "{out}{err}");
    assert_eq!(lines(&c), lines(&a), "the shards, collected");
    let summary = |dir: &Path| std::fs::read_to_string(dir.join("summary.json")).unwrap();
    assert_eq!(summary(&c), summary(&a));
    for f in ["max_violation_m.svg", "tracking_rmse_m.svg", "summary.txt"] {
        assert!(c.join(f).is_file(), "{f}");
    }

    // Numbers whose shortest form a fast float parser reads one bit off (measured in
    // sweeps/haptic_operators: 2.519519076704668e-08 came out of a merge as
    // 2.5195190767046682e-08) keep every digit through `collect`.
    let (t0, t1, tc) = (d.join("t0"), d.join("t1"), d.join("tc"));
    for (from, to) in [(&s0, &t0), (&s1, &t1)] {
        std::fs::create_dir_all(to).unwrap();
        std::fs::copy(from.join("sweep.json"), to.join("sweep.json")).unwrap();
        let edited: String = lines(from)
            .lines()
            .map(|l| {
                let mut v: serde_json::Value = serde_json::from_str(l).unwrap();
                v["report"]["max_violation_m"] = serde_json::json!(2.519519076704668e-08);
                v["report"]["tracking_rmse_m"] = serde_json::json!(0.1 + 0.2);
                format!("{}\n", serde_json::to_string(&v).unwrap())
            })
            .collect();
        std::fs::write(to.join("variants.jsonl"), edited).unwrap();
    }
    let (ok, out, err) = invar(&[
        "sweep",
        "collect",
        t0.to_str().unwrap(),
        t1.to_str().unwrap(),
        "--out",
        tc.to_str().unwrap(),
    ]);
    assert!(ok, "{out}{err}");
    let shards = format!("{}{}", lines(&t0), lines(&t1));
    for l in lines(&tc).lines() {
        assert!(shards.lines().any(|s| s == l), "collect changed a line: {l}");
    }
    assert!(lines(&tc).contains("2.519519076704668e-8"), "{}", lines(&tc));
}

#[test]
fn a_failing_variant_is_recorded_and_its_rerun_reproduces_a_good_one() {
    let file = sweep_file("failures", "[[vary]]\npath = \"plant.substeps\"\nvalues = [1, 0]\n");
    let d = scratch_dir().join("failures");
    let out = sweep(&file, &d, &[]);
    assert!(out.contains("4 of 4 variants ran; 2 failed"), "{out}");
    let parsed: Vec<serde_json::Value> = lines(&d).lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    for l in &parsed[2..] {
        let e = l["error"].as_str().unwrap();
        assert!(
            e.contains("(--set plant.substeps=0): plant.substeps = 0 is out of range"),
            "{e}"
        );
    }
    // The rerun command of a good variant gives its figures exactly.
    let good = &parsed[1];
    let report = scratch_dir().join("rerun.json");
    let cmd = good["rerun"]
        .as_str()
        .unwrap()
        .replacen("invar", env!("CARGO_BIN_EXE_invar"), 1);
    let status = std::process::Command::new("sh")
        .arg("-c")
        .arg(format!("{cmd} --headless --quiet --report {}", report.display()))
        .status()
        .unwrap();
    assert!(status.success(), "{cmd}");
    let r: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    for key in ["max_violation_m", "tracking_rmse_m", "ticks"] {
        assert_eq!(r[key], good["report"][key], "{key}");
    }
}

#[test]
fn bad_sweep_files_say_what_is_wrong() {
    let bad = sweep_file(
        "bad",
        "[[vary]]\npath = \"model.mass_scale\"\nvalues = [1.0]\nuniform = [0.0, 1.0]\n",
    );
    let (ok, _, err) = invar(&[
        "sweep",
        bad.to_str().unwrap(),
        "--out",
        scratch_dir().join("bad").to_str().unwrap(),
    ]);
    assert!(
        !ok && err.contains("give exactly one of values, range (with steps), uniform, normal"),
        "{err}"
    );
    let (ok, _, err) = invar(&["sweep", sweep_file("s", VARY).to_str().unwrap(), "--shard", "2/2"]);
    assert!(!ok && err.contains("expected 0 ≤ I < N"), "{err}");
}

#[test]
fn a_plugin_that_kills_its_process_fails_its_variant_only() {
    let robot = format!("{}/../../robots/vishard3/vishard3.urdf", env!("CARGO_MANIFEST_DIR"));
    let dir = scratch_dir().join("crash");
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("crash.toml");
    std::fs::write(
        &scene,
        format!(
            "robot = \"{robot}\"\ndt = 0.0005\nduration = 0.05\ninitial_q = [0.7, 0.8, -1.8]\n\
             [[plugins]]\nname = \"nominal\"\nkind = \"nominal\"\npath = \"invar_plugin_test_faulty_nominal\"\n\
             [plugins.config]\nfault = \"none\"\nfrom_tick = 10\n\
             [[plugins]]\nkind = \"supervisor\"\npath = \"invar_plugin_passthrough\"\n"
        ),
    )
    .unwrap();
    let file = dir.join("crash_sweep.toml");
    std::fs::write(
        &file,
        "scene = \"crash.toml\"\nfigures = [{ key = \"ticks\" }]\n[[vary]]\npath = \"plugins.nominal.config.fault\"\nvalues = [\"none\", \"abort\", \"none\"]\n",
    )
    .unwrap();
    let out = sweep(&file, &dir.join("out"), &[]);
    assert!(out.contains("3 of 3 variants ran; 1 failed"), "{out}");
    let parsed: Vec<serde_json::Value> = lines(&dir.join("out"))
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let e = parsed[1]["error"].as_str().unwrap();
    assert!(e.contains("the variant's process died"), "{e}");
    assert_eq!(parsed[2]["report"]["ticks"], 100);
}

#[test]
fn a_sweep_over_scenes_runs_each_variant_on_its_own_scene() {
    let scenes = format!("{}/../../scenes", env!("CARGO_MANIFEST_DIR"));
    let vary = format!(
        "[[vary]]\npath = \"scene\"\nvalues = [\"{scenes}/trajectory_supervision.toml\", \"{scenes}/trajectory_passthrough.toml\"]\n"
    );
    let file = sweep_file("scenes", &vary);
    let out = scratch_dir().join("scenes-out");
    let printed = sweep(&file, &out, &[]);
    assert!(printed.contains("4 of 4 variants ran; 0 failed"), "{printed}");
    let parsed: Vec<serde_json::Value> = lines(&out).lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    // Variant by variant the report is its scene's, and its rerun names that scene.
    for v in &parsed {
        let scene = v["values"]["scene"].as_str().unwrap();
        let name = if scene.ends_with("trajectory_supervision.toml") {
            "trajectory_supervision"
        } else {
            "trajectory_passthrough"
        };
        assert_eq!(v["report"]["scene"], name, "{v}");
        assert!(v["rerun"].as_str().unwrap().contains(scene), "{v}");
    }
    // A scene that is not a file, or not a string, is refused at load.
    for (bad, what) in [("[\"no-such.toml\"]", "not found"), ("[3]", "is not a file name")] {
        let file = sweep_file("bad-scene", &format!("[[vary]]\npath = \"scene\"\nvalues = {bad}\n"));
        let (ok, _, err) = invar(&["sweep", file.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        assert!(!ok && err.contains(what), "{err}");
    }
}
