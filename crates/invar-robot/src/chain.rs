//! The serial chain from the root link to the tool link: what the model and the plant simulate.

use crate::description::Robot;
use crate::error::RobotError;
use nalgebra::Isometry3;

/// Largest number of movable joints in a chain (the fixed capacity of the model and the tick frame).
pub const MAX_DOF: usize = 8;

/// A serial kinematic chain extracted from a [`Robot`].
///
/// Links joined by fixed joints are merged into *bodies*: body 0 is fixed to the world (the root
/// link and everything rigidly attached to it); body `k + 1` moves with movable joint `k`, and its
/// frame is the child link frame of that joint.
#[derive(Debug, Clone)]
pub struct SerialChain {
    /// Indices into [`Robot::joints`] of the movable joints, root to tool.
    pub joints: Vec<usize>,
    /// Index into [`Robot::links`] of the tool link; its origin is the tool point.
    pub tool_link: usize,
    /// For every link: the body it belongs to and its pose in that body's frame.
    pub link_body: Vec<(usize, Isometry3<f64>)>,
    /// Pose of movable joint `k`'s frame in body `k`'s frame (fixed joints before it folded in).
    pub joint_origins: Vec<Isometry3<f64>>,
    /// Pose of the tool link frame in the last body's frame.
    pub tool: Isometry3<f64>,
}

impl SerialChain {
    /// Number of movable joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The links of body `b`, with their poses in the body frame.
    pub fn body_links(&self, b: usize) -> impl Iterator<Item = (usize, &Isometry3<f64>)> {
        self.link_body
            .iter()
            .enumerate()
            .filter(move |(_, (body, _))| *body == b)
            .map(|(l, (_, pose))| (l, pose))
    }
}

impl Robot {
    /// Extracts the serial chain that ends at `tool_link` (a link name), or at the deepest leaf
    /// link when `None`. Fails if a movable joint is off the root-to-tool path, if the deepest
    /// leaf is ambiguous, or if the chain exceeds [`MAX_DOF`].
    pub fn serial_chain(&self, tool_link: Option<&str>) -> Result<SerialChain, RobotError> {
        let depth = |mut l: usize| {
            let mut d = 0;
            while let Some(j) = self.links[l].parent_joint {
                l = self.joints[j].parent;
                d += 1;
            }
            d
        };
        let tool = match tool_link {
            Some(name) => self
                .link_index(name)
                .ok_or_else(|| RobotError::UnknownToolLink(name.to_string()))?,
            None => {
                let leaves: Vec<usize> = (0..self.links.len())
                    .filter(|&l| self.children(l).next().is_none())
                    .collect();
                let max = leaves.iter().map(|&l| depth(l)).max().unwrap_or(0);
                let deepest: Vec<usize> = leaves.into_iter().filter(|&l| depth(l) == max).collect();
                if deepest.len() != 1 {
                    let names: Vec<&str> = deepest
                        .iter()
                        .map(|&l| self.links[l].name.as_str())
                        .collect();
                    return Err(RobotError::NotSerial(format!(
                        "the deepest leaf link is ambiguous ({}); name the tool frame explicitly",
                        names.join(", ")
                    )));
                }
                deepest[0]
            }
        };
        // Movable joints on the path root → tool.
        let mut on_path = vec![false; self.joints.len()];
        let mut l = tool;
        while let Some(j) = self.links[l].parent_joint {
            on_path[j] = true;
            l = self.joints[j].parent;
        }
        let mut joints = Vec::new();
        let mut joint_origins = Vec::new();
        let mut link_body = vec![(0usize, Isometry3::identity()); self.links.len()];
        for (li, link) in self.links.iter().enumerate().skip(1) {
            let ji = link
                .parent_joint
                .expect("non-root links have a parent joint");
            let j = &self.joints[ji];
            let (pb, ppose) = link_body[j.parent];
            if j.kind.is_movable() {
                if !on_path[ji] {
                    return Err(RobotError::NotSerial(format!(
                        "movable joint `{}` is not on the path from `{}` to the tool link `{}`",
                        j.name, self.links[0].name, self.links[tool].name
                    )));
                }
                joints.push(ji);
                joint_origins.push(ppose * j.origin);
                link_body[li] = (joints.len(), Isometry3::identity());
            } else {
                link_body[li] = (pb, ppose * j.origin);
            }
        }
        if joints.len() > MAX_DOF {
            return Err(RobotError::TooManyJoints {
                dof: joints.len(),
                max: MAX_DOF,
            });
        }
        let (tool_body, tool_pose) = link_body[tool];
        if tool_body != joints.len() {
            return Err(RobotError::NotSerial(format!(
                "the tool link `{}` is not moved by the last movable joint",
                self.links[tool].name
            )));
        }
        Ok(SerialChain {
            joints,
            tool_link: tool,
            link_body,
            joint_origins,
            tool: tool_pose,
        })
    }
}
