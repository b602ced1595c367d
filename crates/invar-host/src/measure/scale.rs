//! A metre row's value checked against the host's own distance: the factor a row declares to
//! turn y into a distance ([`AbiRow::scale`]) is the set's word; where the row itself holds
//! ∇h, the host forms the first-order distance y/‖∇h‖ and uses it instead of a declared
//! scale more than [`SCALE_FACTOR`] away from it.

use crate::measure::unit::{RowUnit, in_units};
use invar_abi::AbiRow;

/// How far (as a factor either way) a declared scale may be from the host's first-order
/// 1/‖∇h‖ before the host reports the disagreement and counts its own distance. Exact scales
/// of curved boundaries stay well inside it near the boundary (the sector's radius rows:
/// 1/(r + R) against 1/(2R), a factor of about 1).
pub(crate) const SCALE_FACTOR: f64 = 10.0;

/// A row's value in its reporting unit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Checked {
    /// The value counted in the figures.
    pub(crate) value: f64,
    /// declared ÷ host's first-order scale, when they disagree beyond [`SCALE_FACTOR`].
    pub(crate) disagreement: Option<f64>,
}

/// The host's own first-order scale 1/‖∇h‖ of a row, where the row holds ∇h: a metre row of
/// relative degree 2 on a Cartesian double integrator (`cartesian`: the tool or a reference
/// is supervised), whose a is ∇h. `None` elsewhere: on the joints a = Jᵀ∇h at a point of the
/// arm the host is not told.
pub(crate) fn first_order_scale(r: &AbiRow, cartesian: bool) -> Option<f64> {
    if !cartesian || r.degree != 2 || RowUnit::of(r) != RowUnit::Metre {
        return None;
    }
    let n = (r.a[0] * r.a[0] + r.a[1] * r.a[1] + r.a[2] * r.a[2]).sqrt();
    (n.is_finite() && n > 0.0).then(|| 1.0 / n)
}

/// `v` (the row's y, or Φ) in the row's unit ([`in_units`]), the declared scale checked
/// where the host can and a violation is at stake (`v > 0`).
pub(crate) fn checked(r: &AbiRow, v: f64, cartesian: bool) -> Checked {
    let value = in_units(r, v);
    if v > 0.0
        && let Some(own) = first_order_scale(r, cartesian)
    {
        let ratio = value / (v * own);
        if !(1.0 / SCALE_FACTOR..=SCALE_FACTOR).contains(&ratio) {
            return Checked {
                value: v * own,
                disagreement: Some(ratio),
            };
        }
    }
    Checked {
        value,
        disagreement: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use invar_abi::units;

    fn row(scale: f64, a: [f64; 3]) -> AbiRow {
        let mut r = AbiRow {
            degree: 2,
            has_hessian: 1,
            unit: units::METRE,
            scale,
            ..AbiRow::EMPTY
        };
        r.a[..3].copy_from_slice(&a);
        r
    }

    #[test]
    fn a_tiny_declared_scale_is_replaced_by_the_hosts_distance() {
        // y = 0.02 of h = 2 (z − 0.4): 1 cm above the plane.
        let r = row(1e-12, [0.0, 0.0, 2.0]);
        let c = checked(&r, 0.02, true);
        assert!((c.value - 0.01).abs() < 1e-15, "{c:?}");
        assert!(c.disagreement.is_some_and(|d| (d - 2e-12).abs() < 1e-24), "{c:?}");
        // A scale within the factor stands as declared (an exact scale of a curved row).
        let c = checked(&row(0.3, [0.0, 0.0, 2.0]), 0.02, true);
        assert_eq!(
            c,
            Checked {
                value: 0.3 * 0.02,
                disagreement: None
            }
        );
        // A far too large one is refused too.
        assert!(checked(&row(1e3, [0.0, 0.0, 2.0]), 0.02, true).disagreement.is_some());
    }

    #[test]
    fn where_the_host_cannot_form_the_gradient_the_declared_scale_stands() {
        let r = row(1e-12, [0.0, 0.0, 2.0]);
        // On the joints, a is Jᵀ∇h.
        assert_eq!(checked(&r, 0.02, false).disagreement, None);
        // Inside the set nothing is at stake.
        assert_eq!(checked(&r, -0.02, true).disagreement, None);
        // Radian rows are not distances in metres.
        let mut rad = r;
        rad.unit = units::RADIAN;
        assert_eq!(first_order_scale(&rad, true), None);
        // A row whose a is zero gives no distance.
        assert_eq!(first_order_scale(&row(1.0, [0.0; 3]), true), None);
    }
}
