//! Errors raised while loading and checking a robot description.

use std::path::PathBuf;

/// Everything that can be wrong with a robot description. Each variant names the offending
/// file, link or joint.
#[derive(Debug, thiserror::Error)]
pub enum RobotError {
    /// The URDF file could not be read.
    #[error("cannot read URDF file {path}: {source}")]
    Io {
        /// The file that was asked for.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file is not well-formed URDF XML.
    #[error("{origin}: not valid URDF: {message}")]
    Parse {
        /// File name, or `<string>` for in-memory input.
        origin: String,
        /// The parser's message.
        message: String,
    },
    /// Two links share a name.
    #[error("{origin}: link `{link}` is defined twice")]
    DuplicateLink {
        /// File name.
        origin: String,
        /// The repeated name.
        link: String,
    },
    /// Two joints share a name.
    #[error("{origin}: joint `{joint}` is defined twice")]
    DuplicateJoint {
        /// File name.
        origin: String,
        /// The repeated name.
        joint: String,
    },
    /// A joint refers to a link that does not exist.
    #[error("{origin}: joint `{joint}` names unknown {role} link `{link}`")]
    UnknownLink {
        /// File name.
        origin: String,
        /// The joint.
        joint: String,
        /// `parent` or `child`.
        role: &'static str,
        /// The missing link.
        link: String,
    },
    /// A link is the child of more than one joint.
    #[error("{origin}: link `{link}` is the child of two joints, `{first}` and `{second}`")]
    MultipleParents {
        /// File name.
        origin: String,
        /// The link.
        link: String,
        /// First parent joint.
        first: String,
        /// Second parent joint.
        second: String,
    },
    /// The joints form a cycle (no link without a parent, or a loop).
    #[error("{origin}: the kinematic graph has a cycle through link `{link}`")]
    Cycle {
        /// File name.
        origin: String,
        /// A link on the cycle.
        link: String,
    },
    /// More than one link has no parent joint, or none has.
    #[error("{origin}: expected exactly one root link (a link that is no joint's child), found {found:?}")]
    Roots {
        /// File name.
        origin: String,
        /// The parentless links.
        found: Vec<String>,
    },
    /// A joint type Invar does not simulate.
    #[error("{origin}: joint `{joint}` has type `{kind}`; supported: revolute, continuous, prismatic, fixed")]
    UnsupportedJoint {
        /// File name.
        origin: String,
        /// The joint.
        joint: String,
        /// Its URDF type.
        kind: String,
    },
    /// A movable joint with a zero or non-finite axis.
    #[error("{origin}: joint `{joint}` has axis {axis:?}, which is not a finite non-zero vector")]
    BadAxis {
        /// File name.
        origin: String,
        /// The joint.
        joint: String,
        /// The axis as written.
        axis: [f64; 3],
    },
    /// Joint limits that cannot be right (lower > upper, negative effort, non-finite).
    #[error("{origin}: joint `{joint}` has invalid limits: {reason}")]
    BadLimits {
        /// File name.
        origin: String,
        /// The joint.
        joint: String,
        /// What is wrong.
        reason: String,
    },
    /// A number that must be finite (origin, damping, friction, geometry) is not, or is negative.
    #[error("{origin}: {element}: {reason}")]
    BadValue {
        /// File name.
        origin: String,
        /// Which element, e.g. `link \`arm\` collision 0`.
        element: String,
        /// What is wrong.
        reason: String,
    },
    /// An inertial element that is not physical.
    #[error("{origin}: link `{link}` has an invalid inertial: {reason}")]
    BadInertial {
        /// File name.
        origin: String,
        /// The link.
        link: String,
        /// What is wrong.
        reason: String,
    },
    /// The requested tool link does not exist.
    #[error("no link named `{0}` (the tool frame must be a link of the robot)")]
    UnknownToolLink(String),
    /// The path from root to tool is not a serial chain of supported joints.
    #[error("not a serial chain: {0}")]
    NotSerial(String),
    /// More movable joints than Invar's fixed capacity.
    #[error("the chain has {dof} movable joints; Invar supports at most {max}")]
    TooManyJoints {
        /// Movable joints found.
        dof: usize,
        /// The capacity.
        max: usize,
    },
}
