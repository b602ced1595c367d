//! Invariance control (Scheint, Wolff, Buss, section II) as a pure library: f64, no heap
//! allocation, no I/O, usable without the host.
//!
//! The supervisor works on *rows*, one per constraint hᵢ(x) ≤ 0 of relative degree rᵢ: the output
//! and its derivatives below rᵢ, γᵢ, and the control-affine terms of y⁽ʳ⁾ = bᵢ + aᵢᵀu
//! (aᵢ = L_g L_f^{r−1} h, bᵢ = L_f^r h). It is therefore not tied to the double integrator.
//!
//! - [`phi`]: invariance functions Φ for r = 1, 2, 3 (paper eq. 6 and its r = 3 analogue).
//! - [`qp`]: the exact least-distance problem min ‖u − u_nom‖² s.t. A u ≤ c (paper eq. 13), by a
//!   dual active-set method (Goldfarb–Idnani), warm-started; least-violation fallback when
//!   infeasible.
//! - [`Supervisor`]: the tick — which rows enter the QP and with which bound, per [`Mode`]:
//!   `Exact` (continuous-time rule, exact QP), `Sampled` (one-step-ahead invariance under
//!   zero-order hold), `Paper` (the literal (10), (11) and closed form (14)), and a `CbfQp`
//!   baseline.
//!
//! ```
//! use invar_supervisor::{Mode, Row, Supervisor, SupervisorConfig};
//! // A wall y = x − 1 ≤ 0 on a 1-D double integrator at x = 0.95, moving out at 1 m/s.
//! let row = Row::new2(-0.05, 1.0, -10.0, &[1.0], 0.0); // Φ = 0: on the boundary of G
//! let mut sup = Supervisor::new(SupervisorConfig { inputs: 1, mode: Mode::Sampled { dt: 0.0005, discretization: Default::default(), horizon: 1 }, ..Default::default() }).unwrap();
//! let mut u = [0.0];
//! let report = sup.step(&[5.0], &[row], &mut u).unwrap();
//! assert!(u[0] < 0.0 && report.feasible); // brakes instead of accelerating outwards
//! ```

#[cfg(feature = "abi")]
pub mod abi;
mod error;
mod input_limit;
pub mod phi;
mod prefix;
pub mod qp;
pub mod ramp;
mod row;
mod sampled;
mod supervisor;
mod warm_start;

pub use error::SupervisorError;
pub use input_limit::{InputLimit, MAX_LIMITS};
pub use row::{DoubleIntegratorTerms, Row};
pub use sampled::{Linearisation, linearise_next_phi, next_phi, next_phi_bound, predict, sampled_bound};
pub use supervisor::{Discretization, MAX_HORIZON, Mode, StepReport, Supervisor, SupervisorConfig, cbf_bound};
pub use warm_start::WarmStart;

/// Largest number of inputs u (the QP's dimension) and of constraint rows per tick: the
/// frame's capacities, defined once in `invar-abi`.
pub use invar_abi::{MAX_INPUTS, MAX_ROWS};
// `qp::solve` and `Supervisor::step_within` have one instance per dimension up to 16: a larger
// capacity needs more.
const _: () = assert!(MAX_INPUTS == 16);
