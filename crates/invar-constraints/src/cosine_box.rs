//! The paper's haptic environment (section V-B): a cuboid whose bottom is a two-dimensional
//! cosine wave, as constraints on the admittance's reference position x_d.

use crate::{Gamma, ParameterError, check};
use invar_supervisor::{MAX_INPUTS, Row};
use serde::Deserialize;

/// Six rows on the position p = x_d (the paper's table with its typos fixed):
///
/// | row | output |
/// |---|---|
/// | lower x₁ | y₁ = −x₁ + x1_min |
/// | upper x₁ | y₂ = x₁ − x1_max |
/// | lower x₂ | y₃ = −x₂ + x2_min |
/// | upper x₂ | y₄ = x₂ − x2_max (the paper prints `+ ŷ₄`) |
/// | upper x₃ | y₅ = x₃ − x3_max (the paper prints `x_{d,2}`) |
/// | cosine floor | y₆ = −x₃ + floor + μ cos(ω₁(x₁ − x1_min)) + ν cos(ω₂(x₂ − x2_min)) |
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxCosineFloor {
    /// Lower x₁ limit (m).
    pub x1_min: f64,
    /// Upper x₁ limit (m).
    pub x1_max: f64,
    /// Lower x₂ limit (m).
    pub x2_min: f64,
    /// Upper x₂ limit (m).
    pub x2_max: f64,
    /// Upper x₃ limit, the lid (m).
    pub x3_max: f64,
    /// Mean height of the floor, ŷ₆ (m).
    pub floor: f64,
    /// Amplitude μ of the cosine along x₁ (m).
    pub mu: f64,
    /// Amplitude ν of the cosine along x₂ (m).
    pub nu: f64,
    /// Spatial frequency ω₁ along x₁ (rad/m).
    pub omega1: f64,
    /// Spatial frequency ω₂ along x₂ (rad/m).
    pub omega2: f64,
    /// γ for all rows or per row (m/s²); the paper uses 40 in magnitude.
    pub gamma: Gamma,
}

impl BoxCosineFloor {
    /// Row names, in row order.
    pub const NAMES: [&'static str; 6] = [
        "lower_x1",
        "upper_x1",
        "lower_x2",
        "upper_x2",
        "upper_x3",
        "cosine_floor",
    ];

    /// Checks the parameters (finite, non-empty box, floor below the lid) and resolves γ.
    pub fn validate(&self) -> Result<[f64; 6], ParameterError> {
        let all = [
            self.x1_min,
            self.x1_max,
            self.x2_min,
            self.x2_max,
            self.x3_max,
            self.floor,
            self.mu,
            self.nu,
            self.omega1,
            self.omega2,
        ];
        check(
            all.iter().all(|v| v.is_finite()),
            "box-cosine-floor",
            "all parameters must be finite",
        )?;
        check(
            self.x1_min < self.x1_max,
            "x1_min",
            format!("{} must be below x1_max {}", self.x1_min, self.x1_max),
        )?;
        check(
            self.x2_min < self.x2_max,
            "x2_min",
            format!("{} must be below x2_max {}", self.x2_min, self.x2_max),
        )?;
        let top_of_floor = self.floor + self.mu.abs() + self.nu.abs();
        check(
            top_of_floor < self.x3_max,
            "floor",
            format!("the floor reaches {top_of_floor}, above the lid x3_max {}", self.x3_max),
        )?;
        self.gamma.resolve::<6>()
    }

    /// The floor height at (x₁, x₂).
    pub fn floor_height(&self, x1: f64, x2: f64) -> f64 {
        self.floor
            + self.mu * (self.omega1 * (x1 - self.x1_min)).cos()
            + self.nu * (self.omega2 * (x2 - self.x2_min)).cos()
    }

    /// The exact signed distance from `p` to the cosine floor's surface x₃ = floor(x₁, x₂),
    /// positive below it (outside the set, as y₆): Newton's method on the closest point of
    /// the surface, from the point straight above or below `p`. `None` where it does not
    /// settle (far above a trough, where the closest point is not unique).
    pub fn floor_distance(&self, p: [f64; 3]) -> Option<f64> {
        let (mut u1, mut u2) = (p[0], p[1]);
        for _ in 0..32 {
            let (s1, c1) = (self.omega1 * (u1 - self.x1_min)).sin_cos();
            let (s2, c2) = (self.omega2 * (u2 - self.x2_min)).sin_cos();
            let e = self.floor + self.mu * c1 + self.nu * c2 - p[2];
            let (f1, f2) = (-self.mu * self.omega1 * s1, -self.nu * self.omega2 * s2);
            let (f11, f22) = (
                -self.mu * self.omega1 * self.omega1 * c1,
                -self.nu * self.omega2 * self.omega2 * c2,
            );
            // ∇ and ∇² of ½|u − p|² + ½ e².
            let (g1, g2) = (u1 - p[0] + e * f1, u2 - p[1] + e * f2);
            let (h11, h12, h22) = (1.0 + f1 * f1 + e * f11, f1 * f2, 1.0 + f2 * f2 + e * f22);
            let det = h11 * h22 - h12 * h12;
            if !(h11 > 0.0 && det > 0.0) {
                return None;
            }
            let (d1, d2) = ((h22 * g1 - h12 * g2) / det, (h11 * g2 - h12 * g1) / det);
            u1 -= d1;
            u2 -= d2;
            if d1.abs().max(d2.abs()) < 1e-15 {
                let e = self.floor_height(u1, u2) - p[2];
                let d = ((u1 - p[0]).powi(2) + (u2 - p[1]).powi(2) + e * e).sqrt();
                let above = self.floor_height(p[0], p[1]) < p[2];
                return Some(if above { -d } else { d });
            }
        }
        None
    }

    /// Per row, y × scale = the exact signed distance outside the row's surface: 1 for the
    /// planes; for the cosine floor [`BoxCosineFloor::floor_distance`] / y₆ where y₆ is clear of
    /// rounding (|y₆| > 1e-9 m), else the first-order 1/‖∇h₆‖ (exact to O(y₆² κ), κ = μω²).
    pub fn distance_scales(&self, p: [f64; 3], y6: f64, grad6: &[f64]) -> [f64; 6] {
        let first_order = 1.0 / (grad6[0] * grad6[0] + grad6[1] * grad6[1] + grad6[2] * grad6[2]).sqrt();
        let floor = match self.floor_distance(p) {
            Some(d) if y6.abs() > 1e-9 && d / y6 > 0.0 => d / y6,
            _ => first_order,
        };
        [1.0, 1.0, 1.0, 1.0, 1.0, floor]
    }

    /// Writes the six rows at position `p`, velocity `v` into `out` (hand-written derivatives).
    pub fn rows(&self, gamma: &[f64; 6], p: [f64; 3], v: [f64; 3], out: &mut [Row; 6]) {
        let zero = [[0.0; MAX_INPUTS]; MAX_INPUTS];
        out[0].set_position(-p[0] + self.x1_min, &[-1.0, 0.0, 0.0], &zero, &v, gamma[0]);
        out[1].set_position(p[0] - self.x1_max, &[1.0, 0.0, 0.0], &zero, &v, gamma[1]);
        out[2].set_position(-p[1] + self.x2_min, &[0.0, -1.0, 0.0], &zero, &v, gamma[2]);
        out[3].set_position(p[1] - self.x2_max, &[0.0, 1.0, 0.0], &zero, &v, gamma[3]);
        out[4].set_position(p[2] - self.x3_max, &[0.0, 0.0, 1.0], &zero, &v, gamma[4]);
        let (s1, c1) = (self.omega1 * (p[0] - self.x1_min)).sin_cos();
        let (s2, c2) = (self.omega2 * (p[1] - self.x2_min)).sin_cos();
        let h = -p[2] + self.floor + self.mu * c1 + self.nu * c2;
        let grad = [-self.mu * self.omega1 * s1, -self.nu * self.omega2 * s2, -1.0];
        let mut hess = zero;
        hess[0][0] = -self.mu * self.omega1 * self.omega1 * c1;
        hess[1][1] = -self.nu * self.omega2 * self.omega2 * c2;
        out[5].set_position(h, &grad, &hess, &v, gamma[5]);
    }
}
