//! Joint position and velocity limits as rows on a Cartesian double integrator ẍ = u driven
//! through resolved acceleration control, q̈ = J⁻¹(u − J̇q̇).

use crate::{ParameterError, check};
use invar_supervisor::Row;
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

    /// Writes 4 rows per joint into `out`. `jinv` is J⁻¹ (row i = joint i's gain on u, n × 3),
    /// `jinv_bias` is J⁻¹J̇q̇; `lower`, `upper`, `vmax` are the URDF limits. Joints with infinite
    /// position limits (continuous) get rows that never bind.
    #[allow(clippy::too_many_arguments)]
    pub fn rows(
        &self,
        q: &[f64],
        qd: &[f64],
        jinv: &[[f64; 3]],
        jinv_bias: &[f64],
        lower: &[f64],
        upper: &[f64],
        vmax: &[f64],
        out: &mut [Row],
    ) {
        for i in 0..q.len() {
            let a = jinv[i];
            let neg = [-a[0], -a[1], -a[2]];
            let b = -jinv_bias[i];
            let finite = |x: f64| if x.is_finite() { x } else { f64::MAX.sqrt() };
            out[4 * i] = Row::new2(q[i] - finite(upper[i] - self.margin), qd[i], self.gamma, &a, b);
            out[4 * i + 1] = Row::new2(finite(lower[i] + self.margin) - q[i], -qd[i], self.gamma, &neg, -b);
            let v = finite(vmax[i] * self.velocity_scale);
            out[4 * i + 2] = Row::new1(qd[i] - v, &a, b);
            out[4 * i + 3] = Row::new1(-qd[i] - v, &neg, -b);
        }
    }
}
