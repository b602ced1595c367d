//! Input limits (what the actuators deliver, `lower ≤ gᵀu ≤ upper`) inside the QP: the answer
//! always lies within them, and where rows and limits are feasible together it is the
//! least-distance point, checked against an independent brute force over active sets.

use invar_supervisor::{InputLimit, MAX_INPUTS, Mode, Row, Supervisor, SupervisorConfig};

/// A small deterministic generator (xorshift), so that the cases are the same on every run.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

/// Halfspaces aᵀu ≤ c in two dimensions.
type Half = ([f64; 2], f64);

/// min ‖u − u₀‖² over the halfspaces by enumeration: the unconstrained point, every
/// projection onto one boundary line, every intersection of two; the nearest feasible one.
fn brute_force(u0: [f64; 2], halves: &[Half]) -> Option<[f64; 2]> {
    let feasible = |u: [f64; 2]| halves.iter().all(|(a, c)| a[0] * u[0] + a[1] * u[1] <= c + 1e-9);
    let mut candidates = vec![u0];
    for (a, c) in halves {
        let n2 = a[0] * a[0] + a[1] * a[1];
        let t = (a[0] * u0[0] + a[1] * u0[1] - c) / n2;
        candidates.push([u0[0] - t * a[0], u0[1] - t * a[1]]);
    }
    for i in 0..halves.len() {
        for j in 0..i {
            let (a, c) = halves[i];
            let (b, d) = halves[j];
            let det = a[0] * b[1] - a[1] * b[0];
            if det.abs() > 1e-12 {
                candidates.push([(c * b[1] - a[1] * d) / det, (a[0] * d - c * b[0]) / det]);
            }
        }
    }
    let dist = |u: &[f64; 2]| (u[0] - u0[0]).powi(2) + (u[1] - u0[1]).powi(2);
    candidates
        .into_iter()
        .filter(|u| feasible(*u))
        .min_by(|x, y| dist(x).total_cmp(&dist(y)))
}

fn supervisor() -> Supervisor {
    Supervisor::new(SupervisorConfig {
        inputs: 2,
        mode: Mode::Exact,
        ..Default::default()
    })
    .unwrap()
}

/// A torque map τ = G u + c with G symmetric positive definite (a mass matrix) and its limits.
fn limits(rng: &mut Rng) -> Vec<InputLimit> {
    let (a, b, off) = (rng.range(0.2, 2.0), rng.range(0.2, 2.0), rng.range(-0.3, 0.3));
    let g = [[a, off], [off, b]];
    (0..2)
        .map(|i| {
            let (c, lim) = (rng.range(-5.0, 5.0), rng.range(1.0, 10.0));
            let mut row = [0.0; MAX_INPUTS];
            row[..2].copy_from_slice(&g[i]);
            InputLimit {
                g: row,
                lower: -lim - c,
                upper: lim - c,
                step: f64::INFINITY,
            }
        })
        .collect()
}

#[test]
fn the_answer_is_the_least_distance_point_within_rows_and_limits() {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let (mut feasible_cases, mut infeasible_cases) = (0, 0);
    for _ in 0..3000 {
        let lims = limits(&mut rng);
        // One or two rows on their boundary (y = 0, degree 1): aᵀu ≤ −b each.
        let rows: Vec<Row> = (0..1 + (rng.next() < 0.5) as usize)
            .map(|_| {
                let a = [rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)];
                Row::new1(0.0, &a, rng.range(-8.0, 8.0))
            })
            .collect();
        let u_nom = [rng.range(-20.0, 20.0), rng.range(-20.0, 20.0)];
        let mut halves: Vec<Half> = rows.iter().map(|r| ([r.a[0], r.a[1]], -r.b)).collect();
        for l in &lims {
            halves.push(([l.g[0], l.g[1]], l.upper));
            halves.push(([-l.g[0], -l.g[1]], -l.lower));
        }
        let mut sup = supervisor();
        let mut u = [0.0; 2];
        let report = sup.step_within(&u_nom, &rows, &lims, &mut u).unwrap();
        for l in &lims {
            let v = l.g[0] * u[0] + l.g[1] * u[1];
            let tol = 1e-9 * (1.0 + l.upper.abs().max(l.lower.abs()));
            assert!(v <= l.upper + tol && v >= l.lower - tol, "limit {l:?} broken by {u:?}");
        }
        match brute_force(u_nom, &halves) {
            Some(best) => {
                feasible_cases += 1;
                assert!(report.feasible, "feasible by enumeration, reported infeasible");
                let d = ((u[0] - best[0]).powi(2) + (u[1] - best[1]).powi(2)).sqrt();
                assert!(
                    d < 1e-7 * (1.0 + best[0].abs() + best[1].abs()),
                    "{u:?} against {best:?}"
                );
            }
            None => {
                infeasible_cases += 1;
                assert!(!report.feasible);
            }
        }
    }
    // Both cases are exercised.
    assert!(
        feasible_cases > 500 && infeasible_cases > 100,
        "{feasible_cases} / {infeasible_cases}"
    );
}

#[test]
fn an_input_limit_with_a_nan_or_crossed_bounds_is_refused() {
    let mut sup = supervisor();
    let mut g = [0.0; MAX_INPUTS];
    g[0] = 1.0;
    let mut u = [0.0; 2];
    let crossed = InputLimit {
        g,
        lower: 1.0,
        upper: -1.0,
        step: f64::INFINITY,
    };
    assert!(sup.step_within(&[0.0, 0.0], &[], &[crossed], &mut u).is_err());
    g[1] = f64::NAN;
    let nan = InputLimit {
        g,
        lower: -1.0,
        upper: 1.0,
        step: f64::INFINITY,
    };
    assert!(sup.step_within(&[0.0, 0.0], &[], &[nan], &mut u).is_err());
}
