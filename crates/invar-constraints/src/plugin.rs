//! A constraint-set plugin for any [`PositionSet`] (feature `plugin`): the set's rows on the
//! supervised position, written into the plugin's slot of the frame. On the joints
//! (`supervised = "joints"`) the rows are the set's rows on the tool point, mapped through the
//! tool's Jacobian ([`crate::joint_space::tool_row_on_joints`]).

use crate::PositionSet;
use crate::joint_space::tool_row_on_joints;
use invar_sdk::{AbiRow, Constraint, Context, Frame, MAX_DOF, Supervised, fields};
use invar_supervisor::Row;

/// The constraint set `S` as a plugin: export it with
/// `invar_sdk::export_plugin!(invar_sdk::ConstraintPlugin<SetPlugin<S>>)`.
pub struct SetPlugin<S: PositionSet> {
    set: S,
    gamma: [f64; 6],
    on_joints: bool,
    prismatic: [bool; MAX_DOF],
}

impl<S: PositionSet> Constraint for SetPlugin<S> {
    invar_sdk::stateless!();

    type Config = S;
    const NAME: &'static core::ffi::CStr = S::PLUGIN;
    const READS: u64 = fields::STATE | fields::ROBOT;

    fn create(set: S, ctx: &Context) -> Result<Self, String> {
        let gamma = set.checked_gamma().map_err(|e| e.to_string())?;
        Ok(SetPlugin {
            set,
            gamma,
            on_joints: ctx.supervised() == Supervised::Joints,
            prismatic: invar_sdk::kinematics::prismatic_joints(ctx.info()),
        })
    }

    fn row_names(&self) -> Vec<String> {
        S::names().iter().map(|s| s.to_string()).collect()
    }

    fn rows(&self, f: &Frame, out: &mut [AbiRow]) -> Result<(), String> {
        let mut rows = [Row::new1(0.0, &[0.0], 0.0); 6];
        if self.on_joints {
            self.set
                .write_rows(&self.gamma, f.tool_position, f.tool_velocity, &mut rows);
            for r in &mut rows {
                *r = tool_row_on_joints(r, f, &self.prismatic);
            }
        } else {
            let p = [f.state_position[0], f.state_position[1], f.state_position[2]];
            let v = [f.state_velocity[0], f.state_velocity[1], f.state_velocity[2]];
            self.set.write_rows(&self.gamma, p, v, &mut rows);
        }
        for (o, r) in out.iter_mut().zip(&rows) {
            *o = invar_supervisor::abi::row_to_abi(r);
        }
        Ok(())
    }
}
