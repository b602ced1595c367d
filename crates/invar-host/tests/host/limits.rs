//! Finite but absurd plugin outputs (issue #13, class 1 and 6): each is a fault of the plugin
//! that wrote it, named in the report, and the arm stays safe on the plant's true state: the
//! ceiling (x₃ ≤ 0.40 m, crossed by the reference) holds, or the host brakes the arm to rest.
//! Braking stays within the rows: a failed set's last rows are carried along the state and a
//! failed supervisor is replaced by the host's built-in one, so that from a fault at tick 100
//! (the arm rising at the ceiling) the tool stays within rounding of the ceiling while it
//! comes to rest (braking blind, it overshot by 0.72 mm).

use crate::common::*;
use invar_host::{Report, RunOptions, Scene, Simulation};

/// The ceiling's height in `ceiling()`.
const CEILING: f64 = 0.40;

/// Runs `body` for 1 s, measuring the tool's height and speed on the plant at every tick.
/// Returns the report, the highest true tool height and the final true tool speed.
fn run(name: &str, body: &str) -> (Report, f64, f64) {
    let path = scene(name, body);
    let scene = Scene::load(&path).unwrap();
    let mut sim = Simulation::new(
        &scene,
        &RunOptions {
            duration: Some(1.0),
            ..Default::default()
        },
    )
    .unwrap();
    let mut top = f64::NEG_INFINITY;
    for _ in 0..sim.total_ticks() {
        sim.step();
        top = top.max(sim.plant().tool_position().z);
    }
    let speed = sim.frame().tool_velocity[..3].iter().map(|v| v * v).sum::<f64>().sqrt();
    (sim.report(0.0), top, speed)
}

/// The single fault of `r`, which must name `plugin` and contain `what`.
fn blamed(r: &Report, plugin: &str, what: &str) {
    assert_eq!(r.faults.len(), 1, "{:?}", r.faults);
    let f = &r.faults[0];
    assert!(f.plugin == plugin && f.message.contains(what), "{f:?}");
}

#[test]
fn a_huge_nominal_input_is_the_nominals_fault_and_the_ceiling_holds() {
    let nominal = plugin(
        "nominal",
        "invar_plugin_test_faulty_nominal",
        "fault = \"value\"\nvalue = 1e300\nfrom_tick = 50",
    );
    let (r, top, _) = run("huge-nominal", &standard(&nominal, &ceiling(""), &invariance()));
    blamed(
        &r,
        "test-faulty-nominal",
        "u_nominal[0] = 1e300 is beyond the scene's limit 1e4",
    );
    assert!(r.faults[0].message.contains("[limits] acceleration"));
    // Replaced by braking: the supervisor stays healthy and feasible.
    assert_eq!(r.infeasible_ticks, 0);
    assert!(top <= CEILING + 1e-6, "true tool height {top}");
}

#[test]
fn a_huge_corrected_input_makes_the_host_brake_to_rest() {
    let sup = plugin(
        "supervisor",
        "invar_plugin_test_faulty_supervisor",
        "fault = \"value\"\nvalue = 1e300\nfrom_tick = 100",
    );
    let (r, top, speed) = run("huge-supervisor", &standard(&pd(), &ceiling(""), &sup));
    blamed(&r, "test-faulty-supervisor", "u_corrected[0] = 1e300");
    assert!(r.faults[0].message.contains("the host's built-in supervisor brakes"));
    assert!(speed < 1e-3, "tool speed {speed} m/s after braking");
    // Before the fault (tick 100) the plugin supervises; after it the built-in supervisor
    // keeps the ceiling while braking: measured 9.2e-12 m past it (blind braking: 0.72 mm).
    assert!(top - CEILING <= 3e-11, "{} m past the ceiling", top - CEILING);
    assert_true_overshoot(&r, top);
}

#[test]
fn a_row_beyond_the_row_limit_is_its_sets_fault_and_the_host_brakes() {
    // y = 1e301 used to overflow the sampled bound to −∞: the row then counted as met.
    let (r, top, speed) = run(
        "huge-row",
        &standard(
            &pd(),
            &ceiling("fault = \"value\"\nvalue = 1e301\nfrom_tick = 100"),
            &invariance(),
        ),
    );
    blamed(
        &r,
        "test-faulty-constraint",
        "row 0 y[0] = 1e301 is beyond the scene's limit 1e9",
    );
    assert!(r.faults[0].message.contains("the host brakes the arm to rest"));
    assert!(speed < 1e-3, "tool speed {speed} m/s");
    // Braked within the set's carried rows: measured 9.2e-12 m past the ceiling.
    assert!(top - CEILING <= 3e-11, "braking overshoot {} m", top - CEILING);
}

#[test]
fn ill_formed_rows_blame_their_set_not_the_supervisor() {
    for (faults, what) in [
        ("degree = 7", "relative degree 7"),
        ("degree = 0", "relative degree 0"),
        ("gamma = 3.0", "a braking γ < 0 expected"),
    ] {
        let (r, _, speed) = run(
            "bad-row",
            &standard(&pd(), &ceiling(&format!("{faults}\nfrom_tick = 100")), &invariance()),
        );
        blamed(&r, "test-faulty-constraint", what);
        assert!(speed < 1e-3, "{faults}: braked, tool speed {speed} m/s");
    }
}

#[test]
fn nan_in_another_sets_row_blames_the_writer() {
    // Two sets: the first holds the ceiling, the second writes NaN into the first's row.
    let spoiler = plugin(
        "constraint",
        "invar_plugin_test_faulty_constraint",
        "height = 0.9\nspoil_row = 0\nfrom_tick = 100",
    )
    .replace("kind = \"constraint\"", "name = \"spoiler\"\nkind = \"constraint\"");
    let (r, top, _) = run(
        "spoiler",
        &format!(
            "[faults]\nconstraint = \"hold\"\n{}",
            standard(&pd(), &format!("{}{spoiler}", ceiling("")), &invariance())
        ),
    );
    blamed(&r, "spoiler", "another plugin's rows");
    // Restored before the supervisor read it, and held (not braked) on request: the ceiling
    // still binds and holds.
    assert!(r.constraints[0].active_ticks > 100, "{:?}", r.constraints[0]);
    assert!(top <= CEILING + 1e-6, "true tool height {top}");
}

#[test]
fn a_failed_set_brakes_within_its_carried_rows_and_holds_them_when_the_scene_says_so() {
    let failing = ceiling("fault = \"error_tick\"\nfrom_tick = 100");
    let (braked, top, speed) = run("set-brake", &standard(&pd(), &failing, &invariance()));
    blamed(
        &braked,
        "test-faulty-constraint",
        "the host brakes the arm to rest within the rows",
    );
    assert!(speed < 1e-3, "braked: tool speed {speed} m/s");
    let (held, held_top, held_speed) = run(
        "set-hold",
        &format!(
            "[faults]\nconstraint = \"hold\"\n{}",
            standard(&pd(), &failing, &invariance())
        ),
    );
    blamed(
        &held,
        "test-faulty-constraint",
        "its last valid rows carried along the state ([faults] constraint = \"hold\")",
    );
    eprintln!(
        "failed set: braked, {:.3e} m past the ceiling; held, {:.3e} m",
        top - CEILING,
        held_top - CEILING
    );
    // Measured 9.2e-12 m braked and 1.8e-11 m held (blind braking gave 0.72 mm, frozen rows
    // 5 cm): the carried plane is the set's own row at every state.
    assert!(top - CEILING <= 3e-11, "braked: {} m past the ceiling", top - CEILING);
    assert_true_overshoot(&braked, top);
    assert!(
        held_top - CEILING <= 6e-11,
        "held: {} m past the ceiling",
        held_top - CEILING
    );
    assert_true_overshoot(&held, held_top);
    // Held, the nominal still drives towards 0.45 m: the carried row binds and the arm rests
    // against it.
    assert!(held.constraints[0].active_ticks > 1500, "{:?}", held.constraints[0]);
    assert!(held_speed < 1e-3, "held: tool speed {held_speed} m/s");
}

/// The report's metre figure is the true overshoot `top` − [`CEILING`] (the host's model at
/// the plant's q against the plant's own tool pose: equal to rounding), the row measured on
/// the true state.
fn assert_true_overshoot(r: &Report, top: f64) {
    let over = top - CEILING;
    assert!(
        (r.max_violation_m - over).abs() < 1e-9,
        "report {:.6e} m, true overshoot {over:.6e} m",
        r.max_violation_m
    );
    assert_eq!(r.constraints[0].measured_on, "true state");
    assert!(
        r.headline()
            .contains(&format!("max violation {:.3e} m", r.max_violation_m))
    );
}

/// The passthrough supervisor (u_cor = u_nom): the reference takes the tool 5 cm through the
/// ceiling whatever the set says.
fn unsupervised(set: &str) -> String {
    standard(
        &pd(),
        &ceiling(set),
        &plugin("supervisor", "invar_plugin_passthrough", ""),
    )
}

#[test]
fn a_set_that_declares_another_unit_or_a_tiny_scale_cannot_hide_a_violation() {
    // Declared `OTHER`: its own figure, never dropped.
    let (r, top, _) = run("unit-other", &unsupervised("unit = 3"));
    assert!(top > CEILING + 0.04, "the tool did not leave the set: {top}");
    assert_eq!(r.constraints[0].unit, "other");
    assert!(
        (r.max_violation_other - (top - CEILING)).abs() < 1e-9,
        "{}",
        r.max_violation_other
    );
    assert!(r.headline().contains("rows in other units"), "{}", r.headline());
    // A scale of 1e-12 shrinks y to nothing; the host's own distance (y/‖∇h‖) counts instead.
    let (r, top, _) = run("tiny-scale", &unsupervised("scale = 1e-12"));
    assert!(
        (r.max_violation_m - (top - CEILING)).abs() < 1e-9,
        "{}",
        r.max_violation_m
    );
    let d = r.constraints[0].scale_disagreement.expect("the scale is flagged");
    assert!((d - 1e-12).abs() < 1e-24, "{d}");
    assert!(r.headline().contains("declared scale 1.0e-12"), "{}", r.headline());
    // A scale within the factor stands as declared (here half the distance).
    let (r, top, _) = run("half-scale", &unsupervised("scale = 0.5"));
    assert!((r.max_violation_m - 0.5 * (top - CEILING)).abs() < 1e-9);
    assert_eq!(r.constraints[0].scale_disagreement, None);
}

#[test]
fn an_evaluate_that_fails_or_gives_nan_is_its_sets_fault_and_unmeasured() {
    // Two plant steps per tick: the rows are measured with `evaluate` after each.
    for (fault, what) in [
        (
            "error",
            "its evaluate on the plant's true state failed: injected error in evaluate",
        ),
        ("nan", "its evaluate on the plant's true state gave y = NaN for row 0"),
    ] {
        // The body goes on under the header's `[plant]`.
        let body = format!(
            "substeps = 2\n{}",
            unsupervised(&format!("evaluate_fault = \"{fault}\"\nfrom_tick = 200"))
        );
        let (r, _, speed) = run(&format!("evaluate-{fault}"), &body);
        blamed(&r, "test-faulty-constraint", what);
        assert_eq!(r.faults[0].tick, 200, "{:?}", r.faults);
        assert_eq!(r.unmeasured.len(), 1, "{:?}", r.unmeasured);
        assert_eq!(
            (r.unmeasured[0].since_tick, r.constraints[0].measured_on.as_str()),
            (200, "unmeasured")
        );
        assert!(r.headline().contains("unmeasured since tick 200"), "{}", r.headline());
        // The fault policy holds: the set failed, the host brakes.
        assert!(speed < 1e-3, "{fault}: tool speed {speed} m/s");
    }
}

#[test]
fn limits_are_scene_values() {
    // With an acceleration limit of 1 m/s² the spline's own acceleration (5 m/s² on the rise)
    // is already beyond it.
    let (r, _, _) = run(
        "low-limit",
        &format!(
            "[limits]\nacceleration = 1.0\n{}",
            standard(&pd(), &ceiling(""), &invariance())
        ),
    );
    blamed(&r, "spline", "reference_acceleration[2] = 5.0");
    assert!(
        r.faults[0].message.contains("limit 1e0 ([limits] acceleration)"),
        "{:?}",
        r.faults
    );
}

#[test]
fn a_tick_beyond_its_budget_is_that_plugins_fault() {
    // The nominal sleeps 60 ms from tick 10 on, against a budget of 20 ms: faulted at tick 10
    // (the host judges a call once it returns), braked, and never called again.
    let nominal = plugin(
        "nominal",
        "invar_plugin_test_faulty_nominal",
        "fault = \"sleep\"\nvalue = 60.0\nfrom_tick = 10",
    );
    let (r, top, _) = run(
        "slow-nominal",
        &format!(
            "[limits]\ncall_budget_ms = 20.0\n{}",
            standard(&nominal, &ceiling(""), &invariance())
        ),
    );
    blamed(
        &r,
        "test-faulty-nominal",
        "beyond the budget of 20 ms ([limits] call_budget_ms)",
    );
    assert_eq!(r.faults[0].tick, 10);
    assert!(top <= CEILING + 1e-6, "true tool height {top}");
}

#[test]
fn a_huge_operator_force_is_the_operators_fault_not_the_sets() {
    // A hand pressing with 1e9 N used to push the arm through the ceiling and blame the set.
    let hand = plugin(
        "operator",
        "invar_plugin_hand",
        "stiffness = 1e12\ndamping = 0.0\nmax_force = 1e9\nwaypoints = [[0.0, 0.288, 0.242, 0.374], [1.0, 0.288, 0.242, 0.9]]",
    );
    let (r, top, _) = run(
        "huge-hand",
        &format!("{}{hand}", standard(&pd(), &ceiling(""), &invariance())),
    );
    assert!(!r.faults.is_empty() && r.faults[0].plugin == "hand", "{:?}", r.faults);
    assert!(r.faults[0].message.contains("[limits] force") && r.faults[0].message.contains("set to zero"));
    assert!(r.faults.iter().all(|f| f.plugin == "hand"), "{:?}", r.faults);
    assert!(top <= CEILING + 1e-6, "true tool height {top}");
}

#[test]
fn a_huge_reference_is_the_references_fault_and_the_ceiling_holds() {
    // A reference of 1e300 m (finite) made the supervisor infeasible every tick, unfaulted.
    let reference = plugin(
        "reference",
        "invar_plugin_test_faulty_reference",
        "point = [0.288, 0.242, 0.45]\nfault = \"value\"\nvalue = 1e300\nfrom_tick = 100",
    );
    let body = format!("{reference}{}{}{}", pd(), ceiling(""), invariance());
    let (r, top, _) = run("huge-reference", &body);
    blamed(
        &r,
        "test-faulty-reference",
        "reference_position[0] = 1e300 is beyond the scene's limit 1e3",
    );
    assert!(r.faults[0].message.contains("holding its last reference"));
    assert_eq!(r.infeasible_ticks, 0);
    assert!(top <= CEILING + 1e-6, "true tool height {top}");
}
