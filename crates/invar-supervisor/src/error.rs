//! Errors: inputs the supervisor refuses to work on. Infeasibility is not an error (it is
//! reported in [`crate::StepReport`] with a least-violation input).

/// Why a supervisor step or configuration was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SupervisorError {
    /// A non-finite number in u_nom, a row, or the bounds.
    #[error("non-finite input: {0}")]
    NonFinite(&'static str),
    /// A dimension that does not fit.
    #[error("dimension mismatch: {0}")]
    Dimension(&'static str),
    /// A row that is not well formed (relative degree outside 1–3, γ of the wrong sign).
    #[error("row {row}: {reason}")]
    BadRow {
        /// Index of the row.
        row: usize,
        /// What is wrong.
        reason: &'static str,
    },
    /// A configuration value out of range.
    #[error("configuration: {0}")]
    Config(&'static str),
    /// Saved state that no supervisor wrote (wrong size or values).
    #[error("saved state: {0}")]
    State(&'static str),
}
