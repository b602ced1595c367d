//! Joint position and velocity limits as rows on a Cartesian double integrator ẍ = u driven
//! through resolved acceleration control, q̈ = J⁻¹(u − J̇q̇).

use crate::{ParameterError, check};
use invar_supervisor::{MAX_INPUTS, Row};
use serde::Deserialize;

/// Per joint i, four rows: q_i ≤ upper − margin and q_i ≥ lower + margin (relative degree 2,
/// braking γ in rad/s²), q̇_i ≤ v_max and −q̇_i ≤ v_max (relative degree 1).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointLimits {
    /// Distance kept from the URDF position limits (rad), ≥ 0.
    #[serde(default)]
    pub margin: f64,
    /// Braking acceleration for the position rows (rad/s², negative).
    pub gamma: f64,
    /// Factor on the URDF velocity limits (0 < f ≤ 1; default 1).
    #[serde(default = "one")]
    pub velocity_scale: f64,
}

fn one() -> f64 {
    1.0
}

impl JointLimits {
    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), ParameterError> {
        check(
            self.margin.is_finite() && self.margin >= 0.0,
            "margin",
            "must be finite and ≥ 0",
        )?;
        check(
            self.gamma.is_finite() && self.gamma < 0.0,
            "gamma",
            "must be negative and finite",
        )?;
        check(
            self.velocity_scale > 0.0 && self.velocity_scale <= 1.0,
            "velocity_scale",
            "must be in (0, 1]",
        )?;
        Ok(())
    }

    /// Row names for `n` joints named `joints`: `<joint>_upper`, `<joint>_lower`,
    /// `<joint>_velocity_upper`, `<joint>_velocity_lower`.
    pub fn names(joints: &[String]) -> Vec<String> {
        joints
            .iter()
            .flat_map(|j| {
                [
                    format!("{j}_upper"),
                    format!("{j}_lower"),
                    format!("{j}_velocity_upper"),
                    format!("{j}_velocity_lower"),
                ]
            })
            .collect()
    }

    /// Which rows of the 4-per-joint layout of [`JointLimits::rows`] exist for these limits:
    /// a position row only where its limit is finite (a continuous joint has none), a velocity
    /// row where the speed limit is finite. Indices into that layout, in order.
    pub fn kept(lower: &[f64], upper: &[f64], vmax: &[f64]) -> Vec<usize> {
        (0..lower.len())
            .flat_map(|i| {
                [
                    (4 * i, upper[i].is_finite()),
                    (4 * i + 1, lower[i].is_finite()),
                    (4 * i + 2, vmax[i].is_finite()),
                    (4 * i + 3, vmax[i].is_finite()),
                ]
            })
            .filter_map(|(k, exists)| exists.then_some(k))
            .collect()
    }

    /// Writes 4 rows per joint into `out`, for joint accelerations q̈ᵢ = gainᵢᵀu + driftᵢ under
    /// the supervised input u: on a Cartesian double integrator through resolved acceleration
    /// control gainᵢ is row i of J⁻¹ and drift = −J⁻¹J̇q̇; on the joints (q̈ = u) gainᵢ = eᵢ and
    /// drift = 0, and the position rows then carry their (zero) Hessian, so that sampled mode
    /// predicts them exactly. `lower`, `upper`, `vmax` are the URDF limits. A row whose limit
    /// is infinite (a continuous joint's position rows) is left as it is in `out`: not a row,
    /// and no stand-in value ([`JointLimits::kept`] says which rows are). Rows are rewritten in
    /// place ([`Row::set_plane`]): `out` holds fresh rows or this call's from an earlier
    /// tick, for the same joint count.
    #[allow(clippy::too_many_arguments)]
    pub fn rows(
        &self,
        q: &[f64],
        qd: &[f64],
        gain: &[[f64; MAX_INPUTS]],
        drift: &[f64],
        lower: &[f64],
        upper: &[f64],
        vmax: &[f64],
        on_joints: bool,
        out: &mut [Row],
    ) {
        for i in 0..q.len() {
            let a = gain[i];
            let neg = a.map(|v| -v);
            let b = drift[i];
            let (hi, lo) = (q[i] - (upper[i] - self.margin), (lower[i] + self.margin) - q[i]);
            // y = ±qᵢ + c: on the joints ẏ = ±q̇ᵢ and ÿ = ±uᵢ follow from the gradient ±eᵢ and
            // the state's velocity.
            // Rows are rewritten in place, not built anew (a position row's zero Hessian stays).
            if upper[i].is_finite() {
                if on_joints {
                    out[4 * i].set_plane(hi, &a[..q.len()], qd, self.gamma);
                } else {
                    out[4 * i] = Row::new2(hi, qd[i], self.gamma, &a, b);
                }
            }
            if lower[i].is_finite() {
                if on_joints {
                    out[4 * i + 1].set_plane(lo, &neg[..q.len()], qd, self.gamma);
                } else {
                    out[4 * i + 1] = Row::new2(lo, -qd[i], self.gamma, &neg, -b);
                }
            }
            if vmax[i].is_finite() {
                let v = vmax[i] * self.velocity_scale;
                out[4 * i + 2].set1(qd[i] - v, &a, b);
                out[4 * i + 3].set1(-qd[i] - v, &neg, -b);
            }
        }
    }
}
