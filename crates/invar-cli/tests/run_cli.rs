//! `invar run` and `invar check` as a user runs them.

mod common;

use common::invar;

fn scene(name: &str) -> String {
    format!("{}/../../scenes/{name}", env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn run_writes_the_report_and_a_summary() {
    let report = std::env::temp_dir().join(format!("invar-cli-report-{}.json", std::process::id()));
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
    let (ok, out, _) = invar(&[
        "run",
        &scene("trajectory_supervision.toml"),
        "--duration",
        "0.1",
        "--quiet",
    ]);
    assert!(ok && out.is_empty(), "quiet prints nothing: {out}");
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
    let bad = std::env::temp_dir().join(format!("invar-cli-bad-{}.toml", std::process::id()));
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
