//! `invar run` and `invar check` as a user runs them.

use crate::common::{invar, scratch_dir};

fn scene(name: &str) -> String {
    format!("{}/../../scenes/{name}", env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn run_writes_the_report_and_a_summary() {
    let report = scratch_dir().join("report.json");
    let (ok, out, err) = invar(&[
        "run",
        &scene("trajectory_supervision.toml"),
        "--headless",
        "--no-record",
        "--duration",
        "0.5",
        "--report",
        report.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert!(
        out.contains("scene trajectory_supervision") && out.contains("max violation"),
        "{out}"
    );
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    for key in [
        "scene",
        "dt_s",
        "ticks",
        "sim_time_s",
        "wall_time_s",
        "realtime_factor",
        "tick_us",
        "supervisor_us",
        "plugins",
        "constraints",
        "max_violation_m",
        "tracking_rmse_m",
        "faults",
    ] {
        assert!(json.get(key).is_some(), "report lacks `{key}`");
    }
    assert_eq!(json["ticks"], 1000);
    assert_eq!(json["paper"][0]["paper"], 4e-4);
    assert_eq!(json["constraints"].as_array().unwrap().len(), 6);
    for p in ["p50", "p99", "max"] {
        assert!(json["tick_us"][p].as_f64().unwrap() > 0.0);
    }
    // --quiet: no progress and no warnings, the summary still; --headless: nothing recorded.
    let dir = scratch_dir().join("quiet");
    std::fs::create_dir_all(&dir).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_invar"))
        .args([
            "run",
            &scene("panda_workspace.toml"),
            "--duration",
            "0.1",
            "--quiet",
            "--headless",
        ])
        .current_dir(&dir)
        .output()
        .unwrap();
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
    );
    assert!(
        out.status.success() && stdout.contains("max violation"),
        "{stdout}{stderr}"
    );
    assert!(stderr.is_empty(), "quiet prints no warnings: {stderr}");
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0, "headless records nothing");
    // -v shows the host's info lines (here: the Panda's locked fingers), warnings show by default.
    let (ok, _, err) = invar(&[
        "run",
        &scene("panda_workspace.toml"),
        "--duration",
        "0.01",
        "--no-record",
        "-v",
    ]);
    assert!(ok && err.contains("locked") && err.contains("INFO"), "{err}");
    let (ok, _, err) = invar(&[
        "run",
        &scene("panda_workspace.toml"),
        "--duration",
        "0.01",
        "--no-record",
    ]);
    assert!(ok && err.contains("WARN") && !err.contains("INFO"), "{err}");
}

#[test]
fn check_accepts_shipped_scenes_and_rejects_bad_ones() {
    let dir = format!("{}/../../scenes", env!("CARGO_MANIFEST_DIR"));
    let mut scenes: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    scenes.sort();
    assert!(scenes.len() >= 6, "{scenes:?}");
    for s in &scenes {
        let (ok, out, err) = invar(&["check", s.to_str().unwrap()]);
        assert!(ok && out.contains(": ok ("), "{}: {out}{err}", s.display());
    }
    let bad = scratch_dir().join("bad.toml");
    let text = std::fs::read_to_string(scene("trajectory_supervision.toml"))
        .unwrap()
        .replace("../robots", &format!("{}/../../robots", env!("CARGO_MANIFEST_DIR")))
        .replace("kp = 200.0", "kp = 200.0\nki = 3.0");
    std::fs::write(&bad, text).unwrap();
    let (ok, _, err) = invar(&["check", bad.to_str().unwrap()]);
    assert!(!ok, "check must fail");
    assert!(err.contains("unknown field `ki`") && err.contains(".toml:"), "{err}");
    let (ok, _, err) = invar(&["check", "/no/such/scene.toml"]);
    assert!(!ok && err.contains("/no/such/scene.toml"), "{err}");
}

#[test]
fn spawn_without_a_viewer_says_how_to_install_one_and_records_to_the_file() {
    let dir = scratch_dir().join("spawn");
    std::fs::create_dir_all(&dir).unwrap();
    let rrd = dir.join("spawned.rrd");
    // A PATH without `rerun` on it.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_invar"))
        .args([
            "run",
            &scene("haptic_rendering.toml"),
            "--spawn",
            "--duration",
            "0.2",
            "--quiet",
        ])
        .args(["--save", rrd.to_str().unwrap()])
        .env("PATH", &dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("pip install rerun-sdk==0.36.3"), "{err}");
    assert!(
        std::fs::metadata(&rrd).unwrap().len() > 1000,
        "the recording was written"
    );
}

#[test]
fn connect_to_no_viewer_still_reports_and_fails_clearly() {
    let report = scratch_dir().join("connect.json");
    let start = std::time::Instant::now();
    // Nothing listens on port 9 (discard): the viewer never takes the recording.
    let (ok, out, err) = invar(&[
        "run",
        &scene("haptic_rendering.toml"),
        "--connect",
        "rerun+http://127.0.0.1:9/proxy",
        "--duration",
        "0.2",
        "--report",
        report.to_str().unwrap(),
    ]);
    assert!(!ok, "a recording that never reached its viewer is an error");
    assert!(err.contains("the viewer did not take the recording"), "{err}");
    assert!(out.contains("scene haptic_rendering"), "the summary comes first: {out}");
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert_eq!(json["ticks"], 400, "the report was written");
    // Bounded by the recorder's wait for the viewer, not forever.
    assert!(start.elapsed() < invar_rerun::VIEWER_FLUSH_TIMEOUT * 3);
}

/// The report's JSON without what differs between two runs of one scene: wall-clock timings,
/// the list of overrides and the scene's name (its file's).
fn comparable(report: &std::path::Path) -> serde_json::Value {
    let mut v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(report).unwrap()).unwrap();
    let o = v.as_object_mut().unwrap();
    for key in [
        "wall_time_s",
        "realtime_factor",
        "tick_us",
        "supervisor_us",
        "overrides",
        "scene",
    ] {
        o.remove(key);
    }
    v
}

#[test]
fn set_runs_bit_for_bit_as_the_edited_file() {
    let dir = scratch_dir();
    let text = std::fs::read_to_string(scene("trajectory_supervision.toml")).unwrap();
    // The same changes by hand: a gain, an initial state, a new table, a plugin's mode.
    let edited = text
        .replace("kp = 200.0    ", "kp = 150.0    ")
        .replace("initial_q = [0.7, 0.8, -1.8]", "initial_q = [0.7, 0.8, -1.7]")
        .replace("mode = \"sampled\"", "mode = \"exact\"")
        + "\n[sensors]\nencoder_counts_per_rev = 100000\n";
    assert_ne!(edited, text);
    let edited_path = dir.join("edited.toml");
    std::fs::write(
        &edited_path,
        edited.replace("../robots", &format!("{}/../../robots", env!("CARGO_MANIFEST_DIR"))),
    )
    .unwrap();
    let run = |scene: &str, extra: &[&str], report: &str| {
        let report = dir.join(report);
        // 3 s: the reference leaves the sector at 2 s, so the supervisor acts.
        let mut args = vec![
            "run",
            scene,
            "--headless",
            "--quiet",
            "--duration",
            "3",
            "--report",
            report.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let (ok, out, err) = invar(&args);
        assert!(ok, "{out}{err}");
        (out, report)
    };
    let (_, by_hand) = run(edited_path.to_str().unwrap(), &[], "by_hand.json");
    let (out, by_set) = run(
        &scene("trajectory_supervision.toml"),
        &[
            "--set",
            "plugins.pd.config.kp=150.0",
            "--set",
            "initial_q=[0.7, 0.8, -1.7]",
            "--set",
            "plugins.supervisor.config.mode=exact",
            "--set",
            "sensors.encoder_counts_per_rev=100000",
        ],
        "by_set.json",
    );
    assert!(
        out.contains("overrides: --set plugins.pd.config.kp=150.0, --set initial_q=[0.7, 0.8, -1.7]"),
        "{out}"
    );
    assert_eq!(comparable(&by_hand), comparable(&by_set));
    assert!(comparable(&by_set)["max_active_constraints"].as_u64() >= Some(1));
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&by_set).unwrap()).unwrap();
    assert_eq!(json["overrides"].as_array().map(|a| a.len()), Some(4));
}

#[test]
fn set_errors_name_the_set_and_the_place() {
    let s = scene("trajectory_supervision.toml");
    let check = |set: &str| {
        let (ok, _, err) = invar(&["check", &s, "--set", set]);
        assert!(!ok, "{set} should fail");
        err
    };
    let e = check("plant.substeps=0");
    assert!(
        e.contains("(--set plant.substeps=0): plant.substeps = 0 is out of range"),
        "{e}"
    );
    let e = check("plugins.pid.config.kp=1");
    assert!(
        e.contains("no plugins entry named or numbered `pid`; the names are: reference, pd, sector, supervisor"),
        "{e}"
    );
    let e = check("plugins.pd.config.kp=fast");
    assert!(
        e.contains(":53:6 (--set plugins.pd.config.kp=\"fast\"): plugin 'pd': key 'kp': invalid type"),
        "{e}"
    );
    let e = check("plantt.x=1");
    assert!(e.contains("(--set plantt.x=1): unknown field `plantt`"), "{e}");
    let (ok, _, err) = invar(&["check", &s, "--set", "novalue"]);
    assert!(!ok && err.contains("expected PATH=VALUE"), "{err}");
}

/// A ceiling at 0.40 m that the reference crosses by 5 cm, unsupervised (passthrough), its row
/// declared in radians (`unit = 2`): a radian violation of 0.05.
fn radian_ceiling() -> std::path::PathBuf {
    crate::common::vishard3_scene(
        "radian-ceiling",
        "duration = 1.0\n[plant]\nfriction = [0.0, 0.0, 0.0]",
        r#"[[plugins]]
kind = "nominal"
path = "invar_plugin_pd"
[plugins.config]
kp = 200.0
[[plugins]]
kind = "constraint"
path = "invar_plugin_test_faulty_constraint"
[plugins.config]
height = 0.40
unit = 2
[[plugins]]
kind = "supervisor"
path = "invar_plugin_passthrough"
"#,
    )
}

#[test]
fn gates_cover_radians_and_faults_and_name_what_failed() {
    let scene = radian_ceiling();
    let run = |extra: &[&str]| {
        let mut args = vec!["run", scene.to_str().unwrap(), "--headless", "--quiet"];
        args.extend_from_slice(extra);
        invar(&args)
    };
    let (ok, out, err) = run(&["--max-violation-rad", "1e-3"]);
    assert!(
        !ok && err.contains("--max-violation-rad: the run's max violation"),
        "{out}{err}"
    );
    // The metre gate does not see a radian row; a generous radian gate passes.
    let (ok, out, err) = run(&["--max-violation", "1e-6", "--max-violation-rad", "0.1"]);
    assert!(ok, "{out}{err}");
    let (ok, _, err) = run(&["--max-violation-rad=-1"]);
    assert!(!ok && err.contains("non-negative angle in radians"), "{err}");
    // A set that faults (its evaluate errors once measured between substeps) fails
    // --fail-on-fault, and a gate fails on its unmeasured rows.
    let (ok, out, err) = run(&[
        "--set",
        "plant.substeps=2",
        "--set",
        "plugins.2.config.evaluate_fault=error",
        "--max-violation-rad",
        "1",
    ]);
    assert!(!ok && err.contains("unmeasured since tick 0"), "{out}{err}");
    let (ok, _, err) = run(&[
        "--set",
        "plant.substeps=2",
        "--set",
        "plugins.2.config.evaluate_fault=\"nan\"",
        "--fail-on-fault",
    ]);
    assert!(!ok && err.contains("--fail-on-fault: 1 fault(s)"), "{err}");
}

#[test]
fn gamma_prints_each_rows_braking_and_refuses_a_reference_scene() {
    let (ok, out, err) = invar(&["gamma", &scene("panda_workspace.toml"), "--samples", "3000"]);
    assert!(ok, "{out}{err}");
    let plane = out
        .lines()
        .find(|l| l.trim_start().starts_with("box/plane0"))
        .expect("a row per line");
    let cols: Vec<f64> = plane.split_whitespace().skip(1).map(|v| v.parse().unwrap()).collect();
    assert_eq!(cols[0], 5.0, "{plane}");
    assert!(cols[1] > cols[0], "{plane}");
    // A γ beyond what the torques give: exit status 1, the row marked.
    let (ok, out, _) = invar(&[
        "gamma",
        &scene("panda_workspace.toml"),
        "--samples",
        "3000",
        "--set",
        "plugins.box.config.gamma=-500.0",
    ]);
    assert!(!ok && out.contains("exceeds"), "{out}");
    let (ok, _, err) = invar(&["gamma", &scene("haptic_rendering.toml")]);
    assert!(!ok && err.contains("supervises a reference"), "{err}");
}
