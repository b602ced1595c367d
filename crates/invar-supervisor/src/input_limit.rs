//! What the actuators deliver, as two-sided bounds on u: `lower ≤ gᵀu ≤ upper`. A joint's
//! torque τᵢ = gᵀu + cᵢ (computed torque, resolved acceleration control: affine in u at a
//! given state) within ±τ_max and within its last value ± the rate limit · dt is one such bound.

use crate::MAX_INPUTS;

/// Most [`InputLimit`]s one step takes: one per joint of the largest chain (`invar_abi::MAX_DOF`).
pub const MAX_LIMITS: usize = invar_abi::MAX_DOF;

/// One two-sided bound on the input: `lower ≤ gᵀu ≤ upper` (either side may be infinite).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InputLimit {
    /// The normal on u (`inputs` entries used).
    pub g: [f64; MAX_INPUTS],
    /// Lower bound on gᵀu.
    pub lower: f64,
    /// Upper bound on gᵀu.
    pub upper: f64,
    /// The most gᵀu may change per tick (a rate limit · dt; ∞ for none). With
    /// [`crate::SupervisorConfig::input_step`] it narrows the ramp at which rows plan braking
    /// ([`crate::ramp`]).
    pub step: f64,
}

impl InputLimit {
    /// No bound: zero normal, infinite bounds.
    pub const NONE: InputLimit = InputLimit {
        g: [0.0; MAX_INPUTS],
        lower: f64::NEG_INFINITY,
        upper: f64::INFINITY,
        step: f64::INFINITY,
    };

    /// Whether the bound is well formed for `m` inputs: finite normal, no NaN bound,
    /// lower ≤ upper, a positive step.
    pub(crate) fn is_valid(&self, m: usize) -> bool {
        self.g[..m].iter().all(|v| v.is_finite())
            && !self.lower.is_nan()
            && !self.upper.is_nan()
            && self.lower <= self.upper
            && self.step > 0.0
    }

    /// The bound's two halfspaces aᵀu ≤ c that constrain u: `(a, c)` for the upper side and
    /// for the lower side (as −gᵀu ≤ −lower), each `None` when that side is infinite or the
    /// normal is zero (then u does not change gᵀu).
    pub(crate) fn halfspaces(&self, m: usize) -> [Option<([f64; MAX_INPUTS], f64)>; 2] {
        if self.g[..m].iter().all(|v| *v == 0.0) {
            return [None, None];
        }
        let mut neg = [0.0; MAX_INPUTS];
        for (n, g) in neg.iter_mut().zip(&self.g).take(m) {
            *n = -g;
        }
        [
            self.upper.is_finite().then_some((self.g, self.upper)),
            self.lower.is_finite().then_some((neg, -self.lower)),
        ]
    }
}
