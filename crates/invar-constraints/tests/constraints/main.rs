//! The constraints crate's integration tests, one test binary: each module one subject.

mod rows;
mod surfaces;
