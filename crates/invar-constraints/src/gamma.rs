//! γ given once for all rows of a set or per row.

use serde::Deserialize;

/// The braking parameter γ of a constraint set: one value for every row, or one per row.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum Gamma {
    /// The same γ for every row.
    All(f64),
    /// One γ per row, in the set's row order.
    PerRow(Vec<f64>),
}

impl Gamma {
    /// Resolves to `n` negative values, or names what is wrong.
    pub fn resolve<const N: usize>(&self) -> Result<[f64; N], crate::ParameterError> {
        let values = match self {
            Gamma::All(g) => [*g; N],
            Gamma::PerRow(v) => {
                crate::check(
                    v.len() == N,
                    "gamma",
                    format!("needs {N} values (one per row), got {}", v.len()),
                )?;
                let mut out = [0.0; N];
                out.copy_from_slice(v);
                out
            }
        };
        crate::check(
            values.iter().all(|g| g.is_finite() && *g < 0.0),
            "gamma",
            "every γ must be negative and finite",
        )?;
        Ok(values)
    }
}
