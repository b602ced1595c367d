//! Per-row statistics of a run: the largest y at and between samples and on the reference, and the spans of binding.

use invar_abi::AbiRow;

/// Per-row statistics.
#[derive(Clone, Copy)]
pub(crate) struct RowStats {
    /// On the real coordinates at the sampling instants (the true state when measured).
    pub(crate) max_y: f64,
    /// On the real coordinates between samples (plant substeps; true state).
    pub(crate) max_y_between: f64,
    pub(crate) max_y_reference: f64,
    pub(crate) active_ticks: u64,
    pub(crate) activations: u64,
    /// The declared scale ÷ the host's own, furthest from 1, where they disagreed
    /// (`measure/scale.rs`).
    pub(crate) scale_disagreement: Option<f64>,
}

impl RowStats {
    /// Before the first tick.
    pub(crate) const EMPTY: RowStats = RowStats {
        max_y: f64::NEG_INFINITY,
        max_y_between: f64::NEG_INFINITY,
        max_y_reference: f64::NEG_INFINITY,
        active_ticks: 0,
        activations: 0,
        scale_disagreement: None,
    };

    /// Counts `y` of row `r` (its scale checked, `cartesian`: the supervised state is a
    /// point) into the statistic `into` picks.
    pub(crate) fn count(&mut self, r: &AbiRow, y: f64, cartesian: bool, into: fn(&mut RowStats) -> &mut f64) {
        let c = super::scale::checked(r, y, cartesian);
        if let Some(d) = c.disagreement
            && self.scale_disagreement.is_none_or(|w| d.ln().abs() > w.ln().abs())
        {
            self.scale_disagreement = Some(d);
        }
        let stat = into(self);
        *stat = stat.max(c.value);
    }
}
