//! Self-collision on the Panda (`scenes/panda_self_collision.toml`): the distance between every
//! pair of links the scene's `[self_collision]` checks, measured by the host on the plant's
//! true poses after every plant step with parry's own queries (independently of the plugin's
//! rows and their GJK), stays at or above d_safe − 1e-6 m (documented: 7.9e-7 m below) while
//! the nominal folds the hand into the shoulder; the unsupervised companion drives its fingers
//! into panda_link1 and panda_link2. The rows' ẏ and ÿ, through two links' Jacobians, agree
//! with finite differences of their y. A bad table is a located error.

use crate::obstacles::{derivative_errors, shipped};
use invar_host::{RunOptions, Scene, Simulation, run_scene};

/// d_safe of the shipped scene's set.
const D_SAFE: f64 = 0.01;

#[test]
fn the_supervised_arm_keeps_its_links_apart_and_the_passthrough_folds_into_itself() {
    let r = run_scene(shipped("panda_self_collision"), &RunOptions::default()).unwrap();
    assert!(!r.faulted, "{:?}", r.faults);
    // 39 pairs on bodies neither the same nor adjacent, less the 3 the scene ignores.
    assert_eq!(r.self_clearance.len(), 36, "{:?}", r.self_clearance);
    assert!(
        !r.self_clearance
            .iter()
            .any(|c| c.links == ["panda_link5", "panda_link7"])
    );
    let closest = r
        .self_clearance
        .iter()
        .min_by(|a, b| a.min_distance_m.total_cmp(&b.min_distance_m))
        .unwrap();
    assert!(closest.min_distance_m >= D_SAFE - 1e-6, "{closest:?}");
    // The rows bound (the nominal alone goes 2.5 cm through).
    assert!(closest.min_distance_m < D_SAFE + 1e-4, "{closest:?}");
    assert_eq!(r.min_self_distance_m, Some(closest.min_distance_m));
    assert!(r.max_violation_m <= 1e-6, "{}", r.max_violation_m);
    assert!(r.headline().contains("self-distance"), "{}", r.headline());
    // The plugin's row for that pair saw the same distance as the host's parry queries on the
    // plant (exact model: the model's poses are the plant's): its largest y is d_safe minus it.
    let name = format!("self/{}", closest.links.join("/"));
    let row = r.constraints.iter().find(|c| c.name == name).unwrap();
    let gap = (row.max_y - (D_SAFE - closest.min_distance_m)).abs();
    assert!(
        gap < 1e-8,
        "{name}: row max_y {} against host {}",
        row.max_y,
        closest.min_distance_m
    );

    let p = run_scene(shipped("panda_self_collision_passthrough"), &RunOptions::default()).unwrap();
    let worst = p.min_self_distance_m.unwrap();
    // Documented: −2.45e-2 m (the fingers 2.5 cm into panda_link2); within 3×.
    assert!(worst < -2.45e-2 / 3.0 && worst > -2.45e-2 * 3.0, "{worst}");
    assert_eq!(p.max_violation_m, -worst, "rows: {}", p.max_violation_rows_m);
    assert!(p.headline().contains("(links through each other)"), "{}", p.headline());
}

#[test]
fn the_self_rows_derivatives_agree_with_finite_differences_of_their_values() {
    let [v50, v99, a50, _, a99, _] = derivative_errors("panda_self_collision", "self/", 2.0);
    // Measured: ẏ p50 7.8e-9, p99 9.6e-4 m/s; ÿ p50 1.1e-5 m/s²; the true ÿ exceeds the row's by
    // up to 1.4 m/s² at p99 (between two links, both turning, the dropped curvature term has no
    // sign: less conservative than against an obstacle). Held within about 3×.
    assert!(v50 < 3e-8 && v99 < 3e-3, "ẏ disagrees: p50 {v50}, p99 {v99}");
    assert!(a50 < 3.3e-5, "ÿ disagrees: p50 {a50}");
    assert!(a99 < 4.2, "the rows underestimate ÿ: p99 {a99}");
}

/// The error of loading a Panda scene with `table` and the collision set's `config`.
fn error(name: &str, table: &str, config: &str) -> String {
    let text = std::fs::read_to_string(shipped("panda_self_collision")).unwrap();
    let head = &text[..text.find("\n[self_collision]").unwrap() + 1];
    let robot = shipped("panda_self_collision").parent().unwrap().join("../robots");
    let head = head
        .replace("\"../robots", &format!("\"{}", robot.display()))
        .replace("[recording]\nghost = \"panda_self_collision_passthrough.toml\"\n", "");
    let body = format!(
        "{head}{table}\n{}{}",
        crate::common::plugin("constraint", "invar_plugin_collision", config),
        crate::common::invariance()
    );
    let path = crate::common::scratch_dir().join(format!("{name}.toml"));
    std::fs::write(&path, body).unwrap();
    match Scene::load(&path).and_then(|s| Simulation::new(&s, &RunOptions::default()).map(|_| ())) {
        Ok(()) => panic!("{name} should fail"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn a_bad_self_collision_table_is_a_located_error() {
    let cfg = "d_safe = 0.01\ngamma = -5.0\nself_collision = true";
    let e = error(
        "self-link",
        "[self_collision]\nignore = [[\"panda_link5\", \"panda_wrist\"]]",
        cfg,
    );
    assert!(
        e.contains("[self_collision]: no link `panda_wrist` with collision shapes on the chain"),
        "{e}"
    );
    assert!(
        e.contains(".toml:") && e.contains("panda_link0"),
        "located, with the links there are: {e}"
    );
    let e = error("self-key", "[self_collision]\nskip = 2", cfg);
    assert!(e.contains("unknown field `skip`"), "{e}");
    let e = error("self-none", "", cfg);
    assert!(
        e.contains("self_collision = true needs the scene's [self_collision] table"),
        "{e}"
    );
}

/// As for the obstacles (`obstacles.rs`): the minima of the arm's own pairs, and when they
/// were reached, are those of querying every pair of the two links' shapes after every step.
#[test]
fn the_self_minima_are_those_of_querying_every_pair_of_shapes_every_step() {
    let scene = Scene::load(shipped("panda_self_collision")).unwrap();
    let options = RunOptions {
        duration: Some(1.5),
        ..Default::default()
    };
    let mut sim = Simulation::new(&scene, &options).unwrap();
    let bodies = sim.obstacle_geometry().map(|(b, _)| b.clone()).unwrap();
    let pairs: Vec<[String; 2]> = sim.report(0.0).self_clearance.into_iter().map(|c| c.links).collect();
    // Each link's body and its shapes there.
    let shapes_of = |link: &str| -> (usize, Vec<usize>) {
        let b = (0..bodies.bodies.len())
            .find(|&b| bodies.bodies[b].iter().any(|s| s.link == link))
            .unwrap();
        (
            b,
            (0..bodies.bodies[b].len())
                .filter(|&i| bodies.bodies[b][i].link == link)
                .collect(),
        )
    };
    let links: Vec<[(usize, Vec<usize>); 2]> = pairs.iter().map(|[a, b]| [shapes_of(a), shapes_of(b)]).collect();
    let mut minima = vec![(f64::INFINITY, 0.0); pairs.len()];
    let mut lowered = 0;
    for _ in 0..sim.total_ticks() {
        sim.step();
        let (t, plant) = (sim.plant().time(), sim.plant());
        for ([(ba, sa), (bb, sb)], min) in links.iter().zip(&mut minima) {
            for &i in sa {
                let a = &bodies.bodies[*ba][i];
                for &j in sb {
                    let b = &bodies.bodies[*bb][j];
                    let (pa, pb) = (plant.body_pose(*ba) * a.local, plant.body_pose(*bb) * b.local);
                    if let Some(w) = invar_geometry::closest(&*a.shape.0, &pa, &*b.shape.0, &pb, 1e3)
                        && w.distance < min.0
                    {
                        *min = (w.distance, t);
                        lowered += 1;
                    }
                }
            }
        }
    }
    assert!(lowered > 100, "{lowered}");
    let report = sim.report(0.0);
    for (c, (d, at)) in report.self_clearance.iter().zip(&minima) {
        assert_eq!((c.min_distance_m, c.at_s), (*d, *at), "{:?}", c.links);
    }
}
