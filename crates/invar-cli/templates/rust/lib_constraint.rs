//! `{{name}}`: a constraint set with one row, the half-space n·x ≤ offset for the supervised
//! point (3 inputs): y = n̂·x − offset ≤ 0 (m), ẏ = n̂·ẋ, ÿ = n̂·u. Relative degree 2, γ < 0
//! the braking (m/s²) the arm can always count on against the plane.
//!
//! ```toml
//! [plugins.config]
//! normal = [0.0, 0.0, 1.0]   # the outward normal (normalised here)
//! offset = 0.42              # m
//! gamma = -30.0              # m/s², negative
//! ```

use invar_sdk::{AbiRow, Constraint, ConstraintPlugin, Context, Frame, fields};

/// The set.
pub struct {{Type}} {
    normal: [f64; 3],
    offset: f64,
    gamma: f64,
}

/// The scene's `[plugins.config]` table.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// Outward normal (any length but zero).
    pub normal: [f64; 3],
    /// The plane's offset along the unit normal (m).
    pub offset: f64,
    /// γ (m/s², negative).
    pub gamma: f64,
}

impl Constraint for {{Type}} {
    invar_sdk::stateless!();

    type Config = Config;
    const NAME: &'static core::ffi::CStr = c"{{name}}";
    const READS: u64 = fields::STATE;

    fn create(c: Config, ctx: &Context) -> Result<Self, invar_sdk::Error> {
        if ctx.inputs() != 3 {
            return Err(invar_sdk::error!("a plane bounds a 3-D point; the supervised system has {} inputs", ctx.inputs()));
        }
        let norm = c.normal.iter().map(|v| v * v).sum::<f64>().sqrt();
        if !(norm.is_finite() && norm > 0.0) {
            return Err(invar_sdk::Error::at_key("normal", "must be a non-zero vector"));
        }
        if !(c.gamma.is_finite() && c.gamma < 0.0) {
            return Err(invar_sdk::Error::at_key("gamma", format!("{} must be negative", c.gamma)));
        }
        Ok({{Type}} {
            normal: c.normal.map(|v| v / norm),
            offset: c.offset,
            gamma: c.gamma,
        })
    }

    fn row_names(&self) -> Vec<String> {
        vec!["plane".into()]
    }

    fn rows(&self, f: &Frame, out: &mut [AbiRow]) -> Result<(), invar_sdk::Error> {
        let dot = |v: &[f64]| self.normal.iter().zip(v).map(|(n, v)| n * v).sum::<f64>();
        let row = &mut out[0];
        *row = AbiRow::EMPTY;
        row.y = [dot(&f.state_position) - self.offset, dot(&f.state_velocity), 0.0];
        row.degree = 2;
        row.unit = invar_sdk::abi::units::METRE;
        row.gamma = self.gamma;
        row.a[..3].copy_from_slice(&self.normal);
        row.b = 0.0;
        row.scale = 1.0;
        Ok(())
    }
}

invar_sdk::export_plugin!(ConstraintPlugin<{{Type}}>);
