//! A hostile C-ABI plugin (tests/hostile/hostile.c, compiled here against the generated
//! header) writes outside its output: the host's `row_count` (1000), the row of the constraint
//! set before it, the supervised state, the header's `dof`/`inputs`, the robot's `q` and tool. The host must neither crash
//! nor be fooled: the run's control is bit for bit that of the same scene without the hostile
//! plugin, and the fault is in the report.

use crate::common::{ceiling, invariance, pd, plugin, scene, scratch_dir, standard};
use invar_host::{RunOptions, run_scene};
use std::path::PathBuf;

/// Builds the C plugin; `None` (and the test is skipped with a message) if no C compiler runs.
fn hostile_library() -> Option<PathBuf> {
    hostile_library_with("hostile", &[])
}

/// Builds the C plugin as library `name` with extra compiler arguments (`-D…`), into a file of
/// its own per call: the tests run in parallel, and one compiling over a library another has
/// just loaded made that load fail now and then.
fn hostile_library_with(name: &str, defines: &[&str]) -> Option<PathBuf> {
    static BUILDS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = BUILDS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir = env!("CARGO_MANIFEST_DIR");
    let out = scratch_dir().join(invar_host::library_file_name(&format!("{name}-{n}")));
    let status = std::process::Command::new("cc")
        .args(["-shared", "-fPIC", "-std=c11", "-Wall", "-Werror"])
        .args(defines)
        .arg("-o")
        .arg(&out)
        .arg(format!("-I{dir}/../invar-abi/include"))
        .arg(format!("{dir}/tests/hostile/hostile.c"))
        .status();
    match status {
        Ok(s) if s.success() => Some(out),
        Ok(s) => panic!("the hostile C plugin does not compile against the header: {s}"),
        Err(e) => {
            eprintln!("skipped: no C compiler ({e})");
            None
        }
    }
}

#[test]
fn a_plugin_writing_outside_its_output_is_restored_and_reported() {
    let Some(lib) = hostile_library() else { return };
    let baseline = run_scene(
        scene("hostile-baseline", &standard(&pd(), &ceiling(""), &invariance())),
        &RunOptions::default(),
    )
    .unwrap();
    assert!(!baseline.faulted);
    let ceiling_y = baseline.constraints[0].max_y;
    assert!(ceiling_y <= 1e-6, "the baseline keeps the ceiling: {ceiling_y}");
    for (attack, what, culprit) in [
        ("row_count", "header", "hostile"),
        ("slot", "another plugin's rows", "hostile"),
        ("state", "state", "hostile"),
        ("dof", "header", "hostile"),
        // No plugin after it reads the robot fields: the end-of-tick check undoes it, once
        // reported, without a culprit (nothing is isolated; the write repeats every tick).
        ("robot", "robot", "(unattributed)"),
    ] {
        let hostile = plugin("constraint", lib.to_str().unwrap(), &format!("attack = \"{attack}\""));
        let path = scene(
            &format!("hostile-{attack}"),
            // Held, not braked, on the fault: so that the run can be compared with the
            // baseline bit for bit (the default brake is tested in tests/host/limits.rs).
            &format!(
                "[faults]\nconstraint = \"hold\"\n{}",
                standard(&pd(), &format!("{}{hostile}", ceiling("")), &invariance())
            ),
        );
        let report = run_scene(&path, &RunOptions::default()).unwrap();
        assert!(report.faulted, "{attack}: not reported");
        assert_eq!(report.faults.len(), 1, "{attack}: {:?}", report.faults);
        let fault = &report.faults[0];
        assert_eq!(fault.tick, 0, "{attack}");
        assert!(fault.plugin == culprit, "{attack}: {fault:?}");
        assert!(
            fault.message.contains("outside its output") && fault.message.contains(what),
            "{attack}: {}",
            fault.message
        );
        // Not fooled: the ceiling row saw exactly what it sees without the hostile plugin.
        assert_eq!(report.constraints.len(), 2, "{attack}");
        assert_eq!(
            report.constraints[0].max_y, ceiling_y,
            "{attack}: the ceiling row changed"
        );
        assert_eq!(report.max_violation_m, baseline.max_violation_m, "{attack}");
        assert_eq!(report.infeasible_ticks, 0, "{attack}");
    }
}

#[test]
fn a_name_without_its_nul_is_refused_within_the_bound() {
    let Some(lib) = hostile_library_with("unterminated", &["-DUNTERMINATED_NAME"]) else {
        return;
    };
    let e = invar_host::load_declaration(&lib).err().expect("refused");
    assert!(matches!(e, invar_host::LoadError::Name(_)), "{e:?}");
    assert!(e.to_string().contains("no terminating NUL within 48 bytes"), "{e}");
}

#[test]
fn a_declared_write_of_an_unknown_bit_is_named() {
    let Some(lib) = hostile_library_with("unknown_writes", &["-DUNKNOWN_WRITES"]) else {
        return;
    };
    let hostile = plugin("constraint", lib.to_str().unwrap(), "attack = \"none\"");
    let path = scene("unknown-writes", &standard(&pd(), &hostile, &invariance()));
    let e = run_scene(&path, &RunOptions::default())
        .expect_err("refused")
        .to_string();
    assert!(
        e.contains("declares writing bits 0x10000000000, which name no field group"),
        "{e}"
    );
}

/// The C plugin in a worker process (`isolation = "process"`), attacking from tick 100 on with
/// what no in-process check survives. Each run completes and reports the fault with the
/// plugin's name and how its worker ended, and the arm is braked to rest.
#[test]
fn with_process_isolation_abort_segfault_hang_and_exit_are_faults_and_the_arm_is_braked() {
    let Some(lib) = hostile_library() else { return };
    for (attack, how) in [
        ("abort", "killed by signal 6 (SIGABRT)"),
        ("null", "killed by signal 11 (SIGSEGV)"),
        ("hang", "did not return within the budget of 200 ms"),
        ("exit", "exited with status 3"),
        ("none", ""),
    ] {
        let hostile = plugin("constraint", lib.to_str().unwrap(), &format!("attack = \"{attack}\"")).replace(
            "kind = \"constraint\"",
            "kind = \"constraint\"\nisolation = \"process\"",
        );
        let path = scene(
            &format!("isolated-{attack}"),
            &format!(
                "[limits]\ncall_budget_ms = 200.0\n{}",
                standard(&pd(), &format!("{}{hostile}", ceiling("")), &invariance())
            ),
        );
        let scene = invar_host::Scene::load(&path).unwrap();
        let options = RunOptions {
            duration: Some(1.0),
            ..Default::default()
        };
        let mut sim = invar_host::Simulation::new(&scene, &options).unwrap();
        for _ in 0..sim.total_ticks() {
            sim.step();
        }
        let speed: f64 = sim.frame().tool_velocity[..3].iter().map(|v| v * v).sum::<f64>().sqrt();
        let r = sim.report(0.0);
        if attack == "none" {
            // The same plugin behaving: no fault, the ceiling held through the worker.
            assert!(r.faults.is_empty(), "{:?}", r.faults);
            assert!(r.constraints[0].max_y <= 1e-6, "{:?}", r.constraints[0]);
            eprintln!("isolated plugin: tick p50 {:.1} µs", r.tick_us.p50);
            continue;
        }
        assert_eq!(r.faults.len(), 1, "{attack}: {:?}", r.faults);
        let f = &r.faults[0];
        assert!(
            f.plugin == "hostile" && f.tick == 100 && f.message.contains(how),
            "{attack}: {f:?}"
        );
        assert!(f.message.contains("the host brakes the arm to rest"), "{attack}: {f:?}");
        assert_eq!(r.ticks, sim.total_ticks(), "{attack}: the run completes");
        assert!(speed < 1e-3, "{attack}: braked, tool speed {speed} m/s");
    }
}

#[test]
fn with_process_isolation_a_create_that_never_returns_is_refused_within_its_budget() {
    let Some(lib) = hostile_library() else { return };
    let hostile = plugin("constraint", lib.to_str().unwrap(), "attack = \"hang_create\"").replace(
        "kind = \"constraint\"",
        "kind = \"constraint\"\nisolation = \"process\"",
    );
    let path = scene(
        "isolated-hang-create",
        &format!(
            "[limits]\ncreate_budget_ms = 300.0\n{}",
            standard(&pd(), &format!("{}{hostile}", ceiling("")), &invariance())
        ),
    );
    let e = run_scene(&path, &RunOptions::default())
        .expect_err("refused")
        .to_string();
    assert!(
        e.contains("plugin 'hostile'") && e.contains("create did not return within the budget of 300 ms"),
        "{e}"
    );
}
