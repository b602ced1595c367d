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
}
