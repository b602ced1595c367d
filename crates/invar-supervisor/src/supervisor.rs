//! The supervisor tick: which rows constrain u, with which bound, and the QP that applies them.

use crate::phi::phi;
use crate::qp::{self, Problem, Solution};
use crate::{MAX_INPUTS, MAX_ROWS, Row, SupervisorError};

/// How a sampled-data prediction steps the supervised system over one tick with y⁽ʳ⁾ held.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Discretization {
    /// Exact zero-order hold of the chain of integrators: y⁺ = y + dt ẏ + dt²/2 ÿ + …
    #[default]
    ZeroOrderHold,
    /// Semi-implicit Euler, as rapier integrates a multibody with one substep: the highest
    /// derivative is updated first and each lower one with the updated value.
    SemiImplicitEuler,
}

/// Which rule turns rows into constraints on u.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Mode {
    /// The continuous-time rule (8), y⁽ʳ⁾ ≤ γ, on every row in G⁺ (10) or already violated,
    /// whatever u_nom does, solved exactly. Violates by O(dt) under sampling.
    Exact,
    /// One-step-ahead invariance: every row must satisfy Φ(x⁺) ≤ 0 at the next sample. For
    /// r ≤ 3 this is one halfspace aᵀu ≤ e* − b per row (Φ(x⁺) grows monotonically with aᵀu),
    /// with e* in closed form for r = 1, 2 and by bisection for r = 3, holding the row model
    /// (a, b) over the tick. Curved rows that carry [`crate::DoubleIntegratorTerms`] are then
    /// refined: Φ(x⁺(u)) under the exact one-step prediction of h is linearised at the predicted
    /// input before the solve; after it, a row keeps that tangent where
    /// [`Linearisation::remainder_bound`] proves Φ(x⁺(u)) ≤ 0 to rounding, else it is linearised
    /// at the solution and the QP re-solved (up to three passes). That removes the third-order
    /// residual on curved rows. The refined halfspace's normal is ∇h at the middle of the step, so the correction is
    /// normal to the chord the state travels and does (to second order) no work: a pressed
    /// reference sliding over a curved surface is then passive tick by tick, where the
    /// endpoint gradient would make it gain or lose ½ F ΔxᵀHΔx per tick.
    Sampled {
        /// The tick length (s).
        dt: f64,
        /// How the prediction integrates.
        discretization: Discretization,
    },
    /// The paper literally: active set (10)–(11), closed form (14).
    Paper,
    /// Baseline: high-order control barrier function y⁽ʳ⁾ ≤ −Σ eₖ(α) y⁽ʳ⁻ᵏ⁾ (the chain
    /// ψ₀ = −y, ψₖ = ψ̇ₖ₋₁ + αₖψₖ₋₁ ≥ 0), every row, same exact QP.
    CbfQp {
        /// Class-K gains α₁…α₃ (1/s), positive.
        alpha: [f64; 3],
    },
}

/// Supervisor settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SupervisorConfig {
    /// Number of inputs m (≤ [`MAX_INPUTS`]).
    pub inputs: usize,
    /// The rule.
    pub mode: Mode,
    /// Optional box bounds on u, (lower, upper), added to the QP as rows.
    pub input_bounds: Option<([f64; MAX_INPUTS], [f64; MAX_INPUTS])>,
}

impl Default for SupervisorConfig {
    fn default() -> Self {
        SupervisorConfig {
            inputs: 3,
            mode: Mode::Exact,
            input_bounds: None,
        }
    }
}

/// What one step did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Report {
    /// Rows that entered the QP (bit i = row i).
    pub considered: u64,
    /// Rows whose constraint binds at the solution (positive multiplier).
    pub binding: u64,
    /// Proposition 1 over the binding rows: aᵢᵀaⱼ ≥ 0 for every pair.
    pub proposition1: bool,
    /// All constraints met; false means the output is the least-violation input.
    pub feasible: bool,
    /// QP iterations (summed over solves).
    pub iterations: u32,
    /// QP solves this step (more than one when sampled mode refines its prediction).
    pub solves: u32,
    /// max Φᵢ over all rows at the current state (−∞ without rows).
    pub phi_max: f64,
    /// Whether u differs from u_nom.
    pub corrected: bool,
}

/// The invariance supervisor: configuration plus the warm start carried between ticks.
#[derive(Debug, Clone)]
pub struct Supervisor {
    config: SupervisorConfig,
    /// What carries over from step to step.
    carry: WarmStart,
    problem: Problem,
    solution: Solution,
    /// QP row → constraint row (or `usize::MAX` for bound rows).
    origin: [usize; qp::QP_ROWS],
    /// Constraint rows whose halfspace this step is an exact-prediction tangent.
    linearised: u64,
    /// Per curved row of this step, what [`next_phi_bound`] needs that does not depend on u.
    norms: [RowNorms; MAX_ROWS],
    /// The input this step's first halfspaces were linearised at, the rows whose halfspace is
    /// still that first tangent, and the tangents.
    predicted: [f64; MAX_INPUTS],
    at_prediction: u64,
    tangents: [Linearisation; MAX_ROWS],
}

/// What a [`Supervisor`] carries from one step to the next, so a snapshot can restore it and
/// the following steps repeat bit for bit: the last QP's working set (the warm start), and the
/// last two outputs with the predictor of the next input that fitted best so far (sampled mode
/// linearises its exact one-step prediction at that predicted input first).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WarmStart {
    active: u128,
    /// u of the last two steps, newest first; `known` of them are valid.
    history: [[f64; MAX_INPUTS]; 2],
    known: u8,
    /// 0: the last input; 1: the one before (a period-2 input, e.g. at rest on a curved wall);
    /// 2: their linear extrapolation (a smooth input).
    predictor: u8,
}

impl WarmStart {
    /// Size of [`WarmStart::to_bytes`].
    pub const BYTES: usize = 8 * (3 + 2 * MAX_INPUTS);

    /// Little-endian words: the working set (2), `known` and `predictor` (1), the history.
    pub fn to_bytes(&self) -> [u8; WarmStart::BYTES] {
        let mut w = [0u64; 3 + 2 * MAX_INPUTS];
        w[0] = self.active as u64;
        w[1] = (self.active >> 64) as u64;
        w[2] = self.known as u64 | (self.predictor as u64) << 8;
        for (k, v) in self.history.iter().flatten().enumerate() {
            w[3 + k] = v.to_bits();
        }
        let mut out = [0u8; WarmStart::BYTES];
        for (k, word) in w.iter().enumerate() {
            out[8 * k..8 * k + 8].copy_from_slice(&word.to_le_bytes());
        }
        out
    }

    /// Back from [`WarmStart::to_bytes`]; `None` for a slice of the wrong size or values no
    /// supervisor writes.
    pub fn from_bytes(bytes: &[u8]) -> Option<WarmStart> {
        if bytes.len() != WarmStart::BYTES {
            return None;
        }
        let word = |k: usize| u64::from_le_bytes(bytes[8 * k..8 * k + 8].try_into().expect("8 bytes"));
        let (known, predictor) = ((word(2) & 0xff) as u8, (word(2) >> 8) as u8);
        if known > 2 || predictor > 2 || word(2) >> 16 != 0 {
            return None;
        }
        Some(WarmStart {
            active: word(0) as u128 | (word(1) as u128) << 64,
            history: std::array::from_fn(|h| std::array::from_fn(|k| f64::from_bits(word(3 + h * MAX_INPUTS + k)))),
            known,
            predictor,
        })
    }

    /// The predicted input for this step, if there is a history.
    fn predicted(&self) -> Option<[f64; MAX_INPUTS]> {
        let [last, before] = self.history;
        match (self.known, self.predictor) {
            (0, _) => None,
            (1, _) | (_, 0) => Some(last),
            (_, 1) => Some(before),
            _ => Some(std::array::from_fn(|k| 2.0 * last[k] - before[k])),
        }
    }

    /// Records this step's output `u` (m inputs, zero beyond): picks the predictor that would
    /// have come closest to it, then shifts the history.
    fn record(&mut self, u: &[f64; MAX_INPUTS], m: usize) {
        if self.known == 2 {
            let [last, before] = &self.history;
            // Squared errors of: the last input, the one before, their extrapolation.
            let mut errors = [0.0f64; 3];
            for k in 0..m {
                let (l, b) = (last[k] - u[k], before[k] - u[k]);
                errors[0] += l * l;
                errors[1] += b * b;
                errors[2] += (2.0 * l - b) * (2.0 * l - b);
            }
            self.predictor = (0..3).fold(0, |best, p| if errors[p] < errors[best] { p } else { best }) as u8;
        }
        self.history[1] = self.history[0];
        self.history[0] = *u;
        self.known = (self.known + 1).min(2);
    }
}

impl Supervisor {
    /// What the next step carries over, as bytes (for plugins' `save_state`).
    pub fn save_state(&self) -> [u8; WarmStart::BYTES] {
        self.carry.to_bytes()
    }

    /// Restores [`Supervisor::save_state`].
    pub fn load_state(&mut self, bytes: &[u8]) -> Result<(), SupervisorError> {
        self.carry = WarmStart::from_bytes(bytes)
            .ok_or(SupervisorError::State("not a supervisor's warm start (size or values)"))?;
        Ok(())
    }

    /// Checks the configuration and builds a supervisor.
    pub fn new(config: SupervisorConfig) -> Result<Supervisor, SupervisorError> {
        if config.inputs == 0 || config.inputs > MAX_INPUTS {
            return Err(SupervisorError::Config("inputs must be between 1 and MAX_INPUTS"));
        }
        match config.mode {
            Mode::Sampled { dt, .. } if !(dt.is_finite() && dt > 0.0) => {
                return Err(SupervisorError::Config("sampled mode needs a positive finite dt"));
            }
            Mode::CbfQp { alpha } if alpha.iter().any(|a| !(a.is_finite() && *a > 0.0)) => {
                return Err(SupervisorError::Config("CBF gains must be positive and finite"));
            }
            _ => {}
        }
        if let Some((lo, hi)) = config.input_bounds {
            let m = config.inputs;
            if lo[..m].iter().chain(&hi[..m]).any(|v| v.is_nan()) || lo[..m].iter().zip(&hi[..m]).any(|(l, h)| l > h) {
                return Err(SupervisorError::Config("input bounds must satisfy lower ≤ upper"));
            }
        }
        Ok(Supervisor {
            config,
            carry: WarmStart::default(),
            problem: Problem::default(),
            solution: Solution::default(),
            origin: [usize::MAX; qp::QP_ROWS],
            linearised: 0,
            norms: [RowNorms::default(); MAX_ROWS],
            predicted: [0.0; MAX_INPUTS],
            at_prediction: 0,
            tangents: [Linearisation::default(); MAX_ROWS],
        })
    }

    /// The configuration.
    pub fn config(&self) -> &SupervisorConfig {
        &self.config
    }

    /// Forgets the warm start (e.g. after the constraint set changed its rows).
    pub fn reset(&mut self) {
        self.carry = WarmStart::default();
    }

    /// The QP of the last step (for inspection and tests).
    pub fn last_problem(&self) -> &Problem {
        &self.problem
    }

    /// The multiplier of constraint row `i` in the last step (0 if it did not bind).
    pub fn multiplier(&self, i: usize) -> f64 {
        (0..self.problem.k)
            .find(|&q| self.origin[q] == i)
            .map_or(0.0, |q| self.solution.lambda[q])
    }

    /// One warm-started QP solve, counted in the report.
    fn solve(&mut self, u_nom: &[f64], report: &mut Report) {
        qp::solve(&self.problem, u_nom, self.carry.active, &mut self.solution);
        self.carry.active = self.solution.active;
        report.solves += 1;
        report.iterations += self.solution.iterations;
    }

    /// Replaces the halfspaces of double-integrator rows by Φ(x⁺(u)) ≤ 0 linearised at `at`:
    /// before the solve (`after_solve = false`, `at` the predicted input) all that may bind;
    /// after it (`at` the solution) only those that bind or would be violated. Returns whether
    /// some row's Φ(x⁺(at)) exceeds 0 beyond rounding (a re-solve is owed).
    #[inline(always)]
    fn relinearise(&mut self, rows: &[Row], curved: u64, at: &[f64], s: &Sampling, after_solve: bool) -> bool {
        let m = at.len();
        let mut violated = false;
        // QP rows (constraint rows come first, so q < 64) that got a new tangent.
        let mut fresh = 0u64;
        // |at − the predicted input|₂ ≤ its 1-norm: how far the first tangents are from here.
        let distance: f64 = (0..m).map(|k| (at[k] - self.predicted[k]).abs()).sum();
        let at_norm = at.iter().map(|v| v * v).sum::<f64>().sqrt();
        for q in 0..self.problem.k {
            let i = self.origin[q];
            if i == usize::MAX || curved & (1 << i) == 0 {
                continue;
            }
            // A row that provably meets Φ(x⁺(at)) ≤ 0 keeps its halfspace: no exact prediction
            // needed. Binding rows always get one, so that the solve uses their tangent. (The
            // choice depends only on this step and on what a snapshot carries.)
            // Before the solve, rows of the last step's working set count as binding.
            let binding = if after_solve {
                self.solution.lambda[q] > 0.0
            } else {
                self.carry.active & (1 << q) != 0
            };
            let scale = 1e-11 * (1.0 + rows[i].y[0].abs());
            // Still on its tangent at the prediction: Φ(x⁺(at)) ≤ (gᵀat − c) + the remainder.
            // Provably within rounding of the set, the tangent stands.
            if after_solve
                && self.at_prediction & (1 << i) != 0
                && self.problem.residual(q, at) + self.tangents[i].remainder_bound(distance) <= scale
            {
                continue;
            }
            if !binding && bound_with(&rows[i], &self.norms[i], at, at_norm, s) <= 0.0 {
                continue;
            }
            let Some(t) = linearise(&rows[i], self.norms[i].hessian, at, s) else {
                continue;
            };
            if !after_solve || t.value > -scale || binding {
                violated |= t.value > scale;
                // A row that binds on its held halfspace is re-solved on its exact tangent: the
                // held normal (∇h at the start of the step) lets the correction do work on a
                // curved surface; the tangent's (mid-step) normal does not.
                violated |= binding && self.linearised & (1 << i) == 0;
                self.tangents[i] = t;
                fresh |= 1 << q;
                if after_solve {
                    self.at_prediction &= !(1 << i);
                }
            }
        }
        // Before the solve every new tangent goes in; after it only when a re-solve is owed, so
        // that the problem stays the one whose solution stands (`last_problem`, `multiplier`).
        if after_solve && !violated {
            return false;
        }
        while fresh != 0 {
            let q = fresh.trailing_zeros() as usize;
            fresh &= fresh - 1;
            let i = self.origin[q];
            self.problem.a[q] = qp::prefix(&self.tangents[i].normal, m);
            self.problem.c[q] = self.tangents[i].offset;
            self.linearised |= 1 << i;
            if !after_solve {
                self.at_prediction |= 1 << i;
            }
        }
        violated
    }

    /// Checks the dimensions and u_nom; rows are checked one by one by [`check_row`].
    fn validate(&self, u_nom: &[f64], rows: &[Row], u: &[f64]) -> Result<(), SupervisorError> {
        let m = self.config.inputs;
        if u_nom.len() < m || u.len() < m {
            return Err(SupervisorError::Dimension("u_nom and u need at least `inputs` entries"));
        }
        if rows.len() > MAX_ROWS {
            return Err(SupervisorError::Dimension("more than MAX_ROWS rows"));
        }
        if u_nom[..m].iter().any(|v| !v.is_finite()) {
            return Err(SupervisorError::NonFinite("u_nom"));
        }
        Ok(())
    }

    /// Computes the corrected input `u` from `u_nom` and the rows of this tick.
    ///
    /// Errors only for malformed input (non-finite values, bad dimensions or rows); an
    /// infeasible row set yields the least-violation input and `feasible = false`.
    pub fn step(&mut self, u_nom: &[f64], rows: &[Row], u: &mut [f64]) -> Result<Report, SupervisorError> {
        self.validate(u_nom, rows, u)?;
        // One instance per input count, so that every loop over the inputs has a constant
        // length (`new` checked 1 ≤ inputs ≤ MAX_INPUTS).
        match self.config.inputs {
            1 => self.step_in::<1>(u_nom, rows, u),
            2 => self.step_in::<2>(u_nom, rows, u),
            3 => self.step_in::<3>(u_nom, rows, u),
            4 => self.step_in::<4>(u_nom, rows, u),
            5 => self.step_in::<5>(u_nom, rows, u),
            6 => self.step_in::<6>(u_nom, rows, u),
            7 => self.step_in::<7>(u_nom, rows, u),
            _ => self.step_in::<8>(u_nom, rows, u),
        }
    }

    /// [`Supervisor::step`] for `M` (= `config.inputs`) inputs, after validation.
    fn step_in<const M: usize>(
        &mut self,
        u_nom: &[f64],
        rows: &[Row],
        u: &mut [f64],
    ) -> Result<Report, SupervisorError> {
        let m = M;
        let mut report = Report {
            proposition1: true,
            feasible: true,
            phi_max: f64::NEG_INFINITY,
            ..Report::default()
        };
        // Always built from finite values (dt = 1 outside sampled mode): code hoisted from the
        // sampled branch must never do arithmetic on stale bits, which may be subnormal and
        // cost a microcode assist per operation.
        let (sampled, sampling) = match self.config.mode {
            Mode::Sampled { dt, discretization } => (true, Sampling::new(dt, discretization)),
            _ => (false, Sampling::new(1.0, Discretization::ZeroOrderHold)),
        };
        // Rows whose held model is not exact (sampled mode): double-integrator rows with a
        // curved h.
        let mut curved = 0u64;
        self.problem.clear(m);
        for (i, r) in rows.iter().enumerate() {
            check_row(i, r, m)?;
            let phi_i = r.phi();
            report.phi_max = report.phi_max.max(phi_i);
            // The bound e on y⁽ʳ⁾ = b + aᵀu, if the row constrains u this tick.
            let bound = match self.config.mode {
                Mode::Exact | Mode::Paper => {
                    let in_g_plus = phi_i >= 0.0 && (r.rising() || r.degree == 1);
                    let violated = r.y[0] > 0.0;
                    let keep = match self.config.mode {
                        // (10) and (11): only rows u_nom would drive outwards.
                        Mode::Paper => in_g_plus && r.output_rate(&u_nom[..m]) > r.gamma,
                        _ => in_g_plus || violated,
                    };
                    keep.then_some(r.gamma)
                }
                Mode::Sampled { .. } => {
                    let s = &sampling;
                    if let Some(norms) = RowNorms::of_curved(r, m, s) {
                        self.norms[i] = norms;
                        curved |= 1 << i;
                    }
                    Some(s.bound(r))
                }
                Mode::CbfQp { alpha } => Some(cbf_bound(r, &alpha)),
            };
            if let Some(e) = bound {
                self.origin[self.problem.k] = i;
                self.problem.push(&r.a, e - r.b);
                report.considered |= 1 << i;
            }
        }
        if let Some((lo, hi)) = self.config.input_bounds {
            for d in 0..m {
                let mut e = [0.0; MAX_INPUTS];
                e[d] = 1.0;
                if hi[d].is_finite() {
                    self.origin[self.problem.k] = usize::MAX;
                    self.problem.push(&e, hi[d]);
                }
                e[d] = -1.0;
                if lo[d].is_finite() {
                    self.origin[self.problem.k] = usize::MAX;
                    self.problem.push(&e, -lo[d]);
                }
            }
        }

        if let Mode::Paper = self.config.mode {
            let mut ids = [0usize; qp::QP_ROWS];
            let n = self.problem.k;
            for (j, id) in ids.iter_mut().enumerate().take(n) {
                *id = j;
            }
            // (14) on the rows only; the box bounds are not part of the paper's method.
            let n_rows = (0..n).filter(|&q| self.origin[q] != usize::MAX).count();
            qp::closed_form(&self.problem, &ids[..n_rows], u_nom, u);
            report.binding = report.considered;
            report.feasible = (0..n).all(|q| self.problem.residual(q, u) <= 1e-9 * (1.0 + self.problem.c[q].abs()));
        } else {
            let refine = (sampled && curved != 0).then_some(sampling);
            self.linearised = 0;
            self.at_prediction = 0;
            // Sampled mode starts from the tangent at this tick's predicted input.
            if let (Some(s), Some(at)) = (&refine, self.carry.predicted()) {
                self.predicted = at;
                self.relinearise(rows, curved, &at[..m], s, false);
            }
            self.solve(u_nom, &mut report);
            // Refine until every row meets Φ(x⁺) ≤ 0 under the exact one-step prediction.
            if let Some(s) = &refine {
                for _pass in 0..3 {
                    let current = self.solution.u;
                    if !self.relinearise(rows, curved, &current[..m], s, true) {
                        break;
                    }
                    self.solve(u_nom, &mut report);
                }
            }
            u[..m].copy_from_slice(&self.solution.u[..m]);
            report.feasible = self.solution.feasible;
            for q in 0..self.problem.k {
                if self.solution.lambda[q] > 0.0 && self.origin[q] != usize::MAX {
                    report.binding |= 1 << self.origin[q];
                }
            }
        }
        // Proposition 1 over the binding rows.
        let mut outer = report.binding;
        while outer != 0 {
            let i = outer.trailing_zeros() as usize;
            outer &= outer - 1;
            let mut inner = report.binding & ((1u64 << i) - 1);
            while inner != 0 {
                let j = inner.trailing_zeros() as usize;
                inner &= inner - 1;
                let d: f64 = rows[i].a[..m].iter().zip(&rows[j].a[..m]).map(|(x, y)| x * y).sum();
                if d < 0.0 {
                    report.proposition1 = false;
                }
            }
        }
        report.corrected = u[..m] != u_nom[..m];
        self.carry.record(&qp::prefix(u, m), m);
        Ok(report)
    }
}

/// Row `i` is well formed: relative degree 1–3, finite values, γ of the right sign.
#[inline(always)]
fn check_row(i: usize, r: &Row, m: usize) -> Result<(), SupervisorError> {
    if !(1..=3).contains(&r.degree) {
        return Err(SupervisorError::BadRow {
            row: i,
            reason: "relative degree must be 1, 2 or 3",
        });
    }
    let d = r.degree as usize;
    if r.y[..d].iter().chain(&r.a[..m]).any(|v| !v.is_finite()) || !r.b.is_finite() || !r.gamma.is_finite() {
        return Err(SupervisorError::NonFinite("constraint row"));
    }
    if d >= 2 && r.gamma >= 0.0 {
        return Err(SupervisorError::BadRow {
            row: i,
            reason: "γ must be negative for relative degree 2 and 3",
        });
    }
    if d == 1 && r.gamma > 0.0 {
        return Err(SupervisorError::BadRow {
            row: i,
            reason: "γ must be ≤ 0 for relative degree 1",
        });
    }
    Ok(())
}

/// One tick's sampling constants: dt, its inverse, and κ, the weight of u in the position step
/// δ = dt v + κ dt² u (½ for zero-order hold, 1 for semi-implicit Euler).
#[derive(Debug, Clone, Copy)]
struct Sampling {
    dt: f64,
    inv_dt: f64,
    kappa: f64,
    discretization: Discretization,
}

impl Sampling {
    fn new(dt: f64, discretization: Discretization) -> Sampling {
        let kappa = match discretization {
            Discretization::ZeroOrderHold => 0.5,
            Discretization::SemiImplicitEuler => 1.0,
        };
        Sampling {
            dt,
            inv_dt: 1.0 / dt,
            kappa,
            discretization,
        }
    }

    /// The largest y⁽ʳ⁾ = e with Φ(x⁺(e)) ≤ 0; see [`sampled_bound`].
    #[inline(always)]
    fn bound(&self, row: &Row) -> f64 {
        let [y, y1, _] = row.y;
        let (dt, kappa) = (self.dt, self.kappa);
        match row.degree {
            1 => -y * self.inv_dt,
            2 => {
                let g = -row.gamma;
                // Below e0 = −ẏ/dt the next velocity is ≤ 0 and Φ(x⁺) = y⁺ (linear in e); at e0,
                // y⁺ = y + (1 − κ) dt ẏ.
                let y_at_e0 = y + (1.0 - kappa) * dt * y1;
                if y_at_e0 >= 0.0 {
                    -(y + dt * y1) * self.inv_dt * self.inv_dt / kappa
                } else {
                    // y⁺ + (ẏ⁺)²/(2g) = 0 with w = ẏ⁺ ≥ 0: w² + 2gκ dt w + 2g y⁺(e0) = 0, whose
                    // positive root is √(A² + B) − A with A = gκ dt, B = −2g y⁺(e0) > 0. (When
                    // B ≪ A² this cancels to an absolute error of ε·A in w, ≈ 1e-18 m/s at
                    // 2 kHz: ε·A·dt in position, far below any tolerance here; the division of
                    // the cancellation-free B/(A + √(A² + B)) costs more than it buys.)
                    let (a, b) = (g * kappa * dt, -2.0 * g * y_at_e0);
                    let w = (a * a + b).sqrt() - a;
                    (w - y1) * self.inv_dt
                }
            }
            _ => self.bound3(row),
        }
    }

    /// [`Sampling::bound`] for r = 3, by bisection.
    #[inline(never)]
    fn bound3(&self, row: &Row) -> f64 {
        let f = |e: f64| {
            let s = predict(row, e, self.dt, self.discretization);
            phi(3, &s, row.gamma)
        };
        let scale = row.gamma.abs().max(1.0);
        let (mut lo, mut hi) = (-scale, scale);
        let mut n = 0;
        while f(hi) <= 0.0 && n < 200 {
            hi *= 2.0;
            n += 1;
        }
        n = 0;
        while f(lo) > 0.0 && n < 200 {
            lo *= 2.0;
            n += 1;
        }
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if f(mid) <= 0.0 { lo = mid } else { hi = mid }
        }
        lo
    }
}

/// What [`next_phi_bound`] needs of a curved double-integrator row that does not depend on u,
/// computed once per step: ‖∇²h‖_F, |v|, ẏ = ∇hᵀv, 1/(2g), and the u-free parts of the bound.
#[derive(Debug, Clone, Copy, Default)]
struct RowNorms {
    hessian: f64,
    velocity: f64,
    rate: f64,
    half_inv_brake: f64,
    /// y + dt ẏ + ½ dt² ‖H‖|v|².
    y_base: f64,
    /// dt ‖H‖|v|².
    rate_slack: f64,
}

impl RowNorms {
    /// The norms of a relative-degree-2 double-integrator row with a non-zero Hessian (m
    /// inputs); `None` for any other row (its held model is exact or it is not predicted).
    #[inline(always)]
    fn of_curved(row: &Row, m: usize, s: &Sampling) -> Option<RowNorms> {
        let di = row.double_integrator.as_ref()?;
        if row.degree != 2 {
            return None;
        }
        // Most rows are planes: the zero test is cheaper than the norm.
        let h = &di.hessian;
        if h[..m].iter().all(|r| r[..m].iter().all(|&e| e == 0.0)) {
            return None;
        }
        let (mut h2, mut v2, mut rate) = (0.0, 0.0, 0.0);
        for i in 0..m {
            rate += row.a[i] * di.velocity[i];
            v2 += di.velocity[i] * di.velocity[i];
            h2 += h[i][..m].iter().map(|e| e * e).sum::<f64>();
        }
        Some(RowNorms::new(row, h2.sqrt(), v2, rate, s))
    }

    fn new(row: &Row, hessian: f64, v2: f64, rate: f64, s: &Sampling) -> RowNorms {
        // |vᵀHv| ≤ ‖H‖|v|².
        let vhv_max = hessian * v2;
        RowNorms {
            hessian,
            velocity: v2.sqrt(),
            rate,
            half_inv_brake: 0.5 / -row.gamma,
            y_base: row.y[0] + s.dt * rate + 0.5 * s.dt * s.dt * vhv_max,
            rate_slack: s.dt * vhv_max,
        }
    }
}

/// Φ(x⁺(u)) ≤ 0 of a double-integrator row linearised at an input u₀, as the halfspace
/// gᵀu ≤ c, with what bounds the linearisation's error away from u₀.
///
/// x⁺ comes from the exact step of the position, δ = dt v + κ dt² u (κ = ½ for zero-order hold,
/// 1 for semi-implicit Euler), with y⁺ = y + ∇hᵀδ + ½δᵀHδ and ẏ⁺ = (∇h + Hδ)ᵀ(v + dt u).
/// The normal g is not quite the gradient of Φ(x⁺(u)): its y⁺ part takes ∇h at the middle of
/// the step (see [`Mode::Sampled`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Linearisation {
    /// The halfspace normal g (first m entries used).
    pub normal: [f64; MAX_INPUTS],
    /// The halfspace offset c = gᵀu₀ − Φ(x⁺(u₀)).
    pub offset: f64,
    /// Φ(x⁺(u₀)).
    pub value: f64,
    /// ‖H‖_F.
    hessian: f64,
    /// |δ(u₀)|₁.
    step: f64,
    /// |∂ẏ⁺/∂u|₁.
    rate_gain: f64,
    /// ẏ⁺(u₀).
    rate: f64,
    /// −γ.
    brake: f64,
    kappa: f64,
    dt: f64,
}

impl Linearisation {
    /// An upper bound on |Φ(x⁺(u)) − Φ(x⁺(u₀)) − gᵀ(u − u₀)| over all u with |u − u₀|₂ ≤
    /// `distance`. With Δ = u − u₀ and ‖H‖ ≥ its spectral norm: y⁺ differs from its part of the
    /// model by ½κ dt² (Hδ₀)ᵀΔ + ½κ² dt⁴ ΔᵀHΔ and ẏ⁺ from its tangent by E = κ dt³ ΔᵀHΔ; the
    /// braking term p(ẏ⁺) = max(0, ẏ⁺)²/(2g) is convex with p'' ≤ 1/g, so it differs from its
    /// tangent by at most (rise/g)|E| + s²/(2g), s = |∂ẏ⁺/∂u||Δ| + |E| (and by the first part
    /// alone when ẏ⁺ stays ≤ 0).
    pub fn remainder_bound(&self, distance: f64) -> f64 {
        let (n, k, dt, h, g) = (distance, self.kappa, self.dt, self.hessian, self.brake);
        let dt2 = dt * dt;
        let y_part = 0.5 * k * dt2 * h * n * (self.step + k * dt2 * n);
        let rate_error = k * dt2 * dt * h * n * n;
        let s = self.rate_gain * n + rate_error;
        let rise = self.rate.max(0.0);
        let curve = if self.rate + s > 0.0 { s * s / (2.0 * g) } else { 0.0 };
        y_part + rise / g * rate_error + curve
    }
}

/// [`Linearisation`] of a relative-degree-2 double-integrator row whose Hessian has Frobenius
/// norm `hessian`, at `u0` (its length is the input count).
#[inline(always)]
fn linearise(row: &Row, hessian: f64, u0: &[f64], s: &Sampling) -> Option<Linearisation> {
    let di = row.double_integrator.as_ref()?;
    let m = u0.len();
    let (dt, kappa) = (s.dt, s.kappa);
    let v = &di.velocity;
    let h = &di.hessian;
    let mut delta = [0.0; MAX_INPUTS];
    let mut v_next = [0.0; MAX_INPUTS];
    for i in 0..m {
        delta[i] = dt * v[i] + kappa * dt * dt * u0[i];
        v_next[i] = v[i] + dt * u0[i];
    }
    // Hδ and Hv⁺, once each.
    let mut h_delta = [0.0; MAX_INPUTS];
    let mut h_vnext = [0.0; MAX_INPUTS];
    for i in 0..m {
        let (mut hd, mut hv) = (0.0, 0.0);
        for j in 0..m {
            hd += h[i][j] * delta[j];
            hv += h[i][j] * v_next[j];
        }
        h_delta[i] = hd;
        h_vnext[i] = hv;
    }
    // y⁺ = y + ∇hᵀδ + ½δᵀHδ; ẏ⁺ = (∇h + Hδ)ᵀv⁺ with ∇h + Hδ the gradient at the next position
    // (to first order).
    let (mut y_next, mut yd_next) = (row.y[0], 0.0);
    for i in 0..m {
        y_next += (row.a[i] + 0.5 * h_delta[i]) * delta[i];
        yd_next += (row.a[i] + h_delta[i]) * v_next[i];
    }
    let g = -row.gamma;
    // Φ = y⁺ + max(0, ẏ⁺)²/(2g) and its gradient in u.
    let rise = yd_next.max(0.0);
    let f = y_next + rise * rise / (2.0 * g);
    let mut out = Linearisation {
        value: f,
        hessian,
        rate: yd_next,
        brake: g,
        kappa,
        dt,
        ..Linearisation::default()
    };
    for i in 0..m {
        // The normal of the halfspace: ∇h at the middle of the step, so that the corrective
        // input is normal to the chord the state travels (no work by it to second order).
        let mid = row.a[i] + 0.5 * h_delta[i];
        let dy = kappa * dt * dt * mid;
        let dyd = kappa * dt * dt * h_vnext[i] + dt * (row.a[i] + h_delta[i]);
        out.normal[i] = dy + rise / g * dyd;
        out.step += delta[i].abs();
        out.rate_gain += dyd.abs();
    }
    out.offset = (0..m).map(|i| out.normal[i] * u0[i]).sum::<f64>() - f;
    Some(out)
}

/// For a double-integrator row: Φ(x⁺(u)) ≤ 0 linearised at `u0` (the halfspace sampled mode
/// imposes), or `None` for rows it does not predict (no Hessian, or r ≠ 2: their held model is
/// exact or not a double integrator's).
pub fn linearise_next_phi(row: &Row, u0: &[f64], dt: f64, d: Discretization) -> Option<Linearisation> {
    let s = Sampling::new(dt, d);
    let norms = RowNorms::of_curved(row, u0.len(), &s)?;
    linearise(row, norms.hessian, u0, &s)
}

/// For a double-integrator row: Φ(x⁺(u)) under the exact one-step prediction (the value the
/// sampled mode linearises), or `None` for rows it does not predict (no Hessian, or r ≠ 2).
pub fn next_phi(row: &Row, u: &[f64], dt: f64, d: Discretization) -> Option<f64> {
    linearise_next_phi(row, u, dt, d).map(|l| l.value)
}

/// An upper bound on [`next_phi`], cheap (no Hessian products): against the linear prediction
/// y + dt ∇hᵀv + κ dt² ∇hᵀu, ∇hᵀv + dt ∇hᵀu (δ = dt v + κ dt² u), the exact y⁺ and ẏ⁺ differ by
/// ½ dt² vᵀHv + κ dt³ vᵀHu + ½κ² dt⁴ uᵀHu and dt vᵀHv + (1 + κ) dt² vᵀHu + κ dt³ uᵀHu, bounded
/// through ‖H‖_F, |v| and |u|; and max(0, a)² ≤ (max(0, b) + |a − b|)².
pub fn next_phi_bound(row: &Row, u: &[f64], dt: f64, d: Discretization) -> Option<f64> {
    let s = Sampling::new(dt, d);
    let m = u.len();
    let norms = RowNorms::of_curved(row, m, &s).or_else(|| {
        // A linear h: the same bound with ‖H‖ = 0 (the linear prediction is exact).
        let di = row.double_integrator.as_ref().filter(|_| row.degree == 2)?;
        let rate = (0..m).map(|i| row.a[i] * di.velocity[i]).sum();
        Some(RowNorms::new(row, 0.0, 0.0, rate, &s))
    })?;
    let u_norm = u.iter().map(|v| v * v).sum::<f64>().sqrt();
    Some(bound_with(row, &norms, u, u_norm, &s))
}

/// [`next_phi_bound`] with the row's u-independent parts computed already and |u| given.
#[inline(always)]
fn bound_with(row: &Row, norms: &RowNorms, u: &[f64], u_norm: f64, s: &Sampling) -> f64 {
    let (dt, kappa) = (s.dt, s.kappa);
    let au: f64 = row.a.iter().zip(u).map(|(a, u)| a * u).sum();
    let (vn, un, hn) = (norms.velocity, u_norm, norms.hessian);
    let (dt2, dt3) = (dt * dt, dt * dt * dt);
    let y_held = norms.y_base + kappa * dt2 * au;
    let yd_held = norms.rate + dt * au;
    let dy = hn * un * (kappa * dt3 * vn + 0.5 * kappa * kappa * dt2 * dt2 * un);
    let dyd = norms.rate_slack + hn * un * ((1.0 + kappa) * dt2 * vn + kappa * dt3 * un);
    let rise = yd_held.max(0.0);
    y_held + dy + (rise * rise + (2.0 * rise + dyd) * dyd) * norms.half_inv_brake
}

/// The state of a row one tick ahead with y⁽ʳ⁾ = e held.
pub fn predict(row: &Row, e: f64, dt: f64, d: Discretization) -> [f64; 3] {
    let [y, y1, y2] = row.y;
    match (row.degree, d) {
        (1, _) => [y + dt * e, 0.0, 0.0],
        (2, Discretization::ZeroOrderHold) => [y + dt * y1 + 0.5 * dt * dt * e, y1 + dt * e, 0.0],
        (2, Discretization::SemiImplicitEuler) => {
            let v = y1 + dt * e;
            [y + dt * v, v, 0.0]
        }
        (_, Discretization::ZeroOrderHold) => [
            y + dt * y1 + dt * dt / 2.0 * y2 + dt * dt * dt / 6.0 * e,
            y1 + dt * y2 + dt * dt / 2.0 * e,
            y2 + dt * e,
        ],
        (_, Discretization::SemiImplicitEuler) => {
            let a = y2 + dt * e;
            let v = y1 + dt * a;
            [y + dt * v, v, a]
        }
    }
}

/// The largest y⁽ʳ⁾ = e with Φ(x⁺(e)) ≤ 0 (Φ(x⁺) is non-decreasing in e): closed form for r = 1
/// and 2, bisection for r = 3.
pub fn sampled_bound(row: &Row, dt: f64, d: Discretization) -> f64 {
    Sampling::new(dt, d).bound(row)
}

/// The CBF bound: y⁽ʳ⁾ ≤ −Σₖ eₖ(α₁…α_r) y⁽ʳ⁻ᵏ⁾ with eₖ the elementary symmetric polynomials.
pub fn cbf_bound(row: &Row, alpha: &[f64; 3]) -> f64 {
    let [a1, a2, a3] = *alpha;
    let [y, y1, y2] = row.y;
    match row.degree {
        1 => -a1 * y,
        2 => -(a1 + a2) * y1 - a1 * a2 * y,
        _ => -(a1 + a2 + a3) * y2 - (a1 * a2 + a1 * a3 + a2 * a3) * y1 - a1 * a2 * a3 * y,
    }
}
