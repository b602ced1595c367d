//! The supervisor tick: which rows constrain u, with which bound, and the QP that applies them.

use crate::qp::{self, Problem, Solution};
use crate::sampled::{Linearisation, RowNorms, Sampling, bound_with, linearise};
use crate::{InputLimit, MAX_INPUTS, MAX_LIMITS, MAX_ROWS, Row, SupervisorError, WarmStart};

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
        /// Ticks N over which the prediction holds u (1: one-step-ahead invariance). With
        /// N > 1 every row must satisfy Φ(x(t + N dt)) ≤ 0 under u held that long: the
        /// correction's gain on an apparent violation drops from about 1/(κ dt²) to 1/(κ N²dt²)
        /// in y and from 1/(κ dt) to 1/(κ N dt) in ẏ, so that sensing noise is not amplified
        /// into inputs beyond what the arm delivers; an approach is braked about N dt earlier,
        /// a recovery from outside takes about N ticks. See `docs/robustness.md`.
        horizon: u32,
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
    /// Optional bounds on the change of u from the last step's output, |uᵢ − uᵢ,prev| ≤ this
    /// (a jerk bound J on acceleration inputs is J·dt); with `input_bounds`, one box.
    pub input_step: Option<[f64; MAX_INPUTS]>,
}

impl Default for SupervisorConfig {
    fn default() -> Self {
        SupervisorConfig {
            inputs: 3,
            mode: Mode::Exact,
            input_bounds: None,
            input_step: None,
        }
    }
}

/// What one step did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepReport {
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
    /// Sampled mode: the largest Φᵢ(x⁺) under the exact one-step prediction still above 0
    /// (beyond rounding) at the input returned, when the refinement passes ran out; `None` when
    /// every predicted row is met.
    pub unsettled_phi: Option<f64>,
    /// Whether u differs from u_nom.
    pub corrected: bool,
}

/// Re-solves after the first in sampled mode, each on the tangents at the previous answer.
pub const REFINEMENT_PASSES: usize = 3;

/// The longest sampled-mode horizon, in ticks.
pub const MAX_HORIZON: u32 = 10_000;

/// The invariance supervisor: configuration plus the warm start carried between ticks.
#[derive(Debug, Clone)]
pub struct Supervisor {
    config: SupervisorConfig,
    /// What carries over from step to step.
    carry: WarmStart,
    problem: Problem,
    solution: Solution,
    /// An infeasible step's answer projected onto what the actuators deliver: the problem of
    /// the hard rows only, and its solution.
    projection: Problem,
    projected: Solution,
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
            Mode::Sampled { horizon, .. } if !(1..=MAX_HORIZON).contains(&horizon) => {
                return Err(SupervisorError::Config(
                    "sampled mode's horizon must be 1 to MAX_HORIZON ticks",
                ));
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
        if let Some(step) = config.input_step
            && step[..config.inputs].iter().any(|v| v.is_nan() || *v <= 0.0)
        {
            return Err(SupervisorError::Config("input step bounds must be positive"));
        }
        Ok(Supervisor {
            config,
            carry: WarmStart::default(),
            problem: Problem::default(),
            solution: Solution::default(),
            projection: Problem::default(),
            projected: Solution::default(),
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

    /// The box u must lie in this step (`m` inputs): `input_bounds`, narrowed to within
    /// `input_step` of the last output; `None` without either. The narrowed box always holds
    /// a point of the bounds: where the last output lies beyond them by more than a step (e.g.
    /// a state restored from elsewhere), it is the bound nearest to that output.
    fn input_box(&self, m: usize) -> Option<([f64; MAX_INPUTS], [f64; MAX_INPUTS])> {
        let (step, last) = match (self.config.input_step, self.carry.last()) {
            (Some(s), Some(l)) => (s, l),
            _ => return self.config.input_bounds,
        };
        let (mut lo, mut hi) = self
            .config
            .input_bounds
            .unwrap_or(([f64::NEG_INFINITY; MAX_INPUTS], [f64::INFINITY; MAX_INPUTS]));
        for d in 0..m {
            let (a, b) = (lo[d].max(last[d] - step[d]), hi[d].min(last[d] + step[d]));
            // Disjoint (the last output outside the bounds): the bound nearest to it.
            (lo[d], hi[d]) = if a <= b {
                (a, b)
            } else if last[d] < lo[d] {
                (lo[d], lo[d])
            } else {
                (hi[d], hi[d])
            };
        }
        Some((lo, hi))
    }

    /// One warm-started QP solve, counted in the report.
    fn solve(&mut self, u_nom: &[f64], report: &mut StepReport) {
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

    /// After the last refinement pass: the largest Φᵢ(x⁺) of the QP's curved rows at the
    /// solution, if above 0 beyond rounding (the tolerance [`Supervisor::relinearise`] uses).
    fn unsettled(&self, rows: &[Row], curved: u64, s: &Sampling) -> Option<f64> {
        let m = self.config.inputs;
        let at = &self.solution.u[..m];
        (0..self.problem.k)
            .map(|q| self.origin[q])
            .filter(|&i| i != usize::MAX && curved & (1 << i) != 0)
            .filter_map(|i| {
                let t = linearise(&rows[i], self.norms[i].hessian, at, s)?;
                (t.value > 1e-11 * (1.0 + rows[i].y[0].abs())).then_some(t.value)
            })
            .reduce(f64::max)
    }

    /// Checks the dimensions, u_nom and the input limits; rows are checked one by one by
    /// [`check_row`].
    fn validate(&self, u_nom: &[f64], rows: &[Row], limits: &[InputLimit], u: &[f64]) -> Result<(), SupervisorError> {
        let m = self.config.inputs;
        if u_nom.len() < m || u.len() < m {
            return Err(SupervisorError::Dimension("u_nom and u need at least `inputs` entries"));
        }
        if rows.len() > MAX_ROWS {
            return Err(SupervisorError::Dimension("more than MAX_ROWS rows"));
        }
        if limits.len() > MAX_LIMITS {
            return Err(SupervisorError::Dimension("more than MAX_LIMITS input limits"));
        }
        if u_nom[..m].iter().any(|v| !v.is_finite()) {
            return Err(SupervisorError::NonFinite("u_nom"));
        }
        if !limits.iter().all(|l| l.is_valid(m)) {
            return Err(SupervisorError::NonFinite(
                "an input limit (its normal must be finite, its bounds lower ≤ upper)",
            ));
        }
        Ok(())
    }

    /// Computes the corrected input `u` from `u_nom` and the rows of this tick.
    ///
    /// Errors only for malformed input (non-finite values, bad dimensions or rows); an
    /// infeasible row set yields the least-violation input and `feasible = false`.
    pub fn step(&mut self, u_nom: &[f64], rows: &[Row], u: &mut [f64]) -> Result<StepReport, SupervisorError> {
        self.step_within(u_nom, rows, &[], u)
    }

    /// [`Supervisor::step`] with what the actuators deliver this step (`limits`, e.g. the
    /// joints' torque limits through the actuation map): hard constraints, as the input box.
    /// When the rows cannot all hold within them, the answer is the least-violation input
    /// projected onto the limits and the box (the box exactly, the limits where they and the
    /// box intersect), reported infeasible.
    ///
    /// ```
    /// use invar_supervisor::{InputLimit, Mode, Row, Supervisor, SupervisorConfig};
    /// // A wall ahead on a 1-D double integrator that needs 40 m/s² of braking; the actuator
    /// // gives 2u + 1 within ±21 (|u| ≤ 10 less the offset): the answer is the hardest braking.
    /// let row = Row::new2(-1e-4, 1.0, -10.0, &[1.0], 0.0);
    /// let mut sup = Supervisor::new(SupervisorConfig { inputs: 1, mode: Mode::Sampled { dt: 0.001, discretization: Default::default(), horizon: 1 }, ..Default::default() }).unwrap();
    /// let mut g = [0.0; invar_supervisor::MAX_INPUTS];
    /// g[0] = 2.0;
    /// let torque = InputLimit { g, lower: -21.0 - 1.0, upper: 21.0 - 1.0, step: f64::INFINITY };
    /// let mut u = [0.0];
    /// let report = sup.step_within(&[0.0], &[row], &[torque], &mut u).unwrap();
    /// assert!(!report.feasible && (u[0] + 11.0).abs() < 1e-9);
    /// ```
    pub fn step_within(
        &mut self,
        u_nom: &[f64],
        rows: &[Row],
        limits: &[InputLimit],
        u: &mut [f64],
    ) -> Result<StepReport, SupervisorError> {
        self.validate(u_nom, rows, limits, u)?;
        // One instance per input count, so that every loop over the inputs has a constant
        // length (`new` checked 1 ≤ inputs ≤ MAX_INPUTS).
        match self.config.inputs {
            1 => self.step_in::<1>(u_nom, rows, limits, u),
            2 => self.step_in::<2>(u_nom, rows, limits, u),
            3 => self.step_in::<3>(u_nom, rows, limits, u),
            4 => self.step_in::<4>(u_nom, rows, limits, u),
            5 => self.step_in::<5>(u_nom, rows, limits, u),
            6 => self.step_in::<6>(u_nom, rows, limits, u),
            7 => self.step_in::<7>(u_nom, rows, limits, u),
            8 => self.step_in::<8>(u_nom, rows, limits, u),
            9 => self.step_in::<9>(u_nom, rows, limits, u),
            10 => self.step_in::<10>(u_nom, rows, limits, u),
            11 => self.step_in::<11>(u_nom, rows, limits, u),
            12 => self.step_in::<12>(u_nom, rows, limits, u),
            13 => self.step_in::<13>(u_nom, rows, limits, u),
            14 => self.step_in::<14>(u_nom, rows, limits, u),
            15 => self.step_in::<15>(u_nom, rows, limits, u),
            _ => self.step_in::<16>(u_nom, rows, limits, u),
        }
    }

    /// Appends aᵀu ≤ c as a hard row that belongs to no constraint row (what the actuators
    /// deliver); returns its bit in the problem's row set.
    fn push_hard(&mut self, a: &[f64], c: f64) -> u128 {
        // Never full: the capacity is every row, the box and every limit.
        if self.problem.k == qp::QP_ROWS {
            return 0;
        }
        let bit = 1u128 << self.problem.k;
        self.problem.hard |= bit;
        self.origin[self.problem.k] = usize::MAX;
        self.problem.push(a, c);
        bit
    }

    /// Projects `u` onto the problem's rows in `rows` (a subset of the hard ones): the nearest
    /// point within them, or their own least-violation point when they do not intersect.
    /// Returns whether they intersect.
    fn project_onto(&mut self, rows: u128, u: &mut [f64]) -> bool {
        let m = self.problem.m;
        self.projection.clear(m);
        let mut hard = rows;
        while hard != 0 {
            let q = hard.trailing_zeros() as usize;
            hard &= hard - 1;
            self.projection.push(&self.problem.a[q], self.problem.c[q]);
        }
        let k = self.projection.k;
        self.projection.hard = if k == 128 { u128::MAX } else { (1u128 << k) - 1 };
        qp::solve(&self.projection, &u[..m], 0, &mut self.projected);
        u[..m].copy_from_slice(&self.projected.u[..m]);
        self.projected.feasible
    }

    /// [`Supervisor::step_within`] for `M` (= `config.inputs`) inputs, after validation.
    fn step_in<const M: usize>(
        &mut self,
        u_nom: &[f64],
        rows: &[Row],
        limits: &[InputLimit],
        u: &mut [f64],
    ) -> Result<StepReport, SupervisorError> {
        let m = M;
        let mut report = StepReport {
            proposition1: true,
            feasible: true,
            phi_max: f64::NEG_INFINITY,
            ..StepReport::default()
        };
        // Always built from finite values (dt = 1 outside sampled mode): code hoisted from the
        // sampled branch must never do arithmetic on stale bits, which may be subnormal and
        // cost a microcode assist per operation.
        let sampling = match self.config.mode {
            Mode::Sampled { dt, discretization, .. } => Sampling::new(dt, discretization, 1),
            _ => Sampling::new(1.0, Discretization::ZeroOrderHold, 1),
        };
        // The prediction over the horizon, when it is longer than a tick.
        let horizon = match self.config.mode {
            Mode::Sampled {
                dt,
                discretization,
                horizon,
            } if horizon > 1 => Some(Sampling::new(dt, discretization, horizon)),
            _ => None,
        };
        // Rows whose held model is not exact (set in sampled mode only): double-integrator rows
        // with a curved h.
        let mut curved = 0u64;
        // Sampled mode under a step bound or limits with a step (a torque rate): braking ramps
        // at the rate they allow. The box of the step bound, or else a cube, scaled until it
        // fits every limit's step.
        let ramp = match (self.config.mode, self.carry.last()) {
            (Mode::Sampled { dt, discretization, .. }, Some(last)) => {
                let (base, cap) = match self.config.input_step {
                    Some(step) => (step, 1.0),
                    None => ([1.0; MAX_INPUTS], f64::INFINITY),
                };
                let scale = step_scale(limits, &base[..m], cap);
                scale.is_finite().then(|| {
                    let mut fitted = [0.0; MAX_INPUTS];
                    for (f, s) in fitted.iter_mut().zip(&base).take(m) {
                        *f = s * scale;
                    }
                    (dt, discretization, fitted, last)
                })
            }
            _ => None,
        };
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
                    let step = sampling.bound(r);
                    let over_horizon = horizon.as_ref().and_then(|h| horizon_bound(r, phi_i, step, h));
                    let held = over_horizon.unwrap_or(step);
                    // Inside the set only: outside, the recovery of the horizon (or one step)
                    // stands, within the box.
                    let ramped = ramp
                        .filter(|_| phi_i <= 0.0)
                        .and_then(|(dt, d, s, last)| rate_bound(r, &last[..m], &s[..m], dt, d))
                        .filter(|e| *e < held);
                    match ramped.or(over_horizon) {
                        Some(e) => Some(e),
                        None => {
                            if let Some(norms) = RowNorms::of_curved(r, m, &sampling) {
                                self.norms[i] = norms;
                                curved |= 1 << i;
                            }
                            Some(step)
                        }
                    }
                }
                Mode::CbfQp { alpha } => Some(cbf_bound(r, &alpha)),
            };
            if let Some(e) = bound {
                self.origin[self.problem.k] = i;
                self.problem.push(&r.a, e - r.b);
                report.considered |= 1 << i;
            }
        }
        // What the actuators can deliver this step: the box, narrowed around the last output
        // by the step bound. Hard rows: an infeasible step violates the constraint rows first.
        let boxed = self.input_box(m);
        if let Some((lo, hi)) = &boxed {
            for d in 0..m {
                let mut e = [0.0; MAX_INPUTS];
                e[d] = 1.0;
                if hi[d].is_finite() {
                    self.push_hard(&e, hi[d]);
                }
                e[d] = -1.0;
                if lo[d].is_finite() {
                    self.push_hard(&e, -lo[d]);
                }
            }
        }
        // The limits' rows, which outrank the box when the two do not intersect.
        let mut limit_rows = 0u128;
        for (a, c) in limits.iter().flat_map(|l| l.halfspaces(m)).flatten() {
            limit_rows |= self.push_hard(&a, c);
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
            let refine = (curved != 0).then_some(sampling);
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
                let mut settled = false;
                for _pass in 0..REFINEMENT_PASSES {
                    let current = self.solution.u;
                    if !self.relinearise(rows, curved, &current[..m], s, true) {
                        settled = true;
                        break;
                    }
                    self.solve(u_nom, &mut report);
                }
                if !settled {
                    report.unsettled_phi = self.unsettled(rows, curved, s);
                }
            }
            u[..m].copy_from_slice(&self.solution.u[..m]);
            report.feasible = self.solution.feasible;
            // The least-violation input within what the actuators deliver: projected onto the
            // limits and the box; where they do not intersect, onto the limits alone (what
            // the actuators deliver outranks the supervisor's own box); without limits, into
            // the box exactly.
            if !report.feasible && self.problem.hard != 0 {
                let within = limit_rows == 0 || self.project_onto(self.problem.hard, u);
                if !within {
                    self.project_onto(limit_rows, u);
                } else if let Some((lo, hi)) = &boxed {
                    for d in 0..m {
                        u[d] = u[d].clamp(lo[d], hi[d]);
                    }
                }
            }
            for q in 0..self.problem.k {
                if self.solution.lambda[q] > 0.0 && self.origin[q] != usize::MAX {
                    report.binding |= 1 << self.origin[q];
                }
            }
        }
        // A row set that asks for an unbounded input (a gain near zero against a finite bound)
        // can overflow any rule: then the least-violation input on the same halfspaces (rows
        // normalised, negligible gains dropped), and if even that overflows, an error.
        if u[..m].iter().any(|v| !v.is_finite()) {
            qp::least_violation(&self.problem, u_nom, &mut self.solution);
            u[..m].copy_from_slice(&self.solution.u[..m]);
            report.feasible = false;
            if u[..m].iter().any(|v| !v.is_finite()) {
                return Err(SupervisorError::NonFinite("the rows ask for an unbounded input"));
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

/// Sampled mode with a horizon: the bound on y⁽ʳ⁾ of a row of relative degree 1 or 2 when it
/// differs from the one-step bound `step`, or `None` when `step` stands. With e_T the horizon's
/// own bound (Φ(x(t + T)) ≤ 0 with u held over T):
///
/// - inside the set (Φ ≤ 0): min(step, e_T). The one-step bound keeps the next sample inside;
///   e_T, tighter near the boundary, has the low gain on noise.
/// - outside (Φ > 0, e.g. an apparent violation of one encoder count): max(step, r), with
///   r = min(γ, e_T) while ẏ > 0 and r = e_T otherwise: never harder than the one-step
///   recovery needs, never softer than braking at γ while the row still rises (so the overshoot
///   stays below the current Φ), and then back over the horizon. The deadbeat gain 1/(κ dt²)
///   on y is thereby cut off at the braking γ.
///
/// Relative degree 3 keeps the one-step bound.
#[inline(always)]
fn horizon_bound(r: &Row, phi: f64, step: f64, horizon: &Sampling) -> Option<f64> {
    if r.degree > 2 {
        return None;
    }
    let e_t = horizon.bound(r);
    if phi <= 0.0 {
        (e_t < step).then_some(e_t)
    } else {
        let rising = r.degree == 2 && r.y[1] > 0.0;
        let recovery = if rising { e_t.min(r.gamma) } else { e_t };
        (recovery > step).then_some(recovery)
    }
}

/// Sampled mode under a step bound `step` on u (per input, from the last output `last`): the
/// bound on y⁽ʳ⁾ of a row of relative degree 1 or 2 that lets braking ramp in time
/// ([`crate::ramp::ramp_bound`]), with the row's y⁽ʳ⁾ under `last` ± the most the box moves
/// it, s = Σₖ |aₖ| stepₖ, and the ramp's slope s/dt. `None` for a row u does not move or of
/// relative degree 3.
#[inline(always)]
fn rate_bound(r: &Row, last: &[f64], step: &[f64], dt: f64, d: Discretization) -> Option<f64> {
    let now: f64 = r.b + r.a.iter().zip(last).map(|(a, u)| a * u).sum::<f64>();
    let s: f64 = r.a.iter().zip(step).map(|(a, s)| a.abs() * s).sum();
    if !(s > 0.0 && s.is_finite()) {
        return None;
    }
    crate::ramp::ramp_bound(r, now - s, now + s, s / dt, dt, d)
}

/// The largest λ ≤ `cap` with the box |δₖ| ≤ λ stepₖ inside every limit's step, |gᵀδ| ≤ step:
/// the least of `cap` and, over the limits, step / Σₖ |gₖ| stepₖ.
fn step_scale(limits: &[InputLimit], step: &[f64], cap: f64) -> f64 {
    limits
        .iter()
        .filter(|l| l.step.is_finite())
        .map(|l| {
            let reach: f64 = l.g.iter().zip(step).map(|(g, s)| g.abs() * s).sum();
            if reach > 0.0 { l.step / reach } else { f64::INFINITY }
        })
        .fold(cap, f64::min)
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
    // Branch-free over fixed lengths (every row, every step): no iterator chain.
    let finite =
        r.y.iter()
            .enumerate()
            .fold(true, |ok, (j, v)| ok & (v.is_finite() | (j >= d)))
            & r.a[..m].iter().fold(true, |ok, v| ok & v.is_finite())
            & r.b.is_finite()
            & r.gamma.is_finite();
    if !finite {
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
