//! The supervisor on a 3-D double integrator (zero-order hold, no plant) with the six rows of
//! the paper's cylinder sector (eq. 20), driven by a PD controller towards random references
//! that leave the set through walls, edges and corners.

use invar_supervisor::{Discretization, MAX_INPUTS, Mode, Row, Supervisor, SupervisorConfig};

/// The sector: x1 ≥ 0.05, x2 ≥ 0.05, 0.2 ≤ x3 ≤ 0.6, 0.25 ≤ r ≤ 0.55 with r² = x1² + x2².
const WALL: f64 = 0.05;
const BOTTOM: f64 = 0.2;
const TOP: f64 = 0.6;
const R_IN: f64 = 0.25;
const R_OUT: f64 = 0.55;
const GAMMA_PLANE: f64 = -20.0;
/// Per-axis bound of the nominal input (m/s²).
const U_MAX: f64 = 20.0;
/// ÿ of r² is about 2r·(radial acceleration): the same braking at mid radius.
const GAMMA_RADIUS: f64 = -2.0 * 0.4 * 20.0;

/// The six rows (20) at position x, velocity v, written out by hand (h, ∇h, ∇²h).
fn rows(x: [f64; 3], v: [f64; 3]) -> [Row; 6] {
    let r2 = x[0] * x[0] + x[1] * x[1];
    let zero = [[0.0; MAX_INPUTS]; MAX_INPUTS];
    let mut radial = zero;
    radial[0][0] = 2.0;
    radial[1][1] = 2.0;
    let neg_radial = radial.map(|r| r.map(|e| -e));
    [
        Row::position(-x[0] + WALL, &[-1.0, 0.0, 0.0], &zero, &v, GAMMA_PLANE),
        Row::position(-x[1] + WALL, &[0.0, -1.0, 0.0], &zero, &v, GAMMA_PLANE),
        Row::position(x[2] - TOP, &[0.0, 0.0, 1.0], &zero, &v, GAMMA_PLANE),
        Row::position(-x[2] + BOTTOM, &[0.0, 0.0, -1.0], &zero, &v, GAMMA_PLANE),
        Row::position(
            -r2 + R_IN * R_IN,
            &[-2.0 * x[0], -2.0 * x[1], 0.0],
            &neg_radial,
            &v,
            GAMMA_RADIUS,
        ),
        Row::position(
            r2 - R_OUT * R_OUT,
            &[2.0 * x[0], 2.0 * x[1], 0.0],
            &radial,
            &v,
            GAMMA_RADIUS,
        ),
    ]
}

/// The same rows without the second-order terms: the row model is held over the tick.
fn held_rows(x: [f64; 3], v: [f64; 3]) -> [Row; 6] {
    rows(x, v).map(|mut r| {
        r.double_integrator = None;
        r
    })
}

/// Violations in metres: the four planes, and the two radii (radial distance).
fn violations(x: [f64; 3]) -> ([f64; 4], [f64; 2]) {
    let r = (x[0] * x[0] + x[1] * x[1]).sqrt();
    (
        [WALL - x[0], WALL - x[1], x[2] - TOP, BOTTOM - x[2]],
        [R_IN - r, r - R_OUT],
    )
}

struct Rng(u64);
impl Rng {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
    }
}

struct Outcome {
    plane: f64,
    radius: f64,
    outside_reference_ticks: usize,
    corner_ticks: usize,
    /// The largest |uᵢ| the supervisor answered.
    u_max: f64,
}

/// Runs `steps` ticks of length dt; returns the largest violations (may be negative = inside).
fn run(mode: Mode, dt: f64, steps: usize, seed: u64) -> Outcome {
    run_with(mode, dt, steps, seed, rows, [0.0; 2])
}

/// [`run`] with the rows `rows` makes, evaluated on a measured state: x and v plus uniform
/// noise of at most `noise` = [m, m/s] per axis, new every tick (an encoder's quantisation and
/// the velocity estimate's error, without their correlation). Without noise every step must be
/// feasible.
fn run_with(
    mode: Mode,
    dt: f64,
    steps: usize,
    seed: u64,
    rows: fn([f64; 3], [f64; 3]) -> [Row; 6],
    noise: [f64; 2],
) -> Outcome {
    let mut sup = Supervisor::new(SupervisorConfig {
        inputs: 3,
        mode,
        input_bounds: None,
        input_step: None,
    })
    .unwrap();
    let mut rng = Rng(seed);
    let (mut x, mut v) = ([0.3, 0.25, 0.4], [0.0; 3]);
    let mut target = x;
    let (kp, kd) = (200.0, 2.0 * 200f64.sqrt());
    let hold = (0.3 / dt) as usize;
    let mut out = Outcome {
        plane: f64::NEG_INFINITY,
        radius: f64::NEG_INFINITY,
        outside_reference_ticks: 0,
        corner_ticks: 0,
        u_max: 0.0,
    };
    let mut u = [0.0; 3];
    for k in 0..steps {
        if k % hold == 0 {
            // References in a box around the sector: many lie outside, through walls, edges and corners.
            target = [
                rng.uniform(-0.15, 0.7),
                rng.uniform(-0.15, 0.7),
                rng.uniform(0.05, 0.75),
            ];
        }
        let (tp, tr) = violations(target);
        if tp.iter().chain(&tr).any(|&e| e > 0.0) {
            out.outside_reference_ticks += 1;
        }
        // What the controller sees (the true state without noise).
        let (mut xm, mut vm) = (x, v);
        if noise != [0.0; 2] {
            for i in 0..3 {
                xm[i] += rng.uniform(-noise[0], noise[0]);
                vm[i] += rng.uniform(-noise[1], noise[1]);
            }
        }
        // Bounded nominal input: PD towards the reference, saturated per axis.
        let u_nom: Vec<f64> = (0..3)
            .map(|i| (kp * (target[i] - xm[i]) - kd * vm[i]).clamp(-U_MAX, U_MAX))
            .collect();
        let rs = rows(xm, vm);
        let report = sup.step(&u_nom, &rs, &mut u).unwrap();
        assert!(
            noise != [0.0; 2] || report.feasible,
            "infeasible at tick {k}, x = {x:?}"
        );
        out.u_max = u.iter().fold(out.u_max, |m, e| m.max(e.abs()));
        if report.binding.count_ones() >= 2 {
            out.corner_ticks += 1;
        }
        for i in 0..3 {
            x[i] += dt * v[i] + 0.5 * dt * dt * u[i];
            v[i] += dt * u[i];
        }
        let (p, r) = violations(x);
        out.plane = p.iter().fold(out.plane, |m, e| m.max(*e));
        out.radius = r.iter().fold(out.radius, |m, e| m.max(*e));
    }
    out
}

#[test]
fn sampled_mode_keeps_the_sampled_system_in_the_set() {
    let mode = Mode::Sampled {
        dt: 0.0005,
        discretization: Discretization::ZeroOrderHold,
        horizon: 1,
    };
    let o = run(mode, 0.0005, 100_000, 0x5EED);
    eprintln!(
        "sampled, 1e5 ticks at 2 kHz: max plane violation {:.3e} m, max radius violation {:.3e} m ({} ticks with the reference outside, {} with ≥ 2 binding rows)",
        o.plane, o.radius, o.outside_reference_ticks, o.corner_ticks
    );
    // The reference really leaves the set, and edges/corners really bind.
    assert!(o.outside_reference_ticks > 30_000);
    assert!(o.corner_ticks > 1_000);
    assert!(o.plane <= 1e-12, "plane rows violated by {} m", o.plane);
    // Curved rows: the row model (a, b) is held over the tick, leaving a third-order residual.
    assert!(o.radius <= 1e-10, "radius rows violated by {} m", o.radius);
    // Holding the row model over the tick instead leaves a third-order residual on the radii.
    let held = run_with(mode, 0.0005, 100_000, 0x5EED, held_rows, [0.0; 2]);
    eprintln!(
        "sampled with held row model: planes {:.3e} m, radii {:.3e} m",
        held.plane, held.radius
    );
    assert!(held.plane <= 1e-12);
    assert!(
        held.radius > o.radius.max(1e-12),
        "the exact prediction should do better than the held model"
    );
}

#[test]
fn paper_mode_violates_and_the_violation_shrinks_with_dt() {
    let mut last = f64::INFINITY;
    for dt in [0.002, 0.001, 0.0005] {
        let o = run(Mode::Paper, dt, (10.0 / dt) as usize, 0xBEEF);
        let worst = o.plane.max(o.radius);
        eprintln!(
            "paper mode at dt = {dt}: max violation {worst:.3e} m (planes {:.3e}, radii {:.3e})",
            o.plane, o.radius
        );
        assert!(worst > 0.0, "the continuous-time rule should overshoot under sampling");
        assert!(
            worst < last,
            "violation {worst} did not shrink from {last} with dt = {dt}"
        );
        last = worst;
    }
}

#[test]
fn exact_mode_violation_is_small_and_first_order() {
    let coarse = run(Mode::Exact, 0.001, 10_000, 0xC0DE);
    let fine = run(Mode::Exact, 0.0005, 20_000, 0xC0DE);
    let (c, f) = (coarse.plane.max(coarse.radius), fine.plane.max(fine.radius));
    eprintln!("exact mode: max violation {c:.3e} m at 1 kHz, {f:.3e} m at 2 kHz");
    assert!(
        f > 0.0 && f < c,
        "exact-mode overshoot should be positive and shrink with dt"
    );
}

#[test]
fn a_horizon_keeps_the_set_and_does_not_amplify_sensing_noise() {
    let mode = |horizon| Mode::Sampled {
        dt: 0.0005,
        discretization: Discretization::ZeroOrderHold,
        horizon,
    };
    // Exact sensing: inside, the one-step bound still applies where it is the tighter, so the
    // planes hold to rounding. A curved row whose horizon bound is the tighter is predicted
    // with its model held over the tick (no exact-prediction refinement, which would bring the
    // one-step gain back): measured 1.39e-6 m on the radii, against ≤ 1e-10 with one step.
    let o = run(mode(10), 0.0005, 100_000, 0x5EED);
    eprintln!(
        "horizon 10, exact sensing: planes {:.3e} m, radii {:.3e} m",
        o.plane, o.radius
    );
    assert!(o.plane <= 1e-12, "planes violated by {} m", o.plane);
    assert!(o.radius <= 4e-6, "radii violated by {} m", o.radius);
    // Noise of a 12-bit encoder at the tool of a 0.5 m arm (about 4e-4 m) and 0.05 m/s.
    let noise = [4e-4, 0.05];
    let one = run_with(mode(1), 0.0005, 40_000, 0xC0FFEE, rows, noise);
    let ten = run_with(mode(10), 0.0005, 40_000, 0xC0FFEE, rows, noise);
    let worst = |o: &Outcome| o.plane.max(o.radius);
    eprintln!(
        "noisy: horizon 1 |u| ≤ {:.3e}, violation {:.3e} m; horizon 10 |u| ≤ {:.3e}, violation {:.3e} m",
        one.u_max,
        worst(&one),
        ten.u_max,
        worst(&ten)
    );
    // Measured: one step asks for up to 2.9e3 m/s² (the deadbeat gain on the noise), ten ticks
    // for 76 m/s² (the nominal is bounded by 20 per axis); the true state stays within the
    // noise's own amplitude (1.7e-4 m against 4e-4 m).
    assert!(ten.u_max <= 230.0, "horizon 10 asked for {} m/s²", ten.u_max);
    assert!(
        one.u_max >= 10.0 * ten.u_max,
        "the gain was not cut: {} vs {}",
        one.u_max,
        ten.u_max
    );
    assert!(
        worst(&ten) <= noise[0],
        "true violation {} m beyond the noise",
        worst(&ten)
    );
}
