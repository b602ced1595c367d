//! `halfspaces`: the supervised point on the inner side of any number of planes,
//! nᵢᵀp ≤ dᵢ, one row each (up to the frame's 64). On the tool or a reference the rows are
//! exact double-integrator rows; on the joints they map through the tool Jacobian
//! ([`invar_constraints::joint_space::ToolOnJoints`]). Reported in metres.
//!
//! ```toml
//! [plugins.config]
//! planes = [[0.0, 0.0, 1.0, 0.6], [1.0, 0.0, 0.0, 0.5]]   # [nx, ny, nz, d]: n normalised here
//! gamma = -20.0
//! ```

use invar_constraints::joint_space::{ToolOnJoints, point_reads, supervised_point};
use invar_sdk::{AbiRow, Constraint, ConstraintPlugin, Context, Frame, MAX_DOF, MAX_ROWS, Supervised, fields};
use invar_supervisor::Row;
use std::cell::RefCell;

/// The planes.
pub struct Halfspaces {
    planes: Vec<([f64; 3], f64)>,
    gamma: f64,
    on_joints: bool,
    prismatic: [bool; MAX_DOF],
    /// The row being written, kept so that no tick builds one afresh.
    scratch: RefCell<Row>,
}

/// The plugin's TOML table.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// `[nx, ny, nz, d]` per plane: the point must satisfy nᵀp ≤ d.
    pub planes: Vec<[f64; 4]>,
    /// γ (1/s²·m), negative.
    pub gamma: f64,
}

impl Constraint for Halfspaces {
    invar_sdk::stateless!();

    type Config = Config;
    const NAME: &'static core::ffi::CStr = c"halfspaces";
    const READS: u64 = fields::STATE | fields::ROBOT;

    fn create(c: Config, ctx: &Context) -> Result<Self, invar_sdk::Error> {
        if c.planes.is_empty() || c.planes.len() > MAX_ROWS {
            return Err(invar_sdk::error!(
                "planes: {} given, between 1 and {MAX_ROWS} expected",
                c.planes.len()
            ));
        }
        if !(c.gamma.is_finite() && c.gamma < 0.0) {
            return Err(invar_sdk::error!("gamma = {} must be negative and finite", c.gamma));
        }
        let mut planes = Vec::with_capacity(c.planes.len());
        for (i, [x, y, z, d]) in c.planes.iter().copied().enumerate() {
            let n = (x * x + y * y + z * z).sqrt();
            if !(n.is_finite() && n > 1e-9 && d.is_finite()) {
                return Err(invar_sdk::error!(
                    "planes[{i}] = [{x}, {y}, {z}, {d}]: the normal must be non-zero, all finite"
                ));
            }
            planes.push(([x / n, y / n, z / n], d / n));
        }
        Ok(Halfspaces {
            planes,
            gamma: c.gamma,
            on_joints: ctx.supervised() == Supervised::Joints,
            prismatic: invar_sdk::kinematics::prismatic_joints(ctx.info()),
            scratch: RefCell::new(Row::new1(0.0, &[], 0.0)),
        })
    }

    fn reads(&self) -> u64 {
        point_reads(self.on_joints)
    }

    fn row_names(&self) -> Vec<String> {
        (0..self.planes.len()).map(|i| format!("plane{i}")).collect()
    }

    fn rows(&self, f: &Frame, out: &mut [AbiRow]) -> Result<(), invar_sdk::Error> {
        let (p, v) = supervised_point(f, self.on_joints);
        let tool = self.on_joints.then(|| ToolOnJoints::new(f, &self.prismatic));
        let inputs = f.inputs as usize;
        let mut row = self.scratch.try_borrow_mut().map_err(|_| "rows re-entered")?;
        for (o, (n, d)) in out.iter_mut().zip(&self.planes) {
            let y = n[0] * p[0] + n[1] * p[1] + n[2] * p[2] - d;
            match &tool {
                Some(tool) => tool.write_plane(n, y, &v, self.gamma, o, inputs),
                None => {
                    row.set_plane(y, n, &v, self.gamma);
                    invar_supervisor::abi::row_into_abi(&row, o, inputs)
                }
            }
            o.unit = invar_sdk::abi::units::METRE;
            o.scale = 1.0;
        }
        Ok(())
    }
}

invar_sdk::export_plugin!(ConstraintPlugin<Halfspaces>);
