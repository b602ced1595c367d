//! The plant crate's integration tests, one test binary: each module one subject.

mod arms;
mod direct_step;
mod plant;
