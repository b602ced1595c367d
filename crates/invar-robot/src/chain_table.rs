//! A scene's `[chain]` table as written, and the [`ChainSpec`] it means: shared by the host and
//! by plugins that rebuild the chain from the scene text (the collision constraint).

use crate::ChainSpec;
use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use std::collections::BTreeMap;

/// `[chain]`: the chain from `base` to `tool` is simulated and controlled; every other movable
/// joint is locked (at its `lock` position, else at 0 clamped into its limits).
#[derive(Debug, Clone, Default, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChainTable {
    /// The link the chain starts at (default: the URDF's root); joints above it are locked.
    pub base: Option<String>,
    /// The tool link (default: the deepest leaf link).
    pub tool: Option<String>,
    /// The tool point in the tool link's frame (m).
    pub tool_offset: Option<[f64; 3]>,
    /// The tool frame's rotation in the tool link's frame, roll-pitch-yaw as in URDF (rad).
    pub tool_rpy: Option<[f64; 3]>,
    /// The root link's position in the world (m).
    pub mount_xyz: Option<[f64; 3]>,
    /// The root link's orientation in the world, roll-pitch-yaw (rad).
    pub mount_rpy: Option<[f64; 3]>,
    /// Positions of locked joints by name (rad or m), e.g. `{ panda_finger_joint1 = 0.02 }`.
    #[serde(default)]
    pub lock: BTreeMap<String, f64>,
}

impl ChainTable {
    /// The chain this table names; `tool_frame` is the scene's older top-level spelling of
    /// `tool`, used when `tool` is not given.
    pub fn spec(&self, tool_frame: Option<&str>) -> ChainSpec {
        ChainSpec {
            base: self.base.clone(),
            tool: self.tool.clone().or_else(|| tool_frame.map(str::to_string)),
            tool_offset: pose(self.tool_offset, self.tool_rpy),
            locked: self.lock.iter().map(|(k, v)| (k.clone(), *v)).collect(),
            mount: pose(self.mount_xyz, self.mount_rpy),
        }
    }
}

/// A pose from a position and URDF roll-pitch-yaw, both defaulting to zero.
pub fn pose(xyz: Option<[f64; 3]>, rpy: Option<[f64; 3]>) -> Isometry3<f64> {
    let [x, y, z] = xyz.unwrap_or([0.0; 3]);
    let [r, p, w] = rpy.unwrap_or([0.0; 3]);
    Isometry3::from_parts(Translation3::new(x, y, z), UnitQuaternion::from_euler_angles(r, p, w))
}
