//! The least-distance QP: KKT conditions, agreement with brute force over all active sets,
//! agreement with the paper's closed form (14) where its active set is optimal, and (14)'s
//! suboptimality where it is not.

use invar_supervisor::MAX_INPUTS;
use invar_supervisor::qp::{Problem, Solution, closed_form, solve};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;

fn problem(m: usize, rows: &[(Vec<f64>, f64)]) -> Problem {
    let mut p = Problem::default();
    p.clear(m);
    for (a, c) in rows {
        assert!(p.push(a, *c));
    }
    p
}

fn dist2(u: &[f64], u0: &[f64]) -> f64 {
    u.iter().zip(u0).map(|(a, b)| (a - b) * (a - b)).sum()
}

/// Brute force: every subset of rows as equalities; keep the feasible ones with λ ≥ 0.
fn brute_force(p: &Problem, u0: &[f64]) -> Option<Vec<f64>> {
    let (m, k) = (p.m, p.k);
    let mut best: Option<(f64, Vec<f64>)> = None;
    for mask in 0u32..(1 << k) {
        let ids: Vec<usize> = (0..k).filter(|i| mask & (1 << i) != 0).collect();
        if ids.len() > m {
            continue;
        }
        let a = DMatrix::from_fn(ids.len(), m, |r, c| p.a[ids[r]][c]);
        let g = &a * a.transpose();
        let rhs = DVector::from_fn(ids.len(), |r, _| {
            (0..m).map(|c| p.a[ids[r]][c] * u0[c]).sum::<f64>() - p.c[ids[r]]
        });
        let Some(lambda) = (if ids.is_empty() {
            Some(DVector::zeros(0))
        } else {
            g.clone().cholesky().map(|ch| ch.solve(&rhs))
        }) else {
            continue;
        };
        if g.nrows() > 0 && g.clone().svd(false, false).singular_values.min() < 1e-9 * g.amax() {
            continue;
        }
        if lambda.iter().any(|l| *l < -1e-9) {
            continue;
        }
        let u: Vec<f64> = (0..m)
            .map(|c| u0[c] - (0..ids.len()).map(|r| lambda[r] * p.a[ids[r]][c]).sum::<f64>())
            .collect();
        let feasible = (0..k).all(|i| p.residual(i, &u) <= 1e-8 * (1.0 + p.c[i].abs()));
        if feasible {
            let d = dist2(&u, u0);
            if best.as_ref().is_none_or(|(bd, _)| d < *bd) {
                best = Some((d, u));
            }
        }
    }
    best.map(|(_, u)| u)
}

fn check_kkt(p: &Problem, u0: &[f64], s: &Solution) {
    let m = p.m;
    let scale = 1.0
        + u0[..m].iter().fold(0.0f64, |a, b| a.max(b.abs()))
        + p.c[..p.k].iter().fold(0.0f64, |a, b| a.max(b.abs()));
    for i in 0..p.k {
        let r = p.residual(i, &s.u);
        assert!(r <= 1e-9 * scale, "row {i} violated by {r}");
        assert!(s.lambda[i] >= 0.0, "λ{i} = {}", s.lambda[i]);
        assert!(
            (s.lambda[i] * r).abs() <= 1e-9 * scale * (1.0 + s.lambda[i]),
            "complementarity row {i}: λ {} r {r}",
            s.lambda[i]
        );
    }
    for d in 0..m {
        let g = s.u[d] - u0[d] + (0..p.k).map(|i| s.lambda[i] * p.a[i][d]).sum::<f64>();
        assert!(g.abs() <= 1e-9 * scale, "stationarity component {d}: {g}");
    }
}

/// Random feasible problems: rows through a known feasible point with random slack (some zero),
/// plus occasional duplicate and dependent rows.
fn feasible_problem() -> impl Strategy<Value = (Problem, Vec<f64>)> {
    (1usize..=MAX_INPUTS, 1usize..=8).prop_flat_map(|(m, k)| {
        (
            Just(m),
            proptest::collection::vec(proptest::collection::vec(-1.0..1.0f64, m), k),
            proptest::collection::vec(prop_oneof![Just(0.0), 0.0..2.0f64], k),
            proptest::collection::vec(-3.0..3.0f64, m),
            proptest::collection::vec(-20.0..20.0f64, m),
            proptest::collection::vec(0usize..4, k),
        )
            .prop_map(|(m, mut rows, slack, feasible, u0, twist)| {
                // Duplicates and linear combinations of earlier rows.
                for i in 1..rows.len() {
                    match twist[i] {
                        0 => rows[i] = rows[i - 1].clone(),
                        1 if i >= 2 => {
                            rows[i] = rows[i - 1]
                                .iter()
                                .zip(&rows[i - 2])
                                .map(|(a, b)| 0.5 * a - 2.0 * b)
                                .collect()
                        }
                        _ => {}
                    }
                }
                let pr: Vec<(Vec<f64>, f64)> = rows
                    .iter()
                    .zip(&slack)
                    .map(|(a, s)| (a.clone(), a.iter().zip(&feasible).map(|(x, y)| x * y).sum::<f64>() + s))
                    .collect();
                (problem(m, &pr), u0)
            })
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 4000, rng_seed: proptest::test_runner::RngSeed::Fixed(0x1_4A7A), ..ProptestConfig::default() })]

    #[test]
    fn exact_solution_satisfies_kkt_and_matches_brute_force((p, u0) in feasible_problem()) {
        let mut s = Solution::default();
        solve(&p, &u0, 0, &mut s);
        prop_assert!(s.feasible);
        check_kkt(&p, &u0, &s);
        let bf = brute_force(&p, &u0).expect("the problem is feasible by construction");
        for d in 0..p.m {
            prop_assert!((bf[d] - s.u[d]).abs() <= 1e-7 * (1.0 + bf[d].abs()), "u[{}]: exact {} brute force {}", d, s.u[d], bf[d]);
        }
        // A warm start from any row set gives the same optimum.
        let mut w = Solution::default();
        solve(&p, &u0, (1u128 << p.k) - 1, &mut w);
        check_kkt(&p, &u0, &w);
        for d in 0..p.m {
            prop_assert!((w.u[d] - s.u[d]).abs() <= 1e-9 * (1.0 + s.u[d].abs()));
        }
    }

    #[test]
    fn closed_form_agrees_where_its_active_set_is_optimal((p, u0) in feasible_problem()) {
        let m = p.m;
        // (11)/(14): the rows u0 violates, as equalities.
        let ids: Vec<usize> = (0..p.k).filter(|&i| p.residual(i, &u0) > 0.0).collect();
        let mut u14 = [0.0; MAX_INPUTS];
        closed_form(&p, &ids, &u0, &mut u14);
        let mut s = Solution::default();
        solve(&p, &u0, 0, &mut s);
        // (14)'s point is optimal iff it is feasible and its multipliers are non-negative.
        let a = DMatrix::from_fn(ids.len(), m, |r, c| p.a[ids[r]][c]);
        let independent = ids.is_empty() || (&a * a.transpose()).svd(false, false).singular_values.min() > 1e-6;
        let feasible = (0..p.k).all(|i| p.residual(i, &u14) <= 1e-9 * (1.0 + p.c[i].abs()));
        if independent && feasible {
            let g = &a * a.transpose();
            let rhs = DVector::from_fn(ids.len(), |r, _| (0..m).map(|c| p.a[ids[r]][c] * u0[c]).sum::<f64>() - p.c[ids[r]]);
            let lambda = if ids.is_empty() { DVector::zeros(0) } else { g.cholesky().unwrap().solve(&rhs) };
            if lambda.iter().all(|l| *l >= 0.0) {
                for d in 0..m {
                    prop_assert!((u14[d] - s.u[d]).abs() <= 1e-7 * (1.0 + s.u[d].abs()), "(14) {} vs exact {}", u14[d], s.u[d]);
                }
            }
        }
        // Never better than the exact optimum among feasible points.
        if feasible {
            prop_assert!(dist2(&u14[..m], &u0) >= dist2(&s.u[..m], &u0) - 1e-7 * (1.0 + dist2(&s.u[..m], &u0)));
        }
    }
}

#[test]
fn closed_form_is_suboptimal_when_a_satisfied_row_binds() {
    // u0 = 0 violates only u_x ≤ −1; projecting onto it gives (−1, 0), which violates
    // −u_x − u_y ≤ 0.5 (satisfied at u0). The exact optimum binds both rows.
    let p = problem(2, &[(vec![1.0, 0.0], -1.0), (vec![-1.0, -1.0], 0.5)]);
    let u0 = [0.0, 0.0];
    let mut u14 = [0.0; MAX_INPUTS];
    closed_form(&p, &[0], &u0, &mut u14);
    assert!(p.residual(1, &u14) > 0.4, "(14) violates the second row");
    let mut s = Solution::default();
    solve(&p, &u0, 0, &mut s);
    assert!(
        s.feasible && (s.u[0] + 1.0).abs() < 1e-12 && (s.u[1] - 0.5).abs() < 1e-12,
        "{:?}",
        &s.u[..2]
    );
    check_kkt(&p, &u0, &s);
    // And with both rows violated, (14) on both can be farther than needed: the multiplier of
    // one row is negative, so the exact optimum drops it.
    let p = problem(2, &[(vec![1.0, 0.0], -1.0), (vec![1.0, 1.0], -0.5)]);
    let u0 = [0.0, 0.0];
    closed_form(&p, &[0, 1], &u0, &mut u14);
    solve(&p, &u0, 0, &mut s);
    assert!(
        dist2(&s.u[..2], &u0) < dist2(&u14[..2], &u0) - 0.1,
        "exact {:?} vs (14) {:?}",
        &s.u[..2],
        &u14[..2]
    );
}

#[test]
fn infeasible_and_degenerate_problems_are_flagged() {
    let mut s = Solution::default();
    // Parallel opposing rows: u ≤ −1 and −u ≤ −1 (u ≥ 1). Least violation: u = 0, both off by 1.
    let p = problem(1, &[(vec![1.0], -1.0), (vec![-1.0], -1.0)]);
    solve(&p, &[3.0], 0, &mut s);
    assert!(!s.feasible);
    // Within u₀/(2ρ) of the least-squares point, the pull of the distance term.
    assert!(s.u[0].abs() < 1e-5 && s.u[0].is_finite(), "u = {}", s.u[0]);
    // A zero row that cannot be met.
    let p = problem(2, &[(vec![0.0, 0.0], -1.0)]);
    solve(&p, &[1.0, 2.0], 0, &mut s);
    assert!(!s.feasible && s.u[..2].iter().all(|v| v.is_finite()));
    // More rows than inputs, all consistent: feasible.
    let p = problem(
        1,
        &[(vec![1.0], 1.0), (vec![2.0], 2.0), (vec![1.0], 0.5), (vec![1.0], 0.5)],
    );
    solve(&p, &[3.0], 0, &mut s);
    assert!(s.feasible && (s.u[0] - 0.5).abs() < 1e-12);
    // No rows at all.
    let p = problem(3, &[]);
    solve(&p, &[1.0, 2.0, 3.0], 0, &mut s);
    assert!(s.feasible && s.u[..3] == [1.0, 2.0, 3.0]);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1000, rng_seed: proptest::test_runner::RngSeed::Fixed(0x1_4A7A), ..ProptestConfig::default() })]

    /// Infeasible problems (a row and its negation, pushed apart): the output is finite, flagged,
    /// and satisfies the elastic problem's optimality u = u₀ − Aᵀλ, λᵢ = ρ·max(0, aᵢᵀu − cᵢ)/‖aᵢ‖²
    /// (violations weighted as distances to the halfspaces).
    #[test]
    fn least_violation_is_the_elastic_optimum((p, u0) in feasible_problem(), gap in 0.1..3.0f64) {
        let mut q = p.clone();
        let a: Vec<f64> = q.a[0][..q.m].to_vec();
        prop_assume!(a.iter().map(|x| x * x).sum::<f64>() > 1e-2);
        let neg: Vec<f64> = a.iter().map(|x| -x).collect();
        let c = -q.c[0] - gap;
        q.push(&neg, c);
        let mut s = Solution::default();
        solve(&q, &u0, 0, &mut s);
        prop_assert!(!s.feasible);
        prop_assert!(s.u[..q.m].iter().all(|v| v.is_finite()));
        let rho = invar_supervisor::qp::ELASTIC_WEIGHT;
        // The dual is conditioned like ρ‖A‖²: multipliers are accurate relative to the largest.
        let lmax = s.lambda[..q.k].iter().fold(1.0f64, |a, b| a.max(*b));
        for i in 0..q.k {
            let norm2: f64 = q.a[i][..q.m].iter().map(|x| x * x).sum();
            let expected = rho * q.residual(i, &s.u).max(0.0) / norm2;
            prop_assert!((s.lambda[i] - expected).abs() <= 1e-6 * lmax, "λ{} = {} vs ρ·viol = {}", i, s.lambda[i], expected);
        }
        for d in 0..q.m {
            let g = s.u[d] - u0[d] + (0..q.k).map(|i| s.lambda[i] * q.a[i][d]).sum::<f64>();
            prop_assert!(g.abs() <= 1e-6 * (1.0 + u0[d].abs()));
        }
    }
}
