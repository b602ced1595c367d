//! The paper's trajectory-supervision workspace (eq. 20): a 90° segment of a cylindrical wall.

use crate::{Gamma, ParameterError, check};
use invar_supervisor::{MAX_INPUTS, Row};
use serde::Deserialize;

/// The Hessians of the sector's rows: zero for the planes, ±2 on x, y for the radius rows.
const ZERO: [[f64; MAX_INPUTS]; MAX_INPUTS] = [[0.0; MAX_INPUTS]; MAX_INPUTS];
const RADIAL: [[f64; MAX_INPUTS]; MAX_INPUTS] = {
    let mut h = ZERO;
    h[0][0] = 2.0;
    h[1][1] = 2.0;
    h
};
const INWARD: [[f64; MAX_INPUTS]; MAX_INPUTS] = {
    let mut h = ZERO;
    h[0][0] = -2.0;
    h[1][1] = -2.0;
    h
};

/// Six rows on the tool position p = (x₁, x₂, x₃) of a Cartesian double integrator:
///
/// | row | output |
/// |---|---|
/// | left wall | y₁ = −x₁ + x1_min |
/// | right wall | y₂ = −x₂ + x2_min |
/// | top wall | y₃ = x₃ − z_max |
/// | bottom wall | y₄ = −x₃ + z_min |
/// | inner radius | y₅ = −r² + r_min² |
/// | outer radius | y₆ = r² − r_max² |
///
/// with r² = (x₁ − c₁)² + (x₂ − c₂)² about the cylinder axis c (the robot's base axis). The
/// radius rows are in m², so their γ is in m²/s² (ÿ of r² ≈ 2r × the radial acceleration).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CylinderSector {
    /// The cylinder axis (x₁, x₂), m. Default: the origin.
    #[serde(default)]
    pub center: [f64; 2],
    /// Left wall: x₁ ≥ x1_min (m).
    pub x1_min: f64,
    /// Right wall: x₂ ≥ x2_min (m).
    pub x2_min: f64,
    /// Bottom wall: x₃ ≥ z_min (m).
    pub z_min: f64,
    /// Top wall: x₃ ≤ z_max (m).
    pub z_max: f64,
    /// Inner radius: r ≥ r_min (m).
    pub r_min: f64,
    /// Outer radius: r ≤ r_max (m).
    pub r_max: f64,
    /// γ for all rows or per row (planes in m/s², radii in m²/s²).
    pub gamma: Gamma,
}

impl CylinderSector {
    /// Row names, in row order.
    pub const NAMES: [&'static str; 6] = [
        "left_wall",
        "right_wall",
        "top_wall",
        "bottom_wall",
        "inner_radius",
        "outer_radius",
    ];

    /// Checks the parameters (finite, non-empty set) and resolves γ.
    pub fn validate(&self) -> Result<[f64; 6], ParameterError> {
        let all = [
            self.center[0],
            self.center[1],
            self.x1_min,
            self.x2_min,
            self.z_min,
            self.z_max,
            self.r_min,
            self.r_max,
        ];
        check(
            all.iter().all(|v| v.is_finite()),
            "cylinder-sector",
            "all parameters must be finite",
        )?;
        check(
            self.z_min < self.z_max,
            "z_min",
            format!("{} must be below z_max {}", self.z_min, self.z_max),
        )?;
        check(
            self.r_min >= 0.0 && self.r_min < self.r_max,
            "r_min",
            format!("need 0 ≤ r_min {} < r_max {}", self.r_min, self.r_max),
        )?;
        self.gamma.resolve::<6>()
    }

    /// Writes the six rows at position `p`, velocity `v` into `out` (hand-written derivatives).
    pub fn rows(&self, gamma: &[f64; 6], p: [f64; 3], v: [f64; 3], out: &mut [Row; 6]) {
        let (dx, dy) = (p[0] - self.center[0], p[1] - self.center[1]);
        let r2 = dx * dx + dy * dy;
        out[0].set_position(-p[0] + self.x1_min, &[-1.0, 0.0, 0.0], &ZERO, &v, gamma[0]);
        out[1].set_position(-p[1] + self.x2_min, &[0.0, -1.0, 0.0], &ZERO, &v, gamma[1]);
        out[2].set_position(p[2] - self.z_max, &[0.0, 0.0, 1.0], &ZERO, &v, gamma[2]);
        out[3].set_position(-p[2] + self.z_min, &[0.0, 0.0, -1.0], &ZERO, &v, gamma[3]);
        out[4].set_position(
            -r2 + self.r_min * self.r_min,
            &[-2.0 * dx, -2.0 * dy, 0.0],
            &INWARD,
            &v,
            gamma[4],
        );
        out[5].set_position(
            r2 - self.r_max * self.r_max,
            &[2.0 * dx, 2.0 * dy, 0.0],
            &RADIAL,
            &v,
            gamma[5],
        );
    }

    /// Per row, y × scale = the exact signed distance outside the row's surface: 1 for the
    /// planes, 1/(r + R) for the radius rows (y = ±(r² − R²) = ±(r − R)(r + R)), which stays
    /// finite on the axis, where 1/‖∇h‖ = 1/(2r) does not.
    pub fn distance_scales(&self, p: [f64; 3]) -> [f64; 6] {
        let r = ((p[0] - self.center[0]).powi(2) + (p[1] - self.center[1]).powi(2)).sqrt();
        [1.0, 1.0, 1.0, 1.0, 1.0 / (r + self.r_min), 1.0 / (r + self.r_max)]
    }

    /// The outputs in metres (signed distance outside each surface), for reports.
    pub fn violations_m(&self, p: [f64; 3]) -> [f64; 6] {
        let r = ((p[0] - self.center[0]).powi(2) + (p[1] - self.center[1]).powi(2)).sqrt();
        [
            self.x1_min - p[0],
            self.x2_min - p[1],
            p[2] - self.z_max,
            self.z_min - p[2],
            self.r_min - r,
            r - self.r_max,
        ]
    }
}
