//! The supervisor crate's integration tests, one test binary: each module one subject.

mod double_integrator;
mod fuzz;
mod input_limits;
mod phi;
mod qp;
mod supervisor;
