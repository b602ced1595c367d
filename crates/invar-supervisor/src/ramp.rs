//! Rows under a rate limit on u: braking cannot start at once. With the change of u per tick
//! bounded (a jerk limit, [`crate::SupervisorConfig::input_step`]), a row's y⁽ʳ⁾ can fall by at
//! most s = Σₖ |aₖ| sₖ per tick, a ramp of slope j = s/dt; the invariance function then is the
//! peak of y when, from the next sample on, y⁽ʳ⁾ ramps from its value e towards γ at j and is
//! held at γ. (The staircase the sampled supervisor can follow lies below that ramp, so the
//! ramp's peak bounds the staircase's.) For r = 1 that peak is y + e²/(2j) while e > 0; for
//! r = 2 it is piecewise cubic. [`ramp_bound`] is the largest e whose next state keeps that
//! peak ≤ 0: the bound that lets the supervisor start braking in time.

use crate::sampled::predict;
use crate::{Discretization, Row};

/// The peak of y over t ≥ 0 for r = 2 from (y, ẏ) with ÿ(t) moving from `e` towards γ at slope
/// `j` (> 0) and then held at γ (< 0).
pub fn phi_ramp2(y: f64, yd: f64, e: f64, gamma: f64, j: f64) -> f64 {
    // Phase A: ÿ = e − σ j t for t ∈ [0, T], σ = sign(e − γ), T = |e − γ| / j.
    let sigma = if e > gamma { 1.0 } else { -1.0 };
    let t_end = (e - gamma).abs() / j;
    let pos = |t: f64| y + yd * t + 0.5 * e * t * t - sigma * j * t * t * t / 6.0;
    let vel = |t: f64| yd + e * t - 0.5 * sigma * j * t * t;
    let mut peak = y.max(pos(t_end));
    // Interior maxima of phase A: v(t) = 0 with v falling, t in (0, T). v is quadratic:
    // −σj/2 t² + e t + ẏ = 0.
    let (qa, qb, qc) = (-0.5 * sigma * j, e, yd);
    let disc = qb * qb - 4.0 * qa * qc;
    if disc >= 0.0 {
        let s = disc.sqrt();
        for t in [(-qb + s) / (2.0 * qa), (-qb - s) / (2.0 * qa)] {
            if t > 0.0 && t < t_end {
                peak = peak.max(pos(t));
            }
        }
    }
    // Phase B: ÿ = γ < 0 from (y(T), v(T)): the peak is y(T) + v(T)²/(2|γ|) while v(T) > 0.
    let v_end = vel(t_end);
    if v_end > 0.0 {
        peak = peak.max(pos(t_end) + v_end * v_end / (-2.0 * gamma));
    }
    peak
}

/// The peak of y over t ≥ 0 for r = 1 from y with ẏ(t) moving from `e` towards γ (≤ 0) at
/// slope `j`: y + e²/(2j) while e > 0 (ẏ reaches 0 on the ramp), else y.
pub fn phi_ramp1(y: f64, e: f64, j: f64) -> f64 {
    if e > 0.0 { y + e * e / (2.0 * j) } else { y }
}

/// The largest y⁽ʳ⁾ = e within `[lowest, highest]` (what the rate limit allows this tick) whose
/// next state keeps the ramp's peak ≤ 0, for a row of relative degree 1 or 2 with ramp slope
/// `j` > 0: `highest` when even that keeps it, `lowest` when even that does not (braking as
/// hard as the rate allows). `None` for relative degree 3 (not bounded by a ramp here).
pub fn ramp_bound(row: &Row, lowest: f64, highest: f64, j: f64, dt: f64, d: Discretization) -> Option<f64> {
    let peak = |e: f64| {
        let next = predict(row, e, dt, d);
        match row.degree {
            1 => phi_ramp1(next[0], e, j),
            _ => phi_ramp2(next[0], next[1], e, row.gamma, j),
        }
    };
    if row.degree > 2 {
        return None;
    }
    if peak(highest) <= 0.0 {
        return Some(highest);
    }
    if peak(lowest) > 0.0 {
        return Some(lowest);
    }
    // The peak is non-decreasing in e (the whole profile of y⁽ʳ⁾ rises with e): bisection.
    let (mut lo, mut hi) = (lowest, highest);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if peak(mid) <= 0.0 { lo = mid } else { hi = mid }
    }
    Some(lo)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The peak by simulating the ramp with small steps.
    fn simulated_peak(y: f64, yd: f64, e: f64, gamma: f64, j: f64) -> f64 {
        let h = 1e-6;
        let (mut p, mut v, mut a, mut peak) = (y, yd, e, y);
        for _ in 0..20_000_000 {
            a = if a > gamma {
                (a - j * h).max(gamma)
            } else {
                (a + j * h).min(gamma)
            };
            p += h * v + 0.5 * h * h * a;
            v += h * a;
            peak = peak.max(p);
            if v < 0.0 && a <= 0.0 && a <= gamma + 1e-12 {
                break;
            }
        }
        peak
    }

    #[test]
    fn the_ramp_peak_agrees_with_a_fine_simulation() {
        for &(y, yd, e, gamma, j) in &[
            (-0.01, 0.5, 5.0, -10.0, 2000.0),
            (-0.01, 0.5, -20.0, -10.0, 2000.0),
            (-0.001, -0.2, 30.0, -5.0, 500.0),
            (-0.05, 1.0, 0.0, -2.0, 100.0),
            (0.0, 0.0, -1.0, -10.0, 1000.0),
        ] {
            let exact = phi_ramp2(y, yd, e, gamma, j);
            let sim = simulated_peak(y, yd, e, gamma, j);
            assert!(
                (exact - sim).abs() < 1e-5,
                "({y}, {yd}, {e}, {gamma}, {j}): {exact} against {sim}"
            );
        }
    }

    #[test]
    fn the_bound_keeps_the_peak_at_zero_and_is_below_the_immediate_braking_bound() {
        let row = Row::new2(-0.02, 0.4, -10.0, &[1.0], 0.0);
        let (dt, j) = (0.0005, 2000.0);
        let d = Discretization::ZeroOrderHold;
        let e = ramp_bound(&row, -1e3, 1e3, j, dt, d).unwrap();
        let next = predict(&row, e, dt, d);
        assert!(phi_ramp2(next[0], next[1], e, row.gamma, j).abs() < 1e-9);
        assert!(e < crate::sampled_bound(&row, dt, d));
    }
}
