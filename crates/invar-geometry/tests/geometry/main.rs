//! The geometry crate's integration tests, one test binary: each module one subject.

mod halfspace;
mod obstacles;
mod travel;
mod warm;
