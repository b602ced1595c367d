//! `joint-limits`: the URDF joint position limits (relative degree 2) and velocity limits
//! (relative degree 1) as rows, four per joint, for any number of joints; a continuous joint
//! (no position limits) has its two velocity rows only.
//!
//! - `supervised = "joints"` (q̈ = u): the rows are direct, with exact sampled prediction.
//! - `supervised = "tool"` (ẍ = u under resolved acceleration control): through
//!   q̈ = J⁻¹(u − J̇q̇), which needs a square Jacobian (3 joints).
//!
//! Parameters: see [`invar_constraints::JointLimits`].

use invar_constraints::JointLimits;
use invar_sdk::{AbiRow, Constraint, ConstraintPlugin, Context, Frame, MAX_DOF, MAX_INPUTS, Supervised, fields};
use invar_supervisor::Row;
use std::cell::RefCell;

/// The constraint set with the robot's limits.
pub struct Limits {
    set: JointLimits,
    names: Vec<String>,
    dof: usize,
    on_joints: bool,
    prismatic: [bool; MAX_DOF],
    lower: [f64; MAX_DOF],
    upper: [f64; MAX_DOF],
    velocity: [f64; MAX_DOF],
    /// The rows that exist, as indices into the 4-per-joint layout ([`JointLimits::kept`]).
    kept: Vec<usize>,
    /// The rows before conversion, kept so that no tick initialises them afresh; on the heap
    /// (64 rows with their Hessians, about 150 KB, never built on a caller's stack).
    scratch: RefCell<Box<[Row; 4 * MAX_DOF]>>,
}

fn invert3(j: &[[f64; MAX_DOF]; 6]) -> Option<[[f64; 3]; 3]> {
    let m = |r: usize, c: usize| j[r][c];
    let det = m(0, 0) * (m(1, 1) * m(2, 2) - m(1, 2) * m(2, 1)) - m(0, 1) * (m(1, 0) * m(2, 2) - m(1, 2) * m(2, 0))
        + m(0, 2) * (m(1, 0) * m(2, 1) - m(1, 1) * m(2, 0));
    if det.abs() < 1e-12 {
        return None;
    }
    let mut inv = [[0.0; 3]; 3];
    for r in 0..3 {
        for c in 0..3 {
            let (r1, r2) = ((c + 1) % 3, (c + 2) % 3);
            let (c1, c2) = ((r + 1) % 3, (r + 2) % 3);
            inv[r][c] = (m(r1, c1) * m(r2, c2) - m(r1, c2) * m(r2, c1)) / det;
        }
    }
    Some(inv)
}

impl Constraint for Limits {
    invar_sdk::stateless!();

    type Config = JointLimits;
    const NAME: &'static core::ffi::CStr = c"joint-limits";
    const READS: u64 = fields::ROBOT;

    fn create(set: JointLimits, ctx: &Context) -> Result<Self, invar_sdk::Error> {
        set.validate().map_err(|e| e.to_string())?;
        let info = ctx.info();
        let dof = ctx.dof();
        let on_joints = match ctx.supervised() {
            Supervised::Joints => true,
            Supervised::Tool if dof == 3 => false,
            Supervised::Tool => {
                return Err(invar_sdk::error!(
                    "joint-limits on the tool needs a square Jacobian (3 joints), this robot has {dof}; \
                     use `supervised = \"joints\"` for other arms"
                ));
            }
            Supervised::Reference => {
                return Err(
                    "joint-limits does not apply when a reference is supervised (its input does not drive the joints)"
                        .into(),
                );
            }
        };
        let names = (0..dof).map(|k| format!("q{k}")).collect::<Vec<_>>();
        let kept = JointLimits::kept(
            &info.joint_lower[..dof],
            &info.joint_upper[..dof],
            &info.joint_velocity[..dof],
        );
        let all = JointLimits::names(&names);
        Ok(Limits {
            set,
            names: kept.iter().map(|&k| all[k].clone()).collect(),
            kept,
            dof,
            on_joints,
            prismatic: invar_sdk::kinematics::prismatic_joints(info),
            lower: info.joint_lower,
            upper: info.joint_upper,
            velocity: info.joint_velocity,
            scratch: RefCell::new(invar_sdk::array_on_heap(Row::new1(0.0, &[0.0], 0.0))),
        })
    }

    fn row_names(&self) -> Vec<String> {
        self.names.clone()
    }

    fn rows(&self, f: &Frame, out: &mut [AbiRow]) -> Result<(), invar_sdk::Error> {
        let n = self.dof;
        let mut gain = [[0.0; MAX_INPUTS]; MAX_DOF];
        let mut drift = [0.0; MAX_DOF];
        if self.on_joints {
            for (i, g) in gain.iter_mut().enumerate().take(n) {
                g[i] = 1.0;
            }
        } else {
            let inv = invert3(&f.jacobian).ok_or("the Jacobian is singular")?;
            for r in 0..3 {
                gain[r][..3].copy_from_slice(&inv[r]);
                drift[r] = -(0..3).map(|c| inv[r][c] * f.jdot_qdot[c]).sum::<f64>();
            }
        }
        let mut rows = self.scratch.try_borrow_mut().map_err(|_| "rows re-entered")?;
        self.set.rows(
            &f.q[..n],
            &f.qd[..n],
            &gain[..n],
            &drift[..n],
            &self.lower[..n],
            &self.upper[..n],
            &self.velocity[..n],
            self.on_joints,
            &mut rows[..],
        );
        for (o, &k) in out.iter_mut().zip(&self.kept) {
            invar_supervisor::abi::row_into_abi(&rows[k], o, f.inputs as usize);
            // Rows 4i, 4i + 1 bound joint i's position (rad, or m for a prismatic joint), the
            // other two its velocity.
            o.unit = match (k % 4 < 2, self.prismatic[k / 4]) {
                (true, false) => invar_sdk::abi::units::RADIAN,
                (true, true) => invar_sdk::abi::units::METRE,
                (false, _) => invar_sdk::abi::units::OTHER,
            };
            o.scale = 1.0;
        }
        Ok(())
    }
}

invar_sdk::export_plugin!(ConstraintPlugin<Limits>);
