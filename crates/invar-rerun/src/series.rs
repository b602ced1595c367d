//! Scalar time series, buffered per tick and sent in columns (`send_columns`).

use crate::{RecordError, rr};
use rerun::RecordingStream;

/// Ticks between two column sends of the time series.
pub const FLUSH_TICKS: usize = 10_000;

/// Buffers of every scalar series, one value per tick.
pub(crate) struct SeriesBuffer {
    times: Vec<f64>,
    paths: Vec<String>,
    values: Vec<Vec<f64>>,
    next: usize,
}

impl SeriesBuffer {
    /// Buffers for these entity paths, reserved for [`FLUSH_TICKS`] ticks.
    pub(crate) fn new(paths: Vec<String>) -> SeriesBuffer {
        let values = paths.iter().map(|_| Vec::with_capacity(FLUSH_TICKS)).collect();
        SeriesBuffer {
            times: Vec::with_capacity(FLUSH_TICKS),
            paths,
            values,
            next: 0,
        }
    }

    /// Starts a tick at simulated time `t`; push exactly one value per series after it.
    pub(crate) fn start(&mut self, t: f64) {
        debug_assert!(self.next == 0 || self.next == self.paths.len());
        self.times.push(t);
        self.next = 0;
    }

    /// The next series' value for this tick.
    pub(crate) fn push(&mut self, v: f64) {
        self.values[self.next].push(v);
        self.next += 1;
    }

    /// Whether the buffers are full.
    pub(crate) fn full(&self) -> bool {
        self.times.len() >= FLUSH_TICKS
    }

    /// Sends what is buffered as columns on `sim_time` and empties the buffers.
    pub(crate) fn flush(&mut self, rec: &RecordingStream) -> Result<(), RecordError> {
        if self.times.is_empty() {
            return Ok(());
        }
        let time = rerun::TimeColumn::new_duration_secs("sim_time", self.times.iter().copied());
        for (path, values) in self.paths.iter().zip(&mut self.values) {
            let columns = rerun::Scalars::new(values.iter().copied())
                .columns_of_unit_batches()
                .map_err(rr)?;
            rec.send_columns(path.as_str(), [time.clone()], columns).map_err(rr)?;
            values.clear();
        }
        self.times.clear();
        self.next = 0;
        Ok(())
    }
}
