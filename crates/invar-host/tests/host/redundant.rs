//! `supervised = "joints"` on redundant arms written for the tests (`common::arm_urdf`, 6 and 7
//! revolute joints): workspace rows on the tool (cylinder sector, through the Jacobian), every
//! joint's position and velocity limits, and an orientation row (`tool-cone`) together, while
//! the nominal controller commands outside on purpose; and the null-space posture over a
//! 30 s run. Idealised: exact model, no delay, rows at the ticks on the sensed (= true) state.

use crate::common::{arm_urdf, plugin, scratch_dir};
use invar_host::{RunOptions, Scene, Simulation};

const Q0: [f64; 7] = [0.7, 0.5, 1.0, 0.0, 0.8, 0.0, 0.3];

fn header(n: usize, duration: f64) -> String {
    let q0: Vec<String> = Q0[..n].iter().map(|v| v.to_string()).collect();
    format!(
        "robot = \"{}\"\ndt = 0.0005\nduration = {duration}\ninitial_q = [{}]\n[control]\nsupervised = \"joints\"\n",
        arm_urdf(n).display(),
        q0.join(", ")
    )
}

fn spline(points: &[(f64, [f64; 3])]) -> String {
    let w: Vec<String> = points
        .iter()
        .map(|(t, p)| format!("[{t}, {}, {}, {}]", p[0], p[1], p[2]))
        .collect();
    plugin(
        "reference",
        "invar_plugin_spline",
        &format!("waypoints = [{}]", w.join(", ")),
    )
}

fn build(name: &str, text: &str) -> Simulation {
    let path = scratch_dir().join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    let scene = Scene::load(&path).unwrap();
    Simulation::new(&scene, &RunOptions::default()).unwrap()
}

/// The tool's position and z axis at Q0 (one tick of an idle scene).
fn initial_tool(n: usize) -> ([f64; 3], [f64; 3]) {
    let text = format!(
        "{}{}{}{}",
        header(n, 0.001),
        spline(&[(0.0, [0.3, 0.3, 0.3]), (1.0, [0.3, 0.3, 0.3])]),
        plugin("nominal", "invar_plugin_operational_space", "kp = 100.0"),
        plugin("supervisor", "invar_plugin_passthrough", "")
    );
    let mut sim = build(&format!("idle{n}"), &text);
    sim.step();
    let f = sim.frame();
    let r = f.tool_rotation;
    (f.tool_position, [r[0][2], r[1][2], r[2][2]])
}

fn posture(n: usize, offset: &[f64]) -> String {
    let p: Vec<String> = (0..n)
        .map(|k| (Q0[k] + offset.get(k).copied().unwrap_or(0.0)).to_string())
        .collect();
    format!("posture = [{}]", p.join(", "))
}

/// The 6-joint arm with the workspace sector, every joint-limit row and the tool cone, its
/// nominal commanding outside on purpose; `extra` goes into the scene's top level.
fn arm6_rows(extra: &str) -> String {
    let n = 6;
    let (p0, z0) = initial_tool(n);
    let r0 = p0[0].hypot(p0[1]);
    let up = [p0[0], p0[1], p0[2] + 0.12];
    let out = [p0[0] * 1.25, p0[1] * 1.25, p0[2] - 0.05];
    let text = format!(
        "{}{}{}{}{}{}{}",
        header(n, 5.0).replacen("[control]", &format!("{extra}[control]"), 1),
        spline(&[(0.0, p0), (1.5, up), (3.0, p0), (4.0, out), (5.0, p0)]),
        // The posture twists the wrist out of the cone and rolls the last joint past its
        // limit: the null-space term pushes on both.
        plugin(
            "nominal",
            "invar_plugin_operational_space",
            &format!(
                "kp = 200.0\n{}\nposture_kp = 25.0",
                posture(n, &[0.0, 0.0, 0.0, 0.9, 0.9, 3.0])
            )
        ),
        plugin(
            "constraint",
            "invar_plugin_cylinder_sector",
            &format!(
                "x1_min = 0.01\nx2_min = 0.01\nz_min = {}\nz_max = {}\nr_min = 0.05\nr_max = {}\ngamma = [-20.0, -20.0, -20.0, -20.0, -20.0, -20.0]",
                p0[2] - 0.3,
                p0[2] + 0.06,
                r0 + 0.08
            )
        ),
        plugin(
            "constraint",
            "invar_plugin_joint_limits",
            "gamma = -20.0\nmargin = 0.05"
        ),
        plugin(
            "constraint",
            "invar_plugin_tool_cone",
            &format!(
                "axis = [0.0, 0.0, 1.0]\ndirection = [{}, {}, {}]\nangle = 0.35\ngamma = -20.0",
                z0[0], z0[1], z0[2]
            )
        ),
        plugin(
            "supervisor",
            "invar_plugin_invariance",
            "mode = \"sampled\"\ndiscretization = \"semi_implicit_euler\""
        )
    );
    text
}

#[test]
fn workspace_joint_limit_and_orientation_rows_hold_together_on_a_6_dof_arm() {
    let n = 6;
    let sim = build("arm6-rows", &arm6_rows(""));
    let report = sim.run(|_, _| {});
    assert!(!report.faulted, "{:?}", report.faults);
    assert_eq!(report.constraints.len(), 6 + 4 * n + 1);
    // Positions (m) and angles (rad) within 1e-6; joint velocities (rad/s) within 2e-5: the
    // velocity rows are not predicted beyond q̇⁺ = q̇ + dt u, and the plant's multibody
    // integration differs from that by 5.8e-6 rad/s here.
    for c in &report.constraints {
        let bound = if c.name.contains("_velocity_") { 2e-5 } else { 1e-6 };
        assert!(c.max_y <= bound, "{}: {:e}", c.name, c.max_y);
    }
    // The threshold is 1e-6 on every row (above); the measured figures, 2.8e-10 m and
    // 2.0e-9 rad, are asserted within about 3×.
    assert!(report.max_violation_m <= 1e-9, "{:e} m", report.max_violation_m);
    assert!(report.max_violation_rad <= 6e-9, "{:e} rad", report.max_violation_rad);
    let active = |prefix: &str| -> u64 {
        report
            .constraints
            .iter()
            .filter(|c| c.name.starts_with(prefix))
            .map(|c| c.active_ticks)
            .sum()
    };
    // The commands go outside on purpose: the workspace and the cone both bind.
    assert!(
        active("cylinder-sector/") > 500,
        "sector active {} ticks",
        active("cylinder-sector/")
    );
    assert!(active("tool-cone/") > 500, "cone active {} ticks", active("tool-cone/"));
    assert!(
        active("joint-limits/q5_upper") > 500,
        "q5 limit active {} ticks",
        active("joint-limits/q5_upper")
    );
    assert_eq!(report.infeasible_ticks, 0);
    // The figure assumes q̈ = u holds: computed torque never saturates here (with 80 N·m see
    // the next test).
    assert_eq!(report.saturated_ticks, 0);
    eprintln!(
        "arm6: max violation {:.3e} m, {:.3e} rad; sector {} ticks, cone {} ticks active, saturated {}",
        report.max_violation_m,
        report.max_violation_rad,
        active("cylinder-sector/"),
        active("tool-cone/"),
        report.saturated_ticks
    );
}

/// With efforts of 80 N·m the computed torque would saturate (25 ticks, and then the outer
/// radius reached 1.9e-6 m, the cone 9.8e-5 rad, with a supervisor that ignores the limits):
/// the supervisor keeps u within the torque limits instead, so nothing saturates and the rows
/// stay at the idealised figures.
#[test]
fn with_torque_limits_inside_the_supervisor_nothing_saturates_and_the_rows_hold() {
    let sim = build(
        "arm6-rows-80",
        &arm6_rows("torque_limits = [80.0, 80.0, 80.0, 80.0, 80.0, 80.0]\n"),
    );
    let report = sim.run(|_, _| {});
    assert!(!report.faulted, "{:?}", report.faults);
    assert_eq!(report.saturated_ticks, 0);
    eprintln!(
        "arm6 at 80 N·m: {:.3e} m, {:.3e} rad, {} infeasible ticks",
        report.max_violation_m, report.max_violation_rad, report.infeasible_ticks
    );
    assert!(report.max_violation_m <= 1e-9, "{:e} m", report.max_violation_m);
    assert!(report.max_violation_rad <= 6e-9, "{:e} rad", report.max_violation_rad);
    // The same with a supervisor that ignores them: the actuation saturates.
    let text = arm6_rows("torque_limits = [80.0, 80.0, 80.0, 80.0, 80.0, 80.0]\n").replace(
        "discretization = \"semi_implicit_euler\"",
        "discretization = \"semi_implicit_euler\"\nactuator_limits = false",
    );
    let ignoring = build("arm6-rows-80-ignoring", &text).run(|_, _| {});
    assert!(
        ignoring.saturated_ticks > 5,
        "{} saturated ticks",
        ignoring.saturated_ticks
    );
}

#[test]
fn the_null_space_posture_stays_put_over_ten_closed_loops_on_a_7_dof_arm() {
    let n = 7;
    let (p0, _) = initial_tool(n);
    // A closed 3 s loop, ten times: 30 s.
    let mut points = Vec::new();
    for k in 0..10 {
        let t = 3.0 * k as f64;
        points.push((t, p0));
        points.push((t + 1.0, [p0[0] + 0.08, p0[1], p0[2] + 0.05]));
        points.push((t + 2.0, [p0[0], p0[1] + 0.08, p0[2] - 0.05]));
    }
    points.push((30.0, p0));
    let text = format!(
        "{}{}{}{}",
        header(n, 30.0),
        spline(&points),
        plugin(
            "nominal",
            "invar_plugin_operational_space",
            &format!("kp = 200.0\n{}\nposture_kp = 25.0", posture(n, &[]))
        ),
        plugin("supervisor", "invar_plugin_passthrough", "")
    );
    let mut sim = build("arm7-loops", &text);
    let mut at_loop_start = Vec::new();
    let per_loop = (3.0 / sim.dt()).round() as u64;
    for k in 0..sim.total_ticks() {
        if k % per_loop == 0 {
            let q = sim.plant().q();
            let e: f64 = (0..n).map(|j| (q[j] - Q0[j]).powi(2)).sum::<f64>().sqrt();
            at_loop_start.push(e);
        }
        sim.step();
    }
    let report = sim.report(0.0);
    let worst = at_loop_start.iter().copied().fold(0.0, f64::max);
    let drift = at_loop_start.last().unwrap() - at_loop_start[1];
    eprintln!(
        "arm7: posture error at each loop start {:?}; drift {drift:.3e}; tracking rmse {:?}",
        at_loop_start.iter().map(|e| format!("{e:.2e}")).collect::<Vec<_>>(),
        report.tracking_rmse_m
    );
    // Measured: 9.1e-4 rad at worst, a drift of 1.2e-5 rad over nine loops, tracking 1.6e-5 m
    // RMS; asserted within about 3×.
    assert!(worst <= 3e-3, "posture error {worst} rad");
    assert!(drift.abs() <= 4e-5, "posture drift over 9 loops {drift} rad");
    assert!(report.tracking_rmse_m.unwrap() <= 5e-5, "{:?}", report.tracking_rmse_m);
}
