//! Clamped cubic splines through waypoints: the paths of reference and operator plugins
//! (re-exported as `invar_sdk::spline`) and of moving obstacles (`invar-geometry`).

/// Waypoints that make no path.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SplineError {
    /// Fewer than two.
    #[error("need at least 2 waypoints, got {0}")]
    TooFew(usize),
    /// A NaN or an infinity.
    #[error("values must be finite")]
    NotFinite,
    /// Waypoint `index` is not after the one before it.
    #[error("times must increase strictly (waypoint {index} at t = {t} after t = {before})")]
    Times {
        /// Its index.
        index: usize,
        /// Its time.
        t: f64,
        /// The time before it.
        before: f64,
    },
}

/// One axis of a clamped cubic spline: knots t, values y, second derivatives m.
#[derive(Debug, Clone)]
pub struct Spline {
    t: Vec<f64>,
    y: Vec<f64>,
    m: Vec<f64>,
}

impl Spline {
    /// The clamped cubic spline (y'(t₀) = y'(t_n) = 0) through (tᵢ, yᵢ); t strictly increasing,
    /// at least two knots.
    pub fn clamped(t: &[f64], y: &[f64]) -> Spline {
        let n = t.len();
        // Tridiagonal system for the second derivatives (Thomas algorithm).
        let mut a = vec![0.0; n];
        let mut b = vec![0.0; n];
        let mut c = vec![0.0; n];
        let mut d = vec![0.0; n];
        let h: Vec<f64> = (0..n - 1).map(|i| t[i + 1] - t[i]).collect();
        b[0] = h[0] / 3.0;
        c[0] = h[0] / 6.0;
        d[0] = (y[1] - y[0]) / h[0];
        for i in 1..n - 1 {
            a[i] = h[i - 1] / 6.0;
            b[i] = (h[i - 1] + h[i]) / 3.0;
            c[i] = h[i] / 6.0;
            d[i] = (y[i + 1] - y[i]) / h[i] - (y[i] - y[i - 1]) / h[i - 1];
        }
        a[n - 1] = h[n - 2] / 6.0;
        b[n - 1] = h[n - 2] / 3.0;
        d[n - 1] = -(y[n - 1] - y[n - 2]) / h[n - 2];
        for i in 1..n {
            let w = a[i] / b[i - 1];
            b[i] -= w * c[i - 1];
            d[i] -= w * d[i - 1];
        }
        let mut m = vec![0.0; n];
        m[n - 1] = d[n - 1] / b[n - 1];
        for i in (0..n - 1).rev() {
            m[i] = (d[i] - c[i] * m[i + 1]) / b[i];
        }
        Spline {
            t: t.to_vec(),
            y: y.to_vec(),
            m,
        }
    }

    /// Value, first and second derivative at time `s`.
    pub fn eval(&self, s: f64) -> [f64; 3] {
        let n = self.t.len();
        if s <= self.t[0] {
            return [self.y[0], 0.0, 0.0];
        }
        if s >= self.t[n - 1] {
            return [self.y[n - 1], 0.0, 0.0];
        }
        let i = self.t.partition_point(|&k| k <= s).saturating_sub(1).min(n - 2);
        let h = self.t[i + 1] - self.t[i];
        let (a, b) = ((self.t[i + 1] - s) / h, (s - self.t[i]) / h);
        let (m0, m1) = (self.m[i], self.m[i + 1]);
        let value = a * self.y[i] + b * self.y[i + 1] + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * h * h / 6.0;
        let slope =
            (self.y[i + 1] - self.y[i]) / h - (3.0 * a * a - 1.0) * h / 6.0 * m0 + (3.0 * b * b - 1.0) * h / 6.0 * m1;
        let curvature = a * m0 + b * m1;
        [value, slope, curvature]
    }
}

/// A path in ℝ³ through timed waypoints [t, x, y, z]: one clamped spline per axis.
#[derive(Debug, Clone)]
pub struct Path3 {
    axes: [Spline; 3],
}

impl Path3 {
    /// The path through `waypoints` ([t, x, y, z], at least two, strictly increasing t).
    pub fn through(waypoints: &[[f64; 4]]) -> Result<Path3, SplineError> {
        if waypoints.len() < 2 {
            return Err(SplineError::TooFew(waypoints.len()));
        }
        if waypoints.iter().flatten().any(|v| !v.is_finite()) {
            return Err(SplineError::NotFinite);
        }
        if let Some(i) = (1..waypoints.len()).find(|&i| waypoints[i][0] <= waypoints[i - 1][0]) {
            return Err(SplineError::Times {
                index: i,
                t: waypoints[i][0],
                before: waypoints[i - 1][0],
            });
        }
        let t: Vec<f64> = waypoints.iter().map(|p| p[0]).collect();
        let axis = |k: usize| Spline::clamped(&t, &waypoints.iter().map(|p| p[k + 1]).collect::<Vec<_>>());
        Ok(Path3 {
            axes: [axis(0), axis(1), axis(2)],
        })
    }

    /// Position, velocity and acceleration at time `s`.
    pub fn eval(&self, s: f64) -> [[f64; 3]; 3] {
        let mut out = [[0.0; 3]; 3];
        for k in 0..3 {
            let e = self.axes[k].eval(s);
            for d in 0..3 {
                out[d][k] = e[d];
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::Spline;

    #[test]
    fn clamped_spline_interpolates_with_zero_end_slopes_and_matches_its_derivatives() {
        let t = [0.0, 1.0, 2.5, 3.0];
        let y = [0.0, 1.0, -0.5, 0.2];
        let s = Spline::clamped(&t, &y);
        for (ti, yi) in t.iter().zip(&y) {
            assert!((s.eval(*ti)[0] - yi).abs() < 1e-12);
        }
        assert!(s.eval(1e-9)[1].abs() < 1e-6 && s.eval(3.0 - 1e-9)[1].abs() < 1e-6);
        let h = 1e-6;
        for x in [0.3, 1.2, 2.0, 2.9] {
            let [_, v, a] = s.eval(x);
            let fd_v = (s.eval(x + h)[0] - s.eval(x - h)[0]) / (2.0 * h);
            let fd_a = (s.eval(x + h)[1] - s.eval(x - h)[1]) / (2.0 * h);
            assert!(
                (v - fd_v).abs() < 1e-6 && (a - fd_a).abs() < 1e-5,
                "at {x}: {v} {fd_v} {a} {fd_a}"
            );
        }
        // C²: second derivative continuous at interior knots.
        for k in [1.0, 2.5] {
            assert!((s.eval(k - 1e-9)[2] - s.eval(k + 1e-9)[2]).abs() < 1e-6);
        }
    }
}
