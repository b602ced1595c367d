//! Invariance-control phases (the paper's IC1, IC2, …): spans of ticks in which some row binds,
//! with gaps shorter than [`MERGE_GAP_S`] merged. Each start and end is a text event on
//! `events` at its time, and, at the end of the run, a labelled marker on the tool path.

use crate::{RecordError, rr};
use rerun::RecordingStream;

/// Binding gaps shorter than this (s) belong to one phase (rows sliding along a wall enter and
/// leave the binding set from tick to tick).
pub const MERGE_GAP_S: f64 = 0.05;

#[derive(Clone, Copy)]
struct Phase {
    start_t: f64,
    start_p: [f32; 3],
    end_t: f64,
    end_p: [f32; 3],
    rows: u64,
}

/// Tracks the phases of one run.
pub(crate) struct Phases {
    names: Vec<String>,
    open: Option<Phase>,
    done: Vec<Phase>,
}

impl Phases {
    /// Phases over rows with these names.
    pub(crate) fn new(names: Vec<String>) -> Phases {
        Phases {
            names,
            open: None,
            done: Vec::new(),
        }
    }

    fn rows(&self, mask: u64) -> String {
        let names: Vec<&str> = (0..self.names.len())
            .filter(|i| mask & (1 << i) != 0)
            .map(|i| self.names[i].as_str())
            .collect();
        names.join(", ")
    }

    /// One tick at time `t` with the binding rows and the tool position.
    pub(crate) fn tick(&mut self, rec: &RecordingStream, t: f64, binding: u64, p: [f32; 3]) -> Result<(), RecordError> {
        match &mut self.open {
            Some(phase) if binding != 0 => {
                phase.rows |= binding;
                phase.end_t = t;
                phase.end_p = p;
            }
            Some(phase) if t - phase.end_t > MERGE_GAP_S => self.close(rec)?,
            Some(_) => {}
            None if binding != 0 => {
                let n = self.done.len() + 1;
                rec.set_duration_secs("sim_time", t);
                let text = format!("IC{n} starts: {}", self.rows(binding));
                rec.log(
                    "events",
                    &rerun::TextLog::new(text).with_level(rerun::TextLogLevel::INFO),
                )
                .map_err(rr)?;
                self.open = Some(Phase {
                    start_t: t,
                    start_p: p,
                    end_t: t,
                    end_p: p,
                    rows: binding,
                });
            }
            None => {}
        }
        Ok(())
    }

    fn close(&mut self, rec: &RecordingStream) -> Result<(), RecordError> {
        if let Some(phase) = self.open.take() {
            let n = self.done.len() + 1;
            rec.set_duration_secs("sim_time", phase.end_t);
            let text = format!(
                "IC{n} ends after {:.3} s; rows bound: {}",
                phase.end_t - phase.start_t,
                self.rows(phase.rows)
            );
            rec.log(
                "events",
                &rerun::TextLog::new(text).with_level(rerun::TextLogLevel::INFO),
            )
            .map_err(rr)?;
            self.done.push(phase);
        }
        Ok(())
    }

    /// Closes an open phase and logs every phase's start and end as labelled markers (static,
    /// `world/phases`). Returns the number of phases.
    pub(crate) fn finish(&mut self, rec: &RecordingStream) -> Result<usize, RecordError> {
        self.close(rec)?;
        if self.done.is_empty() {
            return Ok(0);
        }
        let mut points = Vec::new();
        let mut labels = Vec::new();
        let mut colors = Vec::new();
        for (k, p) in self.done.iter().enumerate() {
            points.push(p.start_p);
            labels.push(format!("IC{} start", k + 1));
            colors.push(rerun::Color::from_rgb(40, 200, 80));
            points.push(p.end_p);
            labels.push(format!("IC{} end", k + 1));
            colors.push(rerun::Color::from_rgb(220, 40, 40));
        }
        let markers = rerun::Points3D::new(points)
            .with_labels(labels)
            .with_colors(colors)
            .with_radii([0.008])
            .with_show_labels(true);
        rec.log_static("world/phases", &markers).map_err(rr)?;
        Ok(self.done.len())
    }
}
