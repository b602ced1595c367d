//! A constraint-set plugin for any [`PositionSet`] (feature `plugin`): the set's rows on the
//! supervised position, written into the plugin's slot of the frame. On the joints
//! (`supervised = "joints"`) the rows are the set's rows on the tool point, mapped through the
//! tool's Jacobian ([`crate::joint_space::ToolOnJoints`]).

use crate::PositionSet;
use crate::joint_space::{ToolOnJoints, point_reads, supervised_point};
use invar_sdk::{AbiRow, Constraint, Context, Frame, MAX_DOF, Supervised, fields};
use invar_supervisor::Row;
use invar_supervisor::abi::row_into_abi;
use std::cell::RefCell;

/// The constraint set `S` as a plugin: export it with
/// `invar_sdk::export_plugin!(invar_sdk::ConstraintPlugin<SetPlugin<S>>)`.
pub struct SetPlugin<S: PositionSet> {
    set: S,
    gamma: [f64; 6],
    on_joints: bool,
    prismatic: [bool; MAX_DOF],
    /// The set's rows before conversion, kept so that no tick initialises them afresh.
    scratch: RefCell<[Row; 6]>,
}

impl<S: PositionSet> Constraint for SetPlugin<S> {
    invar_sdk::stateless!();

    type Config = S;
    const NAME: &'static core::ffi::CStr = S::PLUGIN;
    const READS: u64 = fields::STATE | fields::ROBOT;

    fn create(set: S, ctx: &Context) -> Result<Self, invar_sdk::Error> {
        let gamma = set.checked_gamma().map_err(|e| e.to_string())?;
        Ok(SetPlugin {
            set,
            gamma,
            on_joints: ctx.supervised() == Supervised::Joints,
            prismatic: invar_sdk::kinematics::prismatic_joints(ctx.info()),
            scratch: RefCell::new([Row::new1(0.0, &[0.0], 0.0); 6]),
        })
    }

    fn reads(&self) -> u64 {
        point_reads(self.on_joints)
    }

    fn row_names(&self) -> Vec<String> {
        S::names().iter().map(|s| s.to_string()).collect()
    }

    fn rows(&self, f: &Frame, out: &mut [AbiRow]) -> Result<(), invar_sdk::Error> {
        let mut rows = self.scratch.try_borrow_mut().map_err(|_| "rows re-entered")?;
        let inputs = f.inputs as usize;
        let (p, v) = supervised_point(f, self.on_joints);
        self.set.write_rows(&self.gamma, p, v, &mut rows);
        // Reported as y × scale in metres: the set's exact distance where it knows it, else
        // y/‖∇h‖ with the Cartesian gradient (first order).
        let scales = self.set.distance_scales(p, &rows);
        let tool = self.on_joints.then(|| ToolOnJoints::new(f, &self.prismatic));
        for ((o, r), scale) in out.iter_mut().zip(rows.iter()).zip(scales) {
            if let Some(tool) = &tool {
                tool.write_row(r, o, inputs);
            } else {
                row_into_abi(r, o, inputs);
            }
            o.unit = invar_sdk::abi::units::METRE;
            o.scale = scale;
        }
        Ok(())
    }
}
