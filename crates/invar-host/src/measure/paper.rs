//! What only the paper's experiments ask for, beside the generic host: the comparison with a
//! scene's `[paper]` figures (the report's `paper`) and the corrective work of Fig. 6 scenes.

use crate::report::PaperComparison;
use crate::scene::PaperSection;
use nalgebra::Vector3;

/// This run's figures that a `[paper]` section can be set against.
pub(crate) struct Ours {
    /// Worst violation on the real coordinates (m).
    pub overshoot_m: f64,
    /// Worst violation on the supervised reference (Fig. 6 scenes).
    pub reference_chatter_m: Option<f64>,
    /// RMS inner-loop error (Fig. 6 scenes).
    pub inner_loop_rmse_m: Option<f64>,
    /// Most rows binding at once.
    pub max_active: f64,
}

/// The paper's figures next to ours, for each quantity both have.
pub(crate) fn compare(p: &PaperSection, ours: &Ours) -> Vec<PaperComparison> {
    let rows = [
        (
            "overshoot on the real coordinates (m)",
            p.overshoot_m,
            Some(ours.overshoot_m),
        ),
        (
            "chattering on the reference coordinates (m)",
            p.reference_chatter_m,
            ours.reference_chatter_m,
        ),
        (
            "inner-loop position error (m, RMS)",
            p.steady_state_error_m,
            ours.inner_loop_rmse_m,
        ),
        (
            "constraints active at once",
            p.max_active_constraints.map(f64::from),
            Some(ours.max_active),
        ),
    ];
    rows.into_iter()
        .filter_map(|(quantity, paper, ours)| {
            Some(PaperComparison {
                quantity: quantity.into(),
                paper: paper?,
                ours: ours?,
            })
        })
        .collect()
}

/// The work m (u_cor − u_nom) · Δx_d the correction does on the supervised reference over one
/// tick of displacement `step` (J, with m the reference's mass).
pub(crate) fn corrective_work(mass: f64, u: &Vector3<f64>, u_nominal: &Vector3<f64>, step: &Vector3<f64>) -> f64 {
    mass * (u - u_nominal).dot(step)
}
