//! The checks a host runs on every plugin call, in one implementation that the host and the
//! SDK's test harness both call: a plugin that passes the harness passes the host.
//!
//! - [`FrameGuard`] (ownership): a plugin writes only its kind's output, a constraint set only
//!   its own row slot; anything else it wrote is named and undone.
//! - [`output_fault`] (plausibility): the output is finite and within [`OutputLimits`], rows are
//!   well formed, a supervisor's status names rows that exist.
//!
//! Neither allocates on the passing path: both run in the control phase.

mod output;
mod ownership;

pub use output::{OutputLimits, output_fault};
pub use ownership::{FrameGuard, group_names};
