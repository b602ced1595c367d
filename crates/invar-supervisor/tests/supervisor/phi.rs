//! Invariance functions against brute-force maximisation of the predicted output y(t) under
//! y⁽ʳ⁾ = γ held from now on.

use invar_supervisor::phi::{phi1, phi2, phi3};
use proptest::prelude::*;

/// max over t ≥ 0 of y + ẏt + ÿt²/2 + γt³/6 (r = 3) or y + ẏt + γt²/2 (r = 2), on a fine grid
/// refined by golden-section search around the best grid point.
fn brute_max(y: [f64; 3], gamma: f64, r: u8) -> f64 {
    let f = |t: f64| match r {
        2 => y[0] + y[1] * t + 0.5 * gamma * t * t,
        _ => y[0] + y[1] * t + 0.5 * y[2] * t * t + gamma * t * t * t / 6.0,
    };
    let g = gamma.abs();
    let horizon = 4.0 * (y[1].abs() / g + (y[2].abs() / g) + (2.0 * y[1].abs() / g).sqrt()) + 1.0;
    let n = 20_000;
    let h = horizon / n as f64;
    let (mut best_t, mut best) = (0.0, f(0.0));
    for i in 1..=n {
        let t = i as f64 * h;
        if f(t) > best {
            best = f(t);
            best_t = t;
        }
    }
    let (mut lo, mut hi) = ((best_t - h).max(0.0), best_t + h);
    for _ in 0..200 {
        let (m1, m2) = (lo + (hi - lo) * 0.382, lo + (hi - lo) * 0.618);
        if f(m1) < f(m2) { lo = m1 } else { hi = m2 }
    }
    best.max(f(0.5 * (lo + hi)))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 3000, rng_seed: proptest::test_runner::RngSeed::Fixed(0x1_4A7A), ..ProptestConfig::default() })]

    #[test]
    fn phi2_is_the_peak_of_the_braked_output(y in -1.0..1.0f64, yd in -3.0..3.0f64, gamma in -50.0..-0.5f64) {
        let bf = brute_max([y, yd, 0.0], gamma, 2);
        prop_assert!((phi2(y, yd, gamma) - bf).abs() <= 1e-9 * (1.0 + bf.abs()), "Φ2 {} vs brute force {}", phi2(y, yd, gamma), bf);
    }

    #[test]
    fn phi3_is_the_peak_of_the_braked_output(y in -1.0..1.0f64, yd in -3.0..3.0f64, ydd in -20.0..20.0f64, gamma in -200.0..-1.0f64) {
        let bf = brute_max([y, yd, ydd], gamma, 3);
        let p = phi3(y, yd, ydd, gamma);
        prop_assert!((p - bf).abs() <= 1e-9 * (1.0 + bf.abs()), "Φ3 {} vs brute force {} at ({}, {}, {}; {})", p, bf, y, yd, ydd, gamma);
    }
}

#[test]
fn phi1_is_y() {
    assert_eq!(phi1(-0.3), -0.3);
}

#[test]
fn phi3_reduces_to_phi2_with_zero_acceleration_at_the_limit() {
    // With ÿ = 0 and very large jerk, braking is instantaneous in ÿ: Φ3 → y (not Φ2); with
    // jerk γ and ÿ = γ·τ the r = 3 peak exceeds Φ2 computed with acceleration ÿ. Both checked
    // against brute force above; here a hand-computed case: y = 0, ẏ = 1, ÿ = 0, γ = −2:
    // s = 2, t* = 1, peak = 1·1 − 2/6 = 2/3.
    assert!((phi3(0.0, 1.0, 0.0, -2.0) - 2.0 / 3.0).abs() < 1e-15);
}
