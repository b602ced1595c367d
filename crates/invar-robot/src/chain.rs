//! The serial chain from the root link to the tool link: what the model and the plant simulate.

use crate::description::{Inertial, Joint, Robot};
use crate::error::RobotError;
use nalgebra::{Isometry3, Matrix3, Point3, Translation3, UnitQuaternion, Vector3};

/// Largest number of movable joints in a chain (the fixed capacity of the model and the tick
/// frame), defined once in `invar-abi`.
pub use invar_abi::MAX_DOF;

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
    /// Pose of the tool frame (the tool link's frame times the tool offset) in the last body's
    /// frame.
    pub tool: Isometry3<f64>,
    /// The movable joints off the base-to-tool path, locked (indices into [`Robot::joints`] and
    /// their positions): their links are folded rigidly into the body they hang from.
    pub locked: Vec<(usize, f64)>,
}

/// Which chain of a robot to simulate: [`Robot::chain`].
#[derive(Debug, Clone, PartialEq)]
pub struct ChainSpec {
    /// The link the chain starts at (default: the root link); joints above it are locked.
    pub base: Option<String>,
    /// The tool link (default: the deepest leaf link, if there is exactly one).
    pub tool: Option<String>,
    /// The tool point and frame in the tool link's frame.
    pub tool_offset: Isometry3<f64>,
    /// Positions of movable joints off the base-to-tool path, by name; the others off the path
    /// are locked at 0 clamped into their limits.
    pub locked: Vec<(String, f64)>,
    /// The root link's pose in the world (the robot's mounting).
    pub mount: Isometry3<f64>,
}

/// Something about a chain worth a warning, with the URDF line of the joint it is about.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChainWarning {
    /// The joint's line in the URDF, when known.
    pub line: Option<usize>,
    /// What is wrong, naming the joint.
    pub message: String,
}

impl std::fmt::Display for ChainWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl ChainWarning {
    /// `file:line: message` (or `file: message` without a line).
    pub fn located(&self, file: &std::path::Path) -> String {
        match self.line {
            Some(l) => format!("{}:{l}: {}", file.display(), self.message),
            None => format!("{}: {}", file.display(), self.message),
        }
    }
}

impl Default for ChainSpec {
    fn default() -> Self {
        ChainSpec {
            base: None,
            tool: None,
            tool_offset: Isometry3::identity(),
            locked: Vec::new(),
            mount: Isometry3::identity(),
        }
    }
}

/// The child frame of joint `j` at position `q` in its parent link's frame.
fn joint_pose(j: &Joint, q: f64) -> Isometry3<f64> {
    j.origin * joint_motion(j, q)
}

/// Joint `j`'s motion at position `q` in its own frame: a rotation about its axis, or a
/// translation along it.
fn joint_motion(j: &Joint, q: f64) -> Isometry3<f64> {
    if j.kind.is_rotational() {
        Isometry3::from_parts(Translation3::identity(), UnitQuaternion::from_axis_angle(&j.axis, q))
    } else {
        Isometry3::from_parts(Translation3::from(j.axis.into_inner() * q), UnitQuaternion::identity())
    }
}

impl SerialChain {
    /// Number of movable joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// What about this chain of `robot` a user should hear before running it, one warning each,
    /// naming the joint and its URDF line: limits that lock a joint (lower = upper), a zero
    /// effort (every torque saturates at 0), a zero velocity limit, and a tool point on the last
    /// joint's axis (that joint then cannot move it).
    pub fn warnings(&self, robot: &Robot) -> Vec<ChainWarning> {
        let mut out = Vec::new();
        for &ji in &self.joints {
            let j = &robot.joints[ji];
            let l = &j.limits;
            let mut warn = |message: String| out.push(ChainWarning { line: j.line, message });
            if l.lower == l.upper {
                warn(format!(
                    "joint `{}`: lower = upper = {}: the joint cannot move",
                    j.name, l.lower
                ));
            }
            if l.effort == 0.0 {
                warn(format!(
                    "joint `{}`: effort 0: its torque saturates at 0 unless the scene sets torque_limits",
                    j.name
                ));
            }
            if l.velocity == 0.0 {
                warn(format!("joint `{}`: velocity limit 0", j.name));
            }
        }
        if let Some(&last) = self.joints.last() {
            let j = &robot.joints[last];
            let t = self.tool.translation.vector;
            let a = j.axis.into_inner();
            if j.kind.is_rotational() && (t - a * t.dot(&a)).norm() < 1e-9 {
                out.push(ChainWarning {
                    line: j.line,
                    message: format!(
                        "the tool point lies on the axis of the last joint `{}`, which therefore does not move it: \
                     for a position task that joint acts only in the null space (a tool offset off the axis \
                     changes that)",
                        j.name
                    ),
                });
            }
        }
        out
    }

    /// Every body's world pose at joint positions `q` (`out[0]` the base, `out[k + 1]` the body
    /// joint `k` moves; `out` holds at least `dof() + 1`): the chain's forward kinematics from
    /// the URDF alone, for poses a plant does not report. Allocates nothing.
    ///
    /// ```
    /// # let urdf = r#"<robot name="r"><link name="a"/><link name="b"/>
    /// #   <joint name="j" type="revolute"><parent link="a"/><child link="b"/>
    /// #   <origin xyz="0 0 1"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"#;
    /// let robot = invar_robot::Robot::from_urdf_str(urdf, None).unwrap();
    /// let chain = robot.serial_chain(None).unwrap();
    /// let mut poses = [nalgebra::Isometry3::identity(); 2];
    /// chain.body_poses(&robot, &[0.5], &mut poses);
    /// assert_eq!(poses[1].translation.vector.z, 1.0);
    /// assert!((poses[1].rotation.angle() - 0.5).abs() < 1e-15);
    /// ```
    pub fn body_poses(&self, robot: &Robot, q: &[f64], out: &mut [Isometry3<f64>]) {
        let n = self.dof();
        assert!(q.len() >= n && out.len() > n, "q for {n} joints and {} poses", n + 1);
        out[0] = Isometry3::identity();
        for k in 0..n {
            out[k + 1] = out[k] * self.joint_origins[k] * joint_motion(&robot.joints[self.joints[k]], q[k]);
        }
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
    /// The serial chain that ends at `tool_link` (a link name), or at the deepest leaf link when
    /// `None`, from the root: [`Robot::chain`] with that tool and nothing else set.
    pub fn serial_chain(&self, tool_link: Option<&str>) -> Result<SerialChain, RobotError> {
        self.chain(&ChainSpec {
            tool: tool_link.map(str::to_string),
            ..ChainSpec::default()
        })
    }

    /// Extracts the chain `spec` names: the movable joints from its base link to its tool link;
    /// every other movable joint locked (at its position in `spec.locked`, else at 0 clamped
    /// into its limits) and folded into the body it hangs from. Fails if a link is unknown, the
    /// base is not above the tool, the deepest leaf is ambiguous, a locked position is outside
    /// its joint's limits or names no joint off the path, or the chain exceeds [`MAX_DOF`].
    pub fn chain(&self, spec: &ChainSpec) -> Result<SerialChain, RobotError> {
        let (base, tool) = self.chain_ends(spec)?;
        // Movable joints on the path base → tool.
        let mut on_path = vec![false; self.joints.len()];
        let mut l = tool;
        while l != base {
            let Some(j) = self.links[l].parent_joint else {
                return Err(RobotError::NotSerial(format!(
                    "the base link `{}` is not on the path from the root to the tool link `{}`",
                    self.links[base].name, self.links[tool].name
                )));
            };
            on_path[j] = true;
            l = self.joints[j].parent;
        }
        self.check_locks(spec, &on_path)?;
        let lock_at = self.lock_positions(spec, &on_path)?;
        let mut joints = Vec::new();
        let mut joint_origins = Vec::new();
        let mut locked = Vec::new();
        let mut link_body = vec![(0usize, spec.mount); self.links.len()];
        for (li, link) in self.links.iter().enumerate().skip(1) {
            let ji = link.parent_joint.expect("non-root links have a parent joint");
            let j = &self.joints[ji];
            let (pb, ppose) = link_body[j.parent];
            if j.kind.is_movable() && on_path[ji] {
                joints.push(ji);
                joint_origins.push(ppose * j.origin);
                link_body[li] = (joints.len(), Isometry3::identity());
            } else if let Some(q) = lock_at[ji] {
                locked.push((ji, q));
                link_body[li] = (pb, ppose * joint_pose(j, q));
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
            tool: tool_pose * spec.tool_offset,
            locked,
        })
    }

    /// The chain's base and tool links: as `spec` names them, else the root and the deepest
    /// leaf (which must be unique).
    fn chain_ends(&self, spec: &ChainSpec) -> Result<(usize, usize), RobotError> {
        let depth = |mut l: usize| {
            let mut d = 0;
            while let Some(j) = self.links[l].parent_joint {
                l = self.joints[j].parent;
                d += 1;
            }
            d
        };
        let link = |name: &str| {
            self.link_index(name)
                .ok_or_else(|| RobotError::UnknownToolLink(name.to_string()))
        };
        let tool = match &spec.tool {
            Some(name) => link(name)?,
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
        let base = match &spec.base {
            Some(name) => link(name)?,
            None => 0,
        };
        Ok((base, tool))
    }

    /// Every joint `spec` locks exists, is movable and off the chain, and is locked within its
    /// limits.
    fn check_locks(&self, spec: &ChainSpec, on_path: &[bool]) -> Result<(), RobotError> {
        for (name, q) in &spec.locked {
            let Some(ji) = self.joints.iter().position(|j| &j.name == name) else {
                return Err(RobotError::NotSerial(format!("no joint named `{name}` to lock")));
            };
            let j = &self.joints[ji];
            if on_path[ji] || !j.kind.is_movable() {
                return Err(RobotError::NotSerial(format!(
                    "joint `{name}` cannot be locked: it is {}",
                    if on_path[ji] {
                        "on the path from the base to the tool"
                    } else {
                        "fixed"
                    }
                )));
            }
            if !(q.is_finite() && *q >= j.limits.lower && *q <= j.limits.upper) {
                return Err(RobotError::NotSerial(format!(
                    "joint `{name}` locked at {q}, outside its limits [{}, {}]",
                    j.limits.lower, j.limits.upper
                )));
            }
        }
        Ok(())
    }

    /// Where each movable joint off the chain is locked (`None` on the chain and for fixed
    /// joints).
    fn lock_positions(&self, spec: &ChainSpec, on_path: &[bool]) -> Result<Vec<Option<f64>>, RobotError> {
        // Where each movable joint off the path is locked: as the scene says, else 0 clamped into
        // its limits; a mimic joint where its leader's lock puts it.
        let mut lock_at: Vec<Option<f64>> = self
            .joints
            .iter()
            .enumerate()
            .map(|(ji, j)| {
                (j.kind.is_movable() && !on_path[ji]).then(|| {
                    spec.locked
                        .iter()
                        .find(|(n, _)| n == &j.name)
                        .map_or_else(|| 0.0f64.clamp(j.limits.lower, j.limits.upper), |(_, q)| *q)
                })
            })
            .collect();
        for (ji, j) in self.joints.iter().enumerate() {
            let Some(m) = &j.mimic else { continue };
            let leader = self.joint_index(&m.joint).ok_or_else(|| {
                RobotError::NotSerial(format!("joint `{}` mimics `{}`, which does not exist", j.name, m.joint))
            })?;
            if on_path[ji] || on_path[leader] {
                return Err(RobotError::NotSerial(format!(
                    "joint `{}` mimics `{}` and one of them is on the chain from the base to the tool: \
                     a mimic joint can only be locked with its leader, off the chain",
                    j.name, m.joint
                )));
            }
            if spec.locked.iter().any(|(n, _)| n == &j.name) {
                return Err(RobotError::NotSerial(format!(
                    "joint `{}` mimics `{}`: lock `{}` instead",
                    j.name, m.joint, m.joint
                )));
            }
            let q = m.multiplier * lock_at[leader].unwrap_or(0.0) + m.offset;
            if !(q >= j.limits.lower && q <= j.limits.upper) {
                return Err(RobotError::NotSerial(format!(
                    "joint `{}` mimics `{}` at {q}, outside its limits [{}, {}]",
                    j.name, m.joint, j.limits.lower, j.limits.upper
                )));
            }
            lock_at[ji] = Some(q);
        }
        Ok(lock_at)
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

#[cfg(test)]
mod spec_tests {
    use super::*;
    use crate::Robot;

    /// base → j1 (revolute z) → arm → j2 (revolute y) → hand, and a finger (prismatic x) on
    /// the arm, off the path to the hand.
    fn tree() -> Robot {
        let i = r#"<inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>"#;
        let urdf = format!(
            r#"<robot name="t">
          <link name="base"/><link name="arm">{i}</link><link name="hand">{i}</link><link name="finger">{i}</link>
          <joint name="j1" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
            <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
          <joint name="j2" type="revolute"><origin xyz="0 0 0.5"/><parent link="arm"/><child link="hand"/><axis xyz="0 1 0"/>
            <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
          <joint name="slide" type="prismatic"><origin xyz="0.1 0 0.2"/><parent link="arm"/><child link="finger"/><axis xyz="1 0 0"/>
            <limit lower="0.01" upper="0.04" effort="1" velocity="1"/></joint>
        </robot>"#
        );
        Robot::from_urdf_str(&urdf, None).unwrap()
    }

    #[test]
    fn joints_off_the_path_are_locked_into_their_parent_body() {
        let r = tree();
        let c = r.serial_chain(Some("hand")).unwrap();
        assert_eq!(c.dof(), 2);
        let finger = r.link_index("finger").unwrap();
        // Locked at 0 clamped into [0.01, 0.04]: on the arm's body, 0.01 along x from its origin.
        assert_eq!(c.locked, vec![(2, 0.01)]);
        let (body, pose) = c.link_body[finger];
        assert_eq!(body, 1);
        assert!((pose.translation.vector - Vector3::new(0.11, 0.0, 0.2)).norm() < 1e-15);
        let c = r
            .chain(&ChainSpec {
                tool: Some("hand".into()),
                locked: vec![("slide".into(), 0.03)],
                ..ChainSpec::default()
            })
            .unwrap();
        assert!((c.link_body[finger].1.translation.x - 0.13).abs() < 1e-15);
        // The finger's mass rides on the arm's body.
        assert!((c.body_inertial(&r, 1, |_| 1.0).unwrap().mass - 2.0).abs() < 1e-15);
    }

    #[test]
    fn base_offset_and_mount_move_the_chain() {
        let r = tree();
        let mount = Isometry3::translation(1.0, 2.0, 3.0);
        let offset = Isometry3::translation(0.0, 0.0, 0.1);
        let c = r
            .chain(&ChainSpec {
                base: Some("arm".into()),
                tool: Some("hand".into()),
                tool_offset: offset,
                mount,
                ..ChainSpec::default()
            })
            .unwrap();
        // From the arm: j1 is locked at 0 and j2 is the only joint.
        assert_eq!(c.dof(), 1);
        assert_eq!(c.locked, vec![(0, 0.0), (2, 0.01)]);
        assert!((c.joint_origins[0].translation.vector - Vector3::new(1.0, 2.0, 3.5)).norm() < 1e-15);
        assert!((c.tool.translation.vector - Vector3::new(0.0, 0.0, 0.1)).norm() < 1e-15);
    }

    #[test]
    fn bad_specs_are_refused_by_name() {
        let r = tree();
        let err = |spec: ChainSpec| r.chain(&spec).unwrap_err().to_string();
        let lock = |name: &str, q: f64| ChainSpec {
            tool: Some("hand".into()),
            locked: vec![(name.into(), q)],
            ..ChainSpec::default()
        };
        assert!(err(lock("j2", 0.0)).contains("on the path"));
        assert!(err(lock("slide", 0.5)).contains("outside its limits"));
        assert!(err(lock("nope", 0.0)).contains("no joint named `nope`"));
        let e = err(ChainSpec {
            base: Some("finger".into()),
            tool: Some("hand".into()),
            ..ChainSpec::default()
        });
        assert!(e.contains("base link `finger` is not on the path"), "{e}");
    }
}

#[cfg(test)]
mod warning_tests {
    use crate::Robot;

    #[test]
    fn locking_limits_zero_effort_and_a_tool_on_the_axis_are_named() {
        let i = r#"<inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>"#;
        let urdf = format!(
            r#"<robot name="w"><link name="a"/><link name="b">{i}</link><link name="c">{i}</link>
          <joint name="stuck" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
            <limit lower="0" upper="0" effort="0" velocity="0"/></joint>
          <joint name="last" type="revolute"><origin xyz="0 0 0.3"/><parent link="b"/><child link="c"/><axis xyz="0 0 1"/>
            <limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"#
        );
        let r = Robot::from_urdf_str(&urdf, None).unwrap();
        let warnings = r.serial_chain(None).unwrap().warnings(&r);
        let w = warnings.iter().map(|w| w.to_string()).collect::<Vec<_>>().join("\n");
        // Each names its joint's line: `stuck` is on line 2 of the text, `last` on line 4.
        assert_eq!(
            warnings.iter().map(|w| w.line).collect::<Vec<_>>(),
            [Some(2), Some(2), Some(2), Some(4)]
        );
        for part in [
            "joint `stuck`: lower = upper = 0",
            "joint `stuck`: effort 0",
            "joint `stuck`: velocity limit 0",
            "axis of the last joint `last`",
        ] {
            assert!(w.contains(part), "missing `{part}` in:\n{w}");
        }
        // A tool offset off the axis silences the last one.
        let spec = crate::ChainSpec {
            tool_offset: nalgebra::Isometry3::translation(0.1, 0.0, 0.0),
            ..Default::default()
        };
        assert!(
            !r.chain(&spec)
                .unwrap()
                .warnings(&r)
                .iter()
                .any(|w| w.message.contains("axis of the last joint"))
        );
    }
}
