//! The simulated robot: a serial URDF chain as a fixed-base reduced-coordinate multibody in
//! `rapier3d-f64`, driven by joint torques and an external tool force, plus sensor models.
//!
//! The plant knows nothing about control: the host writes torques ([`Plant::set_torques`]) and
//! the operator's force ([`Plant::set_tool_force`]), calls [`Plant::step`], and reads q, q̇ and
//! link poses back.
//!
//! ```no_run
//! use invar_plant::{Plant, PlantOptions};
//! let robot = invar_robot::Robot::from_urdf_file("robots/vishard3/vishard3.urdf").unwrap();
//! let mut plant = Plant::new(&robot, None, &PlantOptions::default()).unwrap();
//! plant.set_state(&[0.0, 0.3, -0.8], &[0.0; 3]).unwrap();
//! plant.set_torques(&[0.0, 5.0, 1.0]);
//! plant.step();
//! println!("q = {:?}", plant.q());
//! ```

mod convert;
mod plant;
pub mod sensors;
mod separation;

pub use plant::{Plant, PlantError, PlantOptions, PlantState};
