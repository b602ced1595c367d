//! Shipped scenes run headless through the library API.

use invar_host::{RunOptions, run_scene};

fn scene(name: &str) -> String {
    format!("{}/../../scenes/{name}", env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn trajectory_scene_runs_on_the_real_plant() {
    let report = run_scene(
        scene("trajectory_supervision.toml"),
        &RunOptions {
            duration: Some(15.0),
            ..Default::default()
        },
    )
    .unwrap();
    eprintln!("{}", report.summary());
    assert_eq!(report.ticks, 30_000);
    assert!(report.faults.is_empty(), "{:?}", report.faults);
    // Documented: 1.628e-9 m (README); within 3×.
    assert!(
        report.max_violation_m <= 5e-9,
        "max violation {}",
        report.max_violation_m
    );
    assert!(
        report.max_active_constraints >= 2,
        "the reference drives the tool into an edge"
    );
}

#[test]
fn runs_are_deterministic() {
    let a = run_scene(
        scene("trajectory_supervision.toml"),
        &RunOptions {
            duration: Some(3.0),
            ..Default::default()
        },
    )
    .unwrap();
    let b = run_scene(
        scene("trajectory_supervision.toml"),
        &RunOptions {
            duration: Some(3.0),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(crate::common::without_timing(&a), crate::common::without_timing(&b));
}

#[test]
fn haptic_scene_renders_the_floor_rigidly_in_reference_coordinates() {
    let r = run_scene(scene("haptic_rendering.toml"), &RunOptions::default()).unwrap();
    eprintln!("{}", r.summary());
    assert!(r.faults.is_empty(), "{:?}", r.faults);
    let floor = r.constraints.iter().find(|c| c.name.ends_with("cosine_floor")).unwrap();
    // The supervised reference x_d never enters the floor (the host integrates it exactly as the
    // sampled supervisor predicts).
    // Documented (README): y₆ 2.2e-11 m on x_d, 5.4e-4 m on the tool; within 3×.
    let y_ref = floor.max_y_reference.unwrap();
    assert!(y_ref <= 7e-11, "y6 in reference coordinates {y_ref}");
    assert!(floor.max_y <= 1.6e-3, "y6 on the tool {}", floor.max_y);
    assert!(
        floor.active_ticks > 10_000,
        "the hand presses on the floor most of the run"
    );
    // The corner: three constraints at once.
    assert_eq!(r.max_active_constraints, 3);
    // Passivity: the corrective input dissipates on balance.
    // Documented: net −5.2e-2 J, positive part 1.1e-7 J; within 3×.
    let w = r.corrective_work.unwrap();
    assert!(w.net_j < -1.7e-2, "net corrective work {} J", w.net_j);
    assert!(w.positive_j < 3.7e-7, "positive corrective work {} J", w.positive_j);
}

/// A shipped scene with text replaced and `extra` appended, written to a temp file (the robot
/// path made absolute).
fn variant(name: &str, replace: &[(&str, &str)], extra: &str) -> String {
    let mut text = std::fs::read_to_string(scene(name)).unwrap();
    for (from, to) in replace {
        assert!(text.contains(from), "{name} has no `{from}`");
        text = text.replace(from, to);
    }
    let robots = format!("{}/../../robots", env!("CARGO_MANIFEST_DIR"));
    let text = text.replace("../robots", &robots) + extra;
    let path = crate::common::scratch_dir().join(format!("{}-{}.toml", name.trim_end_matches(".toml"), text.len()));
    std::fs::write(&path, text).unwrap();
    path.to_string_lossy().into_owned()
}

#[test]
fn passthrough_reference_really_leaves_the_sector() {
    let r = run_scene(scene("trajectory_passthrough.toml"), &RunOptions::default()).unwrap();
    // Documented: 6.0e-2 m; within 3× either way.
    assert!(
        (2e-2..=0.18).contains(&r.max_violation_m),
        "the unsupervised run should violate by about 6 cm, got {}",
        r.max_violation_m
    );
    // At least three rows are violated (three separate phases through different walls).
    assert!(
        r.constraints.iter().filter(|c| c.max_y > 0.01).count() >= 3,
        "{:?}",
        r.constraints
    );
}

#[test]
fn paper_mode_violates_by_the_papers_order() {
    let path = variant(
        "trajectory_supervision.toml",
        &[("mode = \"sampled\"", "mode = \"paper\"")],
        "",
    );
    let r = run_scene(&path, &RunOptions::default()).unwrap();
    // Documented: 8.7e-4 m (the paper's hardware: 4e-4 m); within 3× either way.
    assert!(
        (2.9e-4..=2.6e-3).contains(&r.max_violation_m),
        "paper mode: {}",
        r.max_violation_m
    );
}

#[test]
fn supervised_run_equals_the_passthrough_run_until_the_first_activation() {
    use invar_host::{Scene, Simulation};
    let sup = Scene::load(scene("trajectory_supervision.toml")).unwrap();
    let pass = Scene::load(scene("trajectory_passthrough.toml")).unwrap();
    let mut a = Simulation::new(&sup, &RunOptions::default()).unwrap();
    let mut b = Simulation::new(&pass, &RunOptions::default()).unwrap();
    let mut ticks = 0;
    loop {
        a.step();
        b.step();
        if a.frame().supervisor.binding != 0 || a.frame().u_corrected != a.frame().u_nominal {
            break;
        }
        assert_eq!(
            a.plant().q(),
            b.plant().q(),
            "diverged at tick {ticks} before any activation"
        );
        assert_eq!(a.plant().qd(), b.plant().qd());
        ticks += 1;
    }
    assert!(
        ticks > 500,
        "the first activation comes after the reference nears a wall, at tick {ticks}"
    );
}

#[test]
fn model_error_scenes_keep_their_documented_figures() {
    // Documented (README): trajectory 1.3e-5 m on the true state (encoder readings, filtered
    // velocity); within 3×.
    let r = run_scene(scene("trajectory_model_error.toml"), &RunOptions::default()).unwrap();
    assert!(r.faults.is_empty(), "{:?}", r.faults);
    assert!(
        r.fidelity.idealised,
        "one plant step per tick and no delay are idealisations"
    );
    assert!(
        r.max_violation_m <= 4.2e-5 && r.max_violation_m > 1.3e-5 / 3.0,
        "trajectory_model_error: {} m",
        r.max_violation_m
    );
    // Haptic: the model believes the arm 10 % heavier, so the tool floats above the floor
    // (documented: 7.4e-4 m above it) while x_d rests on it (2.5e-11 m); within 3× both.
    let r = run_scene(scene("haptic_model_error.toml"), &RunOptions::default()).unwrap();
    assert!(r.faults.is_empty(), "{:?}", r.faults);
    let floor = r.constraints.iter().find(|c| c.name.ends_with("cosine_floor")).unwrap();
    let on_xd = floor.max_y_reference.unwrap();
    assert!(on_xd <= 7.5e-11, "y6 on x_d {on_xd}");
    assert!(
        floor.max_y < -7.4e-4 / 3.0 && floor.max_y > -7.4e-4 * 3.0,
        "the tool hovers above the floor: y6 on the tool {}",
        floor.max_y
    );
    let w = r.corrective_work.unwrap();
    assert!(w.net_j <= 0.0 && w.positive_j < 4.5e-7, "corrective work {w:?}");
}

#[test]
fn realistic_trajectory_scene_meets_its_target_on_the_true_state() {
    let r = run_scene(scene("trajectory_realistic.toml"), &RunOptions::default()).unwrap();
    eprintln!("{}", r.summary());
    assert!(r.faults.is_empty(), "{:?}", r.faults);
    assert!(!r.fidelity.idealised, "{}", r.fidelity.label());
    // Target ≤ 1e-4 m (the paper's hardware: 4e-4 m); documented 3.4e-5 m, within 3×.
    assert!(
        r.max_violation_m <= 1e-4 && r.max_violation_m > 3.4e-5 / 3.0,
        "max violation {} m",
        r.max_violation_m
    );
    let between = r
        .max_violation_between_samples_m
        .expect("substeps measure between samples");
    assert!(between > 0.0, "{between}");
    assert!(r.max_active_constraints >= 2);
    assert!(r.sensed_rows.is_empty() && r.unmeasured.is_empty(), "{}", r.headline());
    // The 8.5 N·m limits are inside the supervisor: nothing saturates (1640 ticks with a
    // supervisor that ignores them); where the rows cannot all hold within the limits the tick
    // is infeasible instead, documented 994, within 3×.
    assert_eq!(r.saturated_ticks, 0, "{}", r.headline());
    assert!(
        r.infeasible_ticks > 994 / 3 && r.infeasible_ticks < 994 * 3,
        "{} infeasible ticks",
        r.infeasible_ticks
    );
}

#[test]
fn without_the_delay_prediction_the_realistic_scene_overshoots_more() {
    // Documented: 5.9e-5 m without `predict_delay` (3.4e-5 m with it); within 3×.
    let path = variant(
        "trajectory_realistic.toml",
        &[("predict_delay = true", "predict_delay = false")],
        "",
    );
    let r = run_scene(&path, &RunOptions::default()).unwrap();
    assert!(r.faults.is_empty(), "{:?}", r.faults);
    assert!(
        r.max_violation_m > 5.9e-5 / 3.0 && r.max_violation_m < 5.9e-5 * 3.0,
        "{}",
        r.max_violation_m
    );
}

#[test]
fn an_isolated_set_is_measured_on_the_true_state_as_in_process() {
    // The sector in a worker process: its `evaluate` goes over the worker protocol, so its
    // rows are measured on the plant's true state after every plant step, as in process
    // (before, the isolated figure was the tick's sensed rows: 4.692e-5 m against 3.206e-5 m).
    let run = |set: &[&str]| {
        let overrides: Vec<invar_host::Override> = set.iter().map(|s| s.parse().unwrap()).collect();
        let scene = invar_host::Scene::load_with(scene("trajectory_realistic.toml"), &overrides).unwrap();
        let opts = RunOptions {
            duration: Some(5.0),
            ..Default::default()
        };
        invar_host::Simulation::new(&scene, &opts).unwrap().run(|_, _| {})
    };
    let local = run(&[]);
    let isolated = run(&["plugins.sector.isolation=process"]);
    assert!(isolated.faults.is_empty(), "{:?}", isolated.faults);
    assert!(
        local.max_violation_m > 1e-6,
        "IC1 is inside the first 5 s: {}",
        local.max_violation_m
    );
    assert!(isolated.sensed_rows.is_empty(), "{:?}", isolated.sensed_rows);
    for (a, b) in local.constraints.iter().zip(&isolated.constraints) {
        assert_eq!(b.measured_on, "true state", "{}", b.name);
        // The same computation on the same state: equal, not only within 10 %.
        assert_eq!(a.max_y, b.max_y, "{}", a.name);
    }
    assert_eq!(local.max_violation_m, isolated.max_violation_m);
}

#[test]
fn realistic_haptic_scene_meets_its_targets_on_the_true_state() {
    let r = run_scene(scene("haptic_realistic.toml"), &RunOptions::default()).unwrap();
    eprintln!("{}", r.summary());
    assert!(r.faults.is_empty(), "{:?}", r.faults);
    assert!(!r.fidelity.idealised, "{}", r.fidelity.label());
    // Target: y₆ on x_d ≤ 2.5e-5 m (the paper's chattering); documented 1.0e-7 m (between
    // samples: x_d at the samples stays within 1e-10 m), within 3×. The hand pushes on the
    // true state at every plant step and the F/T sensor lags (500 Hz) and sees a 0.2 kg
    // handle: before that, 2.1e-7 m.
    let floor = r.constraints.iter().find(|c| c.name.ends_with("cosine_floor")).unwrap();
    let on_xd = floor.max_y_reference.unwrap();
    assert!(
        on_xd <= 3.0e-7 && on_xd > 1.0e-7 / 3.0,
        "y6 on x_d {on_xd} (target 2.5e-5)"
    );
    // The heavier arm sags into the floor: documented 3.8e-3 m on the tool, within 3×.
    assert!(
        floor.max_y > 3.8e-3 / 3.0 && floor.max_y < 3.8e-3 * 3.0,
        "y6 on the tool {}",
        floor.max_y
    );
    // The inner loop's error: documented 3.5e-3 m RMS (the paper's hardware: ≈ 2e-3 m); within 3×.
    let inner = r.inner_loop_rmse_m.unwrap();
    assert!(inner > 3.5e-3 / 3.0 && inner < 3.5e-3 * 3.0, "inner loop {inner}");
    // Net dissipative: documented net −5.0e-2 J, positive part 1.4e-7 J; within 3×.
    let w = r.corrective_work.unwrap();
    assert!(w.net_j < -1.7e-2 && w.positive_j < 4.3e-7, "corrective work {w:?}");
    assert_eq!(r.max_active_constraints, 3);
}

#[test]
fn the_hand_pushes_on_the_true_state_at_every_plant_step() {
    // With 10 plant steps per tick the hand's force is recomputed before each (on the plant's
    // true state), so the force the plant holds at the end of a tick (the last step's) differs
    // from the tick's first one (the frame's `operator_force`) while the hand and the arm move;
    // a force computed once per tick on the sensed state would be the same all tick.
    let scene = invar_host::Scene::load(scene("haptic_realistic.toml")).unwrap();
    let opts = RunOptions {
        duration: Some(0.5),
        ..Default::default()
    };
    let mut sim = invar_host::Simulation::new(&scene, &opts).unwrap();
    let mut differing = 0;
    let mut largest: f64 = 0.0;
    for _ in 0..sim.total_ticks() {
        sim.step();
        let first = sim.frame().operator_force;
        let last = sim.plant().tool_force();
        let d = (0..3).map(|k| (last[k] - first[k]).abs()).fold(0.0, f64::max);
        differing += (d > 0.0) as u32;
        largest = largest.max(d);
    }
    let r = sim.report(0.0);
    assert!(r.faults.is_empty(), "{:?}", r.faults);
    assert!(
        differing > 100 && largest > 1e-6,
        "{differing} ticks differ, by up to {largest} N"
    );
    assert!(
        r.fidelity
            .modelled
            .iter()
            .any(|m| m == "operator force on the true state at every plant step"),
        "{}",
        r.fidelity.label()
    );
}

#[test]
fn substeps_show_the_continuous_time_rule_overshooting_between_samples() {
    // The exact (continuous-time) rule, the plant stepped 10 times per tick: the worst violation
    // lies between two samples. Documented (README): 5.9e-5 m; within 3×.
    let path = variant(
        "trajectory_supervision.toml",
        &[
            ("mode = \"sampled\"", "mode = \"exact\""),
            ("[plant]\n", "[plant]\nsubsteps = 10\n"),
        ],
        "",
    );
    let r = run_scene(&path, &RunOptions::default()).unwrap();
    let between = r.max_violation_between_samples_m.unwrap();
    assert!(
        between > r.max_violation_at_samples_m,
        "between samples {between} m, at samples {} m",
        r.max_violation_at_samples_m
    );
    assert!(
        between <= 1.8e-4 && between > 2e-5,
        "exact mode between samples {between} m"
    );
    // The sampled rule no longer copies the plant's integrator: documented 4.9e-6 m (1.6e-9 m
    // with one plant step per tick); within 3×.
    let path = variant(
        "trajectory_supervision.toml",
        &[("[plant]\n", "[plant]\nsubsteps = 10\n")],
        "",
    );
    let r = run_scene(&path, &RunOptions::default()).unwrap();
    assert!(
        r.max_violation_m <= 1.5e-5 && r.max_violation_m > 1.6e-6,
        "sampled with substeps: {} m",
        r.max_violation_m
    );
}

#[test]
fn cbf_baseline_and_joint_limits_run_on_the_trajectory_scene() {
    let path = variant(
        "trajectory_supervision.toml",
        &[
            ("invar_plugin_invariance", "invar_plugin_cbf_qp"),
            ("mode = \"sampled\"", "alpha = [20.0, 20.0, 20.0]"),
            ("discretization = \"semi_implicit_euler\"", ""),
        ],
        "\n[[plugins]]\nkind = \"constraint\"\npath = \"invar_plugin_joint_limits\"\n[plugins.config]\ngamma = -20.0\nmargin = 0.05\n",
    );
    let r = run_scene(&path, &RunOptions::default()).unwrap();
    assert!(r.faults.is_empty(), "{:?}", r.faults);
    assert_eq!(r.constraints.len(), 6 + 12, "sector rows and 4 rows per joint");
    assert!(r.constraints.iter().any(|c| c.name.contains("joint-limits/q1_upper")));
    // The joint-limit rows must not change the CBF filter's figure on the sector (documented for
    // trajectory_cbf: 2.1e-7 m; here 2.1e-7 m too); within 3×.
    assert!(r.max_violation_m <= 6.3e-7, "cbf-qp violation {}", r.max_violation_m);
    assert!(
        r.plugins
            .iter()
            .any(|p| p.name == "supervisor" && p.path.contains("cbf_qp"))
    );
}

/// Projection onto the trajectory scene's sector (x1, x2 ≥ 0.05; 0.30 ≤ z ≤ 0.60;
/// 0.30 ≤ r ≤ 0.52) by alternating projections onto its walls.
fn project_on_sector(p: [f64; 3]) -> [f64; 3] {
    let mut q = p;
    q[2] = q[2].clamp(0.30, 0.60);
    for _ in 0..50 {
        let r = (q[0] * q[0] + q[1] * q[1]).sqrt();
        let s = r.clamp(0.30, 0.52) / r;
        q[0] *= s;
        q[1] *= s;
        q[0] = q[0].max(0.05);
        q[1] = q[1].max(0.05);
    }
    q
}

#[test]
fn on_the_boundary_the_tool_follows_the_projected_reference() {
    use invar_host::{Scene, Simulation};
    let scene = Scene::load(scene("trajectory_supervision.toml")).unwrap();
    let mut sim = Simulation::new(&scene, &RunOptions::default()).unwrap();
    let (mut tool, mut reference) = (Vec::new(), Vec::new());
    for _ in 0..sim.total_ticks() {
        sim.step();
        tool.push(sim.frame().tool_position);
        let r = sim.frame().reference_position;
        reference.push([r[0], r[1], r[2]]);
    }
    let dist =
        |a: [f64; 3], b: [f64; 3]| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
    let outside: Vec<bool> = reference
        .iter()
        .map(|r| dist(*r, project_on_sector(*r)) > 0.005)
        .collect();
    // Ticks well inside an excursion: the reference has been outside for 0.5 s (transient over)
    // and stays outside for another 0.3 s (not the re-entry, where the paper also sees a
    // tracking error).
    let (before, after) = (1000, 600);
    // Worst distance on plane walls only, and on the curved (radius) walls.
    let (mut planes, mut curved): (f64, f64) = (0.0, 0.0);
    let mut checked = 0;
    for k in before..outside.len() - after {
        if outside[k - before..k + after].iter().all(|&o| o) {
            let p = project_on_sector(reference[k]);
            let r = (p[0] * p[0] + p[1] * p[1]).sqrt();
            let d = dist(tool[k], p);
            if (r - 0.30).abs() < 1e-9 || (r - 0.52).abs() < 1e-9 {
                curved = curved.max(d);
            } else {
                planes = planes.max(d);
            }
            checked += 1;
        }
    }
    eprintln!(
        "{checked} ticks on the boundary; distance from the projected reference: planes {planes:.3e} m, radii {curved:.3e} m"
    );
    assert!(checked > 2000, "the excursions are long enough to test");
    // Documented (docs/paper.md): 6e-6 m on the planes, 6e-4 m on the radii; within 3×.
    assert!(planes <= 1.8e-5, "tool {planes} m from the projection on a plane wall");
    // On the radius walls the PD's velocity feed-forward is the reference's own tangential
    // velocity, not the projection's (ω·r_ref instead of ω·r_wall), so the tool lags along the
    // wall by an amount that grows with the excursion's depth: 2.5e-3 m for a reference 9 cm
    // inside the inner radius, 6e-4 m for the shipped 3.8 cm.
    assert!(curved <= 1.8e-3, "tool {curved} m from the projection on a radius wall");
}

#[test]
fn realtime_runs_are_paced_to_the_wall_clock() {
    let r = run_scene(
        scene("trajectory_supervision.toml"),
        &RunOptions {
            duration: Some(0.25),
            realtime: true,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(r.ticks, 500);
    assert!(r.wall_time_s >= 0.24, "a paced 0.25 s run took {} s", r.wall_time_s);
    assert!(r.realtime_factor <= 1.05, "realtime factor {}", r.realtime_factor);
    let rt = r.realtime.expect("pacing statistics");
    // Every tick's lateness was recorded: a sleep always wakes a little late.
    assert!(
        rt.jitter_us.p50 > 0.0 && rt.jitter_us.p99 >= rt.jitter_us.p50 && rt.jitter_us.max >= rt.jitter_us.p99,
        "jitter {:?}",
        rt.jitter_us
    );
    // Unpaced runs report no pacing.
    let r = run_scene(
        scene("trajectory_supervision.toml"),
        &RunOptions {
            duration: Some(0.05),
            ..Default::default()
        },
    )
    .unwrap();
    assert!(r.realtime.is_none());
}

#[test]
fn the_trajectory_variants_run_the_same_reference() {
    use invar_host::Scene;
    let reference = |name: &str| {
        let s = Scene::load(scene(name)).unwrap();
        let entry = s
            .file
            .plugins
            .iter()
            .find(|p| p.path.get_ref() == "invar_plugin_spline")
            .unwrap_or_else(|| panic!("{name} has a spline reference"));
        entry.config.as_ref().unwrap().get_ref().clone()
    };
    let shipped = reference("trajectory_supervision.toml");
    for name in [
        "trajectory_passthrough.toml",
        "trajectory_model_error.toml",
        "trajectory_cbf.toml",
    ] {
        assert_eq!(reference(name), shipped, "{name} compares against another reference");
    }
}

#[test]
fn cbf_and_exact_modes_keep_their_documented_figures() {
    // Documented (README): trajectory_cbf 2.1e-7 m, `mode = "exact"` 3.1e-5 m; within 3×.
    let cbf = run_scene(scene("trajectory_cbf.toml"), &RunOptions::default()).unwrap();
    assert!(cbf.faults.is_empty(), "{:?}", cbf.faults);
    assert!(cbf.max_violation_m <= 6.3e-7, "cbf {}", cbf.max_violation_m);
    let path = variant(
        "trajectory_supervision.toml",
        &[("mode = \"sampled\"", "mode = \"exact\"")],
        "",
    );
    let exact = run_scene(&path, &RunOptions::default()).unwrap();
    assert!(exact.max_violation_m <= 9.3e-5, "exact {}", exact.max_violation_m);
    assert!(
        exact.max_violation_m > 1e-6,
        "exact mode overshoots between samples: {}",
        exact.max_violation_m
    );
}

#[test]
fn the_label_compares_the_plant_s_damping_with_the_model_s() {
    let label = |sets: &[&str]| {
        let overrides: Vec<invar_host::Override> = sets.iter().map(|s| s.parse().unwrap()).collect();
        let scene = invar_host::Scene::load_with(scene("trajectory_supervision.toml"), &overrides).unwrap();
        let sim = invar_host::Simulation::new(&scene, &RunOptions::default()).unwrap();
        sim.fidelity().label()
    };
    // The ViSHaRD3's URDF damps every joint by 0.05 N·m·s/rad; the model takes it × damping_scale.
    for same in [
        &["plant.damping=[0.0, 0.0, 0.0]", "model.damping_scale=0.0"][..],
        &["plant.damping=[0.05, 0.05, 0.05]"][..],
        &[][..],
    ] {
        let l = label(same);
        assert!(l.contains("exact model") && !l.contains("damping"), "{same:?}: {l}");
    }
    let l = label(&["plant.damping=[0.2, 0.05, 0.05]"]);
    assert!(
        l.contains("plant damping differs from the model's (by up to 0.15"),
        "{l}"
    );
    let l = label(&["model.damping_scale=2.0"]);
    assert!(l.contains("model damping ×2") && !l.contains("exact model"), "{l}");
}
