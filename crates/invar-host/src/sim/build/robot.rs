//! The robot of a scene: its URDF, and the chain from base to tool the scene picks.

use crate::error::{HostError, Location};
use crate::scene::{ChainSection, Scene};
use invar_robot::{Joint, Robot, SerialChain};

/// The scene's robot and its chain.
pub(super) struct Arm {
    pub(super) robot: Robot,
    pub(super) chain: SerialChain,
    /// The chain's joints, base to tool.
    pub(super) joints: Vec<Joint>,
    /// Where the scene names it.
    pub(super) at: Location,
}

/// Loads the URDF the scene names and its chain (`[chain]`, `tool_frame`); logs the chain's
/// warnings and the joints locked off it.
pub(super) fn load(scene: &Scene) -> Result<Arm, HostError> {
    let f = &scene.file;
    let at = scene.location(f.robot.span().start);
    let path = scene.dir().join(f.robot.get_ref());
    let robot = Robot::from_urdf_file(&path).map_err(|e| HostError::Robot {
        at: at.clone(),
        message: e.to_string(),
    })?;
    let ch = &f.chain;
    let spec = ch.spec(f.tool_frame.as_deref());
    let chain = robot.chain(&spec).map_err(|e| HostError::Robot {
        at: if ch == &ChainSection::default() {
            at.clone()
        } else {
            scene.locate(&["chain"])
        },
        message: e.to_string(),
    })?;
    for w in chain.warnings(&robot) {
        tracing::warn!("{}", w.located(&path));
    }
    for (j, q) in &chain.locked {
        tracing::info!(
            joint = %robot.joints[*j].name,
            position = q,
            "off the base-to-tool chain: locked ([chain] lock)"
        );
    }
    let joints = chain.joints.iter().map(|&j| robot.joints[j].clone()).collect();
    Ok(Arm {
        robot,
        chain,
        joints,
        at,
    })
}
