//! Fuzzing the supervisor's inputs: rows and nominal inputs with extreme and random values, in
//! every mode, for 1–8 inputs and 0–64 rows. Property: no panic, and either an error or a
//! finite output; inputs within the host's default `[limits]` (|·| ≤ 1e9 for rows, ≤ 1e4 for
//! u_nom, well-formed rows) never error and always give a finite output.
//!
//! `cargo test` runs a fixed-seed budget of 2 000 cases. The long campaign:
//! `INVAR_FUZZ_CASES=100000 cargo test --release -p invar-supervisor --test supervisor fuzz -- --nocapture`.

use invar_supervisor::{Discretization, Mode, Row, Supervisor, SupervisorConfig};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed, TestRunner};

/// Cases to run: `INVAR_FUZZ_CASES`, else `default`.
fn cases(default: u32) -> u32 {
    std::env::var("INVAR_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// A value: mostly ordinary, sometimes at the host's limit; when `wild`, also beyond it and not
/// a number.
fn value(limit: f64, wild: bool) -> BoxedStrategy<f64> {
    let tame = prop_oneof![
        6 => -10.0..10.0f64,
        2 => -limit..limit,
        1 => prop::sample::select(vec![0.0, -0.0, limit, -limit, 1e-300, -1e-300, f64::MIN_POSITIVE]),
    ];
    if !wild {
        return tame.boxed();
    }
    prop_oneof![
        3 => tame,
        1 => prop::sample::select(vec![1e300, -1e300, f64::MAX, f64::NAN, f64::INFINITY, f64::NEG_INFINITY]),
    ]
    .boxed()
}

/// A row of relative degree 1–3 with values from [`value`]; when `wild`, also degree 0 or 7
/// and any γ.
fn row(m: usize, limit: f64, wild: bool) -> impl Strategy<Value = Row> {
    let degree = if wild {
        prop_oneof![8 => 1u8..=3, 1 => Just(0u8), 1 => Just(7u8)].boxed()
    } else {
        (1u8..=3).boxed()
    };
    let gamma = if wild {
        prop_oneof![8 => -100.0..-0.1f64, 1 => value(limit, true)].boxed()
    } else {
        prop_oneof![-100.0..-0.1f64, Just(-limit)].boxed()
    };
    (
        degree,
        prop::collection::vec(value(limit, wild), 3),
        prop::collection::vec(value(limit, wild), m),
        value(limit, wild),
        gamma,
        any::<bool>(),
        prop::collection::vec(value(limit, wild), m * m),
    )
        .prop_map(move |(degree, y, a, b, gamma, curved, h)| {
            let mut r = match degree {
                2 if curved => {
                    let mut hessian = [[0.0; invar_supervisor::MAX_INPUTS]; invar_supervisor::MAX_INPUTS];
                    for i in 0..m {
                        for j in 0..m {
                            hessian[i][j] = 0.5 * (h[i * m + j] + h[j * m + i]);
                        }
                    }
                    Row::position(y[0], &a, &hessian, &y[..m.min(3)], gamma)
                }
                1 => Row::new1(y[0], &a, b),
                3 => Row::new3([y[0], y[1], y[2]], gamma, &a, b),
                _ => Row::new2(y[0], y[1], gamma, &a, b),
            };
            if degree == 0 || degree == 7 {
                r.degree = degree;
            }
            r
        })
}

fn mode() -> impl Strategy<Value = Mode> {
    prop_oneof![
        Just(Mode::Exact),
        Just(Mode::Paper),
        (
            prop::sample::select(vec![5e-4, 1e-3, 1e-2]),
            any::<bool>(),
            prop::sample::select(vec![1u32, 2, 20])
        )
            .prop_map(|(dt, euler, horizon)| Mode::Sampled {
                dt,
                discretization: if euler {
                    Discretization::SemiImplicitEuler
                } else {
                    Discretization::ZeroOrderHold
                },
                horizon,
            }),
        Just(Mode::CbfQp {
            alpha: [20.0, 20.0, 20.0]
        }),
    ]
}

/// Whether a row is what the host lets through with its default limits.
fn sane(r: &Row, m: usize, limit: f64) -> bool {
    let d = r.degree as usize;
    let within = |v: &[f64]| v.iter().all(|x| x.abs() <= limit);
    (1..=3).contains(&d)
        && within(&r.y[..d])
        && within(&r.a[..m])
        && within(&[r.b, r.gamma])
        && (d == 1 || r.gamma < 0.0)
        && r.double_integrator
            .is_none_or(|di| within(&di.velocity[..m]) && di.hessian[..m].iter().all(|h| within(&h[..m])))
}

#[test]
fn no_panic_and_a_finite_output_for_what_the_host_lets_through() {
    const ROW_LIMIT: f64 = 1e9;
    const U_LIMIT: f64 = 1e4;
    let n = cases(2000);
    let mut runner = TestRunner::new(Config {
        cases: n,
        rng_seed: RngSeed::Fixed(0x5EED_F022),
        failure_persistence: None,
        ..Config::default()
    });
    // A third of the cases wild (values beyond the limits, NaN, bad degrees), the rest tame.
    let strategy = (1usize..=8, prop::bool::weighted(1.0 / 3.0)).prop_flat_map(|(m, wild)| {
        (
            Just(m),
            mode(),
            prop::collection::vec(value(U_LIMIT, wild), m),
            prop::collection::vec(row(m, ROW_LIMIT, wild), 0..=64),
        )
    });
    let (sane_cases, errors) = (std::cell::Cell::new(0u64), std::cell::Cell::new(0u64));
    runner
        .run(&strategy, |(m, mode, u_nom, rows)| {
            let mut sup = Supervisor::new(SupervisorConfig {
                inputs: m,
                mode,
                input_bounds: None,
                input_step: None,
            })
            .unwrap();
            let mut u = vec![0.0; m];
            // Twice: the second step starts from the first one's warm start.
            for _ in 0..2 {
                let result = sup.step(&u_nom, &rows, &mut u);
                let let_through =
                    u_nom.iter().all(|x| x.abs() <= U_LIMIT) && rows.iter().all(|r| sane(r, m, ROW_LIMIT));
                match result {
                    Ok(report) => {
                        prop_assert!(u.iter().all(|x| x.is_finite()), "non-finite output {u:?} ({report:?})");
                        prop_assert!(!report.phi_max.is_nan(), "phi_max is NaN");
                    }
                    Err(e) => {
                        prop_assert!(!let_through, "an error for inputs the host lets through: {e}");
                        errors.set(errors.get() + 1);
                    }
                }
                sane_cases.set(sane_cases.get() + let_through as u64);
            }
            Ok(())
        })
        .unwrap();
    eprintln!(
        "supervisor fuzz: {n} cases (2 steps each), {} steps within the host's limits, {} refused",
        sane_cases.get(),
        errors.get()
    );
}
