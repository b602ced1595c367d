//! The supervisor's handling of malformed, degenerate and infeasible inputs, its diagnostics,
//! and the baseline modes.

use invar_supervisor::{Discretization, MAX_INPUTS, Mode, Row, Supervisor, SupervisorConfig, SupervisorError};

fn sup(mode: Mode, inputs: usize) -> Supervisor {
    Supervisor::new(SupervisorConfig {
        inputs,
        mode,
        input_bounds: None,
        input_step: None,
    })
    .unwrap()
}

const SAMPLED: Mode = Mode::Sampled {
    dt: 0.0005,
    discretization: Discretization::ZeroOrderHold,
    horizon: 1,
};

#[test]
fn non_finite_and_malformed_inputs_are_errors() {
    let mut s = sup(SAMPLED, 2);
    let mut u = [0.0; 2];
    let ok = Row::new2(-0.1, 0.0, -10.0, &[1.0, 0.0], 0.0);
    assert_eq!(
        s.step(&[f64::NAN, 0.0], &[ok], &mut u),
        Err(SupervisorError::NonFinite("u_nom"))
    );
    let mut bad = ok;
    bad.a[1] = f64::INFINITY;
    assert!(matches!(
        s.step(&[0.0, 0.0], &[bad], &mut u),
        Err(SupervisorError::NonFinite(_))
    ));
    let mut bad = ok;
    bad.y[1] = f64::NAN;
    assert!(matches!(
        s.step(&[0.0, 0.0], &[bad], &mut u),
        Err(SupervisorError::NonFinite(_))
    ));
    let mut bad = ok;
    bad.gamma = 1.0;
    assert!(matches!(
        s.step(&[0.0, 0.0], &[bad], &mut u),
        Err(SupervisorError::BadRow { row: 0, .. })
    ));
    let mut bad = ok;
    bad.degree = 4;
    assert!(matches!(
        s.step(&[0.0, 0.0], &[ok, bad], &mut u),
        Err(SupervisorError::BadRow { row: 1, .. })
    ));
    assert!(matches!(
        s.step(&[0.0], &[ok], &mut u),
        Err(SupervisorError::Dimension(_))
    ));
    let many = [ok; 65];
    assert!(matches!(
        s.step(&[0.0, 0.0], &many, &mut u),
        Err(SupervisorError::Dimension(_))
    ));
    assert!(
        Supervisor::new(SupervisorConfig {
            inputs: 0,
            ..Default::default()
        })
        .is_err()
    );
    assert!(
        Supervisor::new(SupervisorConfig {
            inputs: MAX_INPUTS + 1,
            ..Default::default()
        })
        .is_err()
    );
    assert!(
        Supervisor::new(SupervisorConfig {
            mode: Mode::Sampled {
                dt: 0.0,
                discretization: Discretization::ZeroOrderHold,
                horizon: 1,
            },
            ..Default::default()
        })
        .is_err()
    );
    assert!(
        Supervisor::new(SupervisorConfig {
            mode: Mode::CbfQp {
                alpha: [1.0, -1.0, 1.0]
            },
            ..Default::default()
        })
        .is_err()
    );
}

#[test]
fn no_rows_passes_the_nominal_input_through() {
    for mode in [Mode::Exact, SAMPLED, Mode::Paper, Mode::CbfQp { alpha: [10.0; 3] }] {
        let mut s = sup(mode, 3);
        let mut u = [0.0; 3];
        let r = s.step(&[1.0, -2.0, 3.0], &[], &mut u).unwrap();
        assert_eq!(u, [1.0, -2.0, 3.0]);
        assert!(r.feasible && !r.corrected && r.binding == 0 && r.phi_max == f64::NEG_INFINITY);
    }
}

#[test]
fn parallel_opposing_rows_are_flagged_infeasible_with_a_finite_input() {
    // Two walls 1 cm apart in the wrong order (x ≤ 0 and x ≥ 0.01) with the state at x = 0.005:
    // both violated, no input can fix both.
    let rows = [
        Row::new2(0.005, 0.5, -10.0, &[1.0], 0.0),
        Row::new2(0.005, -0.5, -10.0, &[-1.0], 0.0),
    ];
    for mode in [Mode::Exact, SAMPLED, Mode::CbfQp { alpha: [10.0; 3] }] {
        let mut s = sup(mode, 1);
        let mut u = [0.0];
        let r = s.step(&[3.0], &rows, &mut u).unwrap();
        assert!(!r.feasible, "{mode:?}");
        assert!(u[0].is_finite());
    }
}

#[test]
fn more_rows_than_inputs_and_duplicates() {
    // Three identical rows and one parallel looser row on one input.
    let row = Row::new2(0.0, 1.0, -10.0, &[1.0], 0.0);
    let loose = Row::new2(-1.0, 1.0, -10.0, &[2.0], 0.0);
    let mut s = sup(Mode::Exact, 1);
    let mut u = [0.0];
    let r = s.step(&[5.0], &[row, row, row, loose], &mut u).unwrap();
    assert!(r.feasible && (u[0] - -10.0).abs() < 1e-12, "u = {}", u[0]);
    assert!(r.proposition1);
}

/// Every input count 1…MAX_INPUTS (each has its own compiled instance of the step) gives a KKT
/// point of the QP it built: curved and flat rows near their boundaries in sampled mode, a
/// nominal input pushing through them, ten ticks of the double integrator.
#[test]
fn every_input_count_gives_a_kkt_point_of_its_qp() {
    for m in 1..=MAX_INPUTS {
        let mut s = sup(SAMPLED, m);
        // Just inside the sphere |p|² ≤ 0.15² and the wall p₀ ≤ 0.1001, moving out.
        let mut p = [0.0; MAX_INPUTS];
        p[0] = 0.1;
        if m > 1 {
            p[1] = (0.0225f64 - 0.01 - 2e-5).sqrt();
        }
        let mut v = [0.01; MAX_INPUTS];
        v[0] = 0.05;
        v[1] = 0.05;
        let mut u = vec![0.0; m];
        let u_nom: Vec<f64> = (0..m).map(|k| 30.0 - 7.0 * k as f64).collect();
        for _tick in 0..10 {
            // The sphere, the wall on the first axis and a far one on the last.
            let mut hess = [[0.0; MAX_INPUTS]; MAX_INPUTS];
            for (k, row) in hess.iter_mut().enumerate().take(m) {
                row[k] = 2.0;
            }
            let grad: Vec<f64> = (0..m).map(|k| 2.0 * p[k]).collect();
            let r2: f64 = (0..m).map(|k| p[k] * p[k]).sum();
            let flat = [[0.0; MAX_INPUTS]; MAX_INPUTS];
            let mut e0 = vec![0.0; m];
            e0[0] = 1.0;
            let mut e1 = vec![0.0; m];
            e1[m - 1] = -1.0;
            let rows = [
                Row::position(r2 - 0.0225, &grad, &hess, &v[..m], -20.0),
                Row::position(p[0] - 0.1001, &e0, &flat, &v[..m], -20.0),
                Row::position(-p[m - 1] - 0.3, &e1, &flat, &v[..m], -20.0),
            ];
            let report = s.step(&u_nom, &rows, &mut u).unwrap();
            assert!(report.feasible, "m = {m}");
            // Stationarity u = u_nom − Σ λ_q a_q, feasibility, λ ≥ 0 and complementarity.
            let qp = s.last_problem();
            let mut lambda = [0.0; 3];
            for (i, l) in lambda.iter_mut().enumerate() {
                *l = s.multiplier(i);
                assert!(*l >= 0.0, "m = {m}: λ{i} = {l}");
            }
            for k in 0..m {
                let pulled: f64 = (0..qp.k).map(|q| lambda[q] * qp.a[q][k]).sum();
                assert!(
                    (u[k] - (u_nom[k] - pulled)).abs() < 1e-9 * (1.0 + u_nom[k].abs()),
                    "m = {m}, k = {k}"
                );
            }
            for q in 0..qp.k {
                let res = qp.residual(q, &u);
                let scale = 1e-9 * (1.0 + qp.c[q].abs());
                assert!(res <= scale, "m = {m}: row {q} violated by {res}");
                assert!(
                    lambda[q] == 0.0 || res.abs() <= scale,
                    "m = {m}: row {q} binds off its boundary"
                );
            }
            assert!(
                report.binding != 0,
                "m = {m}: the nominal input pushes through the walls"
            );
            for k in 0..m {
                p[k] += 0.0005 * v[k] + 0.5 * 0.0005 * 0.0005 * u[k];
                v[k] += 0.0005 * u[k];
            }
        }
    }
}

#[test]
fn proposition_1_is_reported() {
    // Two binding rows whose gains point at more than 90° from each other.
    let rows = [
        Row::new2(0.0, 1.0, -10.0, &[1.0, 0.2], 0.0),
        Row::new2(0.0, 1.0, -10.0, &[-1.0, 1.0], 0.0),
    ];
    let mut s = sup(Mode::Exact, 2);
    let mut u = [0.0; 2];
    let r = s.step(&[5.0, 5.0], &rows, &mut u).unwrap();
    assert_eq!(r.binding, 0b11);
    assert!(!r.proposition1);
    let rows = [
        Row::new2(0.0, 1.0, -10.0, &[1.0, 0.2], 0.0),
        Row::new2(0.0, 1.0, -10.0, &[0.3, 1.0], 0.0),
    ];
    let r = s.step(&[5.0, 5.0], &rows, &mut u).unwrap();
    assert!(r.proposition1 && r.binding == 0b11);
}

#[test]
fn input_bounds_make_braking_infeasible() {
    // At the boundary moving out at 1 m/s with γ = −10 but |u| ≤ 1: the sampled condition needs
    // far more braking than the bounds allow.
    let row = Row::new2(-0.05, 1.0, -10.0, &[1.0], 0.0);
    let mut s = Supervisor::new(SupervisorConfig {
        inputs: 1,
        mode: SAMPLED,
        input_bounds: Some(([-1.0; MAX_INPUTS], [1.0; MAX_INPUTS])),
        input_step: None,
    })
    .unwrap();
    let mut u = [0.0];
    let r = s.step(&[0.0], &[row], &mut u).unwrap();
    // The bounds come first: the least-violation input within them is their end.
    assert!(!r.feasible && u[0] == -1.0, "{u:?}");
    // Within bounds when the demand is mild.
    let row = Row::new2(-0.5, 0.1, -10.0, &[1.0], 0.0);
    let r = s.step(&[5.0], &[row], &mut u).unwrap();
    assert!(r.feasible && u[0] == 1.0);
}

#[test]
fn a_step_bound_limits_the_change_of_u_and_braking_ramps_in_time() {
    // Two inputs; a wall on u₀ + u₁ that the nominal drives into, approached at speed, with
    // |Δuᵢ| ≤ 0.5 per step (a jerk of 1000 at dt = 0.5 ms) and |uᵢ| ≤ 20.
    let mut s = Supervisor::new(SupervisorConfig {
        inputs: 2,
        mode: SAMPLED,
        input_bounds: Some(([-20.0; MAX_INPUTS], [20.0; MAX_INPUTS])),
        input_step: Some([0.5; MAX_INPUTS]),
    })
    .unwrap();
    let (dt, a) = (0.0005, [1.0, 1.0]);
    let (mut x, mut v) = ([0.0; 2], [0.0; 2]);
    let mut last: Option<[f64; 2]> = None;
    let (mut infeasible, mut top) = (0, f64::NEG_INFINITY);
    for _ in 0..4000 {
        let y = x[0] + x[1] - 0.05;
        let row = Row::new2(y, v[0] + v[1], -10.0, &a, 0.0);
        let mut u = [0.0; 2];
        let r = s.step(&[15.0, 15.0], &[row], &mut u).unwrap();
        if let Some(l) = last {
            for i in 0..2 {
                assert!((u[i] - l[i]).abs() <= 0.5 + 1e-12, "step {} from {}", u[i], l[i]);
            }
        }
        assert!(u.iter().all(|e| e.abs() <= 20.0));
        infeasible += usize::from(!r.feasible);
        for i in 0..2 {
            x[i] += dt * v[i] + 0.5 * dt * dt * u[i];
            v[i] += dt * u[i];
        }
        top = top.max(x[0] + x[1] - 0.05);
        last = Some(u);
    }
    eprintln!("step-bounded: {infeasible} infeasible steps, top {top:.3e}");
    // The ramp to braking takes 0.5 per step; the bound plans for it (`ramp.rs`), so the wall
    // holds and no step is infeasible. (Planning braking at once instead, as without a step
    // bound, cost 1.0e-2 m past the wall over 1754 infeasible steps.)
    assert_eq!(infeasible, 0);
    assert!(top <= 1e-12, "{top} m past the wall");
}

#[test]
fn paper_mode_only_acts_on_rows_the_nominal_input_violates() {
    // On the boundary, rising: u_nom = −20 already brakes harder than γ = −10, so (11) leaves
    // it alone; u_nom = +5 is corrected to exactly γ by (14).
    let row = Row::new2(0.0, 1.0, -10.0, &[1.0], 0.0);
    let mut s = sup(Mode::Paper, 1);
    let mut u = [0.0];
    let r = s.step(&[-20.0], &[row], &mut u).unwrap();
    assert!(!r.corrected && u[0] == -20.0);
    let r = s.step(&[5.0], &[row], &mut u).unwrap();
    assert!(r.corrected && (u[0] + 10.0).abs() < 1e-9);
}

#[test]
fn cbf_baseline_bounds_the_output_rate() {
    // r = 2: ÿ ≤ −(α1 + α2) ẏ − α1 α2 y.
    let row = Row::new2(-0.1, 0.5, -10.0, &[1.0], 0.0);
    let mut s = sup(
        Mode::CbfQp {
            alpha: [10.0, 20.0, 1.0],
        },
        1,
    );
    let mut u = [0.0];
    s.step(&[100.0], &[row], &mut u).unwrap();
    let bound = -(30.0) * 0.5 - 200.0 * -0.1;
    assert!((u[0] - bound).abs() < 1e-9, "u = {} bound {bound}", u[0]);
}

#[test]
fn relative_degree_1_and_3_rows_in_sampled_mode() {
    // r = 1: y⁺ = y + dt·u ≤ 0.
    let mut s = sup(SAMPLED, 1);
    let mut u = [0.0];
    s.step(&[10.0], &[Row::new1(-0.001, &[1.0], 0.0)], &mut u).unwrap();
    assert!((u[0] - 2.0).abs() < 1e-9, "u = {}", u[0]);
    // r = 3: after the step, Φ3 of the predicted state is 0 (to bisection accuracy).
    // Start exactly on ∂G: y = −(peak rise of (0, 0.2, 0) under jerk −100).
    let y0 = -invar_supervisor::phi::phi3(0.0, 0.2, 0.0, -100.0);
    let row = Row::new3([y0, 0.2, 0.0], -100.0, &[1.0], 0.0);
    s.step(&[50.0], &[row], &mut u).unwrap();
    let next = invar_supervisor::predict(&row, u[0], 0.0005, Discretization::ZeroOrderHold);
    let phi = invar_supervisor::phi::phi3(next[0], next[1], next[2], -100.0);
    assert!(phi.abs() < 1e-12 && u[0] < 50.0, "Φ3(x⁺) = {phi}, u = {}", u[0]);
}

mod bound {
    use super::*;
    use invar_supervisor::{linearise_next_phi, next_phi, next_phi_bound};
    use proptest::prelude::*;
    use proptest::test_runner::{Config, RngSeed};

    prop_compose! {
        /// A curved double-integrator row in m = 1…6 inputs (a random symmetric Hessian of
        /// either sign), with a tick length and a discretisation.
        fn curved_row()(
            m in 1usize..=6,
            h in -0.05f64..0.05,
            grad in prop::array::uniform6(-2.0f64..2.0),
            hess in prop::array::uniform6(prop::array::uniform6(-5.0f64..5.0)),
            v in prop::array::uniform6(-1.0f64..1.0),
            gamma in -40.0f64..-1.0,
            dt in 1e-4f64..5e-3,
            sie in any::<bool>(),
        ) -> (usize, Row, f64, Discretization) {
            let mut hm = [[0.0; MAX_INPUTS]; MAX_INPUTS];
            for i in 0..m {
                for j in 0..m {
                    hm[i][j] = 0.5 * (hess[i][j] + hess[j][i]);
                }
            }
            // A zero Hessian would make the row flat (the functions return None for it).
            hm[0][0] += if hm[0][0] >= 0.0 { 1e-3 } else { -1e-3 };
            let row = Row::position(h, &grad[..m], &hm, &v[..m], gamma);
            let d = if sie { Discretization::SemiImplicitEuler } else { Discretization::ZeroOrderHold };
            (m, row, dt, d)
        }
    }

    prop_compose! {
        /// One to four curved rows on one 3-input double integrator (a shared velocity).
        fn curved_rows()(
            k in 1usize..=4,
            h in prop::array::uniform4(-0.02f64..0.01),
            grad in prop::array::uniform4(prop::array::uniform3(-2.0f64..2.0)),
            hess in prop::array::uniform4(prop::array::uniform3(prop::array::uniform3(-40.0f64..40.0))),
            v in prop::array::uniform3(-1.0f64..1.0),
            gamma in -40.0f64..-1.0,
        ) -> Vec<Row> {
            (0..k)
                .map(|r| {
                    let mut hm = [[0.0; MAX_INPUTS]; MAX_INPUTS];
                    for i in 0..3 {
                        for j in 0..3 {
                            hm[i][j] = 0.5 * (hess[r][i][j] + hess[r][j][i]);
                        }
                    }
                    hm[0][0] += 1e-3;
                    Row::position(h[r], &grad[r], &hm, &v, gamma)
                })
                .collect()
        }
    }

    proptest! {
        #![proptest_config(Config { cases: 2000, rng_seed: RngSeed::Fixed(0x5E77), ..Config::default() })]

        /// The sampled mode's last answer is checked: where it reports every row met
        /// (`feasible`, nothing `unsettled_phi`), the exact one-step prediction of every row is
        /// at most 0 to rounding; where it reports a remainder, that is the largest prediction.
        #[test]
        fn a_settled_sampled_answer_meets_every_predicted_row(
            rows in curved_rows(),
            u_nom in prop::array::uniform3(-200.0f64..200.0),
        ) {
            let (dt, d) = (0.0005, Discretization::SemiImplicitEuler);
            let mut s = Supervisor::new(SupervisorConfig {
                inputs: 3,
                mode: Mode::Sampled {
                    dt,
                    discretization: d,
                    horizon: 1,
                },
                input_bounds: None,
                input_step: None,
            })
            .unwrap();
            let mut u = [0.0; 3];
            let r = s.step(&u_nom, &rows, &mut u).unwrap();
            let worst = rows.iter().map(|row| next_phi(row, &u, dt, d).unwrap()).fold(f64::NEG_INFINITY, f64::max);
            match r.unsettled_phi {
                None if r.feasible => {
                    let tol = 1e-9 * (1.0 + rows.iter().map(|row| row.y[0].abs()).fold(0.0, f64::max));
                    prop_assert!(worst <= tol, "settled, but Φ(x⁺) = {worst:e} (solves {})", r.solves);
                }
                None => {}
                Some(v) => {
                    prop_assert!(v > 0.0 && (v - worst).abs() <= 1e-12 * (1.0 + worst.abs()), "{v} against {worst}");
                }
            }
        }
    }

    proptest! {
        #![proptest_config(Config { cases: 4000, rng_seed: RngSeed::Fixed(0x1_4A7A), ..Config::default() })]

        /// The cheap bound the sampled mode uses to skip exact predictions is never below the
        /// exact prediction: random curved rows, states, inputs and both discretisations.
        #[test]
        fn next_phi_bound_is_an_upper_bound(
            (m, row, dt, d) in curved_row(),
            u in prop::array::uniform6(-50.0f64..50.0),
        ) {
            let exact = next_phi(&row, &u[..m], dt, d).unwrap();
            let bound = next_phi_bound(&row, &u[..m], dt, d).unwrap();
            prop_assert!(bound >= exact - 1e-15 * (1.0 + exact.abs()), "bound {bound} < exact {exact}");
        }

        /// The remainder bound that lets the sampled mode keep the tangent at its predicted
        /// input is never below the true linearisation error: random curved rows, states, a
        /// linearisation point u₀ and a second input u anywhere up to 50 m/s² away.
        #[test]
        fn linearisation_remainder_is_bounded(
            (m, row, dt, d) in curved_row(),
            u0 in prop::array::uniform6(-50.0f64..50.0),
            du in prop::array::uniform6(-1.0f64..1.0),
            reach in prop_oneof![Just(1e-6), Just(1e-3), Just(1.0), Just(50.0)],
        ) {
            let t = linearise_next_phi(&row, &u0[..m], dt, d).unwrap();
            let u: Vec<f64> = (0..m).map(|k| u0[k] + reach * du[k]).collect();
            let distance = (0..m).map(|k| (u[k] - u0[k]).powi(2)).sum::<f64>().sqrt();
            let model = t.value + (0..m).map(|k| t.normal[k] * (u[k] - u0[k])).sum::<f64>();
            let exact = next_phi(&row, &u, dt, d).unwrap();
            let bound = t.remainder_bound(distance);
            let rounding = 1e-15 * (1.0 + exact.abs() + model.abs());
            prop_assert!((exact - model).abs() <= bound + rounding, "error {} > bound {bound}", (exact - model).abs());
            // It vanishes at the linearisation point.
            prop_assert_eq!(t.remainder_bound(0.0), 0.0);
        }
    }
}

/// Found by `tests/supervisor/fuzz.rs`: two conflicting rows with gains near 4e8 made the least-violation
/// solve return NaN (AAᵀ ≈ 1e17, where the regularisation 1/ρ is below rounding). With the rows
/// normalised the answer is the point between the two halfspaces, u ≤ 0 and u ≥ u₂.
#[test]
fn conflicting_rows_with_huge_gains_get_a_finite_least_violation_input() {
    use invar_supervisor::{Discretization, Mode, Row, Supervisor, SupervisorConfig};
    let rows = [
        Row::new1(0.0, &[352061041.3094513], 0.0),
        Row::new3([0.0, 0.0, 0.0], -0.1, &[-415531320.735824], 4.402998572042975),
    ];
    let mode = Mode::Sampled {
        dt: 0.0005,
        discretization: Discretization::ZeroOrderHold,
        horizon: 1,
    };
    // u₂: the second row alone, feasible, binding.
    let mut alone = Supervisor::new(SupervisorConfig {
        inputs: 1,
        mode,
        input_bounds: None,
        input_step: None,
    })
    .unwrap();
    let mut u2 = [0.0];
    let r = alone.step(&[0.0], &rows[1..], &mut u2).unwrap();
    assert!(r.feasible && u2[0] > 1e-9, "{u2:?}");
    let mut both = Supervisor::new(SupervisorConfig {
        inputs: 1,
        mode,
        input_bounds: None,
        input_step: None,
    })
    .unwrap();
    let mut u = [0.0];
    let r = both.step(&[0.0], &rows, &mut u).unwrap();
    assert!(!r.feasible);
    assert!((u[0] - 0.5 * u2[0]).abs() <= 1e-6 * u2[0], "u = {u:?}, u₂ = {u2:?}");
}
