//! The serial chain from the root link to the tool link: what the model and the plant simulate.

use crate::description::{Inertial, Robot};
use crate::error::RobotError;
use nalgebra::{Isometry3, Matrix3, Point3, Vector3};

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

    /// Mass properties of body `b` in its frame: its links' inertials merged (parallel-axis
    /// theorem), each link's mass and inertia multiplied by `scale(link)`. `None` if massless.
    pub fn body_inertial(&self, robot: &Robot, b: usize, scale: impl Fn(usize) -> f64) -> Option<Inertial> {
        let mut mass = 0.0;
        let mut first_moment = Vector3::zeros();
        let mut parts: Vec<(f64, Vector3<f64>, Matrix3<f64>)> = Vec::new();
        for (l, pose) in self.body_links(b) {
            let Some(i) = robot.links[l].inertial else {
                continue;
            };
            let s = scale(l);
            let c = (pose * Point3::from(i.com)).coords;
            let r = pose.rotation.to_rotation_matrix();
            let m = i.mass * s;
            mass += m;
            first_moment += c * m;
            parts.push((m, c, r.matrix() * i.inertia * r.matrix().transpose() * s));
        }
        if mass <= 0.0 {
            return None;
        }
        let com = first_moment / mass;
        let inertia = parts.iter().fold(Matrix3::zeros(), |acc, (m, c, i)| {
            let r = c - com;
            acc + i + (Matrix3::identity() * r.norm_squared() - r * r.transpose()) * *m
        });
        Some(Inertial { mass, com, inertia })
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
                    let names: Vec<&str> = deepest.iter().map(|&l| self.links[l].name.as_str()).collect();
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
            let ji = link.parent_joint.expect("non-root links have a parent joint");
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

#[cfg(test)]
mod tests {
    use crate::Robot;

    #[test]
    fn body_inertial_merges_with_parallel_axis() {
        // Two 1 kg point-like links 0.2 m apart on one body: com midway, I_yy = 2 · 1 · 0.1².
        let urdf = r#"<robot name="two">
          <link name="base"/>
          <link name="a"><inertial><mass value="1"/><inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/></inertial></link>
          <link name="b"><inertial><mass value="1"/><inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/></inertial></link>
          <joint name="j" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 1 0"/>
            <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
          <joint name="f" type="fixed"><origin xyz="0.2 0 0" rpy="0 0 0.5"/><parent link="a"/><child link="b"/></joint>
        </robot>"#;
        let robot = Robot::from_urdf_str(urdf, None).unwrap();
        let chain = robot.serial_chain(None).unwrap();
        assert_eq!(robot.links[chain.tool_link].name, "b");
        let i = chain.body_inertial(&robot, 1, |_| 1.0).unwrap();
        assert!((i.mass - 2.0).abs() < 1e-15);
        assert!((i.com.x - 0.1).abs() < 1e-15);
        assert!((i.inertia[(1, 1)] - 0.02).abs() < 1e-15);
        assert!((i.inertia[(2, 2)] - 0.02).abs() < 1e-15);
        assert!(i.inertia[(0, 0)].abs() < 1e-15);
        let half = chain
            .body_inertial(&robot, 1, |l| if robot.links[l].name == "b" { 0.0 } else { 1.0 })
            .unwrap();
        assert!((half.mass - 1.0).abs() < 1e-15 && half.com.norm() < 1e-15);
        assert!(chain.body_inertial(&robot, 0, |_| 1.0).is_none());
    }
}
