//! Whole-arm collision avoidance on the Panda (`scenes/panda_obstacles.toml`): the distance
//! between every supervised link and every obstacle, measured by the host on the plant's true
//! poses after every plant step (independently of the plugin's rows, which are on the model),
//! stays at or above d_safe − 6e-7 m (documented: 2.0e-7 m below), against a fixed box and a ball moving at 0.5 m/s; the
//! unsupervised companion drives into the box (rapier's contacts). The rows' ẏ and ÿ agree
//! with finite differences of their y along the run. Bad obstacle configs are located errors.

use invar_host::{RunOptions, Scene, Simulation, run_scene};

pub(crate) fn shipped(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../scenes/{name}.toml"))
}

/// d_safe and the supervised links of the shipped scene's collision set.
const D_SAFE: f64 = 0.03;
const LINKS: [&str; 8] = [
    "panda_link3",
    "panda_link4",
    "panda_link5",
    "panda_link6",
    "panda_link7",
    "panda_hand",
    "panda_leftfinger",
    "panda_rightfinger",
];

#[test]
fn every_supervised_pair_keeps_its_distance_on_the_true_poses_and_the_passthrough_collides() {
    let r = run_scene(shipped("panda_obstacles"), &RunOptions::default()).unwrap();
    assert!(!r.faulted, "{:?}", r.faults);
    let supervised: Vec<_> = r
        .clearance
        .iter()
        .filter(|c| LINKS.contains(&c.link.as_str()))
        .collect();
    // The hand's body (hand and fingers) is reported under its first link with shapes.
    assert_eq!(supervised.len(), 5 * 3, "{:?}", r.clearance);
    let closest = supervised
        .iter()
        .min_by(|a, b| a.min_distance_m.total_cmp(&b.min_distance_m))
        .unwrap();
    // Documented: 2.0e-7 m below d_safe at the closest; within 3×.
    assert!(closest.min_distance_m >= D_SAFE - 6e-7, "{closest:?}");
    // The rows bound: both the box and the moving ball come within 1 mm of d_safe.
    for obstacle in ["box", "ball"] {
        let m = supervised
            .iter()
            .filter(|c| c.obstacle == obstacle)
            .map(|c| c.min_distance_m)
            .fold(f64::INFINITY, f64::min);
        assert!(m < D_SAFE + 1e-3, "{obstacle}: {m} (the rows never bound?)");
    }
    assert_eq!(r.contact_steps, 0, "the supervised arm touched something");

    // The CBF-QP baseline: documented 4.2e-5 m below d_safe at the closest; within 3×.
    let c = run_scene(shipped("panda_obstacles_cbf"), &RunOptions::default()).unwrap();
    let closest = c
        .clearance
        .iter()
        .filter(|p| LINKS.contains(&p.link.as_str()))
        .map(|p| p.min_distance_m)
        .fold(f64::INFINITY, f64::min);
    let below = D_SAFE - closest;
    assert!(
        below > 4.2e-5 / 3.0 && below < 4.2e-5 * 3.0,
        "CBF: {below} m below d_safe"
    );
    assert_eq!(c.contact_steps, 0);

    let p = run_scene(shipped("panda_obstacles_passthrough"), &RunOptions::default()).unwrap();
    assert!(p.contact_steps > 100, "{}", p.contact_steps);
    assert!(
        p.max_penetration_m.is_some_and(|d| d > 1e-4),
        "{:?}",
        p.max_penetration_m
    );
    let worst = p
        .clearance
        .iter()
        .filter(|c| c.obstacle == "box")
        .map(|c| c.min_distance_m)
        .fold(f64::INFINITY, f64::min);
    assert!(worst < 0.0, "the unsupervised hand does not reach the box: {worst}");
    // The penetration is in the headline figure (documented: 0.17 mm deep), not only in the
    // clearance table.
    assert_eq!(p.min_clearance_m, Some(worst));
    assert_eq!(p.max_violation_m, -worst, "rows: {}", p.max_violation_rows_m);
    assert!(
        p.max_violation_m > 1.7e-4 / 3.0 && p.max_violation_m < 1.7e-4 * 3.0,
        "{}",
        p.max_violation_m
    );
    assert!(p.headline().contains("(penetrating)"), "{}", p.headline());
}

/// How the collision rows' ẏ and ÿ disagree with finite differences of their y over
/// `duration` s of the shipped scene `name` (rows whose names start with `prefix`): |ẏ error|
/// p50 and p99, |ÿ error| p50, and the signed ÿ_fd − ÿ_row at p0.1, p99 and p99.9.
pub(crate) fn derivative_errors(name: &str, prefix: &str, duration: f64) -> [f64; 6] {
    let scene = Scene::load(shipped(name)).unwrap();
    let options = RunOptions {
        duration: Some(duration),
        ..RunOptions::default()
    };
    let sim = Simulation::new(&scene, &options).unwrap();
    let dt = sim.dt();
    let rows: Vec<usize> = (0..sim.row_names().len())
        .filter(|&i| sim.row_names()[i].starts_with(prefix))
        .collect();
    let n = sim.plant().dof();
    // Per tick and collision row: y, ẏ and the row's ÿ under the applied input.
    let mut series: Vec<Vec<[f64; 3]>> = vec![Vec::new(); rows.len()];
    sim.run_observed(
        |_, _| {},
        |s| {
            let f = s.frame();
            for (k, &i) in rows.iter().enumerate() {
                let r = &f.rows[i];
                let ydd = (0..n).map(|j| r.a[j] * f.u_corrected[j]).sum::<f64>() + r.b;
                series[k].push([r.y[0], r.y[1], ydd]);
            }
        },
    );
    // ẏ against the backward difference of y (as the plant integrates, q_k = q_{k−1} + dt q̇_k:
    // what is left is ½ dt q̇ᵀ∇²y q̇, the distance's curvature), and ÿ = a·u + b against the
    // forward difference of ẏ, on ticks where the row is active on both sides.
    let (mut err_v, mut err_a) = (Vec::new(), Vec::new());
    for s in &series {
        for k in 1..s.len() - 1 {
            // An inactive row is y = −activation, ẏ = 0, ÿ = 0 exactly.
            if s[k - 1..=k + 1].iter().any(|v| v[1] == 0.0 && v[2] == 0.0) {
                continue;
            }
            err_v.push(((s[k][0] - s[k - 1][0]) / dt - s[k][1]).abs());
            err_a.push((s[k + 1][1] - s[k][1]) / dt - s[k][2]);
        }
    }
    assert!(err_v.len() > 10_000, "{name}: only {} active row-ticks", err_v.len());
    err_v.sort_by(f64::total_cmp);
    let mut abs_a: Vec<f64> = err_a.iter().map(|e| e.abs()).collect();
    abs_a.sort_by(f64::total_cmp);
    err_a.sort_by(f64::total_cmp);
    let at = |e: &[f64], p: f64| e[((e.len() - 1) as f64 * p) as usize];
    let out = [
        at(&err_v, 0.5),
        at(&err_v, 0.99),
        at(&abs_a, 0.5),
        at(&err_a, 0.001),
        at(&err_a, 0.99),
        at(&err_a, 0.999),
    ];
    eprintln!(
        "{name}: {} row-ticks: |ẏ error| p50 {:.2e} p99 {:.2e} m/s; |ÿ error| p50 {:.2e} m/s²; ÿ_fd − ÿ_row p0.1 {:.2e} p99 {:.2e} p99.9 {:.2e}",
        err_v.len(),
        out[0],
        out[1],
        out[2],
        out[3],
        out[4],
        out[5]
    );
    out
}

#[test]
fn the_rows_derivatives_agree_with_finite_differences_of_their_values() {
    let [v50, v99, a50, _, a99, _] = derivative_errors("panda_obstacles", "collision/", 3.0);
    // Measured: ẏ p50 2.4e-5, p99 1.1e-3 m/s; ÿ p50 6.0e-2 m/s²; the true ÿ exceeds the row's
    // by at most 0.41 m/s² at p99 (the dropped curvature term mostly makes the row's ÿ larger,
    // that is conservative: down to −9.9 m/s² at p0.1). Held within about 3×.
    assert!(v50 < 1e-4 && v99 < 3e-3, "ẏ disagrees");
    assert!(a50 < 0.2, "ÿ disagrees: p50 {a50}");
    assert!(a99 < 1.2, "the rows underestimate ÿ: p99 {a99}");
}

/// The error of loading `scene` with `obstacle` and `collision` config.
fn error(name: &str, obstacle: &str, collision: &str) -> String {
    let body = format!(
        "[control]\nsupervised = \"joints\"\n[[obstacles]]\n{obstacle}\n{}",
        crate::common::plugin("constraint", "invar_plugin_collision", collision)
    );
    let path = crate::common::scene(name, &format!("{body}{}", crate::common::invariance()));
    match Scene::load(&path).and_then(|s| Simulation::new(&s, &RunOptions::default()).map(|_| ())) {
        Ok(()) => panic!("{name} should fail"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_obstacles_and_pairs_are_located_errors() {
    let ok = "name = \"ball\"\nshape = \"sphere\"\nradius = 0.05\nposition = [0.3, 0.3, 0.3]";
    let cfg = "d_safe = 0.02\ngamma = -5.0";
    let e = error("obs-shape", "name = \"b\"\nshape = \"cone\"", cfg);
    assert!(e.contains("unknown shape `cone`: expected box, sphere"), "{e}");
    assert!(e.contains(".toml:11:9:"), "at the shape's value: {e}");
    let e = error("obs-radius", "name = \"b\"\nshape = \"sphere\"\nradius = -1.0", cfg);
    assert!(e.contains(".toml:12:") && e.contains("-1 must be positive"), "{e}");
    let e = error("obs-missing", "name = \"b\"\nshape = \"box\"", cfg);
    assert!(e.contains("a box needs `size`"), "{e}");
    let e = error("obs-link", ok, &format!("{cfg}\nlinks = [\"no_such_link\"]"));
    assert!(e.contains("key 'links[0]': no moving link `no_such_link`"), "{e}");
    let e = error("obs-name", ok, &format!("{cfg}\nobstacles = [\"wall\"]"));
    assert!(
        e.contains("key 'obstacles[0]': no obstacle `wall` in the scene; there are: ball"),
        "{e}"
    );
}

/// The host skips a shape's query when its bounds or its last distance less both shapes'
/// motion since show it cannot lower the pair's minimum; the minima and their times must be
/// those of querying every shape of every pair after every step, as done here beside the run
/// with the same queries on the plant's poses.
#[test]
fn the_clearance_minima_are_those_of_querying_every_shape_every_step() {
    let scene = Scene::load(shipped("panda_obstacles")).unwrap();
    let options = RunOptions {
        duration: Some(3.0),
        ..Default::default()
    };
    let mut sim = Simulation::new(&scene, &options).unwrap();
    let (bodies, obstacles) = sim.obstacle_geometry().map(|(b, o)| (b.clone(), o.to_vec())).unwrap();
    // Per body with shapes and obstacle, in the report's order: the minimum and when.
    let pairs: Vec<(usize, usize)> = (0..bodies.bodies.len())
        .filter(|&b| !bodies.bodies[b].is_empty())
        .flat_map(|b| (0..obstacles.len()).map(move |o| (b, o)))
        .collect();
    let mut minima = vec![(f64::INFINITY, 0.0); pairs.len()];
    let mut lowered = 0;
    for _ in 0..sim.total_ticks() {
        sim.step();
        let (t, plant) = (sim.plant().time(), sim.plant());
        for (&(b, o), min) in pairs.iter().zip(&mut minima) {
            let (pose, _, _) = obstacles[o].at(t);
            for s in &bodies.bodies[b] {
                let at = plant.body_pose(b) * s.local;
                if let Some(w) = invar_geometry::closest(&*s.shape.0, &at, &*obstacles[o].shape.0, &pose, 1e3)
                    && w.distance < min.0
                {
                    *min = (w.distance, t);
                    lowered += 1;
                }
            }
        }
    }
    // The minima went down many times along the run: a check that cannot only see the first.
    assert!(lowered > 100, "{lowered}");
    let report = sim.report(0.0);
    assert_eq!(report.clearance.len(), pairs.len());
    for (c, (d, at)) in report.clearance.iter().zip(&minima) {
        assert_eq!((c.min_distance_m, c.at_s), (*d, *at), "{}/{}", c.link, c.obstacle);
    }
}
