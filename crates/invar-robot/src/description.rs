//! The checked robot description: links, joints and shapes with nalgebra types.

use nalgebra::{Isometry3, Matrix3, Unit, Vector3};
use std::path::PathBuf;

/// A robot: a tree of links connected by joints, checked on load.
///
/// Links and joints are stored in tree order: every link comes after its parent, and
/// `joints[i]` is the parent joint of some link later than its parent link.
#[derive(Debug, Clone)]
pub struct Robot {
    /// `<robot name>`.
    pub name: String,
    /// All links, parents before children; index 0 is the root.
    pub links: Vec<Link>,
    /// All joints, in the order their child links appear.
    pub joints: Vec<Joint>,
    /// The file this came from, if any (used to resolve relative paths).
    pub source: Option<PathBuf>,
}

/// A rigid link.
#[derive(Debug, Clone)]
pub struct Link {
    /// `<link name>`.
    pub name: String,
    /// Mass properties; `None` for a massless link (no `<inertial>` or zero mass).
    pub inertial: Option<Inertial>,
    /// Visual shapes, in the link frame.
    pub visuals: Vec<Shape>,
    /// Collision shapes, in the link frame.
    pub collisions: Vec<Shape>,
    /// Index into [`Robot::joints`] of the joint whose child this is; `None` for the root.
    pub parent_joint: Option<usize>,
}

/// Mass properties of a link, as in `<inertial>`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertial {
    /// Mass in kg (> 0).
    pub mass: f64,
    /// Centre of mass in the link frame.
    pub com: Vector3<f64>,
    /// Rotational inertia about the centre of mass, in the link frame (kg·m²).
    pub inertia: Matrix3<f64>,
}

/// A visual or collision shape.
#[derive(Debug, Clone, PartialEq)]
pub struct Shape {
    /// Pose of the shape in its link's frame.
    pub origin: Isometry3<f64>,
    /// What the shape is.
    pub geometry: Geometry,
    /// RGBA colour from the visual's material, if given.
    pub color: Option<[f64; 4]>,
}

/// Primitive or mesh geometry. Cylinders and capsules are along the shape frame's z axis, as in URDF.
#[derive(Debug, Clone, PartialEq)]
pub enum Geometry {
    /// A box with the given full side lengths.
    Box {
        /// Side lengths along x, y, z (m).
        size: Vector3<f64>,
    },
    /// A cylinder along z.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Full length (m).
        length: f64,
    },
    /// A capsule along z: `length` between the centres of its end spheres.
    Capsule {
        /// Radius (m).
        radius: f64,
        /// Cylinder length (m).
        length: f64,
    },
    /// A sphere.
    Sphere {
        /// Radius (m).
        radius: f64,
    },
    /// A mesh file. Resolved at load, but an unresolvable one is an error only where the mesh
    /// is used (the plant's collision shapes, a recording's visuals), not for dynamics.
    Mesh {
        /// The URI as written in the URDF.
        uri: String,
        /// The mesh file (absolute or working-directory-relative), or why `uri` did not resolve.
        path: Result<PathBuf, UnresolvedMesh>,
        /// Per-axis scale; a negative component mirrors the mesh along that axis.
        scale: Vector3<f64>,
    },
}

/// Joint types Invar supports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis, within limits.
    Revolute,
    /// Rotation about the axis, unlimited.
    Continuous,
    /// Translation along the axis.
    Prismatic,
    /// No motion.
    Fixed,
}

impl JointKind {
    /// True for joints with one degree of freedom.
    pub fn is_movable(self) -> bool {
        !matches!(self, JointKind::Fixed)
    }

    /// True for revolute and continuous joints.
    pub fn is_rotational(self) -> bool {
        matches!(self, JointKind::Revolute | JointKind::Continuous)
    }

    /// The URDF spelling.
    pub fn as_str(self) -> &'static str {
        match self {
            JointKind::Revolute => "revolute",
            JointKind::Continuous => "continuous",
            JointKind::Prismatic => "prismatic",
            JointKind::Fixed => "fixed",
        }
    }
}

/// Position, velocity and effort limits of a joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    /// Lower position limit (rad or m); `-inf` for continuous joints.
    pub lower: f64,
    /// Upper position limit (rad or m); `+inf` for continuous joints.
    pub upper: f64,
    /// Largest torque or force magnitude (N·m or N).
    pub effort: f64,
    /// Largest speed (rad/s or m/s).
    pub velocity: f64,
}

/// A joint between a parent and a child link.
#[derive(Debug, Clone)]
pub struct Joint {
    /// `<joint name>`.
    pub name: String,
    /// Joint type.
    pub kind: JointKind,
    /// Index of the parent link in [`Robot::links`].
    pub parent: usize,
    /// Index of the child link in [`Robot::links`].
    pub child: usize,
    /// Pose of the joint frame (= child link frame at zero position) in the parent link frame.
    pub origin: Isometry3<f64>,
    /// Unit motion axis in the joint frame (meaningless for fixed joints; set to x).
    pub axis: Unit<Vector3<f64>>,
    /// Limits; for continuous joints the position limits are infinite.
    pub limits: JointLimits,
    /// Viscous damping from `<dynamics damping>` (N·m·s/rad or N·s/m).
    pub damping: f64,
    /// Dry (Coulomb) friction from `<dynamics friction>` (N·m or N).
    pub friction: f64,
    /// `<mimic>`: this joint's position is another's times a multiplier plus an offset. Allowed
    /// only off the simulated chain, where both are locked.
    pub mimic: Option<Mimic>,
    /// The 1-based line of its `<joint>` element in the URDF text, for messages about it.
    pub line: Option<usize>,
}

/// A `<mimic>` element: q = multiplier · q_joint + offset.
#[derive(Debug, Clone, PartialEq)]
pub struct Mimic {
    /// The joint followed.
    pub joint: String,
    /// Factor on its position.
    pub multiplier: f64,
    /// Offset (rad or m).
    pub offset: f64,
}

impl Robot {
    /// Index of the link with this name.
    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }

    /// Index of the joint with this name.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// The links whose parent link is `link`, with the joints between, in tree order.
    pub fn children(&self, link: usize) -> impl Iterator<Item = (usize, &Joint)> {
        self.joints.iter().enumerate().filter(move |(_, j)| j.parent == link)
    }

    /// Total mass of all links (kg).
    pub fn total_mass(&self) -> f64 {
        self.links.iter().filter_map(|l| l.inertial.map(|i| i.mass)).sum()
    }
}

/// A mesh whose URI did not resolve: where the URDF names it, the URI and why.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{origin}: cannot resolve `{uri}`: {reason}")]
pub struct UnresolvedMesh {
    /// The URDF element that names it (`link \`x\` visual`).
    pub origin: String,
    /// The URI as written.
    pub uri: String,
    /// Why it did not resolve.
    pub reason: crate::resolve::ResolveError,
}
