//! Supervisor step cost on ticks recorded from a supervised run: the paper's six-row cylinder
//! sector on a 3-input double integrator at 2 kHz (exact, sampled, paper modes), and scaling
//! with the number of rows up to 64.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use invar_supervisor::{Discretization, MAX_INPUTS, Mode, Row, Supervisor, SupervisorConfig};
use std::hint::black_box;
use std::time::{Duration, Instant};

const DT: f64 = 0.0005;
const SAMPLED: Mode = Mode::Sampled {
    dt: DT,
    discretization: Discretization::ZeroOrderHold,
    horizon: 1,
};

/// The sector x1, x2 ≥ 0.05, 0.2 ≤ x3 ≤ 0.6, 0.25 ≤ r ≤ 0.55 at position x, velocity v.
fn sector_rows(x: [f64; 3], v: [f64; 3]) -> [Row; 6] {
    let zero = [[0.0; MAX_INPUTS]; MAX_INPUTS];
    let mut radial = zero;
    radial[0][0] = 2.0;
    radial[1][1] = 2.0;
    let neg = radial.map(|r| r.map(|e| -e));
    let r2 = x[0] * x[0] + x[1] * x[1];
    [
        Row::position(-x[0] + 0.05, &[-1.0, 0.0, 0.0], &zero, &v, -20.0),
        Row::position(-x[1] + 0.05, &[0.0, -1.0, 0.0], &zero, &v, -20.0),
        Row::position(x[2] - 0.6, &[0.0, 0.0, 1.0], &zero, &v, -20.0),
        Row::position(-x[2] + 0.2, &[0.0, 0.0, -1.0], &zero, &v, -20.0),
        Row::position(-r2 + 0.0625, &[-2.0 * x[0], -2.0 * x[1], 0.0], &neg, &v, -16.0),
        Row::position(r2 - 0.3025, &[2.0 * x[0], 2.0 * x[1], 0.0], &radial, &v, -16.0),
    ]
}

/// A 3-input supervisor in `mode`.
fn supervisor(mode: Mode) -> Supervisor {
    Supervisor::new(SupervisorConfig {
        inputs: 3,
        mode,
        input_bounds: None,
        input_step: None,
    })
    .unwrap()
}

/// Rows and u_nom of every tick of a 10 s supervised run towards references outside the set,
/// and whether the tick had a binding row.
fn recorded_ticks() -> Vec<([Row; 6], [f64; 3], bool)> {
    let mut sup = supervisor(SAMPLED);
    let (mut x, mut v): ([f64; 3], [f64; 3]) = ([0.3, 0.25, 0.4], [0.0; 3]);
    let targets = [
        [0.7, 0.1, 0.7],
        [-0.1, 0.6, 0.1],
        [0.0, 0.0, 0.65],
        [0.6, 0.6, 0.3],
        [0.1, 0.2, 0.4],
    ];
    let mut out = Vec::new();
    let mut u = [0.0; 3];
    for k in 0..20_000 {
        let t = targets[(k / 4000) % targets.len()];
        let u_nom = [0, 1, 2].map(|i| (200.0 * (t[i] - x[i]) - 28.3 * v[i]).clamp(-20.0, 20.0));
        let rows = sector_rows(x, v);
        let r = sup.step(&u_nom, &rows, &mut u).unwrap();
        out.push((rows, u_nom, r.binding != 0));
        for i in 0..3 {
            x[i] += DT * v[i] + 0.5 * DT * DT * u[i];
            v[i] += DT * u[i];
        }
    }
    out
}

/// `k` planes tangent to a sphere around the state, all near binding: the worst case for the QP.
fn many_rows(k: usize) -> Vec<Row> {
    (0..k)
        .map(|i| {
            let t = i as f64 * 2.399_963; // golden angle
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / k as f64;
            let r = (1.0 - z * z).sqrt();
            let n = [r * t.cos(), r * t.sin(), z];
            Row::new2(-0.001, 0.3 * (n[0] + n[1] + n[2]), -20.0, &n, 0.0)
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let ticks = recorded_ticks();
    let held: Vec<_> = ticks
        .iter()
        .map(|(rs, u, b)| {
            (
                rs.map(|r| Row {
                    double_integrator: None,
                    ..r
                }),
                *u,
                *b,
            )
        })
        .collect();
    let binding = ticks.iter().filter(|t| t.2).count();
    eprintln!("recorded {} ticks, {binding} with a binding row", ticks.len());
    {
        let mut sup = supervisor(SAMPLED);
        let mut u = [0.0; 3];
        let solves: u32 = ticks
            .iter()
            .map(|(rows, u_nom, _)| sup.step(u_nom, rows, &mut u).unwrap().solves)
            .sum();
        eprintln!(
            "sampled with exact prediction: {:.2} QP solves per tick on average",
            solves as f64 / ticks.len() as f64
        );
    }
    for (name, mode, data) in [
        ("supervisor/6 rows 3 inputs/exact", Mode::Exact, &held),
        ("supervisor/6 rows 3 inputs/sampled, held rows", SAMPLED, &held),
        ("supervisor/6 rows 3 inputs/sampled, exact prediction", SAMPLED, &ticks),
        ("supervisor/6 rows 3 inputs/paper", Mode::Paper, &held),
    ] {
        for (label, only_binding) in [("all ticks", false), ("binding ticks", true)] {
            let seq: Vec<_> = data.iter().filter(|t| !only_binding || t.2).copied().collect();
            let mut sup = supervisor(mode);
            let mut u = [0.0; 3];
            let mut k = 0;
            // The recording is 20 000 ticks of 6 rows (≈ 90 MB): stepping straight through it
            // would time memory traffic, not the supervisor. In the host the rows were just
            // written by the constraint plugin and are in cache, so each batch of HOT ticks is
            // copied into a small buffer first (untimed), then stepped through (timed).
            const HOT: usize = 8;
            let mut hot = [seq[0]; HOT];
            c.bench_function(&format!("{name}/{label}"), |b| {
                b.iter_custom(|iters| {
                    let mut total = Duration::ZERO;
                    let mut done = 0;
                    while done < iters {
                        let n = ((iters - done) as usize).min(HOT);
                        for (j, slot) in hot.iter_mut().enumerate().take(n) {
                            *slot = seq[(k + j) % seq.len()];
                        }
                        let start = Instant::now();
                        for (rows, u_nom, _) in &hot[..n] {
                            black_box(sup.step(black_box(u_nom), black_box(rows), &mut u).unwrap());
                        }
                        total += start.elapsed();
                        k = (k + n) % seq.len();
                        done += n as u64;
                    }
                    total
                })
            });
        }
    }
    let mut group = c.benchmark_group("supervisor/rows (sampled, 3 inputs)");
    for k in [4, 8, 16, 32, 64] {
        let rows = many_rows(k);
        let mut sup = supervisor(SAMPLED);
        let mut u = [0.0; 3];
        let u_nom = [5.0, 8.0, 12.0];
        group.bench_with_input(BenchmarkId::from_parameter(k), &rows, |b, rows| {
            b.iter(|| sup.step(black_box(&u_nom), black_box(rows), &mut u).unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
