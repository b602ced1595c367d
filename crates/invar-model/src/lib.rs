//! The controller's own knowledge of the robot, independent of the physics engine.
//!
//! A [`Model`] is built from an [`invar_robot::SerialChain`] (optionally with perturbed mass
//! properties, to study model error). [`Model::evaluate`] computes, for a state (q, q̇), the tool
//! point, its Jacobian J and J̇q̇, the joint-space inertia M(q) (composite rigid body algorithm),
//! the bias n(q, q̇) (recursive Newton–Euler at zero acceleration: Coriolis, centrifugal, gravity)
//! and g(q), into a fixed-capacity [`Dynamics`] — no heap allocation per call.
//! [`rac::resolve`] turns a commanded Cartesian acceleration into saturated joint torques
//! (resolved acceleration control, paper eq. 15–17 and 23).
//!
//! ```
//! # let urdf = r#"<robot name="one"><link name="base"/><link name="arm">
//! #   <inertial><origin xyz="0.5 0 0"/><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
//! #   <link name="tip"/>
//! #   <joint name="j" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 1 0"/>
//! #   <limit lower="-3" upper="3" effort="50" velocity="2"/></joint>
//! #   <joint name="t" type="fixed"><origin xyz="1 0 0"/><parent link="arm"/><child link="tip"/></joint></robot>"#;
//! use invar_model::{Dynamics, Model, ModelOptions};
//! let robot = invar_robot::Robot::from_urdf_str(urdf, None).unwrap();
//! let model = Model::new(&robot, None, &ModelOptions::default()).unwrap();
//! let mut d = Dynamics::default();
//! model.evaluate(&[0.0], &[0.0], &mut d);
//! assert!((d.position.x - 1.0).abs() < 1e-12);
//! // Holding a 1 kg point mass at 0.5 m against gravity takes 0.5 · 9.81 N·m.
//! assert!((d.gravity[0].abs() - 0.5 * 9.81).abs() < 1e-9);
//! ```

mod dynamics;
mod model;
pub mod rac;

pub use dynamics::Dynamics;
pub use invar_robot::MAX_DOF;
pub use model::{Model, ModelError, ModelOptions};

/// Standard gravity, pointing down the world z axis (m/s²).
pub const GRAVITY: [f64; 3] = [0.0, 0.0, -9.81];
