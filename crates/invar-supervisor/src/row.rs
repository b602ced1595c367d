//! One constraint row as the supervisor sees it.

use crate::MAX_INPUTS;
use crate::prefix::copy_prefix;

/// A constraint hᵢ(x) ≤ 0 at the current state: y and its derivatives below the relative degree
/// r, the design parameter γ, and y⁽ʳ⁾ = b + aᵀu.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// y, ẏ, ÿ: the first `degree` entries are used.
    pub y: [f64; 3],
    /// Relative degree r (1, 2 or 3).
    pub degree: u8,
    /// γ: 0 for r = 1, negative for r ≥ 2 (the braking bound on y⁽ʳ⁾).
    pub gamma: f64,
    /// aᵢ = L_g L_f^{r−1} h: the input gain of y⁽ʳ⁾ (entries beyond the input count are ignored).
    pub a: [f64; MAX_INPUTS],
    /// bᵢ = L_f^r h: the drift of y⁽ʳ⁾.
    pub b: f64,
    /// For a position constraint y = h(p) on a double integrator p̈ = u (r = 2): the velocity and
    /// Hessian of h, which let the sampled mode predict y and ẏ one tick ahead exactly (for
    /// quadratic h; to second order in the step otherwise) instead of holding (a, b) constant.
    pub double_integrator: Option<DoubleIntegratorTerms>,
}

/// Second-order data of a double-integrator position constraint y = h(p): ẏ = ∇hᵀv,
/// ÿ = ∇hᵀu + vᵀ∇²h v. Aligned to a cache line, the velocity first (2 lines), so that each of
/// the Hessian's rows begins a line: a row's first entries (all an `m`-input reader uses) then
/// touch the fewest lines.
#[repr(C, align(64))]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DoubleIntegratorTerms {
    /// The velocity v of the supervised double integrator.
    pub velocity: [f64; MAX_INPUTS],
    /// The Hessian ∇²h at the current position (row-major, symmetric).
    pub hessian: [[f64; MAX_INPUTS]; MAX_INPUTS],
}

/// ẏ = ∇hᵀv and b = vᵀ∇²h v of a position row over its first `m` inputs, in the one order
/// every writer of such a row uses ([`Row::set_position`], `abi::position_into_abi`).
pub(crate) fn position_rates(
    gradient: &[f64],
    hessian: &[[f64; MAX_INPUTS]; MAX_INPUTS],
    velocity: &[f64],
    m: usize,
) -> (f64, f64) {
    let (mut yd, mut b) = (0.0, 0.0);
    for i in 0..m {
        let vi = velocity[i];
        yd += gradient[i] * vi;
        b += (0..m).map(|j| vi * hessian[i][j] * velocity[j]).sum::<f64>();
    }
    (yd, b)
}

impl Row {
    fn gain(a: &[f64]) -> [f64; MAX_INPUTS] {
        let mut out = [0.0; MAX_INPUTS];
        for (o, v) in out.iter_mut().zip(a) {
            *o = *v;
        }
        out
    }

    /// A relative-degree-1 row: y, and ẏ = b + aᵀu.
    pub fn new1(y: f64, a: &[f64], b: f64) -> Row {
        Row {
            y: [y, 0.0, 0.0],
            degree: 1,
            gamma: 0.0,
            a: Row::gain(a),
            b,
            double_integrator: None,
        }
    }

    /// [`Row::new1`] written in place: the same row, without building and moving a new one (a
    /// set rewrites its rows every tick).
    pub fn set1(&mut self, y: f64, a: &[f64], b: f64) {
        self.y = [y, 0.0, 0.0];
        self.degree = 1;
        self.gamma = 0.0;
        self.a = Row::gain(a);
        self.b = b;
        self.double_integrator = None;
    }

    /// A relative-degree-2 row: y, ẏ, γ < 0, and ÿ = b + aᵀu.
    pub fn new2(y: f64, yd: f64, gamma: f64, a: &[f64], b: f64) -> Row {
        Row {
            y: [y, yd, 0.0],
            degree: 2,
            gamma,
            a: Row::gain(a),
            b,
            double_integrator: None,
        }
    }

    /// A relative-degree-3 row: y, ẏ, ÿ, γ < 0, and y⃛ = b + aᵀu.
    pub fn new3(y: [f64; 3], gamma: f64, a: &[f64], b: f64) -> Row {
        Row {
            y,
            degree: 3,
            gamma,
            a: Row::gain(a),
            b,
            double_integrator: None,
        }
    }

    /// A double-integrator position row from h(p), ∇h(p), ∇²h(p) and the velocity v (first `m`
    /// entries used): y = h, ẏ = ∇hᵀv, a = ∇h, b = vᵀ∇²h v, with the terms for exact sampling.
    pub fn position(
        h: f64,
        gradient: &[f64],
        hessian: &[[f64; MAX_INPUTS]; MAX_INPUTS],
        velocity: &[f64],
        gamma: f64,
    ) -> Row {
        let mut row = Row::new1(0.0, &[], 0.0);
        row.set_position(h, gradient, hessian, velocity, gamma);
        row
    }

    /// [`Row::position`] written in place: the same row, without building and moving a new one
    /// (a set rewrites its rows every tick). Only the first `m` entries of the velocity and the
    /// `m` × `m` block of the Hessian are written, which is all a reader of an `m`-input row
    /// uses; the rest is zero when the terms are new here and otherwise left as it was.
    pub fn set_position(
        &mut self,
        h: f64,
        gradient: &[f64],
        hessian: &[[f64; MAX_INPUTS]; MAX_INPUTS],
        velocity: &[f64],
        gamma: f64,
    ) {
        let m = gradient.len().min(velocity.len()).min(MAX_INPUTS);
        let di = self.double_integrator.get_or_insert(DoubleIntegratorTerms {
            velocity: [0.0; MAX_INPUTS],
            hessian: [[0.0; MAX_INPUTS]; MAX_INPUTS],
        });
        for i in 0..m {
            di.velocity[i] = velocity[i];
            copy_prefix(&mut di.hessian[i], &hessian[i], m);
        }
        let (yd, b) = position_rates(gradient, hessian, velocity, m);
        self.y = [h, yd, 0.0];
        self.degree = 2;
        self.gamma = gamma;
        self.a = [0.0; MAX_INPUTS];
        copy_prefix(&mut self.a, gradient, m);
        self.b = b;
    }

    /// [`Row::set_position`] for a plane (∇²h = 0): y = h, ẏ = ∇hᵀv, a = ∇h, b = 0. Only the
    /// velocity's first `m` entries are written; the Hessian stays as it was, which is zero when
    /// the terms are new here or every earlier call on this row was a plane's.
    pub fn set_plane(&mut self, h: f64, gradient: &[f64], velocity: &[f64], gamma: f64) {
        let m = gradient.len().min(velocity.len()).min(MAX_INPUTS);
        let di = self.double_integrator.get_or_insert(DoubleIntegratorTerms {
            velocity: [0.0; MAX_INPUTS],
            hessian: [[0.0; MAX_INPUTS]; MAX_INPUTS],
        });
        copy_prefix(&mut di.velocity, velocity, m);
        let yd = (0..m).map(|i| gradient[i] * velocity[i]).sum::<f64>();
        self.y = [h, yd, 0.0];
        self.degree = 2;
        self.gamma = gamma;
        self.a = [0.0; MAX_INPUTS];
        copy_prefix(&mut self.a, gradient, m);
        self.b = 0.0;
    }

    /// Φ of this row (see [`crate::phi::phi`]).
    pub fn phi(&self) -> f64 {
        crate::phi::phi(self.degree, &self.y, self.gamma)
    }

    /// True when some derivative y⁽ʲ⁾, 1 ≤ j < r, is positive (the second half of (10)).
    pub fn rising(&self) -> bool {
        self.y[1..self.degree as usize].iter().any(|&d| d > 0.0)
    }

    /// y⁽ʳ⁾ under input u.
    pub fn output_rate(&self, u: &[f64]) -> f64 {
        self.b + self.a.iter().zip(u).map(|(a, u)| a * u).sum::<f64>()
    }
}
