//! What a row's y counts in: metres, radians or its own unit ([`AbiRow::unit`]), and its value
//! in that unit.

use invar_abi::AbiRow;

/// A row's value `v` (its y, or Φ) in reporting units (m or rad, [`AbiRow::unit`]): v times
/// the row's own [`AbiRow::scale`] (a first-order distance, v/‖∇hᵢ‖) when it gives one; else,
/// for rows with a Hessian, v/‖a‖ over the first three inputs (right on a Cartesian double
/// integrator); other rows as they are. The report and the recorder both scale with this.
pub fn in_units(r: &AbiRow, v: f64) -> f64 {
    if r.scale > 0.0 && r.scale.is_finite() {
        return v * r.scale;
    }
    if r.has_hessian == 1 {
        let n = (r.a[0] * r.a[0] + r.a[1] * r.a[1] + r.a[2] * r.a[2]).sqrt();
        if n > 0.0 {
            return v / n;
        }
    }
    v
}

/// Which position figure a row's violation counts in.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub(crate) enum RowUnit {
    /// `max_violation_m`.
    Metre,
    /// `max_violation_rad`.
    Radian,
    /// Neither (velocity rows, plain values).
    Other,
}

impl RowUnit {
    /// The unit of a frame row ([`invar_abi::units`]).
    pub(crate) fn of(r: &AbiRow) -> RowUnit {
        match r.unit {
            invar_abi::units::METRE => RowUnit::Metre,
            invar_abi::units::RADIAN => RowUnit::Radian,
            invar_abi::units::NONE if r.has_hessian == 1 => RowUnit::Metre,
            _ => RowUnit::Other,
        }
    }

    /// As the report names it.
    pub(crate) fn name(self) -> &'static str {
        match self {
            RowUnit::Metre => "m",
            RowUnit::Radian => "rad",
            RowUnit::Other => "other",
        }
    }
}
