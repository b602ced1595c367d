//! The blueprint: the 3D scene beside the plots that reproduce the paper's figures (Fig. 4–5:
//! the constraint outputs over time; Fig. 8–10: the floor output on the reference and the real
//! coordinates, and the operator force), the rest in tabs below.

use crate::{RecordError, rr};
use rerun::RecordingStream;
use rerun::blueprint::components::{PanelState, PlayState};
use rerun::blueprint::{
    Blueprint, BlueprintActivation, BlueprintPanel, ContainerLike, Horizontal, SelectionPanel, Spatial3DView, Tabs,
    TextLogView, TimePanel, TimeSeriesView, Vertical,
};

/// What the scene has, which decides the plots.
pub(crate) struct Layout {
    /// The supervised system is a reference (Fig. 6): plot y on the reference too.
    pub reference: bool,
    /// An operator plugin applies a force at the tool.
    pub operator: bool,
}

fn plot(name: &str, contents: &[&str]) -> ContainerLike {
    TimeSeriesView::new(name)
        .with_origin("/plots")
        .with_contents(contents.iter().map(|c| c.to_string()))
        .into()
}

impl Layout {
    /// Sends the blueprint (made active and the default for `invar` recordings).
    pub(crate) fn send(&self, rec: &RecordingStream) -> Result<(), RecordError> {
        let mut figures = vec![plot("constraint outputs yᵢ (m), real coordinates", &["/plots/y/**"])];
        if self.reference {
            figures.push(plot("yᵢ on the reference x_d (m)", &["/plots/y_reference/**"]));
        }
        if self.operator {
            figures.push(plot("operator force (N)", &["/plots/operator_force/**"]));
        } else {
            figures.push(plot(
                "input: nominal vs corrected (m/s²)",
                &["/plots/u_nominal/**", "/plots/u_corrected/**"],
            ));
        }
        let mut tabs = vec![
            plot("Φᵢ", &["/plots/phi/**", "/plots/phi_max"]),
            plot(
                "joint torques and limits (N·m)",
                &["/plots/tau/**", "/plots/tau_limits/**"],
            ),
            plot("active constraints", &["/plots/active_constraints"]),
            plot("supervisor time per tick (µs)", &["/plots/supervisor_us"]),
        ];
        if self.operator {
            tabs.insert(
                1,
                plot(
                    "input: nominal vs corrected (m/s²)",
                    &["/plots/u_nominal/**", "/plots/u_corrected/**"],
                ),
            );
        }
        tabs.push(
            TextLogView::new("invariance-control phases")
                .with_origin("/events")
                .into(),
        );
        let left = Vertical::new([Spatial3DView::new("robot, constraints, paths")
            .with_origin("/world")
            .into()]);
        let right = Vertical::new([Vertical::new(figures).into(), Tabs::new(tabs).into()]).with_row_shares([2.0, 1.0]);
        let root = Horizontal::new([left.into(), right.into()]).with_column_shares([1.0, 1.0]);
        // Side panels folded away; the time panel folded to its play bar on `sim_time`,
        // following the data to its end.
        Blueprint::new(root)
            .with_auto_views(false)
            .with_blueprint_panel(BlueprintPanel::from_state(PanelState::Collapsed))
            .with_selection_panel(SelectionPanel::from_state(PanelState::Collapsed))
            .with_time_panel(
                TimePanel::new()
                    .with_state(PanelState::Collapsed)
                    .with_timeline("sim_time")
                    .with_play_state(PlayState::Following),
            )
            .send(rec, BlueprintActivation::default())
            .map_err(rr)
    }
}
