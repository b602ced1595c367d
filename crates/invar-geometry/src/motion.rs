//! How an obstacle moves: not at all, at a constant velocity, or along a clamped spline
//! through timed waypoints (at rest at its ends). Translation only.

use invar_spline::Path3;
use nalgebra::Vector3;

/// An obstacle's translation over time.
#[derive(Debug, Clone)]
pub enum Motion {
    /// Fixed.
    Fixed,
    /// p(t) = p₀ + v t (m/s).
    Velocity(Vector3<f64>),
    /// A clamped cubic spline through `[t, x, y, z]` waypoints (s, m); before the first and
    /// after the last it rests there.
    Spline(Path3),
}

impl Motion {
    /// Position offset from the obstacle's own position (spline: the position itself, see
    /// [`Motion::absolute`]), velocity and acceleration at time `t` (s).
    pub fn at(&self, t: f64) -> [Vector3<f64>; 3] {
        match self {
            Motion::Fixed => [Vector3::zeros(); 3],
            Motion::Velocity(v) => [v * t, *v, Vector3::zeros()],
            Motion::Spline(path) => path.eval(t).map(Vector3::from),
        }
    }

    /// Whether [`Motion::at`]'s position is absolute rather than an offset.
    pub fn absolute(&self) -> bool {
        matches!(self, Motion::Spline(_))
    }

    /// Whether it moves at all.
    pub fn moves(&self) -> bool {
        !matches!(self, Motion::Fixed)
    }
}
