//! How the whole tick and the supervisor call scale: 3, 6 and 7 joints at 6 rows, and 6, 16, 32
//! and 64 rows at 7 joints, each in `supervised = "tool"` (resolved acceleration control, 3
//! inputs) and `"joints"` (computed torque, one input per joint). The arms are the tests'
//! generated chains (`tests/host/common.rs`: `arm_urdf`); the rows are `halfspaces` planes 4 cm around the
//! tool's start, and the reference circles 5 cm around it, so rows bind through the run.
//! Prints the supervisor call's median (µs) from the simulation's own timing beside each
//! criterion figure.

#[path = "../tests/host/common.rs"]
#[allow(missing_docs)]
mod common;

use criterion::{Criterion, criterion_group, criterion_main};
use invar_host::{RunOptions, Scene, Simulation};
use std::time::Duration;

const Q0: [f64; 7] = [0.7, 0.5, 1.0, 0.0, 0.8, 0.0, 0.3];

fn scene_text(n: usize, joints: bool, rows: usize, p0: Option<[f64; 3]>) -> String {
    let q0: Vec<String> = Q0[..n].iter().map(|v| v.to_string()).collect();
    let mut text = format!(
        "robot = \"{}\"\ndt = 0.0005\nduration = 600.0\ninitial_q = [{}]\n[control]\nsupervised = \"{}\"\n",
        common::arm_urdf(n).display(),
        q0.join(", "),
        if joints { "joints" } else { "tool" }
    );
    let p0 = p0.unwrap_or([0.3, 0.3, 0.3]);
    // A circle of 5 cm radius in the horizontal plane, period 2 s, for 600 s.
    let w: Vec<String> = (0..=2400)
        .map(|k| {
            let t = 0.25 * k as f64;
            let a = std::f64::consts::PI * t;
            format!(
                "[{t}, {}, {}, {}]",
                p0[0] + 0.05 * a.cos() - 0.05,
                p0[1] + 0.05 * a.sin(),
                p0[2]
            )
        })
        .collect();
    text += &common::plugin(
        "reference",
        "invar_plugin_spline",
        &format!("waypoints = [{}]", w.join(", ")),
    );
    text += &if joints {
        common::plugin("nominal", "invar_plugin_operational_space", "kp = 200.0")
    } else {
        common::plugin("nominal", "invar_plugin_pd", "kp = 200.0")
    };
    // Planes 4 cm from the start, normals spread over the sphere (a Fibonacci lattice).
    let planes: Vec<String> = (0..rows)
        .map(|i| {
            let z = 1.0 - (2.0 * i as f64 + 1.0) / rows as f64;
            let r = (1.0 - z * z).sqrt();
            let phi = i as f64 * 2.399_963_229_728_653;
            let nrm = [r * phi.cos(), r * phi.sin(), z];
            let d = nrm[0] * p0[0] + nrm[1] * p0[1] + nrm[2] * p0[2] + 0.04;
            format!("[{}, {}, {}, {d}]", nrm[0], nrm[1], nrm[2])
        })
        .collect();
    text += &common::plugin(
        "constraint",
        "invar_plugin_halfspaces",
        &format!("planes = [{}]\ngamma = -20.0", planes.join(", ")),
    );
    text += &common::plugin(
        "supervisor",
        "invar_plugin_invariance",
        "mode = \"sampled\"\ndiscretization = \"semi_implicit_euler\"",
    );
    text
}

fn simulation(n: usize, joints: bool, rows: usize) -> Simulation {
    let build = |p0| {
        let path = common::scratch_dir().join(format!("scaling-{n}-{joints}-{rows}.toml"));
        std::fs::write(&path, scene_text(n, joints, rows, p0)).unwrap();
        Simulation::new(&Scene::load(&path).unwrap(), &RunOptions::default()).unwrap()
    };
    // The tool's start from one tick, then the scene around it.
    let mut probe = build(None);
    probe.step();
    build(Some(probe.frame().tool_position))
}

fn bench(c: &mut Criterion) {
    let mut cases = Vec::new();
    for joints in [false, true] {
        for n in [3, 6, 7] {
            cases.push((n, joints, 6));
        }
        for rows in [16, 32, 64] {
            cases.push((7, joints, rows));
        }
    }
    let mut g = c.benchmark_group("host/scaling");
    g.sample_size(20)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    for (n, joints, rows) in cases {
        let mut sim = simulation(n, joints, rows);
        let mode = if joints { "joints" } else { "tool" };
        g.bench_function(format!("tick {mode} {n} dof {rows} rows"), |b| b.iter(|| sim.step()));
        let r = sim.report(0.0);
        eprintln!(
            "  {mode} {n} dof {rows} rows: supervisor p50 {:.2} µs, tick p50 {:.2} µs over {} ticks; max violation {:.1e} m, {} infeasible, {} saturated, up to {} rows active",
            r.supervisor_us.p50,
            r.tick_us.p50,
            r.ticks,
            r.max_violation_m,
            r.infeasible_ticks,
            r.saturated_ticks,
            r.max_active_constraints
        );
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
