//! Invariance functions Φ(y, ẏ, …; γ): the largest value y reaches when y⁽ʳ⁾ is held at γ from
//! now on (paper eq. 6 for r = 1, 2; the same construction for r = 3). G = {Φ ≤ 0}.

/// Φ for r = 1: y.
pub fn phi1(y: f64) -> f64 {
    y
}

/// Φ for r = 2 (eq. 6): y if ẏ ≤ 0, else y − ẏ²/(2γ) (γ < 0).
pub fn phi2(y: f64, yd: f64, gamma: f64) -> f64 {
    if yd <= 0.0 { y } else { y - yd * yd / (2.0 * gamma) }
}

/// Φ for r = 3: with g = |γ|, a = ÿ, s = √(a² + 2gẏ), the peak of y(t) = y + ẏt + at²/2 − gt³/6
/// over t ≥ 0 is at t* = (a + s)/g and exceeds y by (a + s)²(2s − a)/(6g²) when a² + 2gẏ ≥ 0,
/// a + s > 0 and 2s ≥ a; otherwise y itself is the supremum.
pub fn phi3(y: f64, yd: f64, ydd: f64, gamma: f64) -> f64 {
    let g = gamma.abs();
    let disc = ydd * ydd + 2.0 * g * yd;
    if disc < 0.0 {
        return y;
    }
    let s = disc.sqrt();
    if ydd + s > 0.0 && 2.0 * s >= ydd {
        y + (ydd + s).powi(2) * (2.0 * s - ydd) / (6.0 * g * g)
    } else {
        y
    }
}

/// Φ for relative degree `degree` from y and its derivatives `d = [y, ẏ, ÿ]`.
pub fn phi(degree: u8, d: &[f64; 3], gamma: f64) -> f64 {
    match degree {
        1 => phi1(d[0]),
        2 => phi2(d[0], d[1], gamma),
        _ => phi3(d[0], d[1], d[2], gamma),
    }
}
