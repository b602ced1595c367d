//! Constraint sets for the invariance supervisor.
//!
//! - [`position_row`]: an author writes h(p) once, generic over a dual-number type; the helper
//!   derives y, ẏ, aᵢ = ∇h and bᵢ = vᵀ∇²h v for the double integrator p̈ = u by automatic
//!   differentiation (num-dual), including the Hessian the sampled mode predicts with.
//! - [`CylinderSector`]: the paper's trajectory-supervision workspace (eq. 20).
//! - [`BoxCosineFloor`]: the paper's haptic cuboid with a two-dimensional cosine floor (the
//!   constraint table of section V-B with its typos fixed).
//! - [`JointLimits`]: joint position and velocity limits for a Cartesian double integrator driven
//!   through resolved acceleration control.
//!
//! - [`Mesh`]: each row's boundary surface (`CylinderSector::surfaces`, `BoxCosineFloor::surfaces`), for drawing.
//!
//! The sets use hand-written derivatives (fast); the tests check them against [`position_row`].
//!
//! ```
//! use invar_constraints::{PositionConstraint, position_row};
//! use num_dual::DualNum;
//! /// Stay inside a sphere of radius 0.5 around the origin: h = |p|² − 0.25.
//! struct Ball;
//! impl PositionConstraint for Ball {
//!     fn h<D: DualNum<Primitive = f64> + Copy>(&self, p: [D; 3]) -> D {
//!         let [x, y, z] = p;
//!         x * x + y * y + z * z - 0.25
//!     }
//! }
//! let row = position_row(&Ball, [0.3, 0.0, 0.4], [1.0, 0.0, 0.0], -10.0);
//! assert!(row.y[0].abs() < 1e-15);            // on the sphere
//! assert!((row.a[0] - 0.6).abs() < 1e-15);    // ∇h = 2p
//! assert!((row.b - 2.0).abs() < 1e-15);       // vᵀ∇²h v = 2|v|²
//! ```

mod autodiff;
mod cosine_box;
mod gamma;
mod joint_limits;
#[cfg(feature = "plugin")]
pub mod joint_space;
#[cfg(feature = "plugin")]
mod plugin;
mod sector;
mod set;
mod surface;

pub use autodiff::{PositionConstraint, position_row};
pub use cosine_box::BoxCosineFloor;
pub use gamma::Gamma;
pub use joint_limits::JointLimits;
#[cfg(feature = "plugin")]
pub use plugin::SetPlugin;
pub use sector::CylinderSector;
pub use set::PositionSet;
pub use surface::{Mesh, polytope_faces};

/// Why a constraint set's parameters were refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{parameter}: {reason}")]
pub struct ParameterError {
    /// The offending parameter (as named in the scene config).
    pub parameter: &'static str,
    /// What is wrong.
    pub reason: String,
}

pub(crate) fn check(ok: bool, parameter: &'static str, reason: impl Into<String>) -> Result<(), ParameterError> {
    if ok {
        Ok(())
    } else {
        Err(ParameterError {
            parameter,
            reason: reason.into(),
        })
    }
}
