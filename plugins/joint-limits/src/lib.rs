//! `joint-limits`: the URDF joint position and velocity limits as rows on the tool's Cartesian
//! double integrator (through q̈ = J⁻¹(u − J̇q̇)); for `supervised = "robot"` scenes with a
//! square Jacobian. Parameters: see [`invar_constraints::JointLimits`].

use invar_constraints::JointLimits;
use invar_sdk::{AbiRow, Constraint, ConstraintPlugin, Context, Frame, MAX_DOF, fields};
use invar_supervisor::Row;

/// The constraint set with the robot's limits.
pub struct Limits {
    set: JointLimits,
    names: Vec<String>,
    lower: [f64; MAX_DOF],
    upper: [f64; MAX_DOF],
    velocity: [f64; MAX_DOF],
    rows: [Row; 12],
}

fn invert3(j: &[[f64; MAX_DOF]; 3]) -> Option<[[f64; 3]; 3]> {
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

    fn create(set: JointLimits, ctx: &Context) -> Result<Self, String> {
        set.validate().map_err(|e| e.to_string())?;
        let info = ctx.info();
        if info.dof != 3 {
            return Err(format!(
                "joint-limits needs a 3-joint arm (square Jacobian), this robot has {}",
                info.dof
            ));
        }
        let names = (0..3).map(|k| format!("q{k}")).collect::<Vec<_>>();
        Ok(Limits {
            set,
            names: JointLimits::names(&names),
            lower: info.joint_lower,
            upper: info.joint_upper,
            velocity: info.joint_velocity,
            rows: [Row::new1(0.0, &[0.0], 0.0); 12],
        })
    }

    fn row_names(&self) -> Vec<String> {
        self.names.clone()
    }

    fn rows(&mut self, f: &Frame, out: &mut [AbiRow]) -> Result<(), String> {
        let inv = invert3(&f.jacobian).ok_or("the Jacobian is singular")?;
        let bias: [f64; 3] = std::array::from_fn(|r| (0..3).map(|c| inv[r][c] * f.jdot_qdot[c]).sum());
        self.set.rows(
            &f.q[..3],
            &f.qd[..3],
            &inv,
            &bias,
            &self.lower[..3],
            &self.upper[..3],
            &self.velocity[..3],
            &mut self.rows,
        );
        for (o, r) in out.iter_mut().zip(&self.rows) {
            *o = invar_supervisor::abi::row_to_abi(r);
        }
        Ok(())
    }
}

invar_sdk::export_plugin!(ConstraintPlugin<Limits>);
