//! Robot descriptions for Invar.
//!
//! [`Robot::from_urdf_file`] parses a URDF with `urdf-rs`, resolves mesh paths (an unresolved
//! mesh is an error only where it is used), and checks the
//! kinematic tree (one root, no cycles, every joint names known links, sane inertials). The model
//! (`invar-model`) and the plant (`invar-plant`) are both built from the same [`Robot`], via the
//! [`SerialChain`] that runs from the root to the tool link.
//!
//! ```
//! let urdf = r#"<robot name="one">
//!   <link name="base"/>
//!   <link name="arm">
//!     <inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
//!   </link>
//!   <joint name="j" type="revolute">
//!     <parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
//!     <limit lower="-1" upper="1" effort="5" velocity="2"/>
//!   </joint>
//! </robot>"#;
//! let robot = invar_robot::Robot::from_urdf_str(urdf, None).unwrap();
//! let chain = robot.serial_chain(None).unwrap();
//! assert_eq!(chain.dof(), 1);
//! assert_eq!(robot.links[chain.tool_link].name, "arm");
//! ```

mod chain;
mod chain_table;
mod collada;
mod description;
mod error;
mod load;
mod mesh;
mod resolve;

pub use chain::{ChainSpec, ChainWarning, MAX_DOF, SerialChain};
pub use chain_table::{ChainTable, pose};
pub use collada::{ColladaError, MeshPart, collada_parts};
pub use description::{Geometry, Inertial, Joint, JointKind, JointLimits, Link, Mimic, Robot, Shape, UnresolvedMesh};
pub use error::RobotError;
pub use load::{MAX_ANGLE, MAX_LENGTH, MAX_LIMIT, MAX_MASS};
pub use mesh::{MAX_MESH_VERTICES, MeshError, mesh_vertices};
pub use resolve::{ResolveError, resolve_resource};
