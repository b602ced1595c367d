//! Supervision on real sensors (issue #28): the trajectory scene on a 12-bit encoder with the
//! filtered velocity estimate, a controller model 10 % light and friction it does not know
//! (the worst 4096-count variant of `sweeps/trajectory_robustness.toml`).

use invar_host::{Override, Report, RunOptions, Scene, Simulation};

/// The supervisor's setting that ignores the torque limits: the deadbeat one-step correction
/// then asks for more than `[limits] acceleration` and faults, which is what the horizon cures.
const IGNORING_LIMITS: &str = "plugins.supervisor.config.actuator_limits=false";

/// The trajectory scene with the sweep's variant 12 and the supervisor's horizon (and, for
/// `ignoring_limits`, a supervisor that does not keep within the torque limits).
fn run(horizon: u32, ignoring_limits: bool) -> Report {
    let path = format!(
        "{}/../../scenes/trajectory_supervision.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let sets: Vec<Override> = [
        format!("plugins.supervisor.config.horizon_ticks={horizon}"),
        "model.mass_scale=0.9".into(),
        "sensors.encoder_counts_per_rev=4096.0".into(),
        "plant.friction=[0.05, 0.05, 0.05]".into(),
        "model.inertia_scale=1.1859870977719178".into(),
        "initial_q.0=0.6873543725412639".into(),
        "initial_q.1=0.8092001878240629".into(),
    ]
    .iter()
    .chain(ignoring_limits.then(|| IGNORING_LIMITS.to_string()).iter())
    .map(|s| s.parse().unwrap())
    .collect();
    let scene = Scene::load_with(&path, &sets).unwrap();
    Simulation::new(&scene, &RunOptions::default()).unwrap().run(|_, _| {})
}

#[test]
fn on_a_12_bit_encoder_a_ten_tick_horizon_holds_the_sector_where_one_step_faults() {
    let one = run(1, true);
    let within = run(1, false);
    let ten = run(10, false);
    eprintln!(
        "one step:\n{}\none step within the torque limits:\n{}\nten ticks:\n{}",
        one.headline(),
        within.headline(),
        ten.headline()
    );
    // One step within the torque limits does not fault (the correction is bounded by what the
    // motors give) but chatters between them: measured 1.1e-3 m over 2347 infeasible ticks.
    assert!(within.faults.is_empty(), "{:?}", within.faults);
    assert!(within.max_violation_m > 3e-4, "{}", within.headline());
    // One step ignoring them: the correction's gain on quantisation trips `[limits]
    // acceleration`.
    assert!(
        one.faults
            .iter()
            .any(|f| f.plugin == "supervisor" && f.message.contains("[limits] acceleration")),
        "{:?}",
        one.faults
    );
    // Ten ticks: no fault, and the true state within the target of 1e-3 m (measured 4.5e-4 m;
    // the worst of the sweep's 72 variants at 4096 counts is 7.2e-4 m).
    assert!(ten.faults.is_empty(), "{:?}", ten.faults);
    assert!(ten.max_violation_m <= 1e-3, "max violation {} m", ten.max_violation_m);
    assert!(
        ten.max_violation_m >= 1e-5,
        "the noise no longer shows: {} m",
        ten.max_violation_m
    );
}

/// The SO-101 workspace scene on its own 12-bit encoders, 10 plant steps per tick and one tick
/// of actuation delay, for `duration` s, with the supervisor's horizon.
fn so101(horizon: u32, duration: f64, ignoring_limits: bool) -> Report {
    let path = format!("{}/../../scenes/so101_workspace.toml", env!("CARGO_MANIFEST_DIR"));
    let sets: Vec<Override> = [
        format!("plugins.supervisor.config.horizon_ticks={horizon}"),
        "sensors.encoder_counts_per_rev=4096".into(),
        "plant.substeps=10".into(),
        "control.delay_ticks=1".into(),
    ]
    .iter()
    .chain(ignoring_limits.then(|| IGNORING_LIMITS.to_string()).iter())
    .map(|s| s.parse().unwrap())
    .collect();
    let scene = Scene::load_with(&path, &sets).unwrap();
    let options = RunOptions {
        duration: Some(duration),
        ..Default::default()
    };
    Simulation::new(&scene, &options).unwrap().run(|_, _| {})
}

#[test]
fn the_so101_on_its_own_encoders_holds_its_rows_with_a_horizon() {
    // One step ignoring the torque limits faults at 1.43 s (`[limits] acceleration`); measured
    // with N = 10 over the whole 10 s scene: 0 m and 0 rad (`sweeps/arms_realistic.toml`).
    // Here the first 3 s.
    let one = so101(1, 3.0, true);
    assert!(one.faults.iter().any(|f| f.plugin == "supervisor"), "{:?}", one.faults);
    let ten = so101(10, 3.0, false);
    eprintln!("{}", ten.headline());
    assert!(ten.faults.is_empty(), "{:?}", ten.faults);
    assert!(
        ten.max_violation_m <= 1e-3 && ten.max_violation_rad <= 1e-2,
        "{}",
        ten.headline()
    );
    assert!(
        ten.unmeasured.is_empty() && ten.sensed_rows.is_empty(),
        "{}",
        ten.headline()
    );
}

/// The ViSHaRD3 with its tool starting 5 mm above a ceiling at 0.369 m (outside the set), the
/// reference rising through it, under the invariance supervisor with `horizon` ticks. Returns
/// the report, the first tick at which the true tool is back under the ceiling, and the
/// largest |u_corrected| entry.
fn from_outside(horizon: u32, ignoring_limits: bool) -> (Report, Option<u64>, f64) {
    let supervisor = crate::common::plugin(
        "supervisor",
        "invar_plugin_invariance",
        &format!(
            "mode = \"sampled\"\ndiscretization = \"semi_implicit_euler\"\nhorizon_ticks = {horizon}\nactuator_limits = {}",
            !ignoring_limits
        ),
    );
    let ceiling = crate::common::plugin("constraint", "invar_plugin_test_faulty_constraint", "height = 0.369");
    let path = crate::common::scene(
        &format!("outside-{horizon}-{ignoring_limits}"),
        &crate::common::standard(&crate::common::pd(), &ceiling, &supervisor),
    );
    let scene = Scene::load(&path).unwrap();
    let mut sim = Simulation::new(&scene, &RunOptions::default()).unwrap();
    let start = sim.plant().tool_position().z;
    assert!(start > 0.3735, "the tool starts outside: {start}");
    let (mut back, mut u_max) = (None, 0.0f64);
    for k in 0..sim.total_ticks() {
        sim.step();
        u_max = sim.frame().u_corrected[..3].iter().fold(u_max, |m, v| m.max(v.abs()));
        if back.is_none() && sim.plant().tool_position().z <= 0.369 {
            back = Some(k + 1);
        }
    }
    (sim.report(0.0), back, u_max)
}

#[test]
fn starting_outside_the_set_returns_inside_with_a_bounded_input() {
    // One step ignoring the torque limits asks for the deadbeat return in one tick (2.1e4
    // m/s²) and faults at tick 0.
    let (one, _, _) = from_outside(1, true);
    assert!(
        one.faults
            .iter()
            .any(|f| f.tick == 0 && f.message.contains("[limits] acceleration")),
        "{:?}",
        one.faults
    );
    // Ten ticks: measured back inside after 31 ticks (15.5 ms) with |u| ≤ 389 m/s², the
    // violation never beyond the start's 5.35 mm.
    let (ten, back, u_max) = from_outside(10, false);
    eprintln!(
        "ten ticks: back after {back:?} ticks, |u| ≤ {u_max:.3e}\n{}",
        ten.headline()
    );
    assert!(ten.faults.is_empty(), "{:?}", ten.faults);
    assert!(back.is_some_and(|k| k <= 93), "back inside after {back:?} ticks");
    assert!(u_max <= 1200.0, "|u| up to {u_max} m/s²");
    assert!(ten.max_violation_m <= 5.36e-3, "{}", ten.headline());
}

#[test]
fn a_jerk_limit_in_the_supervisor_bounds_the_commands_rate_and_the_panda_keeps_its_rows() {
    let path = format!("{}/../../scenes/panda_workspace.toml", env!("CARGO_MANIFEST_DIR"));
    let run = |jerk: Option<f64>| {
        let sets: Vec<Override> = jerk
            .map(|j| format!("plugins.supervisor.config.jerk_limit={j}").parse().unwrap())
            .into_iter()
            .collect();
        let scene = Scene::load_with(&path, &sets).unwrap();
        let options = RunOptions {
            duration: Some(2.0),
            ..Default::default()
        };
        Simulation::new(&scene, &options).unwrap().run(|_, _| {})
    };
    let free = run(None);
    let limited = run(Some(5000.0));
    eprintln!(
        "jerk {:.3e} → {:.3e} rad/s³, torque rate {:.3e} → {:.3e} N·m/s\n{}",
        free.max_input_rate,
        limited.max_input_rate,
        free.max_torque_rate,
        limited.max_torque_rate,
        limited.headline()
    );
    // Over these 2 s: 2.1e4 rad/s³ without the limit, 5000 with it, every row held to 1.1e-8 m
    // and 5.4e-11 rad: braking is planned as a ramp (`ramp.rs`) on the row's held model, without
    // the curvature refinement of the tool's rows in joint space; over the whole 10 s scene
    // 3.7e-8 m and 2.9e-9 rad, no infeasible tick.
    assert!(free.max_input_rate > 1e4, "{}", free.max_input_rate);
    assert!(
        limited.max_input_rate <= 5000.0 * (1.0 + 1e-9),
        "{}",
        limited.max_input_rate
    );
    assert!(limited.faults.is_empty(), "{:?}", limited.faults);
    assert!(
        limited.max_violation_m <= 3.5e-8 && limited.max_violation_rad <= 2e-10,
        "{}",
        limited.headline()
    );
}

#[test]
fn under_libfrankas_jerk_and_torque_rate_limits_the_panda_keeps_its_rows_to_a_stated_cost() {
    // libfranka's 5000 rad/s³ and 1000 N·m/s, the torque rate set in the scene (the actuation
    // holds every torque to it) and inside the supervisor (bounds on u through the computed
    // torque's map, and the ramp at which rows plan braking).
    let path = format!("{}/../../scenes/panda_workspace.toml", env!("CARGO_MANIFEST_DIR"));
    let sets: Vec<Override> = [
        "plugins.supervisor.config.jerk_limit=5000",
        "torque_rate_limits=[1000.0, 1000.0, 1000.0, 1000.0, 1000.0, 1000.0, 1000.0]",
    ]
    .iter()
    .map(|s| s.parse().unwrap())
    .collect();
    let scene = Scene::load_with(&path, &sets).unwrap();
    let r = Simulation::new(&scene, &RunOptions::default()).unwrap().run(|_, _| {});
    eprintln!(
        "{}\njerk {:.3e} rad/s³, torque rate {:.3e} N·m/s, {} infeasible ticks",
        r.headline(),
        r.max_input_rate,
        r.max_torque_rate,
        r.infeasible_ticks
    );
    assert!(r.faults.is_empty(), "{:?}", r.faults);
    assert!(r.max_input_rate <= 5000.0 * (1.0 + 1e-9), "{}", r.max_input_rate);
    assert!(r.max_torque_rate <= 1000.0 * (1.0 + 1e-9), "{}", r.max_torque_rate);
    // Every command was delivered as asked: the actuation never had to hold a torque.
    assert_eq!(r.saturated_ticks, 0);
    // The cost, documented in docs/robustness.md: 6.4e-5 m past the box over 359 infeasible
    // ticks, the cone held (2.1e-9 rad), the joints up to 1.03× their URDF speed.
    assert!(r.max_violation_m <= 2e-4, "{}", r.headline());
    assert!(r.max_violation_rad <= 6e-9, "{}", r.headline());
    assert!(r.max_joint_speed_fraction <= 3.0, "{}", r.headline());
}

/// What [`ceiling_on_encoders`] measured: samples measured inside, the largest true row at the
/// next sample over ē_y for those inside and those outside, and the largest true row (m).
struct Bound {
    inside: usize,
    ratio_in: f64,
    ratio_out: f64,
    top: f64,
}

/// The ceiling z ≤ 0.40 m on the ViSHaRD3 read through 12-bit encoders (the velocity exact, so
/// that ē_v is the Jacobian's own error only), N = 10, 2 s; `margin` is the invariance plugin's
/// extra config (the sensing margin).
fn ceiling_on_encoders(name: &str, margin: &str) -> Bound {
    let supervisor = crate::common::plugin(
        "supervisor",
        "invar_plugin_invariance",
        &format!("mode = \"sampled\"\ndiscretization = \"semi_implicit_euler\"\nhorizon_ticks = 10\n{margin}"),
    );
    let ceiling = crate::common::plugin("constraint", "invar_plugin_test_faulty_constraint", "height = 0.40");
    let path = crate::common::scene(
        name,
        &format!(
            "[sensors]\nencoder_counts_per_rev = 4096.0\nvelocity = \"exact\"\n{}",
            crate::common::standard(&crate::common::pd(), &ceiling, &supervisor)
        ),
    );
    let scene = Scene::load(&path).unwrap();
    let options = RunOptions {
        duration: Some(2.0),
        ..Default::default()
    };
    let mut sim = Simulation::new(&scene, &options).unwrap();
    let dq = std::f64::consts::TAU / 4096.0;
    let mut b = Bound {
        inside: 0,
        ratio_in: f64::NEG_INFINITY,
        ratio_out: f64::NEG_INFINITY,
        top: f64::NEG_INFINITY,
    };
    for _ in 0..sim.total_ticks() {
        sim.step();
        let f = sim.frame();
        let row = f.rows[0];
        let phi = row.y[0] + row.y[1].max(0.0).powi(2) / (2.0 * -row.gamma);
        let e_y = 0.5 * dq * (0..3).map(|i| f.jacobian[2][i].abs()).sum::<f64>();
        let y_next = sim.plant().tool_position().z - 0.40;
        b.top = b.top.max(y_next);
        if phi <= 0.0 {
            b.inside += 1;
            b.ratio_in = b.ratio_in.max(y_next / e_y);
        } else {
            b.ratio_out = b.ratio_out.max(y_next / e_y);
        }
    }
    b
}

#[test]
fn at_every_sample_the_true_row_is_within_the_sensing_bound_of_the_measured_one() {
    // docs/robustness.md: while the measured state is inside, y(x_{k+1}) ≤ ē_y + dt·ē_v +
    // κ dt² ā_err, with ē_y = ½ δq Σᵢ |J₃ᵢ| to first order in δq.
    let b = ceiling_on_encoders("inequality", "");
    eprintln!(
        "{} of 4000 samples inside; max y(x_k+1)/ē_y: {:.3} inside, {:.3} outside; top {:.3e} m",
        b.inside, b.ratio_in, b.ratio_out, b.top
    );
    // Measured 0.38 inside (the bound holds with room: the joints' errors partly cancel) and
    // 0.39 outside, over 4000 ticks of which 1482 measured inside.
    assert!(b.inside > 500, "{} samples inside", b.inside);
    assert!(b.ratio_in <= 1.0, "the inequality fails inside: {}", b.ratio_in);
    assert!(b.ratio_out <= 1.2, "outside, the row went to {} ē_y", b.ratio_out);
    // Without a margin the true tool went 1.7e-4 m through; with m = ½ δq Σ|aᵀJ| in the
    // supervisor it stays below the ceiling on the true state, measured 2.65e-4 m below at its
    // closest: the workspace the margin gives up.
    assert!(b.top > 0.0, "without a margin the noise shows: {}", b.top);
    let held = ceiling_on_encoders("margin", "position_uncertainty = 7.67e-4");
    eprintln!("with the margin: top {:.3e} m", held.top);
    assert!(held.top <= 0.0, "with the margin the true row reached {} m", held.top);
    assert!(held.top >= -8e-4, "the margin gave up {} m", -held.top);
}
