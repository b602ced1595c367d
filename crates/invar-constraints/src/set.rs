//! What the six-row position sets have in common.

use crate::{BoxCosineFloor, CylinderSector, ParameterError};
use invar_supervisor::Row;

/// A constraint set of six position rows on a double integrator, configured from TOML.
pub trait PositionSet: serde::de::DeserializeOwned + 'static {
    /// Row names, in row order.
    fn names() -> &'static [&'static str];
    /// The plugin name.
    const PLUGIN: &'static core::ffi::CStr;
    /// Checks the parameters and resolves γ per row.
    fn checked_gamma(&self) -> Result<[f64; 6], ParameterError>;
    /// Writes the rows at position `p`, velocity `v`.
    fn write_rows(&self, gamma: &[f64; 6], p: [f64; 3], v: [f64; 3], out: &mut [Row; 6]);
    /// Per row, the factor that turns y at `p` into a distance in metres (the ABI row's
    /// `scale`), given the rows just written: 1/‖∇h‖ by default, a first-order distance; a set
    /// that knows its exact distance says so here.
    fn distance_scales(&self, _p: [f64; 3], rows: &[Row; 6]) -> [f64; 6] {
        rows.each_ref().map(|r| {
            let g = (r.a[0] * r.a[0] + r.a[1] * r.a[1] + r.a[2] * r.a[2]).sqrt();
            if g > 0.0 { 1.0 / g } else { 0.0 }
        })
    }
}

impl PositionSet for CylinderSector {
    const PLUGIN: &'static core::ffi::CStr = c"cylinder-sector";
    fn names() -> &'static [&'static str] {
        &CylinderSector::NAMES
    }
    fn checked_gamma(&self) -> Result<[f64; 6], ParameterError> {
        self.validate()
    }
    fn write_rows(&self, gamma: &[f64; 6], p: [f64; 3], v: [f64; 3], out: &mut [Row; 6]) {
        self.rows(gamma, p, v, out)
    }
    fn distance_scales(&self, p: [f64; 3], _rows: &[Row; 6]) -> [f64; 6] {
        self.distance_scales(p)
    }
}

impl PositionSet for BoxCosineFloor {
    const PLUGIN: &'static core::ffi::CStr = c"box-cosine-floor";
    fn names() -> &'static [&'static str] {
        &BoxCosineFloor::NAMES
    }
    fn checked_gamma(&self) -> Result<[f64; 6], ParameterError> {
        self.validate()
    }
    fn write_rows(&self, gamma: &[f64; 6], p: [f64; 3], v: [f64; 3], out: &mut [Row; 6]) {
        self.rows(gamma, p, v, out)
    }
    fn distance_scales(&self, p: [f64; 3], rows: &[Row; 6]) -> [f64; 6] {
        self.distance_scales(p, rows[5].y[0], &rows[5].a)
    }
}
