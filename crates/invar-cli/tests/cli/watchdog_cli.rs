//! A plugin call that never returns, in process (a tick that sleeps or spins forever, a
//! `create` that sleeps): the watchdog ends `invar run` and `invar check` soon after the call's
//! budget, naming the plugin, with the report written and a non-zero exit.

use crate::common::{invar, scratch_dir};
use std::time::{Duration, Instant};

/// `[limits] call_budget_ms` and `create_budget_ms` of the scenes here.
const CALL_BUDGET_MS: f64 = 200.0;
const CREATE_BUDGET_MS: f64 = 300.0;

/// The ViSHaRD3 under a ceiling, its nominal the fault-injecting test plugin with `faults`.
fn scene(name: &str, faults: &str) -> std::path::PathBuf {
    crate::common::vishard3_scene(
        name,
        &format!("duration = 2.0\n[limits]\ncall_budget_ms = {CALL_BUDGET_MS}\ncreate_budget_ms = {CREATE_BUDGET_MS}"),
        &format!(
            r#"[[plugins]]
name = "nominal"
kind = "nominal"
path = "invar_plugin_test_faulty_nominal"
[plugins.config]
{faults}
[[plugins]]
kind = "constraint"
path = "invar_plugin_halfspaces"
[plugins.config]
planes = [[0.0, 0.0, 1.0, 0.40]]
gamma = -20.0
[[plugins]]
kind = "supervisor"
path = "invar_plugin_invariance"
"#
        ),
    )
}

/// How long the watchdog saw the call open, from its message ("open N ms").
fn open_ms(message: &str) -> f64 {
    let rest = &message[message.find("open ").expect("the message says how long") + 5..];
    rest[..rest.find(" ms").unwrap()].parse().unwrap()
}

#[test]
fn a_tick_that_sleeps_or_spins_forever_ends_the_run_with_the_report_naming_the_plugin() {
    for (what, faults) in [
        ("sleeps", "fault = \"sleep\"\nvalue = 1e9\nfrom_tick = 1500"),
        ("spins", "fault = \"spin\"\nfrom_tick = 1500"),
    ] {
        let path = scene(&format!("hang-{what}"), faults);
        let report = scratch_dir().join(format!("hang-{what}.json"));
        let start = Instant::now();
        let (ok, out, err) = invar(&[
            "run",
            path.to_str().unwrap(),
            "--headless",
            "--quiet",
            "--report",
            report.to_str().unwrap(),
        ]);
        let took = start.elapsed();
        assert!(!ok, "{what}: the run succeeded: {out}{err}");
        assert!(
            err.contains("plugin 'nominal': its tick did not return within 200 ms"),
            "{what}: {err}"
        );
        assert!(took < Duration::from_secs(60), "{what}: took {took:?}");
        let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
        let fault = json["faults"].as_array().unwrap().last().unwrap().clone();
        assert_eq!(fault["plugin"], "nominal", "{what}: {fault}");
        assert_eq!(fault["tick"], 1500, "{what}: {fault}");
        let message = fault["message"].as_str().unwrap();
        assert!(message.ends_with("the run ended"), "{what}: {message}");
        // Detected between one budget and 1.25 budgets (polled every budget/8), well within two.
        let open = open_ms(message);
        assert!(
            (CALL_BUDGET_MS..2.0 * CALL_BUDGET_MS).contains(&open),
            "{what}: open {open} ms"
        );
        // The figures are the last checkpoint's (tick 1000), and the set is unmeasured after it.
        assert_eq!(json["ticks"], 1000, "{what}");
        assert_eq!(json["faulted"], true);
        let unmeasured = &json["unmeasured"][0];
        assert_eq!(unmeasured["since_tick"], 1000, "{what}: {unmeasured}");
        assert!(out.contains("unmeasured since tick 1000"), "{what}: {out}");
    }
}

#[test]
fn a_create_that_sleeps_ends_run_and_check_naming_the_plugin() {
    let path = scene("hang-create", "fault = \"sleep_create\"\nvalue = 1e9");
    for command in ["run", "check"] {
        let start = Instant::now();
        let (ok, out, err) =
            invar(&[command, path.to_str().unwrap(), "--quiet"][..if command == "run" { 3 } else { 2 }]);
        let took = start.elapsed();
        assert!(!ok, "{command}: {out}{err}");
        assert!(
            err.contains("plugin 'nominal': its create did not return within 300 ms"),
            "{command}: {err}"
        );
        assert!(took < Duration::from_secs(60), "{command}: took {took:?}");
        let open = open_ms(&err);
        assert!(
            (CREATE_BUDGET_MS..2.0 * CREATE_BUDGET_MS).contains(&open),
            "{command}: open {open} ms"
        );
    }
}
