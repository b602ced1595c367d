//! Rows of a position constraint h(p) ≤ 0 on the double integrator p̈ = u, by automatic
//! differentiation.

use invar_supervisor::{MAX_INPUTS, Row};
use nalgebra::SVector;
use num_dual::{Dual2SVec64, DualNum, hessian};

/// A position constraint h(p) ≤ 0 with p ∈ ℝ³, written once for any dual-number type.
pub trait PositionConstraint {
    /// h at p. Generic so that plain `f64` evaluates it and dual numbers differentiate it.
    fn h<D: DualNum<Primitive = f64> + Copy>(&self, p: [D; 3]) -> D;
}

/// The relative-degree-2 row of `c` at position `p` and velocity `v`: y = h, ẏ = ∇hᵀv,
/// a = ∇h, b = vᵀ∇²h v, with the Hessian attached for exact sampled prediction.
pub fn position_row<C: PositionConstraint>(c: &C, p: [f64; 3], v: [f64; 3], gamma: f64) -> Row {
    let (h, g, hess) = hessian(
        |x: SVector<Dual2SVec64<3>, 3>| c.h([x[0], x[1], x[2]]),
        &SVector::from(p),
    );
    let mut h2 = [[0.0; MAX_INPUTS]; MAX_INPUTS];
    for i in 0..3 {
        for j in 0..3 {
            h2[i][j] = hess[(i, j)];
        }
    }
    Row::position(h, &[g[0], g[1], g[2]], &h2, &v, gamma)
}
