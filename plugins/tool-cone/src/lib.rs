//! `tool-cone`: an orientation row for `supervised = "joints"`. A unit axis fixed to the tool
//! (`axis`, in the tool link's frame) stays within `angle` of a world `direction`:
//! y = cos(angle) − dᵀa(q) ≤ 0, relative degree 2 on q̈ = u, through the angular motion of the
//! tool (ẏ = −(a × d)ᵀ J_ω q̇). The row carries its exact gradient and Hessian in q, so sampled
//! mode predicts it to second order in the step. Reported in radians (first order:
//! y / sin(angle)).
//!
//! ```toml
//! [plugins.config]
//! axis = [0.0, 0.0, 1.0]        # in the tool frame
//! direction = [0.0, 0.0, 1.0]   # world
//! angle = 0.5                   # rad, in (0, π)
//! gamma = -20.0                 # braking (1/s²), negative
//! ```

use invar_sdk::kinematics::{axis_gradient_hessian, prismatic_joints};
use invar_sdk::{AbiRow, Constraint, ConstraintPlugin, Context, Frame, MAX_DOF, Supervised, fields};

/// The cone.
pub struct ToolCone {
    axis: [f64; 3],
    direction: [f64; 3],
    cos_angle: f64,
    scale: f64,
    gamma: f64,
    prismatic: [bool; MAX_DOF],
}

/// The plugin's TOML table.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// The constrained axis in the tool link's frame (normalised here).
    pub axis: [f64; 3],
    /// The cone's world direction (normalised here).
    pub direction: [f64; 3],
    /// The cone's half-angle (rad), in (0, π).
    pub angle: f64,
    /// γ, negative.
    pub gamma: f64,
}

fn unit(name: &str, v: [f64; 3]) -> Result<[f64; 3], invar_sdk::Error> {
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    if !(n.is_finite() && n > 1e-9) {
        return Err(invar_sdk::error!("{name} = {v:?} must be a finite, non-zero vector"));
    }
    Ok(v.map(|x| x / n))
}

impl Constraint for ToolCone {
    invar_sdk::stateless!();

    type Config = Config;
    const NAME: &'static core::ffi::CStr = c"tool-cone";
    const READS: u64 = fields::ROBOT;

    fn create(c: Config, ctx: &Context) -> Result<Self, invar_sdk::Error> {
        if ctx.supervised() != Supervised::Joints {
            return Err("tool-cone is a row on the joints: use it with `supervised = \"joints\"`".into());
        }
        if !(c.angle > 0.0 && c.angle < std::f64::consts::PI) {
            return Err(invar_sdk::error!("angle = {} must be in (0, π)", c.angle));
        }
        if !(c.gamma.is_finite() && c.gamma < 0.0) {
            return Err(invar_sdk::error!("gamma = {} must be negative and finite", c.gamma));
        }
        Ok(ToolCone {
            axis: unit("axis", c.axis)?,
            direction: unit("direction", c.direction)?,
            cos_angle: c.angle.cos(),
            scale: 1.0 / c.angle.sin(),
            gamma: c.gamma,
            prismatic: prismatic_joints(ctx.info()),
        })
    }

    fn row_names(&self) -> Vec<String> {
        vec!["cone".into()]
    }

    fn rows(&self, f: &Frame, out: &mut [AbiRow]) -> Result<(), invar_sdk::Error> {
        let n = f.dof as usize;
        let r = &f.tool_rotation;
        let a: [f64; 3] = std::array::from_fn(|i| (0..3).map(|k| r[i][k] * self.axis[k]).sum());
        let d = &self.direction;
        let (grad, hess) = axis_gradient_hessian(f, n, &a, d, &self.prismatic);
        let y = self.cos_angle - (a[0] * d[0] + a[1] * d[1] + a[2] * d[2]);
        invar_supervisor::abi::position_into_abi(&mut out[0], y, &grad[..n], &hess, &f.qd[..n], self.gamma);
        out[0].unit = invar_sdk::abi::units::RADIAN;
        out[0].scale = self.scale;
        Ok(())
    }
}

invar_sdk::export_plugin!(ConstraintPlugin<ToolCone>);
